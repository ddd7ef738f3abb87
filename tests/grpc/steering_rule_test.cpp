// The one steering rule (framework/motion/effort_request.h), once for every way a request is
// stated: `effort sample`'s flags, `effort client generate` (the same flags, sent through
// request_to_proto), a GenerateRequest built by hand over gRPC, the HTTP JSON API, and the
// protocols' own requests. Each must name the same metrics: a region at scale 1 is named (steered
// to typical under the term), 0 is still (left to the model), an absolute value names only its
// metric, an absolute 0 is expressible and still, an unnamed region is the overall scale.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/eval/modulation_protocol.h"
#include "framework/eval/sampling_protocol.h"
#include "services/motion_server.h"
#include "services/proto_convert.h"
#include "tests/grpc/tiny_run.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using AskedByRegion = std::map<std::string, std::pair<std::string, std::string>>;  // region -> (peak, collective)

// left_upper=1, right_upper=0, root=peak:0.02, right_lower=peak:0; every other region unnamed.
const AskedByRegion kExpected = {
    {"root", {"absolute", "overall"}},     {"spine", {"overall", "overall"}},  {"left_lower", {"overall", "overall"}},
    {"right_lower", {"still", "overall"}}, {"left_upper", {"scale", "scale"}}, {"right_upper", {"still", "still"}},
    {"head", {"overall", "overall"}},
};
const char* kFlags =
    "--prompt 'a person waves both hands' --frames 40 --steps 2 --seed 3 --effort-term 0 "
    "--region left_upper=1 --region right_upper=0 --region root=peak:0.02 --region right_lower=peak:0";

/// The "as" columns of the requested-and-measured table `effort sample` and `effort client generate` print.
AskedByRegion asked_of_table(const std::string& out) {
  AskedByRegion a;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string region, peak_as, peak_req, peak_got, coll_as;
    if (row >> region >> peak_as >> peak_req >> peak_got >> coll_as && kExpected.count(region))
      a[region] = {peak_as, coll_as};
  }
  return a;
}

