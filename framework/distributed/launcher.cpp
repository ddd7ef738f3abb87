#include "framework/distributed/launcher.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/log.h"
#include "framework/core/subprocess.h"

namespace effort {
namespace {

struct Child {
  int rank = 0;
  pid_t pid = -1;
  int out = -1, err = -1;
  std::string out_buf, err_buf;
  bool running = true;
  int status = 0;
};

void emit(int fd, int rank, std::string& buf, bool flush_all) {
  size_t start = 0;
  while (true) {
    size_t nl = buf.find('\n', start);
    if (nl == std::string::npos) break;
    std::string line = "[rank " + std::to_string(rank) + "] " + buf.substr(start, nl - start + 1);
    (void)!::write(fd, line.data(), line.size());
    start = nl + 1;
  }
  buf.erase(0, start);
  if (flush_all && !buf.empty()) {
    std::string line = "[rank " + std::to_string(rank) + "] " + buf + "\n";
    (void)!::write(fd, line.data(), line.size());
    buf.clear();
  }
}

}  // namespace

int launch_ranks(LaunchPlan plan) {
  DistSettings& s = plan.settings;
  // Survivors of a dead rank find out within the distributed timeout and report it themselves.
  plan.grace_s = std::max(plan.grace_s, s.timeout_s + 10);
  // One machine and no port given: rank 0 binds port 0 and says which port it got (a port probed
  // here and bound later could be taken by another job in between).
  std::string port_dir;
  const bool port_from_rank0 = s.store == "tcp" && s.master_port == 0;
  if (port_from_rank0) {
    s.master_addr = "127.0.0.1";
    char tmpl[] = "/tmp/effort-port-XXXXXX";
    if (!::mkdtemp(tmpl)) throw Error(ErrorCode::kIo, "/tmp", "cannot create a folder for the rendezvous port");
    port_dir = tmpl;
    s.store_port_file = port_dir + "/port";
  }
  std::string store_dir;
  if (s.store == "file" && s.store_file.empty()) {
    char tmpl[] = "/tmp/effort-store-XXXXXX";
    if (!::mkdtemp(tmpl)) throw Error(ErrorCode::kIo, "/tmp", "cannot create the FileStore folder");
    store_dir = tmpl;
    s.store_file = store_dir + "/store";
  }
  if (s.store == "file" && s.nnodes == 1) {
    // A FileStore must start empty; across machines the other nodes may already have written to
    // it, so there the path must be fresh.
    std::error_code ec;
    std::filesystem::remove(s.store_file, ec);
  }
  const int world = s.nproc * s.nnodes;
  log::info("launching ", s.nproc, " rank(s) of ", world, " on this machine (ranks ", s.node_rank * s.nproc, "..",
            s.node_rank * s.nproc + s.nproc - 1, "), ", plan.threads_per_rank, " torch thread(s) each, rendezvous ",
            s.store == "tcp" ? "TCPStore " + (port_from_rank0 ? s.master_addr + " on a port rank 0 binds" : s.master())
                             : "FileStore " + s.store_file);

  // A rank asked to stop has nothing to save (checkpoints are written at steps): 5 s after
  // SIGTERM it is killed.
  ChildSupervisor sup(std::chrono::seconds(5));
  std::vector<Child> kids(static_cast<size_t>(s.nproc));
  std::string no_port;  // why the other ranks were never started, if they were not
  // Waits for rank 0's port; false if rank 0 ended first (the loop below reports how).
  auto wait_for_port = [&]() -> bool {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(s.timeout_s);
    while (std::chrono::steady_clock::now() < until && !sup.stop_signal()) {
      std::error_code ec;
      if (std::filesystem::exists(s.store_port_file, ec)) {
        s.master_port = std::atoi(read_file(s.store_port_file).c_str());
        return s.master_port > 0;
      }
      if (sup.has_ended(kids[0].pid)) return false;
      ::usleep(20 * 1000);
    }
    return false;
  };
  for (int i = 0; i < s.nproc; ++i) {
    if (i == 1 && port_from_rank0 && !wait_for_port()) {
      for (int k = 1; k < s.nproc; ++k) {
        kids[static_cast<size_t>(k)].rank = s.node_rank * s.nproc + k;
        kids[static_cast<size_t>(k)].running = false;  // never started
      }
      // Rank 0 alone would wait its own timeout for ranks that will never come: stop it.
      if (!sup.stop_signal()) {
        no_port = "ranks 1.." + std::to_string(s.nproc - 1) +
                  " were not started: rank 0 gave no rendezvous port within " +
                  std::to_string(static_cast<int>(s.timeout_s)) + " s";
        sup.stop(kids[0].pid);
      }
      break;
    }
    Child& c = kids[static_cast<size_t>(i)];
    c.rank = s.node_rank * s.nproc + i;
    std::map<std::string, std::string> env = environment();
    for (const auto& [k, v] : plan.env) env[k] = v;
    env["RANK"] = std::to_string(c.rank);
    env["WORLD_SIZE"] = std::to_string(world);
    env["LOCAL_RANK"] = std::to_string(i);
    env["LOCAL_WORLD_SIZE"] = std::to_string(s.nproc);
    if (s.store == "tcp") {
      env["MASTER_ADDR"] = s.master_addr;
      env["MASTER_PORT"] = std::to_string(s.master_port);
    }
    if (port_from_rank0 && i == 0) env["EFFORT_STORE_PORT_FILE"] = s.store_port_file;
    env["EFFORT_STORE"] = s.store;
    if (s.store == "file") env["EFFORT_STORE_FILE"] = s.store_file;
    env["EFFORT_LAUNCHER"] = "1";
    env["EFFORT_TORCH_THREADS"] = std::to_string(plan.threads_per_rank);
    env["OMP_NUM_THREADS"] = std::to_string(plan.threads_per_rank);
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
      throw Error(ErrorCode::kIo, "launcher", std::string("pipe: ") + std::strerror(errno));
    }
    pid_t pid = -1;
    try {
      pid = sup.start({plan.argv, env, out[1], err[1]});
    } catch (...) {
      for (int fd : {out[0], out[1], err[0], err[1]}) ::close(fd);
      throw;
    }
    ::close(out[1]);
    ::close(err[1]);
    c.pid = pid;
    c.out = out[0];
    c.err = err[0];
  }

