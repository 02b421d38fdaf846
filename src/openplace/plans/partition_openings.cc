#include "openplace/plans/partition_openings.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "openplace/plans/raster_plan.h"
#include "openplace/segment/components.h"
#include "openplace/util/error.h"

namespace openplace {

void PartitionOpeningsOptions::Check() const {
  Require(probe_m > 0 && probe_m <= 3, "import: the opening probe must be in (0, 3] m");
  Require(min_door_m > 0 && min_window_m > 0, "import: the shortest door and window must be positive");
  Require(min_window_elongation >= 1, "import: a window's elongation must be at least 1");
  Require(merge_m >= 0, "import: the door merge distance must not be negative");
}

PartitionFrame FitPartitionFrame(int raster_width, int raster_height, int drawing_width, int drawing_height) {
  Require(raster_width > 0 && raster_height > 0 && drawing_width > 0 && drawing_height > 0,
          "import: empty plan or drawing");
  PartitionFrame f;
  f.scale = std::min(double(drawing_width) / raster_width, double(drawing_height) / raster_height);
  f.offset_x = 0.5 * (drawing_width - f.scale * raster_width);
  f.offset_y = 0.5 * (drawing_height - f.scale * raster_height);
  return f;
}

namespace {

enum class Ink { kNone, kWall, kDoor, kWindow };

// The drawing's colours: walls pure red, doors pure blue, windows black
// (anti-aliased edges are paler and fall through).
Ink InkAt(const Image8& d, int x, int y) {
  const int r = d.at(x, y, 0), g = d.at(x, y, 1), b = d.at(x, y, 2);
  if (b > 150 && r < 100 && g < 100) return Ink::kDoor;
  if (r + g + b < 150) return Ink::kWindow;
  if (r > 200 && g < 80 && b < 80) return Ink::kWall;
  return Ink::kNone;
}

// Bounding box of one mark, in drawing pixels (inclusive).
struct Mark {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

// The marks of one ink: its pixels grown by `grow` pixels so that the sides
// of one outlined rectangle (broken at its corners by junction dots) join,
// 8-connected; each mark's box is that of its own ink pixels. The grid here
// only indexes pixels (row 0 = the drawing's top row).
std::vector<Mark> InkMarks(const Image8& d, Ink ink, int grow) {
  const GridSpec spec{0, 0, 1, d.width, d.height};
  Grid<uint8_t> inked(spec, 0), grown(spec, 0);
  for (int y = 0; y < d.height; ++y) {
    for (int x = 0; x < d.width; ++x) {
      if (InkAt(d, x, y) != ink) continue;
      inked.at(x, y) = 1;
      for (int yy = std::max(0, y - grow); yy <= std::min(d.height - 1, y + grow); ++yy)
        for (int xx = std::max(0, x - grow); xx <= std::min(d.width - 1, x + grow); ++xx) grown.at(xx, yy) = 1;
    }
  }
  int count = 0;
  const LabelGrid labels = LabelComponents(
      spec, Connectivity::kEight, [&](int x, int y) { return grown.at(x, y) != 0; }, &count);
  std::vector<Mark> marks(size_t(count) + 1, Mark{d.width, d.height, -1, -1});
  for (int y = 0; y < d.height; ++y) {
    for (int x = 0; x < d.width; ++x) {
      if (!inked.at(x, y)) continue;
      Mark& m = marks[size_t(labels.at(x, y))];
      m.x0 = std::min(m.x0, x), m.y0 = std::min(m.y0, y), m.x1 = std::max(m.x1, x), m.y1 = std::max(m.y1, y);
    }
  }
  marks.erase(marks.begin());
  std::erase_if(marks, [](const Mark& m) { return m.x1 < m.x0; });
  return marks;
}

double WallAgreement(const Image8& d, const Image8& classes, const PartitionFrame& f) {
  const int radius = int(std::ceil(2 / f.scale));  // two drawing pixels, in raster pixels
  size_t wall = 0, agree = 0;
  for (int y = 0; y < d.height; ++y) {
    for (int x = 0; x < d.width; ++x) {
      if (InkAt(d, x, y) != Ink::kWall) continue;
      ++wall;
      const int px = int(std::floor((x + 0.5 - f.offset_x) / f.scale));
      const int py = int(std::floor((y + 0.5 - f.offset_y) / f.scale));
      bool near = false;
      for (int yy = std::max(0, py - radius); !near && yy <= std::min(classes.height - 1, py + radius); ++yy)
        for (int xx = std::max(0, px - radius); !near && xx <= std::min(classes.width - 1, px + radius); ++xx)
          near = classes.at(xx, yy) == 2;
      agree += near ? 1 : 0;
    }
  }
  return wall ? double(agree) / double(wall) : 0;
}

// A mark in the world frame: its centre on the wall line, along which axis
// it runs, its length and half its thickness.
struct Opening {
  Vec2 centre{0, 0}, along{1, 0};
  double length_m = 0, half_thickness_m = 0;
};

Opening OpeningOf(const Mark& m, const PartitionFrame& f, int raster_height, double m_per_px) {
  const double rx0 = (m.x0 - f.offset_x) / f.scale, rx1 = (m.x1 + 1 - f.offset_x) / f.scale;
  const double ry0 = (m.y0 - f.offset_y) / f.scale, ry1 = (m.y1 + 1 - f.offset_y) / f.scale;
  Opening o;
  o.centre = Vec2(0.5 * (rx0 + rx1) * m_per_px, (raster_height - 0.5 * (ry0 + ry1)) * m_per_px);
  const double w = (rx1 - rx0) * m_per_px, h = (ry1 - ry0) * m_per_px;
  o.along = w >= h ? Vec2(1, 0) : Vec2(0, 1);
  o.length_m = std::max(w, h);
  o.half_thickness_m = 0.5 * std::min(w, h);
  return o;
}

// The first room met walking from the opening's wall line along `normal`, on
// the centre line or, failing that, a quarter of the length to either side.
int RoomBeside(const Opening& o, const Vec2& normal, const LabelGrid& rooms, double probe_m) {
  const double step = rooms.spec.cell_m;
  for (const double t : {0.0, 0.25, -0.25}) {
    const Vec2 start = o.centre + t * o.length_m * o.along;
    for (double s = o.half_thickness_m + 0.5 * step; s <= o.half_thickness_m + probe_m; s += step) {
      const int id = RoomAt(rooms, start + s * normal);
      if (id) return id;
    }
  }
  return 0;
}

}  // namespace

PartitionOpenings ReadPartitionOpenings(const Image8& drawing, const Image8& classes, double m_per_px,
                                        const LabelGrid& rooms, const PartitionOpeningsOptions& options) {
  options.Check();
  Require(drawing.channels == 3, "import: the partition drawing must be RGB");
  Require(m_per_px > 0, "import: the plan's scale must be positive");
  const PartitionFrame f = FitPartitionFrame(classes.width, classes.height, drawing.width, drawing.height);
  PartitionOpenings out;
  out.wall_agreement = WallAgreement(drawing, classes, f);
  for (const Mark& m : InkMarks(drawing, Ink::kDoor, 2)) {
    const Opening o = OpeningOf(m, f, classes.height, m_per_px);
    if (o.length_m < options.min_door_m) continue;
    const Vec2 normal(-o.along.y(), o.along.x());
    const int r1 = RoomBeside(o, normal, rooms, options.probe_m), r2 = RoomBeside(o, -normal, rooms, options.probe_m);
    if (r1 == r2) {
      ++out.unmatched_doors;
      continue;
    }
    DoorInfo door;
    door.room_a = r1 ? r1 : r2;
    door.room_b = r1 ? r2 : 0;
    door.position = o.centre;
    door.width = std::clamp(o.length_m, 0.6, 2.0);
    const bool seen = std::any_of(out.doors.begin(), out.doors.end(), [&](const DoorInfo& d) {
      return std::minmax(d.room_a, d.room_b) == std::minmax(door.room_a, door.room_b) &&
             (d.position - door.position).norm() < options.merge_m;
    });
    if (!seen) out.doors.push_back(door);
  }
  for (const Mark& m : InkMarks(drawing, Ink::kWindow, 1)) {
    const Opening o = OpeningOf(m, f, classes.height, m_per_px);
    if (o.length_m < options.min_window_m ||
        o.length_m < options.min_window_elongation * std::max(2 * o.half_thickness_m, 1e-9))
      continue;
    const Vec2 normal(-o.along.y(), o.along.x());
    const int r1 = RoomBeside(o, normal, rooms, options.probe_m), r2 = RoomBeside(o, -normal, rooms, options.probe_m);
    if ((r1 == 0) == (r2 == 0)) continue;  // a window lights one room from the outside
    WindowInfo window;
    window.room = r1 ? r1 : r2;
    window.position = o.centre;
    window.width = o.length_m;
    out.windows.push_back(window);
  }
  return out;
}

}  // namespace openplace
