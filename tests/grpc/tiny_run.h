#pragma once
// A tiny run trained once per test binary for the service tests (seconds, on the sample clips).
#include <string>

namespace effort::test {

const std::string& tiny_served_run();

}  // namespace effort::test
