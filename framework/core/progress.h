#pragma once
// One progress line for long work: "label 120/3076 (3.9%) | 41.2 items/s | eta 1m14s | extra".
// On a terminal it redraws in place; elsewhere (CI, pipes) it prints a line every few seconds.
#include <chrono>
#include <string>

namespace effort {

/// Reports progress of a counted loop through the logging path's stream (stderr).
class Progress {
 public:
  Progress(std::string label, long total, std::string unit = "items");
  ~Progress();
  void advance(long n = 1, const std::string& extra = "");
  void set(long done, const std::string& extra = "");
  /// Starts counting from `done` (a resumed job), so rates and ETA cover only this run's work.
  void rebase(long done);
  /// Prints the final line (total, elapsed time); called by the destructor if not called before.
  void finish(const std::string& extra = "");
  double elapsed_seconds() const;

 private:
  void draw(bool final_line);
  std::string label_, unit_, extra_;
  long total_, done_ = 0, base_ = 0;
  bool tty_, finished_ = false, drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

std::string format_duration(double seconds);

}  // namespace effort
