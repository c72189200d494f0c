// Volumes from and to files through ITK: fvr.read_volume, fvr.write_volume.
#include <cstring>

#include "common.h"
#include "fvr/error.h"
#include "fvr/io/volume_io.h"
#include "fvr/memory.h"

namespace fvr::python {

void add_io(py::module_& m) {
  m.def(
      "read_volume",
      [](const std::string& path) {
        Volume v;
        {
          py::gil_scoped_release release;
          v = io::read_volume(path, available_memory());
        }
        const auto n = v.size;
        py::dict geometry = geometry_dict(v.geometry());
        return py::make_tuple(owning_array(std::move(v.data), {n[2], n[1], n[0]}), geometry);
      },
      py::arg("path"),
      R"(Reads a 3-D scalar volume (any file ITK reads, or a DICOM series folder) as float32.

Returns (array, geometry): the [z, y, x] array and a dict of size (nx, ny, nz), spacing and
origin (x, y, z) and direction (3 x 3, column a the world direction of index axis a). A
projection stack W x H x V reads as a (V, H, W) array of its images.)");
  m.def(
      "write_volume",
      [](const std::string& path, const py::array& volume, const py::object& spacing,
         const py::object& origin, const py::object& direction) {
        const Dtype dtype = check_array(volume, 3, "volume");
        const VolumeGeometry g = geometry_from({volume.shape(2), volume.shape(1), volume.shape(0)},
                                               spacing, origin, direction);
        const void* data = volume.data();
        py::gil_scoped_release release;
        Volume v(g.size, g.spacing, g.origin, g.direction);
        if (dtype == Dtype::float32) {
          std::memcpy(v.data.data(), data, v.data.size() * sizeof(float));
        } else {
          const auto* p = static_cast<const double*>(data);
          for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = static_cast<float>(p[i]);
        }
        io::write_volume(v, path);
      },
      py::arg("path"), py::arg("volume"), py::kw_only(), py::arg("spacing") = py::none(),
      py::arg("origin") = py::none(), py::arg("direction") = py::none(),
      "Writes a [z, y, x] float32 or float64 array as a float32 volume file (the format its "
      "extension names), atomically; spacing and origin (x, y, z), direction 3 x 3.");
}

}  // namespace fvr::python
