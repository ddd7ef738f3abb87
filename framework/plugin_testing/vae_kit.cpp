// The conformance kit's checks of a motion autoencoder (kind "vae"): shapes, rows, seed,
// gradients, save/load, inference, data-parallel (its loss over a batch split between ranks,
// by BatchTotals), and its decoder's linearisation against autograd (the
// effort term steers through it).
#include <algorithm>
#include <functional>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/conditions.h"
#include "framework/model/effort_model.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort::kit {
namespace {

constexpr int64_t kFeatures = 263;

torch::Tensor features(int64_t batch, int64_t frames, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::randn({batch, frames, kFeatures});
}

/// encode's mean and its decoding, in eval mode.
std::pair<torch::Tensor, torch::Tensor> round_trip(MotionVae& m, const torch::Tensor& f) {
  m.eval();
  torch::NoGradGuard no_grad;
  torch::Tensor mean = m.encode(f).mean;
  return {mean, m.decode(mean)};
}

std::string sizes_text(const torch::Tensor& t) {
  std::ostringstream o;
  o << t.sizes();
  return o.str();
}

void check_shapes(MotionVae& m, Failures& out) {
  const int64_t ds = m.downsample(), g = m.latent_groups(), c = m.latent_channels();
  for (int64_t b : {1, 3})
    for (int64_t t : {4 * ds, 8 * ds}) {
      const torch::Tensor f = features(b, t, 21);
      const auto [mean, decoded] = round_trip(m, f);
      if (mean.sizes() != torch::IntArrayRef({b, t / ds, g, c}) || decoded.sizes() != f.sizes()) {
        out.push_back({"shapes", "features " + sizes_text(f) + " gave latents " + sizes_text(mean) + " and back " +
                                     sizes_text(decoded) + " (latent_groups " + std::to_string(g) +
                                     ", latent_channels " + std::to_string(c) + ", downsample " + std::to_string(ds) +
                                     ")"});
        return;
      }
      if (!torch::isfinite(decoded).all().item<bool>()) out.push_back({"shapes", "the decoding is not finite"});
    }
}

void check_rows(MotionVae& m, Failures& out) {
  const torch::Tensor f = features(3, 8 * m.downsample(), 22);
  const auto [mean, decoded] = round_trip(m, f);
  const auto [mean1, decoded1] = round_trip(m, f.narrow(0, 1, 1));
  const double d = std::max(max_difference(mean[1], mean1[0]), max_difference(decoded[1], decoded1[0]));
  if (d > 1e-5)
    out.push_back(
        {"rows", "a row's latents or decoding change by " + number_text(d) +
                     " with the other rows of its batch: data-parallel ranks would not give one process's result"});
}

void check_gradients(MotionVae& m, Failures& out) {
  m.train();
  m.zero_grad();
  torch::manual_seed(23);
  const torch::Tensor f = features(2, 8 * m.downsample(), 23);
  m.loss(f, torch::ones({f.size(0), f.size(1)}, torch::kBool)).backward();
  for (const auto& p : m.named_parameters()) {
    const torch::Tensor& g = p.value().grad();
    if (!g.defined() || g.abs().sum().item<double>() == 0)
      out.push_back({"gradients", "parameter '" + p.key() + "' gets no gradient from the loss"});
  }
  m.zero_grad();
  m.eval();
}

void check_linearisation(MotionVae& m, Failures& out) {
  m.eval();
  torch::manual_seed(24);
  const torch::Tensor z = torch::randn({2, 4, m.latent_groups(), m.latent_channels()});
  const DecoderLinearisation lin = m.linearise_decoder(z);
  torch::Tensor decoded;
  {
    torch::NoGradGuard no_grad;
    decoded = m.decode(z);
  }
  if (lin.output.sizes() != decoded.sizes() || max_difference(lin.output, decoded) > 1e-5) {
    out.push_back({"linearisation", "linearise_decoder's output is not decode's"});
    return;
  }
  const torch::Tensor cotangents = torch::randn({2, decoded.size(0), decoded.size(1), decoded.size(2)});
  const torch::Tensor vjp = lin.vjp(cotangents);
  for (int64_t r = 0; r < 2; ++r) {
    torch::Tensor zr = z.clone().requires_grad_(true);
    const torch::Tensor want = torch::autograd::grad({(m.decode(zr) * cotangents[r]).sum()}, {zr})[0];
    const double err = max_difference(vjp[r], want) / (want.abs().max().item<double>() + 1e-12);
    if (err > 1e-4) {
      out.push_back({"linearisation", "its vector-Jacobian product is off autograd's by " + number_text(err) +
                                          " of the largest (cotangent " + std::to_string(r) + ")"});
      return;
    }
  }
}

}  // namespace

Failures check_vae(const std::string& name, const std::vector<std::string>& overrides) {
  const PluginInfo& info = registered("vae", name);
  Config config;
  try {
    config = kit_config("vae", name, overrides);
  } catch (const Error& e) {
    return {{"schema", std::string("its defaults do not validate: ") + e.what()}};
  }
  Failures out;
  check_schema(config, "vae", info.schema, false, out);
  auto build = [&](uint64_t seed) {
    torch::manual_seed(seed);
    return build_vae(config);
  };
  std::shared_ptr<MotionVae> m;
  if (!build_or_report([&] { m = build(1); }, out)) return out;
  const torch::Tensor probe = features(2, 8 * m->downsample(), 25);
  const std::vector<Check> checks = {
      {"shapes", [&] { check_shapes(*m, out); }},
      {"rows", [&] { check_rows(*m, out); }},
      {"seed",
       [&] { check_seed([&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return build(seed); }, out); }},
      {"gradients", [&] { check_gradients(*m, out); }},
      {"save_load",
       [&] {
         auto fresh = build(99);
         if (!save_into(*m, *fresh, out)) return;
         const auto a = round_trip(*m, probe), b = round_trip(*fresh, probe);
         if (!torch::equal(a.first, b.first) || !torch::equal(a.second, b.second))
           out.push_back({"save_load", "saved and loaded into a fresh instance, its latents or decoding differ"});
       }},
      {"inference",
       [&] {
         const auto [mean, decoded] = round_trip(*m, probe);
         c10::InferenceMode guard;
         if (!torch::equal(m->decode(mean), decoded))
           out.push_back({"inference", "under inference mode its decoding differs"});
       }},
      {"linearisation", [&] { check_linearisation(*m, out); }},
      {"data_parallel",
       [&] {
         const torch::Tensor f = features(4, 8 * m->downsample(), 26);
         ParallelCase c;
         c.build = [&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return build(seed); };
         c.loss = [&](torch::nn::Module& v, int64_t from, int64_t n) {
           const torch::Tensor rows = f.narrow(0, from, n);
           return dynamic_cast<MotionVae&>(v).loss(rows, torch::ones({n, f.size(1)}, torch::kBool), nullptr,
                                                   {f.size(0), f.size(0) * f.size(1)});
         };
         check_data_parallel(c, out);
       }},
  };
  run_checks(checks, out);
  return out;
}

}  // namespace effort::kit
