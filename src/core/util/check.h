// Internal invariants: cheap checks, on in every build, that turn a broken assumption of the
// resampler into an exception with both values instead of a read out of bounds.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace fvr::detail {

// A violated internal invariant: a bug in fvr, not a problem with the input.
class InvariantError : public std::logic_error {
 public:
  explicit InvariantError(const std::string& message) : std::logic_error(message) {}
};

[[noreturn]] inline void check_failed(const char* expr, const char* file, int line,
                                      const std::string& detail) {
  std::ostringstream s;
  s << "internal error: " << expr << " failed at " << file << ":" << line;
  if (!detail.empty()) s << " (" << detail << ")";
  s << "; please report it with the command that caused it";
  throw InvariantError(s.str());
}

}  // namespace fvr::detail

// FVR_CHECK(condition, message): the message (a << chain) is built only when the check fails.
#define FVR_CHECK(cond, message)                                                       \
  do {                                                                                 \
    if (!(cond)) [[unlikely]] {                                                        \
      std::ostringstream fvr_check_detail_;                                            \
      fvr_check_detail_ << message;                                                    \
      ::fvr::detail::check_failed(#cond, __FILE__, __LINE__, fvr_check_detail_.str()); \
    }                                                                                  \
  } while (0)
