// The service's parsers of outside input, fuzzed as tests/unit/parser_fuzz_test.cpp fuzzes the
// files': an HTTP body (proto3 JSON) and a gRPC message (protobuf bytes), each through the
// request checks the server applies before any work is queued.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>

#include "framework/motion/skeleton.h"
#include "framework/sampling/run_sampler.h"
#include "services/proto_convert.h"
#include "tests/experiment_yaml_fuzz.h"
#include "tests/grpc/tiny_run.h"

namespace effort {
namespace {

constexpr int kMutations = 3000;

const RunSampler& sampler() {
  static RunSampler s(test::tiny_served_run());
  return s;
}

void check_generate(const v1::GenerateRequest& r) {
  SampleRequest q = resolve_request(request_from_proto(r), sampler().limits(), sampler().normaliser());
  ASSERT_GE(q.frames, sampler().limits().min_frames);
  ASSERT_LE(q.frames, sampler().limits().max_frames);
}

void check_effort(const v1::ComputeEffortRequest& r) {
  double fps = 0;
  Joints j = joints_from_proto(r.motion(), sampler().skeleton(), sampler().limits().max_frames, &fps);
  ASSERT_TRUE(std::isfinite(fps) && fps > 0);
  compute_effort(j, sampler().regions());
}

v1::GenerateRequest generate_request() {
  v1::GenerateRequest r;
  r.set_prompt("a person waves both hands");
  r.set_frames(48);
  r.set_seed(7);
  r.set_steps(4);
  r.set_scale(1.1f);
  r.set_effort_term(1);
  (*r.mutable_regions())["left_upper"].set_scale(1.3f);
  auto* abs = (*r.mutable_regions())["right_lower"].mutable_absolute();
  abs->set_peak(0.05f);
  abs->set_collective(0.2f);
  return r;
}

v1::ComputeEffortRequest effort_request() {
  v1::ComputeEffortRequest r;
  auto* m = r.mutable_motion();
  m->set_frames(6);
  m->set_joints(22);
  m->set_fps(20);
  for (int i = 0; i < 6 * 22 * 3; ++i) m->add_positions(static_cast<float>(std::sin(0.3 * i)));
  return r;
}

// Here every plugin's schema is registered, so mutated experiments reach validation in depth.
TEST(RequestFuzz, ExperimentYamlWithEveryPlugin) {
  test::fuzz_experiment_yaml("experiment yaml (every plugin)", kMutations);
}

TEST(RequestFuzz, HttpJsonBodies) {
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(generate_request(), &json).ok());
  test::fuzz("http generate json", json, kMutations, [](const std::string& body) {
    v1::GenerateRequest r;
    message_from_json(body, &r, "GenerateRequest");
    check_generate(r);
  });
  json.clear();  // MessageToJsonString appends
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(effort_request(), &json).ok());
  test::fuzz("http effort json", json, kMutations, [](const std::string& body) {
    v1::ComputeEffortRequest r;
    message_from_json(body, &r, "ComputeEffortRequest");
    check_effort(r);
  });
}

// Bytes that do not parse are refused by gRPC itself (INTERNAL "failed to parse"); what parses
// must pass the same checks as any client's request.
TEST(RequestFuzz, ProtoMessages) {
  test::fuzz("grpc generate bytes", generate_request().SerializeAsString(), kMutations, [](const std::string& bytes) {
    v1::GenerateRequest r;
    if (!r.ParseFromString(bytes)) throw Error(ErrorCode::kInvalidArgument, "GenerateRequest", "not a valid message");
    check_generate(r);
  });
  test::fuzz("grpc effort bytes", effort_request().SerializeAsString(), kMutations, [](const std::string& bytes) {
    v1::ComputeEffortRequest r;
    if (!r.ParseFromString(bytes))
      throw Error(ErrorCode::kInvalidArgument, "ComputeEffortRequest", "not a valid message");
    check_effort(r);
  });
}

}  // namespace
}  // namespace effort
