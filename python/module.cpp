// The fvr Python module: the exceptions, the array and geometry helpers, and the parts
// (views, spectrum, tomography, io) registered in turn.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "common.h"
#include "fvr/error.h"
#include "fvr/kernel.h"

namespace fvr::python {

namespace {

std::string shape_text(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

template <typename T>
std::int64_t count_nonfinite(const T* p, std::size_t n) {
  std::int64_t count = 0;
  for (std::size_t i = 0; i < n; ++i) count += !std::isfinite(p[i]);
  return count;
}

}  // namespace

Dtype check_array(const py::array& a, int ndim, const std::string& what) {
  if (py::isinstance(a, py::module_::import("numpy.ma").attr("MaskedArray")))
    throw UsageError(what + ": a masked array (its mask would be ignored); pass a.filled(value)");
  Dtype dtype;
  if (a.dtype().is(py::dtype::of<float>()))
    dtype = Dtype::float32;
  else if (a.dtype().is(py::dtype::of<double>()))
    dtype = Dtype::float64;
  else
    throw UsageError(what + ": dtype " + py::str(a.dtype()).cast<std::string>() +
                     "; pass float32 or float64 (for example a.astype(numpy.float32))");
  if (a.ndim() != ndim)
    throw UsageError(what + ": expected a " + std::to_string(ndim) + "-D array, got shape " +
                     shape_text(a));
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    if (a.shape(i) == 0) throw UsageError(what + ": a side of length 0, shape " + shape_text(a));
  if (!(a.flags() & py::array::c_style))
    throw UsageError(what + ": not C-contiguous; pass numpy.ascontiguousarray(a)");
  return dtype;
}

void check_finite(const py::array& a, const std::string& what) {
  check_finite(a.data(), a.dtype().is(py::dtype::of<float>()) ? Dtype::float32 : Dtype::float64,
               static_cast<std::size_t>(a.size()), what);
}

void check_finite(const void* data, Dtype dtype, std::size_t n, const std::string& what) {
  const std::int64_t bad = dtype == Dtype::float32
                               ? count_nonfinite(static_cast<const float*>(data), n)
                               : count_nonfinite(static_cast<const double*>(data), n);
  if (bad > 0)
    throw UsageError(what + ": " + std::to_string(bad) + " NaN or infinite value" +
                     (bad > 1 ? "s" : ""));
}

py::array_t<float> image_array(Image&& image) {
  const py::ssize_t h = image.height, w = image.width;
  return owning_array(std::move(image.pixels), {h, w});
}

Vec3 vec3_from(const py::object& value, const std::string& what) {
  std::vector<double> v;
  try {
    v = value.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw UsageError(what + ": expected three numbers (x, y, z)");
  }
  if (v.size() != 3) throw UsageError(what + ": expected three numbers (x, y, z)");
  for (double x : v)
    if (!std::isfinite(x)) throw UsageError(what + ": not finite");
  return {v[0], v[1], v[2]};
}

Mat3 mat3_from(const py::object& value, const std::string& what) {
  std::vector<std::vector<double>> rows;
  try {
    rows = value.cast<std::vector<std::vector<double>>>();
  } catch (const py::cast_error&) {
    // a flat sequence of 9 numbers, row-major, as ITK's GetDirection gives it in SimpleITK
    std::vector<double> flat;
    try {
      flat = value.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
      throw UsageError(what + ": expected a 3 x 3 matrix or 9 numbers");
    }
    if (flat.size() != 9) throw UsageError(what + ": expected a 3 x 3 matrix or 9 numbers");
    rows = {{flat[0], flat[1], flat[2]}, {flat[3], flat[4], flat[5]}, {flat[6], flat[7], flat[8]}};
  }
  if (rows.size() != 3) throw UsageError(what + ": expected a 3 x 3 matrix or 9 numbers");
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    if (rows[r].size() != 3) throw UsageError(what + ": expected a 3 x 3 matrix or 9 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(rows[r][c])) throw UsageError(what + ": not finite");
      m.m[r][c] = rows[r][c];
    }
  }
  return m;
}

VolumeGeometry geometry_from(std::array<std::int64_t, 3> size, const py::object& spacing,
                             const py::object& origin, const py::object& direction) {
  VolumeGeometry g;
  g.size = size;
  if (!spacing.is_none()) g.spacing = vec3_from(spacing, "spacing");
  for (int a = 0; a < 3; ++a)
    if (!(g.spacing[a] > 0)) throw UsageError("spacing: must be positive");
  if (!origin.is_none()) g.origin = vec3_from(origin, "origin");
  if (!direction.is_none()) g.direction = mat3_from(direction, "direction");
  const auto& d = g.direction.m;
  const double det = d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1]) -
                     d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0]) +
                     d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]);
  if (!(std::abs(det) > 1e-9)) throw UsageError("direction: not an invertible matrix");
  return g;
}

