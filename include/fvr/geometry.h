// Small fixed-size vector and matrix maths for view geometry (world coordinates, double).
#pragma once

#include <array>
#include <cmath>

namespace fvr {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
constexpr Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
constexpr Vec3 operator-(Vec3 a) {
  return {-a.x, -a.y, -a.z};
}
constexpr Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
constexpr Vec3 operator*(Vec3 a, double s) {
  return s * a;
}
constexpr double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) {
  return std::sqrt(dot(a, a));
}
inline Vec3 normalized(Vec3 a) {
  return (1.0 / norm(a)) * a;
}

// Row-major 3x3 matrix; m[r][c].
struct Mat3 {
  std::array<std::array<double, 3>, 3> m{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  static constexpr Mat3 identity() { return Mat3{}; }
  constexpr Vec3 column(int c) const { return {m[0][c], m[1][c], m[2][c]}; }
  constexpr Vec3 operator*(Vec3 v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  constexpr Mat3 transposed() const {
    Mat3 t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) t.m[r][c] = m[c][r];
    return t;
  }
};

constexpr double determinant(const Mat3& a) {
  return dot(a.column(0), cross(a.column(1), a.column(2)));
}

// Inverse of an invertible matrix (columns of its transpose are the dual basis of a's columns).
constexpr Mat3 inverse(const Mat3& a) {
  const Vec3 c0 = a.column(0), c1 = a.column(1), c2 = a.column(2);
  const double s = 1 / determinant(a);
  const Vec3 d[3] = {s * cross(c1, c2), s * cross(c2, c0), s * cross(c0, c1)};
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = d[i][j];
  return r;
}

// Rotation by `degrees` about the unit axis `axis` (right-handed), applied to v.
inline Vec3 rotate(Vec3 v, Vec3 axis, double degrees) {
  const double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  const Vec3 k = normalized(axis);
  return c * v + s * cross(k, v) + (1 - c) * dot(k, v) * k;
}

}  // namespace fvr
