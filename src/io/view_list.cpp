// View lists: JSON through nlohmann, each view checked as resolve_view checks a request.
#include "fvr/io/view_list.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

namespace {

using nlohmann::json;

constexpr double kMaxSide = 1000000;  // pixels per side, as --size allows

// A field of an object, or an fvr::Error naming it.
const json& field(const json& object, const char* name, const std::string& where) {
  if (!object.is_object() || !object.contains(name)) throw Error(where + ": no \"" + name + "\"");
  return object[name];
}

double finite_number(const json& value, const std::string& what) {
  if (!value.is_number()) throw Error(what + " is " + value.dump() + ", not a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw Error(what + " is not a finite number");
  return v;
}

Vec3 vec3(const json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3)
    throw Error(what + " is " + value.dump() + "; expected three numbers [x, y, z]");
  return {finite_number(value[0], what), finite_number(value[1], what),
          finite_number(value[2], what)};
}

int side(const json& value, const std::string& what) {
  const double v = finite_number(value, what);
  if (v != std::floor(v)) throw Error(what + " is " + value.dump() + ", not a whole number");
  if (v < 1) throw Error(what + " is " + value.dump() + "; the image size must be at least 1x1");
  if (v > kMaxSide) throw Error(what + " is " + value.dump() + "; at most 1000000 pixels a side");
  return static_cast<int>(v);
}

nlohmann::ordered_json array3(Vec3 v) {
  return nlohmann::ordered_json::array({v.x, v.y, v.z});
}

}  // namespace

ViewList parse_view_list(const std::string& json_text, const std::string& where) {
  // Step 1: JSON at all.
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what.erase(0, at + 2);
    throw Error(where + ": not valid JSON (" + what + ")");
  }
  if (!doc.is_object())
    throw Error(where +
                ": expected an object {\"pixel_spacing\": s, \"size\": [W, H], "
                "\"views\": [...]}");
  // Step 2: the image grid every view shares.
  ViewList list;
  list.pixel_spacing = finite_number(field(doc, "pixel_spacing", where), where + ": pixel_spacing");
  if (!(list.pixel_spacing > 0)) throw Error(where + ": pixel_spacing must be positive");
  const json& size = field(doc, "size", where);
  if (!size.is_array() || size.size() != 2)
    throw Error(where + ": size is " + size.dump() + "; expected [W, H]");
  list.width = side(size[0], where + ": size[0]");
  list.height = side(size[1], where + ": size[1]");
  const json& views = field(doc, "views", where);
  if (!views.is_array() || views.empty())
    throw Error(where + ": \"views\" must be a non-empty array");
  // Step 3: each view, resolved once against a unit grid to check it as render would.
  VolumeGeometry probe;
  probe.size = {1, 1, 1};
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::string at = where + ": view " + std::to_string(i);
    const json& v = views[i];
    if (!v.is_object()) throw Error(at + " is " + v.dump() + ", not an object");
    ViewRequest r;
    r.direction = vec3(field(v, "view_dir", at), at + ": view_dir");
    r.up = vec3(field(v, "up", at), at + ": up");
    if (v.contains("center")) r.center = vec3(v["center"], at + ": center");
    r.width = list.width;
    r.height = list.height;
    r.pixel_spacing = list.pixel_spacing;
    try {
      resolve_view(r, probe);
    } catch (const UsageError& e) {
      throw Error(at + ": " + e.what());
    }
    list.views.push_back(r);
  }
  return list;
}

ViewList read_view_list(const std::string& path) {
  return parse_view_list(read_text_file(path), "'" + path + "'");
}

std::vector<View> resolve_views(const ViewList& list, const VolumeGeometry& volume) {
  std::vector<View> out;
  out.reserve(list.views.size());
  for (const ViewRequest& r : list.views) out.push_back(resolve_view(r, volume));
  return out;
}

std::string format_view_list(const std::vector<View>& views) {
  if (views.empty()) throw UsageError("a view list needs at least one view");
  const View& first = views.front();
  using ordered = nlohmann::ordered_json;
  ordered list = ordered::array();
  for (std::size_t i = 0; i < views.size(); ++i) {
    const View& v = views[i];
    if (v.width != first.width || v.height != first.height ||
        v.pixel_spacing != first.pixel_spacing)
      throw UsageError("view " + std::to_string(i) +
                       " differs in size or pixel spacing from view 0; a view list has one");
    list.push_back(ordered{
        {"view_dir", array3(v.direction)}, {"up", array3(v.up)}, {"center", array3(v.center)}});
  }
  // nlohmann writes doubles in the shortest form that reads back to the same value.
  const ordered doc = {{"pixel_spacing", first.pixel_spacing},
                       {"size", ordered::array({first.width, first.height})},
                       {"views", list}};
  return doc.dump(1) + "\n";
}

void write_view_list(const std::vector<View>& views, const std::string& path) {
  write_text_file(path, format_view_list(views));
}

}  // namespace fvr::io
