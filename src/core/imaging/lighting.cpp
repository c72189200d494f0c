// Depth cueing and shading: the options' text forms.
#include "fvr/lighting.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "fvr/error.h"

namespace fvr {

std::string Lighting::describe() const {
  std::string out;
  char b[160];
  if (cued()) {
    std::snprintf(b, sizeof b, "depth cue %g", depth_cue);
    out += b;
  }
  if (shaded()) {
    std::snprintf(b, sizeof b, "%sshade light (%g, %g, %g) ambient %g", out.empty() ? "" : ", ",
                  light.x, light.y, light.z, ambient);
    out += b;
  }
  return out.empty() ? "none" : out;
}

Lighting Lighting::parse_shade(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return UsageError("shade '" + text + "': " + why +
                      " (expected LX,LY,LZ[,AMBIENT]: the direction towards the light, ambient "
                      "in [0, 1])");
  };
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto space = [](char c) { return c == ' ' || c == '\t'; };
    while (!item.empty() && space(item.back())) item.pop_back();
    while (!item.empty() && space(item.front())) item.erase(item.begin());
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      throw bad("'" + item + "' is not a number");
    }
    if (used != item.size() || !std::isfinite(x)) throw bad("'" + item + "' is not a number");
    v.push_back(x);
  }
  if (!text.empty() && text.back() == ',') throw bad("trailing comma");
  if (v.size() != 3 && v.size() != 4) throw bad("3 or 4 numbers needed");
  Lighting l;
  l.light = {v[0], v[1], v[2]};
  if (!l.shaded()) throw bad("the light direction is zero");
  if (!std::isnormal(norm(l.light))) throw bad("the light direction's length is out of range");
  l.ambient = v.size() == 4 ? v[3] : 0.1;
  if (!(l.ambient >= 0 && l.ambient <= 1)) throw bad("ambient must be in [0, 1]");
  return l;
}

}  // namespace fvr
