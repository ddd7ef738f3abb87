#include "framework/sweep/sweep.h"

#include <algorithm>
#include <set>

#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"

namespace effort {

namespace {

std::string value_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string safe_name(const std::string& s) {
  std::string out;
  for (char c : s)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_' || c == '=') ? c : '_';
  return out;
}

using Overrides = std::vector<std::pair<std::string, YAML::Node>>;

bool matches(const Overrides& run, const YAML::Node& rule) {
  for (auto it = rule.begin(); it != rule.end(); ++it) {
    std::string key = it->first.as<std::string>();
    bool found = false;
    for (const auto& [k, v] : run)
      if (k == key && value_text(v) == value_text(it->second)) found = true;
    if (!found) return false;
  }
  return true;
}

}  // namespace

std::string SweepRun::overrides_text() const {
  std::vector<std::string> parts;
  for (const auto& [k, v] : overrides) parts.push_back(k + "=" + value_text(v));
  return join(parts, " ");
}

std::vector<SweepRun> expand_sweep(const Config& base) {
  YAML::Node sw = base.at("sweep");
  std::string exp_name = base.has("name") ? base.at("name").as<std::string>() : "run";
  std::vector<ConfigIssue> issues;
  auto issue = [&](const std::string& path, const std::string& msg) {
    issues.push_back({base.where(path), path, msg});
  };
  std::vector<std::pair<std::string, Overrides>> points;  // name, overrides
  std::vector<Source> point_sources;

  if (!sw.IsDefined() || sw.IsNull()) {
    points.push_back({exp_name, {}});
  } else if (!sw.IsMap()) {
    issue("sweep", "expected a mapping with mode, params/runs and optional exclude");
  } else {
    for (auto it = sw.begin(); it != sw.end(); ++it) {
      std::string k = it->first.as<std::string>();
      if (k != "mode" && k != "params" && k != "runs" && k != "exclude" && k != "seeds")
        issue("sweep." + k,
              "unknown key '" + k + "'" + did_you_mean(k, {"mode", "params", "runs", "exclude", "seeds"}));
    }
    std::string mode = sw["mode"] ? sw["mode"].as<std::string>() : "grid";
    if (mode != "grid" && mode != "zip" && mode != "list")
      issue("sweep.mode",
            "'" + mode + "' is not one of: grid, zip, list" + did_you_mean(mode, {"grid", "zip", "list"}));
    if (!sw["mode"] && !sw["params"] && !sw["runs"] && sw["seeds"]) {
      // Training seeds alone: the experiment itself, once per seed.
      points.push_back({exp_name, {}});
    } else if (mode == "grid" || mode == "zip") {
      YAML::Node params = sw["params"];
      if (!params || !params.IsMap() || params.size() == 0) {
        issue("sweep.params", "mode " + mode + " needs params: {dotted.key: [values, ...]}");
      } else {
        std::vector<std::pair<std::string, YAML::Node>> axes;
        for (auto it = params.begin(); it != params.end(); ++it) {
          std::string key = it->first.as<std::string>();
          if (!it->second.IsSequence() || it->second.size() == 0) {
            issue("sweep.params." + key, "expected a non-empty list of values");
            continue;
          }
          axes.push_back({key, it->second});
        }
        if (issues.empty()) {
          if (mode == "zip") {
            size_t n = axes[0].second.size();
            for (const auto& a : axes)
              if (a.second.size() != n)
                issue("sweep.params." + a.first, "zip mode needs lists of equal length (" +
                                                     std::to_string(a.second.size()) + " vs " + std::to_string(n) +
                                                     " for " + axes[0].first + ")");
            if (issues.empty())
              for (size_t i = 0; i < n; ++i) {
                Overrides o;
                for (const auto& a : axes) o.push_back({a.first, a.second[i]});
                points.push_back({"", o});
              }
          } else {
            std::vector<size_t> idx(axes.size(), 0);
            while (true) {
              Overrides o;
              for (size_t a = 0; a < axes.size(); ++a) o.push_back({axes[a].first, axes[a].second[idx[a]]});
              points.push_back({"", o});
              size_t a = axes.size();
              while (a > 0) {
                --a;
                if (++idx[a] < axes[a].second.size()) break;
                idx[a] = 0;
                if (a == 0) {
                  a = static_cast<size_t>(-1);
                  break;
                }
              }
              if (a == static_cast<size_t>(-1)) break;
              if (points.size() > 10000) {
                issue("sweep.params", "more than 10000 runs");
                break;
              }
            }
          }
        }
      }
    } else if (mode == "list") {
      YAML::Node runs = sw["runs"];
      if (!runs || !runs.IsSequence() || runs.size() == 0) {
        issue("sweep.runs", "mode list needs runs: [{name: ..., set: {dotted.key: value}}, ...]");
      } else {
        for (size_t i = 0; i < runs.size(); ++i) {
          std::string p = "sweep.runs." + std::to_string(i);
          YAML::Node r = runs[i];
          if (!r.IsMap() || !r["set"] || !r["set"].IsMap()) {
            issue(p, "each run needs set: {dotted.key: value}");
            continue;
          }
          Overrides o;
          for (auto it = r["set"].begin(); it != r["set"].end(); ++it)
            o.push_back({it->first.as<std::string>(), it->second});
          points.push_back({r["name"] ? r["name"].as<std::string>() : "", o});
        }
      }
    }
    if (YAML::Node ex = sw["exclude"]) {
      if (!ex.IsSequence()) {
        issue("sweep.exclude", "expected a list of {dotted.key: value} rules");
      } else {
        std::vector<std::pair<std::string, Overrides>> kept;
        for (const auto& p : points) {
          bool drop = false;
          for (const auto& rule : ex) drop = drop || (rule.IsMap() && matches(p.second, rule));
          if (!drop) kept.push_back(p);
        }
        points = kept;
        if (points.empty() && issues.empty()) issue("sweep.exclude", "every run is excluded");
      }
    }
    // Training seeds as an axis over every point: NAME-seedK with seed=K, so that one sweep
    // trains the seeds a claim over training seeds needs.
    if (YAML::Node seeds = sw["seeds"]) {
      std::vector<long> values;
      if (!seeds.IsSequence() || seeds.size() == 0) {
        issue("sweep.seeds", "expected a non-empty list of integer seeds, e.g. [1, 2, 3]");
      } else {
        for (size_t i = 0; i < seeds.size(); ++i) {
          long v = 0;
          if (!seeds[i].IsScalar() || !YAML::convert<long>::decode(seeds[i], v) || v < 0)
            issue("sweep.seeds." + std::to_string(i), "expected a non-negative integer seed");
          else if (std::find(values.begin(), values.end(), v) != values.end())
            issue("sweep.seeds." + std::to_string(i), "seed " + std::to_string(v) + " is listed twice");
          else
            values.push_back(v);
        }
      }
      if (issues.empty()) {
        std::vector<std::pair<std::string, Overrides>> crossed;
        for (const auto& p : points)
          for (long v : values) {
            Overrides o = p.second;
            o.push_back({"seed", YAML::Node(v)});
            crossed.push_back({p.first.empty() ? "" : p.first + "-seed" + std::to_string(v), o});
          }
        points = std::move(crossed);
      }
    }
  }
  throw_if_issues(issues, base.file().empty() ? "sweep" : base.file());

  std::vector<SweepRun> runs;
  std::set<std::string> names;
  for (size_t i = 0; i < points.size(); ++i) {
    SweepRun run;
    run.overrides = points[i].second;
    run.name = points[i].first;
    if (run.name.empty()) {
      run.name = exp_name + "-" + std::to_string(i);
      for (const auto& [k, v] : run.overrides) {
        auto keys = split_path(k);
        run.name += "_" + keys.back() + "=" + value_text(v);
      }
    }
    run.name = safe_name(run.name);
    if (!names.insert(run.name).second) run.name += "-" + std::to_string(i);
    run.config = base;
    run.config.erase("sweep");
    std::string src_path = "sweep";
    for (const auto& [k, v] : run.overrides) {
      try {
        run.config.set(k, YAML::Clone(v), base.source(src_path));
      } catch (const Error& e) {
        issues.push_back({base.where(src_path), k, std::string("run ") + run.name + ": " + e.what()});
      }
    }
    std::vector<ConfigIssue> run_issues;
    validate(run.config, "", experiment_schema(), run_issues);
    for (auto& ri : run_issues) {
      ri.message = "run " + run.name + ": " + ri.message;
      issues.push_back(ri);
    }
    runs.push_back(std::move(run));
  }
  throw_if_issues(issues, base.file().empty() ? "sweep" : base.file());
  return runs;
}

}  // namespace effort