py::dict geometry_dict(const VolumeGeometry& g) {
  py::dict d;
  d["size"] = py::make_tuple(g.size[0], g.size[1], g.size[2]);
  d["spacing"] = py::make_tuple(g.spacing.x, g.spacing.y, g.spacing.z);
  d["origin"] = py::make_tuple(g.origin.x, g.origin.y, g.origin.z);
  py::array_t<double> m({3, 3});
  auto w = m.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) w(r, c) = g.direction.m[r][c];
  d["direction"] = m;
  return d;
}

SpectrumOptions spectrum_options(double tolerance, const py::object& kernel, int kernel_width,
                                 double oversampling, const py::object& precision, double period,
                                 int threads, const std::string& quadrature) {
  SpectrumOptions o;
  if (quadrature == "gauss")
    o.quadrature = Quadrature::gauss;
  else if (quadrature == "lattice")
    o.quadrature = Quadrature::lattice;
  else if (!quadrature.empty())
    throw UsageError("quadrature: 'gauss' or 'lattice', not '" + quadrature + "'");
  if (!(tolerance >= 0) || !std::isfinite(tolerance))
    throw UsageError("tolerance: must be a finite number >= 0");
  if (!kernel.is_none()) {
    if (tolerance > 0)
      throw UsageError("tolerance chooses the kernel; give tolerance or kernel, not both");
    o.kernel = parse_kernel_type(cast_arg<std::string>(kernel, "kernel", "a kernel name"));
  }
  o.tolerance = tolerance;
  if (kernel_width < 0) throw UsageError("kernel_width: must be positive");
  o.kernel_width = kernel_width;
  if (oversampling != 0 && !(oversampling >= 1))
    throw UsageError("oversampling: the padding factor must be at least 1");
  o.oversampling = oversampling;
  if (!precision.is_none()) {
    const auto p = cast_arg<std::string>(precision, "precision", "'float' or 'double'");
    if (p == "float" || p == "float32")
      o.precision = Precision::single;
    else if (p == "double" || p == "float64")
      o.precision = Precision::double_;
    else
      throw UsageError("precision: 'float' or 'double', not '" + p + "'");
  }
  if (period != 0 && !(period >= 2 && std::isfinite(period)))
    throw UsageError("period: at least 2 (largest sides), or 0 for the lattice's default 2");
  o.period = period;
  if (threads < 0 || threads > 1024) throw UsageError("threads: must be 0 (all cores) to 1024");
  o.threads = threads;
  choose_settings(o);  // reject bad combinations before any work
  return o;
}

}  // namespace fvr::python

PYBIND11_MODULE(_fvr, m) {
  namespace py = pybind11;
  m.doc() = "Fourier volume rendering: projections of numpy volumes by the Fourier slice theorem";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const fvr::UsageError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const fvr::Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
  fvr::python::add_views(m);
  fvr::python::add_view_sets(m);
  fvr::python::add_spectrum(m);
  fvr::python::add_tomography(m);
  fvr::python::add_io(m);
  fvr::python::add_ctf(m);
  fvr::python::add_pose(m);
}
