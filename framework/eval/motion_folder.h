#pragma once
// A folder of motions from any system (MDM, MoMask, one's own) to score with the project's
// evaluator: NAME.npy files (joints T x 22 x 3 in metres, Y up, 20 fps, or 263-dim HumanML3D
// features) and captions.tsv, one `NAME<TAB>caption` line per motion.
#include <string>
#include <vector>

#include "framework/motion/npy.h"

namespace effort {

struct FolderMotion {
  std::string name, caption;
  NdArray features;  // (T, 263), unnormalised, cut to the evaluator's frame multiple
};

/// The longest motion a folder may hold, in frames at 20 fps (checked before features are made).
inline constexpr int kFolderMotionMaxFrames = 4096;

/// Reads the folder through the one motion-file parser (parse_motion_file), each motion cut to a
/// multiple of `multiple` and at most `max_frames` feature frames. An Error names the file and
/// line for a missing or malformed captions.tsv, a name given twice, a caption whose file is
/// missing, a .npy without a caption, a motion of the wrong shape or with a NaN, one longer than
/// kFolderMotionMaxFrames or shorter than `min_frames` once cut, or fewer than 2 motions.
std::vector<FolderMotion> read_motion_folder(const std::string& dir, int multiple, int min_frames, int max_frames);

}  // namespace effort
