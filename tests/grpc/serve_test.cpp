// The gRPC service on 127.0.0.1 with a tiny model trained by the test: every RPC, Generate equal
// to `effort sample`, every bad-input class with its status code (and the server still serving),
// batching that does not change results, cancellation, deadlines, back-pressure, the token,
// and a graceful stop of `effort serve` on SIGTERM.
#include <gtest/gtest.h>

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <sstream>
#include <thread>

#include <grpcpp/generic/generic_stub.h>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/motion/npy.h"
#include "services/motion_server.h"
#include "services/proto_convert.h"
#include "tests/grpc/tiny_run.h"
#include "tests/grpc/wire.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::field;
using test::log_line;
using test::max_abs_difference;
using test::run_cli;
using test::run_command;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const std::string& run_dir() { return test::tiny_served_run(); }

struct Served {
  std::unique_ptr<MotionServer> server;
  std::unique_ptr<v1::MotionService::Stub> stub;
  explicit Served(ServeOptions o = {}) {
    o.address = "127.0.0.1:0";
    server = std::make_unique<MotionServer>(run_dir(), o);
    stub = v1::MotionService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));
  }
};

v1::GenerateRequest request(const std::string& prompt, int frames, uint64_t seed, int steps = 4) {
  v1::GenerateRequest r;
  r.set_prompt(prompt);
  r.set_frames(frames);
  r.set_seed(seed);
  r.set_steps(steps);
  return r;
}

grpc::Status generate(v1::MotionService::Stub& stub, const v1::GenerateRequest& r, v1::GenerateResponse* out,
                      const std::string& token = "", double deadline_s = 120) {
  grpc::ClientContext ctx;
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<long>(deadline_s * 1000)));
  return stub.Generate(&ctx, r, out);
}

TEST(Serve, EveryRpcRoundTripsAndGenerateEqualsTheCli) {
  Served s;
  grpc::ClientContext c1;
  v1::ModelInfo info;
  ASSERT_TRUE(s.stub->GetModelInfo(&c1, v1::GetModelInfoRequest(), &info).ok());
  EXPECT_EQ(info.name(), "quickstart");
  EXPECT_EQ(info.conditioning(), "ema");
  ASSERT_EQ(info.regions_size(), 7);
  EXPECT_EQ(info.regions(4), "left_upper");
  EXPECT_EQ(info.baseline_size(), 7);
  EXPECT_GT(info.baseline(0).peak(), 0);
  EXPECT_EQ(info.max_frames(), 1000);
  EXPECT_EQ(info.frame_multiple(), 4);

  // Generate and `effort sample` give the same motion for the same request.
  v1::GenerateRequest r = request("a person waves both hands", 30, 3);
  r.set_scale(1.2f);
  (*r.mutable_regions())["right_upper"].set_scale(0);
  auto* abs = (*r.mutable_regions())["left_upper"].mutable_absolute();
  abs->set_peak(0.05f);
  abs->set_collective(1.5f);
  v1::GenerateResponse g;
  ASSERT_TRUE(generate(*s.stub, r, &g).ok());
  EXPECT_EQ(g.motion().frames(), 32);  // 30 rounded up to a multiple of 4
  EXPECT_EQ(g.motion().joints(), 22);
  EXPECT_EQ(g.requested_size(), 7);
  EXPECT_NEAR(g.requested(4).peak(), 0.05, 1e-6);
  EXPECT_NEAR(g.requested(4).collective(), 1.5, 1e-5);
  // How each was asked: left arm absolute, right arm still, the rest the overall scale.
  EXPECT_EQ(g.requested(4).peak_asked(), v1::ASKED_ABSOLUTE);
  EXPECT_EQ(g.requested(5).collective_asked(), v1::ASKED_STILL);
  EXPECT_EQ(g.requested(0).peak_asked(), v1::ASKED_OVERALL);
  EXPECT_EQ(g.measured(0).peak_asked(), v1::ASKED_UNSPECIFIED);
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("sample --run " + run_dir() +
                        " --prompt \"a person waves both hands\" --frames 30 --steps 4 --seed 3 --scale 1.2"
                        " --region left_upper=peak:0.05,collective:1.5 --region right_upper=0 --out " +
                        (d / "m.npy"),
                    &out),
            0)
      << out;
  NdArray cli = read_npy(d / "m.npy");
  ASSERT_EQ(static_cast<int>(cli.data.size()), g.motion().positions_size());
  double worst = 0;
  for (size_t i = 0; i < cli.data.size(); ++i)
    worst = std::max(worst, std::abs(cli.data[i] - g.motion().positions(static_cast<int>(i))));
  EXPECT_LT(worst, 1e-5);

  // The measured effort is the one ComputeEffort reports for the same motion.
  grpc::ClientContext c2;
  v1::ComputeEffortRequest er;
  *er.mutable_motion() = g.motion();
  v1::ComputeEffortResponse eff;
  ASSERT_TRUE(s.stub->ComputeEffort(&c2, er, &eff).ok());
  ASSERT_EQ(eff.regions_size(), 7);
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(eff.regions(k).region(), g.measured(k).region());
    EXPECT_NEAR(eff.regions(k).peak(), g.measured(k).peak(), 1e-6);
    EXPECT_NEAR(eff.regions(k).collective(), g.measured(k).collective(), 1e-5);
  }

  // The stream reports every step, then the same motion.
  grpc::ClientContext c3;
  auto stream = s.stub->GenerateStream(&c3, r);
  v1::GenerateEvent ev;
  std::vector<int> steps;
  v1::GenerateResponse streamed;
  while (stream->Read(&ev)) {
    if (ev.has_result())
      streamed = ev.result();
    else
      steps.push_back(ev.step());
  }
  ASSERT_TRUE(stream->Finish().ok());
  EXPECT_EQ(steps, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_LT(max_abs_difference(streamed.motion(), g.motion()), 1e-6);
}

