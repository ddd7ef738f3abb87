#include "framework/distributed/process_group.h"

#include "framework/distributed/route_address.h"

#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <future>
#include <mutex>
#include <thread>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/log.h"
#include "framework/distributed/gradient_buckets.h"

namespace effort {

using Clock = std::chrono::steady_clock;

namespace {

std::vector<uint8_t> bytes_of(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }
std::string string_of(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

std::string first_line(const std::string& s) {
  auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

bool is_loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1"; }

std::string join_numbers(const std::vector<int>& r) {
  std::string s;
  for (size_t i = 0; i < r.size(); ++i) s += (i ? (i + 1 == r.size() ? " and " : ", ") : "") + std::to_string(r[i]);
  return s;
}

/// "rank 3", "ranks 1 and 2"; across machines (`per_node` ranks on each, in order) with the
/// machines they ran on: "rank 3 (node 1)".
std::string join_ranks(const std::vector<int>& r, int per_node = 0) {
  std::string out = (r.size() > 1 ? "ranks " : "rank ") + join_numbers(r);
  if (per_node <= 0 || r.empty()) return out;
  std::vector<int> nodes;
  for (int k : r)
    if (std::find(nodes.begin(), nodes.end(), k / per_node) == nodes.end()) nodes.push_back(k / per_node);
  return out + (nodes.size() > 1 ? " (nodes " : " (node ") + join_numbers(nodes) + ")";
}

}  // namespace

struct DistGroup::Impl {
  DistSettings s;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
  /// The heartbeat's own state, shared with its thread: a thread left blocked on a lost store
  /// (detached when this rank fails) must outlive this object.
  struct Beat {
    c10::intrusive_ptr<c10d::Store> store;
    std::string key;
    std::mutex mu;
    std::condition_variable cv;
    bool stop = false;
  };
  std::shared_ptr<Beat> beating = std::make_shared<Beat>();
  std::thread beat;
  long seq = 0;
  double wait_s = 0;
  bool closed = false;

  std::chrono::milliseconds timeout() const { return std::chrono::milliseconds(static_cast<long>(s.timeout_s * 1000)); }
  /// How long the finding out of who stopped may take, after a collective timed out.
  static constexpr std::chrono::milliseconds kDiagnosis{2500};
  /// How long a failing rank spends telling the others (and rank 0 waits for them to read it).
  static constexpr std::chrono::milliseconds kNotice{1500};
  std::atomic<bool> store_lost{false};  // the diagnosis found the store out of reach
  /// The address the other machines reach this one by: the one it routes toward the master from,
  /// unless that is loopback (the master is this machine by a name resolving to 127.0.1.1, as
  /// Debian's /etc/hosts has it): then an interface's that is not.
  std::string address_for_peers() const {
    std::string here = local_address_toward(s.master_addr);
    if (here.empty() || is_loopback(here)) here = first_external_address();
    return here;
  }
  /// Ranks per machine where the job spans machines (messages name the node), else 0.
  int per_node() const { return s.world_size > s.local_world_size ? s.local_world_size : 0; }
  /// A collective waits this long for its peers: with the diagnosis and the notice after it, a
  /// rank that lost a peer ends within timeout_s (half of it at least, for a short timeout).
  std::chrono::milliseconds collective_timeout() const {
    return std::max(timeout() / 2, timeout() - kDiagnosis - kNotice);
  }
  static std::string beat_key(int r) { return "effort/beat/" + std::to_string(r); }

  explicit Impl(const DistSettings& settings) : s(settings) {
    // A peer that died leaves its sockets closed: writing to one must be an error Gloo reports
    // (and this rank names the dead peer), not SIGPIPE killing this rank too.
    ::signal(SIGPIPE, SIG_IGN);
    open_store();
    if (store->add("effort/rank/" + std::to_string(s.rank), 1) > 1)
      throw Error(ErrorCode::kInvalidArgument, "RANK",
                  "another process has already joined this job as rank " + std::to_string(s.rank));
    store->set("effort/world/" + std::to_string(s.rank), bytes_of(std::to_string(s.world_size)));
    beating->store = store;
    beating->key = beat_key(s.rank);
    beat = std::thread([b = beating] { heartbeat(*b); });
    try {
      std::vector<std::string> keys;
      for (int r = 0; r < s.world_size; ++r) keys.push_back("effort/world/" + std::to_string(r));
      wait_keys(keys, "the rendezvous", true);
      for (int r = 0; r < s.world_size; ++r) {
        std::string w = string_of(store->get(keys[r]));
        if (w != std::to_string(s.world_size))
          throw Error(ErrorCode::kInvalidArgument, "WORLD_SIZE",
                      "rank " + std::to_string(r) + " was started with WORLD_SIZE=" + w + ", this rank (" +
                          std::to_string(s.rank) + ") with " + std::to_string(s.world_size) +
                          ": start every rank with the same --nproc and --nnodes");
      }
      auto opts = c10d::ProcessGroupGloo::Options::create(collective_timeout());
      const char* iface = std::getenv("GLOO_SOCKET_IFNAME");
      // One machine (every rank local, or a loopback master): Gloo over loopback.
      if (s.world_size == s.local_world_size || (s.store == "tcp" && is_loopback(s.master_addr)))
        opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
      else if (iface && *iface)
        opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(iface));
      else if (const std::string here = address_for_peers(); !here.empty())
        opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(here));
      else
        opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
      try {
        pg = c10::make_intrusive<c10d::ProcessGroupGloo>(c10::make_intrusive<c10d::PrefixStore>("gloo", store), s.rank,
                                                         s.world_size, opts);
      } catch (const std::exception& e) {
        fail("connecting to the other ranks", e.what());
      }
    } catch (...) {
      stop_heartbeat();
      throw;
    }
    if (s.rank == 0 && s.announce)
      log::info("distributed: ", s.world_size, " ranks over Gloo, rendezvous ",
                s.store == "tcp" ? "TCPStore " + s.master() : "FileStore " + s.store_file);
  }

