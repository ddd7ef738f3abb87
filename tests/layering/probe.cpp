// Compiled with one framework area's include path and -DEFFORT_PROBE_HEADER="framework/X/y.h"
// (tests/CMakeLists.txt): builds where X is that area or one below it, and fails where X is above.
#include EFFORT_PROBE_HEADER
