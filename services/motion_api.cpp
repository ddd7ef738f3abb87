#include "services/motion_api.h"

#include <atomic>
#include <chrono>
#include <optional>

#include "framework/core/log.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/motion_file.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"
#include "framework/motion/speed_augment.h"
#include "framework/sampling/effort_transfer.h"
#include "framework/sampling/motion_edit.h"
#include "services/motion_host.h"
#include "services/proto_convert.h"

namespace effort {
namespace {

using Clock = std::chrono::steady_clock;

bool same_secret(const std::string& a, const std::string& b) {
  // Constant time in the contents: every byte is compared whatever the first difference.
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % std::max<size_t>(1, b.size())]);
  return diff == 0;
}

long ms(double s) { return static_cast<long>(s * 1000); }

}  // namespace

MotionApi::MotionApi(std::string token) : token_(std::move(token)) {}

void MotionApi::check_token(const Call& call) const {
  if (!token_.empty() && !same_secret(call.authorization, "Bearer " + token_))
    throw Error(ErrorCode::kUnauthenticated, "", "a valid 'authorization: Bearer <token>' is required");
}

MotionHost& MotionApi::admit(const Call& call) const {
  check_token(call);
  MotionHost* h = host_.load();
  if (!h) throw Error(ErrorCode::kUnavailable, "", "the model is still loading");
  return *h;
}

template <class F>
auto MotionApi::logged(const char* rpc, const Call& call, F&& body) -> decltype(body()) {
  const long id = ++ids_;
  const auto t0 = Clock::now();
  auto answered = [&](const char* status) {
    log::info("request id=", id, " transport=", call.transport, " rpc=", rpc, " status=", status);
    metrics_.request(call.transport, rpc, status, std::chrono::duration<double>(Clock::now() - t0).count());
  };
  try {
    auto out = body();
    answered("OK");
    return out;
  } catch (const Error& e) {
    answered(error_code_name(e.code()));
    throw;
  } catch (const std::exception& e) {
    answered("INTERNAL");
    throw Error(ErrorCode::kInternal, rpc, e.what());
  }
}

void MotionApi::log_refused(const char* rpc, const Call& call, ErrorCode code) {
  log::info("request id=", ++ids_, " transport=", call.transport, " rpc=", rpc, " status=", error_code_name(code));
  metrics_.request(call.transport, rpc, error_code_name(code), -1);
}

std::string MotionApi::metrics_text(const Call& call) const {
  // Guarded like the API (Prometheus sends a bearer token), and answered while the model loads.
  check_token(call);
  return metrics_.text(host_.load());
}

/// What a sampling call tells its log line: the request as it resolved, and how it was sampled.
struct MotionApi::Sampled {
  std::optional<SampleRequest> resolved;
  Generated g;
};

template <class R, class F>
R MotionApi::sampled(const char* rpc, const Call& call, int asked_frames, int asked_steps, F&& body) {
  // Its own log line: the batching and timing of a generation are what operators look at. The
  // line shows what the request resolved to (its defaults filled in), once it is valid, and how
  // many of its steps were sampled: a cancelled or late request says where it stopped.
  const long id = ++ids_;
  const auto t0 = Clock::now();
  const char* status = "OK";
  std::exception_ptr failure;
  R resp;
  Sampled info;
  std::atomic<int> done{0};
  const StepReport report = [&](int step, int steps) {
    done = step;
    if (call.report) call.report(step, steps);
  };
  try {
    resp = body(admit(call), report, info);
  } catch (const Error& e) {
    status = error_code_name(e.code());
    failure = std::current_exception();
  } catch (const std::exception& e) {
    status = "INTERNAL";
    failure = std::make_exception_ptr(Error(ErrorCode::kInternal, rpc, e.what()));
  }
  const Generated& g = info.g;
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  metrics_.request(call.transport, rpc, status, total_s);
  if (!failure) metrics_.sampled(g.queue_s, g.batch_size);
  if (std::string(status) == "CANCELLED" || std::string(status) == "DEADLINE_EXCEEDED")
    metrics_.stopped(rpc, status, done.load());
  log::info("request id=", id, " transport=", call.transport, " rpc=", rpc,
            " frames=", info.resolved ? info.resolved->frames : asked_frames,
            " steps=", info.resolved ? info.resolved->steps : asked_steps, " done=", done.load(),
            " batch=", g.batch_size, " queue_ms=", ms(g.queue_s), " compute_ms=", ms(g.compute_s),
            " total_ms=", ms(std::chrono::duration<double>(Clock::now() - t0).count()), " status=", status);
  if (failure) std::rethrow_exception(failure);
  return resp;
}

