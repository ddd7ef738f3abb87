#pragma once
// Where the data shared beside the checkout lives (../shared: mocap clips, CLIP's vocabulary):
// $EFFORT_SHARED when set; else the nearest `shared` (holding data/) in a folder above the
// program, which is the one beside the checkout for a build folder inside it, found from the
// program's own path so that defaults naming shared files work from any working directory and no
// build-time path is baked in; else ../shared from the working directory.
#include <string>

namespace effort {

std::string shared_data_dir();

/// A folder the program ships beside itself: PROGRAM_DIR/NAME in a build tree, else
/// PROGRAM_DIR/../share/effort/NAME (as `cmake --install` lays it out); "" where neither exists.
std::string program_resource_dir(const std::string& name);

}  // namespace effort
