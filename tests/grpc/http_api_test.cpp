// The HTTP/JSON front end on 127.0.0.1 with a tiny model: every route's happy path (Generate
// equal to the gRPC answer for the same request, effort of a motion equal to what generation
// measured, every export format), each bad-input class with its HTTP status and the server's
// message, the token, back-pressure (429), a draining server (503), and the page or its absence.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>
#include <vector>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/motion/npy.h"
#include "services/http_front.h"
#include "services/motion_server.h"
#include "services/proto_convert.h"
#include "services/request_gate.h"
#include "tests/grpc/tiny_run.h"
#include "tests/grpc/wire.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::from_json;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct HttpServed {
  std::unique_ptr<MotionServer> server;
  std::unique_ptr<httplib::Client> http;
  std::unique_ptr<v1::MotionService::Stub> stub;
  explicit HttpServed(ServeOptions o = {}) {
    o.address = "127.0.0.1:0";
    o.http_address = "127.0.0.1:0";
    server = std::make_unique<MotionServer>(test::tiny_served_run(), o);
    http = std::make_unique<httplib::Client>("127.0.0.1", server->http_port());
    http->set_read_timeout(120, 0);
    stub = v1::MotionService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));
  }
  httplib::Result post(const std::string& path, const std::string& body, const httplib::Headers& h = {}) {
    return http->Post(path.c_str(), h, body, "application/json");
  }
};

std::string motion_json(const v1::Motion& m) {
  v1::ComputeEffortRequest r;
  *r.mutable_motion() = m;
  std::string out;
  google::protobuf::util::MessageToJsonString(r, &out);
  return out;
}

/// Sends `request` as it is over a new connection and returns what the server answers, until
/// its JSON body is complete or it closes.
std::string raw_http(int port, const std::string& request) {
  std::string out;
  const int fd = test::send_to_loopback(port, request);
  test::read_until(fd, "}}", &out);
  if (fd >= 0) close(fd);
  return out;
}

const char* const kWave = R"({"prompt": "a person waves both hands", "frames": 30, "seed": 3, "steps": 4,
  "regions": {"right_upper": {"scale": 0}, "left_upper": {"absolute": {"peak": 0.05}}}})";

/// Expects an error answer: the status, the JSON error code and a part of the message.
void expect_error(const httplib::Result& r, int status, const std::string& code, const std::string& part) {
  ASSERT_TRUE(r) << "no answer";
  EXPECT_EQ(r->status, status) << r->body;
  const Json body = Json::parse(r->body, nullptr, false);
  ASSERT_TRUE(body.is_object() && body.contains("error")) << r->body;
  EXPECT_EQ(json_text(body["error"], "code"), code) << r->body;
  EXPECT_TRUE(contains(r->body, part)) << r->body;
}

TEST(HttpApi, EveryRouteAnswersAndGenerateEqualsGrpc) {
  HttpServed s;
  auto info = s.http->Get("/api/info");
  ASSERT_TRUE(info);
  ASSERT_EQ(info->status, 200) << info->body;
  auto mi = from_json<v1::ModelInfo>(info->body);
  ASSERT_EQ(mi.regions_size(), 7);
  EXPECT_EQ(mi.regions(0), "root");
  ASSERT_EQ(mi.skeleton().joints_size(), 22);
  EXPECT_EQ(mi.skeleton().parents(0), -1);
  EXPECT_EQ(mi.skeleton().parents(20), 18);  // l_wrist hangs from l_elbow
  EXPECT_EQ(mi.regions(mi.skeleton().joint_regions(20)), "left_upper");
  EXPECT_EQ(mi.regions(mi.skeleton().joint_regions(15)), "head");
  EXPECT_GT(mi.max_frames(), 0);

  auto gen = s.post("/api/generate", kWave);
  ASSERT_TRUE(gen);
  ASSERT_EQ(gen->status, 200) << gen->body;
  auto g = from_json<v1::GenerateResponse>(gen->body);
  ASSERT_EQ(g.motion().frames(), 32);
  ASSERT_EQ(g.motion().positions_size(), 32 * 22 * 3);
  ASSERT_EQ(g.measured_size(), 7);
  for (const auto& r : g.requested()) {
    if (r.region() == "left_upper") {
      EXPECT_NEAR(r.peak(), 0.05, 1e-6);
    }
  }

  // The same request over gRPC: the same sampler, so the same motion.
  v1::GenerateRequest q = from_json<v1::GenerateRequest>(kWave);
  grpc::ClientContext ctx;
  v1::GenerateResponse viagrpc;
  ASSERT_TRUE(s.stub->Generate(&ctx, q, &viagrpc).ok());
  ASSERT_EQ(viagrpc.motion().positions_size(), g.motion().positions_size());
  for (int i = 0; i < g.motion().positions_size(); ++i)
    ASSERT_FLOAT_EQ(viagrpc.motion().positions(i), g.motion().positions(i)) << i;

  // Effort of the generated motion is what generation measured.
  auto eff = s.post("/api/effort", motion_json(g.motion()));
  ASSERT_TRUE(eff);
  ASSERT_EQ(eff->status, 200) << eff->body;
  auto e = from_json<v1::ComputeEffortResponse>(eff->body);
  ASSERT_EQ(e.regions_size(), 7);
  for (int r = 0; r < 7; ++r) {
    EXPECT_EQ(e.regions(r).region(), g.measured(r).region());
    EXPECT_NEAR(e.regions(r).peak(), g.measured(r).peak(), 1e-5);
    EXPECT_NEAR(e.regions(r).collective(), g.measured(r).collective(), 1e-3);
  }

  // Exports: a .npy of exactly the positions, a BVH and a GIF.
  auto npy = s.post("/api/export?format=npy", motion_json(g.motion()));
  ASSERT_TRUE(npy);
  ASSERT_EQ(npy->status, 200) << npy->body;
  EXPECT_TRUE(contains(npy->get_header_value("Content-Disposition"), "motion.npy"));
  NdArray a = parse_npy(npy->body, "export");
  ASSERT_EQ(a.shape, (std::vector<size_t>{32, 22, 3}));
  for (int i = 0; i < 32 * 66; ++i) ASSERT_FLOAT_EQ(static_cast<float>(a.data[i]), g.motion().positions(i));
  auto bvh = s.post("/api/export?format=bvh", motion_json(g.motion()));
  ASSERT_TRUE(bvh);
  EXPECT_EQ(bvh->status, 200);
  EXPECT_EQ(bvh->body.rfind("HIERARCHY", 0), 0u) << bvh->body.substr(0, 40);
  EXPECT_TRUE(contains(bvh->body, "Frames: 32"));
  auto gif = s.post("/api/export?format=gif", motion_json(g.motion()));
  ASSERT_TRUE(gif);
  EXPECT_EQ(gif->status, 200);
  EXPECT_EQ(gif->body.rfind("GIF89a", 0), 0u);
  EXPECT_EQ(gif->get_header_value("Content-Type"), "image/gif");
}

