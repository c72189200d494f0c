// fvr.View and the view lists: views from keyword arguments, from the views.json format (a
// dict, or a file) and back.
#include <cmath>
#include <set>
#include <sstream>

#include "common.h"
#include "fvr/error.h"
#include "fvr/io/view_list.h"

namespace fvr::python {

namespace {

py::tuple tuple3(Vec3 v) {
  return py::make_tuple(v.x, v.y, v.z);
}

std::pair<int, int> size_from(const py::object& size, const std::string& what) {
  std::vector<long long> s;
  try {
    s = size.cast<std::vector<long long>>();
  } catch (const py::cast_error&) {
    throw UsageError(what + ": expected (width, height)");
  }
  if (s.size() != 2) throw UsageError(what + ": expected (width, height)");
  if (s[0] < 1 || s[1] < 1 || s[0] > 100000 || s[1] > 100000)
    throw UsageError(what + ": width and height must be 1 to 100000");
  return {static_cast<int>(s[0]), static_cast<int>(s[1])};
}

double number_from(const py::handle& value, const std::string& what) {
  try {
    return value.cast<double>();
  } catch (const py::cast_error&) {
    throw UsageError(what + ": expected a number");
  }
}

// A request from the keyword arguments of Spectrum.view/project and of a view entry.
ViewRequest request_from(const py::object& view_dir, const py::object& up, const py::object& size,
                         const py::object& pixel_spacing, const py::object& center, double azimuth,
                         double elevation, double roll) {
  ViewRequest r;
  if (!view_dir.is_none()) r.direction = vec3_from(view_dir, "view_dir");
  if (!up.is_none()) r.up = vec3_from(up, "up");
  if (!size.is_none()) std::tie(r.width, r.height) = size_from(size, "size");
  if (!pixel_spacing.is_none()) {
    r.pixel_spacing = number_from(pixel_spacing, "pixel_spacing");
    if (!(r.pixel_spacing > 0) || !std::isfinite(r.pixel_spacing))
      throw UsageError("pixel_spacing: must be positive and finite");
  }
  if (!center.is_none()) r.center = vec3_from(center, "center");
  for (double a : {azimuth, elevation, roll})
    if (!std::isfinite(a)) throw UsageError("azimuth, elevation, roll: not finite");
  r.azimuth = azimuth;
  r.elevation = elevation;
  r.roll = roll;
  return r;
}

// A geometry for views that need none (every centre, size and pixel spacing given).
const VolumeGeometry& no_grid() {
  static const VolumeGeometry g{{1, 1, 1}, {1, 1, 1}, {0, 0, 0}, {}};
  return g;
}

View resolve(const ViewRequest& r, const VolumeGeometry* grid, const std::string& what) {
  if (!grid && (!r.center || r.width == 0 || r.pixel_spacing == 0))
    throw UsageError(what +
                     ": give center, size and pixel_spacing (or resolve the view against "
                     "a volume: Spectrum.view, like=)");
  return resolve_view(r, grid ? *grid : no_grid());
}

// One entry of a list of views: an fvr.View, or a dict of view_dir, up, center, size,
// pixel_spacing, azimuth, elevation, roll.
View view_entry(const py::handle& entry, const VolumeGeometry* grid, std::size_t index) {
  const std::string what = "view " + std::to_string(index);
  if (py::isinstance<View>(entry)) return check_view(entry.cast<View>(), what);
  if (!py::isinstance<py::dict>(entry))
    throw UsageError(what + ": expected an fvr.View or a dict, got " +
                     py::str(py::type::of(entry).attr("__name__")).cast<std::string>());
  const auto d = entry.cast<py::dict>();
  static const std::set<std::string> keys = {"view_dir",      "up",      "center",    "size",
                                             "pixel_spacing", "azimuth", "elevation", "roll"};
  for (auto item : d)
    if (!keys.count(py::str(item.first).cast<std::string>()))
      throw UsageError(what + ": unknown key '" + py::str(item.first).cast<std::string>() + "'");
  auto get = [&](const char* k) {
    return d.contains(k) ? py::object(d[k]) : py::object(py::none());
  };
  auto angle = [&](const char* k) { return d.contains(k) ? number_from(d[k], k) : 0.0; };
  return resolve(request_from(get("view_dir"), get("up"), get("size"), get("pixel_spacing"),
                              get("center"), angle("azimuth"), angle("elevation"), angle("roll")),
                 grid, what);
}

std::vector<View> resolve_list(const io::ViewList& list, const VolumeGeometry* grid) {
  if (!grid)
    for (std::size_t i = 0; i < list.views.size(); ++i)
      if (!list.views[i].center)
        throw UsageError("view " + std::to_string(i) +
                         " has no center; give like= (a Spectrum or a geometry) to centre it");
  return io::resolve_views(list, grid ? *grid : no_grid());
}

// The JSON text of a dict in the views.json format (numpy arrays and numbers as lists).
std::string json_text(const py::handle& obj) {
  auto json = py::module_::import("json");
  auto to_list = py::cpp_function([](py::object o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("not JSON serialisable: " + py::str(o).cast<std::string>());
  });
  return json.attr("dumps")(obj, py::arg("default") = to_list).cast<std::string>();
}

// A view list given as an argument (text or dict): its faults are usage errors.
io::ViewList parse(const std::string& text) {
  try {
    return io::parse_view_list(text, "views");
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

const VolumeGeometry* grid_of(const py::object& like, VolumeGeometry& storage) {
  if (like.is_none()) return nullptr;
  storage = grid_from(like, py::none(), py::none(), py::none(), py::none());
  return &storage;
}

constexpr const char* kViewDoc =
    "A fully specified parallel view (docs/conventions.md: world coordinates x, y, z).\n\n"
    "View(view_dir=(0, 1, 0), up=(0, 0, 1), center=..., size=(W, H), "
    "pixel_spacing=...): up is made orthogonal to view_dir, right = view_dir x up. "
    "Spectrum.view() resolves the defaults (centre, size, pixel spacing) against a "
    "volume.";

// View(view_dir=..., ...): every centre, size and pixel spacing given, no volume to resolve by.
View make_view(const py::object& view_dir, const py::object& up, const py::object& center,
               const py::object& size, const py::object& pixel_spacing, double azimuth,
               double elevation, double roll) {
  return resolve(request_from(view_dir, up, size, pixel_spacing, center, azimuth, elevation, roll),
                 nullptr, "View");
}

py::tuple view_size(const View& v) {
  return py::make_tuple(v.width, v.height);
}

View orbited(const View& v, double degrees) {
  if (!std::isfinite(degrees)) throw UsageError("orbit: degrees must be finite");
  return orbit(check_view(v, "orbit"), degrees);
}

py::dict view_dict(const View& v) {
  py::dict d;
  d["view_dir"] = tuple3(v.direction);
  d["up"] = tuple3(v.up);
  d["center"] = tuple3(v.center);
  d["size"] = py::make_tuple(v.width, v.height);
  d["pixel_spacing"] = v.pixel_spacing;
  return d;
}

std::string view_repr(const View& v) {
  std::ostringstream s;
  s.precision(6);
  s << "fvr.View(view_dir=(" << v.direction.x << ", " << v.direction.y << ", " << v.direction.z
    << "), up=(" << v.up.x << ", " << v.up.y << ", " << v.up.z << "), center=(" << v.center.x
    << ", " << v.center.y << ", " << v.center.z << "), size=(" << v.width << ", " << v.height
    << "), pixel_spacing=" << v.pixel_spacing << ")";
  return s.str();
}

// views_from_json(obj, like=...): obj the views.json text, or what views_from takes.
std::vector<View> views_from_json(const py::object& obj, const py::object& like) {
  VolumeGeometry storage;
  const VolumeGeometry* grid = grid_of(like, storage);
  if (py::isinstance<py::str>(obj)) return resolve_list(parse(obj.cast<std::string>()), grid);
  return views_from(obj, grid);
}

std::vector<View> read_views(const std::string& path, const py::object& like) {
  VolumeGeometry storage;
  const VolumeGeometry* grid = grid_of(like, storage);
  return resolve_list(io::read_view_list(path), grid);
}

void write_views(const py::object& views, const std::string& path) {
  io::write_view_list(views_from(views, nullptr), path);
}

std::string views_to_json(const py::object& views) {
  return io::format_view_list(views_from(views, nullptr));
}

}  // namespace

const View& check_view(const View& v, const std::string& what) {
  const auto finite = [](Vec3 a) {
    return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
  };
  if (!finite(v.direction) || !finite(v.up) || !finite(v.right) || !finite(v.center))
    throw UsageError(what + ": a view vector is NaN or infinite");
  if (!(v.pixel_spacing > 0) || !std::isfinite(v.pixel_spacing))
    throw UsageError(what + ": the pixel spacing must be positive and finite");
  if (v.width < 1 || v.height < 1 || v.width > 100000 || v.height > 100000)
    throw UsageError(what + ": width and height must be 1 to 100000");
  return v;
}

std::vector<View> views_from(const py::object& views, const VolumeGeometry* grid) {
  if (py::isinstance<View>(views)) return {check_view(views.cast<View>(), "view")};
  if (py::isinstance<py::dict>(views)) {
    const auto d = views.cast<py::dict>();
    if (!d.contains("views")) return {view_entry(views, grid, 0)};  // one view entry
    return resolve_list(parse(json_text(views)), grid);
  }
  if (py::isinstance<py::str>(views) || !py::isinstance<py::sequence>(views))
    throw UsageError("views: expected a list of fvr.View or dicts, or a views.json dict");
  std::vector<View> out;
  std::size_t i = 0;
  for (auto entry : views.cast<py::sequence>()) out.push_back(view_entry(entry, grid, i++));
  if (out.empty()) throw UsageError("views: no views");
  return out;
}

std::pair<int, int> common_size(const std::vector<View>& views) {
  if (views.empty()) throw UsageError("views: no views");
  for (const View& v : views)
    if (v.width != views[0].width || v.height != views[0].height)
      throw UsageError("views: every view must have the same size for one array (view of " +
                       std::to_string(v.width) + "x" + std::to_string(v.height) + " after " +
                       std::to_string(views[0].width) + "x" + std::to_string(views[0].height) +
                       ")");
  return {views[0].width, views[0].height};
}

void add_views(py::module_& m) {
  py::class_<View>(m, "View", kViewDoc)
      .def(py::init(&make_view), py::kw_only(), py::arg("view_dir") = py::none(),
           py::arg("up") = py::none(), py::arg("center") = py::none(), py::arg("size") = py::none(),
           py::arg("pixel_spacing") = py::none(), py::arg("azimuth") = 0.0,
           py::arg("elevation") = 0.0, py::arg("roll") = 0.0)
      .def_property_readonly("view_dir", [](const View& v) { return tuple3(v.direction); })
      .def_property_readonly("up", [](const View& v) { return tuple3(v.up); })
      .def_property_readonly("right", [](const View& v) { return tuple3(v.right); })
      .def_property_readonly("center", [](const View& v) { return tuple3(v.center); })
      .def_property_readonly("size", &view_size)
      .def_property_readonly("pixel_spacing", [](const View& v) { return v.pixel_spacing; })
      .def("orbit", &orbited, py::arg("degrees"),
           "This view turned by `degrees` about its up vector (an orbit step).")
      .def("to_dict", &view_dict,
           "The view as a dict (the keys of a views.json entry, with size and pixel_spacing).")
      .def("__repr__", &view_repr);

  m.def("views_from_json", &views_from_json, py::arg("obj"), py::kw_only(),
        py::arg("like") = py::none(),
        "Views from the views.json format: its text, or the dict json.load gives (or a list of "
        "view dicts). like= (a Spectrum or a geometry dict) centres views that give no center.");
  m.def("read_views", &read_views, py::arg("path"), py::kw_only(), py::arg("like") = py::none(),
        "Reads a views.json file into a list of fvr.View (like= as for views_from_json).");
  m.def("write_views", &write_views, py::arg("views"), py::arg("path"),
        "Writes views (one size and pixel spacing) as a views.json file, atomically.");
  m.def("views_to_json", &views_to_json, py::arg("views"),
        "The views.json text of views that share one size and pixel spacing.");
}

ViewRequest view_request(const py::object& view_dir, const py::object& up, const py::object& size,
                         const py::object& pixel_spacing, const py::object& center, double azimuth,
                         double elevation, double roll) {
  return request_from(view_dir, up, size, pixel_spacing, center, azimuth, elevation, roll);
}

}  // namespace fvr::python
