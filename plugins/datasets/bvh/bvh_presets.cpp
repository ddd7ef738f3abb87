// Built-in BVH -> SMPL-22 retarget presets. Each preset is a YAML file beside this one, compiled
// into the binary; users can pass their own file instead of a name.
#include "framework/core/registry.h"
#include "framework/core/resources.h"
#include "framework/motion/retarget.h"

namespace effort {
namespace {

/// A preset whose YAML is a built-in resource.
template <const char* kResource>
class EmbeddedPreset : public RetargetPreset {
 public:
  explicit EmbeddedPreset(const ConfigNode&) : source_(kResource) {}
  static Schema schema() { return Schema(); }
  const std::string& yaml() const override { return resources::get(source_); }
  const std::string& source() const override { return source_; }

 private:
  std::string source_;
};

constexpr char kBandai[] = "plugins/datasets/bvh/presets/bandai.yaml";
constexpr char kCmu[] = "plugins/datasets/bvh/presets/cmu.yaml";
using BandaiPreset = EmbeddedPreset<kBandai>;
using CmuPreset = EmbeddedPreset<kCmu>;

}  // namespace

EFFORT_REGISTER(RetargetPreset, "bandai", BandaiPreset,
                "Bandai Namco Research Motion Dataset 1/2 (cm, Y up) -> SMPL-22");
EFFORT_REGISTER(RetargetPreset, "cmu", CmuPreset, "CMU mocap BVH conversion (31 joints, Y up) -> SMPL-22");

}  // namespace effort