TEST(HttpApi, EveryBadInputClassHasItsStatusAndTheServerGoesOn) {
  HttpServed s;
  expect_error(s.post("/api/generate", "{\"prompt\": \"a person walks\""), 400, "INVALID_ARGUMENT",
               "not a valid JSON GenerateRequest");
  expect_error(s.post("/api/generate", ""), 400, "INVALID_ARGUMENT", "the request body is empty");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frame": 40})"), 400, "INVALID_ARGUMENT",
               "frame");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frames": "many"})"), 400, "INVALID_ARGUMENT",
               "frames");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frames": 5000})"), 400, "INVALID_ARGUMENT",
               "frames: 5000 is outside the allowed range");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frames": 40, "scale": "NaN"})"), 400,
               "INVALID_ARGUMENT", "scale");
  expect_error(
      s.post("/api/generate", R"({"prompt": "a person walks", "frames": 40, "regions": {"left_arm": {"scale": 1.2}}})"),
      400, "INVALID_ARGUMENT", "left_arm");
  expect_error(
      s.post("/api/generate", R"({"prompt": "a person walks", "frames": 40, "regions": {"head": {"scale": -1}}})"), 400,
      "INVALID_ARGUMENT", "head");
  expect_error(
      s.post("/api/generate", R"({"prompt": "a person walks", "frames": 40, "regions": {"head": {"absolute": {}}}})"),
      400, "INVALID_ARGUMENT", "gives neither peak nor collective");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "steps": 100000})"), 400, "INVALID_ARGUMENT",
               "steps");
  expect_error(s.post("/api/generate", "[1, 2, 3]"), 400, "INVALID_ARGUMENT", "not a valid JSON");

  v1::Motion bad;
  bad.set_frames(3);
  bad.set_joints(21);
  for (int i = 0; i < 3 * 21 * 3; ++i) bad.add_positions(0);
  expect_error(s.post("/api/effort", motion_json(bad)), 400, "INVALID_ARGUMENT", "the SMPL-22 skeleton has 22");
  bad.set_joints(22);
  expect_error(s.post("/api/effort", motion_json(bad)), 400, "INVALID_ARGUMENT", "motion");
  v1::Motion nan;
  nan.set_frames(2);
  nan.set_joints(22);
  for (int i = 0; i < 2 * 66; ++i) nan.add_positions(i == 5 ? std::nanf("") : 0.f);
  expect_error(s.post("/api/effort", motion_json(nan)), 400, "INVALID_ARGUMENT", "motion");
  expect_error(s.post("/api/export?format=fbx", motion_json(nan)), 400, "INVALID_ARGUMENT",
               "'fbx' is not one of npy, bvh, gif");
  expect_error(s.post("/api/export", motion_json(nan)), 400, "INVALID_ARGUMENT", "give ?format=npy, bvh or gif");
  v1::Motion huge;
  huge.set_frames(50000);
  huge.set_joints(22);
  expect_error(s.post("/api/export?format=gif", motion_json(huge)), 400, "INVALID_ARGUMENT", "motion.frames");

  expect_error(s.http->Get("/api/nothing"), 404, "NOT_FOUND", "/api/nothing is not a route");
  auto wrong_method = s.http->Get("/api/generate");
  ASSERT_TRUE(wrong_method);
  EXPECT_EQ(wrong_method->status, 404);

  // A body over the limit is refused before it is parsed.
  ServeOptions small;
  small.max_message_bytes = 1000;
  HttpServed t(small);
  expect_error(t.post("/api/generate", "{\"prompt\": \"" + std::string(5000, 'a') + "\"}"), 413, "RESOURCE_EXHAUSTED",
               "over the limit");
  // Bodies that would dodge the limit: chunked, length-less and compressed ones are refused on
  // their headers (sent alone here, so that the answer cannot race an unread body).
  const std::string chunked = raw_http(
      t.server->http_port(), "POST /api/generate HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n");
  EXPECT_EQ(chunked.rfind("HTTP/1.1 411", 0), 0u) << chunked;
  EXPECT_TRUE(contains(chunked, "chunked bodies are not accepted")) << chunked;
  const std::string lengthless =
      raw_http(t.server->http_port(), "POST /api/generate HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(lengthless.rfind("HTTP/1.1 411", 0), 0u) << lengthless;
  EXPECT_TRUE(contains(lengthless, "a POST needs a Content-Length")) << lengthless;
  const std::string gzip = raw_http(
      t.server->http_port(),
      "POST /api/generate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 20\r\nContent-Encoding: gzip\r\n\r\n");
  EXPECT_EQ(gzip.rfind("HTTP/1.1 415", 0), 0u) << gzip;
  EXPECT_TRUE(contains(gzip, "Content-Encoding 'gzip' is not accepted")) << gzip;

  // More classes: signs, nesting, infinities, bytes that are not UTF-8, a oneof given twice.
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "seed": -3})"), 400, "INVALID_ARGUMENT", "seed");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frames": -40})"), 400, "INVALID_ARGUMENT",
               "frames");
  expect_error(s.post("/api/generate", std::string(200, '[') + std::string(200, ']')), 400, "INVALID_ARGUMENT",
               "not a valid JSON");
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "guidance": "Infinity"})"), 400,
               "INVALID_ARGUMENT", "guidance");
  expect_error(s.post("/api/generate", "{\"prompt\": \"a person \xff\xfe walks\"}"), 400, "INVALID_ARGUMENT", "");
  expect_error(s.post("/api/generate",
                      R"({"prompt": "a person walks", "regions": {"head": {"scale": 1, "absolute": {"peak": 0.1}}}})"),
               400, "INVALID_ARGUMENT", "");

  // ... and the first server still serves.
  auto ok = s.post("/api/generate", R"({"prompt": "a person walks", "frames": 24, "steps": 2})");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
}

