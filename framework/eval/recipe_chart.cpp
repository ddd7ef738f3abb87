#include "framework/eval/recipe_chart.h"

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/recipe_comparison.h"

namespace effort {
namespace {

constexpr int kPanelW = 460, kPanelH = 150, kLabelW = 150, kColumns = 2;
const Rgb kInk{30, 30, 30}, kGrid{200, 200, 200}, kFloor{225, 225, 225}, kFloorEdge{160, 160, 160};
const Rgb kRecipe[] = {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}, {148, 103, 189}, {255, 127, 14}, {23, 190, 207}};

// A value as a short label: 3 significant digits.
std::string short_number(double v) {
  if (v == 0) return "0";
  const int digits = std::max(0, 2 - static_cast<int>(std::floor(std::log10(std::fabs(v)))));
  return fixed(v, std::min(digits, 5));
}

}  // namespace

Canvas recipe_chart(const std::vector<ChartRecipe>& recipes, const std::string& row,
                    const std::vector<std::string>& metrics) {
  if (recipes.empty() || metrics.empty()) throw Error(ErrorCode::kInvalidArgument, "chart", "nothing to draw");
  std::vector<const Json*> rows;
  for (const auto& r : recipes) {
    const auto agg = aggregate_rows_of(*r.result, r.label);
    auto it = agg.find(row);
    if (it == agg.end())
      throw Error(ErrorCode::kInvalidArgument, r.label, "no row '" + row + "' over training seeds to draw");
    rows.push_back(it->second);
  }
  const Json& first = *recipes[0].result;
  const Json* floor = first.contains("floor") && first["floor"].is_object() && first["floor"].contains("row")
                          ? &first["floor"]["row"]
                          : nullptr;
  const int panel_rows = (static_cast<int>(metrics.size()) + kColumns - 1) / kColumns;
  const int legend_h = 24 + 14 * static_cast<int>(recipes.size());
  Canvas c(kColumns * kPanelW, panel_rows * kPanelH + legend_h + 10);
  for (size_t k = 0; k < metrics.size(); ++k) {
    const std::string& m = metrics[k];
    const int x0 = static_cast<int>(k % kColumns) * kPanelW, y0 = static_cast<int>(k / kColumns) * kPanelH;
    const int plot_x0 = x0 + kLabelW, plot_x1 = x0 + kPanelW - 20, plot_y0 = y0 + 26, plot_y1 = y0 + kPanelH - 26;
    // The range: every interval and the floor band, padded by a tenth.
    double lo = INFINITY, hi = -INFINITY;
    auto include = [&](double mean, double half) {
      if (!std::isfinite(mean)) return;
      const double h = std::isfinite(half) ? half : 0;
      lo = std::min(lo, mean - h);
      hi = std::max(hi, mean + h);
    };
    for (const Json* r : rows) include(metric_part(*r, m, "mean"), metric_part(*r, m, "half"));
    const double floor_mean = floor ? metric_part(*floor, m, "mean") : NAN;
    const double floor_sd = floor ? metric_part(*floor, m, "sd") : NAN;
    include(floor_mean, floor_sd);
    c.text(x0 + 8, y0 + 6, m, kInk, 2);
    if (!(hi >= lo)) {
      c.text(plot_x0, plot_y0 + 20, "no values", kInk);
      continue;
    }
    if (hi == lo) hi = lo + 1;
    const double pad = 0.1 * (hi - lo);
    lo -= pad;
    hi += pad;
    auto x_of = [&](double v) { return plot_x0 + (v - lo) / (hi - lo) * (plot_x1 - plot_x0); };
    if (std::isfinite(floor_mean) && std::isfinite(floor_sd)) {
      c.fill(static_cast<int>(x_of(floor_mean - floor_sd)), plot_y0, static_cast<int>(x_of(floor_mean + floor_sd)),
             plot_y1, kFloor);
      c.line(x_of(floor_mean), plot_y0, x_of(floor_mean), plot_y1, kFloorEdge);
    }
    c.line(plot_x0, plot_y1, plot_x1, plot_y1, kInk);
    for (int t = 0; t <= 2; ++t) {
      const double v = lo + (hi - lo) * t / 2.0;
      const double x = x_of(v);
      c.line(x, plot_y1, x, plot_y1 + 4, kInk);
      const std::string label = short_number(v);
      c.text(static_cast<int>(x) - Canvas::text_width(label) / 2, plot_y1 + 7, label, kInk);
    }
    const double step = static_cast<double>(plot_y1 - plot_y0) / (rows.size() + 1);
    for (size_t i = 0; i < rows.size(); ++i) {
      const double y = plot_y0 + step * (i + 1);
      const Rgb col = kRecipe[i % (sizeof kRecipe / sizeof kRecipe[0])];
      c.line(plot_x0, y, plot_x1, y, kGrid);
      const double mean = metric_part(*rows[i], m, "mean"), half = metric_part(*rows[i], m, "half");
      if (!std::isfinite(mean)) continue;
      if (std::isfinite(half)) {
        c.line(x_of(mean - half), y, x_of(mean + half), y, col, 2);
        c.line(x_of(mean - half), y - 4, x_of(mean - half), y + 4, col, 2);
        c.line(x_of(mean + half), y - 4, x_of(mean + half), y + 4, col, 2);
      }
      c.fill(static_cast<int>(x_of(mean)) - 3, static_cast<int>(y) - 3, static_cast<int>(x_of(mean)) + 3,
             static_cast<int>(y) + 3, col);
      const std::string value = short_number(mean);
      c.text(x0 + kLabelW - 8 - Canvas::text_width(value), static_cast<int>(y) - 3, value, col);
    }
  }
  // The legend: each recipe's colour and label, then the floor's band.
  int y = panel_rows * kPanelH + 6;
  for (size_t i = 0; i < recipes.size(); ++i) {
    c.fill(10, y, 22, y + 8, kRecipe[i % (sizeof kRecipe / sizeof kRecipe[0])]);
    c.text(30, y, recipes[i].label + ": mean over training seeds, 95% t-interval", kInk);
    y += 14;
  }
  c.fill(10, y, 22, y + 8, kFloor);
  c.text(30, y, floor ? "floor: val originals against the test clips, mean +- sd" : "no floor recorded", kInk);
  return c;
}

}  // namespace effort
