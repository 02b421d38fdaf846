#include "openplace/io/ply.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "openplace/io/byte_stream.h"
#include "openplace/io/mesh_sampling.h"
#include "openplace/io/readers.h"
#include "openplace/io/scalar.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/memory.h"

namespace openplace {
namespace {
using io_internal::ClassifyField;
using io_internal::DecodeColumn;
using io_internal::Field;
using io_internal::LoadAsDouble;
using io_internal::ScalarSize;
using io_internal::ScalarType;
using io_internal::SplitWords;

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::kFloat32;  // item type for lists
  bool is_list = false;
  ScalarType count_type = ScalarType::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  // Bytes per record in binary files when no property is a list, else 0.
  size_t FixedSize() const {
    size_t size = 0;
    for (const PlyProperty& p : properties) {
      if (p.is_list) return 0;
      size += ScalarSize(p.type);
    }
    return size;
  }
  // Smallest possible binary record (lists empty), to bound counts.
  size_t MinBinarySize() const {
    size_t size = 0;
    for (const PlyProperty& p : properties) size += ScalarSize(p.is_list ? p.count_type : p.type);
    return size;
  }
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
};

PlyHeader ParseHeader(ByteStream& in) {
  constexpr size_t kMaxHeaderBytes = 1 << 20;
  std::string_view line;
  if (!in.ReadLine(line, 16) || line != "ply") in.Fail("not a PLY file (missing 'ply' magic line)");
  PlyHeader header;
  bool have_format = false;
  for (;;) {
    if (in.consumed_offset() > kMaxHeaderBytes) in.Fail("PLY header longer than 1 MiB");
    if (!in.ReadLine(line)) in.Fail("PLY header has no end_header line");
    const auto words = SplitWords(line);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (words.size() < 2) in.Fail("PLY format line is incomplete");
      if (words[1] == "ascii")
        header.format = PlyFormat::kAscii;
      else if (words[1] == "binary_little_endian")
        header.format = PlyFormat::kBinaryLittle;
      else if (words[1] == "binary_big_endian")
        header.format = PlyFormat::kBinaryBig;
      else
        in.Fail("unknown PLY format '" + std::string(words[1]) + "'");
      have_format = true;
    } else if (key == "element") {
      if (words.size() != 3) in.Fail("malformed element line '" + std::string(line) + "'");
      const auto count = io_internal::ParseNumber(words[2]);
      if (!count || *count < 0 || *count != std::floor(*count) || *count > 1e15) {
        in.Fail("element '" + std::string(words[1]) + "' has an invalid count '" + std::string(words[2]) + "'");
      }
      header.elements.push_back({std::string(words[1]), static_cast<uint64_t>(*count), {}});
    } else if (key == "property") {
      if (header.elements.empty()) in.Fail("property before any element");
      PlyProperty prop;
      if (words.size() >= 2 && words[1] == "list") {
        if (words.size() != 5) in.Fail("malformed list property '" + std::string(line) + "'");
        const auto ct = io_internal::ParsePlyScalar(words[2]);
        const auto it = io_internal::ParsePlyScalar(words[3]);
        if (!ct || !it || io_internal::IsFloat(*ct)) {
          in.Fail("unknown type in list property '" + std::string(line) + "'");
        }
        prop.is_list = true;
        prop.count_type = *ct;
        prop.type = *it;
        prop.name = std::string(words[4]);
      } else {
        if (words.size() != 3) in.Fail("malformed property '" + std::string(line) + "'");
        const auto t = io_internal::ParsePlyScalar(words[1]);
        if (!t) in.Fail("unknown property type '" + std::string(words[1]) + "'");
        prop.type = *t;
        prop.name = std::string(words[2]);
      }
      header.elements.back().properties.push_back(std::move(prop));
    } else {
      in.Fail("unexpected PLY header line '" + std::string(line.substr(0, 80)) + "'");
    }
  }
  if (!have_format) in.Fail("PLY header has no format line");
  return header;
}

