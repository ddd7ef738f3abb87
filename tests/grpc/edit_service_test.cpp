// Editing and effort transfer over the wire (issue 25), on 127.0.0.1 with a tiny model trained
// by the test: Edit, EditStream and Transfer over gRPC give what the framework's edit and
// transfer give in-process; the HTTP routes give what gRPC gives, with per-step progress as
// server-sent events (a client that goes away cancels its call); a motion file uploads as the run
// reads it; and every bad edit, transfer and upload has its status, the server serving on.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/motion_file.h"
#include "framework/motion/npy.h"
#include "framework/sampling/effort_transfer.h"
#include "framework/sampling/motion_edit.h"
#include "services/motion_server.h"
#include "services/proto_convert.h"
#include "tests/grpc/tiny_run.h"
#include "tests/grpc/wire.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::max_abs_difference;

using test::from_json;
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Served {
  std::unique_ptr<MotionServer> server;
  std::unique_ptr<v1::MotionService::Stub> stub;
  std::unique_ptr<httplib::Client> http;
  explicit Served(ServeOptions o = {}) {
    o.address = "127.0.0.1:0";
    o.http_address = "127.0.0.1:0";
    server = std::make_unique<MotionServer>(test::tiny_served_run(), o);
    stub = v1::MotionService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));
    http = std::make_unique<httplib::Client>("127.0.0.1", server->http_port());
    http->set_read_timeout(120, 0);
  }
};

std::unique_ptr<grpc::ClientContext> context(double deadline_s = 120) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<long>(deadline_s * 1000)));
  return c;
}

// A real clip (HumanML3D's sample) as a client sends it: joints at 20 fps, `frames` of them.
v1::Motion clip_motion(int frames) {
  const MotionFile m =
      read_motion_file(test::hml_sample() + "/new_joint_vecs/012314.npy", SkeletonDef::builtin("smpl22"));
  NdArray f = m.features;
  f.shape[0] = static_cast<size_t>(frames);
  f.data.resize(static_cast<size_t>(frames) * hml::kFeatureDim);
  v1::Motion out;
  joints_to_proto(hml::recover_from_ric(f), kEffortFps, &out);
  return out;
}

// What the server makes of `m`: the same float positions, through the same feature pipeline.
NdArray features_of(const v1::Motion& m) {
  double fps = 0;
  const SkeletonDef sk = SkeletonDef::builtin("smpl22");
  return hml::extract_features(joints_from_proto(m, sk, 1000, &fps), sk).features;
}

v1::EditRequest edit_request(const v1::Motion& m, float strength, int steps = 6) {
  v1::EditRequest r;
  *r.mutable_motion() = m;
  r.mutable_request()->set_prompt("a person walks forward");
  r.mutable_request()->set_seed(5);
  r.mutable_request()->set_steps(steps);
  r.mutable_request()->set_effort_term(1);
  (*r.mutable_request()->mutable_regions())["left_upper"].set_scale(1.5f);
  r.set_strength(strength);
  r.set_keep_unnamed(true);
  return r;
}

double max_abs_difference(const v1::Motion& a, const Joints& b) {
  EXPECT_EQ(static_cast<size_t>(a.positions_size()), b.p.size() * 3);
  double d = 0;
  for (size_t i = 0; i < b.p.size() && 3 * i + 2 < static_cast<size_t>(a.positions_size()); ++i) {
    const int k = static_cast<int>(3 * i);
    d = std::max({d, std::abs(a.positions(k) - b.p[i].x), std::abs(a.positions(k + 1) - b.p[i].y),
                  std::abs(a.positions(k + 2) - b.p[i].z)});
  }
  return d;
}

void expect_effort(const google::protobuf::RepeatedPtrField<v1::RegionEffort>& got, const EffortTable& want) {
  ASSERT_EQ(static_cast<size_t>(got.size()), want.regions.size());
  for (size_t k = 0; k < want.regions.size(); ++k) {
    EXPECT_EQ(got[static_cast<int>(k)].region(), want.regions[k].name);
    EXPECT_NEAR(got[static_cast<int>(k)].peak(), want.regions[k].peak, 1e-5 + 1e-4 * want.regions[k].peak);
    EXPECT_NEAR(got[static_cast<int>(k)].collective(), want.regions[k].collective,
                1e-5 + 1e-4 * want.regions[k].collective);
  }
}

