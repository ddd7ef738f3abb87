#include "framework/sampling/sampling_settings.h"

#include "framework/core/config.h"
#include "framework/core/schema.h"

namespace effort {
namespace {

// Each setting once: its key, its field, its range and what it means (the default is the
// struct's). The schema and the reader are both made from this table.
struct NumberSetting {
  const char* key;
  double SamplingSettings::*field;
  double min, max;
  const char* doc;
};

const NumberSetting kNumbers[] = {
    {"guidance", &SamplingSettings::guidance, 0, 100, "classifier-free guidance weight w"},
    {"effort_guidance", &SamplingSettings::effort_guidance, 0, 20,
     "effort guidance weight w_e (0: the paper's Eq. 12)"},
    {"effort_term", &SamplingSettings::effort_term, 0, 1,
     "differentiable effort term: the fraction of the effort error removed per DDIM step (0: off)"},
    {"effort_term_from", &SamplingSettings::effort_term_from, 0, 1,
     "the fraction of DDIM steps sampled before the effort term starts (0: from the first; the last step always has "
     "it)"},
    {"effort_term_peak_softness", &SamplingSettings::effort_term_peak_softness, 0, 1,
     "the effort term's gradient of a peak spread over the frames within about this fraction of it (softmax at "
     "temperature softness x peak; 0: the largest frame's alone, the default before 2026-12-18); the value steered is "
     "the true peak either way"},
    {"edit_skate_ceiling", &SamplingSettings::edit_skate_ceiling, 0, 100,
     "under the effort term, an edit's foot skating is pulled under this multiple of its input's VAE reconstruction's "
     "(0: no bound; edits only, generation has no reference to bound it by)"},
    {"consistency_noise", &SamplingSettings::consistency_noise, 0, 1,
     "a few-step student's share of fresh noise between its steps (1: LCM's multistep sampling; 0: none, each step "
     "renoised with the noise its own clean estimate implies); students only"},
};
constexpr const char* kStepsKey = "steps";

Field sampling_section() {
  const SamplingSettings d;
  Schema s;
  s.integer(kStepsKey, d.steps, 1, 1000, "DDIM steps");
  for (const NumberSetting& n : kNumbers) s.number(n.key, d.*n.field, n.min, n.max, n.doc);
  Field f{"sampling", FieldType::kMap, "defaults of `effort sample`"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

}  // namespace
EFFORT_EXPERIMENT_SECTION(sampling_section());

SamplingSettings SamplingSettings::read(const Config& c) {
  SamplingSettings s;
  s.steps = static_cast<int>(c.at(std::string("sampling.") + kStepsKey).as<long>());
  for (const NumberSetting& n : kNumbers) s.*n.field = c.at(std::string("sampling.") + n.key).as<double>();
  return s;
}

}  // namespace effort
