#pragma once
// Enumerates BVH clips from the Bandai Namco archives (tar.xz, read in place with libarchive) or
// from an unpacked folder, together with the licence files found beside them.
#include <functional>
#include <string>
#include <vector>

namespace effort {

/// One BVH clip as read from an archive or folder.
struct ClipFile {
  std::string name;    // file name without folders, e.g. dataset-2_walk_normal_001.bvh
  std::string origin;  // archive path or folder path, for messages
  std::string text;
};

/// Visits every .bvh file under `source` (a folder holding *.tar.xz archives and/or .bvh files,
/// or a single archive), in a deterministic order. `progress(done_bytes, total_bytes)` reports
/// how far the reading is. Returns the paths of licence files found (LICENSE*).
std::vector<std::string> for_each_clip(const std::string& source, const std::function<void(ClipFile&&)>& visit,
                                       const std::function<void(double, double)>& progress = {});

}  // namespace effort
