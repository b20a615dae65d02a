// Object placement: per room, objects of weighted random classes on the floor, against walls and
// on support surfaces, retried with the seeded generator until no primitive of the new object
// overlaps another object's primitive (positive-volume overlap of bounds), its footprint stays in
// the room and out of the reserved zones, and the room's anchors stay mutually reachable.
#pragma once

#include <disc/sim/detail/furniture.hpp>
#include <disc/sim/detail/structure.hpp>

#include <vector>

namespace disc::sim::detail {

/// True when the interiors of two boxes intersect (touching boxes do not interpenetrate).
inline bool interpenetrate(const aabb<float>& a, const aabb<float>& b) {
  return a.min.x < b.max.x && b.min.x < a.max.x && a.min.y < b.max.y && b.min.y < a.max.y
         && a.min.z < b.max.z && b.min.z < a.max.z;
}

inline std::uint32_t pick_class(placement kind, rng& r) {
  float total = 0;
  for (const auto& c : classes)
    if (c.where == kind) total += c.weight;
  float x = r.uniform(0, total);
  std::uint32_t last = 0;
  for (std::uint32_t id = 0; id < class_count; ++id) {
    if (classes[id].where != kind) continue;
    last = id;
    if ((x -= classes[id].weight) < 0) return id;
  }
  return last;
}

class room_placer {
 public:
  room_placer(scene& s, std::uint32_t room, const room_plan& plan)
      : s_(s), room_(room), plan_(plan) {
    const auto& in = s.rooms[room].interior;
    const rect area{in.min.x, in.min.y, in.max.x, in.max.y};
    walk_ = occupancy_grid(area, 0.1f);
    walk_.set(area.inflated(-walk_radius), true);
    for (const rect& b : plan.blocked)
      walk_.set(b.inflated(walk_radius), false);
  }

  /// Tries to place one object of a random kind; returns whether one was placed.
  bool place_one(rng& r) {
    const bool on_surface = !surfaces_.empty() && r.chance(0.4f);
    const placement kind =
        on_surface ? placement::surface : (r.chance(0.45f) ? placement::wall : placement::floor);
    for (int attempt = 0; attempt < 60; ++attempt) {
      const std::uint32_t c = pick_class(kind, r);
      const model m = make_model(c, r);
      const int quarter = static_cast<int>(r.below(4));
      std::vector<part> parts;
      const bool ok = kind == placement::surface ? try_surface(m, quarter, r, parts)
                                                 : try_floor(m, kind, quarter, r, parts);
      if (!ok) continue;
      commit(c, m, quarter, parts);
      return true;
    }
    return false;
  }

 private:
  static aabb<float> bounds_of(const std::vector<part>& parts) {
    aabb<float> b = aabb<float>::empty();
    for (const auto& p : parts)
      b = merge(b, p.b);
    return b;
  }
  std::vector<part> transformed(const model& m, int quarter, vec3f at) const {
    std::vector<part> out;
    for (const auto& p : m.parts)
      out.push_back({p.kind, place_box(p.b, quarter, at)});
    return out;
  }
  bool clear_of_objects(const std::vector<part>& parts, float margin) const {
    for (const auto& p : parts) {
      aabb<float> q = p.b;
      q.min.x -= margin, q.min.y -= margin, q.max.x += margin, q.max.y += margin;
      for (const auto& o : placed_)
        if (interpenetrate(q, o)) return false;
    }
    return true;
  }

  bool try_floor(const model& m, placement kind, int quarter, rng& r, std::vector<part>& parts) {
    const auto& in = s_.rooms[room_].interior;
    const aabb<float> local = place_box(bounds_of(m.parts), quarter, {0, 0, 0});
    const float gap = 0.02f;
    const float lx = in.min.x + gap - local.min.x, hx = in.max.x - gap - local.max.x;
    const float ly = in.min.y + gap - local.min.y, hy = in.max.y - gap - local.max.y;
    if (hx < lx || hy < ly) return false;
    vec3f at{r.uniform(lx, hx), r.uniform(ly, hy), in.min.z};
    if (kind == placement::wall) {  // back (+y before the turn) against the wall it faces
      if (quarter == 0) at.y = hy;
      if (quarter == 1) at.x = lx;
      if (quarter == 2) at.y = ly;
      if (quarter == 3) at.x = hx;
    }
    parts = transformed(m, quarter, at);
    at_ = at;
    const rect fp = footprint(bounds_of(parts));
    for (const rect& z : plan_.reserved)
      if (overlaps(fp, z)) return false;
    if (!clear_of_objects(parts, 0.03f)) return false;
    occupancy_grid trial = walk_;
    trial.set(fp.inflated(walk_radius), false);
    return trial.connected(plan_.anchors);
  }

  bool try_surface(const model& m, int quarter, rng& r, std::vector<part>& parts) {
    const support_surface& sf = surfaces_[r.below(static_cast<std::uint32_t>(surfaces_.size()))];
    const aabb<float> local = place_box(bounds_of(m.parts), quarter, {0, 0, 0});
    if (local.max.z > sf.clearance) return false;
    const float lx = sf.x0 - local.min.x, hx = sf.x1 - local.max.x;
    const float ly = sf.y0 - local.min.y, hy = sf.y1 - local.max.y;
    if (hx < lx || hy < ly) return false;
    at_ = {r.uniform(lx, hx), r.uniform(ly, hy), sf.z};
    parts = transformed(m, quarter, at_);
    return clear_of_objects(parts, 0.0f);
  }

  void commit(std::uint32_t c, const model& m, int quarter, const std::vector<part>& parts) {
    scene_builder b{s_};
    b.begin(c, room_);
    for (const auto& p : parts) {
      b.add(p.kind, p.b);
      placed_.push_back(p.b);
    }
    for (const auto& sf : m.surfaces) {
      const aabb<float> w = place_box({{sf.x0, sf.y0, sf.z}, {sf.x1, sf.y1, sf.z}}, quarter, at_);
      surfaces_.push_back({w.min.x, w.min.y, w.max.x, w.max.y, w.min.z, sf.clearance});
    }
    if (classes[c].where != placement::surface)
      walk_.set(footprint(bounds_of(parts)).inflated(walk_radius), false);
  }

  scene& s_;
  std::uint32_t room_;
  const room_plan& plan_;
  occupancy_grid walk_;
  std::vector<aabb<float>> placed_;
  std::vector<support_surface> surfaces_;  ///< world frame
  vec3f at_{};                             ///< the translation of the last tried placement
};

}  // namespace disc::sim::detail
