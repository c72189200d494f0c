// Feedback on stderr: live progress on a terminal, one summary line otherwise.
#pragma once

#include <chrono>
#include <string>

namespace fvr::cli {

class Progress {
 public:
  explicit Progress(bool quiet);
  ~Progress();
  // A stage and its fraction done; shown live on a terminal.
  void update(const std::string& stage, double fraction);
  // The closing line, shown on a terminal and off it (not when quiet).
  void summary(const std::string& line);
  double seconds() const;

 private:
  bool quiet_;
  bool terminal_;
  bool line_open_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace fvr::cli
