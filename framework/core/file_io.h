#pragma once
// Whole-file reads, atomic writes and content digests: what every layer that keeps files uses.
#include <string>

namespace effort {

/// The file's bytes; a missing file, a folder or an unreadable file is an Error naming the path.
std::string read_file(const std::string& path);
/// Writes `bytes` to `path` through `path.tmp`, fsync and rename, so a crash never leaves a
/// half-written file under the final name.
void write_file_atomic(const std::string& path, const std::string& bytes);
/// FNV-1a 64 of the bytes, as 16 hex digits (the checkpoints' digest).
std::string digest_hex(const std::string& bytes);

}  // namespace effort
