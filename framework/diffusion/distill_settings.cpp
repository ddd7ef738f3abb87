#include "framework/diffusion/distill_settings.h"

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/schema.h"

namespace effort {
namespace {

Field distill_section() {
  const DistillSettings d;
  Schema s;
  s.string("teacher", d.teacher, "the teacher's run folder (set by `effort distill`; empty: not a distilled run)")
      .integer("skip", d.skip, 1, 1000,
               "the skipping-step solver's interval k: the student learns the teacher's ODE "
               "over every k-th timestep (MotionLCM's 20 of 1000)")
      .number("ema", d.ema, 0, 1, "the target network's EMA rate (LCM's 0.95)")
      .number("guidance_min", d.guidance_min, 1, 100, "the smallest guidance weight the student learns")
      .number("guidance_max", d.guidance_max, 1, 100, "the largest guidance weight the student learns")
      .integer("max_steps", d.max_steps, 1, 16, "the student samples at 1 to this many steps")
      .string("loss", d.loss, "the consistency loss", {"l2", "huber"})
      .number("huber_c", d.huber_c, 1e-8, 10, "pseudo-Huber's c: sqrt(d^2 + c^2) - c")
      .number("teacher_effort_term", d.teacher_effort_term, 0, 1,
              "the effort term's weight on the teacher's steps (sampling.effort_term's): every metric of each "
              "training motion steered toward its condition, so that the student may learn the control the term "
              "gives; 0: the teacher's plain guided sampler")
      .number("scaled_region_rows", d.scaled_region_rows, 0, 1,
              "the share of each batch whose effort condition has one region (drawn uniformly) scaled by a factor "
              "log-uniform in [1/region_scale_max, region_scale_max]: requests of local control, which no "
              "training motion makes (with teacher_effort_term, the term steers that region to the factor and "
              "the others to the motion's own effort)")
      .number("effort_loss", d.effort_loss, 0, 100,
              "the weight of a loss on the student's own clean estimate at each training point: the mean over "
              "the batch's rows of its effort's squared log error against the row's condition (the effort term's "
              "error, every metric of every region), added to the consistency loss; 0: none")
      .number("region_scale_max", d.region_scale_max, 1, 10,
              "the largest factor (and the inverse of the smallest) of scaled_region_rows")
      .boolean("after_training", d.after_training,
               "`effort train` distils the run into RUN/student with these settings and train.distill once its "
               "denoiser has trained (a sweep point's distill stage; `--stage distill` runs it alone)");
  Field f{"distill", FieldType::kMap, "few-step consistency distillation (`effort distill`)"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

}  // namespace
EFFORT_EXPERIMENT_SECTION(distill_section());

DistillSettings DistillSettings::read(const Config& c) {
  DistillSettings d;
  d.teacher = c.at("distill.teacher").as<std::string>();
  d.skip = static_cast<int>(c.at("distill.skip").as<long>());
  d.ema = c.at("distill.ema").as<double>();
  d.guidance_min = c.at("distill.guidance_min").as<double>();
  d.guidance_max = c.at("distill.guidance_max").as<double>();
  d.max_steps = static_cast<int>(c.at("distill.max_steps").as<long>());
  d.loss = c.at("distill.loss").as<std::string>();
  d.huber_c = c.at("distill.huber_c").as<double>();
  d.teacher_effort_term = c.at("distill.teacher_effort_term").as<double>();
  d.scaled_region_rows = c.at("distill.scaled_region_rows").as<double>();
  d.effort_loss = c.at("distill.effort_loss").as<double>();
  d.region_scale_max = c.at("distill.region_scale_max").as<double>();
  d.after_training = c.at("distill.after_training").as<bool>();
  if (d.guidance_min > d.guidance_max)
    throw Error(
        ErrorCode::kConfig, "distill.guidance_min",
        std::to_string(d.guidance_min) + " is above distill.guidance_max (" + std::to_string(d.guidance_max) + ")");
  return d;
}

}  // namespace effort
