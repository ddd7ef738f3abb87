#include "framework/data/dataset.h"

#include "framework/core/config_node.h"
#include "framework/core/registry.h"

namespace effort {

std::unique_ptr<Dataset> open_split(const Config& config, const std::string& split, const std::string& who) {
  Config c = config;
  c.set("data.split", YAML::Node(split), Source{who});
  return Registry<Dataset>::instance().create(ConfigNode(c, "data"));
}

}  // namespace effort
