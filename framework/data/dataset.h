#pragma once
// The dataset interface: motions as normalisable HumanML3D features with their captions. Concrete
// readers are plugins (plugins/datasets/); an experiment names one in its `data:` section.
#include <memory>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/data/captions.h"
#include "framework/motion/npy.h"

namespace effort {

/// One motion of a dataset.
struct MotionItem {
  std::string id;
  NdArray features;  // (frames, 263), unnormalised
  std::vector<Caption> captions;
  int frames() const { return features.shape.empty() ? 0 : static_cast<int>(features.shape[0]); }
};

/// A loaded split of a motion dataset.
class Dataset {
 public:
  static constexpr const char* kKind = "dataset";
  virtual ~Dataset() = default;
  virtual size_t size() const = 0;
  virtual const MotionItem& item(size_t i) const = 0;
  virtual const NdArray& mean() const = 0;
  virtual const NdArray& std() const = 0;
  /// Joint positions (T, 22, 3) of item i, read on demand.
  virtual NdArray joints(size_t i) const = 0;
  virtual std::string describe() const = 0;
};

/// The experiment's `data:` section opened on another split; `who` is the source its override
/// is recorded under (a command's name).
std::unique_ptr<Dataset> open_split(const Config& config, const std::string& split, const std::string& who);

}  // namespace effort
