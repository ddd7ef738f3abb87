#include "framework/train/trainer.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/seeding.h"
#include "framework/motion/npy.h"
#include "framework/run/checkpoint_files.h"
#include "framework/run/checkpoint_store.h"

namespace fs = std::filesystem;

namespace effort {

Schema train_stage_schema(long steps, double lr) {
  Schema s;
  s.integer("steps", steps, 1, 100000000, "optimiser steps")
      .integer("batch_size", 32, 1, 4096, "motions per step")
      .number("lr", lr, 1e-8, 1, "peak learning rate (AdamW)")
      .number("beta1", 0.9, 0, 0.999999, "AdamW beta1")
      .number("beta2", 0.99, 0, 0.999999, "AdamW beta2")
      .number("weight_decay", 1e-6, 0, 1, "AdamW weight decay")
      .integer("warmup", 100, 0, 100000000, "linear warm-up steps")
      .number("decay_factor", 0.1, 0, 1, "learning-rate factor at each decay_at step")
      .number("grad_clip", 1.0, 0, 1e6, "gradient norm clip (0 = off)")
      .integer("checkpoint_every", 500, 1, 100000000, "steps between checkpoints")
      .integer("val_every", 250, 1, 100000000, "steps between validation passes")
      .integer("log_every", 50, 1, 100000000, "steps between log lines")
      .integer("keep_last", 2, 1, 1000, "checkpoints kept besides the best");
  Field decay{"decay_at", FieldType::kList, "steps at which the learning rate is multiplied by decay_factor"};
  decay.element = FieldType::kInt;
  decay.default_value = YAML::Node(std::vector<long>{});
  s.add(decay);
  return s;
}

TrainSettings TrainSettings::from(const ConfigNode& n) {
  TrainSettings s;
  s.steps = n.get_int("steps");
  s.batch_size = static_cast<int>(n.get_int("batch_size"));
  s.lr = n.get_double("lr");
  s.beta1 = n.get_double("beta1");
  s.beta2 = n.get_double("beta2");
  s.weight_decay = n.get_double("weight_decay");
  s.warmup = n.get_int("warmup");
  s.decay_factor = n.get_double("decay_factor");
  s.grad_clip = n.get_double("grad_clip");
  s.checkpoint_every = n.get_int("checkpoint_every");
  s.val_every = n.get_int("val_every");
  s.log_every = n.get_int("log_every");
  s.keep_last = static_cast<int>(n.get_int("keep_last"));
  for (double d : n.get_doubles("decay_at")) s.decay_at.push_back(static_cast<long>(d));
  return s;
}

double TrainSettings::lr_at(long step) const {
  double f = warmup > 0 ? std::min(1.0, static_cast<double>(step + 1) / warmup) : 1.0;
  for (long d : decay_at)
    if (step >= d) f *= decay_factor;
  return lr * f;
}

TrainSync& single_process() {
  static TrainSync one;
  return one;
}

Trainer::Trainer(std::string dir, std::string label, TrainSettings s, torch::nn::Module& module, TrainSync& sync)
    : dir_(std::move(dir)), label_(std::move(label)), s_(std::move(s)), module_(module), sync_(sync), store_(dir_) {
  if (sync_.writer()) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) throw Error(ErrorCode::kIo, dir_, "cannot create run folder: " + ec.message());
  }
  torch::optim::AdamWOptions o(s_.lr);
  o.betas({s_.beta1, s_.beta2});
  o.weight_decay(s_.weight_decay);
  std::vector<torch::Tensor> params;
  for (auto& p : module_.parameters())
    if (p.requires_grad()) params.push_back(p);
  if (params.empty()) throw Error(ErrorCode::kInternal, "", label_ + ": nothing to train");
  opt_ = std::make_unique<torch::optim::AdamW>(params, o);
  grad_sync_ = sync_.attach(params);
}

void Trainer::set_extra_state(std::function<std::string()> get, std::function<void(const std::string&)> set) {
  get_extra_ = std::move(get);
  set_extra_ = std::move(set);
}

void Trainer::save_checkpoint(double val) {
  const bool best = val < best_val_;
  if (best) best_val_ = val;
  store_.save({step_, val, best_val_, get_extra_ ? get_extra_() : std::string()}, best, s_.keep_last,
              [&](const std::string& folder) {
                torch::serialize::OutputArchive m;
                module_.save(m);
                m.save_to(folder + "/model.pt");
                torch::serialize::OutputArchive o;
                opt_->save(o);
                o.save_to(folder + "/optimizer.pt");
              });
}

void Trainer::restore(const std::string& ckpt) {
  // Rank 0 alone reads (and checked) the files; every rank loads those same bytes, so no rank
  // can pick up a checkpoint that rank 0 is rewriting.
  std::string model = sync_.share(sync_.writer() ? read_file(ckpt + "/model.pt") : "");
  std::string optim = sync_.share(sync_.writer() ? read_file(ckpt + "/optimizer.pt") : "");
  std::string state = sync_.share(sync_.writer() ? read_file(ckpt + "/state.yaml") : "");
  load_module_checked(module_, model, ckpt + "/model.pt");
  try {
    torch::serialize::InputArchive o;
    o.load_from(optim.data(), optim.size());
    opt_->load(o);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kInvalidArgument, ckpt + "/optimizer.pt",
                std::string("cannot resume from it: ") + e.what_without_backtrace());
  }
  const CheckpointState st = CheckpointStore::parse_state(state, ckpt + "/state.yaml");
  step_ = st.step;
  best_val_ = st.best_val_loss;
  if (set_extra_ && !st.extra.empty()) set_extra_(st.extra);
  if (sync_.writer()) log::info(label_, ": resumed from ", ckpt, " at step ", step_);
}

