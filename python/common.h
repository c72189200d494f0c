// The pieces every part of the Python module shares: numpy arrays in (checked, never converted
// silently) and out (owning the C++ buffer), geometry and spectrum options from keyword
// arguments.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/error.h"
#include "fvr/image.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::python {

namespace py = pybind11;

enum class Dtype { float32, float64 };

// Checks that `array` is a C-contiguous float32 or float64 array of `ndim` dimensions with no
// zero side: fvr::UsageError (ValueError) naming `what` and the problem otherwise.
Dtype check_array(const py::array& array, int ndim, const std::string& what);
// fvr::UsageError naming `what` and the count when any value of the array (of n values of
// `dtype` at `data`, which needs no GIL) is NaN or infinite.
void check_finite(const py::array& array, const std::string& what);
void check_finite(const void* data, Dtype dtype, std::size_t n, const std::string& what);

// A numpy array of `shape` that owns `data` (moved onto the heap, freed with the array).
template <typename T>
py::array_t<T> owning_array(std::vector<T>&& data, std::vector<py::ssize_t> shape) {
  auto* held = new std::vector<T>(std::move(data));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), held->data(), owner);
}
// An image as an (H, W) float32 array, row 0 the top row, without copying its pixels.
py::array_t<float> image_array(Image&& image);

// Geometry: spacing, origin (x, y, z) and direction (3 x 3, column a the world direction of
// index axis a); each optional, defaults those of a file without orientation.
VolumeGeometry geometry_from(std::array<std::int64_t, 3> size, const py::object& spacing,
                             const py::object& origin, const py::object& direction);
Vec3 vec3_from(const py::object& value, const std::string& what);
Mat3 mat3_from(const py::object& value, const std::string& what);
// {"size": (nx, ny, nz), "spacing": (x, y, z), "origin": (x, y, z), "direction": 3x3 array}
py::dict geometry_dict(const VolumeGeometry& g);
// A grid from like= (a Spectrum or a geometry dict) or grid= (nx, ny, nz) with spacing= and
// origin= (and direction=).
VolumeGeometry grid_from(const py::object& like, const py::object& grid, const py::object& spacing,
                         const py::object& origin, const py::object& direction);

// `value` cast to T; fvr::UsageError "<what>: expected <expected>" when it is of another type
// (pybind11's cast_error would reach Python as a RuntimeError).
template <typename T>
T cast_arg(const py::handle& value, const std::string& what, const std::string& expected) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw UsageError(what + ": expected " + expected + ", got " +
                     py::str(py::type::of(value).attr("__name__")).cast<std::string>());
  }
}

// fvr::UsageError naming `what` when a view's vectors, pixel spacing or size are not finite
// and usable (an fvr.View orbited by NaN degrees); the view otherwise.
const View& check_view(const View& view, const std::string& what);

// The numerical keyword arguments every plan takes, as spectrum options, checked.
SpectrumOptions spectrum_options(double tolerance, const py::object& kernel, int kernel_width,
                                 double oversampling, const py::object& precision, double period,
                                 int threads, const std::string& quadrature);

// Views from a list of fvr.View, a view list in the views.json format (a dict) or a list of
// such entries (dicts, with `size` and `pixel_spacing` then given apart), resolved against
// `grid` where a centre is left out.
std::vector<View> views_from(const py::object& views, const VolumeGeometry* grid);
// The number of views and their common size; fvr::UsageError when they differ.
std::pair<int, int> common_size(const std::vector<View>& views);
// A request from the keyword arguments view_dir, up, size, pixel_spacing, center (None: the
// default) and the angles.
ViewRequest view_request(const py::object& view_dir, const py::object& up, const py::object& size,
                         const py::object& pixel_spacing, const py::object& center, double azimuth,
                         double elevation, double roll);

void add_views(py::module_& m);
void add_view_sets(py::module_& m);
void add_spectrum(py::module_& m);
void add_tomography(py::module_& m);
void add_io(py::module_& m);
void add_ctf(py::module_& m);
void add_pose(py::module_& m);

// The ctfs= keyword: None (no CTFs), or a list of fvr.Ctf, one per view (ctf.cpp).
std::vector<Ctf> ctfs_from(const py::object& ctfs, std::size_t views);

}  // namespace fvr::python