TEST(Serve, EveryBadInputClassHasItsStatusAndTheServerGoesOn) {
  Served s;
  auto code_of = [&](const v1::GenerateRequest& r, std::string* msg = nullptr) {
    v1::GenerateResponse g;
    grpc::Status st = generate(*s.stub, r, &g);
    if (msg) *msg = st.error_message();
    return st.error_code();
  };
  std::string msg;
  v1::GenerateRequest r = request("a person walks", 5000, 1);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "frames: 5000 is outside the allowed range [8, 1000]")) << msg;
  r = request("a person walks", -8, 1);
  EXPECT_EQ(code_of(r), grpc::StatusCode::INVALID_ARGUMENT);
  // An effort no training motion came near (100 m/s) is refused, naming the region and its
  // range, unless the request allows extrapolation; ModelInfo gives the range.
  r = request("a person kicks", 40, 1);
  (*r.mutable_regions())["right_lower"].mutable_absolute()->set_peak(5.0f);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "regions[right_lower].peak: 5 m/frame") && contains(msg, "training data") &&
              contains(msg, "allow_extrapolation"))
      << msg;
  r.set_allow_extrapolation(true);
  EXPECT_EQ(code_of(r), grpc::StatusCode::OK);
  {
    grpc::ClientContext c;
    v1::ModelInfo info;
    ASSERT_TRUE(s.stub->GetModelInfo(&c, v1::GetModelInfoRequest(), &info).ok());
    ASSERT_EQ(info.max_effort_size(), 7);
    EXPECT_GT(info.max_effort(2).peak(), info.baseline(2).peak());  // the most is above the typical
    EXPECT_FLOAT_EQ(info.extrapolation_margin(), 1.5f);
  }
  r = request("a person walks", 40, 1, 5000);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "steps: 5000")) << msg;
  r = request("a person walks", 40, 1);
  r.set_guidance(std::nanf(""));
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "guidance: nan")) << msg;
  r = request("a person walks", 40, 1);
  r.set_effort_term(1.5f);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "effort_term: 1.5 is outside the allowed range [0, 1]")) << msg;
  r = request("a person walks", 40, 1);
  r.set_scale(-1);
  EXPECT_EQ(code_of(r), grpc::StatusCode::INVALID_ARGUMENT);
  r = request("a person walks", 40, 1);
  (*r.mutable_regions())["left_uper"].set_scale(1);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "did you mean 'left_upper'?")) << msg;
  r = request("a person walks", 40, 1);
  (*r.mutable_regions())["root"].mutable_absolute()->set_peak(INFINITY);
  EXPECT_EQ(code_of(r), grpc::StatusCode::INVALID_ARGUMENT);
  r = request("a person walks", 40, 1);
  (*r.mutable_regions())["root"].mutable_absolute();  // neither metric set
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "regions[root].absolute: gives neither peak nor collective")) << msg;
  r = request(std::string(1001, 'a'), 40, 1);
  EXPECT_EQ(code_of(r, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "prompt: 1001 bytes")) << msg;
  // Invalid UTF-8 in a proto3 string never reaches the service: protobuf refuses to parse it
  // (gRPC then answers INTERNAL); other languages' clients refuse to send it at all.
  r = request("caf\xC3", 40, 1);
  EXPECT_NE(code_of(r), grpc::StatusCode::OK);

  auto effort_code = [&](const v1::Motion& m, std::string* msg) {
    grpc::ClientContext c;
    v1::ComputeEffortRequest er;
    *er.mutable_motion() = m;
    v1::ComputeEffortResponse resp;
    grpc::Status st = s.stub->ComputeEffort(&c, er, &resp);
    *msg = st.error_message();
    return st.error_code();
  };
  v1::Motion m;
  m.set_frames(10);
  m.set_joints(21);
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "motion.joints")) << msg;
  m.set_joints(22);
  for (int i = 0; i < 10 * 22 * 3 - 1; ++i) m.add_positions(0.1f);
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "motion.positions: 659 values, frames * joints * 3 = 660")) << msg;
  m.add_positions(NAN);
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "not finite")) << msg;
  m.set_positions(659, 0.1f);
  m.set_fps(-3);
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  m.set_fps(1000);  // 10 frames at 1000 fps are 1 frame at 20 fps: no displacement to measure
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(contains(msg, "motion.frames: 10 frames at 1000")) << msg;
  m.set_fps(20);
  EXPECT_EQ(effort_code(m, &msg), grpc::StatusCode::OK) << msg;

  // After all of that, the server still serves.
  v1::GenerateResponse g;
  EXPECT_TRUE(generate(*s.stub, request("a person walks", 24, 2), &g).ok());
}

