#include "fvr/filter.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <vector>

#include "fvr/error.h"

namespace fvr {

double gaussian_rolloff(double rho, double cut) {
  const double r = rho / cut;
  return std::exp(-std::numbers::ln2 * r * r);
}

double level_taper(double x) {
  x = std::abs(x);
  if (x <= 0.6) return 1;
  if (x >= 1) return 0;
  return 0.5 * (1 + std::cos(std::numbers::pi * (x - 0.6) / 0.4));
}

double FrequencyFilter::response(double rho) const {
  switch (kind) {
    case Kind::none:
      return 1;
    case Kind::lowpass:
      return gaussian_rolloff(rho, f1);
    case Kind::highpass:
      return 1 - gaussian_rolloff(rho, f1);
    case Kind::bandpass:
      return gaussian_rolloff(rho, f2) - gaussian_rolloff(rho, f1);
    case Kind::highboost:
      return 1 + gain * (1 - gaussian_rolloff(rho, f1));
  }
  return 1;
}

std::string FrequencyFilter::describe() const {
  char b[96];
  switch (kind) {
    case Kind::none:
      return "none";
    case Kind::lowpass:
      std::snprintf(b, sizeof b, "lowpass:%g", f1);
      break;
    case Kind::highpass:
      std::snprintf(b, sizeof b, "highpass:%g", f1);
      break;
    case Kind::bandpass:
      std::snprintf(b, sizeof b, "bandpass:%g,%g", f1, f2);
      break;
    case Kind::highboost:
      std::snprintf(b, sizeof b, "highboost:%g,%g", gain, f1);
      break;
  }
  return b;
}

FrequencyFilter FrequencyFilter::parse(const std::string& text, double default_cut) {
  const auto fail = [&](const std::string& why) -> FrequencyFilter {
    throw UsageError("filter '" + text + "' " + why +
                     " (lowpass:F, highpass:F, bandpass:F1,F2 or highboost:GAIN[,F], F in "
                     "cycles per world unit)");
  };
  const auto colon = text.find(':');
  if (colon == std::string::npos) return fail("has no parameters");
  const std::string name = text.substr(0, colon);
  std::vector<double> args;
  std::stringstream in(text.substr(colon + 1));
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) return fail("has a malformed number");
    args.push_back(v);
  }
  FrequencyFilter f;
  if (name == "lowpass" || name == "highpass") {
    if (args.size() != 1 || args[0] <= 0) return fail("needs one positive cut-off");
    f.kind = name == "lowpass" ? Kind::lowpass : Kind::highpass;
    f.f1 = args[0];
  } else if (name == "bandpass") {
    if (args.size() != 2 || args[0] <= 0 || args[1] <= args[0])
      return fail("needs two cut-offs 0 < F1 < F2");
    f.kind = Kind::bandpass;
    f.f1 = args[0];
    f.f2 = args[1];
  } else if (name == "highboost") {
    if (args.empty() || args.size() > 2 || args[0] < 0 || (args.size() == 2 && args[1] <= 0))
      return fail("needs a gain >= 0 and an optional positive cut-off");
    f.kind = Kind::highboost;
    f.gain = args[0];
    f.f1 = args.size() == 2 ? args[1] : default_cut;
  } else {
    return fail("names no known filter");
  }
  return f;
}

}  // namespace fvr
