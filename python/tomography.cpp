// Tomography from Python: fvr.Projector (A and its exact adjoint), fvr.backproject and
// fvr.reconstruct, numpy stacks (V, H, W) and volumes [z, y, x] in and out.
#include <cmath>
#include <cstring>
#include <memory>

#include "common.h"
#include "fvr/backprojection.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/projector.h"
#include "fvr/reconstruction.h"

namespace fvr::python {

namespace {

constexpr int kMaxIterations = 10000;

py::array_t<float> volume_array(Volume&& v) {
  const auto n = v.size;
  return owning_array(std::move(v.data), {n[2], n[1], n[0]});
}

// Checks a (V, H, W) stack against the views: same count and size.
Dtype check_stack(const py::array& images, const std::vector<View>& views) {
  const Dtype dtype = check_array(images, 3, "images");
  const auto [w, h] = common_size(views);
  if (images.shape(0) != static_cast<py::ssize_t>(views.size()) || images.shape(1) != h ||
      images.shape(2) != w)
    throw UsageError("images: shape (" + std::to_string(images.shape(0)) + ", " +
                     std::to_string(images.shape(1)) + ", " + std::to_string(images.shape(2)) +
                     ") but the views give (" + std::to_string(views.size()) + ", " +
                     std::to_string(h) + ", " + std::to_string(w) + ")");
  check_finite(images, "images");
  return dtype;
}

// The stack's images as fvr::Image (float32, the views' pixel spacing).
std::vector<Image> images_from(const void* data, Dtype dtype, const std::vector<View>& views) {
  std::vector<Image> images;
  std::size_t offset = 0;
  for (const View& v : views) {
    Image img(v.width, v.height, v.pixel_spacing);
    const std::size_t n = img.pixels.size();
    if (dtype == Dtype::float32) {
      std::memcpy(img.pixels.data(), static_cast<const float*>(data) + offset, n * sizeof(float));
    } else {
      const double* p = static_cast<const double*>(data) + offset;
      for (std::size_t i = 0; i < n; ++i) img.pixels[i] = static_cast<float>(p[i]);
    }
    offset += n;
    images.push_back(std::move(img));
  }
  return images;
}

#define FVR_SPECTRUM_ARGS                                                                    \
  py::arg("tolerance") = 0.0, py::arg("kernel") = py::none(), py::arg("kernel_width") = 0,   \
  py::arg("oversampling") = 0.0, py::arg("precision") = py::none(), py::arg("period") = 0.0, \
  py::arg("threads") = 0, py::arg("quadrature") = ""
#define FVR_GRID_ARGS                                                                          \
  py::arg("like") = py::none(), py::arg("grid") = py::none(), py::arg("spacing") = py::none(), \
  py::arg("origin") = py::none(), py::arg("direction") = py::none()

// The projector as Python holds it: the operator and the shapes of its two sides.
struct PyProjector {
  std::unique_ptr<Projector> A;
  int width = 0, height = 0;
};

template <typename T>
py::array_t<T> apply(const PyProjector& p, const py::array& in, bool adjoint) {
  const auto& g = p.A->geometry();
  const std::size_t out_n = adjoint ? p.A->volume_size() : p.A->stack_size();
  require_memory(static_cast<double>(sizeof(T)) * static_cast<double>(out_n), 0,
                 adjoint ? "Projector.adjoint: the volume" : "Projector.forward: the stack");
  std::vector<T> out(out_n);
  const T* src = static_cast<const T*>(in.data());
  {
    py::gil_scoped_release release;
    if (adjoint)
      p.A->adjoint({src, p.A->stack_size()}, out);
    else
      p.A->forward({src, p.A->volume_size()}, out);
  }
  if (adjoint) return owning_array(std::move(out), {g.size[2], g.size[1], g.size[0]});
  return owning_array(std::move(out),
                      {static_cast<py::ssize_t>(p.A->views().size()), p.height, p.width});
}

py::array apply_checked(const PyProjector& p, const py::array& in, bool adjoint) {
  const auto& g = p.A->geometry();
  const std::string what = adjoint ? "stack" : "volume";
  const Dtype dtype = check_array(in, 3, what);
  const std::vector<py::ssize_t> want =
      adjoint ? std::vector<py::ssize_t>{static_cast<py::ssize_t>(p.A->views().size()), p.height,
                                         p.width}
              : std::vector<py::ssize_t>{g.size[2], g.size[1], g.size[0]};
  for (int i = 0; i < 3; ++i)
    if (in.shape(i) != want[i])
      throw UsageError(what + ": shape (" + std::to_string(in.shape(0)) + ", " +
                       std::to_string(in.shape(1)) + ", " + std::to_string(in.shape(2)) +
                       "), expected (" + std::to_string(want[0]) + ", " + std::to_string(want[1]) +
                       ", " + std::to_string(want[2]) + ")");
  check_finite(in, what);
  if (dtype == Dtype::float32) return apply<float>(p, in, adjoint);
  return apply<double>(p, in, adjoint);
}

constexpr const char* kProjectorDoc =
    R"(The linear projection A of a list of views, and its exact adjoint.

Projector(views, like=None | grid=(nx, ny, nz), spacing=, origin=, direction=, tolerance=0,
          kernel=None, kernel_width=0, oversampling=0, precision=None, period=0, threads=0,
          quadrature='')

forward(x): x a [z, y, x] volume, float32 or float64 -> the (V, H, W) stack A x of that dtype.
adjoint(y): y a (V, H, W) stack -> the [z, y, x] volume A^T y, so that <A x, y> = <x, A^T y>
under the plain Euclidean inner products. ctfs=[fvr.Ctf, ...]: each view through its CTF.
derivative=1 or 2: A gives the images' derivatives along x (columns) or y (rows, downwards)
per world unit instead (the Gauss rule), and adjoint its transpose. A is linear and its adjoint exact on the same nodes
and settings as Spectrum.project (under --quadrature lattice, the lattice at its fixed period).)";

// Projector(views, like=..., ...): the operator, once its spectrum, volume and stack fit.
PyProjector make_projector(const py::object& views, const py::object& like, const py::object& grid,
                           const py::object& spacing, const py::object& origin,
                           const py::object& direction, double tolerance, const py::object& kernel,
                           int kernel_width, double oversampling, const py::object& precision,
                           double period, int threads, const std::string& quadrature,
                           const py::object& ctfs, int derivative) {
  const VolumeGeometry g = grid_from(like, grid, spacing, origin, direction);
  std::vector<View> list = views_from(views, &g);
  std::vector<Ctf> c = ctfs_from(ctfs, list.size());
  const auto [w, h] = common_size(list);
  const SpectrumOptions o = spectrum_options(tolerance, kernel, kernel_width, oversampling,
                                             precision, period, threads, quadrature);
  PyProjector p;
  p.width = w;
  p.height = h;
  py::gil_scoped_release release;
  p.A = std::make_unique<Projector>(g, std::move(list), o, std::move(c), derivative);
  // What any forward or adjoint needs: the spectrum, and a float32 volume and stack.
  require_memory(Spectrum::estimate_bytes(g.size, p.A->settings()) +
                     4.0 * static_cast<double>(p.A->volume_size()) +
                     4.0 * static_cast<double>(p.A->stack_size()),
                 0, "Projector: its spectrum, volume and stack");
  return p;
}

py::array forward_volume(const PyProjector& p, const py::array& x) {
  return apply_checked(p, x, false);
}
py::array adjoint_stack(const PyProjector& p, const py::array& y) {
  return apply_checked(p, y, true);
}

py::tuple volume_shape(const PyProjector& p) {
  const auto& n = p.A->geometry().size;
  return py::make_tuple(n[2], n[1], n[0]);
}

py::tuple stack_shape(const PyProjector& p) {
  return py::make_tuple(p.A->views().size(), p.height, p.width);
}

std::vector<View> projector_views(const PyProjector& p) {
  return p.A->views();
}
py::dict projector_geometry(const PyProjector& p) {
  return geometry_dict(p.A->geometry());
}

constexpr const char* kBackprojectDoc =
    R"(The exact adjoint of the projection applied to a stack: A^T images.

images: (V, H, W) float32 or float64, row 0 the top row; views: a list of fvr.View (or view
dicts, or a views.json dict) of size (W, H). The grid: like= (a Spectrum or a geometry dict)
or grid=(nx, ny, nz) with spacing=(x, y, z), origin=, direction=. Returns the [z, y, x] float32
volume, as fvr backproject writes it. ctfs=[fvr.Ctf, ...]: the adjoint through each view's
CTF.)";