TEST(Serve, BatchedRequestsGiveWhatEachGetsAlone) {
  ServeOptions o;
  o.host.max_batch = 4;
  o.host.max_queue_delay_ms = 2000;  // long enough for all four to meet in one batch
  Served s(o);
  std::vector<v1::GenerateRequest> rs = {request("a person waves both hands", 40, 1),
                                         request("a person walks forward", 24, 2), request("a person kicks", 52, 3),
                                         request("a person bows", 40, 4)};
  (*rs[0].mutable_regions())["left_upper"].set_scale(1.3f);
  rs[2].set_scale(0.7f);
  std::vector<std::future<std::pair<grpc::Status, v1::GenerateResponse>>> futures;
  for (const auto& r : rs)
    futures.push_back(std::async(std::launch::async, [&s, r] {
      v1::GenerateResponse g;
      grpc::Status st = generate(*s.stub, r, &g);
      return std::make_pair(st, g);
    }));
  std::vector<v1::GenerateResponse> batched;
  for (auto& f : futures) {
    auto [st, g] = f.get();
    ASSERT_TRUE(st.ok()) << st.error_message();
    batched.push_back(g);
  }
  for (const auto& g : batched) EXPECT_EQ(g.batch_size(), 4);
  ServeOptions alone_opt;
  alone_opt.host.max_batch = 1;
  Served alone(alone_opt);
  for (size_t i = 0; i < rs.size(); ++i) {
    v1::GenerateResponse g;
    ASSERT_TRUE(generate(*alone.stub, rs[i], &g).ok());
    EXPECT_EQ(g.batch_size(), 1);
    EXPECT_EQ(g.motion().frames(), batched[i].motion().frames());
    EXPECT_LT(max_abs_difference(g.motion(), batched[i].motion()), 1e-5) << i;
  }
}

