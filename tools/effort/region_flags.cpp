#include "tools/effort/region_flags.h"

#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort::cli {

/// "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute): the
/// CLI's spelling of a RegionTarget; what the values may be is resolve_request's business.
std::pair<std::string, RegionTarget> parse_region(const std::string& spec) {
  auto eq = spec.find('=');
  if (eq == std::string::npos) throw Error(ErrorCode::kInvalidArgument, "--region", "expected NAME=VALUE, got '" + spec + "'");
  std::string name = trim(spec.substr(0, eq)), value = trim(spec.substr(eq + 1));
  RegionTarget t;
  if (value.find(':') == std::string::npos) {
    t.scale = parse_double(value, "--region " + name);
    return {name, t};
  }
  for (const auto& part : split(value, ',')) {
    auto colon = part.find(':');
    if (colon == std::string::npos) throw Error(ErrorCode::kInvalidArgument, "--region", "expected peak:V,collective:V in '" + spec + "'");
    std::string key = trim(part.substr(0, colon));
    double v = parse_double(part.substr(colon + 1), "--region " + name + " " + key);
    if (key == "peak") t.peak = v;
    else if (key == "collective") t.collective = v;
    else throw Error(ErrorCode::kInvalidArgument, "--region", "unknown metric '" + key + "' (peak, collective)");
  }
  return {name, t};
}

void print_requested_and_measured(const EffortTable& requested, const EffortTable& measured, const std::vector<Asked>& asked) {
  auto how = [&](size_t k) { return k < asked.size() ? asked_name(asked[k]) : "-"; };
  std::printf("%-14s %9s %12s %12s %9s %12s %12s\n", "region", "peak as", "peak req", "peak got", "coll as", "coll req", "coll got");
  for (size_t g = 0; g < measured.regions.size() && g < requested.regions.size(); ++g)
    std::printf("%-14s %9s %12.5f %12.5f %9s %12.4f %12.4f\n", measured.regions[g].name.c_str(), how(2 * g), requested.regions[g].peak, measured.regions[g].peak,
                how(2 * g + 1), requested.regions[g].collective, measured.regions[g].collective);
  std::printf("(as: scale / absolute = what the request named; still = named 0; held = not named, held at the same request\n"
              " without its named targets under the effort term; overall = not named, the request's overall scale of typical)\n");
}

}  // namespace effort::cli