namespace {

void result_to_proto(const Generated& g, v1::GenerateResponse* resp) {
  joints_to_proto(g.result.joints, kEffortFps, resp->mutable_motion());
  effort_to_proto(g.result.requested, resp->mutable_requested(), g.result.asked);
  effort_to_proto(g.result.measured, resp->mutable_measured());
  resp->set_seconds(g.compute_s);
  resp->set_batch_size(g.batch_size);
  for (const auto& w : g.result.unknown_words) resp->add_unknown_words(w);
}

// A client's motion as the features the run's VAE takes: resampled to 20 fps, then the
// `data prepare` feature pipeline (its length one frame shorter: features are velocities).
NdArray features_of(const MotionHost& h, const v1::Motion& m, const std::string& field) {
  double fps = kEffortFps;
  const SkeletonDef& sk = h.sampler().skeleton();
  const Joints j = joints_from_proto(m, sk, h.sampler().limits().max_frames + 1, &fps, field);
  return hml::extract_features(fps == kEffortFps ? j : resample(j, fps, kEffortFps), sk).features;
}

}  // namespace

v1::GenerateResponse MotionApi::generate(const char* rpc, const v1::GenerateRequest& req, const Call& call) {
  return sampled<v1::GenerateResponse>(
      rpc, call, req.frames(), req.steps(), [&](MotionHost& h, const StepReport& report, Sampled& info) {
        info.resolved = resolve_request(request_from_proto(req), h.sampler().limits(), h.sampler().normaliser());
        info.g = h.generate(*info.resolved, call.check, report);
        v1::GenerateResponse resp;
        result_to_proto(info.g, &resp);
        return resp;
      });
}

v1::EditResponse MotionApi::edit(const char* rpc, const v1::EditRequest& req, const Call& call) {
  return sampled<v1::EditResponse>(
      rpc, call, req.motion().frames(), req.request().steps(),
      [&](MotionHost& h, const StepReport& report, Sampled& info) {
        if (req.request().frames() != 0)
          throw Error(ErrorCode::kInvalidArgument, "request.frames",
                      "must be 0: an edit has the motion's own length (cut to the run's frame_multiple)");
        if (req.request().prompt().empty())
          throw Error(ErrorCode::kInvalidArgument, "request.prompt", "an edit needs the motion's text (its content)");
        EditOptions e;
        e.strength = req.has_strength() ? req.strength() : 0.5;
        check_edit_options(e);  // before it queues
        e.keep_unnamed = req.keep_unnamed();
        const NdArray features = features_of(h, req.motion(), "motion");
        // Resolved once, here: a bad request is refused before it queues.
        info.resolved = h.sampler().resolve_edit(request_from_proto(req.request()), features);
        h.check_memory(*info.resolved);
        EditOutcome o;
        info.g = h.run_alone(
            [&](RunSampler& s, const std::function<bool(int, int)>& step) {
              o = edit_motion(s, *info.resolved, features, e, step);
              return o.edited;
            },
            call.check, report);
        v1::EditResponse resp;
        result_to_proto(info.g, resp.mutable_result());
        joints_to_proto(o.input, kEffortFps, resp.mutable_input());
        effort_to_proto(o.input_effort, resp.mutable_input_effort());
        resp.set_untouched_distance_m(o.untouched_m);
        resp.set_reconstruction_distance_m(o.reconstruction_m);
        resp.set_foot_skate(o.skate);
        resp.set_reconstruction_foot_skate(o.reconstruction_skate);
        return resp;
      });
}

v1::TransferResponse MotionApi::transfer(const v1::TransferRequest& req, const Call& call) {
  return sampled<v1::TransferResponse>(
      "Transfer", call, req.request().frames(), req.request().steps(),
      [&](MotionHost& h, const StepReport& report, Sampled& info) {
        if (!req.request().regions().empty())
          throw Error(ErrorCode::kInvalidArgument, "request.regions",
                      "must be empty: a transfer names every region with the source's effort");
        if (req.relative() && req.source_prompt().empty())
          throw Error(ErrorCode::kInvalidArgument, "source_prompt",
                      "a relative transfer compares the source with its own text's usual effort: give it");
        const NdArray features = features_of(h, req.source(), "source");
        const EffortRequest base = request_from_proto(req.request());
        // Checked here as well, so that a bad request is refused before it queues.
        info.resolved = transfer_base(h.sampler(), base, features);
        h.check_memory(*info.resolved);
        const TransferMode mode = req.relative() ? TransferMode::kRelative : TransferMode::kAbsolute;
        Transfer t;
        info.g = h.run_alone(
            [&](RunSampler& s, const std::function<bool(int, int)>& step) {
              t = plan_transfer(s, base, features, mode, req.source_prompt(), step);
              info.resolved = t.request;
              return s.generate(t.request, step);
            },
            call.check, report);
        v1::TransferResponse resp;
        result_to_proto(info.g, resp.mutable_result());
        effort_to_proto(t.source, resp.mutable_source());
        if (t.source_typical) effort_to_proto(*t.source_typical, resp.mutable_source_typical());
        if (t.target_typical) effort_to_proto(*t.target_typical, resp.mutable_target_typical());
        return resp;
      });
}

