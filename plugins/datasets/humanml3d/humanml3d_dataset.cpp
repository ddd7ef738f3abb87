// Reads the HumanML3D layout: new_joint_vecs/ID.npy, new_joints/ID.npy, texts/ID.txt, Mean.npy,
// Std.npy and SPLIT.txt; both the real HumanML3D release and what `effort data prepare` writes.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/motion/humanml3d.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

/// The HumanML3D-layout reader.
class HumanML3DDataset : public Dataset {
 public:
  static Schema schema() {
    return Schema()
        .string("root", "data/bandai", "dataset folder (HumanML3D layout)")
        .string("split", "train",
                "which split file to read (comp: the compositional test split, pairs of content and style no other "
                "split holds)",
                {"train", "val", "test", "comp", "all"})
        .integer("min_frames", 40, 1, 10000, "skip motions shorter than this (feature frames)")
        .integer("max_frames", 196, 1, 10000, "skip motions longer than this")
        .boolean("augmented", true,
                 "include augmented copies: speed variants (F1_/F2_/S1_/S2_), held-still (Z1_/Z2_) and region-warped "
                 "copies (W1_/W2_)")
        .boolean("still", true, "include the held-still copies (Z1_/Z2_) when augmented copies are included")
        .boolean("warped", true, "include the region-warped copies (W1_/W2_) when augmented copies are included")
        .integer("limit", 0, 0, 100000000, "read at most this many motions (0 = all)");
  }

  explicit HumanML3DDataset(const ConfigNode& cfg) : root_(cfg.get_string("root")) {
    std::string where = cfg.where("root");
    std::error_code ec;
    if (!fs::is_directory(root_, ec))
      throw Error(ErrorCode::kNotFound, where,
                  "dataset folder '" + root_ + "' does not exist (run `effort data prepare`?)");
    if (fs::exists(root_ + "/" + kPreparingMarker, ec))
      throw Error(ErrorCode::kInvalidArgument, where,
                  "dataset folder '" + root_ +
                      "' was not completely prepared (`effort data prepare` stopped before it finished, or is "
                      "still running): re-run `effort data prepare --out " +
                      root_ + "` with the same source");
    split_ = cfg.get_string("split");
    int min_frames = static_cast<int>(cfg.get_int("min_frames")),
        max_frames = static_cast<int>(cfg.get_int("max_frames"));
    bool augmented = cfg.get_bool("augmented"), still = augmented && cfg.get_bool("still"),
         warped = augmented && cfg.get_bool("warped");
    long limit = cfg.get_int("limit");
    mean_ = read_npy(root_ + "/Mean.npy");
    std_ = read_npy(root_ + "/Std.npy");
    for (auto* a : {&mean_, &std_}) {
      if (a->shape.size() != 1 || a->shape[0] != static_cast<size_t>(hml::kFeatureDim))
        throw Error(root_ + ": Mean/Std must have shape (263,), got " + a->shape_str());
      a->require_finite(root_ + "/Mean.npy|Std.npy");
    }
    for (double s : std_.data)
      if (!(s > 0)) throw Error(root_ + "/Std.npy: every entry must be positive");
    std::string list = root_ + "/" + split_ + ".txt";
    std::ifstream in(list);
    if (!in) throw Error(ErrorCode::kNotFound, list, "split file does not exist");
    std::vector<std::string> ids;
    for (std::string line; std::getline(in, line);) {
      line = trim(line);
      if (line.empty()) continue;
      if ((!augmented && is_speed_variant_id(line)) || (!still && is_still_copy_id(line)) ||
          (!warped && is_region_warp_id(line)))
        continue;
      ids.push_back(line);
    }
    Progress progress("load " + split_, static_cast<long>(ids.size()), "motions");
    for (const auto& id : ids) {
      progress.advance();
      if (limit && static_cast<long>(items_.size()) >= limit) break;
      std::string fp = root_ + "/new_joint_vecs/" + id + ".npy";
      if (!fs::exists(fp, ec)) {
        ++missing_;
        continue;
      }
      MotionItem m;
      m.id = id;
      m.features = read_npy(fp);
      hml::check_features(m.features, fp);
      if (m.frames() < min_frames || m.frames() > max_frames) {
        ++filtered_;
        continue;
      }
      std::string tp = root_ + "/texts/" + id + ".txt";
      std::ifstream t(tp);
      if (!t) {
        ++missing_;
        continue;
      }
      int n = 0;
      for (std::string line; std::getline(t, line);) {
        ++n;
        if (trim(line).empty()) continue;
        m.captions.push_back(parse_caption_line(line, tp + ":" + std::to_string(n)));
      }
      if (m.captions.empty()) {
        ++missing_;
        continue;
      }
      items_.push_back(std::move(m));
    }
    progress.finish();
    if (items_.empty())
      throw Error(ErrorCode::kNotFound, list,
                  "no usable motions (" + std::to_string(ids.size()) + " listed, " + std::to_string(missing_) +
                      " missing files, " + std::to_string(filtered_) + " outside " + std::to_string(min_frames) + ".." +
                      std::to_string(max_frames) + " frames)");
  }

  size_t size() const override { return items_.size(); }
  const MotionItem& item(size_t i) const override { return items_.at(i); }
  const NdArray& mean() const override { return mean_; }
  const NdArray& std() const override { return std_; }
  NdArray joints(size_t i) const override { return read_npy(root_ + "/new_joints/" + items_.at(i).id + ".npy"); }
  std::string describe() const override {
    return root_ + " [" + split_ + "]: " + std::to_string(items_.size()) + " motions (" + std::to_string(missing_) +
           " missing, " + std::to_string(filtered_) + " outside the length range)";
  }

 private:
  std::string root_, split_;
  NdArray mean_, std_;
  std::vector<MotionItem> items_;
  int missing_ = 0, filtered_ = 0;
};

}  // namespace

EFFORT_REGISTER(Dataset, "humanml3d", HumanML3DDataset,
                "HumanML3D layout (real release or `effort data prepare` output)");

}  // namespace effort
