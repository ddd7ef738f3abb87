#pragma once
// Whole-file reads, atomic writes and content digests: what every layer that keeps files uses.
#include <string>

namespace effort {

/// The file's bytes; a missing file, a folder or an unreadable file is an Error naming the path.
std::string read_file(const std::string& path);
/// Writes `bytes` to `path` through a temporary file of its own (`path.tmp.PID.N`, so that two
/// writers never share one), fsync, rename and an fsync of the folder, so that a crash leaves
/// either the old file or the new one under the final name, and the rename survives it.
/// `fault` names the fault point (framework/core/fault_point.h) between the flush and the rename.
void write_file_atomic(const std::string& path, const std::string& bytes, const char* fault = nullptr);
/// fsync of a folder: makes the renames and removals in it durable.
void fsync_directory(const std::string& dir);

/// An exclusive advisory lock (flock) on `path` (created if missing), held while the object
/// lives and released by the kernel if the process dies. Throws kUnavailable, naming `what` and
/// the holder's pid, when another process holds it.
class FileLock {
 public:
  FileLock(const std::string& path, const std::string& what);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};
/// FNV-1a 64 of the bytes, as 16 hex digits (the checkpoints' digest).
std::string digest_hex(const std::string& bytes);

}  // namespace effort
