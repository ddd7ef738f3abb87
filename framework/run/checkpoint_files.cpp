#include "framework/run/checkpoint_files.h"

#include <cstdio>
#include <set>
#include <sstream>

#include "framework/core/error.h"

namespace effort {

namespace {

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream os;
  os << t.sizes();
  return os.str();
}

using Copies = std::vector<std::pair<torch::Tensor, torch::Tensor>>;  // (target, from the file)

void load_level(torch::nn::Module& m, torch::serialize::InputArchive& in, const std::string& prefix,
                const std::string& source, Copies& copies) {
  std::set<std::string> expected;
  auto take = [&](const std::string& name, torch::Tensor& target, bool buffer) {
    expected.insert(name);
    torch::Tensor t;
    if (!in.try_read(name, t, buffer))
      throw Error(ErrorCode::kInvalidArgument, source,
                  std::string(buffer ? "buffer '" : "parameter '") + prefix + name +
                      "' is missing: the weights are of another architecture");
    if (t.sizes() != target.sizes())
      throw Error(ErrorCode::kInvalidArgument, source,
                  "parameter '" + prefix + name + "' has shape " + shape_of(t) + " in the file but " +
                      shape_of(target) + " in this model: the weights are of another architecture");
    copies.push_back({target, t});
  };
  for (auto& p : m.named_parameters(false)) take(p.key(), p.value(), false);
  for (auto& b : m.named_buffers(false)) take(b.key(), b.value(), true);
  for (auto& c : m.named_children()) {
    expected.insert(c.key());
    torch::serialize::InputArchive sub;
    if (!in.try_read(c.key(), sub))
      throw Error(ErrorCode::kInvalidArgument, source,
                  "module '" + prefix + c.key() + "' is missing: the weights are of another architecture");
    load_level(*c.value(), sub, prefix + c.key() + ".", source, copies);
  }
  for (const std::string& k : in.keys())
    if (!expected.count(k))
      throw Error(ErrorCode::kInvalidArgument, source,
                  "the file has '" + prefix + k + "', which this model lacks: the weights are of another architecture");
}

}  // namespace

void load_module_checked(torch::nn::Module& module, const std::string& bytes, const std::string& source) {
  torch::serialize::InputArchive in;
  try {
    in.load_from(bytes.data(), bytes.size());
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kInvalidArgument, source,
                std::string("not a readable weights file: ") + e.what_without_backtrace());
  }
  try {
    // Everything is checked before anything is copied: a refused file leaves the module as it was.
    Copies copies;
    load_level(module, in, "", source, copies);
    torch::NoGradGuard ng;
    for (auto& [target, t] : copies) target.copy_(t);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kInvalidArgument, source, std::string("cannot load weights: ") + e.what_without_backtrace());
  }
}

}  // namespace effort
