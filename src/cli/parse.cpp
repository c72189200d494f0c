#include "parse.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "fvr/error.h"

namespace fvr::cli {

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = text.find(sep, start);
    parts.push_back(text.substr(start, pos - start));
    if (pos == std::string::npos) return parts;
    start = pos + 1;
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

}  // namespace

double parse_number(const std::string& text, const std::string& flag) {
  const std::string t = trim(text);
  double v = 0;
  const char* end = t.data() + t.size();
  const auto [ptr, ec] = std::from_chars(t.data(), end, v);
  if (t.empty() || ec != std::errc() || ptr != end || !std::isfinite(v))
    throw UsageError(flag + ": '" + text + "' is not a finite number");
  return v;
}

Vec3 parse_vec3(const std::string& text, const std::string& flag) {
  const auto parts = split(text, ',');
  if (parts.size() != 3)
    throw UsageError(flag + ": expected three numbers X,Y,Z, got '" + text + "'");
  return {parse_number(parts[0], flag), parse_number(parts[1], flag), parse_number(parts[2], flag)};
}

std::vector<double> parse_numbers(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  for (const std::string& part : split(text, ',')) out.push_back(parse_number(part, flag));
  return out;
}

std::pair<int, int> parse_size(const std::string& text, const std::string& flag) {
  auto parts = split(text, 'x');
  if (parts.size() == 1) parts.push_back(parts[0]);
  if (parts.size() != 2) throw UsageError(flag + ": expected WIDTHxHEIGHT, got '" + text + "'");
  int wh[2];
  for (int i = 0; i < 2; ++i) {
    const std::string t = trim(parts[i]);
    long long v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
      throw UsageError(flag + ": expected WIDTHxHEIGHT in whole pixels, got '" + text + "'");
    if (v <= 0) throw UsageError(flag + ": image size must be at least 1x1, got '" + text + "'");
    if (v > 1000000) throw UsageError(flag + ": image size above 1000000 pixels per side");
    wh[i] = static_cast<int>(v);
  }
  return {wh[0], wh[1]};
}

std::pair<double, double> parse_pair(const std::string& text, const std::string& flag) {
  const auto parts = split(text, ',');
  if (parts.size() != 2) throw UsageError(flag + ": expected LO,HI, got '" + text + "'");
  const double lo = parse_number(parts[0], flag), hi = parse_number(parts[1], flag);
  if (!(hi > lo)) throw UsageError(flag + ": HI must be greater than LO, got '" + text + "'");
  return {lo, hi};
}

std::string extension(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  const auto slash = lower.find_last_of('/');
  const std::string name = slash == std::string::npos ? lower : lower.substr(slash + 1);
  if (name.size() > 7 && name.ends_with(".nii.gz")) return ".nii.gz";
  const auto dot = name.find_last_of('.');
  return dot == std::string::npos ? "" : name.substr(dot);
}

void check_threads(int threads) {
  if (threads < 0 || threads > 1024) throw UsageError("--threads: must be 0 (all cores) to 1024");
}

FrequencyFilter parse_filter(const std::string& text, double default_cut) {
  try {
    return FrequencyFilter::parse(text, default_cut);
  } catch (const UsageError& e) {
    // "filter 'TEXT' why" -> "--filter: 'TEXT' why"
    std::string why = e.what();
    if (why.rfind("filter ", 0) == 0) why.erase(0, 7);
    throw UsageError("--filter: " + why);
  }
}

Lighting parse_lighting(const std::string& depth_cue, const std::string& shade) {
  Lighting l;
  if (!shade.empty()) {
    try {
      l = Lighting::parse_shade(shade);
    } catch (const UsageError& e) {
      std::string why = e.what();
      if (why.rfind("shade ", 0) == 0) why.erase(0, 6);
      throw UsageError("--shade: " + why);
    }
  }
  if (!depth_cue.empty()) {
    if (depth_cue.rfind("exp:", 0) == 0)
      throw UsageError("--depth-cue: '" + depth_cue +
                       "': the exponential cue is not available; give K in [0, 1] (the linear "
                       "weight 1 - K t / D)");
    l.depth_cue = parse_number(depth_cue, "--depth-cue");
    if (!(l.depth_cue >= 0 && l.depth_cue <= 1))
      throw UsageError("--depth-cue: '" + depth_cue + "' must be between 0 and 1");
  }
  return l;
}

std::string flag_message(const OptionError& e) {
  static const std::map<std::string, std::string> flags = {
      {"tolerance", "--tolerance"},
      {"kernel_width", "--kernel-width"},
      {"oversampling", "--pad"},
      {"tilt_axis", "--tilt-axis"},
  };
  const auto it = flags.find(e.option());
  return (it != flags.end() ? it->second : e.option()) + ": " + e.problem();
}

void check_kernel_choice(double tolerance, const std::string& kernel) {
  if (tolerance > 0 && !kernel.empty())
    throw UsageError("--tolerance chooses the kernel; give --tolerance or --kernel, not both");
}

}  // namespace fvr::cli