std::string to_json(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::MessageToJsonString(m, &out);
  return out;
}

struct Event {
  std::string name, data;
};

// A text/event-stream body as its events.
std::vector<Event> events_of(const std::string& body) {
  std::vector<Event> out;
  std::istringstream in(body);
  Event ev;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("event: ", 0) == 0) ev.name = line.substr(7);
    if (line.rfind("data: ", 0) == 0) ev.data = line.substr(6);
    if (line.empty() && !ev.name.empty()) out.push_back(ev), ev = {};
  }
  return out;
}

TEST(EditService, EditOverGrpcIsTheFrameworksEditAndStreamsItsSteps) {
  Served s;
  RunSampler local(test::tiny_served_run());
  const v1::Motion m = clip_motion(41);  // 40 feature frames: the VAE's multiple of 4
  const v1::EditRequest req = edit_request(m, 0.5f);
  v1::EditResponse got;
  grpc::Status st = s.stub->Edit(context().get(), req, &got);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EditOptions e{0.5, true};
  const EditOutcome want =
      edit_motion(local, local.resolve_edit(request_from_proto(req.request()), features_of(m)), features_of(m), e);
  EXPECT_EQ(got.result().motion().frames(), 40);
  EXPECT_LT(max_abs_difference(got.result().motion(), want.edited.joints), 1e-5);
  EXPECT_LT(max_abs_difference(got.input(), want.input), 1e-6);
  expect_effort(got.input_effort(), want.input_effort);
  expect_effort(got.result().measured(), want.edited.measured);
  expect_effort(got.result().requested(), want.edited.requested);
  EXPECT_NEAR(got.untouched_distance_m(), want.untouched_m, 1e-6);
  EXPECT_NEAR(got.reconstruction_distance_m(), want.reconstruction_m, 1e-6);
  EXPECT_GT(want.reconstruction_skate, 0) << "the clip's feet slide a little: a test of the value, not of zero";
  EXPECT_NEAR(got.foot_skate(), want.skate, 1e-7);
  EXPECT_NEAR(got.reconstruction_foot_skate(), want.reconstruction_skate, 1e-7);
  EXPECT_EQ(got.result().batch_size(), 1);
  // The named region was asked 1.5 times its own effort in the input.
  for (const auto& r : got.result().requested()) {
    if (r.region() != "left_upper") continue;
    for (const auto& i : got.input_effort())
      if (i.region() == "left_upper") {
        EXPECT_NEAR(r.peak(), 1.5 * i.peak(), 1e-4 * i.peak() + 1e-6);
      }
    EXPECT_EQ(r.peak_asked(), v1::ASKED_SCALE);
  }

  // The stream: one event per denoised step (half of 6 at strength 0.5), then the same edit.
  auto ctx = context();
  auto stream = s.stub->EditStream(ctx.get(), req);
  v1::EditEvent ev;
  std::vector<int> steps;
  v1::EditResponse streamed;
  while (stream->Read(&ev)) {
    if (ev.has_result()) {
      streamed = ev.result();
    } else {
      steps.push_back(ev.step());
      EXPECT_EQ(ev.steps(), 3);
    }
  }
  ASSERT_TRUE(stream->Finish().ok());
  EXPECT_EQ(steps, (std::vector<int>{1, 2, 3}));
  EXPECT_LT(max_abs_difference(streamed.result().motion(), got.result().motion()), 1e-6);

  // Strength 0: the VAE's reconstruction, with no step to report.
  v1::EditResponse zero;
  ASSERT_TRUE(s.stub->Edit(context().get(), edit_request(m, 0), &zero).ok());
  NdArray cut = features_of(m);
  cut.shape[0] = 40;
  cut.data.resize(40 * hml::kFeatureDim);
  EXPECT_LT(max_abs_difference(zero.result().motion(), local.reconstruct(cut).joints), 1e-5);
}

