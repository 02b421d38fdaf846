#include "openplace/synth/furnish.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "openplace/synth/catalogue.h"
#include "openplace/synth/walls.h"
#include "openplace/util/error.h"

namespace openplace::synth {

void FurnishOptions::Check() const {
  Require(wall_half_thickness_m >= 0 && wall_half_thickness_m < 0.5, "wall half thickness must be in [0, 0.5) m");
  Require(door_clearance_m >= 0.3, "door clearance must be at least 0.3 m");
  Require(attempts_per_object > 0, "attempts per object must be positive");
}

namespace {

struct Placed {
  ObjectInfo info;
  OrientedRect footprint;
  bool flat = false;  // rugs: others may stand on them
  Vec2 wall_u{0, 0};  // for wall objects: direction along the wall
  Vec2 inward{0, 0};  // and the normal pointing into the room
};

OrientedRect Footprint(const ObjectInfo& o) {
  return {Vec2(o.center.x(), o.center.y()), Vec2(o.size.x() / 2, o.size.y() / 2), o.yaw};
}

// Object yaw such that its local +y (front to back) points along `back`.
double YawForBack(const Vec2& back) {
  // local x = local y rotated by -90 degrees.
  const Vec2 x(back.y(), -back.x());
  return std::atan2(x.y(), x.x());
}

class RoomFurnisher {
 public:
  RoomFurnisher(const BuildingLayout& layout, const RoomInfo& room, const FurnishOptions& options, Rng& rng)
      : layout_(layout), room_(room), options_(options), rng_(rng) {
    const FloorInfo* floor = layout.FindFloor(room.floor);
    z_floor_ = floor ? floor->z_floor : 0.0;
    for (const DoorInfo& d : layout.doors) {
      if (d.floor != room.floor || (d.room_a != room.id && d.room_b != room.id)) continue;
      const Vec2 dir = WallDirectionAt(d.position);
      const double yaw = std::atan2(dir.y(), dir.x());
      if (d.open) {
        keep_out_.push_back({d.position, Vec2(d.width / 2, 0.6), yaw});
      } else {
        keep_out_.push_back({d.position, Vec2(d.width / 2 + 0.15, options.door_clearance_m), yaw});
      }
    }
    for (const WindowInfo& w : layout.windows) {
      if (w.floor != room.floor || DistanceToBoundary(room.polygon, w.position) > 0.05) continue;
      const Vec2 dir = WallDirectionAt(w.position);
      window_keep_out_.push_back({w.position, Vec2(w.width / 2 + 0.1, 0.5), std::atan2(dir.y(), dir.x())});
    }
    for (size_t i = 0; i < room.polygon.size(); ++i) {
      const Vec2 a = room.polygon[i], b = room.polygon[(i + 1) % room.polygon.size()];
      perimeter_ += (b - a).norm();
    }
  }

  std::vector<Placed> Run() {
    for (const std::string& type : FurnishedTypes()) {
      for (const FurnitureRule& rule : FurnitureRules(type)) PlaceRule(rule);
    }
    return placed_;
  }

 private:
  // The room's type, then the other types of an open-plan region (a living
  // and dining room holds a sofa and a dining table; an open kitchen its
  // counters): what a scan of such a room shows, so its views can say each.
  std::vector<std::string> FurnishedTypes() const {
    std::vector<std::string> types = {room_.type};
    for (const std::string& t : room_.types) {
      if (std::find(types.begin(), types.end(), t) == types.end()) types.push_back(t);
    }
    return types;
  }

  void PlaceRule(const FurnitureRule& rule) {
    const CategorySpec* spec = FindCategory(rule.category);
    if (spec == nullptr) return;
    const Placed* parent = nullptr;
    if (!rule.group_with.empty()) {
      for (const Placed& p : placed_) {
        if (p.info.category == rule.group_with) parent = &p;
      }
      if (parent == nullptr) return;
    }
    if (!rng_.Bernoulli(rule.probability)) return;
    const int count = rng_.Int(rule.min_count, rule.max_count);
    if (parent != nullptr) {
      const Placed parent_copy = *parent;  // placed_ may reallocate
      PlaceGroup(*spec, parent_copy, count);
    } else {
      for (int i = 0; i < count; ++i) PlaceAlone(*spec);
    }
  }

  Vec2 WallDirectionAt(const Vec2& p) const {
    double best = 1e300;
    Vec2 dir(1, 0);
    for (size_t i = 0; i < room_.polygon.size(); ++i) {
      const Vec2 a = room_.polygon[i], b = room_.polygon[(i + 1) % room_.polygon.size()];
      const double d = DistanceToSegment(a, b, p);
      if (d < best && (b - a).norm() > 1e-9) {
        best = d;
        dir = (b - a).normalized();
      }
    }
    return dir;
  }

