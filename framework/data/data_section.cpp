// The `data:` section of an experiment: one dataset plugin.
#include "framework/core/schema.h"

namespace effort {
EFFORT_EXPERIMENT_SECTION(plugin_field("data", "dataset", "humanml3d", "the motion dataset (a `dataset` plugin)"));
}  // namespace effort