void Trainer::run(const StepFn& step_fn, const ValFn& validate, bool resume) {
  if (resume) {
    std::string ck = sync_.share(sync_.writer() ? CheckpointStore::newest_complete(dir_) : "");
    if (!ck.empty()) restore(ck);
  }
  sync_.broadcast(module_);
  std::ofstream metrics;
  if (sync_.writer()) metrics.open(dir_ + "/metrics.jsonl", std::ios::app);
  module_.train();
  std::unique_ptr<Progress> progress;
  if (sync_.writer()) {
    progress = std::make_unique<Progress>(label_, s_.steps, "steps");
    progress->rebase(step_);
  }
  double loss_acc = 0, wait_acc = 0;
  long loss_n = 0, samples = 0;
  auto t_log = std::chrono::steady_clock::now();
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  bool first_step = true;
  while (step_ < s_.steps) {
    double lr = s_.lr_at(step_);
    for (auto& g : opt_->param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    {
      // Dropout and other draws of this step depend on (seed, step, rank) only.
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_current_seed(mix_seed(s_.seed, static_cast<uint64_t>(step_), static_cast<uint64_t>(sync_.rank())));
    }
    std::map<std::string, double> parts;
    opt_->zero_grad();
    torch::Tensor loss = step_fn(step_, parts);
    loss.backward();
    if (grad_sync_) grad_sync_->finish();
    std::vector<double> reduced{loss.item<double>()};
    std::string part_names;
    for (const auto& kv : parts) {
      reduced.push_back(kv.second);
      part_names += kv.first + " ";
    }
    // The parts are summed by position: every rank must name the same ones.
    if (first_step) sync_.check_same(label_ + "'s loss parts", part_names);
    first_step = false;
    sync_.sum(reduced);
    double lv = reduced[0];
    size_t k = 1;
    for (auto& kv : parts) kv.second = reduced[k++];
    if (!std::isfinite(lv))
      throw Error(ErrorCode::kInternal, "",
                  label_ + ": loss became " + std::to_string(lv) + " at step " + std::to_string(step_));
    if (s_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(module_.parameters(), s_.grad_clip);
    opt_->step();
    ++step_;
    loss_acc += lv;
    ++loss_n;
    samples += s_.batch_size;
    wait_acc += sync_.take_wait_seconds();
    bool do_val = step_ % s_.val_every == 0 || step_ == s_.steps;
    bool do_ckpt = step_ % s_.checkpoint_every == 0 || step_ == s_.steps;
    double val = std::nan("");
    if (do_val || do_ckpt) {
      module_.eval();
      {
        torch::NoGradGuard g;
        std::vector<double> v{validate()};
        sync_.sum(v);
        val = v[0];
      }
      module_.train();
    }
    if (sync_.writer() && (step_ % s_.log_every == 0 || do_val || step_ == s_.steps)) {
      auto now = std::chrono::steady_clock::now();
      double dt = std::chrono::duration<double>(now - t_log).count();
      char buf[320];
      std::string sync_note =
          sync_.world() > 1 ? " | all-reduce wait " +
                                  std::to_string(static_cast<int>(100 * wait_acc / std::max(dt, 1e-9) + 0.5)) + "%"
                            : "";
      std::snprintf(buf, sizeof buf, "loss %.4f | %.1f samples/s | lr %.2e%s%s", loss_acc / loss_n,
                    dt > 0 ? samples / dt : 0.0, lr, sync_note.c_str(),
                    std::isnan(val) ? "" : (" | val " + std::to_string(val)).c_str());
      progress->set(step_, buf);
      Json line = {{"step", step_},
                   {"loss", json_number(loss_acc / loss_n)},
                   {"lr", lr},
                   {"samples_per_s", dt > 0 ? samples / dt : 0.0},
                   {"ranks", sync_.world()}};
      if (sync_.world() > 1) line["allreduce_wait_share"] = wait_acc / std::max(dt, 1e-9);
      for (const auto& [k, v] : parts) line[k] = json_number(v);
      if (!std::isnan(val)) line["val_loss"] = json_number(val);
      metrics << dump_json(line) << "\n";
      metrics.flush();
    }
    if (step_ % s_.log_every == 0 || do_val || step_ == s_.steps) {
      loss_acc = 0;
      loss_n = 0;
      samples = 0;
      wait_acc = 0;
      t_log = std::chrono::steady_clock::now();
    }
    if (do_ckpt) {
      if (sync_.writer())
        save_checkpoint(val);
      else if (val < best_val_)
        best_val_ = val;
      sync_.barrier();
    }
  }
  if (progress) progress->finish("best val " + std::to_string(best_val_));
}

}  // namespace effort
