// Running an outside tool and reading what it printed (framework/core/command_output.h): output
// and status apart, a time limit, a missing program, and an inherited ignored SIGCHLD that must
// not turn a failure into a success.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>

#include "framework/core/command_output.h"
#include "framework/core/error.h"

namespace effort {
namespace {

TEST(CommandOutput, OutputStatusTimeLimitAndAMissingProgram) {
  CommandOutput r = run_for_output({"sh", "-c", "echo out; echo err >&2; exit 3"});
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.err, "err\n");
  ASSERT_TRUE(WIFEXITED(r.status));
  EXPECT_EQ(WEXITSTATUS(r.status), 3);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(run_for_output({"true"}).ok());
  const auto t0 = std::chrono::steady_clock::now();
  r = run_for_output({"sleep", "20"}, 0.3);
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.ok());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_THROW(run_for_output({"no-such-program-anywhere"}), Error);
  EXPECT_EQ(find_program("no-such-program-anywhere"), "");
  EXPECT_NE(find_program("sh"), "");
}

TEST(CommandOutput, AnIgnoredSigchldDoesNotMakeAFailureLookLikeSuccess) {
  struct sigaction ignore {
  }, before{};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ::sigaction(SIGCHLD, &ignore, &before);
  const CommandOutput r = run_for_output({"sh", "-c", "exit 4"});
  struct sigaction now {};
  ::sigaction(SIGCHLD, nullptr, &now);
  ::sigaction(SIGCHLD, &before, nullptr);
  ASSERT_TRUE(WIFEXITED(r.status)) << r.status;
  EXPECT_EQ(WEXITSTATUS(r.status), 4);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(now.sa_handler, SIG_IGN) << "the caller's disposition is restored";
}

}  // namespace
}  // namespace effort
