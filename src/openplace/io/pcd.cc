#include <lzf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "openplace/io/byte_stream.h"
#include "openplace/io/readers.h"
#include "openplace/io/scalar.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/memory.h"

namespace openplace {
namespace {
using io_internal::ClassifyField;
using io_internal::DecodeColumn;
using io_internal::Field;
using io_internal::ScalarType;

struct PcdField {
  std::string name;
  size_t size = 4;
  char type = 'F';
  size_t count = 1;
  ScalarType scalar = ScalarType::kFloat32;
  size_t offset = 0;  // within a binary record
};

uint64_t ParseCount(ByteStream& in, std::string_view word, const char* what) {
  const auto v = io_internal::ParseNumber(word);
  if (!v || *v < 0 || *v != std::floor(*v) || *v > 1e15) {
    in.Fail(std::string("PCD ") + what + " has an invalid value '" + std::string(word) + "'");
  }
  return static_cast<uint64_t>(*v);
}

std::optional<ScalarType> PcdScalar(char type, size_t size) {
  if (type == 'F' && size == 4) return ScalarType::kFloat32;
  if (type == 'F' && size == 8) return ScalarType::kFloat64;
  if (type == 'I' && size == 1) return ScalarType::kInt8;
  if (type == 'I' && size == 2) return ScalarType::kInt16;
  if (type == 'I' && size == 4) return ScalarType::kInt32;
  if (type == 'U' && size == 1) return ScalarType::kUint8;
  if (type == 'U' && size == 2) return ScalarType::kUint16;
  if (type == 'U' && size == 4) return ScalarType::kUint32;
  return std::nullopt;
}

Rgb8 UnpackRgb(uint32_t packed) {
  return {static_cast<uint8_t>((packed >> 16) & 0xff), static_cast<uint8_t>((packed >> 8) & 0xff),
          static_cast<uint8_t>(packed & 0xff)};
}

// The header: fields with their types and offsets, the point count, the
// encoding and the fields that become positions, colours, labels, instances.
struct PcdHeader {
  std::vector<PcdField> fields;
  uint64_t points = 0;
  std::string data_kind;
  size_t stride = 0;  // bytes per binary record
  int ix = -1, iy = -1, iz = -1, irgb = -1, ilabel = -1, iinstance = -1;
};

PcdHeader ReadPcdHeader(ByteStream& in) {
  PcdHeader h;
  uint64_t width = 0, height = 1;
  bool have_points = false;
  std::string_view line;
  std::vector<size_t> sizes, counts;
  std::vector<char> types;
  while (h.data_kind.empty()) {
    if (in.consumed_offset() > (1 << 20)) in.Fail("PCD header longer than 1 MiB");
    if (!in.ReadLine(line)) in.Fail("PCD header has no DATA line");
    if (line.empty() || line[0] == '#') continue;
    const auto w = io_internal::SplitWords(line);
    if (w.empty()) continue;
    const std::string_view key = w[0];
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (size_t i = 1; i < w.size(); ++i) h.fields.push_back({std::string(w[i])});
    } else if (key == "SIZE") {
      for (size_t i = 1; i < w.size(); ++i) sizes.push_back(ParseCount(in, w[i], "SIZE"));
    } else if (key == "TYPE") {
      for (size_t i = 1; i < w.size(); ++i) {
        if (w[i].size() != 1) in.Fail("PCD TYPE has an invalid entry '" + std::string(w[i]) + "'");
        types.push_back(w[i][0]);
      }
    } else if (key == "COUNT") {
      for (size_t i = 1; i < w.size(); ++i) counts.push_back(ParseCount(in, w[i], "COUNT"));
    } else if (key == "WIDTH" && w.size() == 2) {
      width = ParseCount(in, w[1], "WIDTH");
    } else if (key == "HEIGHT" && w.size() == 2) {
      height = ParseCount(in, w[1], "HEIGHT");
    } else if (key == "POINTS" && w.size() == 2) {
      h.points = ParseCount(in, w[1], "POINTS");
      have_points = true;
    } else if (key == "DATA" && w.size() == 2) {
      h.data_kind = std::string(w[1]);
    } else {
      in.Fail("unexpected PCD header line '" + std::string(line.substr(0, 80)) + "'");
    }
  }
  std::vector<PcdField>& fields = h.fields;
  if (fields.empty()) in.Fail("PCD header has no FIELDS");
  if (sizes.size() != fields.size() || types.size() != fields.size()) {
    in.Fail("PCD header: FIELDS, SIZE and TYPE have different lengths");
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) in.Fail("PCD header: COUNT and FIELDS have different lengths");
  if (!have_points) {
    if (height != 0 && width > UINT64_MAX / height) in.Fail("PCD WIDTH x HEIGHT overflows");
    h.points = width * height;
  }
  for (size_t i = 0; i < fields.size(); ++i) {
    const auto scalar = PcdScalar(types[i], sizes[i]);
    if (!scalar) in.Fail("PCD field '" + fields[i].name + "' has an unsupported type/size");
    if (counts[i] == 0 || counts[i] > 4096) in.Fail("PCD field '" + fields[i].name + "' has an invalid COUNT");
    fields[i].size = sizes[i];
    fields[i].type = types[i];
    fields[i].count = counts[i];
    fields[i].scalar = *scalar;
    fields[i].offset = h.stride;
    h.stride += sizes[i] * counts[i];
  }
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string& n = fields[i].name;
    const Field f = ClassifyField(n);
    const int fi = static_cast<int>(i);
    if (f == Field::kX && h.ix < 0) h.ix = fi;
    if (f == Field::kY && h.iy < 0) h.iy = fi;
    if (f == Field::kZ && h.iz < 0) h.iz = fi;
    if ((n == "rgb" || n == "rgba") && h.irgb < 0 && fields[i].size == 4) h.irgb = fi;
    if (f == Field::kLabel && h.ilabel < 0) h.ilabel = fi;
    if ((f == Field::kInstance || n == "object") && h.iinstance < 0) h.iinstance = fi;
  }
  if (h.ix < 0 || h.iy < 0 || h.iz < 0) in.Fail("PCD file lacks an x, y or z field");
  return h;
}