std::string asked_word(v1::Asked a) {
  std::string s = v1::Asked_Name(a).substr(6);  // ASKED_SCALE -> scale
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

AskedByRegion asked_of_response(const v1::GenerateResponse& r) {
  AskedByRegion a;
  for (const auto& e : r.requested()) a[e.region()] = {asked_word(e.peak_asked()), asked_word(e.collective_asked())};
  return a;
}

AskedByRegion asked_of_resolved(const SampleRequest& r, const std::vector<std::string>& regions) {
  AskedByRegion a;
  for (size_t g = 0; g < regions.size(); ++g) {
    const auto& e = r.effort.regions[g];
    a[regions[g]] = {asked_name(e.peak.asked), asked_name(e.collective.asked)};
    // Steered is exactly "named by a scale or an absolute value above 0".
    for (int k = 0; k < 2; ++k) {
      const Asked how = e[k].asked;
      EXPECT_EQ(e[k].named(), how == Asked::kScale || how == Asked::kAbsolute) << regions[g] << " metric " << k;
      EXPECT_EQ(e[k].named(), how != Asked::kOverall && e[k].value > 0) << regions[g] << " metric " << k;
    }
  }
  return a;
}

TEST(SteeringRule, TheCliBothClientsHttpAndTheProtocolsNameTheSameMetrics) {
  const std::string run = test::tiny_served_run();
  test::TempDir tmp;
  const std::string out = tmp / "m.npy";
  std::string text;
  ASSERT_EQ(test::run_cli("sample --run " + run + " " + kFlags + " --out " + out, &text), 0) << text;
  EXPECT_EQ(asked_of_table(text), kExpected) << text;

  ServeOptions o;
  o.address = "127.0.0.1:0";
  o.http_address = "127.0.0.1:0";
  MotionServer server(run, o);
  const std::string target = "127.0.0.1:" + std::to_string(server.port());
  ASSERT_EQ(test::run_cli("client generate --target " + target + " " + kFlags + " --out " + out, &text), 0) << text;
  EXPECT_EQ(asked_of_table(text), kExpected) << text;

  v1::GenerateRequest req;
  req.set_prompt("a person waves both hands");
  req.set_frames(40);
  req.set_steps(2);
  req.set_seed(3);
  req.set_effort_term(0);
  (*req.mutable_regions())["left_upper"].set_scale(1);
  (*req.mutable_regions())["right_upper"].set_scale(0);
  (*req.mutable_regions())["root"].mutable_absolute()->set_peak(0.02f);
  (*req.mutable_regions())["right_lower"].mutable_absolute()->set_peak(0);
  auto stub = v1::MotionService::NewStub(grpc::CreateChannel(target, grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  v1::GenerateResponse resp;
  ASSERT_TRUE(stub->Generate(&ctx, req, &resp).ok());
  EXPECT_EQ(asked_of_response(resp), kExpected);

  httplib::Client http("127.0.0.1", server.http_port());
  http.set_read_timeout(120, 0);
  const std::string body =
      R"({"prompt": "a person waves both hands", "frames": 40, "steps": 2, "seed": "3", "effort_term": 0,
    "regions": {"left_upper": {"scale": 1}, "right_upper": {"scale": 0}, "root": {"absolute": {"peak": 0.02}},
                "right_lower": {"absolute": {"peak": 0}}}})";
  auto res = http.Post("/api/generate", body, "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body.substr(0, 300);
  v1::GenerateResponse from_http;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(res->body, &from_http).ok());
  EXPECT_EQ(asked_of_response(from_http), kExpected);
  server.shutdown();

  // The protocols state their requests as a user would, and resolve_request decides: the
  // selectivity protocol's named scale, and a modulation scenario's per-metric relative effort.
  EffortNormaliser norm;
  norm.regions = {"root", "spine", "left_lower", "right_lower", "left_upper", "right_upper", "head"};
  norm.peak.assign(7, 0.02);
  norm.collective_per_frame.assign(7, 0.01);
  RequestLimits lim;
  ProtocolOptions po;
  EffortRequest sel = protocol_request("a person waves both hands", po, 0);
  sel.regions.push_back({"left_upper", RegionTarget{1.0, std::nullopt, std::nullopt}});
  AskedByRegion sel_asked = asked_of_resolved(resolve_request(sel, lim, norm), norm.regions);
  EXPECT_EQ(sel_asked["left_upper"], std::make_pair(std::string("scale"), std::string("scale")));
  EXPECT_EQ(sel_asked["root"], std::make_pair(std::string("overall"), std::string("overall")));

  Scenario sc;
  sc.prompt = "a person waves both hands";
  sc.relative = {{1.5, 1.0}, {1, 1}, {1, 1}, {1, 1}, {1.3, 1.3}, {0, 0}, {1, 1}};
  const SampleRequest mod = resolve_request(modulation_request(sc, po, 0, norm, lim), lim, norm);
  AskedByRegion mod_expected = {
      {"root", {"absolute", "overall"}},        {"spine", {"overall", "overall"}},
      {"left_lower", {"overall", "overall"}},   {"right_lower", {"overall", "overall"}},
      {"left_upper", {"absolute", "absolute"}}, {"right_upper", {"still", "still"}},
      {"head", {"overall", "overall"}},
  };
  EXPECT_EQ(asked_of_resolved(mod, norm.regions), mod_expected);
  // The model's effort input is the scenario's relative effort itself, to the last bit, for every
  // scenario of the protocol and typical efforts of a real run's size (what the protocol fed the
  // model before it stated its scenarios as absolute targets).
  norm.peak = {0.0123457, 0.00891, 0.0211, 0.0208, 0.0317, 0.0329, 0.00977};
  norm.collective_per_frame = {0.00613, 0.00452, 0.0139, 0.0141, 0.0187, 0.0192, 0.00533};
  for (const Scenario& s : modulation_scenarios(norm.regions))
    for (int frames : {120, 117, 196}) {
      ProtocolOptions fo;
      fo.frames = frames;
      const SampleRequest r = resolve_request(modulation_request(s, fo, 0, norm, lim), lim, norm);
      for (size_t g = 0; g < 7; ++g) {
        EXPECT_EQ(r.effort.regions[g].peak.value, static_cast<float>(s.relative[g].first))
            << s.name << " " << g << " at " << frames;
        EXPECT_EQ(r.effort.regions[g].collective.value, static_cast<float>(s.relative[g].second))
            << s.name << " " << g << " at " << frames;
      }
    }
}

TEST(SteeringRule, AnAbsoluteZeroRoundTripsOverTheWire) {
  EffortRequest q;
  q.prompt = "a person walks";
  q.frames = 40;
  q.regions.push_back({"right_lower", RegionTarget{std::nullopt, 0.0, std::nullopt}});
  q.regions.push_back({"left_upper", RegionTarget{std::nullopt, 0.03, 0.0}});
  q.regions.push_back({"head", RegionTarget{0.0, std::nullopt, std::nullopt}});
  v1::GenerateRequest wire;
  ASSERT_TRUE(wire.ParseFromString(request_to_proto(q).SerializeAsString()));
  const EffortRequest back = request_from_proto(wire);
  ASSERT_EQ(back.regions.size(), 3u);
  std::map<std::string, RegionTarget> by(back.regions.begin(), back.regions.end());
  EXPECT_TRUE(by["right_lower"].peak.has_value() && *by["right_lower"].peak == 0);
  EXPECT_FALSE(by["right_lower"].collective.has_value());
  EXPECT_FLOAT_EQ(static_cast<float>(*by["left_upper"].peak), 0.03f);
  EXPECT_TRUE(by["left_upper"].collective.has_value() && *by["left_upper"].collective == 0);
  EXPECT_TRUE(by["head"].scale.has_value() && *by["head"].scale == 0);
  EXPECT_FALSE(by["head"].peak.has_value());
  // A region given twice is merged as resolve_request applies targets: absolute values per metric.
  EffortRequest twice;
  twice.prompt = "a person walks";
  twice.regions.push_back({"left_upper", RegionTarget{std::nullopt, 0.03, std::nullopt}});
  twice.regions.push_back({"left_upper", RegionTarget{std::nullopt, std::nullopt, 2.0}});
  const v1::GenerateRequest merged = request_to_proto(twice);
  ASSERT_TRUE(merged.regions().at("left_upper").has_absolute());
  EXPECT_FLOAT_EQ(merged.regions().at("left_upper").absolute().peak(), 0.03f);
  EXPECT_FLOAT_EQ(merged.regions().at("left_upper").absolute().collective(), 2.0f);
  twice.regions.push_back({"left_upper", RegionTarget{1.3, std::nullopt, std::nullopt}});  // a scale replaces both
  EXPECT_FLOAT_EQ(request_to_proto(twice).regions().at("left_upper").scale(), 1.3f);
  twice.regions.push_back(
      {"left_upper", RegionTarget{std::nullopt, 0.03, std::nullopt}});  // scale on one metric, absolute on the other
  EXPECT_NE(test::error_of([&] { request_to_proto(twice); }).find("cannot be sent as one target"), std::string::npos);
  // A target with a scale and absolute values is refused, not sent as one of them.
  q.regions.push_back({"spine", RegionTarget{1.2, 0.01, std::nullopt}});
  const std::string why = test::error_of([&] { request_to_proto(q); });
  EXPECT_NE(why.find("regions[spine]: give a scale or absolute values, not both"), std::string::npos) << why;
}

}  // namespace
}  // namespace effort
