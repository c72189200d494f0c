// The contrast transfer function from Python: fvr.Ctf (RELION's definitions, fvr/ctf.h) and
// fvr.phase_flip; the ctfs= keyword of Projector, backproject and reconstruct reads a list of
// them.
#include <algorithm>
#include <cmath>
#include <string>

#include "common.h"
#include "fvr/ctf.h"
#include "fvr/error.h"

namespace fvr::python {

std::vector<Ctf> ctfs_from(const py::object& ctfs, std::size_t views) {
  if (ctfs.is_none()) return {};
  std::vector<Ctf> out;
  for (const py::handle& c : ctfs) {
    if (!py::isinstance<Ctf>(c)) throw UsageError("ctfs: a list of fvr.Ctf, one per view");
    out.push_back(c.cast<Ctf>());
  }
  if (out.size() != views)
    throw UsageError("ctfs: " + std::to_string(out.size()) + " CTFs for " + std::to_string(views) +
                     " views");
  return out;
}

namespace {

constexpr const char* kCtfDoc =
    R"(A transmission electron microscope's contrast transfer function, RELION's definitions
(docs/cryo-em.md): defocus_u, defocus_v (Å, underfocus positive; defocus_v defaults to
defocus_u), defocus_angle (degrees from the image's x axis towards its y axis, rows down),
voltage (kV), cs (mm), amplitude_contrast, phase_shift (degrees), bfactor (Å²), phase_flipped
(the images were phase-flipped as RELION flips them). value(kx, ky) at frequencies in 1/Å.)";

Ctf make_ctf(double defocus_u, const py::object& defocus_v, double defocus_angle, double voltage,
             double cs, double amplitude_contrast, double phase_shift, double bfactor,
             bool phase_flipped) {
  Ctf c;
  c.enabled = true;
  c.defocus_u = defocus_u;
  c.defocus_v = defocus_v.is_none() ? defocus_u : cast_arg<double>(defocus_v, "defocus_v", "Å");
  c.defocus_angle = defocus_angle;
  c.voltage = voltage;
  c.spherical_aberration = cs;
  c.amplitude_contrast = amplitude_contrast;
  c.phase_shift = phase_shift;
  c.bfactor = bfactor;
  c.phase_flipped = phase_flipped;
  c.check();
  return c;
}

py::str ctf_repr(const Ctf& c) {
  return py::str(
             "fvr.Ctf(defocus_u={!r}, defocus_v={!r}, defocus_angle={!r}, voltage={!r}, cs={!r}, "
             "amplitude_contrast={!r}, phase_shift={!r}, bfactor={!r}, phase_flipped={!r})")
      .format(c.defocus_u, c.defocus_v, c.defocus_angle, c.voltage, c.spherical_aberration,
              c.amplitude_contrast, c.phase_shift, c.bfactor, c.phase_flipped);
}

// The CTF at (kx, ky), for py::vectorize (which takes its non-numeric arguments by value).
double ctf_value(Ctf c, double kx, double ky) {
  return c.value(kx, ky);
}

// phase_flip(image, ctf, pixel_spacing): a new (H, W) float64 array.
py::array_t<double> flip_image(const py::array& image, const Ctf& ctf, double pixel_spacing) {
  check_array(image, 2, "image");
  check_finite(image, "image");
  if (!(pixel_spacing > 0) || !std::isfinite(pixel_spacing))
    throw UsageError("pixel_spacing: must be a positive number");
  const auto h = image.shape(0), w = image.shape(1);
  const auto in = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(image);
  py::array_t<double> copy({h, w});
  std::copy(in.data(), in.data() + h * w, copy.mutable_data());
  phase_flip(ctf, static_cast<int>(w), static_cast<int>(h), pixel_spacing, copy.mutable_data());
  return copy;
}

}  // namespace

void add_ctf(py::module_& m) {
  py::class_<Ctf>(m, "Ctf", kCtfDoc)
      .def(py::init(&make_ctf), py::arg("defocus_u"), py::arg("defocus_v") = py::none(),
           py::arg("defocus_angle") = 0.0, py::arg("voltage") = 300.0, py::arg("cs") = 2.7,
           py::arg("amplitude_contrast") = 0.1, py::arg("phase_shift") = 0.0,
           py::arg("bfactor") = 0.0, py::arg("phase_flipped") = false)
      .def_readonly("defocus_u", &Ctf::defocus_u)
      .def_readonly("defocus_v", &Ctf::defocus_v)
      .def_readonly("defocus_angle", &Ctf::defocus_angle)
      .def_readonly("voltage", &Ctf::voltage)
      .def_readonly("cs", &Ctf::spherical_aberration)
      .def_readonly("amplitude_contrast", &Ctf::amplitude_contrast)
      .def_readonly("phase_shift", &Ctf::phase_shift)
      .def_readonly("bfactor", &Ctf::bfactor)
      .def_readonly("phase_flipped", &Ctf::phase_flipped)
      .def_property_readonly("wavelength", &Ctf::wavelength, "Å")
      .def("value", py::vectorize(ctf_value), py::arg("kx"), py::arg("ky"),
           "The CTF at frequencies (1/Å), broadcast like numpy.")
      .def("__repr__", &ctf_repr);
  m.def("phase_flip", &flip_image, py::arg("image"), py::arg("ctf"), py::kw_only(),
        py::arg("pixel_spacing"),
        "The (H, W) image phase-flipped as RELION flips it: transformed on its box, each "
        "coefficient times the sign of the CTF there, transformed back (a new float64 array).");
}

}  // namespace fvr::python
