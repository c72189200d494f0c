// fvr.Spectrum: the plan. A numpy volume [z, y, x] padded, premultiplied and transformed once;
// project() and project_many() render views of it with the GIL released.
#include <algorithm>
#include <chrono>
#include <cstring>

#include "common.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/phantom.h"

namespace fvr::python {

namespace {

// The voxels of a [z, y, x] array (checked by check_array), read in place: float32 or float64,
// never copied. Needs no GIL.
VolumeView volume_view(const void* data, Dtype dtype, const VolumeGeometry& geometry) {
  check_finite(data, dtype, static_cast<std::size_t>(geometry.voxel_count()), "volume");
  if (dtype == Dtype::float32) return VolumeView(geometry, static_cast<const float*>(data));
  return VolumeView(geometry, static_cast<const double*>(data));
}

std::array<std::int64_t, 3> xyz_size(const py::array& array) {
  check_array(array, 3, "volume");
  return {array.shape(2), array.shape(1), array.shape(0)};
}

py::dict settings_dict(const Settings& s) {
  py::dict d;
  d["kernel"] = to_string(s.kernel);
  d["width"] = s.width;
  d["oversampling"] = s.oversampling;
  d["precision"] = to_string(s.precision);
  d["transform"] = to_string(s.transform);
  d["quadrature"] = to_string(s.quadrature);
  d["period"] = s.period;
  return d;
}

// Whether a positional argument of project/view is a view direction: a sequence or array of
// numbers (of any length, so that a wrong length is reported as the direction's).
bool is_direction(const py::object& value) {
  if (value.is_none() || py::isinstance<View>(value) || py::isinstance<py::dict>(value) ||
      py::isinstance<py::str>(value) ||
      !(py::isinstance<py::sequence>(value) || py::isinstance<py::array>(value)))
    return false;
  try {
    value.cast<std::vector<double>>();
    return true;
  } catch (const py::cast_error&) {
    return false;
  }
}

// project(view) and project(view_dir, up, ...): `view` is an fvr.View, a view dict, a
// views.json dict of one view, or (a sequence of numbers) the view direction.
View view_of(const Spectrum& s, const py::object& view, const py::object& view_dir,
             const py::object& up, const py::object& size, const py::object& pixel_spacing,
             const py::object& center, double azimuth, double elevation, double roll) {
  py::object direction = view_dir;
  if (is_direction(view)) {
    if (!view_dir.is_none())
      throw UsageError("project: the view direction given twice (positional and view_dir=)");
    direction = view;
  } else if (!view.is_none()) {
    if (!view_dir.is_none() || !up.is_none() || !size.is_none() || !pixel_spacing.is_none() ||
        !center.is_none() || azimuth != 0 || elevation != 0 || roll != 0)
      throw UsageError("project: give a view or its keyword arguments, not both");
    if (py::isinstance<View>(view)) return check_view(view.cast<View>(), "view");
    std::vector<View> list = views_from(view, &s.geometry());
    if (list.size() != 1)
      throw UsageError("project renders one view (got " + std::to_string(list.size()) +
                       "); use project_many");
    return list[0];
  }
  return resolve_view(
      view_request(direction, up, size, pixel_spacing, center, azimuth, elevation, roll),
      s.geometry());
}

// depth_cue and shade keywords: shade None, (lx, ly, lz) or (lx, ly, lz, ambient).
ProjectOptions lit_options(double depth_cue, const py::object& shade) {
  ProjectOptions po;
  po.lighting.depth_cue = depth_cue;
  if (!shade.is_none()) {
    const auto v = shade.cast<std::vector<double>>();
    if (v.size() != 3 && v.size() != 4)
      throw UsageError(
          "shade: (lx, ly, lz) or (lx, ly, lz, ambient), the direction towards the "
          "light");
    po.lighting.light = {v[0], v[1], v[2]};
    if (!po.lighting.shaded()) throw UsageError("shade: the light direction is zero");
    po.lighting.ambient = v.size() == 4 ? v[3] : 0.1;
  }
  return po;
}

constexpr const char* kSpectrumDoc =
    R"(The plan: a volume padded, premultiplied and transformed once.

Spectrum(volume, spacing=(1, 1, 1), origin=(0, 0, 0), direction=identity, tolerance=1e-4,
         kernel=None, kernel_width=0, oversampling=0, precision=None, period=0, threads=0, quadrature='')

volume: 3-D float32 or float64 array in [z, y, x] order (numpy's C order, as SimpleITK's
GetArrayFromImage gives it), C-contiguous, finite; read in place, never copied. spacing and origin are
(x, y, z) as ITK reports them; direction is 3 x 3 (or 9 numbers, row-major), column a the world
direction of index axis a. tolerance picks kernel, width, padding and precision (give kernel=
instead to choose them yourself). threads: 0 for all cores. quadrature: 'gauss' (the default:
Gauss-Legendre nodes over the slice, exact to the tolerance at any view, one linear map) or
'lattice' (the paper's fixed period: exact on band-limited volumes only; docs/math.md).)";

// Spectrum(volume, ...): the plan, built with the GIL released.
Spectrum make_spectrum(const py::array& volume, const py::object& spacing, const py::object& origin,
                       const py::object& direction, double tolerance, const py::object& kernel,
                       int kernel_width, double oversampling, const py::object& precision,
                       double period, int threads, const std::string& quadrature) {
  const VolumeGeometry g = geometry_from(xyz_size(volume), spacing, origin, direction);
  const SpectrumOptions o = spectrum_options(tolerance, kernel, kernel_width, oversampling,
                                             precision, period, threads, quadrature);
  const Dtype dtype = check_array(volume, 3, "volume");
  const void* data = volume.data();
  py::gil_scoped_release release;
  return Spectrum(volume_view(data, dtype, g), o);
}

// Spectrum.view(view_dir, up, ...): a view from keyword arguments only.
View keyword_view(const Spectrum& s, const py::object& view_dir, const py::object& up,
                  const py::object& size, const py::object& pixel_spacing, const py::object& center,
                  double azimuth, double elevation, double roll) {
  return view_of(s, py::none(), view_dir, up, size, pixel_spacing, center, azimuth, elevation,
                 roll);
}

// Spectrum.project(view, ...): one image, rendered with the GIL released.
py::array_t<float> project_view(const Spectrum& s, const py::object& view, const py::object& up,
                                const py::object& view_dir, const py::object& size,
                                const py::object& pixel_spacing, const py::object& center,
                                double azimuth, double elevation, double roll, double depth_cue,
                                const py::object& shade) {
  const View v =
      view_of(s, view, view_dir, up, size, pixel_spacing, center, azimuth, elevation, roll);
  const ProjectOptions po = lit_options(depth_cue, shade);
  Image image;
  {
    py::gil_scoped_release release;
    image = s.project(v, po);
  }
  return image_array(std::move(image));
}

// Spectrum.project_many(views, ...): the (V, H, W) stack, rendered with the GIL released.
py::array_t<float> project_stack(const Spectrum& s, const py::object& views, double depth_cue,
                                 const py::object& shade) {
  const ProjectOptions po = lit_options(depth_cue, shade);
  const std::vector<View> list = views_from(views, &s.geometry());
  const auto [w, h] = common_size(list);
  const std::size_t per_view = static_cast<std::size_t>(w) * h;
  require_memory(4.0 * static_cast<double>(per_view) * (list.size() + 1.0), 0,
                 "project_many: the (" + std::to_string(list.size()) + ", " + std::to_string(h) +
                     ", " + std::to_string(w) + ") stack");
  std::vector<float> stack(per_view * list.size());
  {
    py::gil_scoped_release release;
    s.project(
        list,
        [&](std::size_t i, Image&& image) {
          std::memcpy(stack.data() + i * per_view, image.pixels.data(), per_view * sizeof(float));
        },
        po);
  }
  return owning_array(std::move(stack), {static_cast<py::ssize_t>(list.size()), h, w});
}

// Spectrum._time_project(view, repeats): seconds of each call, timed with the GIL released.
std::vector<double> time_project(const Spectrum& s, const View& view, int repeats) {
  if (repeats < 1) throw UsageError("repeats: at least 1");
  check_view(view, "view");
  std::vector<double> seconds;
  py::gil_scoped_release release;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const Image image = s.project(view);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return seconds;
}

py::dict spectrum_geometry(const Spectrum& s) {
  return geometry_dict(s.geometry());
}

py::tuple spectrum_shape(const Spectrum& s) {
  const auto& n = s.geometry().size;
  return py::make_tuple(n[2], n[1], n[0]);
}

py::dict spectrum_settings(const Spectrum& s) {
  return settings_dict(s.settings());
}

std::string kernel_name(const Spectrum& s) {
  return s.kernel().name();
}

py::tuple padded_shape(const Spectrum& s) {
  const auto n = s.padded_size();
  return py::make_tuple(n[0], n[1], n[2]);
}

// phantom(name, n): (the [z, y, x] float32 volume, its geometry dict).
py::tuple phantom_volume(const std::string& name, int n) {
  if (n >= 8) require_memory(4.0 * n * n * n, 0, "phantom: a " + std::to_string(n) + "^3 volume");
  Volume v;
  {
    py::gil_scoped_release release;
    v = make_phantom(name, n);
  }
  const auto s = v.size;
  py::dict geometry = geometry_dict(v.geometry());
  return py::make_tuple(owning_array(std::move(v.data), {s[2], s[1], s[0]}), geometry);
}

}  // namespace

VolumeGeometry grid_from(const py::object& like, const py::object& grid, const py::object& spacing,
                         const py::object& origin, const py::object& direction) {
  if (!like.is_none()) {
    if (!grid.is_none() || !spacing.is_none() || !origin.is_none() || !direction.is_none())
      throw UsageError("like= gives the grid; leave out grid=, spacing=, origin=, direction=");
    if (py::isinstance<Spectrum>(like)) return like.cast<const Spectrum&>().geometry();
    if (!py::isinstance<py::dict>(like))
      throw UsageError(
          "like: expected an fvr.Spectrum or a geometry dict (size, spacing, origin, "
          "direction)");
    const auto d = like.cast<py::dict>();
    if (!d.contains("size")) throw UsageError("like: the geometry dict has no 'size' (nx, ny, nz)");
    auto get = [&](const char* k) {
      return d.contains(k) ? py::object(d[k]) : py::object(py::none());
    };
    return grid_from(py::none(), d["size"], get("spacing"), get("origin"), get("direction"));
  }
  if (grid.is_none()) throw UsageError("give the grid: like= or grid=(nx, ny, nz) with spacing=");
  std::vector<long long> n;
  try {
    n = grid.cast<std::vector<long long>>();
  } catch (const py::cast_error&) {
    throw UsageError("grid: expected three whole numbers (nx, ny, nz)");
  }
  if (n.size() != 3) throw UsageError("grid: expected three whole numbers (nx, ny, nz)");
  for (long long x : n)
    if (x < 1 || x > 100000) throw UsageError("grid: sides must be 1 to 100000");
  return geometry_from({n[0], n[1], n[2]}, spacing, origin, direction);
}

void add_spectrum(py::module_& m) {
  py::class_<Spectrum>(m, "Spectrum", kSpectrumDoc)
      .def(py::init(&make_spectrum), py::arg("volume"), py::kw_only(),
           py::arg("spacing") = py::none(), py::arg("origin") = py::none(),
           py::arg("direction") = py::none(), py::arg("tolerance") = 1e-4,
           py::arg("kernel") = py::none(), py::arg("kernel_width") = 0,
           py::arg("oversampling") = 0.0, py::arg("precision") = py::none(),
           py::arg("period") = 0.0, py::arg("threads") = 0, py::arg("quadrature") = "")
      .def("view", &keyword_view, py::arg("view_dir") = py::none(), py::arg("up") = py::none(),
           py::kw_only(), py::arg("size") = py::none(), py::arg("pixel_spacing") = py::none(),
           py::arg("center") = py::none(), py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0,
           py::arg("roll") = 0.0,
           "The view of these keyword arguments resolved against the volume (docs/conventions.md: "
           "view direction (0, 1, 0), up (0, 0, 1), centred on the volume, a size that holds it, "
           "the smallest voxel spacing as pixel spacing).")
      .def("project", &project_view, py::arg("view") = py::none(), py::arg("up") = py::none(),
           py::kw_only(), py::arg("view_dir") = py::none(), py::arg("size") = py::none(),
           py::arg("pixel_spacing") = py::none(), py::arg("center") = py::none(),
           py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("roll") = 0.0,
           py::arg("depth_cue") = 0.0, py::arg("shade") = py::none(),
           "Renders one view as an (H, W) float32 array of line integrals, row 0 the top row: "
           "project(view) with an fvr.View or a view dict, or project(view_dir, up, size=..., "
           "...) with the arguments of view(). depth_cue=K weights each point by 1 - K t / D, "
           "shade=(lx, ly, lz[, ambient]) shades it (fvr render --depth-cue, --shade). "
           "Thread-safe; the GIL is released while it renders.")
      .def("project_many", &project_stack, py::arg("views"), py::kw_only(),
           py::arg("depth_cue") = 0.0, py::arg("shade") = py::none(),
           "Renders views (a list of fvr.View or view dicts, or a views.json dict) of one size "
           "as a (V, H, W) float32 array, each view with all threads in turn.")
      .def("_time_project", &time_project, py::arg("view"), py::arg("repeats"),
           "Seconds of each of `repeats` C++ calls of project(view), timed in C++ (benchmarks).")
      .def_property_readonly("geometry", &spectrum_geometry)
      .def_property_readonly("shape", &spectrum_shape)
      .def_property_readonly("settings", &spectrum_settings)
      .def_property_readonly("kernel", &kernel_name)
      .def_property_readonly("padded_size", &padded_shape)
      .def_property_readonly("bytes", &Spectrum::bytes)
      .def_property_readonly("threads", &Spectrum::threads);

  m.def("phantom", &phantom_volume, py::arg("name"), py::arg("n"),
        "A built-in phantom ('shepp-logan', 'modified-shepp-logan', 'blobs') on an n^3 grid of "
        "unit spacing centred on the origin (the volume of fvr render --phantom): (array [z, y, x] "
        "float32, geometry dict).");
}

}  // namespace fvr::python