  ~Impl() {
    if (!closed && store) {
      // Leaving without close() means this rank failed: tell the others, who may be waiting on
      // the store, so that they stop at once and name it; rank 0 hosts the store and gives them
      // a moment to read it. Told within kNotice: across machines the store may be out of reach,
      // and its calls (and Gloo's) then wait on TCP for minutes.
      auto told = std::make_shared<std::promise<void>>();
      auto done = told->get_future();
      if (!store_lost)
        std::thread([told, store = store, rank = s.rank] {
          try {
            store->set("effort/failed", bytes_of(std::to_string(rank)));
          } catch (const std::exception&) {}
          told->set_value();
        }).detach();
      if (store_lost || done.wait_for(kNotice) != std::future_status::ready) {
        // Out of reach: what still waits on the network is left to the process's exit, so that
        // the error is reported now rather than when TCP gives up.
        {
          std::lock_guard<std::mutex> l(beating->mu);
          beating->stop = true;
        }
        beating->cv.notify_all();
        if (beat.joinable()) beat.detach();
        (void)pg.release();
        (void)store.release();
        return;
      }
      if (s.rank == 0 && s.store == "tcp") std::this_thread::sleep_for(kNotice);
    }
    stop_heartbeat();
    pg.reset();
    store.reset();
  }

  void stop_heartbeat() {
    {
      std::lock_guard<std::mutex> l(beating->mu);
      beating->stop = true;
    }
    beating->cv.notify_all();
    if (beat.joinable()) beat.join();
  }

