// The `data:` section of an experiment: one dataset plugin.
#include "framework/core/schema.h"

namespace effort {
namespace {
Field data_section() {
  Field f{"data", FieldType::kPlugin, "the motion dataset (a `dataset` plugin)"};
  f.plugin_kind = "dataset";
  f.default_value = YAML::Node("humanml3d");
  return f;
}
}  // namespace
EFFORT_EXPERIMENT_SECTION(data_section());
}  // namespace effort
