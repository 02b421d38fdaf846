#include "openplace/segment/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "openplace/segment/region_detector.h"
#include "openplace/util/error.h"

namespace openplace {

void OverlayOptions::Check() const {
  Require(min_long_side_px >= 1 && min_long_side_px <= 20000, "overlay: the minimum long side must be 1 to 20000 px");
  Require(max_long_side_px >= min_long_side_px && max_long_side_px <= 40000,
          "overlay: the maximum long side must be at least the minimum and at most 40000 px");
  Require(wall_density > 0 && wall_density <= 1, "overlay: the wall density must be in (0, 1]");
}

namespace {

struct Glyph {
  char ch;
  uint8_t rows[7];  // 5 bits per row, the most significant bit on the left
};

// A 5x7 font, drawn for these pictures (no font library is needed for
// room numbers and type names).
const Glyph kFont[] = {
    {'A', {0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'B', {0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110}},
    {'C', {0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'D', {0b11110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11110}},
    {'E', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111}},
    {'F', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'G', {0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111}},
    {'H', {0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'I', {0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'J', {0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'K', {0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001}},
    {'L', {0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111}},
    {'M', {0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001}},
    {'N', {0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001}},
    {'O', {0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'P', {0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'Q', {0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101}},
    {'R', {0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001}},
    {'S', {0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110}},
    {'T', {0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'U', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'V', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'W', {0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010}},
    {'X', {0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001}},
    {'Y', {0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'Z', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111}},
    {'0', {0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110}},
    {'1', {0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'2', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'3', {0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110}},
    {'4', {0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010}},
    {'5', {0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110}},
    {'6', {0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110}},
    {'7', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000}},
    {'8', {0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110}},
    {'9', {0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100}},
    {'.', {0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b01100}},
    {'-', {0b00000, 0b00000, 0b00000, 0b11111, 0b00000, 0b00000, 0b00000}},
    {'(', {0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010}},
    {')', {0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000}},
    {'/', {0b00000, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b00000}},
    {'%', {0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011}},
    {'m', {0b00000, 0b00000, 0b11010, 0b10101, 0b10101, 0b10101, 0b10101}},
};

const Glyph* FindGlyph(char ch) {
  for (int pass = 0; pass < 2; ++pass) {
    for (const Glyph& g : kFont) {
      if (g.ch == ch) return &g;
    }
    if (ch < 'a' || ch > 'z') break;
    ch = static_cast<char>(ch - 'a' + 'A');  // the font's only lower-case letter is m (for metres)
  }
  return nullptr;  // drawn as a space
}

std::string Upper(std::string text) {
  for (char& c : text) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return text;
}

void FillRect(Image8& image, int x0, int y0, int x1, int y1, Rgb8 c) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width), y1 = std::min(y1, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      image.at(x, y, 0) = c.r;
      image.at(x, y, 1) = c.g;
      image.at(x, y, 2) = c.b;
    }
}

Rgb8 Mix(Rgb8 a, Rgb8 b, double t) {
  auto m = [t](uint8_t u, uint8_t v) { return static_cast<uint8_t>(std::lround((1 - t) * u + t * v)); };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b)};
}

constexpr Rgb8 kWhite{255, 255, 255}, kBlack{0, 0, 0}, kWall{80, 80, 80}, kObstacle{185, 185, 185};

Rgb8 RoomFill(int id) { return DistinctColor(id, 150, 100); }

}  // namespace

int TextWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : static_cast<int>(text.size()) * 6 * scale - scale;
}

int DrawText(Image8& image, int x, int y, const std::string& text, int scale, Rgb8 color, Rgb8 halo) {
  scale = std::max(1, scale);
  const int pad = std::max(1, scale / 2);
  for (int pass = 0; pass < 2; ++pass) {
    int cx = x;
    for (char ch : text) {
      if (const Glyph* g = FindGlyph(ch)) {
        for (int r = 0; r < 7; ++r)
          for (int c = 0; c < 5; ++c) {
            if (!((g->rows[r] >> (4 - c)) & 1)) continue;
            const int px = cx + c * scale, py = y + r * scale;
            if (pass == 0) {
              FillRect(image, px - pad, py - pad, px + scale + pad, py + scale + pad, halo);
            } else {
              FillRect(image, px, py, px + scale, py + scale, color);
            }
          }
      }
      cx += 6 * scale;
    }
  }
  return TextWidth(text, scale);
}

std::map<int, std::string> RoomLabels(const BuildingLayout& layout, int floor,
                                      const std::map<int, std::string>& types) {
  std::map<int, std::string> labels;
  for (const RoomInfo& room : layout.rooms) {
    if (room.floor != floor) continue;
    std::string text = std::to_string(room.id);
    const auto it = types.find(room.id);
    const std::string type = it != types.end() ? it->second : "";
    if (!type.empty() && type != "room") text += " " + type;
    labels[room.id] = text;
  }
  return labels;
}

namespace {

// Labels at each room's innermost cell (farthest from any room boundary).
void DrawRoomLabels(Image8& image, const LabelGrid& rooms, const std::map<int, std::string>& labels, int up, int down,
                    int text_scale) {
  const GridSpec& spec = rooms.spec;
  const int w = spec.width, h = spec.height, out_w = image.width;
  Grid<uint8_t> interior(spec, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int id = rooms.at(x, y);
      if (!id) continue;
      bool inside = true;
      for (const auto& [nx, ny] : {std::pair{x + 1, y}, std::pair{x - 1, y}, std::pair{x, y + 1}, std::pair{x, y - 1}})
        inside &= spec.Contains(nx, ny) && rooms.at(nx, ny) == id;
      interior.at(x, y) = inside;
    }
  const Grid<float> depth = DistanceTransform(interior);
  std::map<int, std::pair<float, size_t>> anchor;  // id -> (depth, cell)
  for (size_t c = 0; c < rooms.size(); ++c) {
    const int id = rooms.data[c];
    if (!id || !labels.count(id)) continue;
    auto [it, inserted] = anchor.try_emplace(id, depth.data[c], c);
    if (!inserted && depth.data[c] > it->second.first) it->second = {depth.data[c], c};
  }
  for (const auto& [id, best] : anchor) {
    const std::string text = Upper(labels.at(id));
    const size_t space = text.find(' ');
    std::vector<std::string> lines{text.substr(0, space)};
    // The type only where the room is wide enough for it (its inscribed
    // circle is twice the text's height), so that labels of small rooms do
    // not pile up.
    const double radius_px = (best.first + 0.5) * (up > 1 ? up : 1.0 / down);
    if (space != std::string::npos && radius_px >= 9 * text_scale) lines.push_back(text.substr(space + 1));
    const int cx = static_cast<int>(best.second % w), cy = static_cast<int>(best.second / w);
    const double px = up > 1 ? (cx + 0.5) * up : (cx + 0.5) / down;
    const double py = up > 1 ? (h - 1 - cy + 0.5) * up : (h - 1 - cy + 0.5) / down;
    const int line_h = 9 * text_scale;
    int y = static_cast<int>(std::lround(py)) - static_cast<int>(lines.size()) * line_h / 2;
    for (const std::string& line : lines) {
      const int tw = TextWidth(line, text_scale);
      const int x = std::clamp(static_cast<int>(std::lround(px)) - tw / 2, 0, std::max(0, out_w - tw));
      DrawText(image, x, y, line, text_scale, kBlack, kWhite);
      y += line_h;
    }
  }
}

// Scale bar: the longest round length up to a quarter of the width.
void DrawScaleBar(Image8& image, double m_per_px, int text_scale) {
  const int out_w = image.width, out_h = image.height;
  const double lengths[] = {0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
  double bar_m = lengths[0];
  for (double l : lengths) {
    if (l / m_per_px <= 0.25 * out_w) bar_m = l;
  }
  const int bar_px = std::max(1, static_cast<int>(std::lround(bar_m / m_per_px)));
  const int margin = 6 * text_scale, thick = 2 * text_scale;
  const int bx = margin, by = out_h - margin - thick;
  char bar_text[32];
  std::snprintf(bar_text, sizeof bar_text, "%g m", bar_m);
  FillRect(image, bx - 1, by - 1, bx + bar_px + 1, by + thick + 1, kWhite);
  FillRect(image, bx, by, bx + bar_px, by + thick, kBlack);
  FillRect(image, bx, by - 2 * thick, bx + text_scale, by, kBlack);
  FillRect(image, bx + bar_px - text_scale, by - 2 * thick, bx + bar_px, by, kBlack);
  DrawText(image, bx + 2 * text_scale, by - 2 * thick - 8 * text_scale, bar_text, text_scale, kBlack, kWhite);
}

}  // namespace

Image8 RenderOverlay(const OverlayInput& input, const OverlayOptions& options) {
  options.Check();
  Require(input.maps != nullptr && input.rooms != nullptr, "overlay: maps and rooms are needed");
  const FloorMaps& maps = *input.maps;
  const LabelGrid& rooms = *input.rooms;
  const GridSpec& spec = maps.spec;
  Require(rooms.size() == spec.size(), "overlay: the room grid does not match the maps");
  const int w = spec.width, h = spec.height, long_cells = std::max(w, h);
  // Whole pixels per cell (up) or whole cells per pixel (down).
  const int up = long_cells < options.min_long_side_px ? (options.min_long_side_px + long_cells - 1) / long_cells : 1;
  const int down = long_cells > options.max_long_side_px
                       ? (long_cells + options.max_long_side_px - 1) / options.max_long_side_px
                       : 1;
  const int out_w = up > 1 ? w * up : (w + down - 1) / down, out_h = up > 1 ? h * up : (h + down - 1) / down;
  const bool has_density = maps.density.size() == spec.size(), has_border = maps.border.size() == spec.size();
  const bool has_unknown = maps.unknown.size() == spec.size();
  auto wall = [&](size_t c) {
    if (has_unknown && maps.unknown.data[c]) return false;
    return (has_border && maps.border.data[c]) || (has_density && maps.density.data[c] >= options.wall_density);
  };
  auto occupied = [&](size_t c) {
    return (has_unknown && maps.unknown.data[c]) || (has_density && maps.density.data[c] > 0);
  };

  // Room colours by id, computed once (per pixel they were a third of the
  // picture's time).
  int max_id = 0;
  for (const int32_t id : rooms.data) max_id = std::max(max_id, id);
  std::vector<Rgb8> fill(static_cast<size_t>(max_id) + 1), outline(static_cast<size_t>(max_id) + 1);
  for (int id = 1; id <= max_id; ++id) {
    fill[id] = RoomFill(id);
    outline[id] = Mix(fill[id], kBlack, 0.55);
  }
  Image8 image(out_w, out_h, 3, 255);
  for (int oy = 0; oy < out_h; ++oy) {
    for (int ox = 0; ox < out_w; ++ox) {
      // The cells under this pixel; grid row 0 is the image's bottom row.
      const int x0 = up > 1 ? ox / up : ox * down, x1 = up > 1 ? x0 + 1 : std::min(w, x0 + down);
      const int row = up > 1 ? oy / up : oy * down, row1 = up > 1 ? row + 1 : std::min(h, row + down);
      bool any_wall = false, any_occupied = false, edge = false;
      int id = 0;
      for (int r = row; r < row1; ++r) {
        const int y = h - 1 - r;
        for (int x = x0; x < x1; ++x) {
          const size_t c = static_cast<size_t>(y) * w + x;
          any_wall |= wall(c);
          any_occupied |= occupied(c);
          if (!id) id = std::max(0, rooms.data[c]);
        }
      }
      if (id && up > 1) {
        // Outline: the pixels of a cell along a side where the room ends.
        const int y = h - 1 - row, px = ox % up, py = oy % up, t = std::max(1, up / 3);
        auto other = [&](int nx, int ny) { return !spec.Contains(nx, ny) || rooms.at(nx, ny) != id; };
        edge = (px < t && other(x0 - 1, y)) || (px >= up - t && other(x0 + 1, y)) || (py < t && other(x0, y + 1)) ||
               (py >= up - t && other(x0, y - 1));
      }
      Rgb8 c = kWhite;
      if (id) c = fill[id];
      if (any_occupied && !any_wall) c = id ? Mix(c, kObstacle, 0.45) : kObstacle;
      if (edge) c = outline[id];
      if (any_wall) c = kWall;
      image.at(ox, oy, 0) = c.r;
      image.at(ox, oy, 1) = c.g;
      image.at(ox, oy, 2) = c.b;
    }
  }
  const double m_per_px = up > 1 ? spec.cell_m / up : spec.cell_m * down;
  const int text_scale = std::max(1, static_cast<int>(std::lround(std::max(out_w, out_h) / 320.0)));

  DrawRoomLabels(image, rooms, input.labels, up, down, text_scale);
  DrawScaleBar(image, m_per_px, text_scale);
  const int margin = 6 * text_scale;  // as the scale bar's
  if (!input.title.empty()) DrawText(image, margin, margin, Upper(input.title), text_scale, kBlack, kWhite);
  return image;
}

}  // namespace openplace
