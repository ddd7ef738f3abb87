#include "tests/test_support.h"

#include "framework/core/malloc_tuning.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>

namespace effort::test {

namespace {
// The test binaries train small models too: same malloc settings as the effort binary.
[[maybe_unused]] const bool kMallocTuned = (keep_tensor_memory_in_process(), true);
}  // namespace


int run_cli(const std::string& args, std::string* output) { return run_command(std::string(EFFORT_BINARY) + " " + args, output); }

int run_command(const std::string& command, std::string* output) {
  std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  int status = pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace effort::test