// backproject(images, views, ...): the stack's views added to one plan, float64 read in place.
py::array_t<float> backproject_stack(const py::array& images, const py::object& views,
                                     const py::object& like, const py::object& grid,
                                     const py::object& spacing, const py::object& origin,
                                     const py::object& direction, double tolerance,
                                     const py::object& kernel, int kernel_width,
                                     double oversampling, const py::object& precision,
                                     double period, int threads, const std::string& quadrature,
                                     const py::object& ctfs) {
  const VolumeGeometry g = grid_from(like, grid, spacing, origin, direction);
  const std::vector<View> list = views_from(views, &g);
  const Dtype dtype = check_stack(images, list);
  const std::vector<Ctf> c = ctfs_from(ctfs, list.size());
  const SpectrumOptions o = spectrum_options(tolerance, kernel, kernel_width, oversampling,
                                             precision, period, threads, quadrature);
  const void* data = images.data();
  Volume volume;
  {
    py::gil_scoped_release release;
    Backprojection plan(g, o);
    std::size_t offset = 0;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const View& v = list[i];
      const Ctf ctf = c.empty() ? Ctf{} : c[i];
      const std::size_t n = static_cast<std::size_t>(v.width) * v.height;
      if (dtype == Dtype::float64) {
        plan.add(v, {static_cast<const double*>(data) + offset, n}, ctf);
      } else {
        Image img(v.width, v.height, v.pixel_spacing);
        std::memcpy(img.pixels.data(), static_cast<const float*>(data) + offset, n * sizeof(float));
        plan.add(v, img, ctf);
      }
      offset += n;
    }
    volume = plan.finish();
  }
  return volume_array(std::move(volume));
}

