#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace psp {

Progress::Progress(std::string label, long total)
    : label_(std::move(label)), total_(total), tty_(isatty(fileno(stderr))) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { done(); }

void Progress::tick(long n, const std::string& note) {
  count_ += n;
  auto now = std::chrono::steady_clock::now();
  if (tty_ && (now - last_draw_ > std::chrono::milliseconds(100) || count_ >= total_)) {
    last_draw_ = now;
    draw(note);
  }
}

void Progress::draw(const std::string& note) {
  const int width = 30;
  double frac = total_ > 0 ? double(count_) / double(total_) : 1.0;
  if (frac > 1) frac = 1;
  int filled = int(frac * width);
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
  std::fprintf(stderr, "\33[2K\r%s [%.*s%*s] %ld/%ld %.0fs eta %.0fs %s", label_.c_str(), filled,
               "##############################", width - filled, "", count_, total_, secs, eta,
               note.c_str());
  std::fflush(stderr);
}

void Progress::done() {
  if (finished_) return;
  finished_ = true;
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) {
    draw("");
    std::fprintf(stderr, "\n");
  } else if (total_ > 1) {
    std::fprintf(stderr, "%s: %ld/%ld in %.1f s\n", label_.c_str(), count_, total_, secs);
  }
}

}  // namespace psp
