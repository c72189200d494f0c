// View lists: the views of a projection stack as JSON (docs/conventions.md, "Stacks and view
// lists"):
//   {"pixel_spacing": ps, "size": [W, H],
//    "views": [{"view_dir": [x, y, z], "up": [x, y, z], "center": [x, y, z]}, ...]}
// in world units. "center" may be left out: the view is then centred on the volume it is
// resolved against.
#pragma once

#include <string>
#include <vector>

#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::io {

// A view list as read: every entry a request (direction, up, optional centre, the list's size
// and pixel spacing, no angles), already checked to resolve against any volume.
struct ViewList {
  double pixel_spacing = 1;
  int width = 0, height = 0;
  std::vector<ViewRequest> views;
};

// Parses and validates a view list. Throws fvr::Error naming `where` (the file) and, for a
// view's fault, the view's index: not JSON, a missing field or one of the wrong kind, a size
// below 1x1, a pixel spacing that is not positive and finite, no views, a zero or non-finite
// view_dir or up, an up parallel to view_dir, a non-finite centre.
ViewList parse_view_list(const std::string& json_text, const std::string& where = "view list");

// Reads a view list file (parse_view_list). fvr::Error for a missing or unreadable file.
ViewList read_view_list(const std::string& path);

// The views, resolved as fvr::resolve_view resolves a request: direction normalised, up made
// orthogonal to it and normalised, right = direction x up, a missing centre the volume's.
std::vector<View> resolve_views(const ViewList& list, const VolumeGeometry& volume);

// The JSON text of views that share one size and pixel spacing (fvr::UsageError otherwise, or
// for no views); numbers in full double precision (they read back to the same doubles).
std::string format_view_list(const std::vector<View>& views);

// Writes format_view_list(views) to `path` atomically (write_atomically: a temporary file
// renamed into place; never over a protected input).
void write_view_list(const std::vector<View>& views, const std::string& path);

}  // namespace fvr::io
