#include "framework/diffusion/diffusion_settings.h"

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/diffusion/noise_schedule.h"

namespace effort {
namespace {

Field diffusion_section() {
  const DiffusionSettings d;
  Schema s;
  s.integer("steps", d.steps, 2, 100000, "diffusion steps")
      .number("beta_start", d.beta_start, 1e-8, 0.5, "first beta")
      .number("beta_end", d.beta_end, 1e-8, 0.999, "last beta")
      .string("schedule", d.schedule, "beta schedule", {"scaled_linear", "linear"});
  Field f{"diffusion", FieldType::kMap, "the noise schedule (v-prediction)"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

}  // namespace
EFFORT_EXPERIMENT_SECTION(diffusion_section());

DiffusionSettings DiffusionSettings::read(const Config& c) {
  DiffusionSettings d;
  d.steps = static_cast<int>(c.at("diffusion.steps").as<long>());
  d.beta_start = c.at("diffusion.beta_start").as<double>();
  d.beta_end = c.at("diffusion.beta_end").as<double>();
  d.schedule = c.at("diffusion.schedule").as<std::string>();
  return d;
}

NoiseSchedule DiffusionSettings::noise_schedule() const { return NoiseSchedule(steps, beta_start, beta_end, schedule); }

}  // namespace effort