TEST(HttpApi, TheBearerTokenIsRequiredOnEveryRoute) {
  ServeOptions o;
  o.token = "s3cret";
  HttpServed s(o);
  expect_error(s.http->Get("/api/info"), 401, "UNAUTHENTICATED", "Bearer");
  expect_error(s.post("/api/generate", kWave), 401, "UNAUTHENTICATED", "Bearer");
  expect_error(s.post("/api/generate", kWave, {{"Authorization", "Bearer wrong"}}), 401, "UNAUTHENTICATED", "Bearer");
  auto ok = s.http->Get("/api/info", {{"Authorization", "Bearer s3cret"}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
}

TEST(HttpApi, BackPressureIs429AndADrainingServerIs503) {
  ServeOptions o;
  o.host.max_inflight = 1;
  o.host.max_batch = 1;
  HttpServed s(o);
  // A long request over gRPC fills the one slot (its stream tells when it is being sampled).
  grpc::ClientContext long_ctx;
  v1::GenerateRequest slow =
      from_json<v1::GenerateRequest>(R"({"prompt": "a person runs", "frames": 200, "steps": 1000})");
  auto stream = s.stub->GenerateStream(&long_ctx, slow);
  v1::GenerateEvent ev;
  ASSERT_TRUE(stream->Read(&ev));
  expect_error(s.post("/api/generate", kWave), 429, "RESOURCE_EXHAUSTED", "requests in flight");
  // An upload is work in flight too: with the slot taken it is refused before it is read.
  expect_error(s.http->Post("/api/import?format=bvh", std::string(1000, ' '), "application/octet-stream"), 429,
               "RESOURCE_EXHAUSTED", "requests in flight");
  // While the server drains, new work is refused with 503 and the request in flight goes on.
  auto stopping = std::async(std::launch::async, [&] { s.server->shutdown(); });
  // The drain has begun once the server refuses new work (no fixed wait: polled until it says so).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (auto r = s.http->Get("/api/info"); !(r && r->status == 503) && std::chrono::steady_clock::now() < until;
       r = s.http->Get("/api/info"))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(stopping.wait_for(std::chrono::seconds(0)), std::future_status::timeout)
      << "the drain ended with a request in flight";
  expect_error(s.post("/api/generate", kWave), 503, "UNAVAILABLE", "shutting down");
  expect_error(s.http->Get("/api/info"), 503, "UNAVAILABLE", "shutting down");
  long_ctx.TryCancel();
  while (stream->Read(&ev)) {}
  stopping.get();
}

// The peak resident memory of this process so far (VmHWM), in bytes.
long peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6)) * 1024;
  return -1;
}

/// The value of one series in a Prometheus text (-1 when it is not there).
double sample_of(const std::string& text, const std::string& series);

// A real Bandai hierarchy with two frames of data whose header claims 1.5 million frames: a
// few kB that a reader trusting the header would answer with about 860 MB.
std::string header_bomb_bvh() {
  const std::string real = read_file(test::samples() + "/dataset-2_walk_normal_001.bvh");
  const size_t motion = real.find("MOTION"), time = real.find("Frame Time:", motion);
  const size_t first = real.find('\n', time) + 1;
  const size_t third = real.find('\n', real.find('\n', first) + 1) + 1;
  return real.substr(0, motion) + "MOTION\nFrames: 1500000\n" + real.substr(time, first - time) +
         real.substr(first, third - first);
}