  void open_store() {
    if (s.store == "file") {
      try {
        store = c10::make_intrusive<c10d::FileStore>(s.store_file, s.world_size);
        store->setTimeout(timeout());
      } catch (const std::exception& e) {
        throw Error(ErrorCode::kIo, s.store_file, std::string("cannot open the FileStore: ") + first_line(e.what()));
      }
      return;
    }
    c10d::TCPStoreOptions o;
    o.port = static_cast<uint16_t>(s.master_port);
    o.isServer = s.rank == 0;
    o.numWorkers = s.world_size;
    o.waitWorkers = false;  // the join below waits, and says who is missing
    o.timeout = timeout();
    try {
      auto tcp = c10::make_intrusive<c10d::TCPStore>(s.master_addr, o);
      if (s.rank == 0 && !s.store_port_file.empty()) {
        // Bound to port 0: the OS chose a free port, which the launcher hands to the other ranks.
        s.master_port = tcp->getPort();
        write_file_atomic(s.store_port_file, std::to_string(s.master_port) + "\n");
      }
      store = tcp;
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      if (s.rank == 0)
        throw Error(ErrorCode::kIo, "--master " + s.master(),
                    "rank 0 cannot host the rendezvous there (" + first_line(e.what()) +
                        "); is the port in use by another job? choose another with --master HOST:PORT");
      throw Error(ErrorCode::kIo, "--master " + s.master(),
                  "cannot reach the rendezvous within " + std::to_string(static_cast<int>(s.timeout_s)) + " s (" +
                      first_line(e.what()) + "); is rank 0 running, and is MASTER_ADDR/--master its address?");
    }
  }

  static void heartbeat(Beat& b) {
    // A separate counter per rank; a rank whose counter stops has died or hangs.
    while (true) {
      try {
        b.store->add(b.key, 1);
      } catch (const std::exception&) {
        // The store's host has gone; the main thread finds out and reports it.
      }
      std::unique_lock<std::mutex> l(b.mu);
      if (b.cv.wait_for(l, std::chrono::seconds(1), [&b] { return b.stop; })) return;
    }
  }

  /// Ranks whose heartbeat did not move for `window`.
  static std::vector<int> silent_ranks(const c10::intrusive_ptr<c10d::Store>& store, int world, int me,
                                       std::chrono::milliseconds window) {
    std::vector<int64_t> before(world);
    for (int r = 0; r < world; ++r) before[r] = store->add(beat_key(r), 0);
    std::this_thread::sleep_for(window);
    std::vector<int> silent;
    for (int r = 0; r < world; ++r)
      if (r != me && store->add(beat_key(r), 0) == before[r]) silent.push_back(r);
    return silent;
  }

  [[noreturn]] void fail(const std::string& op, const std::string& detail) {
    // Who stopped, asked of the store within kDiagnosis: across machines a lost link leaves store
    // calls waiting on TCP retransmission, so the asking runs on its own thread and an answer that
    // does not come is itself the answer (the store's host is out of reach).
    auto answer = std::make_shared<std::promise<std::string>>();
    auto asked = answer->get_future();
    std::thread([answer, store = store, world = s.world_size, me = s.rank, per_node = per_node()] {
      try {
        // No timeout is set here: the store is in use on other threads, and this wait is bounded
        // by the caller's.
        auto silent = silent_ranks(store, world, me, std::chrono::milliseconds(1500));
        answer->set_value(silent.empty() ? "" : join_ranks(silent, per_node) + " stopped (no heartbeat for 1.5 s)");
      } catch (const std::exception&) {
        answer->set_value("?");
      }
    }).detach();
    std::string who = asked.wait_for(kDiagnosis) == std::future_status::ready ? asked.get() : "?";
    if (who == "?") {
      store_lost = true;
      who = s.store == "tcp" && s.rank != 0
                ? join_ranks({0}, per_node()) + " stopped (the rendezvous store it hosts at " + s.master() +
                      " does not answer)"
                : "";
    }
    if (who.empty()) who = "a peer rank failed or timed out";
    throw Error(ErrorCode::kIo, "rank " + std::to_string(s.rank),
                op + " failed: " + who + " [" + first_line(detail) + "]");
  }

