// Transfer functions: built-in colour maps and the three channel volumes.
#include "fvr/colour.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "fvr/error.h"

namespace fvr {

namespace {

// A colour map's control points over t in [0, 1]: (t, r, g, b).
struct NamedMap {
  const char* name;
  std::vector<std::array<double, 4>> points;
};

const std::vector<NamedMap>& named_maps() {
  static const std::vector<NamedMap> maps = {
      {"gray", {{0, 0, 0, 0}, {1, 1, 1, 1}}},
      // Black, red, yellow, white (matplotlib's "hot", starting at black).
      {"hot", {{0, 0, 0, 0}, {0.365079, 1, 0, 0}, {0.746032, 1, 1, 0}, {1, 1, 1, 1}}},
      // Grey with a blue tinge (matplotlib's "bone").
      {"bone",
       {{0, 0, 0, 0},
        {0.365079, 0.319444, 0.319444, 0.444444},
        {0.746032, 0.652778, 0.777778, 0.777778},
        {1, 1, 1, 1}}},
      // Cyan to magenta (matplotlib's "cool").
      {"cool", {{0, 0, 1, 1}, {1, 1, 0, 1}}},
      // Five samples of matplotlib's "viridis".
      {"viridis",
       {{0, 0.267004, 0.004874, 0.329415},
        {0.25, 0.229739, 0.322361, 0.545706},
        {0.5, 0.127568, 0.566949, 0.550556},
        {0.75, 0.369214, 0.788888, 0.382914},
        {1, 0.993248, 0.906157, 0.143936}}},
  };
  return maps;
}

std::string names_list() {
  std::string list;
  for (const auto& name : colormap_names()) list += (list.empty() ? "" : ", ") + name;
  return list;
}

}  // namespace

std::array<double, 3> TransferFunction::operator()(double v) const {
  if (points.empty()) return {0, 0, 0};
  if (std::isnan(v)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  // Step 1: clamp outside the ends.
  const auto& first = points.front();
  const auto& last = points.back();
  if (v <= first[0]) return {first[1], first[2], first[3]};
  if (v >= last[0]) return {last[1], last[2], last[3]};
  // Step 2: the segment [a, b] holding v (a[0] < v < b[0] or v == a[0]), linear inside it.
  const auto b =
      std::upper_bound(points.begin(), points.end(), v,
                       [](double x, const std::array<double, 4>& p) { return x < p[0]; });
  const auto& hi = *b;
  const auto& lo = *(b - 1);
  const double t = (v - lo[0]) / (hi[0] - lo[0]);
  std::array<double, 3> out;
  for (int c = 0; c < 3; ++c) out[c] = lo[c + 1] + t * (hi[c + 1] - lo[c + 1]);
  return out;
}

std::vector<std::string> colormap_names() {
  std::vector<std::string> names;
  for (const auto& m : named_maps()) names.push_back(m.name);
  return names;
}

TransferFunction colormap(const std::string& name, double lo, double hi) {
  const auto& maps = named_maps();
  const auto it =
      std::find_if(maps.begin(), maps.end(), [&](const NamedMap& m) { return name == m.name; });
  if (it == maps.end())
    throw UsageError("unknown colour map '" + name + "'; known: " + names_list());
  if (!(lo < hi) || !std::isfinite(lo) || !std::isfinite(hi)) {
    std::ostringstream s;
    s << "colour map range [" << lo << ", " << hi
      << "] is empty; the high end must exceed the low end";
    throw UsageError(s.str());
  }
  // Stretch t in [0, 1] over [lo, hi]; the ends are exactly lo and hi.
  TransferFunction tf;
  for (const auto& p : it->points) {
    const double value = p[0] == 1 ? hi : lo + p[0] * (hi - lo);
    tf.points.push_back({value, p[1], p[2], p[3]});
  }
  return tf;
}

std::array<Volume, 3> apply_transfer_function(const Volume& v, const TransferFunction& tf) {
  // Step 1: three empty volumes with the input's geometry.
  std::array<Volume, 3> out;
  for (auto& channel : out) {
    channel.size = v.size;
    channel.spacing = v.spacing;
    channel.origin = v.origin;
    channel.direction = v.direction;
    channel.data.resize(v.data.size());
  }
  // Step 2: each voxel through the transfer function.
  for (std::size_t i = 0; i < v.data.size(); ++i) {
    const auto rgb = tf(v.data[i]);
    for (int c = 0; c < 3; ++c) out[c].data[i] = static_cast<float>(rgb[c]);
  }
  return out;
}

}  // namespace fvr
