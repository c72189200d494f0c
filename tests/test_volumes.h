// Volumes and files shared by several tests: a structured correlation template, a
// hand-written 3-component NRRD, and numbers for RecordProperty.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "fvr/volume.h"

namespace fvr::testing {

// An asymmetric structured template: two offset blobs of opposite sign and a ripple.
inline Volume feature(std::array<std::int64_t, 3> s) {
  Volume p(s, {1, 1, 1});
  for (std::int64_t k = 0; k < s[2]; ++k)
    for (std::int64_t j = 0; j < s[1]; ++j)
      for (std::int64_t i = 0; i < s[0]; ++i) {
        const double x = i - s[0] / 2, y = j - s[1] / 2, z = k - s[2] / 2;
        const double a = (x - 0.8) * (x - 0.8) + (y + 0.5) * (y + 0.5) + (z - 0.3) * (z - 0.3);
        const double b = (x + 1.8) * (x + 1.8) + (y - 1.5) * (y - 1.5) + (z + 1) * (z + 1);
        p.at(i, j, k) = static_cast<float>(std::exp(-a / (2 * 1.6 * 1.6)) -
                                           0.7 * std::exp(-b / (2 * 1.2 * 1.2)) +
                                           0.25 * std::sin(1.3 * x + 0.7 * y - 0.9 * z));
      }
  return p;
}

// Writes the three channel volumes as one float NRRD with 3 components per voxel (components
// fastest), the component axis of the given kind ("RGB-color", "3-vector"). Returns the path.
inline std::string write_three_component_nrrd(const std::string& path,
                                              const std::array<Volume, 3>& c,
                                              const std::string& kind) {
  std::vector<float> data;
  for (std::size_t i = 0; i < c[0].data.size(); ++i)
    for (int k = 0; k < 3; ++k) data.push_back(c[k].data[i]);
  const auto& n = c[0].size;
  std::ofstream out(path, std::ios::binary);
  out << "NRRD0004\ntype: float\ndimension: 4\nsizes: 3 " << n[0] << " " << n[1] << " " << n[2]
      << "\nkinds: " << kind << " domain domain domain\nencoding: raw\nendian: little\n\n";
  out.write(reinterpret_cast<const char*>(data.data()),
            static_cast<std::streamsize>(data.size() * sizeof(float)));
  return path;
}

// A measured number for RecordProperty, three significant digits.
inline std::string number(double x) {
  std::ostringstream s;
  s << std::setprecision(3) << x;
  return s.str();
}

}  // namespace fvr::testing
