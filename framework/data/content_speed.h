#pragma once
// The adverb baseline's yardstick (SALAD-style captions, paper Fig. 3): how fast a motion is for
// what it shows. A walk is slow or fast against other walks, not against kicks.
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace effort {

/// Per content label, the median over the training split's original motions of their mean
/// relative peak effort (peak / typical peak, averaged over regions). A motion's speed is its own
/// mean relative peak over its content's median; contents with fewer than kMinMotions originals
/// (and ids without a content label, as in the real HumanML3D) use the median over all of them.
struct ContentSpeed {
  static constexpr int kMinMotions = 3;
  std::map<std::string, double> median;
  double overall = 1;

  double speed(const std::string& motion_id, double mean_relative_peak) const;
  std::string to_yaml() const;
  static ContentSpeed from_yaml(const std::string& text, const std::string& source);
  /// From each training original's id and mean relative peak effort.
  static ContentSpeed measure(const std::vector<std::pair<std::string, double>>& id_and_mean_relative_peak);
};

/// The content label a motion id carries: "F1_dataset-2_walk_normal_001_w2" -> "walk"; an id
/// without labels is its own content.
std::string content_of_motion_id(const std::string& id);

}  // namespace effort