TEST(HttpApi, HeaderBombUploadsAreRefusedAtOnceWithoutTheMemoryTheyClaim) {
  HttpServed s;
  const std::string bomb = header_bomb_bvh();
  ASSERT_LT(bomb.size(), 8000u);
  const long before = peak_rss_bytes();
  ASSERT_GT(before, 0);
  std::vector<std::future<std::pair<int, double>>> calls;
  for (int i = 0; i < 8; ++i)
    calls.push_back(std::async(std::launch::async, [&] {
      httplib::Client c("127.0.0.1", s.server->http_port());
      c.set_read_timeout(60, 0);
      c.set_keep_alive(true);
      // Connected first (the connection is kept): the bound is on the upload's answer alone.
      EXPECT_TRUE(c.Get("/api/info"));
      const auto t0 = std::chrono::steady_clock::now();
      auto r = c.Post("/api/import?format=bvh", bomb, "application/octet-stream");
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_TRUE(r && contains(r->body, "hold at most")) << (r ? r->body : "no answer");
      return std::make_pair(r ? r->status : 0, took);
    }));
  for (auto& c : calls) {
    const auto [status, took] = c.get();
    EXPECT_EQ(status, 400);
    // The whole exchange, the client's connection and scheduling included: loosely bounded.
    EXPECT_LT(took, 5.0) << "a refused upload took " << took << " s";
  }
  // The server's own clock, from each upload's arrival to its answer: every one under 1 s.
  auto m = s.http->Get("/metrics");
  ASSERT_TRUE(m && m->status == 200);
  EXPECT_EQ(sample_of(m->body, R"(effort_request_seconds_bucket{rpc="ImportMotion",le="1"})"), 8) << m->body;
  EXPECT_LT(peak_rss_bytes() - before, 200L << 20) << "peak RSS grew from " << before << " to " << peak_rss_bytes();
}

TEST(HttpApi, AForeignHostOriginOrBodyTypeIsRefused) {
  ServeOptions o;
  o.allowed_hosts = {"studio.example", ".lab.example"};
  HttpServed s(o);
  const std::string port = std::to_string(s.server->http_port());
  auto get_info = [&](const std::string& host) { return s.http->Get("/api/info", {{"Host", host}}); };
  // DNS rebinding: a page of attacker.example whose name now points here.
  expect_error(get_info("attacker.example"), 421, "PERMISSION_DENIED", "Host 'attacker.example'");
  expect_error(get_info("attacker.example:" + port), 421, "PERMISSION_DENIED", "not a name this server answers to");
  expect_error(get_info("localhost.attacker.example"), 421, "PERMISSION_DENIED", "");
  for (const std::string& ok :
       std::vector<std::string>{"127.0.0.1:" + port, "localhost:" + port, "LOCALHOST", "[::1]:" + port,
                                "studio.example", "a.lab.example:443", "lab.example", "x.localhost"}) {
    auto r = get_info(ok);
    ASSERT_TRUE(r) << ok;
    EXPECT_EQ(r->status, 200) << ok << ": " << r->body;
  }
  // A cross-site POST: a foreign Origin, or a body type a page may send without asking.
  const std::string self = "http://127.0.0.1:" + port;
  expect_error(s.post("/api/generate", kWave, {{"Origin", "http://attacker.example"}}), 403, "PERMISSION_DENIED",
               "Origin 'http://attacker.example' is another site");
  expect_error(s.post("/api/generate", kWave, {{"Origin", "http://127.0.0.1:1"}}), 403, "PERMISSION_DENIED", "");
  expect_error(s.post("/api/generate", kWave, {{"Origin", "null"}}), 403, "PERMISSION_DENIED", "");
  expect_error(s.http->Post("/api/generate", kWave, "text/plain"), 415, "INVALID_ARGUMENT",
               "Content-Type 'text/plain' is not accepted here: send application/json");
  expect_error(s.http->Post("/api/generate", kWave, "application/x-www-form-urlencoded"), 415, "INVALID_ARGUMENT", "");
  expect_error(s.http->Post("/api/import?format=bvh", "x", "text/plain"), 415, "INVALID_ARGUMENT",
               "send application/octet-stream");
  // The studio's own page, a listed host's page (a reverse proxy's name) and scripts go on.
  for (const httplib::Headers& h : {httplib::Headers{{"Origin", self}},
                                    httplib::Headers{{"Origin", "https://studio.example"}}, httplib::Headers{}}) {
    auto r = s.http->Post("/api/generate", h, R"({"prompt": "a person walks", "frames": 24, "steps": 2})",
                          "application/json; charset=utf-8");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << r->body;
  }
}

// A refused request's body is never read as a request of its own: a cross-site page may send a
// text/plain POST whose body is a complete JSON request, and that one must not run.
TEST(HttpApi, ARefusedBodyCannotCarryASecondRequest) {
  HttpServed s;
  const std::string inner = std::string("POST /api/generate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: ") +
                            "application/json\r\nContent-Length: " + std::to_string(std::strlen(kWave)) + "\r\n\r\n" +
                            kWave;
  const std::string body = std::string(5000, ' ') + "\r\n" + inner;
  std::string got;
  const int fd = test::send_to_loopback(s.server->http_port(),
                                        "POST /api/generate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: text/plain\r\n"
                                        "Content-Length: " +
                                            std::to_string(body.size()) + "\r\n\r\n" + body);
  ASSERT_GE(fd, 0);
  test::read_until(fd, "no-such-marker", &got);  // until the server closes
  close(fd);
  size_t answers = 0;
  for (size_t at = got.find("HTTP/1.1 "); at != std::string::npos; at = got.find("HTTP/1.1 ", at + 1)) ++answers;
  EXPECT_EQ(answers, 1u) << got;
  EXPECT_EQ(got.rfind("HTTP/1.1 415", 0), 0u) << got;
  EXPECT_FALSE(contains(got, "\"motion\"")) << "the smuggled request ran: " << got;
}