  ObjectInfo Draw(const CategorySpec& spec) {
    ObjectInfo o;
    o.category = spec.name;
    o.room = room_.id;
    o.size =
        Eigen::Vector3d(rng_.Uniform(spec.width_m.lo, spec.width_m.hi), rng_.Uniform(spec.depth_m.lo, spec.depth_m.hi),
                        rng_.Uniform(spec.height_m.lo, spec.height_m.hi));
    o.center.z() = z_floor_ + o.size.z() / 2;
    return o;
  }

  bool Fits(const Placed& candidate, double wall_margin, const Placed* group_parent) const {
    if (!RectInsidePolygon(Grown(candidate.footprint, wall_margin), room_.polygon)) return false;
    for (const OrientedRect& k : keep_out_) {
      if (RectsOverlap(candidate.footprint, k)) return false;
    }
    if (candidate.info.size.z() > 1.0) {
      for (const OrientedRect& k : window_keep_out_) {
        if (RectsOverlap(candidate.footprint, k)) return false;
      }
    }
    if (candidate.flat) return true;
    for (const Placed& p : placed_) {
      if (p.flat) continue;
      const bool parent = group_parent != nullptr && p.info.id == group_parent->info.id;
      // Chairs may tuck under their table: only the centre must be clear.
      if (parent) {
        OrientedRect core = candidate.footprint;
        core.half_size *= 0.35;
        if (RectsOverlap(core, p.footprint)) return false;
        continue;
      }
      if (RectsOverlap(Grown(candidate.footprint, 0.03), p.footprint)) return false;
    }
    return true;
  }

  void Commit(Placed p) {
    p.info.id = static_cast<int>(placed_.size()) + 1;  // provisional, renumbered by the caller
    placed_.push_back(std::move(p));
  }

  // A point on the boundary at arc length s, with the edge direction.
  void PointOnWall(double s, Vec2& point, Vec2& u) const {
    for (size_t i = 0; i < room_.polygon.size(); ++i) {
      const Vec2 a = room_.polygon[i], b = room_.polygon[(i + 1) % room_.polygon.size()];
      const double len = (b - a).norm();
      if (s <= len || i + 1 == room_.polygon.size()) {
        u = (b - a) / std::max(len, 1e-9);
        point = a + u * std::min(s, len);
        return;
      }
      s -= len;
    }
  }

  void PlaceAlone(const CategorySpec& spec) {
    const double half_wall = options_.wall_half_thickness_m;
    for (int attempt = 0; attempt < options_.attempts_per_object; ++attempt) {
      Placed p;
      p.info = Draw(spec);
      p.flat = spec.name == "rug";
      if (spec.placement == Placement::kWall) {
        Vec2 point(0, 0), u(1, 0);
        PointOnWall(rng_.Uniform(0, perimeter_), point, u);
        const Vec2 inward(-u.y(), u.x());  // polygons are counter-clockwise
        const Vec2 c = point + inward * (half_wall + 0.01 + p.info.size.y() / 2);
        p.info.center.x() = c.x();
        p.info.center.y() = c.y();
        p.info.yaw = YawForBack(-inward);
        p.wall_u = u;
        p.inward = inward;
        p.footprint = Footprint(p.info);
        if (Fits(p, half_wall, nullptr)) return Commit(std::move(p));
      } else {
        const Box2 box = Bounds(room_.polygon);
        const Vec2 c(rng_.Uniform(box.min.x(), box.max.x()), rng_.Uniform(box.min.y(), box.max.y()));
        p.info.center.x() = c.x();
        p.info.center.y() = c.y();
        const double jitter = (spec.name == "armchair" || spec.name == "plant") ? rng_.Uniform(-0.4, 0.4) : 0.0;
        p.info.yaw = rng_.Int(0, 3) * (M_PI / 2) + jitter;
        p.footprint = Footprint(p.info);
        const double margin = half_wall + (spec.name == "dining table" || spec.name == "kitchen island" ? 0.75 : 0.3);
        if (Fits(p, p.flat ? half_wall + 0.3 : margin, nullptr)) return Commit(std::move(p));
      }
    }
  }

