#include "progress.h"

#include <unistd.h>

#include <cstdio>

namespace fvr::cli {

Progress::Progress(bool quiet)
    : quiet_(quiet),
      terminal_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (line_open_) std::fputc('\n', stderr);
}

double Progress::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(const std::string& stage, double fraction) {
  if (quiet_ || !terminal_) return;
  std::fprintf(stderr, "\r\033[Kfvr: %s %3.0f%%  (%.1f s)", stage.c_str(), 100 * fraction,
               seconds());
  std::fflush(stderr);
  line_open_ = true;
}

void Progress::summary(const std::string& line) {
  if (quiet_) return;
  if (line_open_) std::fputs("\r\033[K", stderr);
  line_open_ = false;
  std::fprintf(stderr, "fvr: %s\n", line.c_str());
}

}  // namespace fvr::cli
