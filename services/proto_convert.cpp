#include "services/proto_convert.h"

#include "framework/core/strings.h"
#include "services/status_table.h"

#include <cmath>

#include <google/protobuf/util/json_util.h>

namespace effort {

EffortRequest request_from_proto(const v1::GenerateRequest& r) {
  EffortRequest q;
  q.prompt = r.prompt();
  q.frames = r.frames();
  q.seed = r.seed();
  q.steps = r.steps();
  if (r.has_guidance()) q.guidance = r.guidance();
  if (r.has_effort_guidance()) q.effort_guidance = r.effort_guidance();
  if (r.has_effort_term()) q.effort_term = r.effort_term();
  if (r.has_scale()) q.scale = r.scale();
  q.allow_extrapolation = r.allow_extrapolation();
  // A map has no order; sorted names make the request (and its errors) deterministic.
  std::map<std::string, v1::RegionTarget> sorted(r.regions().begin(), r.regions().end());
  for (const auto& [name, t] : sorted) {
    RegionTarget target;
    if (t.has_absolute()) {
      if (t.absolute().has_peak()) target.peak = t.absolute().peak();
      if (t.absolute().has_collective()) target.collective = t.absolute().collective();
      if (!target.peak && !target.collective)
        throw Error(ErrorCode::kInvalidArgument, "regions[" + name + "].absolute", "gives neither peak nor collective");
    } else if (t.target_case() == v1::RegionTarget::kScale) {
      target.scale = t.scale();
    }
    q.regions.push_back({name, target});
  }
  return q;
}

v1::GenerateRequest request_to_proto(const EffortRequest& q) {
  v1::GenerateRequest r;
  r.set_prompt(q.prompt);
  r.set_frames(q.frames);
  r.set_seed(q.seed);
  r.set_steps(q.steps);
  if (q.guidance) r.set_guidance(static_cast<float>(*q.guidance));
  if (q.effort_guidance) r.set_effort_guidance(static_cast<float>(*q.effort_guidance));
  if (q.effort_term) r.set_effort_term(static_cast<float>(*q.effort_term));
  if (q.scale) r.set_scale(static_cast<float>(*q.scale));
  r.set_allow_extrapolation(q.allow_extrapolation);
  // A map holds one target per region, where resolve_request applies a region's targets in
  // order, each to the metrics it names: later absolute values merge into earlier ones, and a
  // scale replaces everything before it. What one target cannot say (a scale on one metric, an
  // absolute value on the other) is refused rather than sent as something else.
  for (const auto& [name, t] : q.regions) {
    const std::string field = "regions[" + name + "]";
    if (t.scale && (t.peak || t.collective))
      throw Error(ErrorCode::kInvalidArgument, field, "give a scale or absolute values, not both");
    v1::RegionTarget& target = (*r.mutable_regions())[name];
    if (t.scale) {
      target.Clear();
      target.set_scale(static_cast<float>(*t.scale));
      continue;
    }
    if (!t.peak && !t.collective) continue;  // resolve_request names what is missing
    if (target.target_case() == v1::RegionTarget::kScale && !(t.peak && t.collective))
      throw Error(ErrorCode::kInvalidArgument, field,
                  "a scale and then an absolute value for one metric cannot be sent as one target: give both metrics "
                  "absolute, or one scale");
    if (target.target_case() == v1::RegionTarget::kScale) target.Clear();
    target.mutable_absolute()->set_region(name);
    if (t.peak) target.mutable_absolute()->set_peak(static_cast<float>(*t.peak));
    if (t.collective) target.mutable_absolute()->set_collective(static_cast<float>(*t.collective));
  }
  return r;
}

Joints joints_from_proto(const v1::Motion& m, const SkeletonDef& skeleton, int max_frames, double* fps,
                         const std::string& field) {
  const int joints = skeleton.num_joints();
  if (m.joints() != joints)
    throw Error(
        ErrorCode::kInvalidArgument, field + ".joints",
        std::to_string(m.joints()) + " joints; the " + skeleton.title + " skeleton has " + std::to_string(joints));
  if (m.frames() < 2 || m.frames() > max_frames)
    throw Error(ErrorCode::kInvalidArgument, field + ".frames",
                std::to_string(m.frames()) + " is outside the allowed range [2, " + std::to_string(max_frames) + "]");
  const size_t want = static_cast<size_t>(m.frames()) * static_cast<size_t>(joints) * 3;
  if (static_cast<size_t>(m.positions_size()) != want)
    throw Error(ErrorCode::kInvalidArgument, field + ".positions",
                std::to_string(m.positions_size()) + " values, frames * joints * 3 = " + std::to_string(want));
  const double metric_fps = kEffortFps;
  *fps = m.fps() == 0 ? metric_fps : m.fps();
  if (!(*fps >= 1 && *fps <= 1000))
    throw Error(
        ErrorCode::kInvalidArgument, field + ".fps",
        std::to_string(*fps) + " is outside the allowed range [1, 1000] (0 = " + std::to_string(kEffortFps) + ")");
  // The metrics are taken at kEffortFps: the resampled motion must have two frames and stay bounded.
  const double resampled = (m.frames() - 1) / *fps * metric_fps + 1;
  if (resampled < 2 || resampled > max_frames)
    throw Error(ErrorCode::kInvalidArgument, field + ".frames",
                std::to_string(m.frames()) + " frames at " + std::to_string(*fps) + " fps are " +
                    std::to_string(static_cast<long>(resampled)) + " at " + std::to_string(kEffortFps) +
                    " fps, outside the allowed range [2, " + std::to_string(max_frames) + "]");
  Joints j(m.frames(), joints);
  for (size_t i = 0; i < j.p.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const float v = m.positions(static_cast<int>(3 * i + static_cast<size_t>(k)));
      if (!std::isfinite(v))
        throw Error(ErrorCode::kInvalidArgument, field + ".positions",
                    "value " + std::to_string(3 * i + static_cast<size_t>(k)) + " is not finite");
    }
    j.p[i] = {m.positions(static_cast<int>(3 * i)), m.positions(static_cast<int>(3 * i + 1)),
              m.positions(static_cast<int>(3 * i + 2))};
  }
  return j;
}

