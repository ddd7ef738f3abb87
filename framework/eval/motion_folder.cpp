#include "framework/eval/motion_folder.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/strings.h"
#include "framework/eval/standard.h"
#include "framework/motion/motion_file.h"
#include "framework/motion/skeleton.h"

namespace effort {

namespace fs = std::filesystem;

std::vector<FolderMotion> read_motion_folder(const std::string& dir, int multiple, int min_frames, int max_frames) {
  if (multiple < 1) throw Error(ErrorCode::kInternal, "motion folder", "frame multiple below 1");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::kNotFound, dir, "not a folder (--motions)");
  const std::string tsv = dir + "/captions.tsv";
  if (!fs::is_regular_file(tsv, ec))
    throw Error(ErrorCode::kNotFound, tsv, "missing: one line NAME<TAB>caption per NAME.npy of the folder");
  std::istringstream in(read_file(tsv));
  std::vector<FolderMotion> out;
  std::set<std::string> names;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    const std::string where = tsv + ":" + std::to_string(line_no);
    const size_t tab = line.find('\t');
    if (tab == std::string::npos)
      throw Error(ErrorCode::kInvalidArgument, where, "expected NAME<TAB>caption, found no tab");
    FolderMotion m;
    m.name = trim(line.substr(0, tab));
    m.caption = trim(line.substr(tab + 1));
    if (m.name.empty() || m.name.find('/') != std::string::npos || m.name.find('\\') != std::string::npos ||
        m.name == "." || m.name == "..")
      throw Error(ErrorCode::kInvalidArgument, where, "'" + m.name + "' is not a plain file name (without .npy)");
    if (m.caption.empty()) throw Error(ErrorCode::kInvalidArgument, where, "the caption of " + m.name + " is empty");
    if (!names.insert(m.name).second)
      throw Error(ErrorCode::kInvalidArgument, where, m.name + " is given a caption twice");
    const std::string path = dir + "/" + m.name + ".npy";
    if (!fs::is_regular_file(path, ec))
      throw Error(ErrorCode::kNotFound, where, "a caption for " + m.name + ".npy, which is not in the folder");
    NdArray f = cut_features(
        parse_motion_file(read_file(path), path, "npy", SkeletonDef::builtin(), "bandai", kFolderMotionMaxFrames)
            .features,
        multiple, max_frames);
    if (static_cast<int>(f.shape[0]) < std::max(multiple, min_frames))
      throw Error(ErrorCode::kInvalidArgument, path,
                  std::to_string(f.shape[0]) + " feature frames once cut to a multiple of " + std::to_string(multiple) +
                      ", fewer than the " + std::to_string(std::max(multiple, min_frames)) + " the evaluator scores");
    m.features = std::move(f);
    out.push_back(std::move(m));
  }
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const fs::path p = e.path();
    if (p.extension() == ".npy" && !names.count(p.stem().string()))
      throw Error(ErrorCode::kInvalidArgument, p.string(), "has no caption in " + tsv);
  }
  if (out.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, dir,
                std::to_string(out.size()) + " motion(s): at least 2 are needed for a distribution");
  return out;
}

}  // namespace effort