// Decodes `n` records from an array-of-structures block (binary) or, with
// soa = true, from per-field arrays (binary_compressed), into points
// [first, first + n) of the cloud.
void DecodeRecords(const PcdHeader& h, const char* base, size_t first, size_t n, bool soa,
                   io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  const std::vector<PcdField>& fields = h.fields;
  auto field_base = [&](int i) { return soa ? base + fields[i].offset * h.points : base; };
  auto col_stride = [&](int i) { return soa ? fields[i].size * fields[i].count : h.stride; };
  auto off = [&](int i) { return soa ? size_t{0} : fields[i].offset; };
  float* xyz = cloud.positions[first].data();
  const int axis[3] = {h.ix, h.iy, h.iz};
  if (first == 0 && n > 0) {
    for (int a = 0; a < 3; ++a) {
      recenter.Decide(a, io_internal::LoadAsDouble(field_base(axis[a]) + off(axis[a]), fields[axis[a]].scalar, false));
    }
  }
  for (int a = 0; a < 3; ++a) {
    DecodeColumn(field_base(axis[a]), n, col_stride(axis[a]), off(axis[a]), fields[axis[a]].scalar, false, xyz + a, 3,
                 io_internal::ShiftToFloat{recenter.offset[a]});
  }
  if (h.irgb >= 0) {
    const char* p = field_base(h.irgb) + off(h.irgb);
    for (size_t i = 0; i < n; ++i, p += col_stride(h.irgb)) {
      uint32_t packed;
      std::memcpy(&packed, p, 4);
      cloud.colors[first + i] = UnpackRgb(packed);
    }
  }
  for (const auto& [index, out] : {std::pair{h.ilabel, &cloud.labels}, {h.iinstance, &cloud.instances}}) {
    if (index < 0) continue;
    DecodeColumn(field_base(index), n, col_stride(index), off(index), fields[index].scalar, false, out->data() + first,
                 1, io_internal::ToInt32{});
  }
}

