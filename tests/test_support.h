#pragma once
// Helpers shared by the tests: paths of the shared data, temporary folders, running the CLI.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace effort::test {

inline std::string shared() {
  const char* env = std::getenv("EFFORT_SHARED");
  return env ? env : EFFORT_SHARED_DIR;
}
inline std::string samples() { return shared() + "/data/bandai-namco/samples"; }
inline std::string hml_sample() { return shared() + "/data/humanml3d-sample"; }

/// Under CI (CI=true) a missing prerequisite must fail the suite rather than shrink it.
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

/// A fresh temporary folder removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "effort_test_XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Captures what this process writes to stderr (the logging path) while it lives.
class CaptureStderr {
 public:
  CaptureStderr();
  ~CaptureStderr();
  /// Everything written so far (capture goes on).
  std::string text() const;

 private:
  TempDir dir_;
  int saved_ = -1;
};

/// Runs the effort CLI; returns its exit code, with stdout+stderr in `output`.
int run_cli(const std::string& args, std::string* output = nullptr);

/// Runs a shell command line; returns its exit code, with stdout+stderr in `output`.
int run_command(const std::string& command, std::string* output = nullptr);

void write_text(const std::string& path, const std::string& text);

/// The service's log line of the first request of `rpc` with `status` in `log` ("" if none).
std::string log_line(const std::string& log, const std::string& rpc, const std::string& status);
/// The number after ` key=` in a log line (-1 if absent).
long field(const std::string& line, const std::string& key);

/// `n` distinct loopback ports that were free a moment ago, all bound at once so that none repeats
/// (the kernel's choice, so never one another test's server holds); a test failure if none is
/// left. Only where a port must be named up front (a config file, `--master HOST:PORT`): servers
/// the test starts itself bind port 0.
std::vector<int> free_ports(int n);

/// The sample clips prepared by `effort data prepare` once per test binary (a folder that lives
/// until the binary exits); a test failure if preparing fails.
const std::string& prepared_sample_data();

}  // namespace effort::test

#include <gtest/gtest.h>

#include "framework/core/error.h"

namespace effort::test {

/// The message of the effort::Error that `f` throws; a test failure if it throws none.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const effort::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an effort::Error";
  return "";
}

}  // namespace effort::test
