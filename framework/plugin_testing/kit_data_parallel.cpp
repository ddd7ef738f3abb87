// The conformance kit's data-parallel check: one step's gradients on two Gloo ranks (two threads
// of this process, a FileStore between them) against one process on the whole batch. It catches
// what the rows check cannot: a loss that does not divide by the whole batch (BatchTotals), state
// the broadcast does not carry, a parameter whose gradient the bucketed all-reduce misses.
#include <exception>
#include <map>
#include <mutex>
#include <thread>

#include "framework/distributed/process_group.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort::kit {
namespace {

using Gradients = std::map<std::string, torch::Tensor>;

Gradients gradients_of(torch::nn::Module& m) {
  Gradients g;
  for (const auto& p : m.named_parameters())
    if (p.value().requires_grad())
      g[p.key()] = p.value().grad().defined() ? p.value().grad().clone() : torch::zeros_like(p.value());
  return g;
}

}  // namespace

void check_data_parallel(const ParallelCase& c, Failures& out) {
  const int64_t half = c.rows / 2;
  auto whole = c.build(1);
  bool trainable = false;
  for (const auto& p : whole->parameters()) trainable = trainable || p.requires_grad();
  if (!trainable) return;
  // In eval mode: what a plugin draws while training (condition dropout, sampled latents) is drawn
  // per row, which no split of the batch repeats; the gradients flow all the same.
  whole->eval();
  c.loss(*whole, 0, c.rows).backward();
  const Gradients want = gradients_of(*whole);

  // Rank 0 is the one process's module; rank 1 starts from other weights, so the broadcast has to
  // bring rank 0's.
  whole->zero_grad();
  std::shared_ptr<torch::nn::Module> ranks[2] = {whole, c.build(2)};
  Gradients got[2];
  std::exception_ptr failed[2];
  ScratchDir scratch("data-parallel");
  // Forward and backward one rank at a time (the all-reduces they start run on Gloo's threads and
  // meet in finish()), so that nothing the plugin draws from torch's one generator interleaves.
  std::mutex one_at_a_time;
  auto rank_step = [&](int r) {
    try {
      DistSettings s;
      s.rank = s.local_rank = r;
      s.world_size = s.local_world_size = 2;
      s.rank_process = true;
      s.store = "file";
      s.store_file = scratch.path + "/store";
      s.timeout_s = 60;
      s.announce = false;
      DistGroup group(s);
      torch::nn::Module& m = *ranks[r];
      group.broadcast(m);
      std::vector<torch::Tensor> params;
      for (auto& p : m.parameters())
        if (p.requires_grad()) params.push_back(p);
      auto sync = group.attach(params);
      m.eval();
      {
        std::lock_guard<std::mutex> lock(one_at_a_time);
        c.loss(m, r * half, half).backward();
      }
      sync->finish();
      got[r] = gradients_of(m);
      group.close();
    } catch (...) {
      failed[r] = std::current_exception();
    }
  };
  std::thread other(rank_step, 1);
  rank_step(0);
  other.join();
  for (const auto& f : failed)
    if (f) std::rethrow_exception(f);

  for (int r = 0; r < 2; ++r)
    for (const auto& [name, g] : want) {
      auto it = got[r].find(name);
      if (it == got[r].end()) {
        out.push_back({"data_parallel", "parameter '" + name + "' is missing on rank " + std::to_string(r)});
        return;
      }
      const double scale = g.abs().max().item<double>(), d = max_difference(it->second, g);
      if (d > 1e-5 * (1 + scale)) {
        out.push_back({"data_parallel", "after a step on 2 ranks, rank " + std::to_string(r) + "'s gradient of '" +
                                            name + "' is off one process's by " + number_text(d) + " (largest " +
                                            number_text(scale) +
                                            "): a loss not divided by the whole batch, or state the broadcast "
                                            "does not carry?"});
        return;
      }
    }
}

}  // namespace effort::kit