TEST(EditService, TransferOverGrpcIsTheFrameworksTransfer) {
  Served s;
  RunSampler local(test::tiny_served_run());
  const v1::Motion source = clip_motion(41);
  for (bool relative : {false, true}) {
    v1::TransferRequest req;
    *req.mutable_source() = source;
    req.mutable_request()->set_prompt("a person waves both hands");
    req.mutable_request()->set_seed(2);
    req.mutable_request()->set_steps(4);
    req.set_relative(relative);
    if (relative) req.set_source_prompt("a person walks forward");
    v1::TransferResponse got;
    grpc::Status st = s.stub->Transfer(context().get(), req, &got);
    ASSERT_TRUE(st.ok()) << st.error_message();
    const Transfer t = plan_transfer(local, request_from_proto(req.request()), features_of(source),
                                     relative ? TransferMode::kRelative : TransferMode::kAbsolute, req.source_prompt());
    const SampleResult want = local.generate(t.request);
    EXPECT_EQ(got.result().motion().frames(), 40) << "the source's length";
    EXPECT_LT(max_abs_difference(got.result().motion(), want.joints), 1e-5) << relative;
    expect_effort(got.source(), t.source);
    expect_effort(got.result().requested(), want.requested);
    EXPECT_EQ(got.source_typical_size() > 0, relative);
    if (relative) expect_effort(got.target_typical(), *t.target_typical);
  }
}