TEST(HttpApi, LoopbackAddressesAndAllowedHostsAreReadAsWritten) {
  for (const char* yes : {"127.0.0.1:8080", "127.3.2.1:1", "localhost:80", "[::1]:8080", "[::ffff:127.0.0.1]:80"})
    EXPECT_TRUE(loopback_address(yes)) << yes;
  for (const char* no : {"0.0.0.0:8080", "[::]:80", "192.168.1.5:80", "example.org:80", ":80", "[::ffff:10.0.0.1]:1"})
    EXPECT_FALSE(loopback_address(no)) << no;
  for (const std::string bad : {"", "studio.example:443", "https://studio.example", "."}) {
    ServeOptions o;
    o.address = "";
    o.http_address = "127.0.0.1:0";
    o.allowed_hosts = {bad};
    try {
      MotionServer m(test::tiny_served_run(), o);
      ADD_FAILURE() << "--allowed-host '" << bad << "' was taken";
    } catch (const Error& e) {
      EXPECT_TRUE(contains(e.what(), "--allowed-host")) << e.what();
    }
  }
}

TEST(HttpApi, AnAddressOtherMachinesReachNeedsATokenOrTheExplicitFlag) {
  {
    // gRPC alone, on every interface: the same rule.
    ServeOptions g;
    g.address = "0.0.0.0:0";
    try {
      MotionServer refused(test::tiny_served_run(), g);
      ADD_FAILURE() << "gRPC on 0.0.0.0 without a token was served";
    } catch (const Error& e) {
      EXPECT_TRUE(contains(e.what(), "--address")) << e.what();
    }
  }
  ServeOptions o;
  o.address = "";
  o.http_address = "0.0.0.0:0";
  try {
    MotionServer refused(test::tiny_served_run(), o);
    FAIL() << "0.0.0.0 without a token was served";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), "--token-file")) << e.what();
    EXPECT_TRUE(contains(e.what(), "--allow-unauthenticated")) << e.what();
  }
  test::CaptureStderr err;
  o.allow_unauthenticated = true;
  MotionServer open(test::tiny_served_run(), o);
  EXPECT_GT(open.http_port(), 0);
  EXPECT_TRUE(contains(err.text(), "anyone who can reach this machine")) << err.text();
  open.shutdown();
  o.allow_unauthenticated = false;
  o.token = "t";
  MotionServer guarded(test::tiny_served_run(), o);
  EXPECT_GT(guarded.http_port(), 0);
  guarded.shutdown();
}

/// The value of the sample `series` (name and labels, as written) in a Prometheus text; -1 if absent.
double sample_of(const std::string& text, const std::string& series) {
  const std::string at = "\n" + series + " ";
  const size_t i = ("\n" + text).find(at);
  return i == std::string::npos ? -1 : std::stod(text.substr(i + at.size() - 1));
}

struct Scrape {
  HttpServed& s;
  std::string text() {
    auto r = s.http->Get("/metrics");
    EXPECT_TRUE(r && r->status == 200) << (r ? r->body : "no answer");
    EXPECT_TRUE(r && contains(r->get_header_value("Content-Type"), "text/plain; version=0.0.4"));
    return r ? r->body : "";
  }
  double steps() { return sample_of(text(), "effort_sampler_steps_total"); }
};

TEST(HttpApi, MetricsCountRequestsStepsBatchesAndStops) {
  HttpServed s;
  Scrape scrape{s};
  const double before = scrape.steps();
  ASSERT_EQ(before, 0);
  auto ok = s.post("/api/generate", kWave);  // 4 steps
  ASSERT_TRUE(ok && ok->status == 200);
  expect_error(s.post("/api/generate", R"({"prompt": "a person walks", "frames": -40})"), 400, "INVALID_ARGUMENT", "");
  const std::string t = scrape.text();
  EXPECT_EQ(sample_of(t, "effort_sampler_steps_total"), 4) << t;
  EXPECT_EQ(sample_of(t, R"(effort_requests_total{transport="http",rpc="Generate",status="OK"})"), 1) << t;
  EXPECT_EQ(sample_of(t, R"(effort_requests_total{transport="http",rpc="Generate",status="INVALID_ARGUMENT"})"), 1);
  EXPECT_EQ(sample_of(t, R"(effort_request_seconds_count{rpc="Generate"})"), 2) << t;
  EXPECT_EQ(sample_of(t, R"(effort_request_seconds_bucket{rpc="Generate",le="+Inf"})"), 2) << t;
  EXPECT_EQ(sample_of(t, R"(effort_batch_size_bucket{le="1"})"), 1) << t;
  EXPECT_EQ(sample_of(t, "effort_queue_wait_seconds_count"), 1) << t;
  EXPECT_EQ(sample_of(t, "effort_inflight_requests"), 0) << t;
  EXPECT_EQ(sample_of(t, "effort_queued_requests"), 0) << t;
  EXPECT_EQ(sample_of(t, "effort_model_loaded"), 1) << t;
  EXPECT_TRUE(contains(t, "# TYPE effort_request_seconds histogram")) << t;
  // A foreign Host cannot read them either.
  expect_error(s.http->Get("/metrics", {{"Host", "attacker.example"}}), 421, "PERMISSION_DENIED", "");
}

