#pragma once
// Reading the tensors of a saved module (model.pt) by dotted name, for comparing runs.
#include <torch/torch.h>

#include <map>
#include <string>

namespace effort::test {

inline void flatten_archive(torch::serialize::InputArchive& in, const std::string& prefix,
                            std::map<std::string, torch::Tensor>& out) {
  for (const auto& k : in.keys()) {
    torch::Tensor t;
    if (in.try_read(k, t) || in.try_read(k, t, true)) {
      out[prefix + k] = t;
      continue;
    }
    torch::serialize::InputArchive sub;
    if (in.try_read(k, sub)) flatten_archive(sub, prefix + k + ".", out);
  }
}

/// Every tensor of a saved module, by dotted name.
inline std::map<std::string, torch::Tensor> saved_weights(const std::string& path) {
  torch::serialize::InputArchive in;
  in.load_from(path);
  std::map<std::string, torch::Tensor> out;
  flatten_archive(in, "", out);
  return out;
}

/// Both files hold the same tensors, equal to the bit.
inline bool identical_weights(const std::string& a, const std::string& b) {
  auto wa = saved_weights(a), wb = saved_weights(b);
  if (wa.size() != wb.size() || wa.empty()) return false;
  for (auto& [k, t] : wa)
    if (!wb.count(k) || !torch::equal(t, wb[k])) return false;
  return true;
}

/// Both files hold the same tensors, each within `tolerance` of the other's largest value (two
/// ranks sum gradients in another order than one process).
inline bool close_weights(const std::string& a, const std::string& b, double tolerance) {
  auto wa = saved_weights(a), wb = saved_weights(b);
  if (wa.size() != wb.size() || wa.empty()) return false;
  for (auto& [k, t] : wa) {
    if (!wb.count(k) || t.sizes() != wb[k].sizes()) return false;
    if (t.numel() && (t - wb[k]).abs().max().item<double>() > tolerance * (1 + t.abs().max().item<double>()))
      return false;
  }
  return true;
}

}  // namespace effort::test
