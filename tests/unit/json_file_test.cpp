// The one JSON library's file helpers (framework/core/json.h) and the schema check the tests
// hold every written file to (tests/json_schema.h): each can fail, and says where.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(JsonFile, RoundTripsAndWritesNoNaN) {
  test::TempDir d;
  Json doc = {{"name", "a \"quoted\"\ncaption"},
              {"value", 0.1},
              {"undefined", json_number(std::nan(""))},
              {"inf", json_number(INFINITY)}};
  write_json_file(d / "x.json", doc);
  const std::string text = read_file(d / "x.json");
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  const Json back = read_json_file(d / "x.json");
  EXPECT_EQ(back["name"], "a \"quoted\"\ncaption");
  EXPECT_EQ(back["value"].get<double>(), 0.1);  // shortest round-trip digits, not 10 significant
  EXPECT_TRUE(back["undefined"].is_null());
  EXPECT_TRUE(std::isnan(json_double(back, "undefined")));
  EXPECT_TRUE(std::isnan(json_double(back, "absent")));
  // Keys keep the order they were written in.
  EXPECT_EQ(text.substr(0, 8), "{\"name\":");
}

TEST(JsonFile, MalformedOrMissingFilesAreErrorsNamingTheFile) {
  test::TempDir d;
  test::write_text(d / "bad.json", "{\"a\": [1, 2,\n");
  try {
    read_json_file(d / "bad.json");
    FAIL() << "malformed JSON must be an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.json"), std::string::npos) << what;
    EXPECT_NE(what.find("malformed JSON"), std::string::npos) << what;
    EXPECT_NE(what.find("line 2"), std::string::npos) << what;  // where parsing stopped
  }
  EXPECT_THROW(read_json_file(d / "absent.json"), Error);
  // Invalid UTF-8 in a user's caption is replaced, never a crash or a throw.
  EXPECT_NO_THROW(write_json_file(d / "u.json", Json{{"caption", std::string("bad \xff byte")}}));
}

TEST(JsonFile, FilesFromBeforeTheLibraryWithNanStillRead) {
  // Earlier versions streamed doubles, so an undefined value was written as a bare nan or inf.
  const Json j =
      parse_json(R"({"rho": nan, "p": -nan, "gain": inf, "low": -inf, "text": "nan, inf", "ok": 1.5})", "old.json");
  EXPECT_TRUE(j["rho"].is_null());
  EXPECT_TRUE(j["p"].is_null());
  EXPECT_TRUE(j["gain"].is_null());
  EXPECT_TRUE(j["low"].is_null());
  EXPECT_EQ(j["text"], "nan, inf");  // inside a string nothing changes
  EXPECT_EQ(j["ok"].get<double>(), 1.5);
  // Typed readers never throw on a null or a wrong type: they fall back.
  EXPECT_TRUE(std::isnan(json_double(j, "text")));
  EXPECT_EQ(json_text(j, "ok", "none"), "none");
  EXPECT_EQ(json_text(j, "text"), "nan, inf");
  EXPECT_THROW(parse_json("{\"a\": nonsense}", "x.json"), Error);
}

TEST(JsonSchema, EveryKindOfViolationIsFoundAndLocated) {
  const Json s = test::schema("finished");
  EXPECT_EQ(test::schema_violation(Json::parse(R"({"denoiser_steps": 3000, "best_val": 0.22})"), s), "");
  EXPECT_EQ(test::schema_violation(Json::parse(R"({"denoiser_steps": 3000, "best_val": null})"), s),
            "");  // undefined is allowed
  EXPECT_NE(test::schema_violation(Json::parse(R"({"denoiser_steps": 3000})"), s).find("required key 'best_val'"),
            std::string::npos);
  EXPECT_NE(test::schema_violation(Json::parse(R"({"denoiser_steps": "3000", "best_val": 1})"), s)
                .find("$.denoiser_steps: expected"),
            std::string::npos);
  EXPECT_NE(
      test::schema_violation(Json::parse(R"({"denoiser_steps": -1, "best_val": 1})"), s).find("below the minimum"),
      std::string::npos);
  EXPECT_NE(
      test::schema_violation(Json::parse(R"({"denoiser_steps": 1, "best_val": 1, "extra": 2})"), s).find("$.extra"),
      std::string::npos);
  // Nested: arrays, $ref and enums.
  const Json sweep = test::schema("sweep");
  Json doc = Json::parse(R"({"sweep": "s", "updated": "t", "interrupted": false, "points": [
    {"name": "a", "overrides": "", "status": "finished", "stage": "denoiser", "steps": 6, "best_val": 0.5,
     "wall_s": 1.5, "error": "", "job": "", "evals": {}, "eval_jobs": {}}]})");
  EXPECT_EQ(test::schema_violation(doc, sweep), "");
  doc["points"][0]["status"] = "done-ish";
  EXPECT_NE(test::schema_violation(doc, sweep).find("$.points[0].status"), std::string::npos);
  doc["points"][0]["status"] = "finished";
  doc["points"][0]["best_val"] = "low";
  EXPECT_NE(test::schema_violation(doc, sweep).find("$.points[0].best_val"), std::string::npos);
}

}  // namespace
}  // namespace effort