// Where each field of interest sits in a vertex record.
struct VertexLayout {
  std::array<int, 9> index;  // Field -> property index, -1 when absent
  VertexLayout() { index.fill(-1); }
  int operator[](Field f) const { return index[static_cast<int>(f)]; }
};

VertexLayout LayoutOf(const PlyElement& vertex, ByteStream& in, ReadReport* report) {
  VertexLayout layout;
  for (size_t i = 0; i < vertex.properties.size(); ++i) {
    const PlyProperty& p = vertex.properties[i];
    const Field f = ClassifyField(p.name);
    if (f == Field::kNone || p.is_list) continue;
    if (layout.index[static_cast<int>(f)] < 0) layout.index[static_cast<int>(f)] = static_cast<int>(i);
  }
  if (layout[Field::kX] < 0 || layout[Field::kY] < 0 || layout[Field::kZ] < 0) {
    in.Fail("vertex element lacks an x, y or z property");
  }
  if (report && layout[Field::kLabel] >= 0) report->label_property = vertex.properties[layout[Field::kLabel]].name;
  return layout;
}

struct Attributes {
  bool colors = false, labels = false, instances = false;
};

Attributes AttributesOf(const VertexLayout& layout) {
  Attributes a;
  a.colors = layout[Field::kRed] >= 0 && layout[Field::kGreen] >= 0 && layout[Field::kBlue] >= 0;
  a.labels = layout[Field::kLabel] >= 0;
  a.instances = layout[Field::kInstance] >= 0;
  return a;
}

void Allocate(PointCloud& cloud, size_t n, const Attributes& a) {
  ResizeForBulkFill(cloud.positions, n);
  if (a.colors) ResizeForBulkFill(cloud.colors, n);
  if (a.labels) ResizeForBulkFill(cloud.labels, n);
  if (a.instances) ResizeForBulkFill(cloud.instances, n);
}