  /// Waits until every key exists, for as long as every rank's heartbeat moves.
  void wait_keys(const std::vector<std::string>& keys, const std::string& what, bool joining = false) {
    std::vector<int64_t> last(s.world_size, -1);
    std::vector<Clock::time_point> moved(s.world_size, Clock::now());
    auto next_check = Clock::now();
    // A rank whose heartbeat goes on but which never arrives (a main thread stuck in I/O) is
    // waited for this long at most; rank 0's own preparation of the run folder fits well within.
    const auto deadline = Clock::now() + std::max(timeout(), std::chrono::milliseconds(1800 * 1000));
    auto poll = std::chrono::milliseconds(2);
    try {
      while (!store->check(keys)) {
        std::this_thread::sleep_for(poll);
        poll = std::min(poll * 2, std::chrono::milliseconds(50));
        if (Clock::now() < next_check) continue;
        next_check = Clock::now() + std::chrono::seconds(1);
        // A rank that failed after arriving does not fail this wait.
        if (store->check({"effort/failed"}) && !store->check(keys))
          throw Error(
              ErrorCode::kIo, "rank " + std::to_string(s.rank),
              what + " failed: rank " + string_of(store->get("effort/failed")) + " failed (its own error says why)");
        if (Clock::now() > deadline) {
          std::vector<int> missing;
          for (const auto& k : keys)
            if (!store->check({k})) missing.push_back(std::stoi(k.substr(k.rfind('/') + 1)));
          throw Error(ErrorCode::kIo, "rank " + std::to_string(s.rank),
                      what + " failed: " + join_ranks(missing) + " did not arrive within " +
                          std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                                             std::max(timeout(), std::chrono::milliseconds(1800 * 1000)))
                                             .count()) +
                          " s although still running");
        }
        std::vector<int> silent;
        for (int r = 0; r < s.world_size; ++r) {
          int64_t b = store->add(beat_key(r), 0);
          if (b != last[r]) {
            last[r] = b;
            moved[r] = Clock::now();
          } else if (Clock::now() - moved[r] > timeout()) {
            silent.push_back(r);
          }
        }
        if (silent.empty()) continue;
        if (joining) {
          int present = 0;
          for (const auto& k : keys) present += store->check({k}) ? 1 : 0;
          throw Error(ErrorCode::kIo, "rendezvous",
                      "only " + std::to_string(present) + " of WORLD_SIZE=" + std::to_string(s.world_size) +
                          " ranks joined within " + std::to_string(static_cast<int>(s.timeout_s)) + " s (missing: " +
                          join_ranks(silent) + "); check WORLD_SIZE, --nproc and --nnodes on every machine");
        }
        throw Error(ErrorCode::kIo, "rank " + std::to_string(s.rank),
                    what + " failed: " + join_ranks(silent, per_node()) + " stopped (no heartbeat for " +
                        std::to_string(static_cast<int>(s.timeout_s)) + " s)");
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      if (s.store == "tcp" && s.rank != 0)
        throw Error(ErrorCode::kIo, "rank " + std::to_string(s.rank),
                    what + " failed: " + join_ranks({0}, per_node()) + " stopped (the rendezvous store it hosts at " +
                        s.master() + " does not answer) [" + first_line(e.what()) + "]");
      throw Error(ErrorCode::kIo, "rank " + std::to_string(s.rank), what + " failed: " + first_line(e.what()));
    }
  }

  void store_barrier(const std::string& what) {
    std::string gen = "effort/barrier/" + std::to_string(seq++) + "/";
    store->set(gen + std::to_string(s.rank), bytes_of("1"));
    std::vector<std::string> keys;
    for (int r = 0; r < s.world_size; ++r) keys.push_back(gen + std::to_string(r));
    wait_keys(keys, what);
  }

  void run(const std::string& op, const std::function<c10::intrusive_ptr<c10d::Work>()>& start) {
    try {
      start()->wait(collective_timeout());
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      fail(op, e.what());
    }
  }
};

DistGroup::DistGroup(const DistSettings& settings) : impl_(std::make_unique<Impl>(settings)) {}
DistGroup::~DistGroup() = default;
int DistGroup::rank() const { return impl_->s.rank; }
int DistGroup::world() const { return impl_->s.world_size; }

