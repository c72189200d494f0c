// fvr::Error: the one exception type for conditions a user can act on.
#pragma once

#include <stdexcept>
#include <string>

namespace fvr {

// A failure caused by the input or the request (bad file, bad geometry, not enough memory).
// The message is written for the user; the command line prints it and exits with status 1.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A request that is malformed in itself (a zero view vector, a size of 0). The command line
// maps it to exit status 2, like a malformed flag.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(message) {}
};

// A malformed value of one named option: a field of SpectrumOptions (tolerance, kernel_width,
// oversampling, period) or a view set's parameter (tilt_axis). The message names the option;
// the command line and Python each map the name to their own flag or keyword, in one table.
class OptionError : public UsageError {
 public:
  OptionError(const std::string& option, const std::string& problem)
      : UsageError(option + ": " + problem), option_(option), problem_(problem) {}
  const std::string& option() const { return option_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string option_, problem_;
};

}  // namespace fvr