// A request given up on stops adding to the steps counter: it ends long before its 1,000 steps,
// and once the server has recorded the stop nothing more of it is computed: a 2-step request
// sampled after it adds exactly its 2. For a batched Generate and an Edit over gRPC, and over
// HTTP every sampling route whose client went away (Generate and Edit, plain and streamed, and
// Transfer).
TEST(HttpApi, AStoppedRequestStopsAddingSamplerSteps) {
  HttpServed s;
  Scrape scrape{s};
  const char* const kShort = R"({"prompt": "a person walks", "frames": 24, "steps": 2})";
  // Waits (on the server's own counters) until `series` reaches `n`: the stop is recorded.
  auto wait_for = [&](const std::string& series, double n) {
    for (int i = 0; i < 4000 && sample_of(scrape.text(), series) < n; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_EQ(sample_of(scrape.text(), series), n) << series;
  };
  auto check_stopped = [&](double at_cancel, const char* what) {
    // The cancel reached the server long before the request's 1,000 steps (the bound from the
    // cancel itself is the next assertion's: nothing after the recorded stop).
    const double at_stop = scrape.steps();
    EXPECT_LT(at_stop - at_cancel, 500) << what << " went on sampling after its cancel";
    auto r = s.post("/api/generate", kShort);
    EXPECT_TRUE(r && r->status == 200);
    EXPECT_EQ(scrape.steps() - at_stop, 2) << what << " sampled after its stop was recorded";
  };
  const std::string gen_stops = R"(effort_stopped_total{rpc="GenerateStream",status="CANCELLED",stage="sampling"})";
  const v1::GenerateRequest slow =
      from_json<v1::GenerateRequest>(R"({"prompt": "a person runs", "frames": 200, "steps": 1000})");
  {
    grpc::ClientContext ctx;
    auto stream = s.stub->GenerateStream(&ctx, slow);
    v1::GenerateEvent ev;
    ASSERT_TRUE(stream->Read(&ev) && stream->Read(&ev));
    const double at_cancel = scrape.steps();
    ctx.TryCancel();
    while (stream->Read(&ev)) {}
    wait_for(gen_stops, 1);
    check_stopped(at_cancel, "the cancelled Generate");
  }
  {
    auto base = s.post("/api/generate", kShort);
    ASSERT_TRUE(base && base->status == 200);
    v1::EditRequest edit;
    *edit.mutable_motion() = from_json<v1::GenerateResponse>(base->body).motion();
    *edit.mutable_request() = from_json<v1::GenerateRequest>(R"({"prompt": "a person walks", "steps": 1000})");
    edit.set_strength(1);
    grpc::ClientContext ctx;
    auto stream = s.stub->EditStream(&ctx, edit);
    v1::EditEvent ev;
    ASSERT_TRUE(stream->Read(&ev) && stream->Read(&ev));
    const double at_cancel = scrape.steps();
    ctx.TryCancel();
    while (stream->Read(&ev)) {}
    wait_for(R"(effort_stopped_total{rpc="EditStream",status="CANCELLED",stage="sampling"})", 1);
    check_stopped(at_cancel, "the cancelled Edit");
  }
  {
    // The HTTP client reads its first step event and goes away: the server hears of it when a
    // step event cannot be written (TCP tells the writer on a write after the peer's reset), so
    // the bound is counted from then, not from the close.
    const std::string body = R"({"prompt": "a person runs", "frames": 200, "steps": 1000})";
    const int fd = test::send_to_loopback(s.server->http_port(),
                                          "POST /api/generate/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
                                          "application/json\r\nContent-Length: " +
                                              std::to_string(body.size()) + "\r\n\r\n" + body);
    ASSERT_GE(fd, 0);
    std::string got;
    test::read_until(fd, "event: step", &got);
    ASSERT_TRUE(contains(got, "event: step")) << got;
    close(fd);
    wait_for(gen_stops, 2);
    const double at_stop = scrape.steps();
    EXPECT_LT(at_stop, 3 * 1000);
    auto r = s.post("/api/generate", kShort);
    EXPECT_TRUE(r && r->status == 200);
    EXPECT_EQ(scrape.steps() - at_stop, 2) << "the abandoned stream sampled after its stop was recorded";
  }
  // A client that goes away while its call samples, on every other sampling route (plain ones
  // and the edit's stream): the server asks the connection at each step, so the call ends as a
  // cancelled one and nothing more of it is computed.
  // `stops`: the count of the rpc's cancellations once this one is recorded.
  auto abandon = [&](const std::string& path, const std::string& body, const std::string& rpc, double stops) {
    const double before = scrape.steps();
    const int fd = test::send_to_loopback(s.server->http_port(), "POST " + path +
                                                                     " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
                                                                     "application/json\r\nContent-Length: " +
                                                                     std::to_string(body.size()) + "\r\n\r\n" + body);
    ASSERT_GE(fd, 0);
    // It is sampling once the server's counter moves.
    for (int i = 0; i < 4000 && scrape.steps() == before; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_GT(scrape.steps(), before) << path << " never started sampling";
    const double at_close = scrape.steps();
    close(fd);
    wait_for(R"(effort_stopped_total{rpc=")" + rpc + R"(",status="CANCELLED",stage="sampling"})", stops);
    check_stopped(at_close, path.c_str());
  };
  abandon("/api/generate", R"({"prompt": "a person runs", "frames": 200, "steps": 1000})", "Generate", 1);
  auto base = s.post("/api/generate", kShort);
  ASSERT_TRUE(base && base->status == 200);
  v1::EditRequest edit;
  *edit.mutable_motion() = from_json<v1::GenerateResponse>(base->body).motion();
  *edit.mutable_request() = from_json<v1::GenerateRequest>(R"({"prompt": "a person walks", "steps": 1000})");
  edit.set_strength(1);
  std::string edit_json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(edit, &edit_json).ok());
  abandon("/api/edit", edit_json, "Edit", 1);
  abandon("/api/edit/stream", edit_json, "EditStream", 2);  // the second: the gRPC one came first
  v1::TransferRequest transfer;
  *transfer.mutable_source() = edit.motion();
  *transfer.mutable_request() =
      from_json<v1::GenerateRequest>(R"({"prompt": "a person runs", "frames": 200, "steps": 1000})");
  std::string transfer_json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(transfer, &transfer_json).ok());
  abandon("/api/transfer", transfer_json, "Transfer", 1);
}

