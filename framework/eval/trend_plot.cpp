#include "framework/eval/trend_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

const Rgb kColours[] = {{31, 119, 180},  {255, 127, 14}, {44, 160, 44},   {214, 39, 40},
                        {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {127, 127, 127}};
const Rgb kInk{30, 30, 30}, kGrid{225, 225, 225};

/// Seed means per scale of region g's metric, relative to the mean at the scale nearest 1.
std::vector<std::pair<double, double>> series(const PromptConsistency& p, size_t g, bool peak) {
  auto out = seed_means(p.samples, [&](const EvalSample& s) {
    return peak ? s.effort.regions.at(g).peak : s.effort.regions.at(g).collective;
  });
  double ref = 0, best = 1e9;
  for (const auto& [x, y] : out)
    if (std::fabs(x - 1) < best) best = std::fabs(x - 1), ref = y;
  for (auto& pt : out) pt.second = ref > 0 ? pt.second / ref : 0;
  std::vector<std::pair<double, double>> finite;
  for (const auto& pt : out)
    if (std::isfinite(pt.second) && std::fabs(pt.second) < 1e6) finite.push_back(pt);
  return finite;
}

void panel(Canvas& c, int x0, int y0, int w, int h, const PromptConsistency& p, bool peak) {
  std::vector<std::vector<std::pair<double, double>>> lines;
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (size_t g = 0; g < p.regions.size(); ++g) {
    lines.push_back(series(p, g, peak));
    for (const auto& [x, y] : lines.back()) {
      xmin = std::min(xmin, x), xmax = std::max(xmax, x);
      ymin = std::min(ymin, y), ymax = std::max(ymax, y);
    }
  }
  if (lines.empty() || xmin > xmax) return;
  if (xmax - xmin < 1e-9) xmin -= 0.1, xmax += 0.1;
  ymin = std::min(ymin, 0.7), ymax = std::max(ymax, 1.3);  // the requested range is always in view
  const double pad = 0.05 * (ymax - ymin);
  ymin -= pad, ymax += pad;
  const int left = x0 + 44, right = x0 + w - 8, top = y0 + 18, bottom = y0 + h - 30;
  auto px = [&](double x) { return left + (x - xmin) / (xmax - xmin) * (right - left); };
  auto py = [&](double y) { return bottom - (y - ymin) / (ymax - ymin) * (bottom - top); };
  c.text(left, y0 + 4, peak ? "peak (relative to scale 1)" : "collective (relative to scale 1)", kInk);
  // Grid and tick labels every 0.1 of the scale, and on the value axis every 0.1 or 0.2.
  // A tick step of 1, 2 or 5 times a power of ten that gives at most about 10 ticks.
  double ystep = std::pow(10.0, std::floor(std::log10((ymax - ymin) / 10)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if ((ymax - ymin) / (ystep * m) <= 10) {
      ystep *= m;
      break;
    }
  for (double y = std::ceil(ymin / ystep) * ystep; y <= ymax; y += ystep) {
    c.line(left, py(y), right, py(y), kGrid);
    std::string label = fixed(y, ystep < 0.1 ? 2 : 1);
    c.text(left - 4 - Canvas::text_width(label), static_cast<int>(py(y)) - 3, label, kInk);
  }
  for (double x = std::ceil(xmin * 10 - 1e-6) / 10; x <= xmax + 1e-9; x += 0.1) {
    c.line(px(x), top, px(x), bottom, kGrid);
    std::string label = fixed(x, 1);
    c.text(static_cast<int>(px(x)) - Canvas::text_width(label) / 2, bottom + 6, label, kInk);
  }
  c.line(px(xmin), py(xmin), px(xmax), py(xmax), {180, 180, 180});  // the ideal: measured = requested
  c.line(left, bottom, right, bottom, kInk);
  c.line(left, top, left, bottom, kInk);
  c.text((left + right) / 2 - Canvas::text_width("requested scale") / 2, bottom + 18, "requested scale", kInk);
  for (size_t g = 0; g < lines.size(); ++g) {
    const Rgb col = kColours[g % 8];
    for (size_t k = 0; k + 1 < lines[g].size(); ++k)
      c.line(px(lines[g][k].first), py(lines[g][k].second), px(lines[g][k + 1].first), py(lines[g][k + 1].second), col,
             2);
    for (const auto& [x, y] : lines[g])
      c.fill(static_cast<int>(px(x)) - 2, static_cast<int>(py(y)) - 2, static_cast<int>(px(x)) + 3,
             static_cast<int>(py(y)) + 3, col);
  }
}

std::string slug(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (std::isalnum(static_cast<unsigned char>(ch)))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    else if (!out.empty() && out.back() != '-')
      out += '-';
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.substr(0, 60);
}

}  // namespace

Canvas trend_plot(const PromptConsistency& p) {
  const int w = 1000, h = 340;
  Canvas c(w, h);
  c.text(10, 8, p.prompt.text + " (" + p.prompt.category + ")", kInk, 2);
  panel(c, 0, 30, 380, h - 30, p, true);
  panel(c, 380, 30, 380, h - 30, p, false);
  int y = 60;
  for (size_t g = 0; g < p.regions.size(); ++g) {
    const Rgb col = kColours[g % 8];
    c.fill(772, y, 786, y + 7, col);
    std::string label = p.regions[g];
    if (g < p.peak.size()) label += " " + fixed(p.peak[g].rho, 2) + "/" + fixed(p.collective[g].rho, 2);
    c.text(790, y, label, kInk);
    y += 16;
  }
  c.text(772, y + 4, "rho peak/coll.", kInk);
  return c;
}

std::vector<std::string> write_trend_plots(const Consistency& c, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(ErrorCode::kIo, dir, "cannot create the plot folder: " + ec.message());
  std::vector<std::string> paths;
  for (size_t i = 0; i < c.prompts.size(); ++i) {
    char prefix[32];
    std::snprintf(prefix, sizeof prefix, "%02zu-", i + 1);
    std::string path = dir + "/" + prefix + slug(c.prompts[i].prompt.text) + ".png";
    write_png(path, trend_plot(c.prompts[i]));
    paths.push_back(path);
  }
  return paths;
}

}  // namespace effort
