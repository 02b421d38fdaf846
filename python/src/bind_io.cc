// io: the point cloud (NumPy views of its arrays, no copies), reading any
// supported file, writing binary PLY.
#include <cstring>

#include "common.h"
#include "openplace/io/ply.h"
#include "openplace/io/read.h"
#include "openplace/util/error.h"

namespace openplace::python {

namespace {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "positions must be packed x, y, z floats");
static_assert(sizeof(Rgb8) == 3, "colours must be packed r, g, b bytes");

// Copies an (N, C) or (N,) array into `out` (N * C elements), checking its shape.
template <typename T>
void CopyColumns(const py::array_t<T, py::array::c_style | py::array::forcecast>& a, size_t columns,
                 size_t expected_rows, const char* name, T* out) {
  const bool ok = columns == 0 ? a.ndim() == 1 : (a.ndim() == 2 && size_t(a.shape(1)) == columns);
  if (!ok) {
    throw Error(std::string("Cloud.from_numpy: ") + name + " must have shape " +
                (columns == 0 ? "(N,)" : "(N, " + std::to_string(columns) + ")"));
  }
  if (size_t(a.shape(0)) != expected_rows) {
    throw Error(std::string("Cloud.from_numpy: ") + name + " has " + std::to_string(a.shape(0)) + " rows, xyz has " +
                std::to_string(expected_rows));
  }
  if (a.size() > 0) std::memcpy(out, a.data(), size_t(a.size()) * sizeof(T));
}

PointCloud FromNumpy(const py::array_t<float, py::array::c_style | py::array::forcecast>& xyz, const py::object& rgb,
                     const py::object& label, const py::object& instance,
                     const std::map<int32_t, std::string>& class_names) {
  PointCloud cloud;
  if (xyz.ndim() != 2 || xyz.shape(1) != 3) throw Error("Cloud.from_numpy: xyz must have shape (N, 3)");
  const size_t n = size_t(xyz.shape(0));
  cloud.positions.resize(n);
  CopyColumns<float>(xyz, 3, n, "xyz", cloud.positions.empty() ? nullptr : cloud.positions[0].data());
  for (size_t i = 0; i < n; ++i) {
    if (!cloud.positions[i].allFinite())
      throw Error("Cloud.from_numpy: xyz row " + std::to_string(i) + " is not finite");
  }
  if (!rgb.is_none()) {
    cloud.colors.resize(n);
    CopyColumns<uint8_t>(rgb.cast<py::array_t<uint8_t, py::array::c_style | py::array::forcecast>>(), 3, n, "rgb",
                         reinterpret_cast<uint8_t*>(cloud.colors.data()));
  }
  if (!label.is_none()) {
    cloud.labels.resize(n);
    CopyColumns<int32_t>(label.cast<py::array_t<int32_t, py::array::c_style | py::array::forcecast>>(), 0, n, "label",
                         cloud.labels.data());
  }
  if (!instance.is_none()) {
    cloud.instances.resize(n);
    CopyColumns<int32_t>(instance.cast<py::array_t<int32_t, py::array::c_style | py::array::forcecast>>(), 0, n,
                         "instance", cloud.instances.data());
  }
  cloud.class_names = class_names;
  return cloud;
}

}  // namespace

void BindIo(py::module_& m) {
  py::class_<PointCloud, std::shared_ptr<PointCloud>>(m, "Cloud",
                                                      "A point cloud: xyz in metres (z up once converted), "
                                                      "optional rgb, per-point label and instance ids.")
      .def(py::init<>())
      .def_static("from_numpy", &FromNumpy, py::arg("xyz"), py::arg("rgb") = py::none(), py::arg("label") = py::none(),
                  py::arg("instance") = py::none(), py::arg("class_names") = std::map<int32_t, std::string>{},
                  "A cloud from NumPy arrays (copied once into the cloud): xyz (N, 3) float, rgb (N, 3) uint8, "
                  "label and instance (N,) int32; class_names maps label ids to names.")
      .def("__len__", &PointCloud::size)
      .def_property_readonly(
          "xyz",
          [](py::object self) {
            const auto& c = self.cast<const PointCloud&>();
            return ArrayView<float>(c.positions.empty() ? nullptr : c.positions[0].data(), c.size(), 3,
                                    sizeof(Eigen::Vector3f), self);
          },
          "(N, 3) float32 view of the positions (no copy; it keeps the cloud alive)")
      .def_property_readonly(
          "rgb",
          [](py::object self) -> py::object {
            const auto& c = self.cast<const PointCloud&>();
            if (!c.has_colors()) return py::none();
            return ArrayView<uint8_t>(reinterpret_cast<const uint8_t*>(c.colors.data()), c.size(), 3, sizeof(Rgb8),
                                      self);
          },
          "(N, 3) uint8 view of the colours, or None")
      .def_property_readonly(
          "label",
          [](py::object self) -> py::object {
            const auto& c = self.cast<const PointCloud&>();
            if (!c.has_labels()) return py::none();
            return ArrayView<int32_t>(c.labels.data(), c.size(), 0, sizeof(int32_t), self);
          },
          "(N,) int32 view of the semantic class ids, or None")
      .def_property_readonly(
          "instance",
          [](py::object self) -> py::object {
            const auto& c = self.cast<const PointCloud&>();
            if (!c.has_instances()) return py::none();
            return ArrayView<int32_t>(c.instances.data(), c.size(), 0, sizeof(int32_t), self);
          },
          "(N,) int32 view of the instance ids, or None")
      .def_readwrite("class_names", &PointCloud::class_names, "label id -> class name")
      .def_property_readonly(
          "offset", [](const PointCloud& c) { return py::make_tuple(c.offset.x(), c.offset.y(), c.offset.z()); },
          "the file's coordinates are xyz + offset (a scan far from the origin is re-centred while it is read)")
      .def(
          "write_ply",
          [](const PointCloud& c, const std::filesystem::path& path, bool binary) {
            WithoutGil([&] {
              PlyWriteOptions o;
              o.binary = binary;
              WritePly(path, c, o);
              // The class names beside it, as `openplace synth` writes them, so that the scan reads back labelled.
              if (!c.class_names.empty())
                WriteClassNames(path.parent_path() / (path.stem().string() + ".labels.json"), c.class_names);
              return 0;
            });
          },
          py::arg("path"), py::arg("binary") = true,
          "Writes a PLY file (atomically: a temporary name, then rename) and, when the cloud has class names, "
          "its <stem>.labels.json sidecar.")
      .def("__repr__", [](const PointCloud& c) {
        return "<openplace.Cloud " + std::to_string(c.size()) + " points" + (c.has_colors() ? ", rgb" : "") +
               (c.has_labels() ? ", labels" : "") + (c.has_instances() ? ", instances" : "") + ">";
      });

  m.def(
      "read_cloud",
      [](const std::filesystem::path& path) {
        return std::make_shared<PointCloud>(WithoutGil([&] { return ReadPointCloud(path, ReadOptions{}); }));
      },
      py::arg("path"),
      "Reads a .ply, .pcd or .xyz/.txt/.csv/.pts file (class names from its .labels.json sidecar), in the file's own "
      "axes and units.");
}

}  // namespace openplace::python