void DistGroup::broadcast(torch::nn::Module& module) {
  impl_->store_barrier("broadcast of the parameters");
  std::map<c10::ScalarType, std::vector<torch::Tensor>> by_type;
  for (auto& p : module.named_parameters(true)) by_type[p.value().scalar_type()].push_back(p.value());
  for (auto& b : module.named_buffers(true)) by_type[b.value().scalar_type()].push_back(b.value());
  torch::NoGradGuard ng;
  for (auto& [type, tensors] : by_type) {
    std::vector<torch::Tensor> flat_parts;
    for (auto& t : tensors) flat_parts.push_back(t.reshape(-1));
    std::vector<torch::Tensor> flat{torch::cat(flat_parts)};
    impl_->run("broadcast of the parameters", [&] { return impl_->pg->broadcast(flat); });
    int64_t off = 0;
    for (auto& t : tensors) {
      t.copy_(flat[0].narrow(0, off, t.numel()).view(t.sizes()));
      off += t.numel();
    }
  }
}

std::unique_ptr<GradientSync> DistGroup::attach(const std::vector<torch::Tensor>& params) {
  auto on_error = [this](const std::string& op, const std::string& detail) { impl_->fail(op, detail); };
  return std::make_unique<GradientBuckets>(*impl_->pg, params, static_cast<size_t>(impl_->s.bucket_mb * 1024 * 1024),
                                           on_error, impl_->wait_s, impl_->collective_timeout());
}

void DistGroup::sum(std::vector<double>& values) {
  if (values.empty()) return;
  std::vector<torch::Tensor> t{torch::tensor(values, torch::kFloat64)};
  impl_->run("sum of the losses", [&] { return impl_->pg->allreduce(t); });
  auto a = t[0].accessor<double, 1>();
  for (size_t i = 0; i < values.size(); ++i) values[i] = a[static_cast<int64_t>(i)];
}

void DistGroup::barrier() { impl_->store_barrier("waiting for the other ranks"); }

void DistGroup::check_same(const std::string& what, const std::string& value) {
  std::string gen = "effort/same/" + std::to_string(impl_->seq++) + "/";
  impl_->store->set(gen + std::to_string(rank()), bytes_of(digest_hex(value)));
  std::vector<std::string> keys;
  for (int r = 0; r < world(); ++r) keys.push_back(gen + std::to_string(r));
  impl_->wait_keys(keys, "comparing " + what);
  std::string ref = string_of(impl_->store->get(keys[0]));
  std::vector<int> differ;
  for (int r = 1; r < world(); ++r)
    if (string_of(impl_->store->get(keys[r])) != ref) differ.push_back(r);
  // Every rank has read every digest before any of them fails (rank 0 takes the store with it).
  impl_->store_barrier("comparing " + what);
  if (!differ.empty())
    throw Error(ErrorCode::kConfig, "rank " + std::to_string(rank()),
                what + " differs between ranks: " + join_ranks(differ) +
                    " disagree with rank 0; start every rank with the same experiment file, overrides and data");
}

std::string DistGroup::share(const std::string& bytes) {
  impl_->store_barrier("sharing rank 0's files");
  std::vector<torch::Tensor> len{torch::tensor({static_cast<int64_t>(rank() == 0 ? bytes.size() : 0)}, torch::kInt64)};
  impl_->run("sharing rank 0's files", [&] { return impl_->pg->broadcast(len); });
  const int64_t n = len[0].item<int64_t>();
  if (n == 0) return "";
  std::vector<torch::Tensor> data{rank() == 0
                                      ? torch::from_blob(const_cast<char*>(bytes.data()), {n}, torch::kUInt8).clone()
                                      : torch::empty({n}, torch::kUInt8)};
  impl_->run("sharing rank 0's files", [&] { return impl_->pg->broadcast(data); });
  return std::string(reinterpret_cast<const char*>(data[0].data_ptr<uint8_t>()), static_cast<size_t>(n));
}

double DistGroup::take_wait_seconds() {
  double w = impl_->wait_s;
  impl_->wait_s = 0;
  return w;
}

void DistGroup::close() {
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->store_barrier("the end of training");
  // Rank 0 hosts the TCPStore: it leaves only once every other rank has stopped using it.
  if (rank() != 0) {
    impl_->store->set("effort/left/" + std::to_string(rank()), bytes_of("1"));
  } else {
    std::vector<std::string> keys;
    for (int r = 1; r < world(); ++r) keys.push_back("effort/left/" + std::to_string(r));
    impl_->wait_keys(keys, "the end of training");
  }
}

}  // namespace effort
