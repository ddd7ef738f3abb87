#pragma once
// Text files compiled into the binary (skeleton definitions, retarget presets), looked up by
// their path in the source tree, e.g. "framework/motion/skeletons/smpl22.yaml".
#include <string>
#include <vector>

namespace effort::resources {

bool add(const std::string& name, const char* content);
/// Throws effort::Error (kNotFound) listing the known resources.
const std::string& get(const std::string& name);
bool has(const std::string& name);
std::vector<std::string> names();

}  // namespace effort::resources