// Binary vertices with fixed-size records: decoded block by block, one column
// at a time.
void ReadBinaryVerticesFixed(ByteStream& in, const PlyElement& el, const VertexLayout& layout, bool swap,
                             io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  const size_t stride = el.FixedSize();
  std::vector<size_t> offsets(el.properties.size());
  for (size_t i = 0, off = 0; i < el.properties.size(); ++i) {
    offsets[i] = off;
    off += ScalarSize(el.properties[i].type);
  }
  const Attributes a = AttributesOf(layout);
  // Blocks of ~256 KiB stay in L2 while the columns are decoded.
  const size_t block = std::max<size_t>(1, (size_t{256} << 10) / std::max<size_t>(stride, 1));
  auto type_of = [&](Field f) { return layout[f] < 0 ? ScalarType::kInt8 : el.properties[layout[f]].type; };
  auto off_of = [&](Field f) { return layout[f] < 0 ? size_t{0} : offsets[layout[f]]; };
  // The layout nearly every writer uses (little-endian float x y z, uchar
  // colours) gets one fused pass per record instead of one pass per column.
  const bool fused =
      !swap && type_of(Field::kX) == ScalarType::kFloat32 && type_of(Field::kY) == ScalarType::kFloat32 &&
      type_of(Field::kZ) == ScalarType::kFloat32 &&
      (!a.colors || (type_of(Field::kRed) == ScalarType::kUint8 && type_of(Field::kGreen) == ScalarType::kUint8 &&
                     type_of(Field::kBlue) == ScalarType::kUint8));
  for (size_t first = 0; first < el.count; first += block) {
    const size_t n = std::min<size_t>(block, el.count - first);
    if (in.Fill(n * stride) < n * stride) {
      in.Fail("truncated: vertex data ends after " + std::to_string(first + in.available() / stride) + " of " +
              std::to_string(el.count) + " vertices");
    }
    const char* base = in.data();
    if (first == 0 && n > 0) {
      recenter.Decide(0, io_internal::LoadAsDouble(base + off_of(Field::kX), type_of(Field::kX), swap));
      recenter.Decide(1, io_internal::LoadAsDouble(base + off_of(Field::kY), type_of(Field::kY), swap));
      recenter.Decide(2, io_internal::LoadAsDouble(base + off_of(Field::kZ), type_of(Field::kZ), swap));
    }
    if (fused) {
      const size_t ox = off_of(Field::kX), oy = off_of(Field::kY), oz = off_of(Field::kZ);
      const size_t orr = off_of(Field::kRed), og = off_of(Field::kGreen), ob = off_of(Field::kBlue);
      Eigen::Vector3f* pos = cloud.positions.data() + first;
      const char* p = base;
      if (a.colors) {
        Rgb8* rgb = cloud.colors.data() + first;
        for (size_t i = 0; i < n; ++i, p += stride) {
          float* q = pos[i].data();
          std::memcpy(q + 0, p + ox, 4);
          std::memcpy(q + 1, p + oy, 4);
          std::memcpy(q + 2, p + oz, 4);
          rgb[i] = {static_cast<uint8_t>(p[orr]), static_cast<uint8_t>(p[og]), static_cast<uint8_t>(p[ob])};
        }
      } else {
        for (size_t i = 0; i < n; ++i, p += stride) {
          float* q = pos[i].data();
          std::memcpy(q + 0, p + ox, 4);
          std::memcpy(q + 1, p + oy, 4);
          std::memcpy(q + 2, p + oz, 4);
        }
      }
      if (recenter.Any()) {
        // float32 in the file: the precision is what it is; the positions
        // are shifted so that later float arithmetic does not lose more.
        for (size_t i = 0; i < n; ++i) {
          for (int k = 0; k < 3; ++k) pos[i][k] = static_cast<float>(double{pos[i][k]} - recenter.offset[k]);
        }
      }
    }
    auto column = [&](Field f, auto* out, size_t out_stride, auto convert) {
      const int p = layout[f];
      DecodeColumn(base, n, stride, offsets[p], el.properties[p].type, swap, out, out_stride, convert);
    };
    float* xyz = cloud.positions[first].data();
    if (!fused) {
      column(Field::kX, xyz + 0, 3, io_internal::ShiftToFloat{recenter.offset[0]});
      column(Field::kY, xyz + 1, 3, io_internal::ShiftToFloat{recenter.offset[1]});
      column(Field::kZ, xyz + 2, 3, io_internal::ShiftToFloat{recenter.offset[2]});
    }
    if (a.colors && !fused) {
      uint8_t* rgb = &cloud.colors[first].r;
      column(Field::kRed, rgb + 0, 3, io_internal::ToColor{});
      column(Field::kGreen, rgb + 1, 3, io_internal::ToColor{});
      column(Field::kBlue, rgb + 2, 3, io_internal::ToColor{});
    }
    if (a.labels) column(Field::kLabel, cloud.labels.data() + first, 1, io_internal::ToInt32{});
    if (a.instances) column(Field::kInstance, cloud.instances.data() + first, 1, io_internal::ToInt32{});
    in.Consume(n * stride);
  }
}

