// Pose derivatives from Python: fvr.PoseProjection, the images of views of a spectrum and the
// gradient of a loss with respect to each view's rotation and in-plane shift (fvr/pose.h); the
// pose path of fvr.torch stands on it.
#include <memory>
#include <span>
#include <string>

#include "common.h"
#include "fvr/error.h"
#include "fvr/pose.h"

namespace fvr::python {

namespace {

struct PyPose {
  std::unique_ptr<PoseProjection> pose;
  int width = 0, height = 0;
  bool single = false;
};

PyPose make_pose(const Spectrum& spectrum, const py::object& views, const py::object& pivots,
                 const py::object& ctfs) {
  std::vector<View> list = views_from(views, &spectrum.geometry());
  for (const View& v : list) check_view(v, "views");
  const auto [w, h] = common_size(list);
  std::vector<Vec3> centres;
  if (pivots.is_none()) {
    for (const View& v : list) centres.push_back(v.center);
  } else {
    for (const py::handle& p : pivots)
      centres.push_back(vec3_from(py::reinterpret_borrow<py::object>(p), "pivots"));
    if (centres.size() != list.size())
      throw UsageError("pivots: " + std::to_string(centres.size()) + " for " +
                       std::to_string(list.size()) + " views");
  }
  std::vector<Ctf> c = ctfs_from(ctfs, list.size());
  PyPose p;
  p.width = w;
  p.height = h;
  p.single = spectrum.settings().precision == Precision::single;
  py::gil_scoped_release release;
  p.pose = std::make_unique<PoseProjection>(spectrum, std::move(list), std::move(centres),
                                            ProjectOptions{}, std::move(c));
  return p;
}

py::array_t<double> pose_stack(const PyPose& p) {
  std::vector<double> stack = p.pose->stack();
  return owning_array(std::move(stack),
                      {static_cast<py::ssize_t>(p.pose->size()), p.height, p.width});
}

py::array_t<double> pose_gradient(const PyPose& p, const py::array& grad) {
  const Dtype dtype = check_array(grad, 3, "grad");
  const auto n = static_cast<py::ssize_t>(p.pose->size());
  if (grad.shape(0) != n || grad.shape(1) != p.height || grad.shape(2) != p.width)
    throw UsageError("grad: shape (" + std::to_string(n) + ", " + std::to_string(p.height) + ", " +
                     std::to_string(p.width) + ")");
  check_finite(grad, "grad");
  // (float64 read in place; float32 widened)
  std::vector<double> widened;
  std::span<const double> g;
  if (dtype == Dtype::float64) {
    g = {static_cast<const double*>(grad.data()), static_cast<std::size_t>(grad.size())};
  } else {
    const float* d = static_cast<const float*>(grad.data());
    widened.assign(d, d + grad.size());
    g = widened;
  }
  std::vector<double> out;
  {
    py::gil_scoped_release release;
    for (const PoseGradient& v : p.pose->gradient(g))
      out.insert(out.end(), {v.rotation.x, v.rotation.y, v.rotation.z, v.shift[0], v.shift[1]});
  }
  return owning_array(std::move(out), {n, 5});
}

}  // namespace

void add_pose(py::module_& m) {
  py::class_<PyPose>(m, "PoseProjection",
                     "Views of a Fourier spectrum projected with the Gauss rule, keeping the "
                     "spectrum's gradient at every node: stack is the (V, H, W) images, "
                     "gradient(grad) the (V, 5) derivatives of the loss whose gradient with "
                     "respect to the stack is grad, columns omega_x, omega_y, omega_z (a rotation "
                     "exp([omega]x) of the view's axes about its pivot, radians about world axes) "
                     "and s_x, s_y (the image content moved along its x axis and down its rows, "
                     "world units). pivots: one world point per view (default each view's "
                     "center). ctfs: none or one fvr.Ctf per view.")
      .def(py::init(&make_pose), py::arg("spectrum"), py::arg("views"), py::kw_only(),
           py::arg("pivots") = py::none(), py::arg("ctfs") = py::none(), py::keep_alive<1, 2>())
      .def_property_readonly("stack", &pose_stack)
      .def("gradient", &pose_gradient, py::arg("grad"))
      .def_property_readonly("bytes", [](const PyPose& p) { return p.pose->bytes(); })
      .def_property_readonly("single", [](const PyPose& p) { return p.single; });
}

}  // namespace fvr::python