  // Places `count` objects of `spec` relative to `parent`.
  void PlaceGroup(const CategorySpec& spec, const Placed& parent, int count) {
    const double half_wall = options_.wall_half_thickness_m;
    const Vec2 pc(parent.info.center.x(), parent.info.center.y());
    const Vec2 px(std::cos(parent.info.yaw), std::sin(parent.info.yaw));  // parent's local x
    const Vec2 py(-px.y(), px.x());                                       // parent's local y (towards its back)
    const Eigen::Vector3d& ps = parent.info.size;
    std::vector<Placed> candidates;
    auto make = [&](const Vec2& c, double yaw, double z_base) {
      Placed p;
      p.info = Draw(spec);
      p.info.center = Eigen::Vector3d(c.x(), c.y(), z_base + p.info.size.z() / 2);
      p.info.yaw = yaw;
      p.footprint = Footprint(p.info);
      return p;
    };
    if (spec.placement == Placement::kOnTop) {
      Placed p = make(pc, parent.info.yaw, parent.info.center.z() + ps.z() / 2);
      p.info.size.x() = std::min(p.info.size.x(), ps.x());
      p.footprint = Footprint(p.info);
      Commit(std::move(p));  // stands on its parent: no footprint checks
      return;
    }
    if (spec.name == "nightstand") {
      for (int side : {-1, 1}) {
        if (count-- <= 0) break;
        Placed probe = make(pc, parent.info.yaw, z_floor_);
        const double along = ps.x() / 2 + probe.info.size.x() / 2 + 0.05;
        const double back = ps.y() / 2 - probe.info.size.y() / 2;  // flush with the wall like the bed
        probe.info.center.x() = pc.x() + side * px.x() * along + py.x() * back;
        probe.info.center.y() = pc.y() + side * px.y() * along + py.y() * back;
        probe.footprint = Footprint(probe.info);
        if (Fits(probe, half_wall, nullptr)) Commit(std::move(probe));
      }
      return;
    }
    if (spec.name == "office chair" || spec.name == "coffee table") {
      Placed probe = make(pc, parent.info.yaw + (spec.name == "office chair" ? M_PI : 0.0), z_floor_);
      const double gap = spec.name == "office chair" ? -0.15 : 0.45;
      const double front = -(ps.y() / 2 + probe.info.size.y() / 2 + gap);
      probe.info.center.x() = pc.x() + py.x() * front;
      probe.info.center.y() = pc.y() + py.y() * front;
      probe.footprint = Footprint(probe.info);
      if (Fits(probe, half_wall, spec.name == "office chair" ? &parent : nullptr)) Commit(std::move(probe));
      return;
    }
    // Chairs around a table, stools along an island: slots on both long sides.
    const int per_side = std::max(1, static_cast<int>(ps.x() / 0.6));
    std::vector<std::pair<Vec2, double>> slots;
    for (int side : {-1, 1}) {
      for (int k = 0; k < per_side; ++k) {
        const double along = (k + 0.5) / per_side * ps.x() - ps.x() / 2;
        const double out = side * (ps.y() / 2 + 0.1);
        const Vec2 c = pc + px * along + py * out;
        // The chair's back points away from the table.
        slots.emplace_back(c, YawForBack(py * side));
      }
    }
    if (spec.name == "stool") slots.resize(slots.size() / 2);
    for (size_t i = 0; i < slots.size() && count > 0; ++i) {
      Placed probe = make(slots[i].first, slots[i].second, z_floor_);
      // Push the chair out by half its depth so only its front tucks under.
      const Vec2 back(std::cos(probe.info.yaw + M_PI / 2), std::sin(probe.info.yaw + M_PI / 2));
      probe.info.center.x() += back.x() * probe.info.size.y() * 0.3;
      probe.info.center.y() += back.y() * probe.info.size.y() * 0.3;
      probe.footprint = Footprint(probe.info);
      if (Fits(probe, half_wall, &parent)) {
        Commit(std::move(probe));
        --count;
      }
    }
  }

  const BuildingLayout& layout_;
  const RoomInfo& room_;
  const FurnishOptions& options_;
  Rng& rng_;
  double z_floor_ = 0;
  double perimeter_ = 0;
  std::vector<OrientedRect> keep_out_;
  std::vector<OrientedRect> window_keep_out_;
  std::vector<Placed> placed_;
};

}  // namespace

void FurnishRooms(BuildingLayout& layout, const FurnishOptions& options, Rng& rng) {
  options.Check();
  std::set<int> furnished;
  int next_id = 1;
  for (const ObjectInfo& o : layout.objects) {
    furnished.insert(o.room);
    next_id = std::max(next_id, o.id + 1);
  }
  for (const RoomInfo& room : layout.rooms) {
    if (furnished.count(room.id)) continue;
    RoomFurnisher furnisher(layout, room, options, rng);
    for (Placed& p : furnisher.Run()) {
      p.info.id = next_id++;
      layout.objects.push_back(p.info);
    }
  }
}

}  // namespace openplace::synth
