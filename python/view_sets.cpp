// fvr.orbit_views and fvr.random_views: the core's view sets (fvr/view_sets.h), the views of
// `fvr render --orbit/--arc/--tilt-axis` and `--random-views`, against a volume's grid.
#include <cmath>
#include <cstdint>
#include <string>

#include "common.h"
#include "fvr/view_sets.h"

namespace fvr::python {

namespace {

// The grid of `like` (a Spectrum, or a geometry dict); fvr::UsageError for None.
VolumeGeometry like_grid(const py::object& like, const char* what) {
  if (like.is_none()) throw UsageError(std::string(what) + ": like= gives the volume's grid");
  return grid_from(like, py::none(), py::none(), py::none(), py::none());
}

}  // namespace

void add_view_sets(py::module_& m) {
  m.def(
      "orbit_views",
      [](const py::object& like, int count, double arc, const py::object& tilt_axis,
         const py::object& view_dir, const py::object& up, const py::object& size,
         const py::object& pixel_spacing, const py::object& center, double azimuth,
         double elevation, double roll) {
        if (count < 1 || count > 100000) throw UsageError("count: must be 1 to 100000");
        if (!std::isfinite(arc) || arc == 0 || std::abs(arc) > 3600)
          throw UsageError("arc: degrees, not 0, at most 3600 in size");
        const VolumeGeometry grid = like_grid(like, "orbit_views");
        ViewRequest r =
            view_request(view_dir, up, size, pixel_spacing, center, azimuth, elevation, roll);
        if (!tilt_axis.is_none()) r = tilt_request(r, vec3_from(tilt_axis, "tilt_axis"));
        py::gil_scoped_release release;
        return fitted_arc_views(r, grid, count, arc);
      },
      py::arg("like"), py::arg("count"), py::kw_only(), py::arg("arc") = 360.0,
      py::arg("tilt_axis") = py::none(), py::arg("view_dir") = py::none(),
      py::arg("up") = py::none(), py::arg("size") = py::none(),
      py::arg("pixel_spacing") = py::none(), py::arg("center") = py::none(),
      py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("roll") = 0.0,
      "`count` views turned about the up vector (or about tilt_axis: up = the axis, the views "
      "perpendicular to it) by arc * i / count degrees, the first the view of the keywords; "
      "one image size that holds the volume of `like` (a Spectrum or a geometry dict) in every "
      "view unless size= is given. The views of fvr render --orbit N --arc ARC --tilt-axis.");
  m.def(
      "random_views",
      [](const py::object& like, int count, std::uint64_t seed, const py::object& size,
         const py::object& pixel_spacing, const py::object& center) {
        if (count < 1 || count > 100000) throw UsageError("count: must be 1 to 100000");
        const VolumeGeometry grid = like_grid(like, "random_views");
        const ViewRequest r =
            view_request(py::none(), py::none(), size, pixel_spacing, center, 0, 0, 0);
        py::gil_scoped_release release;
        return random_views(count, seed, r, grid);
      },
      py::arg("like"), py::arg("count"), py::kw_only(), py::arg("seed") = 1,
      py::arg("size") = py::none(), py::arg("pixel_spacing") = py::none(),
      py::arg("center") = py::none(),
      "`count` views with directions uniform on the sphere and up vectors uniform about each "
      "(a fixed sequence of `seed`), all of one size that holds the volume of `like` unless "
      "size= is given: the views of fvr render --random-views N --seed SEED.");
}

}  // namespace fvr::python