TEST(Serve, CancellationDeadlinesAndBackPressure) {
  test::CaptureStderr log;
  ServeOptions o;
  o.host.max_inflight = 1;
  o.host.max_batch = 1;
  Served s(o);
  // A long request fills the one slot; another is refused at once.
  grpc::ClientContext long_ctx;
  auto stream = s.stub->GenerateStream(&long_ctx, request("a person runs", 120, 1, 1000));
  v1::GenerateEvent ev;
  ASSERT_TRUE(stream->Read(&ev));  // it is being sampled
  EXPECT_EQ(ev.step(), 1);
  v1::GenerateResponse g;
  grpc::Status st = generate(*s.stub, request("a person walks", 24, 2), &g);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  // At once: the long request is still sampling after the refusal.
  ASSERT_TRUE(stream->Read(&ev));
  EXPECT_LT(ev.step(), 1000);
  // Cancelling the stream stops its work between DDIM steps and frees the slot (the log line
  // below says where it stopped).
  long_ctx.TryCancel();
  while (stream->Read(&ev)) {}
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  bool freed = false;
  for (int i = 0; i < 100 && !freed; ++i) {
    st = generate(*s.stub, request("a person walks", 24, 2), &g);
    freed = st.ok();
    if (!freed) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(freed) << st.error_message();
  // A deadline that passes mid-sampling: the stream has reported a step before it passes.
  {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(3));
    auto late_stream = s.stub->GenerateStream(&ctx, request("a person runs", 400, 1, 1000));
    ASSERT_TRUE(late_stream->Read(&ev)) << "no step within the 3 s deadline";
    while (late_stream->Read(&ev)) {}
    EXPECT_EQ(late_stream->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  bool ok_after = false;
  for (int i = 0; i < 100 && !ok_after; ++i) {
    ok_after = generate(*s.stub, request("a person walks", 24, 2), &g).ok();
    if (!ok_after) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(ok_after);
  // On the server's side: each stopped request's log line says it ended between steps, well
  // before its 1000, and the requests after it were served (its slot was freed).
  const std::string text = log.text();
  const std::string cancelled = log_line(text, "GenerateStream", "CANCELLED"),
                    late = log_line(text, "GenerateStream", "DEADLINE_EXCEEDED");
  ASSERT_FALSE(cancelled.empty()) << text;
  ASSERT_FALSE(late.empty()) << text;
  for (const auto& line : {cancelled, late}) {
    EXPECT_EQ(field(line, "steps"), 1000) << line;
    EXPECT_GE(field(line, "done"), 1) << line;
    EXPECT_LT(field(line, "done"), 1000) << line;
  }
  EXPECT_FALSE(log_line(text.substr(text.find(late)), "Generate", "OK").empty())
      << "a request after the late one was served\n"
      << text;
}

TEST(Serve, AStoppedRequestLeavesItsBatchAtOnceAndTheOthersAreUnchanged) {
  HostOptions o;
  o.max_batch = 2;
  o.max_queue_delay_ms = 1500;  // both meet in one batch
  o.max_inflight = 2;
  MotionHost host(run_dir(), o);
  EffortRequest a;
  a.prompt = "a person waves";
  a.frames = 40;
  a.steps = 40;
  a.seed = 1;
  EffortRequest qb = a;
  qb.prompt = "a person kicks";
  qb.seed = 2;
  // The host takes requests the front end has resolved.
  const SampleRequest ra = resolve_request(a, host.sampler().limits(), host.sampler().normaliser());
  const SampleRequest b = resolve_request(qb, host.sampler().limits(), host.sampler().normaliser());
  std::atomic<int> a_steps{0}, b_steps{0};
  auto fa = std::async(std::launch::async, [&] {
    return host.generate(
        ra,
        [&]() -> std::optional<ErrorCode> {
          return a_steps >= 3 ? std::optional<ErrorCode>(ErrorCode::kCancelled) : std::nullopt;
        },
        [&](int s, int) { a_steps = s; });
  });
  auto fb = std::async(std::launch::async, [&] { return host.generate(b, {}, [&](int s, int) { b_steps = s; }); });
  ErrorCode code = ErrorCode::kInternal;
  try {
    fa.get();
  } catch (const Error& e) {
    code = e.code();
  }
  EXPECT_EQ(code, ErrorCode::kCancelled);
  EXPECT_EQ(a_steps.load(), 3) << "the stopped request was sampled on";
  EXPECT_LT(b_steps.load(), 40) << "the stopped request was answered only when its batch ended";
  // Its slot is free while b is still being sampled: a third request is taken, not refused.
  auto fc = std::async(std::launch::async, [&] { return host.generate(ra); });
  Generated gb = fb.get();
  EXPECT_EQ(gb.batch_size, 2);
  EXPECT_NO_THROW(fc.get());
  // b is what it is alone.
  Generated alone = host.generate(b);
  EXPECT_EQ(alone.batch_size, 1);
  ASSERT_EQ(alone.result.joints.p.size(), gb.result.joints.p.size());
  double worst = 0;
  for (size_t i = 0; i < alone.result.joints.p.size(); ++i)
    worst = std::max({worst, std::abs(alone.result.joints.p[i].x - gb.result.joints.p[i].x),
                      std::abs(alone.result.joints.p[i].y - gb.result.joints.p[i].y),
                      std::abs(alone.result.joints.p[i].z - gb.result.joints.p[i].z)});
  EXPECT_LT(worst, 1e-5);
}

// A message over the size limit is RESOURCE_EXHAUSTED (gRPC's own check), and the server goes on.
TEST(Serve, AMessageOverTheSizeLimitIsRefused) {
  ServeOptions o;
  o.max_message_bytes = 4096;
  Served s(o);
  v1::GenerateResponse g;
  grpc::Status st = generate(*s.stub, request(std::string(10000, 'a'), 24, 1), &g);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  grpc::ClientContext c;
  v1::ComputeEffortRequest big;
  for (int i = 0; i < 3000; ++i) big.mutable_motion()->add_positions(0.f);
  v1::ComputeEffortResponse e;
  EXPECT_EQ(s.stub->ComputeEffort(&c, big, &e).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // A response over the limit is refused too: the client is told, not sent a cut motion.
  st = generate(*s.stub, request("a person walks", 200, 1), &g);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_TRUE(generate(*s.stub, request("a person walks", 8, 1), &g).ok()) << "a small request still works";
}

// While draining, health is NOT_SERVING (asserted, not only set), new calls are refused and the
// call in flight finishes.
TEST(Serve, HealthIsNotServingWhileDraining) {
  ServeOptions o;
  o.address = "127.0.0.1:0";
  auto server = std::make_unique<MotionServer>(run_dir(), o);
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials());
  auto stub = v1::MotionService::NewStub(channel);
  // grpc.health.v1.Health/Check in raw protobuf (Debian ships no stub for it): the request names
  // the service (field 1); the reply's field 1 is 1 for SERVING and 2 for NOT_SERVING.
  grpc::GenericStub generic(channel);
  auto status_of = [&]() -> int {
    grpc::ClientContext c;
    c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    const std::string q = std::string("\x0a\x17") + "effort.v1.MotionService";
    grpc::Slice slice(q);
    grpc::ByteBuffer request(&slice, 1), reply;
    grpc::CompletionQueue cq;
    auto call = generic.PrepareUnaryCall(&c, "/grpc.health.v1.Health/Check", request, &cq);
    call->StartCall();
    grpc::Status st;
    call->Finish(&reply, &st, reinterpret_cast<void*>(1));
    void* tag = nullptr;
    bool ok = false;
    cq.Next(&tag, &ok);
    if (!st.ok()) return -1;
    std::vector<grpc::Slice> parts;
    (void)reply.Dump(&parts);
    std::string bytes;
    for (const auto& p : parts) bytes.append(reinterpret_cast<const char*>(p.begin()), p.size());
    return bytes.size() == 2 && bytes[0] == '\x08' ? bytes[1] : 0;
  };
  constexpr int kServing = 1, kNotServing = 2;
  for (int i = 0; i < 300 && status_of() != kServing; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(status_of(), kServing);
  // A long request in flight keeps the server draining.
  grpc::ClientContext long_ctx;
  auto stream = stub->GenerateStream(&long_ctx, request("a person runs", 120, 1, 400));
  v1::GenerateEvent ev;
  ASSERT_TRUE(stream->Read(&ev));
  std::thread stopper([&] { server->shutdown(); });
  bool not_serving = false;
  for (int i = 0; i < 100 && !not_serving; ++i) {
    not_serving = status_of() == kNotServing;
    if (!not_serving) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(not_serving) << "health while draining";
  v1::GenerateResponse g;
  EXPECT_EQ(generate(*stub, request("a person walks", 24, 2), &g).error_code(), grpc::StatusCode::UNAVAILABLE);
  int last = ev.step();
  bool result = false;
  while (stream->Read(&ev)) {
    if (ev.has_result())
      result = true;
    else
      last = ev.step();
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_TRUE(result);
  EXPECT_EQ(last, 400);
  stopper.join();
}

TEST(Serve, TheBearerTokenIsRequired) {
  ServeOptions o;
  o.token = "s3cret-token";
  Served s(o);
  v1::GenerateResponse g;
  EXPECT_EQ(generate(*s.stub, request("a person walks", 24, 1), &g).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(generate(*s.stub, request("a person walks", 24, 1), &g, "s3cret-tokeN").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(generate(*s.stub, request("a person walks", 24, 1), &g, "s3cret").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(generate(*s.stub, request("a person walks", 24, 1), &g, "s3cret-token").ok());
}

TEST(Serve, TlsWithACertificateTheClientTrusts) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(
      run_command("openssl req -x509 -newkey rsa:2048 -nodes -keyout " + (d / "key.pem") + " -out " + (d / "cert.pem") +
                      " -days 1 -subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1",
                  &out),
      0)
      << out;
  ServeOptions o;
  o.address = "127.0.0.1:0";
  o.tls_cert = d / "cert.pem";
  o.tls_key = d / "key.pem";
  MotionServer server(run_dir(), o);
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = read_file(d / "cert.pem");
  auto secure = v1::MotionService::NewStub(
      grpc::CreateChannel("localhost:" + std::to_string(server.port()), grpc::SslCredentials(ssl)));
  v1::GenerateResponse g;
  EXPECT_TRUE(generate(*secure, request("a person walks", 24, 1), &g).ok());
  // A plaintext client cannot talk to it.
  auto plain = v1::MotionService::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(server.port()), grpc::InsecureChannelCredentials()));
  EXPECT_FALSE(generate(*plain, request("a person walks", 24, 1), &g, "", 5).ok());
  // The CLI client with --tls-ca.
  EXPECT_EQ(run_cli("client info --target localhost:" + std::to_string(server.port()) + " --tls-ca " + (d / "cert.pem"),
                    &out),
            0)
      << out;
}

// A request that leaves steps and frames to the run: the client's progress, the stream's events and
// the server's log line all show the resolved values (the quickstart run's 20 steps, 120 frames),
// not the 0 that was sent.
TEST(Serve, ProgressAndLogsShowTheResolvedRequest) {
  Served s;
  grpc::ClientContext ctx;
  v1::GenerateRequest r;
  r.set_prompt("a person waves");
  auto stream = s.stub->GenerateStream(&ctx, r);
  v1::GenerateEvent ev;
  int events = 0;
  while (stream->Read(&ev))
    if (!ev.has_result()) {
      EXPECT_EQ(ev.steps(), 20) << "event " << ++events;
    }
  ASSERT_TRUE(stream->Finish().ok());
  test::TempDir d;
  std::string out;
  const std::string serve = std::string(EFFORT_BINARY) + " serve --run " + run_dir() + " --address 127.0.0.1:0";
  const std::string cmd = "(" + serve + " > " + (d / "serve.out") + " 2> " + (d / "serve.err") + " & S=$!; " +
                          "for i in $(seq 600); do P=$(sed -n 's/.*listening on port //p' " + (d / "serve.out") +
                          "); [ -n \"$P\" ] && break; sleep 0.1; done; " + EFFORT_BINARY +
                          " client generate --target 127.0.0.1:$P --prompt 'a person waves' --out " + (d / "c.npy") +
                          "; echo client $?; kill -TERM $S; wait $S)";
  ASSERT_EQ(run_command(cmd, &out), 0) << out;
  EXPECT_TRUE(contains(out, "client 0")) << out;
  EXPECT_TRUE(contains(out, "generate 20/20")) << out;
  EXPECT_FALSE(contains(out, "/0 steps")) << out;
  const std::string err = read_file(d / "serve.err");
  EXPECT_TRUE(contains(err, "rpc=GenerateStream frames=120 steps=20 ")) << err;
}

// Ctrl-C at a terminal: the same graceful stop as SIGTERM, exit status 0. (A shell starts a
// background job with SIGINT ignored; the server takes it all the same.)
TEST(Serve, TheCliStopsGracefullyOnSigint) {
  test::TempDir d;
  std::string out;
  const std::string serve =
      std::string(EFFORT_BINARY) + " serve --run " + run_dir() + " --address 127.0.0.1:0 --http 127.0.0.1:0";
  const std::string cmd = "(" + serve + " > " + (d / "serve.out") + " 2> " + (d / "serve.err") + " & S=$!; " +
                          "for i in $(seq 600); do grep -q 'serving ' " + (d / "serve.err") +
                          " && break; sleep 0.1; done; " + "kill -INT $S; wait $S; echo server $?)";
  ASSERT_EQ(run_command(cmd, &out), 0) << out;
  const std::string err = read_file(d / "serve.err");
  EXPECT_TRUE(contains(out, "server 0")) << out << err;
  EXPECT_TRUE(contains(err, "serve: Interrupt; finishing the requests in flight")) << err;
  EXPECT_TRUE(contains(err, "serve: stopped")) << err;
}

TEST(Serve, TheCliServesAndStopsGracefullyOnSigterm) {
  test::TempDir d;
  test::write_text(d / "token", "tok-123\n");
  std::string out;
  // `effort serve` in the background; a client asks while SIGTERM arrives; the request finishes.
  std::string serve =
      std::string(EFFORT_BINARY) + " serve --run " + run_dir() + " --address 127.0.0.1:0 --token-file " + (d / "token");
  // 600 steps (about 6 s on a fast machine, its first progress line after 1 s): in flight when
  // SIGTERM comes, and done well inside the 60 s grace on a loaded machine.
  std::string client =
      std::string(EFFORT_BINARY) + " client generate --target 127.0.0.1:$P --token-file " + (d / "token") +
      " --prompt 'a person waves' --frames 200 --steps 600 --region right_upper=0 --out " + (d / "c.npy");
  std::string cmd = "(" + serve + " > " + (d / "serve.out") + " 2> " + (d / "serve.err") + " & S=$!; " +
                    "for i in $(seq 300); do P=$(sed -n 's/.*listening on port //p' " + (d / "serve.out") +
                    "); [ -n \"$P\" ] && break; sleep 0.1; done; " + EFFORT_BINARY +
                    " client info --target 127.0.0.1:$P --token-file " + (d / "token") + "; " +
                    // SIGTERM once the request is running: the client has printed its first
                    // step of progress (an observable event, not a guessed delay).
                    client + " > " + (d / "client.out") + " 2>&1 & C=$!; " +
                    "for i in $(seq 1200); do grep -q 'generate [0-9]*/600' " + (d / "client.out") +
                    " && break; sleep 0.1; done; " + "kill -TERM $S; wait $C; echo client $?; cat " +
                    (d / "client.out") + "; wait $S; echo server $?)";
  ASSERT_EQ(run_command(cmd, &out), 0) << out;
  std::string err = read_file(d / "serve.err");
  EXPECT_TRUE(contains(out, "model quickstart, conditioning ema")) << out;
  EXPECT_TRUE(contains(out, "right_upper")) << out;
  EXPECT_TRUE(contains(out, "client 0")) << out << err;
  EXPECT_TRUE(contains(out, "server 0")) << out << err;
  EXPECT_EQ(read_npy(d / "c.npy").shape[0], 200u);
  // The request was in flight when SIGTERM came, and it was finished before the server stopped.
  const size_t term = err.find("finishing the requests in flight"),
               done = err.find("rpc=GenerateStream frames=200 steps=600 done=600 batch=1");
  ASSERT_NE(term, std::string::npos) << err;
  ASSERT_NE(done, std::string::npos) << err;
  EXPECT_LT(term, done) << err;
  EXPECT_TRUE(contains(err.substr(done, 200), "status=OK")) << err;
  EXPECT_FALSE(contains(err, "tok-123")) << "the token is never logged";
  // No server there: the client says so and exits 1.
  EXPECT_EQ(run_cli("client info --target 127.0.0.1:1 --timeout 2", &out), 1);
  EXPECT_TRUE(contains(out, "127.0.0.1:1: ")) << out;
}

}  // namespace
}  // namespace effort