// A client that trickles its request (slowloris) is cut at the read deadline however often its
// bytes come, so it holds a worker for that long at most: with more such clients than the
// server has HTTP workers, each is cut and a whole request is answered afterwards. (The
// per-read timeout alone never cuts them: each sends a header line every 100 ms.)
TEST(HttpApi, ASlowClientIsCutAtTheReadDeadlineAndHoldsNoWorker) {
  ServeOptions o;
  o.http_read_timeout_s = 1;
  o.host.max_inflight = 1;  // 9 HTTP workers
  HttpServed s(o);
  constexpr int kSlow = 12;
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> fds;
  for (int i = 0; i < kSlow; ++i) {
    fds.push_back(test::send_to_loopback(s.server->http_port(), "POST /api/generate HTTP/1.1\r\n"));
    ASSERT_GE(fds.back(), 0);
  }
  // Cut: the server closed (a read gives 0) or reset (a send fails) the connection.
  auto cut = [](int fd) {
    char c;
    const ssize_t n = ::recv(fd, &c, 1, MSG_DONTWAIT | MSG_PEEK);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) ||
           ::send(fd, "X-Slow: 1\r\n", 11, MSG_NOSIGNAL) < 0;
  };
  std::vector<bool> gone(kSlow, false);
  int cuts = 0;
  double first_cut_s = -1;
  for (int round = 0; cuts < kSlow && round < 600; ++round) {  // the clients' own pace: 60 s at most
    for (int i = 0; i < kSlow; ++i)
      if (!gone[i] && cut(fds[i])) {
        gone[i] = true, ++cuts;
        if (first_cut_s < 0)
          first_cut_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (int fd : fds) close(fd);
  EXPECT_EQ(cuts, kSlow) << "slow clients still connected after 60 s";
  EXPECT_GE(first_cut_s, 0.9) << "a client was cut before its read deadline";
  auto r = s.http->Get("/api/info");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
}

// --http with --tls-cert/--tls-key is HTTPS: a client that trusts the certificate gets answers,
// a plaintext one gets none.
TEST(HttpApi, HttpsWithTheSameCertificateAsGrpc) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(test::run_command("openssl req -x509 -newkey rsa:2048 -nodes -keyout " + (d / "key.pem") + " -out " +
                                  (d / "cert.pem") +
                                  " -days 1 -subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1",
                              &out),
            0)
      << out;
  ServeOptions o;
  o.address = "";
  o.http_address = "127.0.0.1:0";
  o.tls_cert = d / "cert.pem";
  o.tls_key = d / "key.pem";
  MotionServer server(test::tiny_served_run(), o);
  httplib::SSLClient tls("localhost", server.http_port());
  tls.set_ca_cert_path((d / "cert.pem").c_str());
  tls.enable_server_certificate_verification(true);
  auto info = tls.Get("/api/info");
  ASSERT_TRUE(info) << httplib::to_string(info.error());
  EXPECT_EQ(info->status, 200) << info->body;
  auto gen = tls.Post("/api/generate", R"({"prompt": "a person walks", "frames": 24, "steps": 2})", "application/json");
  ASSERT_TRUE(gen);
  EXPECT_EQ(gen->status, 200) << gen->body;
  httplib::Client plain("127.0.0.1", server.http_port());
  plain.set_read_timeout(5, 0);
  auto none = plain.Get("/api/info");
  EXPECT_TRUE(!none || none->status != 200);
  // A key that is not one is refused at start, naming the files.
  write_file_atomic(d / "bad.pem", "not a key");
  o.tls_key = d / "bad.pem";
  try {
    MotionServer bad(test::tiny_served_run(), o);
    ADD_FAILURE() << "a bad key was taken";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), "bad.pem")) << e.what();
  }
}

TEST(HttpApi, AGenerationPastItsDeadlineIs504) {
  ServeOptions o;
  o.http_request_timeout_s = 0.5;
  HttpServed s(o);
  auto t0 = std::chrono::steady_clock::now();
  expect_error(s.post("/api/generate", R"({"prompt": "a person runs", "frames": 200, "steps": 1000})"), 504,
               "DEADLINE_EXCEEDED", "");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
  auto ok = s.post("/api/generate", R"({"prompt": "a person walks", "frames": 24, "steps": 2})");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
}

TEST(HttpApi, ServesThePageOrSaysItIsMissing) {
  test::TempDir web;
  { std::ofstream(web / "index.html") << "<!doctype html><title>effort studio</title>"; }
  ServeOptions with;
  with.web_dir = web.path();
  HttpServed s(with);
  auto page = s.http->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_TRUE(contains(page->body, "effort studio"));

  ServeOptions without;
  without.web_dir = web / "nowhere";
  HttpServed t(without);
  auto none = t.http->Get("/");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404);
  EXPECT_TRUE(contains(none->body, "The web studio is not available")) << none->body;
  EXPECT_TRUE(contains(none->body, "built without node and npm")) << none->body;
  auto api = t.http->Get("/api/info");
  ASSERT_TRUE(api);
  EXPECT_EQ(api->status, 200);
}