TEST(EditService, EveryBadEditTransferAndUploadHasItsStatusAndTheServerGoesOn) {
  Served s;
  const v1::Motion m = clip_motion(41);
  auto expect_edit = [&](v1::EditRequest r, const std::string& part) {
    v1::EditResponse out;
    grpc::Status st = s.stub->Edit(context().get(), r, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << part << ": " << st.error_message();
    EXPECT_TRUE(contains(st.error_message(), part)) << st.error_message();
  };
  v1::EditRequest r = edit_request(m, 0.5f);
  r.mutable_request()->set_frames(40);
  expect_edit(r, "request.frames");
  expect_edit(edit_request(m, 1.5f), "strength");
  expect_edit(edit_request(m, NAN), "strength");
  r = edit_request(m, 0.5f);
  r.mutable_request()->clear_prompt();
  expect_edit(r, "request.prompt");
  r = edit_request(m, 0.5f);
  r.mutable_motion()->set_joints(21);
  expect_edit(r, "motion.joints");
  r = edit_request(m, 0.5f);
  r.mutable_motion()->set_positions(7, NAN);
  expect_edit(r, "motion.positions");
  expect_edit(edit_request(clip_motion(3), 0.5f), "frames");  // 2 feature frames: none left at the VAE's multiple
  r = edit_request(m, 0.5f);
  (*r.mutable_request()->mutable_regions())["tail"].set_scale(2);
  expect_edit(r, "tail");
  r = edit_request(m, 0.5f);
  (*r.mutable_request()->mutable_regions())["left_upper"].set_scale(40);
  expect_edit(r, "allow_extrapolation");

  auto expect_transfer = [&](v1::TransferRequest t, const std::string& part) {
    v1::TransferResponse out;
    grpc::Status st = s.stub->Transfer(context().get(), t, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << part << ": " << st.error_message();
    EXPECT_TRUE(contains(st.error_message(), part)) << st.error_message();
  };
  v1::TransferRequest t;
  *t.mutable_source() = m;
  t.mutable_request()->set_prompt("a person waves");
  t.mutable_request()->set_steps(4);
  v1::TransferRequest bad = t;
  (*bad.mutable_request()->mutable_regions())["left_upper"].set_scale(2);
  expect_transfer(bad, "request.regions");
  bad = t;
  bad.set_relative(true);
  expect_transfer(bad, "source_prompt");
  bad = t;
  bad.mutable_source()->set_frames(3);
  expect_transfer(bad, "source.");
  bad = t;
  bad.mutable_request()->set_steps(-1);
  expect_transfer(bad, "steps");

  // Uploads: a format that is not one, bytes that are not the file they claim, a wrong shape.
  auto upload = [&](const std::string& format, const std::string& bytes) {
    return s.http->Post(("/api/import?format=" + format).c_str(), bytes, "application/octet-stream");
  };
  auto expect_upload = [&](httplib::Result res, const std::string& part) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << res->body;
    EXPECT_TRUE(contains(res->body, part)) << res->body;
  };
  expect_upload(upload("fbx", "x"), "fbx");
  expect_upload(upload("npy", "not an npy file"), ".npy");
  expect_upload(upload("bvh", "HIERARCHY\nROOT Hips\n{"), "bvh");
  // A BVH whose frame time would resample it to far more frames than the run takes: refused
  // before anything is resampled.
  std::string slow = read_file(test::samples() + "/dataset-1_bow_old_001.bvh");
  const size_t at = slow.find("Frame Time:");
  ASSERT_NE(at, std::string::npos);
  slow.replace(at, slow.find('\n', at) - at, "Frame Time: 10");
  expect_upload(upload("bvh", slow), "frames at 20 fps: more than the");
  NdArray wrong;
  wrong.shape = {10, 5};
  wrong.data.assign(50, 0.f);
  expect_upload(upload("npy", serialize_npy(wrong)), "263");
  // The edit stream refuses a bad request before its first step with the route's status.
  r = edit_request(m, 2.0f);
  auto res = s.http->Post("/api/edit/stream", to_json(r), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400) << res->body;
  EXPECT_TRUE(contains(res->body, "\"INVALID_ARGUMENT\"") && contains(res->body, "strength")) << res->body;

  v1::EditResponse ok;
  EXPECT_TRUE(s.stub->Edit(context().get(), edit_request(m, 0.5f), &ok).ok()) << "still serving";
}

TEST(EditService, HttpEditTransferAndImportAreGrpcsWithProgressAsServerSentEvents) {
  Served s;
  const v1::Motion m = clip_motion(41);
  const v1::EditRequest req = edit_request(m, 0.5f);
  v1::EditResponse grpc_edit;
  ASSERT_TRUE(s.stub->Edit(context().get(), req, &grpc_edit).ok());
  auto res = s.http->Post("/api/edit", to_json(req), "application/json");
  ASSERT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
  const auto http_edit = from_json<v1::EditResponse>(res->body);
  EXPECT_LT(max_abs_difference(http_edit.result().motion(), grpc_edit.result().motion()), 1e-6);
  EXPECT_LT(max_abs_difference(http_edit.input(), grpc_edit.input()), 1e-6);

  // Server-sent events: a step event per denoised step, then the result.
  res = s.http->Post("/api/edit/stream", to_json(req), "application/json");
  ASSERT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
  EXPECT_TRUE(contains(res->get_header_value("Content-Type"), "text/event-stream"));
  std::vector<Event> evs = events_of(res->body);
  ASSERT_EQ(evs.size(), 4u) << res->body;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(evs[static_cast<size_t>(i)].name, "step");
    const Json j = Json::parse(evs[static_cast<size_t>(i)].data);
    EXPECT_EQ(j["step"].get<int>(), i + 1);
    EXPECT_EQ(j["steps"].get<int>(), 3);
  }
  EXPECT_EQ(evs[3].name, "result");
  EXPECT_LT(max_abs_difference(from_json<v1::EditResponse>(evs[3].data).result().motion(), grpc_edit.result().motion()),
            1e-6);

  v1::GenerateRequest g;
  g.set_prompt("a person runs");
  g.set_frames(32);
  g.set_seed(4);
  g.set_steps(5);
  res = s.http->Post("/api/generate/stream", to_json(g), "application/json");
  ASSERT_TRUE(res && res->status == 200);
  evs = events_of(res->body);
  ASSERT_EQ(evs.size(), 6u) << res->body;
  EXPECT_EQ(evs[4].name, "step");
  EXPECT_EQ(evs[5].name, "result");
  v1::GenerateResponse plain;
  ASSERT_TRUE(s.stub->Generate(context().get(), g, &plain).ok());
  EXPECT_LT(max_abs_difference(from_json<v1::GenerateResponse>(evs[5].data).motion(), plain.motion()), 1e-6);

  v1::TransferRequest t;
  *t.mutable_source() = m;
  t.mutable_request()->set_prompt("a person waves both hands");
  t.mutable_request()->set_steps(4);
  v1::TransferResponse grpc_t;
  ASSERT_TRUE(s.stub->Transfer(context().get(), t, &grpc_t).ok());
  res = s.http->Post("/api/transfer", to_json(t), "application/json");
  ASSERT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
  EXPECT_LT(max_abs_difference(from_json<v1::TransferResponse>(res->body).result().motion(), grpc_t.result().motion()),
            1e-6);

  // Uploads: a joints .npy comes back as its features recover it (the frame an edit works in),
  // one frame shorter; a Bandai BVH comes back on the run's skeleton at 20 fps.
  Joints j(41, 22);
  {
    double fps = 0;
    j = joints_from_proto(m, SkeletonDef::builtin("smpl22"), 1000, &fps);
  }
  res = s.http->Post("/api/import?format=npy", serialize_npy(to_array(j)), "application/octet-stream");
  ASSERT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
  const auto imported = from_json<v1::Motion>(res->body);
  EXPECT_EQ(imported.frames(), 40);
  EXPECT_LT(max_abs_difference(imported, hml::recover_from_ric(features_of(m))), 1e-5);
  const std::string bvh = read_file(test::samples() + "/dataset-1_bow_old_001.bvh");
  res = s.http->Post("/api/import?format=bvh", bvh, "application/octet-stream");
  ASSERT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
  const auto from_bvh = from_json<v1::Motion>(res->body);
  EXPECT_EQ(from_bvh.joints(), 22);
  EXPECT_FLOAT_EQ(from_bvh.fps(), 20);
  EXPECT_GT(from_bvh.frames(), 40);
}