// Reads one scalar of `type`, binary or ascii, as a double. In ascii every
// record (vertex, face) is one line: a line with a value too many or too few
// is an error, rather than shifting every later record.
class ValueReader {
 public:
  ValueReader(ByteStream& in, PlyFormat format) : in_(in), format_(format) {}
  void BeginRecord(const char* what, uint64_t index) {
    if (format_ != PlyFormat::kAscii) return;
    record_ = what;
    index_ = index;
    do {
      if (!in_.ReadLine(line_)) {
        in_.Fail(std::string("truncated: the file ends before ") + what + " " + std::to_string(index));
      }
      pos_ = 0;
      SkipSpaces();
    } while (pos_ >= line_.size());  // blank lines between records are tolerated
  }
  void EndRecord(const char* what, uint64_t index) {
    if (format_ != PlyFormat::kAscii) return;
    SkipSpaces();
    if (pos_ < line_.size()) {
      in_.Fail(std::string(what) + " " + std::to_string(index) + " has more values than the header declares ('" +
               std::string(line_.substr(0, 60)) + "')");
    }
  }
  double Read(ScalarType type, const char* what) {
    if (format_ == PlyFormat::kAscii) {
      SkipSpaces();
      size_t end = pos_;
      while (end < line_.size() && line_[end] != ' ' && line_[end] != '\t') ++end;
      const std::string_view token = line_.substr(pos_, end - pos_);
      pos_ = end;
      if (token.empty()) {
        in_.Fail(record_ + " " + std::to_string(index_) + " has fewer values than the header declares ('" +
                 std::string(line_.substr(0, 60)) + "')");
      }
      const auto v = io_internal::ParseNumber(token);
      if (!v) in_.Fail(std::string("bad number '") + std::string(token.substr(0, 40)) + "' in " + what);
      return *v;
    }
    const size_t size = ScalarSize(type);
    if (in_.Fill(size) < size) in_.Fail(std::string("truncated: file ends inside ") + what);
    const double v = LoadAsDouble(in_.data(), type, format_ == PlyFormat::kBinaryBig);
    in_.Consume(size);
    return v;
  }
  uint64_t ReadCount(ScalarType type, const char* what) {
    const double c = Read(type, what);
    if (!(c >= 0) || c != std::floor(c) || c > 1e6) {
      in_.Fail(std::string("invalid list length in ") + what);
    }
    return static_cast<uint64_t>(c);
  }

 private:
  void SkipSpaces() {
    while (pos_ < line_.size() && (line_[pos_] == ' ' || line_[pos_] == '\t')) ++pos_;
  }
  ByteStream& in_;
  PlyFormat format_;
  std::string_view line_;
  size_t pos_ = 0;
  std::string record_ = "record";
  uint64_t index_ = 0;
};

// Vertices in ascii files, or binary records that contain lists.
void ReadVerticesGeneric(ByteStream& in, PlyFormat format, const PlyElement& el, const VertexLayout& layout,
                         io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  ValueReader reader(in, format);
  const Attributes a = AttributesOf(layout);
  std::vector<double> values(el.properties.size());
  for (uint64_t i = 0; i < el.count; ++i) {
    reader.BeginRecord("vertex", i);
    for (size_t p = 0; p < el.properties.size(); ++p) {
      const PlyProperty& prop = el.properties[p];
      if (prop.is_list) {
        const uint64_t n = reader.ReadCount(prop.count_type, "a vertex list");
        for (uint64_t k = 0; k < n; ++k) reader.Read(prop.type, "a vertex list");
      } else {
        values[p] = reader.Read(prop.type, "vertex data");
      }
    }
    reader.EndRecord("vertex", i);
    cloud.positions[i] =
        Eigen::Vector3f(recenter.Apply(0, values[layout[Field::kX]]), recenter.Apply(1, values[layout[Field::kY]]),
                        recenter.Apply(2, values[layout[Field::kZ]]));
    auto color = [&](Field f) {
      const PlyProperty& prop = el.properties[layout[f]];
      const double v = values[layout[f]];
      return io_internal::IsFloat(prop.type) ? io_internal::ToColor{}(v)
                                             : io_internal::ToColor{}(static_cast<int64_t>(v));
    };
    if (a.colors) cloud.colors[i] = {color(Field::kRed), color(Field::kGreen), color(Field::kBlue)};
    if (a.labels) cloud.labels[i] = io_internal::ToInt32{}(values[layout[Field::kLabel]]);
    if (a.instances) cloud.instances[i] = io_internal::ToInt32{}(values[layout[Field::kInstance]]);
  }
}