v1::Motion MotionApi::import_motion(const std::string& bytes, const std::string& format, const Call& call) {
  return logged("ImportMotion", call, [&] {
    MotionHost& h = admit(call);
    const MotionHost::Slot slot = h.hold_slot();
    if (format != "npy" && format != "bvh")
      throw Error(ErrorCode::kInvalidArgument, "format", "'" + format + "' is not one of npy, bvh");
    const RequestLimits& lim = h.sampler().limits();
    const MotionFile m =
        parse_motion_file(bytes, "the uploaded ." + format, format, h.sampler().skeleton(), "bandai", lim.max_frames);
    // What an edit of it works on: its feature frames cut to the run's multiple.
    const int frames = static_cast<int>(m.features.shape[0]) / lim.frame_multiple * lim.frame_multiple;
    if (frames < lim.min_frames || frames > lim.max_frames)
      throw Error(ErrorCode::kInvalidArgument, "the uploaded ." + format,
                  std::to_string(m.features.shape[0]) + " frames at " + std::to_string(kEffortFps) +
                      " fps: an edit takes " + std::to_string(lim.min_frames) + " to " +
                      std::to_string(lim.max_frames) + " (in multiples of " + std::to_string(lim.frame_multiple) + ")");
    v1::Motion out;
    joints_to_proto(hml::recover_from_ric(m.features), kEffortFps, &out);
    return out;
  });
}

v1::ComputeEffortResponse MotionApi::compute_effort(const v1::ComputeEffortRequest& req, const Call& call) {
  return logged("ComputeEffort", call, [&] {
    MotionHost& h = admit(call);
    const MotionHost::Slot slot = h.hold_slot();
    double fps = kEffortFps;
    Joints j = joints_from_proto(req.motion(), h.sampler().skeleton(), 100000, &fps);
    v1::ComputeEffortResponse resp;
    effort_to_proto(h.effort_of(j, fps), resp.mutable_regions());
    return resp;
  });
}

v1::ModelInfo MotionApi::model_info(const Call& call) {
  return logged("GetModelInfo", call, [&] {
    MotionHost& h = admit(call);
    const Config& cfg = h.sampler().config();
    const RequestLimits lim = h.sampler().limits();
    const EffortNormaliser& norm = h.sampler().normaliser();
    v1::ModelInfo info;
    info.set_name(cfg.at("name").as<std::string>());
    info.set_conditioning(cfg.at("conditioning.type").as<std::string>());
    for (const auto& r : norm.regions) info.add_regions(r);
    effort_to_proto(norm.absolute(EffortAsk::overall(norm.regions.size(), 1), lim.default_frames),
                    info.mutable_baseline());
    if (lim.max_effort.regions == norm.regions) {
      EffortTable most;
      for (size_t g = 0; g < norm.regions.size(); ++g)
        most.regions.push_back({norm.regions[g], lim.max_effort.peak[g],
                                lim.max_effort.collective_per_frame[g] * std::max(1, lim.default_frames - 1)});
      effort_to_proto(most, info.mutable_max_effort());
    }
    info.set_extrapolation_margin(static_cast<float>(lim.extrapolation_margin));
    info.set_max_frames(lim.max_frames);
    info.set_min_frames(lim.min_frames);
    info.set_frame_multiple(lim.frame_multiple);
    info.set_max_steps(lim.max_steps);
    info.set_default_steps(lim.default_steps);
    info.set_default_guidance(static_cast<float>(lim.default_guidance));
    info.set_sampler(h.sampler().distillation().student() ? "consistency" : "ddim");
    info.set_min_guidance(static_cast<float>(lim.min_guidance));
    info.set_max_guidance(static_cast<float>(lim.max_guidance));
    info.set_max_batch(h.options().max_batch);
    for (const auto& w : h.sampler().vocabulary()) info.add_vocabulary(w);
    const SkeletonDef& sk = h.sampler().skeleton();
    const Grouping& regions = h.sampler().regions();
    auto* skel = info.mutable_skeleton();
    std::vector<int> region_of(sk.num_joints(), -1);
    for (size_t g = 0; g < regions.groups.size(); ++g)
      for (int j : regions.groups[g]) {
        // Index into info.regions by name: the normaliser's order is the one clients see.
        for (size_t r = 0; r < norm.regions.size(); ++r)
          if (norm.regions[r] == regions.group_names[g]) region_of[j] = static_cast<int>(r);
      }
    for (int j = 0; j < sk.num_joints(); ++j) {
      skel->add_joints(sk.joints[j]);
      skel->add_parents(sk.parents[j]);
      skel->add_joint_regions(region_of[j]);
    }
    return info;
  });
}

std::string MotionApi::export_motion(const v1::Motion& motion, const std::string& format, const Call& call) {
  return logged("ExportMotion", call, [&] {
    MotionHost& h = admit(call);
    const MotionHost::Slot slot = h.hold_slot();
    if (format != "npy" && format != "bvh" && format != "gif")
      throw Error(ErrorCode::kInvalidArgument, "format", "'" + format + "' is not one of npy, bvh, gif");
    double fps = kEffortFps;
    // A file is rendered in full in memory: bounded by what the model could have generated.
    const SkeletonDef& sk = h.sampler().skeleton();
    Joints j = joints_from_proto(motion, sk, h.sampler().limits().max_frames, &fps);
    if (format == "npy") return serialize_npy(to_array(j));
    if (format == "bvh") return bvh_from_joints(j, sk, fps);
    GifOptions o;
    o.fps = fps;
    return render_gif(j, sk, o);
  });
}

}  // namespace effort