TEST(HttpApi, StatusCodesOfEveryErrorCode) {
  EXPECT_EQ(http_status_of(ErrorCode::kInvalidArgument), 400);
  EXPECT_EQ(http_status_of(ErrorCode::kConfig), 400);
  EXPECT_EQ(http_status_of(ErrorCode::kUnauthenticated), 401);
  EXPECT_EQ(http_status_of(ErrorCode::kNotFound), 404);
  EXPECT_EQ(http_status_of(ErrorCode::kResourceExhausted), 429);
  EXPECT_EQ(http_status_of(ErrorCode::kCancelled), 499);
  EXPECT_EQ(http_status_of(ErrorCode::kUnavailable), 503);
  EXPECT_EQ(http_status_of(ErrorCode::kDeadlineExceeded), 504);
  EXPECT_EQ(http_status_of(ErrorCode::kInternal), 500);
  EXPECT_EQ(http_status_of(ErrorCode::kIo), 500);
  EXPECT_EQ(http_status_of(ErrorCode::kPermissionDenied), 403);
}

// gRPC's side of the one status table: every code's status, its name (logs and HTTP bodies), and
// the way back a client takes (a config error reads as a bad argument, an internal one as I/O).
TEST(HttpApi, GrpcStatusesOfEveryErrorCodeAndBack) {
  const std::pair<ErrorCode, grpc::StatusCode> expect[] = {
      {ErrorCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {ErrorCode::kConfig, grpc::StatusCode::INVALID_ARGUMENT},
      {ErrorCode::kNotFound, grpc::StatusCode::NOT_FOUND},
      {ErrorCode::kIo, grpc::StatusCode::INTERNAL},
      {ErrorCode::kInternal, grpc::StatusCode::INTERNAL},
      {ErrorCode::kCancelled, grpc::StatusCode::CANCELLED},
      {ErrorCode::kDeadlineExceeded, grpc::StatusCode::DEADLINE_EXCEEDED},
      {ErrorCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {ErrorCode::kUnauthenticated, grpc::StatusCode::UNAUTHENTICATED},
      {ErrorCode::kUnavailable, grpc::StatusCode::UNAVAILABLE},
      {ErrorCode::kPermissionDenied, grpc::StatusCode::PERMISSION_DENIED}};
  for (const auto& [code, status] : expect) {
    EXPECT_EQ(status_code_of(code), status) << error_code_name(code);
    const ErrorCode back = error_code_of(status);
    EXPECT_EQ(back, code == ErrorCode::kConfig     ? ErrorCode::kInvalidArgument
                    : code == ErrorCode::kInternal ? ErrorCode::kIo
                                                   : code);
  }
  EXPECT_STREQ(error_code_name(ErrorCode::kResourceExhausted), "RESOURCE_EXHAUSTED");
  EXPECT_STREQ(error_code_name(ErrorCode::kConfig), "INVALID_ARGUMENT");
  EXPECT_EQ(error_code_of(grpc::StatusCode::DATA_LOSS), ErrorCode::kIo);
}

// A port in use is an error naming the address, for gRPC and for HTTP: the libraries' default
// SO_REUSEPORT would let a second server start and take half the clients.
TEST(HttpApi, APortInUseIsRefusedForGrpcAndHttp) {
  ServeOptions o;
  o.address = "127.0.0.1:0";
  o.http_address = "127.0.0.1:0";
  MotionServer first(test::tiny_served_run(), o);
  ASSERT_GT(first.port(), 0);
  ASSERT_GT(first.http_port(), 0);
  ServeOptions grpc_again;
  grpc_again.address = "127.0.0.1:" + std::to_string(first.port());
  std::string m = test::error_of([&] { MotionServer second(test::tiny_served_run(), grpc_again); });
  EXPECT_TRUE(contains(m, grpc_again.address) && contains(m, "in use")) << m;
  ServeOptions http_again;
  http_again.address = "";
  http_again.http_address = "127.0.0.1:" + std::to_string(first.http_port());
  m = test::error_of([&] { MotionServer second(test::tiny_served_run(), http_again); });
  EXPECT_TRUE(contains(m, http_again.http_address) && contains(m, "in use")) << m;
  // The first server still answers.
  httplib::Client c("127.0.0.1", first.http_port());
  auto info = c.Get("/api/info");
  ASSERT_TRUE(info);
  EXPECT_NE(info->status, 0);
}

TEST(HttpApi, BadAddressesAreRefusedWithTheFlag) {
  ServeOptions o;
  o.address = "";
  o.http_address = "127.0.0.1";
  EXPECT_THROW(
      {
        try {
          MotionServer m(test::tiny_served_run(), o);
        } catch (const Error& e) {
          EXPECT_TRUE(contains(e.what(), "--http")) << e.what();
          throw;
        }
      },
      Error);
  o.http_address = "127.0.0.1:99999";
  EXPECT_THROW(MotionServer(test::tiny_served_run(), o), Error);
}

}  // namespace
}  // namespace effort

namespace effort {
namespace {

TEST(HttpApi, TheCliRefusesServingNothing) {
  std::string out;
  EXPECT_NE(test::run_cli("serve --run " + test::tiny_served_run() + " --address none", &out), 0);
  EXPECT_TRUE(contains(out, "--address none needs --http HOST:PORT")) << out;
  EXPECT_NE(test::run_cli("serve --run " + test::tiny_served_run() + " --address none --http localhost:http", &out), 0);
  EXPECT_TRUE(contains(out, "port 'http' is not in [0, 65535]")) << out;
}

}  // namespace
}  // namespace effort