void ReadFaces(ByteStream& in, PlyFormat format, const PlyElement& el, uint64_t vertex_count, TriangleMesh& mesh) {
  int list = -1, label = -1, instance = -1;
  for (size_t p = 0; p < el.properties.size(); ++p) {
    const PlyProperty& prop = el.properties[p];
    if (prop.is_list && list < 0 && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
      list = static_cast<int>(p);
    }
    const Field f = ClassifyField(prop.name);
    if (!prop.is_list && f == Field::kLabel && label < 0) label = static_cast<int>(p);
    if (!prop.is_list && f == Field::kInstance && instance < 0) instance = static_cast<int>(p);
  }
  ValueReader reader(in, format);
  std::vector<uint32_t> polygon;
  for (uint64_t i = 0; i < el.count; ++i) {
    polygon.clear();
    int32_t face_label = -1, face_instance = -1;
    reader.BeginRecord("face", i);
    for (size_t p = 0; p < el.properties.size(); ++p) {
      const PlyProperty& prop = el.properties[p];
      if (prop.is_list) {
        const uint64_t n = reader.ReadCount(prop.count_type, "face data");
        for (uint64_t k = 0; k < n; ++k) {
          const double idx = reader.Read(prop.type, "face data");
          if (static_cast<int>(p) != list) continue;
          if (!(idx >= 0) || idx >= static_cast<double>(vertex_count)) {
            std::ostringstream index;  // as written: it may be far outside any integer's range
            index << idx;
            in.Fail("face " + std::to_string(i) + " refers to vertex " + index.str() + " but there are only " +
                    std::to_string(vertex_count) + " vertices");
          }
          polygon.push_back(static_cast<uint32_t>(idx));
        }
      } else {
        const double v = reader.Read(prop.type, "face data");
        if (static_cast<int>(p) == label) face_label = io_internal::ToInt32{}(v);
        if (static_cast<int>(p) == instance) face_instance = io_internal::ToInt32{}(v);
      }
    }
    reader.EndRecord("face", i);
    for (size_t k = 2; k < polygon.size(); ++k) {  // fan triangulation
      mesh.triangles.push_back({polygon[0], polygon[k - 1], polygon[k]});
      if (label >= 0) mesh.triangle_labels.push_back(face_label);
      if (instance >= 0) mesh.triangle_instances.push_back(face_instance);
    }
  }
}

void SkipElement(ByteStream& in, PlyFormat format, const PlyElement& el) {
  // An element without properties has no bytes to skip, whatever its count says.
  if (el.properties.empty()) return;
  const size_t fixed = el.FixedSize();
  if (format != PlyFormat::kAscii && fixed > 0) {
    uint64_t left = el.count * fixed;
    while (left > 0) {
      const size_t got = in.Fill(static_cast<size_t>(std::min<uint64_t>(left, 1 << 20)));
      if (got == 0) in.Fail("truncated: file ends inside element '" + el.name + "'");
      const size_t take = static_cast<size_t>(std::min<uint64_t>(left, got));
      in.Consume(take);
      left -= take;
    }
    return;
  }
  ValueReader reader(in, format);
  for (uint64_t i = 0; i < el.count; ++i) {
    reader.BeginRecord(el.name.c_str(), i);
    for (const PlyProperty& prop : el.properties) {
      if (prop.is_list) {
        const uint64_t n = reader.ReadCount(prop.count_type, "skipped element");
        for (uint64_t k = 0; k < n; ++k) reader.Read(prop.type, "skipped element");
      } else {
        reader.Read(prop.type, "skipped element");
      }
    }
    reader.EndRecord(el.name.c_str(), i);
  }
}

