#pragma once
// Where the data shared beside the checkout lives (../shared: mocap clips, CLIP's vocabulary):
// $EFFORT_SHARED when set, else the folder configured at build time, so that defaults naming
// shared files work from any working directory.
#include <string>

namespace effort {

std::string shared_data_dir();

}  // namespace effort
