// JSON output of the commands (fvr bench --json, fvr find --json): one object per line.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace fvr::cli {

// The value on one line, written by nlohmann (escaping, numbers) with ", " and ": " between
// items, as a JSON Lines record: {"key": "value", "list": [1, 2]}.
std::string json_line(const nlohmann::ordered_json& value);

// `value` rounded to `decimals` places (a timing or a size that carries no more).
double rounded(double value, int decimals);

}  // namespace fvr::cli
