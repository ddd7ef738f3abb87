// Once per plugin library: the SDK and LibTorch versions it is built against, which effort checks
// before any of its plugins registers.
#include "framework/core/plugin_library.h"

EFFORT_PLUGIN_LIBRARY();