void ReadBinary(ByteStream& in, const PcdHeader& h, io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  const size_t block = std::max<size_t>(1, (size_t{4} << 20) / h.stride);
  for (size_t first = 0; first < h.points; first += block) {
    const size_t n = std::min<size_t>(block, h.points - first);
    if (in.Fill(n * h.stride) < n * h.stride) in.Fail("truncated: point data ends early");
    DecodeRecords(h, in.data(), first, n, false, recenter, cloud);
    in.Consume(n * h.stride);
  }
}

void ReadBinaryCompressed(ByteStream& in, const PcdHeader& h, io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  if (in.Fill(8) < 8) in.Fail("truncated: missing compressed block sizes");
  uint32_t compressed = 0, uncompressed = 0;
  std::memcpy(&compressed, in.data(), 4);
  std::memcpy(&uncompressed, in.data() + 4, 4);
  in.Consume(8);
  if (static_cast<uint64_t>(uncompressed) != h.points * h.stride) {
    in.Fail("compressed block holds " + std::to_string(uncompressed) + " bytes, expected " +
            std::to_string(h.points * h.stride));
  }
  if (compressed > in.remaining()) in.Fail("truncated: compressed block runs past the end of the file");
  // LZF expands at most ~88x (a 264-byte back-reference costs 3 bytes): a
  // header that claims more is lying, and is refused before allocating.
  if (static_cast<uint64_t>(uncompressed) > static_cast<uint64_t>(compressed) * 100 + 64) {
    in.Fail("compressed block claims " + std::to_string(uncompressed) + " bytes from " + std::to_string(compressed) +
            ", more than LZF can expand to");
  }
  if (h.points == 0) return;
  in.Fill(compressed);
  std::vector<char> raw(uncompressed);
  const unsigned got = lzf_decompress(in.data(), compressed, raw.data(), uncompressed);
  if (got != uncompressed) in.Fail("corrupt LZF data in the compressed block");
  DecodeRecords(h, raw.data(), 0, h.points, true, recenter, cloud);
  in.Consume(compressed);
}

// One point per line: a line with a value too many or too few is an error
// naming the point, rather than shifting every later point.
void ReadAscii(ByteStream& in, const PcdHeader& h, io_internal::AxisRecenter& recenter, PointCloud& cloud) {
  const std::vector<PcdField>& fields = h.fields;
  std::string_view line;
  for (uint64_t i = 0; i < h.points; ++i) {
    size_t pos = 0;
    do {
      if (!in.ReadLine(line)) {
        in.Fail("truncated: ascii data ends after " + std::to_string(i) + " of " + std::to_string(h.points) +
                " points");
      }
      pos = line.find_first_not_of(" \t");
    } while (pos == std::string_view::npos);  // blank lines between points are tolerated
    auto next_token = [&]() {
      const size_t start = line.find_first_not_of(" \t", pos);
      if (start == std::string_view::npos) {
        pos = line.size();
        return std::string_view();
      }
      const size_t end = std::min(line.size(), line.find_first_of(" \t", start));
      pos = end;
      return line.substr(start, end - start);
    };
    for (size_t f = 0; f < fields.size(); ++f) {
      for (size_t c = 0; c < fields[f].count; ++c) {
        const std::string_view token = next_token();
        if (token.empty()) {
          in.Fail("point " + std::to_string(i) + " has fewer values than the header's fields ('" +
                  std::string(line.substr(0, 60)) + "')");
        }
        if (c != 0) continue;
        const int fi = static_cast<int>(f);
        if (fi != h.ix && fi != h.iy && fi != h.iz && fi != h.irgb && fi != h.ilabel && fi != h.iinstance) continue;
        const auto v = io_internal::ParseNumber(token);
        if (!v) in.Fail("bad number '" + std::string(token.substr(0, 40)) + "' in point data");
        if (fi == h.ix) cloud.positions[i].x() = recenter.Apply(0, *v);
        if (fi == h.iy) cloud.positions[i].y() = recenter.Apply(1, *v);
        if (fi == h.iz) cloud.positions[i].z() = recenter.Apply(2, *v);
        if (fi == h.ilabel) cloud.labels[i] = io_internal::ToInt32{}(*v);
        if (fi == h.iinstance) cloud.instances[i] = io_internal::ToInt32{}(*v);
        if (fi == h.irgb) {
          // PCL writes rgb as the float whose bits are 0x00RRGGBB; rgba as an integer.
          uint32_t packed = 0;
          if (fields[f].type == 'F') {
            const float fv = static_cast<float>(*v);
            std::memcpy(&packed, &fv, 4);
          } else {
            packed = static_cast<uint32_t>(*v);
          }
          cloud.colors[i] = UnpackRgb(packed);
        }
      }
    }
    if (!next_token().empty()) {
      in.Fail("point " + std::to_string(i) + " has more values than the header's fields ('" +
              std::string(line.substr(0, 60)) + "')");
    }
  }
}

}  // namespace

