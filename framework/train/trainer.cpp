#include "framework/train/trainer.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/motion/npy.h"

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

namespace {

void fsync_path(const std::string& p) {
  int fd = ::open(p.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::string ckpt_name(long step) {
  char b[32];
  std::snprintf(b, sizeof b, "ckpt-%08ld", step);
  return b;
}

}  // namespace

Trainer::Trainer(std::string dir, std::string label, TrainSettings s, torch::nn::Module& module)
    : dir_(std::move(dir)), label_(std::move(label)), s_(std::move(s)), module_(module) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw Error(ErrorCode::kIo, dir_, "cannot create run folder: " + ec.message());
  torch::optim::AdamWOptions o(s_.lr);
  o.betas({s_.beta1, s_.beta2});
  o.weight_decay(s_.weight_decay);
  std::vector<torch::Tensor> params;
  for (auto& p : module_.parameters())
    if (p.requires_grad()) params.push_back(p);
  if (params.empty()) throw Error(ErrorCode::kInternal, "", label_ + ": nothing to train");
  opt_ = std::make_unique<torch::optim::AdamW>(params, o);
}

void Trainer::set_extra_state(std::function<std::string()> get, std::function<void(const std::string&)> set) {
  get_extra_ = std::move(get);
  set_extra_ = std::move(set);
}

std::string Trainer::latest_checkpoint(const std::string& dir) {
  std::string best;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return "";
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string n = e.path().filename().string();
    if (n.rfind("ckpt-", 0) == 0 && n.find(".tmp") == std::string::npos && n > best) best = n;
  }
  return best.empty() ? "" : dir + "/" + best;
}

void Trainer::load_weights(const std::string& dir, torch::nn::Module& module) {
  std::string src = fs::exists(dir + "/best/model.pt") ? dir + "/best" : latest_checkpoint(dir);
  if (src.empty()) throw Error(ErrorCode::kNotFound, dir, "no checkpoint to load (train this stage first)");
  torch::serialize::InputArchive in;
  try {
    in.load_from(src + "/model.pt");
    module.load(in);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kInvalidArgument, src + "/model.pt", std::string("cannot load weights: ") + e.what_without_backtrace());
  }
}

void Trainer::save_checkpoint(double val) {
  auto write = [&](const std::string& target) {
    std::string tmp = target + ".tmp";
    std::error_code ec;
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp);
    {
      torch::serialize::OutputArchive m;
      module_.save(m);
      m.save_to(tmp + "/model.pt");
      torch::serialize::OutputArchive o;
      opt_->save(o);
      o.save_to(tmp + "/optimizer.pt");
      torch::save(at::detail::getDefaultCPUGenerator().get_state(), tmp + "/torch_rng.pt");
    }
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "step" << YAML::Value << step_ << YAML::Key << "val_loss" << YAML::Value << val
      << YAML::Key << "best_val_loss" << YAML::Value << best_val_ << YAML::Key << "extra" << YAML::Value
      << (get_extra_ ? get_extra_() : std::string()) << YAML::EndMap;
    write_file_atomic(tmp + "/state.yaml", std::string(e.c_str()) + "\n");
    for (const char* f : {"model.pt", "optimizer.pt", "torch_rng.pt"}) fsync_path(tmp + "/" + f);
    fs::remove_all(target, ec);
    fs::rename(tmp, target);
    fsync_path(dir_);
  };
  if (val < best_val_) {
    best_val_ = val;
    write(dir_ + "/best");
  }
  write(dir_ + "/" + ckpt_name(step_));
  std::vector<std::string> all;
  for (const auto& e : fs::directory_iterator(dir_)) {
    std::string n = e.path().filename().string();
    if (n.rfind("ckpt-", 0) == 0 && n.find(".tmp") == std::string::npos) all.push_back(n);
  }
  std::sort(all.begin(), all.end());
  for (size_t i = 0; i + s_.keep_last < all.size(); ++i) fs::remove_all(dir_ + "/" + all[i]);
}

void Trainer::restore(const std::string& ckpt) {
  try {
    torch::serialize::InputArchive m;
    m.load_from(ckpt + "/model.pt");
    module_.load(m);
    torch::serialize::InputArchive o;
    o.load_from(ckpt + "/optimizer.pt");
    opt_->load(o);
    torch::Tensor rng;
    torch::load(rng, ckpt + "/torch_rng.pt");
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    gen.set_state(rng);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kInvalidArgument, ckpt, std::string("cannot resume from checkpoint: ") + e.what_without_backtrace());
  }
  YAML::Node st = YAML::Load(read_file(ckpt + "/state.yaml"));
  step_ = st["step"].as<long>();
  best_val_ = st["best_val_loss"].as<double>();
  if (set_extra_ && st["extra"]) set_extra_(st["extra"].as<std::string>());
  log::info(label_, ": resumed from ", ckpt, " at step ", step_);
}

void Trainer::run(const StepFn& step_fn, const ValFn& validate, bool resume) {
  if (resume) {
    std::string ck = latest_checkpoint(dir_);
    if (!ck.empty()) restore(ck);
  }
  std::ofstream metrics(dir_ + "/metrics.jsonl", std::ios::app);
  module_.train();
  Progress progress(label_, s_.steps, "steps");
  progress.rebase(step_);
  double loss_acc = 0;
  long loss_n = 0, samples = 0;
  auto t_log = std::chrono::steady_clock::now();
  while (step_ < s_.steps) {
    double lr = s_.lr_at(step_);
    for (auto& g : opt_->param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    std::map<std::string, double> parts;
    opt_->zero_grad();
    torch::Tensor loss = step_fn(step_, parts);
    double lv = loss.item<double>();
    if (!std::isfinite(lv)) throw Error(ErrorCode::kInternal, "", label_ + ": loss became " + std::to_string(lv) + " at step " + std::to_string(step_));
    loss.backward();
    if (s_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(module_.parameters(), s_.grad_clip);
    opt_->step();
    ++step_;
    loss_acc += lv;
    ++loss_n;
    samples += s_.batch_size;
    bool do_val = step_ % s_.val_every == 0 || step_ == s_.steps;
    bool do_ckpt = step_ % s_.checkpoint_every == 0 || step_ == s_.steps;
    double val = std::nan("");
    if (do_val || do_ckpt) {
      module_.eval();
      {
        torch::NoGradGuard g;
        val = validate();
      }
      module_.train();
    }
    if (step_ % s_.log_every == 0 || do_val || step_ == s_.steps) {
      auto now = std::chrono::steady_clock::now();
      double dt = std::chrono::duration<double>(now - t_log).count();
      char buf[256];
      std::snprintf(buf, sizeof buf, "loss %.4f | %.1f samples/s | lr %.2e%s", loss_acc / loss_n, dt > 0 ? samples / dt : 0.0, lr,
                    std::isnan(val) ? "" : (" | val " + std::to_string(val)).c_str());
      progress.set(step_, buf);
      metrics << "{\"step\":" << step_ << ",\"loss\":" << loss_acc / loss_n << ",\"lr\":" << lr
              << ",\"samples_per_s\":" << (dt > 0 ? samples / dt : 0.0);
      for (const auto& [k, v] : parts) metrics << ",\"" << k << "\":" << v;
      if (!std::isnan(val)) metrics << ",\"val_loss\":" << val;
      metrics << "}\n";
      metrics.flush();
      loss_acc = 0;
      loss_n = 0;
      samples = 0;
      t_log = now;
    }
    if (do_ckpt) save_checkpoint(val);
  }
  progress.finish("best val " + std::to_string(best_val_));
}

}  // namespace effort