// A count in the header can not exceed what the rest of the file can hold.
void CheckCountFits(ByteStream& in, PlyFormat format, const PlyElement& el, const ReadOptions& options) {
  const uint64_t remaining = in.remaining();
  const uint64_t props = std::max<size_t>(el.properties.size(), 1);
  const uint64_t min_bytes = format == PlyFormat::kAscii ? 2 * props : el.MinBinarySize();
  const bool fits = min_bytes == 0 || el.count <= (remaining + 1) / min_bytes;
  if (!fits) {
    in.Fail("header declares " + std::to_string(el.count) + " " + el.name + " records but only " +
            std::to_string(remaining) + " bytes of data follow");
  }
  if (el.name == "vertex" && el.count > options.max_points) {
    in.Fail("header declares " + std::to_string(el.count) + " vertices, more than the limit of " +
            std::to_string(options.max_points));
  }
}

}  // namespace

void ReadOptions::Check() const {
  MeshSamplingOptions{mesh_sample_density_per_m2, mesh_sample_seed, max_points}.Check();
  Require(max_points > 0, "max_points must be positive");
}

PointCloud ReadPly(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report) {
  options.Check();
  ByteStream in(path.string());
  const PlyHeader header = ParseHeader(in);
  const char* format_names[] = {"ascii", "binary_little_endian", "binary_big_endian"};
  if (report) {
    report->format = std::string("ply ") + format_names[static_cast<int>(header.format)];
    for (const PlyElement& el : header.elements) {
      for (const PlyProperty& p : el.properties) {
        report->properties.push_back(
            el.name + "." + p.name + " " +
            (p.is_list ? std::string("list ") + io_internal::ScalarName(p.count_type) + " " : std::string()) +
            io_internal::ScalarName(p.type));
      }
    }
  }
  TriangleMesh mesh;
  bool have_vertices = false, have_faces = false;
  const bool swap = header.format == PlyFormat::kBinaryBig;  // hosts are little-endian
  for (const PlyElement& el : header.elements) {
    CheckCountFits(in, header.format, el, options);
    if (el.name == "vertex" && !have_vertices) {
      const VertexLayout layout = LayoutOf(el, in, report);
      {
        const Attributes a = AttributesOf(layout);
        CheckMemoryBudget(el.count * (12 + (a.colors ? 3 : 0) + (a.labels ? 4 : 0) + (a.instances ? 4 : 0)),
                          "reading " + std::to_string(el.count) + " vertices", path);
      }
      Allocate(mesh.vertices, el.count, AttributesOf(layout));
      io_internal::AxisRecenter recenter{options.recenter_beyond};
      if (header.format != PlyFormat::kAscii && el.FixedSize() > 0) {
        ReadBinaryVerticesFixed(in, el, layout, swap, recenter, mesh.vertices);
      } else {
        ReadVerticesGeneric(in, header.format, el, layout, recenter, mesh.vertices);
      }
      mesh.vertices.offset = Eigen::Vector3d(recenter.offset[0], recenter.offset[1], recenter.offset[2]);
      if (recenter.Any() && el.properties[layout[Field::kX]].type == ScalarType::kFloat32) {
        Log(LogLevel::kWarning, path.string(), ": coordinates lie far from the origin in float32, whose step there is ",
            io_internal::Float32StepAt(recenter),
            " units; store them as double (or re-centred) to keep the scan's precision");
      }
      have_vertices = true;
      if (report) report->vertex_count = el.count;
    } else if (el.name == "face" && have_vertices && !have_faces && el.count > 0) {
      ReadFaces(in, header.format, el, mesh.vertices.size(), mesh);
      have_faces = true;
    } else {
      SkipElement(in, header.format, el);
    }
  }
  if (!have_vertices) in.Fail("PLY file has no vertex element");
  // Data past the declared elements (a count that is too small, or two files
  // joined) is reported, not dropped silently.
  {
    uint64_t extra = 0;
    bool content = false;
    for (size_t got; (got = in.Fill(1 << 16)) > 0;) {
      const char* d = in.data();
      for (size_t k = 0; k < got && !content; ++k) {
        content = header.format != PlyFormat::kAscii || !(d[k] == ' ' || d[k] == '\n' || d[k] == '\r' || d[k] == '\t');
      }
      extra += got;
      in.Consume(got);
    }
    if (content) {
      Log(LogLevel::kWarning, path.string(), ": ", extra, " bytes after the elements the header declares are ignored");
    }
  }
  if (report) report->face_count = mesh.triangles.size();

  if (have_faces && options.sample_meshes && !mesh.triangles.empty()) {
    for (const Eigen::Vector3f& p : mesh.vertices.positions) {
      if (!p.allFinite()) in.Fail("mesh has a vertex with NaN or infinite coordinates");
    }
    MeshSamplingOptions sampling;
    sampling.density_per_m2 = options.mesh_sample_density_per_m2;
    sampling.seed = options.mesh_sample_seed;
    sampling.max_points = options.max_points;
    PointCloud sampled;
    try {
      sampled = SampleMeshSurface(mesh, sampling);
    } catch (const FileError&) {
      throw;
    } catch (const Error& e) {
      throw FileError(path.string(), e.what());
    }
    sampled.offset = mesh.vertices.offset;
    if (report) report->sampled_from_mesh = true;
    return sampled;
  }
  DropNonFiniteAndWarn(mesh.vertices, path.string(), report);
  return std::move(mesh.vertices);
}