// The method and solver keywords of reconstruct, checked; the spectrum options left default.
ReconstructionOptions reconstruction_options(const std::string& method,
                                             const py::object& iterations,
                                             const py::object& tikhonov, bool nonneg,
                                             bool precondition, const std::string& gridding) {
  ReconstructionOptions o;
  if (method == "fourier") {
    o.method = ReconstructionMethod::fourier;
    if (!iterations.is_none() || !tikhonov.is_none() || nonneg || !precondition)
      throw UsageError(
          "method 'fourier' is one pass; iterations, tikhonov, nonneg and precondition are "
          "for 'cg'");
  } else if (method != "cg") {
    throw UsageError("method: 'fourier' or 'cg', not '" + method + "'");
  }
  const std::string iteration_range = "1 to " + std::to_string(kMaxIterations);
  if (!iterations.is_none()) {
    const auto n =
        cast_arg<long long>(iterations, "iterations", "a whole number " + iteration_range);
    if (n < 1 || n > kMaxIterations) throw UsageError("iterations: must be " + iteration_range);
    o.iterations = static_cast<int>(n);
  }
  if (o.iterations < 1 || o.iterations > kMaxIterations)
    throw UsageError("iterations: must be " + iteration_range);
  if (!tikhonov.is_none()) o.tikhonov = cast_arg<double>(tikhonov, "tikhonov", "a number");
  if (!(o.tikhonov >= 0) || !std::isfinite(o.tikhonov))
    throw UsageError("tikhonov: must be a finite number >= 0");
  o.nonnegative = nonneg;
  o.precondition = precondition;
  o.gridding = parse_fourier_gridding(gridding);
  return o;
}

// reconstruct's report=True dict.
py::dict report_dict(const std::string& method, const ReconstructionReport& r) {
  py::dict d;
  d["method"] = method;
  d["iterations"] = r.iterations;
  d["residuals"] = r.residuals;
  d["preconditioned"] = r.preconditioned;
  d["kernel"] = to_string(r.settings.kernel);
  d["width"] = r.settings.width;
  d["oversampling"] = r.settings.oversampling;
  d["precision"] = to_string(r.settings.precision);
  d["tilt_axis"] = r.tilt_axis < 0 ? py::object(py::none()) : py::int_(r.tilt_axis);
  if (!r.fsc.empty()) {
    d["fsc"] = r.fsc;
    d["fsc_step"] = r.fsc_step;
  }
  return d;
}

constexpr const char* kReconstructDoc =
    R"(A volume from its projections: method 'fourier' (direct Fourier inversion, one pass) or
