#pragma once
// `effort data prepare`: real mocap (BVH, any frame rate) -> the HumanML3D layout at 20 fps, with
// captions from labels, speed augmentation, splits, normalisation statistics and the baseline
// effort table (the paper's Table I analogue).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "framework/motion/effort_metrics.h"

namespace effort {

struct PrepareOptions {
  std::string source;  // folder with the archives, an archive, or a folder of .bvh files
  std::string out;
  std::string preset = "bandai";
  std::string skeleton = "smpl22";
  std::string grouping;  // "": the skeleton's effort regions
  double fps = 20;
  int min_frames = 40;   // feature frames; shorter clips (and windows) are skipped
  int max_frames = 196;  // longer clips are cut into windows of at most this many
  bool augment = true;   // speed variants (faster k = 1, 2, slower m = 1, 2) and held-still copies
  int still_copies = 2;  // held-still copies per clip (0..2), ids Z1_ (one region) and Z2_ (all of them)
  // Regions those copies hold still. Only the arms by default: held legs slide over the floor while
  // the body walks, and a held head or spine rides the body's sway with a longer lever than the
  // real one (measured: more displacement, not less), so neither teaches stillness.
  std::vector<std::string> still_regions = {"left_upper", "right_upper"};
  // Region-warped copies per clip (0..2), ids W1_ (one region at its own pace) and W2_ (one region
  // faster and another slower than the rest), drawn from these regions; a copy whose feet slide
  // more than the original's, or whose bones leave their lengths, is dropped.
  int warp_copies = 0;
  std::vector<std::string> warp_regions = {"root",       "left_lower",  "right_lower", "spine",
                                           "left_upper", "right_upper", "head"};
  // The share of source clips whose (content, style) pair goes whole to the "comp" split
  // (compositional test): no clip of those pairs is trained on, validated on or in the test
  // split, while each of their contents and styles still is (in other pairs). Pairs are drawn
  // with `seed` among those whose content and style both occur in at least 3 pairs, at most 2
  // per content or style, until the share is reached without passing it. 0: no such split.
  double compositional_share = 0.05;
  uint64_t seed = 1234;
  int threads = 2;
};

struct PrepareSummary {
  int clips_read = 0, clips_used = 0, motions_written = 0, augmented_written = 0, still_written = 0, warped_written = 0;
  double minutes = 0;                       // of original (non-augmented) motion written
  double seconds = 0;                       // wall time
  std::map<std::string, int> split_counts;  // originals per split
  std::map<std::string, int> skipped;       // reason -> count
  std::vector<std::string> skipped_examples;
  EffortTable baseline;  // mean over the training split's original motions
  std::string to_text() const;
};

PrepareSummary prepare_dataset(const PrepareOptions& options);

/// The file a prepared folder holds while `data prepare` writes it (removed when it finishes):
/// a folder with it was not completely prepared, and datasets refuse it.
inline constexpr const char* kPreparingMarker = "PREPARING";

/// The content/style labels carried by a Bandai-style file name "dataset-2_walk_normal_001.bvh".
struct ClipLabels {
  std::string dataset, content, style, take;
};
ClipLabels labels_from_name(const std::string& file_name);

/// The (content, style) pairs held out as the compositional split ("dataset/content/style",
/// sorted), holding at most `share` of `clips` (see PrepareOptions::compositional_share); each
/// held-out pair's content and style keep training clips in other pairs (`split_of`: clip ->
/// its split before the pairs are taken out).
std::vector<std::string> compositional_pairs(const std::map<std::string, ClipLabels>& clips,
                                             const std::map<std::string, std::string>& split_of, double share,
                                             uint64_t seed);

/// The labels of every motion listed in a prepared folder's index.csv, by motion id; empty when
/// the folder has no index.csv (the real HumanML3D has none). An Error names a malformed file.
std::map<std::string, ClipLabels> read_index_labels(const std::string& root);

/// Whether a motion id names one of prepare's augmented copies: a speed variant (F1_, F2_, S1_,
/// S2_) or a held-still copy (Z1_, Z2_). Readers use these to filter copies out. Every copy's id
/// is its kind's three-character prefix and the original's id.
bool is_speed_variant_id(const std::string& id);
bool is_still_copy_id(const std::string& id);
/// A region-warped copy (W1_, W2_).
bool is_region_warp_id(const std::string& id);
/// Any of prepare's augmented copies: a speed variant, a held-still or a region-warped copy.
bool is_augmented_copy_id(const std::string& id);

/// Reads baseline_effort.yaml written by prepare.
EffortTable read_baseline_effort(const std::string& path);

}  // namespace effort
