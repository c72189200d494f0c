#include "json_line.h"

#include <cmath>

namespace fvr::cli {

std::string json_line(const nlohmann::ordered_json& value) {
  std::string out;
  if (value.is_object()) {
    out = "{";
    for (auto it = value.begin(); it != value.end(); ++it)
      out += (it == value.begin() ? "" : ", ") + nlohmann::json(it.key()).dump() + ": " +
             json_line(it.value());
    return out + "}";
  }
  if (value.is_array()) {
    out = "[";
    for (std::size_t i = 0; i < value.size(); ++i) out += (i ? ", " : "") + json_line(value[i]);
    return out + "]";
  }
  return value.dump();
}

double rounded(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::isfinite(value) ? std::round(value * scale) / scale : value;
}

}  // namespace fvr::cli
