// The conformance kit's checks of a dataset reader (kind "dataset"), on a dataset folder the
// caller names (data.root=FOLDER, or whatever field the reader reads): schema, items (ids unique,
// features (T, 263) and finite, a caption each), statistics (Mean/Std of 263 finite values, Std
// positive), joints (T or T + 1 frames of 22 finite joints), repeatable (a second reading gives
// the same items in the same order) and, where the reader has a `root` field, a folder that is
// not there is an error rather than an empty dataset.
#include <cmath>
#include <memory>
#include <set>

#include "framework/core/config_node.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/data/dataset.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort::kit {
namespace {

constexpr size_t kFeatures = 263, kJoints = 22;
constexpr size_t kJointsChecked = 8;  // joints are read from disk per item: the first few tell

std::unique_ptr<Dataset> open(const Config& config) {
  return Registry<Dataset>::instance().create(ConfigNode(config, "data"));
}

bool all_finite(const NdArray& a) {
  for (double v : a.data)
    if (!std::isfinite(v)) return false;
  return true;
}

void check_items(const Dataset& d, Failures& out) {
  if (d.size() == 0) {
    out.push_back({"items", "it opened with no motions (an empty dataset should be an error naming why)"});
    return;
  }
  std::set<std::string> ids;
  for (size_t i = 0; i < d.size(); ++i) {
    const MotionItem& m = d.item(i);
    const std::string who = "motion " + std::to_string(i) + " ('" + m.id + "')";
    if (m.id.empty() || !ids.insert(m.id).second) {
      out.push_back({"items", who + ": its id is empty or not unique"});
      return;
    }
    if (m.features.shape.size() != 2 || m.features.shape[1] != kFeatures || m.features.shape[0] == 0) {
      out.push_back({"items", who + ": features of shape " + m.features.shape_str() + " (want (T, 263))"});
      return;
    }
    if (!all_finite(m.features)) {
      out.push_back({"items", who + ": its features are not finite"});
      return;
    }
    bool captioned = false;
    for (const Caption& c : m.captions) captioned = captioned || !c.text.empty();
    if (!captioned) {
      out.push_back({"items", who + ": no caption with text"});
      return;
    }
  }
}

void check_statistics(const Dataset& d, Failures& out) {
  for (const auto& [name, a] : {std::pair<const char*, const NdArray*>{"Mean", &d.mean()}, {"Std", &d.std()}}) {
    if (a->shape != std::vector<size_t>{kFeatures}) {
      out.push_back({"statistics", std::string(name) + " has shape " + a->shape_str() + " (want (263,))"});
      return;
    }
    if (!all_finite(*a)) out.push_back({"statistics", std::string(name) + " is not finite"});
  }
  for (double s : d.std().data)
    if (!(s > 0)) {
      out.push_back({"statistics", "Std has an entry that is not positive (features would divide by it)"});
      return;
    }
}

void check_joints(const Dataset& d, Failures& out) {
  for (size_t i = 0; i < std::min(d.size(), kJointsChecked); ++i) {
    if (d.item(i).features.shape.size() != 2) return;  // the items check says why
    const NdArray j = d.joints(i);
    const size_t t = d.item(i).features.shape[0];
    if (j.shape.size() != 3 || j.shape[1] != kJoints || j.shape[2] != 3 || (j.shape[0] != t && j.shape[0] != t + 1)) {
      out.push_back({"joints", "motion " + std::to_string(i) + ": joints of shape " + j.shape_str() + " beside " +
                                   std::to_string(t) + " feature frames (want (T or T + 1, 22, 3))"});
      return;
    }
    if (!all_finite(j)) {
      out.push_back({"joints", "motion " + std::to_string(i) + ": its joints are not finite"});
      return;
    }
  }
}

void check_repeatable(const Config& config, const Dataset& d, Failures& out) {
  const std::unique_ptr<Dataset> again = open(config);
  if (again->size() != d.size()) {
    out.push_back({"repeatable", "a second reading has " + std::to_string(again->size()) + " motions, the first " +
                                     std::to_string(d.size())});
    return;
  }
  for (size_t i = 0; i < d.size(); ++i)
    if (again->item(i).id != d.item(i).id || again->item(i).features.data != d.item(i).features.data) {
      out.push_back({"repeatable", "a second reading differs at motion " + std::to_string(i) +
                                       " (an order or content that is not fixed by the config)"});
      return;
    }
}

void check_missing_root(const Config& config, const Schema& schema, Failures& out) {
  if (!schema.find("root")) return;
  Config c = config;
  c.apply_override("data.root=" + ScratchDir("dataset").path + "/not-there");
  try {
    open(c);
    out.push_back({"missing_root", "a root folder that does not exist opened without an error"});
  } catch (const Error&) {}
}

}  // namespace

Failures check_dataset(const std::string& name, const std::vector<std::string>& overrides) {
  const PluginInfo& info = registered("dataset", name);
  Config config;
  try {
    config = kit_config("data", name, overrides);
  } catch (const Error& e) {
    return {{"schema", std::string("its defaults do not validate: ") + e.what()}};
  }
  Failures out;
  check_schema(config, "data", info.schema, false, out);
  std::unique_ptr<Dataset> d;
  try {
    d = open(config);
  } catch (const Error& e) {
    // Without a folder named, a reader that finds no data needs one; with one, it is broken.
    const bool named = !overrides.empty();
    out.push_back({named ? "build" : "needs",
                   std::string("cannot open a dataset: ") + e.what() + (named ? "" : " (name one: data.root=FOLDER)")});
    return out;
  }
  const std::vector<Check> checks = {
      {"items", [&] { check_items(*d, out); }},
      {"statistics", [&] { check_statistics(*d, out); }},
      {"joints", [&] { check_joints(*d, out); }},
      {"repeatable", [&] { check_repeatable(config, *d, out); }},
      {"missing_root", [&] { check_missing_root(config, info.schema, out); }},
  };
  run_checks(checks, out);
  return out;
}

}  // namespace effort::kit
