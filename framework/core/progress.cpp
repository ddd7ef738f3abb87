#include "framework/core/progress.h"

#include <unistd.h>

#include <cstdio>

#include "framework/core/log.h"

namespace effort {

std::string format_duration(double s) {
  if (s < 0 || s != s) return "?";
  long t = static_cast<long>(s + 0.5);
  char buf[64];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%.1fs", s);
  return buf;
}

Progress::Progress(std::string label, long total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      tty_(isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (!finished_) finish();
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(long n, const std::string& extra) { set(done_ + n, extra); }

void Progress::rebase(long done) {
  done_ = base_ = done;
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

void Progress::set(long done, const std::string& extra) {
  done_ = done;
  extra_ = extra;
  auto now = std::chrono::steady_clock::now();
  double since = std::chrono::duration<double>(now - last_draw_).count();
  // A log file gets a line every 5 s, but its first within a second: whoever watches it knows
  // early that the work started.
  const double every = tty_ ? 0.2 : (drawn_ ? 5.0 : 1.0);
  if (since >= every || done_ == total_) {
    last_draw_ = now;
    drawn_ = true;
    draw(false);
  }
}

void Progress::finish(const std::string& extra) {
  if (finished_) return;
  finished_ = true;
  if (!extra.empty()) extra_ = extra;
  draw(true);
}

void Progress::draw(bool final_line) {
  double el = elapsed_seconds();
  double rate = el > 0 ? (done_ - base_) / el : 0;
  char buf[512];
  if (final_line && unit_ == "%") {
    std::snprintf(buf, sizeof buf, "%s done in %s%s%s", label_.c_str(), format_duration(el).c_str(),
                  extra_.empty() ? "" : " | ", extra_.c_str());
  } else if (final_line) {
    std::snprintf(buf, sizeof buf, "%s %ld/%ld %s in %s (%.1f %s/s)%s%s", label_.c_str(), done_, total_, unit_.c_str(),
                  format_duration(el).c_str(), rate, unit_.c_str(), extra_.empty() ? "" : " | ", extra_.c_str());
  } else {
    double pct = total_ > 0 ? 100.0 * done_ / total_ : 0;
    double eta = rate > 0 ? (total_ - done_) / rate : -1;
    std::snprintf(buf, sizeof buf, "%s %ld/%ld (%.1f%%) | %.1f %s/s | eta %s%s%s", label_.c_str(), done_, total_, pct,
                  rate, unit_.c_str(), format_duration(eta).c_str(), extra_.empty() ? "" : " | ", extra_.c_str());
  }
  if (tty_ && log::rank() <= 0) {
    std::fprintf(stderr, "\r\033[K%s%s", buf, final_line ? "\n" : "");
    std::fflush(stderr);
  } else if (log::rank() <= 0) {
    log::info(buf);
  }
}

}  // namespace effort