/// Posts `body` to `path` over a new connection and reads until `until` appears; the socket is
/// returned open.
int post_and_read_until(int port, const std::string& path, const std::string& body, const std::string& until,
                        std::string* got) {
  const int fd = test::send_to_loopback(port,
                                        "POST " + path +
                                            " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                                            "Content-Length: " +
                                            std::to_string(body.size()) + "\r\n\r\n" + body,
                                        60);
  test::read_until(fd, until, got);
  return fd;
}

TEST(EditService, StoppedEditsEndBetweenStepsAndFreeTheSampler) {
  test::CaptureStderr log;
  Served s;
  const v1::Motion m = clip_motion(41);
  // A deadline that passes mid-edit.
  v1::EditResponse out;
  grpc::Status st = s.stub->Edit(context(0.5).get(), edit_request(m, 1.0f, 1000), &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
  // A server-sent-events client that goes away after the first step.
  std::string got;
  const int fd = post_and_read_until(s.server->http_port(), "/api/edit/stream", to_json(edit_request(m, 1.0f, 1000)),
                                     "event: step", &got);
  EXPECT_TRUE(contains(got, "event: step")) << got;
  close(fd);
  // Both freed the sampler: an edit after them is served (the log lines below show each stopped
  // between steps, well before its 1000).
  bool served = false;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 100 && !served; ++i) {
    served = s.stub->Edit(context().get(), edit_request(m, 0.5f), &out).ok();
    if (!served) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(served);
  const std::string text = log.text();
  const std::string late = test::log_line(text, "Edit", "DEADLINE_EXCEEDED"),
                    gone = test::log_line(text, "EditStream", "CANCELLED");
  ASSERT_FALSE(late.empty()) << text;
  ASSERT_FALSE(gone.empty()) << text;
  for (const auto& line : {late, gone}) {
    EXPECT_EQ(test::field(line, "steps"), 1000) << line;
    EXPECT_GE(test::field(line, "done"), 1) << line;
    EXPECT_LT(test::field(line, "done"), 1000) << line;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0);
}

}  // namespace
}  // namespace effort
