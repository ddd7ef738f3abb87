// The one child-process supervisor (framework/core/subprocess.h) that the distributed launcher
// and the sweep both run their children under: its stop (TERM, then KILL after the grace), its
// reaping with an inherited ignored SIGCHLD, and the stop signals it catches and then restores.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "framework/core/error.h"
#include "framework/core/subprocess.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using Clock = std::chrono::steady_clock;

ChildSpec shell(const std::string& script) { return {{"/bin/sh", "-c", script}, environment()}; }

/// Reaps until `pid` ends (or `limit` passes: a test failure); returns its wait status.
int wait_for(ChildSupervisor& sup, pid_t pid, std::chrono::milliseconds limit) {
  const auto until = Clock::now() + limit;
  while (Clock::now() < until) {
    for (const auto& e : sup.reap())
      if (e.pid == pid) return e.status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "child " << pid << " still running after " << limit.count() << " ms";
  return -1;
}

TEST(ChildSupervisor, AStopIsTermThenKillAfterTheGrace) {
  ChildSupervisor sup(std::chrono::milliseconds(600));
  test::TempDir d;
  const pid_t polite = sup.start(shell("exec sleep 30"));
  // A child that ignores SIGTERM: only the SIGKILL ends it. It says when the trap is set.
  const pid_t stubborn = sup.start(shell("trap '' TERM; touch " + (d / "ready") + "; while :; do sleep 0.05; done"));
  for (int i = 0; i < 500 && !std::filesystem::exists(d / "ready"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(std::filesystem::exists(d / "ready"));
  EXPECT_EQ(sup.running(), 2u);
  const auto t0 = Clock::now();
  sup.stop_all();
  const int polite_status = wait_for(sup, polite, std::chrono::milliseconds(3000));
  EXPECT_TRUE(WIFSIGNALED(polite_status) && WTERMSIG(polite_status) == SIGTERM) << describe_exit(polite_status);
  EXPECT_LT(Clock::now() - t0, std::chrono::milliseconds(1500));
  const int stubborn_status = wait_for(sup, stubborn, std::chrono::milliseconds(5000));
  const auto took = Clock::now() - t0;
  EXPECT_TRUE(WIFSIGNALED(stubborn_status) && WTERMSIG(stubborn_status) == SIGKILL) << describe_exit(stubborn_status);
  EXPECT_GE(took, std::chrono::milliseconds(600));   // not before the grace
  EXPECT_LT(took, std::chrono::milliseconds(3000));  // and soon after it
  EXPECT_EQ(sup.running(), 0u);
  EXPECT_EQ(describe_exit(stubborn_status), "was killed by signal 9 (Killed)");
  // A stop sent the moment a child is started (before it has exec'd) is not lost: signals are
  // blocked across the fork, so the SIGTERM ends it, not the SIGKILL a grace later.
  const pid_t early = sup.start(shell("exec sleep 30"));
  sup.stop(early);
  const int early_status = wait_for(sup, early, std::chrono::milliseconds(3000));
  EXPECT_TRUE(WIFSIGNALED(early_status) && WTERMSIG(early_status) == SIGTERM) << describe_exit(early_status);
  EXPECT_EQ(exit_code_of(stubborn_status), 137);
}

TEST(ChildSupervisor, ReapsItsChildrenUnderAnInheritedIgnoredSigchld) {
  struct sigaction ign {
  }, before{};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGCHLD, &ign, &before);
  {
    ChildSupervisor sup(std::chrono::seconds(1));
    const pid_t pid = sup.start(shell("exit 3"));
    const int st = wait_for(sup, pid, std::chrono::milliseconds(5000));
    // Under SIG_IGN the kernel would have reaped it and waitpid failed: its status would be lost.
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 3) << describe_exit(st);
  }
  struct sigaction now {};
  sigaction(SIGCHLD, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_IGN);  // restored
  sigaction(SIGCHLD, &before, nullptr);
}

TEST(ChildSupervisor, CatchesStopSignalsWhileItLivesAndStopsItsChildrenWhenItEnds) {
  struct sigaction before {};
  sigaction(SIGTERM, nullptr, &before);
  pid_t pid = -1;
  {
    ChildSupervisor sup(std::chrono::seconds(5));
    EXPECT_EQ(sup.stop_signal(), 0);
    pid = sup.start(shell("exec sleep 30"));
    ::raise(SIGTERM);  // caught: this process goes on
    EXPECT_EQ(sup.stop_signal(), SIGTERM);
    EXPECT_FALSE(sup.has_ended(pid));
    EXPECT_THROW(ChildSupervisor second(std::chrono::seconds(1)), Error);  // one at a time
  }
  // The destructor stopped and reaped the child: it is no longer ours to wait for.
  EXPECT_EQ(::waitpid(pid, nullptr, WNOHANG), -1);
  struct sigaction after {};
  sigaction(SIGTERM, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
  ChildSupervisor next(std::chrono::seconds(1));
  EXPECT_EQ(next.stop_signal(), 0);  // a new one starts with no stop
}

}  // namespace
}  // namespace effort
