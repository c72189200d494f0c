// Transfer function files: JSON through nlohmann, checked point by point.
#include "fvr/io/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

namespace {

std::string point_text(std::size_t index) {
  return "point " + std::to_string(index + 1);
}

}  // namespace

TransferFunction parse_transfer_function(const std::string& json_text) {
  // Step 1: JSON at all.
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what.erase(0, at + 2);
    throw UsageError("transfer function: not valid JSON (" + what + ")");
  }
  // Step 2: a non-empty "points" array.
  if (!doc.is_object() || !doc.contains("points"))
    throw UsageError(
        "transfer function: no \"points\"; expected {\"points\": [[value, r, g, b], ...]}");
  const auto& points = doc["points"];
  if (!points.is_array() || points.empty())
    throw UsageError("transfer function: \"points\" must be a non-empty array of [value, r, g, b]");
  // Step 3: each point four finite numbers, densities >= 0, values increasing.
  TransferFunction tf;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const bool numbers =
        p.is_array() && p.size() == 4 &&
        std::all_of(p.begin(), p.end(), [](const nlohmann::json& x) { return x.is_number(); });
    std::array<double, 4> q{};
    if (numbers)
      for (int k = 0; k < 4; ++k) q[k] = p[k].get<double>();
    if (!numbers || !std::all_of(q.begin(), q.end(), [](double x) { return std::isfinite(x); }))
      throw UsageError("transfer function: " + point_text(i) + " is " + p.dump() +
                       "; each point must be 4 finite numbers [value, r, g, b]");
    for (int k = 1; k < 4; ++k) {
      if (q[k] < 0)
        throw UsageError("transfer function: " + point_text(i) + " " + p.dump() +
                         " has a negative density; densities must be >= 0");
    }
    if (!tf.points.empty() && !(q[0] > tf.points.back()[0])) {
      std::ostringstream s;
      s << "transfer function: values must increase, but " << point_text(i) << " has value " << q[0]
        << " after " << tf.points.back()[0];
      throw UsageError(s.str());
    }
    tf.points.push_back(q);
  }
  return tf;
}

TransferFunction read_transfer_function(const std::string& path) {
  const std::string text = read_text_file(path);
  try {
    return parse_transfer_function(text);
  } catch (const UsageError& e) {
    throw UsageError("'" + path + "': " + e.what());
  }
}

}  // namespace fvr::io
