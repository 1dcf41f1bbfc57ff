// A progress bar on stderr for long jobs (redrawn in place, quiet when stderr is not a tty).
#pragma once

#include <chrono>
#include <string>

namespace psp {

class Progress {
 public:
  /// total: number of steps; label: shown before the bar.
  Progress(std::string label, long total);
  ~Progress();
  /// Advance by n steps; redraws at most ~10 times a second.
  void tick(long n = 1, const std::string& note = {});
  /// Finish the bar with a newline (idempotent).
  void done();

 private:
  void draw(const std::string& note);
  std::string label_;
  long total_ = 0, count_ = 0;
  bool tty_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace psp