PointCloud ReadPcd(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report) {
  ByteStream in(path.string());
  const PcdHeader h = ReadPcdHeader(in);
  if (report) {
    report->format = "pcd " + h.data_kind;
    for (const PcdField& f : h.fields) {
      report->properties.push_back(f.name + " " + io_internal::ScalarName(f.scalar) +
                                   (f.count > 1 ? " x" + std::to_string(f.count) : ""));
    }
    report->vertex_count = h.points;
    if (h.ilabel >= 0) report->label_property = h.fields[h.ilabel].name;
  }
  if (h.points > options.max_points) {
    in.Fail("header declares " + std::to_string(h.points) + " points, more than the limit of " +
            std::to_string(options.max_points));
  }
  const uint64_t remaining = in.remaining();
  if (h.data_kind == "binary" && h.points > remaining / std::max<size_t>(h.stride, 1)) {
    in.Fail("header declares " + std::to_string(h.points) + " points but only " + std::to_string(remaining) +
            " bytes of data follow");
  }
  if (h.data_kind == "ascii" && h.points > (remaining + 1) / (2 * h.fields.size())) {
    in.Fail("header declares " + std::to_string(h.points) + " points but the file is too short");
  }
  if (h.data_kind != "binary" && h.data_kind != "binary_compressed" && h.data_kind != "ascii") {
    in.Fail("unknown PCD DATA kind '" + h.data_kind + "'");
  }

  PointCloud cloud;
  io_internal::AxisRecenter recenter{options.recenter_beyond};
  CheckMemoryBudget(h.points * (12 + (h.irgb >= 0 ? 3 : 0) + (h.ilabel >= 0 ? 4 : 0) + (h.iinstance >= 0 ? 4 : 0)),
                    "reading " + std::to_string(h.points) + " points", path);
  ResizeForBulkFill(cloud.positions, h.points);
  if (h.irgb >= 0) ResizeForBulkFill(cloud.colors, h.points);
  if (h.ilabel >= 0) ResizeForBulkFill(cloud.labels, h.points);
  if (h.iinstance >= 0) ResizeForBulkFill(cloud.instances, h.points);
  if (h.data_kind == "binary") {
    ReadBinary(in, h, recenter, cloud);
  } else if (h.data_kind == "binary_compressed") {
    ReadBinaryCompressed(in, h, recenter, cloud);
  } else {
    ReadAscii(in, h, recenter, cloud);
  }
  cloud.offset = Eigen::Vector3d(recenter.offset[0], recenter.offset[1], recenter.offset[2]);
  if (recenter.Any() && h.data_kind != "ascii" && h.fields[h.ix].scalar == io_internal::ScalarType::kFloat32) {
    Log(LogLevel::kWarning, path.string(), ": coordinates lie far from the origin in float32, whose step there is ",
        io_internal::Float32StepAt(recenter),
        " units; store them as double (or re-centred) to keep the scan's precision");
  }
  DropNonFiniteAndWarn(cloud, path.string(), report);
  return cloud;
}

}  // namespace openplace