  using Clock = std::chrono::steady_clock;
  int first_failure = -1;
  Clock::time_point failed_at;
  bool termed = false;
  std::vector<std::string> notes;
  auto alive = [&] {
    for (auto& c : kids)
      if (c.running || c.out >= 0 || c.err >= 0) return true;
    return false;
  };
  while (alive()) {
    std::vector<pollfd> fds;
    std::vector<std::pair<Child*, bool>> owner;
    for (auto& c : kids) {
      if (c.out >= 0) {
        fds.push_back({c.out, POLLIN, 0});
        owner.push_back({&c, false});
      }
      if (c.err >= 0) {
        fds.push_back({c.err, POLLIN, 0});
        owner.push_back({&c, true});
      }
    }
    if (!fds.empty())
      ::poll(fds.data(), fds.size(), 100);
    else
      ::usleep(100 * 1000);
    for (size_t k = 0; k < fds.size(); ++k) {
      if (!(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Child& c = *owner[k].first;
      bool is_err = owner[k].second;
      char buf[65536];
      ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      std::string& b = is_err ? c.err_buf : c.out_buf;
      int target = is_err ? STDERR_FILENO : STDOUT_FILENO;
      if (n > 0) {
        b.append(buf, static_cast<size_t>(n));
        emit(target, c.rank, b, false);
      } else {
        emit(target, c.rank, b, true);
        ::close(fds[k].fd);
        (is_err ? c.err : c.out) = -1;
      }
    }
    for (const auto& e : sup.reap())
      for (auto& c : kids) {
        if (c.pid != e.pid || !c.running) continue;
        c.running = false;
        c.status = e.status;
        if (e.status != 0 && first_failure < 0 && !termed) {
          first_failure = c.rank;
          failed_at = Clock::now();
          notes.push_back("rank " + std::to_string(c.rank) + " " + describe_exit(e.status));
        }
      }
    auto now = Clock::now();
    bool any_running = false;
    for (auto& c : kids) any_running |= c.running;
    if (!any_running) continue;
    if (!termed &&
        (sup.stop_signal() || (first_failure >= 0 && now - failed_at > std::chrono::duration<double>(plan.grace_s)))) {
      std::vector<int> stopped;
      for (auto& c : kids)
        if (c.running) stopped.push_back(c.rank);
      sup.stop_all();
      std::string list;
      for (int r : stopped) list += (list.empty() ? "" : ", ") + std::to_string(r);
      if (sup.stop_signal())
        log::warn("launcher: ", strsignal(sup.stop_signal()), "; stopping ranks ", list);
      else
        log::warn("launcher: rank ", first_failure, " failed; stopping ranks ", list, " still running after ",
                  plan.grace_s, " s");
      termed = true;
    }
  }
  for (const std::string& dir : {store_dir, port_dir}) {
    std::error_code ec;
    if (!dir.empty()) std::filesystem::remove_all(dir, ec);
  }
  int code = 0;
  for (auto& c : kids)
    if (c.rank == first_failure) code = exit_code_of(c.status);
  if (!no_port.empty()) {
    notes.insert(notes.begin(), no_port);
    if (code == 0) code = 1;
  }
  if (first_failure < 0 && sup.stop_signal()) code = 128 + sup.stop_signal();
  if (first_failure < 0)
    for (auto& c : kids)
      if (c.status != 0 && code == 0) code = exit_code_of(c.status);
  for (auto& c : kids)
    if (c.status != 0 && c.rank != first_failure)
      notes.push_back("rank " + std::to_string(c.rank) + " " + describe_exit(c.status));
  if (code != 0)
    log::error(
        "launcher: ", notes.empty() ? std::string("stopped") : notes.front(), notes.size() > 1 ? " (then: " : "",
        [&] {
          std::string r;
          for (size_t i = 1; i < notes.size(); ++i) r += (i > 1 ? "; " : "") + notes[i];
          return r;
        }(),
        notes.size() > 1 ? ")" : "");
  return code == 0 ? 0 : (code > 255 ? 1 : code);
}

}  // namespace effort