void WritePly(const std::filesystem::path& path, const PointCloud& cloud, const PlyWriteOptions& options) {
  cloud.CheckConsistent();
  std::string header = "ply\nformat ";
  header += options.binary ? "binary_little_endian 1.0\n" : "ascii 1.0\n";
  header += "comment written by openplace\n";
  header += "element vertex " + std::to_string(cloud.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (cloud.has_colors()) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (cloud.has_labels()) header += "property int label\n";
  if (cloud.has_instances()) header += "property int instance\n";
  header += "end_header\n";
  AtomicFile file(path);
  file.Write(header);
  // Records are packed into a buffer in blocks and written with one call each
  // (little-endian host: the in-memory bytes are the file's bytes).
  const size_t stride =
      12 + (cloud.has_colors() ? 3 : 0) + (cloud.has_labels() ? 4 : 0) + (cloud.has_instances() ? 4 : 0);
  const size_t block = 65536;
  std::string buffer;
  for (size_t first = 0; first < cloud.size(); first += block) {
    const size_t n = std::min(block, cloud.size() - first);
    buffer.clear();
    if (options.binary) {
      buffer.resize(n * stride);
      char* out = buffer.data();
      for (size_t i = first; i < first + n; ++i) {
        std::memcpy(out, cloud.positions[i].data(), 12);
        out += 12;
        if (cloud.has_colors()) {
          std::memcpy(out, &cloud.colors[i], 3);
          out += 3;
        }
        if (cloud.has_labels()) {
          std::memcpy(out, &cloud.labels[i], 4);
          out += 4;
        }
        if (cloud.has_instances()) {
          std::memcpy(out, &cloud.instances[i], 4);
          out += 4;
        }
      }
    } else {
      char line[256];
      for (size_t i = first; i < first + n; ++i) {
        const Eigen::Vector3f& p = cloud.positions[i];
        int len = std::snprintf(line, sizeof(line), "%.9g %.9g %.9g", p.x(), p.y(), p.z());
        buffer.append(line, static_cast<size_t>(len));
        if (cloud.has_colors()) {
          len = std::snprintf(line, sizeof(line), " %u %u %u", cloud.colors[i].r, cloud.colors[i].g, cloud.colors[i].b);
          buffer.append(line, static_cast<size_t>(len));
        }
        if (cloud.has_labels()) buffer += " " + std::to_string(cloud.labels[i]);
        if (cloud.has_instances()) buffer += " " + std::to_string(cloud.instances[i]);
        buffer += '\n';
      }
    }
    file.Write(buffer.data(), buffer.size());
  }
  file.Commit();
}

}  // namespace openplace
