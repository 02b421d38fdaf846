#include "openplace/io/png.h"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <memory>
#include <string>

#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

struct PngErrorState {
  std::string message;
};

void OnError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  state->message = message;
  longjmp(png_jmpbuf(png), 1);
}
void OnWarning(png_structp, png_const_charp) {}

void FlushNothing(png_structp) {}

// Encodes rows with libpng's write API into an AtomicFile. A C++ exception
// must not cross libpng's frames, so the file writes go to a memory buffer
// first and the file is written after libpng is done.
template <typename T>
void Encode(const std::filesystem::path& path, const Image<T>& image, int bit_depth, int color_type) {
  Require(image.width > 0 && image.height > 0, "cannot write an empty image to " + path.string());
  struct Buffer {
    std::string bytes;
  } buffer;
  PngErrorState state;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, OnError, OnWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw FileError(path.string(), "libpng could not start");
  std::vector<png_bytep> rows(image.height);
  std::vector<uint8_t> swapped;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw FileError(path.string(), "PNG encoding failed: " + state.message);
  }
  png_set_write_fn(
      png, &buffer,
      [](png_structp p, png_bytep data, png_size_t length) {
        static_cast<Buffer*>(png_get_io_ptr(p))->bytes.append(reinterpret_cast<char*>(data), length);
      },
      FlushNothing);
  png_set_IHDR(png, info, image.width, image.height, bit_depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  const size_t row_bytes = size_t(image.width) * image.channels * sizeof(T);
  if constexpr (sizeof(T) == 2) {
    // PNG stores 16-bit samples big-endian.
    swapped.resize(row_bytes * image.height);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      swapped[2 * i] = static_cast<uint8_t>(image.pixels[i] >> 8);
      swapped[2 * i + 1] = static_cast<uint8_t>(image.pixels[i] & 0xff);
    }
    for (int y = 0; y < image.height; ++y) rows[y] = swapped.data() + row_bytes * y;
  } else {
    for (int y = 0; y < image.height; ++y) {
      rows[y] = const_cast<png_bytep>(reinterpret_cast<const png_byte*>(image.pixels.data()) + row_bytes * y);
    }
  }
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  AtomicFile file(path);
  file.Write(buffer.bytes);
  file.Commit();
}

struct Decoded {
  int width = 0, height = 0, bit_depth = 8;
  std::vector<uint8_t> bytes;  // grey samples, 1 or 2 bytes each (big-endian)
};

Decoded Decode(const std::filesystem::path& path, bool keep16, uint64_t max_pixels, bool palette_indices = false,
               bool rgb = false) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!file) throw FileError(path.string(), "cannot open");
  png_byte sig[8] = {};
  if (std::fread(sig, 1, 8, file.get()) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
    throw FileError(path.string(), "not a PNG file");
  }
  PngErrorState state;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, OnError, OnWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw FileError(path.string(), "libpng could not start");
  Decoded out;
  std::vector<png_bytep> rows;
  volatile bool too_large = false;  // read after a longjmp
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw FileError(path.string(), "PNG decoding failed: " + state.message);
  }
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int color = png_get_color_type(png, info);
  int depth = png_get_bit_depth(png, info);
  if (uint64_t(w) * h > max_pixels) {
    too_large = true;
  } else {
    if (palette_indices && color != PNG_COLOR_TYPE_PALETTE && color != PNG_COLOR_TYPE_GRAY) {
      png_destroy_read_struct(&png, &info, nullptr);
      throw FileError(path.string(), "not a palette or grey PNG (class indices expected)");
    }
    if (palette_indices && color == PNG_COLOR_TYPE_PALETTE) {
      if (depth < 8) png_set_packing(png);  // 1, 2, 4-bit indices to one byte each
    } else if (color == PNG_COLOR_TYPE_PALETTE) {
      png_set_palette_to_rgb(png);
    }
    if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    const bool indices = palette_indices && color == PNG_COLOR_TYPE_PALETTE;
    if (rgb) {
      if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
      if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    }
    if (!indices && png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
    if (!indices && (color & PNG_COLOR_MASK_ALPHA || png_get_valid(png, info, PNG_INFO_tRNS))) png_set_strip_alpha(png);
    if (!indices && !rgb &&
        (color == PNG_COLOR_TYPE_RGB || color == PNG_COLOR_TYPE_RGB_ALPHA || color == PNG_COLOR_TYPE_PALETTE)) {
      png_set_rgb_to_gray_fixed(png, 1, -1, -1);
    }
    if (depth == 16 && !keep16) png_set_strip_16(png);
    png_read_update_info(png, info);
    depth = png_get_bit_depth(png, info);
    const size_t row_bytes = png_get_rowbytes(png, info);
    out.width = static_cast<int>(w);
    out.height = static_cast<int>(h);
    out.bit_depth = depth;
    out.bytes.resize(row_bytes * h);
    rows.resize(h);
    for (png_uint_32 y = 0; y < h; ++y) rows[y] = out.bytes.data() + row_bytes * y;
    png_read_image(png, rows.data());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (too_large) {
    throw FileError(path.string(),
                    "image of " + std::to_string(w) + " x " + std::to_string(h) + " pixels is larger than the limit");
  }
  return out;
}

}  // namespace

Rgb8 DistinctColor(int id, int base, int span) {
  const double h = std::fmod(id * 137.508, 360.0) / 60.0;  // sector 0..6
  const double f = h - std::floor(h);
  const double rgb[6][3] = {{1, f, 0}, {1 - f, 1, 0}, {0, 1, f}, {0, 1 - f, 1}, {f, 0, 1}, {1, 0, 1 - f}};
  const auto& c = rgb[static_cast<int>(h) % 6];
  auto ch = [&](double v) { return static_cast<uint8_t>(base + span * v); };
  return {ch(c[0]), ch(c[1]), ch(c[2])};
}

void WritePng(const std::filesystem::path& path, const Image8& image) {
  Require(image.channels == 1 || image.channels == 3, "PNG writer takes 1 or 3 channels");
  Encode(path, image, 8, image.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB);
}

void WritePng(const std::filesystem::path& path, const Image16& image) {
  Require(image.channels == 1, "16-bit PNG writer takes 1 channel");
  Encode(path, image, 16, PNG_COLOR_TYPE_GRAY);
}

Image8 ReadPngGray8(const std::filesystem::path& path, uint64_t max_pixels) {
  Decoded d = Decode(path, false, max_pixels);
  Image8 image(d.width, d.height, 1);
  image.pixels = std::move(d.bytes);
  return image;
}

Image8 ReadPngRgb8(const std::filesystem::path& path, uint64_t max_pixels) {
  Decoded d = Decode(path, false, max_pixels, false, true);
  Image8 image(d.width, d.height, 3);
  if (d.bytes.size() != image.pixels.size()) throw FileError(path.string(), "could not decode as 8-bit RGB");
  image.pixels = std::move(d.bytes);
  return image;
}

Image8 ReadPngIndices(const std::filesystem::path& path, uint64_t max_pixels) {
  Decoded d = Decode(path, false, max_pixels, true);
  Image8 image(d.width, d.height, 1);
  image.pixels = std::move(d.bytes);
  return image;
}

Image16 ReadPngGray16(const std::filesystem::path& path, uint64_t max_pixels) {
  Decoded d = Decode(path, true, max_pixels);
  Image16 image(d.width, d.height, 1);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] =
        d.bit_depth == 16 ? static_cast<uint16_t>((d.bytes[2 * i] << 8) | d.bytes[2 * i + 1]) : d.bytes[i];
  }
  return image;
}

}  // namespace openplace
