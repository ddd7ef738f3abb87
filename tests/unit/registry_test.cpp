#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/data/dataset.h"
#include "framework/eval/protocol_registry.h"
#include "framework/motion/retarget.h"
#include "tests/test_support.h"

namespace effort {
namespace {

struct Widget {
  static constexpr const char* kKind = "test_widget";
  virtual ~Widget() = default;
  virtual int value() const = 0;
};
struct Seven : Widget {
  explicit Seven(const ConfigNode& n) : v(static_cast<int>(n.get_int("v"))) {}
  static Schema schema() { return Schema().integer("v", 7, 0, 100, "value"); }
  int value() const override { return v; }
  int v;
};
EFFORT_REGISTER(Widget, "seven", Seven, "a test widget");

TEST(Registry, CreatesRegisteredPluginFromConfig) {
  auto n = ConfigNode::standalone("type: seven\nv: 9\n");
  auto w = Registry<Widget>::instance().create(n);
  EXPECT_EQ(w->value(), 9);
  ASSERT_NE(registries::find("test_widget"), nullptr);
}

TEST(Registry, UnknownNameListsKnownAndNearest) {
  auto n = ConfigNode::standalone("type: sevn\n");
  std::string m = test::error_of([&] { Registry<Widget>::instance().create(n); });
  EXPECT_NE(m.find("unknown test_widget plugin 'sevn', did you mean 'seven'?"), std::string::npos) << m;
  EXPECT_NE(m.find("known: seven"), std::string::npos) << m;
  EXPECT_NE(m.find("<inline>:1:7"), std::string::npos) << m;
}

TEST(Registry, DuplicateRegistrationNamesBothLocations) {
  std::string m =
      test::error_of([] { Registry<Widget>::instance().add("seven", "again", Schema(), nullptr, "other.cpp", 12); });
  EXPECT_NE(m.find("duplicate test_widget plugin 'seven'"), std::string::npos) << m;
  EXPECT_NE(m.find("registry_test.cpp"), std::string::npos) << m;
  EXPECT_NE(m.find("other.cpp:12"), std::string::npos) << m;
}

// Fails if the linker dropped a plugin's static registrar from the binary.
TEST(Registry, ExpectedPluginsArePresent) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"dataset", {"humanml3d"}},
      {"bvh_preset", {"bandai", "cmu"}},
  };
  for (const auto& [kind, names] : expected) {
    RegistryBase* r = registries::find(kind);
    ASSERT_NE(r, nullptr) << kind;
    for (const auto& n : names) EXPECT_NE(r->find(n), nullptr) << kind << "/" << n;
  }
}

TEST(Registration, ANameRegisteredTwiceIsOneErrorNamingBothPlaces) {
  // An experiment section and an evaluation protocol: every kind that registers itself at load
  // refuses a second registration of a name with the same message, naming both places.
  const std::string section = test::error_of([] {
    add_experiment_section(Field{"data", FieldType::kMap, "again"}, "here.cpp", 7);
  });
  EXPECT_EQ(section,
            "duplicate experiment section 'data': registered at framework/data/data_section.cpp:5 and at "
            "here.cpp:7");
  ProtocolInfo again;
  again.name = "consistency";
  const std::string protocol = test::error_of([&] { protocols::add(again, "there.cpp", 9); });
  EXPECT_EQ(
      protocol.rfind("duplicate evaluation protocol 'consistency': registered at framework/eval/consistency.cpp:", 0),
      0u)
      << protocol;
  EXPECT_NE(protocol.find(" and at there.cpp:9"), std::string::npos) << protocol;
  // Neither was added: the first registrations stand.
  EXPECT_EQ(experiment_schema().find("data")->doc, "the motion dataset (a `dataset` plugin)");
}

}  // namespace
}  // namespace effort