void joints_to_proto(const Joints& j, double fps, v1::Motion* m) {
  m->set_frames(j.frames);
  m->set_joints(j.joints);
  m->set_fps(static_cast<float>(fps));
  m->mutable_positions()->Reserve(static_cast<int>(j.p.size() * 3));
  for (const auto& p : j.p) {
    m->add_positions(static_cast<float>(p.x));
    m->add_positions(static_cast<float>(p.y));
    m->add_positions(static_cast<float>(p.z));
  }
}

namespace {

v1::Asked asked_to_proto(Asked a) {
  switch (a) {
    case Asked::kOverall:
      return v1::ASKED_OVERALL;
    case Asked::kScale:
      return v1::ASKED_SCALE;
    case Asked::kAbsolute:
      return v1::ASKED_ABSOLUTE;
    case Asked::kStill:
      return v1::ASKED_STILL;
    case Asked::kHeld:
      return v1::ASKED_HELD;
  }
  return v1::ASKED_UNSPECIFIED;
}

Asked asked_from_proto(v1::Asked a) {
  switch (a) {
    case v1::ASKED_SCALE:
      return Asked::kScale;
    case v1::ASKED_ABSOLUTE:
      return Asked::kAbsolute;
    case v1::ASKED_STILL:
      return Asked::kStill;
    case v1::ASKED_HELD:
      return Asked::kHeld;
    default:
      return Asked::kOverall;
  }
}

}  // namespace

void effort_to_proto(const EffortTable& t, google::protobuf::RepeatedPtrField<v1::RegionEffort>* out,
                     const AskedTable& asked) {
  for (size_t g = 0; g < t.regions.size(); ++g) {
    const auto& r = t.regions[g];
    auto* e = out->Add();
    e->set_region(r.name);
    e->set_peak(static_cast<float>(r.peak));
    e->set_collective(static_cast<float>(r.collective));
    if (g < asked.size()) {
      e->set_peak_asked(asked_to_proto(asked[g].peak));
      e->set_collective_asked(asked_to_proto(asked[g].collective));
    }
  }
}

EffortTable effort_from_proto(const google::protobuf::RepeatedPtrField<v1::RegionEffort>& in, AskedTable* asked) {
  EffortTable t;
  if (asked) asked->clear();
  for (const auto& e : in) {
    t.regions.push_back({e.region(), e.peak(), e.collective()});
    if (asked) asked->push_back({asked_from_proto(e.peak_asked()), asked_from_proto(e.collective_asked())});
  }
  return t;
}

void message_from_json(const std::string& json, google::protobuf::Message* msg, const std::string& what) {
  if (json.empty()) throw Error(ErrorCode::kInvalidArgument, what, "the request body is empty; send a JSON object");
  google::protobuf::util::JsonParseOptions o;
  o.ignore_unknown_fields = false;  // a misspelt field is an error, not a silent default
  auto st = google::protobuf::util::JsonStringToMessage(json, msg, o);
  if (!st.ok())
    throw Error(ErrorCode::kInvalidArgument, what, "not a valid JSON " + what + ": " + std::string(st.message()));
}

grpc::StatusCode status_code_of(ErrorCode code) { return static_cast<grpc::StatusCode>(status_row(code).grpc); }

ErrorCode error_code_of(grpc::StatusCode code) { return error_code_of_grpc(static_cast<int>(code)); }

}  // namespace effort