'cg' (least squares by CGLS started from it, iterations=30, tikhonov=0, nonneg=False: FISTA
steps keeping x >= 0; precondition=True: conjugate gradients preconditioned by the inverse of
the views' plane density, the same solution in fewer iterations; False: plain CGLS).
gridding='auto' reconstructs a tilt series about a grid axis whose rows lie on the voxel
planes plane by plane in 2-D, anything else in 3-D; '3d' always in 3-D. images, views and the
grid as for backproject. Returns the [z, y, x] float32 volume, or (volume, report) with
report=True: a dict of the method, iterations, residuals |A x - y| / |y| after each
iteration, preconditioned, the settings, and tilt_axis (0, 1, 2 for x, y, z: plane by plane;
None: 3-D). ctfs=[fvr.Ctf, ...], one per view: cg projects through them; fourier Wiener-filters
through them, its term from the half-sets' Fourier shell correlation (report: fsc per shell of
fsc_step cycles per world unit), or from wiener_snr=, the images' SNR at every frequency.)";

// reconstruct(images, views, ...): the volume, or (volume, report) with report=True.
py::object reconstruct_stack(const py::array& images, const py::object& views,
                             const py::object& like, const py::object& grid,
                             const py::object& spacing, const py::object& origin,
                             const py::object& direction, const std::string& method,
                             const py::object& iterations, const py::object& tikhonov, bool nonneg,
                             bool precondition, const std::string& gridding, bool report,
                             double tolerance, const py::object& kernel, int kernel_width,
                             double oversampling, const py::object& precision, double period,
                             int threads, const std::string& quadrature, const py::object& ctfs,
                             const py::object& wiener_snr) {
  const VolumeGeometry g = grid_from(like, grid, spacing, origin, direction);
  const std::vector<View> list = views_from(views, &g);
  const Dtype dtype = check_stack(images, list);
  ReconstructionOptions o =
      reconstruction_options(method, iterations, tikhonov, nonneg, precondition, gridding);
  o.ctfs = ctfs_from(ctfs, list.size());
  if (!wiener_snr.is_none()) {
    if (o.method != ReconstructionMethod::fourier || o.ctfs.empty())
      throw UsageError("wiener_snr: for method 'fourier' with ctfs");
    o.wiener_snr = cast_arg<double>(wiener_snr, "wiener_snr", "a positive number");
    if (!(o.wiener_snr > 0)) throw UsageError("wiener_snr: must be a positive number");
  }
  o.spectrum = spectrum_options(tolerance, kernel, kernel_width, oversampling, precision, period,
                                threads, quadrature);
  const void* data = images.data();
  Volume volume;
  ReconstructionReport r;
  {
    py::gil_scoped_release release;
    const std::vector<Image> imgs = images_from(data, dtype, list);
    volume = fvr::reconstruct(g, list, imgs, o, &r);
  }
  py::array_t<float> out = volume_array(std::move(volume));
  if (!report) return out;
  return py::make_tuple(out, report_dict(method, r));
}

}  // namespace

void add_tomography(py::module_& m) {
  py::class_<PyProjector>(m, "Projector", kProjectorDoc)
      .def(py::init(&make_projector), py::arg("views"), py::kw_only(), FVR_GRID_ARGS,
           FVR_SPECTRUM_ARGS, py::arg("ctfs") = py::none(), py::arg("derivative") = 0)
      .def("forward", &forward_volume, py::arg("volume"),
           "A x: the (V, H, W) stack of a [z, y, x] volume.")
      .def("adjoint", &adjoint_stack, py::arg("stack"),
           "A^T y: the [z, y, x] volume of a (V, H, W) stack.")
      .def_property_readonly("volume_shape", &volume_shape)
      .def_property_readonly("stack_shape", &stack_shape)
      .def_property_readonly("views", &projector_views)
      .def_property_readonly("geometry", &projector_geometry);

  m.def("backproject", &backproject_stack, py::arg("images"), py::arg("views"), py::kw_only(),
        FVR_GRID_ARGS, FVR_SPECTRUM_ARGS, py::arg("ctfs") = py::none(), kBackprojectDoc);

  m.def("reconstruct", &reconstruct_stack, py::arg("images"), py::arg("views"), py::kw_only(),
        FVR_GRID_ARGS, py::arg("method") = "cg", py::arg("iterations") = py::none(),
        py::arg("tikhonov") = py::none(), py::arg("nonneg") = false, py::arg("precondition") = true,
        py::arg("gridding") = "auto", py::arg("report") = false, FVR_SPECTRUM_ARGS,
        py::arg("ctfs") = py::none(), py::arg("wiener_snr") = py::none(), kReconstructDoc);
}

}  // namespace fvr::python
