#include "framework/motion/effort_request.h"

#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double bounded(std::optional<double> v, double fallback, double lo, double hi, const std::string& field) {
  double x = v ? *v : fallback;
  if (!(x >= lo && x <= hi))
    throw Error(ErrorCode::kInvalidArgument, field,
                num(x) + " is outside the allowed range [" + num(lo) + ", " + num(hi) + "]");
  return x;
}

}  // namespace

bool valid_utf8(const std::string& s) {
  static const uint32_t kMinCodePoint[] = {0, 0, 0x80, 0x800, 0x10000};
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t len;
    uint32_t cp;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xE0) == 0xC0)
      len = 2, cp = c & 0x1F;
    else if ((c & 0xF0) == 0xE0)
      len = 3, cp = c & 0x0F;
    else if ((c & 0xF8) == 0xF0)
      len = 4, cp = c & 0x07;
    else
      return false;
    if (i + len > s.size()) return false;
    for (size_t k = 1; k < len; ++k) {
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    // Overlong forms, surrogates and code points past U+10FFFF are not UTF-8.
    if (cp < kMinCodePoint[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += len;
  }
  return true;
}

SampleRequest resolve_request(const EffortRequest& q, const RequestLimits& lim, const EffortNormaliser& norm) {
  SampleRequest r;
  if (q.prompt.size() > lim.max_prompt_bytes)
    throw Error(
        ErrorCode::kInvalidArgument, "prompt",
        std::to_string(q.prompt.size()) + " bytes is over the limit of " + std::to_string(lim.max_prompt_bytes));
  if (!valid_utf8(q.prompt)) throw Error(ErrorCode::kInvalidArgument, "prompt", "is not valid UTF-8");
  r.prompt = q.prompt;
  const int frames = q.frames == 0 ? lim.default_frames : q.frames;
  if (frames < lim.min_frames || frames > lim.max_frames)
    throw Error(ErrorCode::kInvalidArgument, "frames",
                std::to_string(frames) + " is outside the allowed range [" + std::to_string(lim.min_frames) + ", " +
                    std::to_string(lim.max_frames) + "] (0 = " + std::to_string(lim.default_frames) +
                    "; rounded up to a multiple of " + std::to_string(lim.frame_multiple) + ")");
  r.frames = (frames + lim.frame_multiple - 1) / lim.frame_multiple * lim.frame_multiple;
  r.seed = q.seed;
  r.steps = q.steps == 0 ? lim.default_steps : q.steps;
  if (r.steps < 1 || r.steps > lim.max_steps)
    throw Error(ErrorCode::kInvalidArgument, "steps",
                std::to_string(r.steps) + " is outside the allowed range [1, " + std::to_string(lim.max_steps) +
                    "] (0 = " + std::to_string(lim.default_steps) + ")");
  r.guidance = bounded(q.guidance, lim.default_guidance, lim.min_guidance, lim.max_guidance, "guidance");
  r.effort_guidance =
      bounded(q.effort_guidance, lim.default_effort_guidance, 0, lim.max_effort_guidance, "effort_guidance");
  r.effort_term = bounded(q.effort_term, lim.default_effort_term, 0, lim.max_effort_term, "effort_term");
  const double scale = bounded(q.scale, 1, 0, lim.max_scale, "scale");
  r.effort = EffortAsk::overall(norm.regions.size(), static_cast<float>(scale));
  for (const auto& [name, target] : q.regions) {
    size_t g = norm.regions.size();
    for (size_t k = 0; k < norm.regions.size(); ++k)
      if (norm.regions[k] == name) g = k;
    if (g == norm.regions.size())
      throw Error(ErrorCode::kInvalidArgument, "regions",
                  "unknown region '" + name + "'" + did_you_mean(name, norm.regions) +
                      " (regions: " + join(norm.regions, ", ") + ")");
    const std::string field = "regions[" + name + "]";
    if (target.scale && (target.peak || target.collective))
      throw Error(ErrorCode::kInvalidArgument, field, "give a scale or absolute values, not both");
    if (!target.scale && !target.peak && !target.collective)
      throw Error(ErrorCode::kInvalidArgument, field, "no target given (a scale, or peak and/or collective)");
    PerMetric<MetricAsk>& region = r.effort.regions[g];
    if (target.scale) {
      const float s = static_cast<float>(bounded(target.scale, 1, 0, lim.max_scale, field + ".scale"));
      region.peak = region.collective = MetricAsk{s, s > 0 ? Asked::kScale : Asked::kStill};
      continue;
    }
    // Absolute values mean "this much over the motion that is generated": its rounded length.
    const double steps = std::max(1, r.frames - 1);
    if (target.peak) {
      const double hi = lim.max_scale * norm.peak[g];
      const float v = static_cast<float>(bounded(target.peak, 0, 0, hi, field + ".peak") / norm.peak[g]);
      region.peak = MetricAsk{v, v > 0 ? Asked::kAbsolute : Asked::kStill};
    }
    if (target.collective) {
      const double hi = lim.max_scale * norm.collective_per_frame[g] * steps;
      const float v = static_cast<float>(bounded(target.collective, 0, 0, hi, field + ".collective") /
                                         (norm.collective_per_frame[g] * steps));
      region.collective = MetricAsk{v, v > 0 ? Asked::kAbsolute : Asked::kStill};
    }
  }
  if (!q.allow_extrapolation) check_extrapolation(r, lim, norm);
  return r;
}

void check_extrapolation(const SampleRequest& r, const RequestLimits& lim, const EffortNormaliser& norm) {
  if (lim.max_effort.regions != norm.regions) return;  // a run without effort_range.yaml
  const double steps = std::max(1, r.frames - 1), m = lim.extrapolation_margin;
  for (size_t g = 0; g < norm.regions.size() && g < r.effort.size(); ++g)
    for (int k = 0; k < PerMetric<MetricAsk>::kCount; ++k) {
      const MetricAsk& a = r.effort.regions[g][k];
      const double asked = a.value * (k == 0 ? norm.peak[g] : norm.collective_per_frame[g] * steps);
      const double most = k == 0 ? lim.max_effort.peak[g] : lim.max_effort.collective_per_frame[g] * steps;
      if (asked <= m * most) continue;
      const bool named = a.asked != Asked::kOverall;
      const std::string metric = k == 0 ? "peak" : "collective",
                        unit = k == 0 ? " m/frame" : " m over " + std::to_string(r.frames) + " frames";
      throw Error(
          ErrorCode::kInvalidArgument, named ? "regions[" + norm.regions[g] + "]." + metric : "scale",
          num(asked) + unit + " for " + norm.regions[g] + "'s " + metric +
              " is beyond the run's training data (at most " + num(most) + " there; allowed up to " + num(m) +
              "x that, " + num(m * most) +
              "): no motion it learned from moved so; set allow_extrapolation (--allow-extrapolation) to ask anyway");
    }
}

}  // namespace effort
