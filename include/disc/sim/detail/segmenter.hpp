// The passes of the simulated segmenter (see disc/sim/models.hpp): per-instance statistics and a
// random touching neighbour, per-instance decisions (miss, merge, split), per-pixel slots,
// compaction of the surviving slots into masks, and boundary erosion or dilation. Every random
// choice hashes (seed, frame, instance or slot), and every reduction is an integer atomic, so
// the result does not depend on the order of work and both backends agree exactly.
#pragma once

#include <disc/core/atomic.hpp>
#include <disc/core/config.hpp>
#include <disc/sim/classes.hpp>
#include <disc/sim/detail/intersect.hpp>
#include <disc/sim/detail/random.hpp>

#include <cstdint>

namespace disc::sim::detail {

inline constexpr std::uint32_t no_slot = 0xffffffffu;
inline constexpr std::uint32_t slots_per_instance = 4;  ///< up to three split parts

struct segment_params {
  std::uint64_t seed = 0, frame = 0;
  std::uint32_t split_px = 0, merge_px = 0, min_area = 0;
  float split_probability = 0, merge_probability = 0, miss_probability = 0;
  float morph_probability = 0;
  int morph_radius = 1;
  bool segment_structure = true;
  float confidence = 0.95f, confidence_spread = 0.05f;
};

struct instance_stats {
  std::uint32_t area = 0, u_min = 0xffffffffu, v_min = 0xffffffffu, u_max = 0, v_max = 0;
  std::uint64_t neighbour = 0;  ///< (hash << 32) | id of a touching instance; max over contacts
};

struct instance_decision {
  std::uint32_t target = 0;  ///< itself, the instance it merges into, or 0 when dropped
  std::uint32_t parts = 1;   ///< 1, 2 or 3
  std::uint32_t dir = 0;     ///< split direction, an index into split_dirs
};

/// Integer directions, so part assignment is exact arithmetic on both backends.
DISC_HD inline void split_dir(std::uint32_t k, int& dx, int& dy) {
  const int xs[8] = {1, 0, 1, 1, 2, 1, 2, 1}, ys[8] = {0, 1, 1, -1, 1, 2, -1, -2};
  dx = xs[k & 7];
  dy = ys[k & 7];
}

DISC_HD inline void touch(instance_stats* st, std::uint64_t seed, std::uint64_t frame,
                          std::uint32_t a, std::uint32_t b) {
  const std::uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
  const std::uint64_t h = hash4(seed, frame, lo, hi) & 0xffffffff00000000ull;
  atomic_fetch_max(st[a].neighbour, h | b);
  atomic_fetch_max(st[b].neighbour, h | a);
}

/// Pass 1, per pixel: area, box and touching neighbours (right and lower pixel).
DISC_HD inline void gather_stats(const std::uint32_t* inst, std::size_t i, int w, int h,
                                 instance_stats* st, std::uint64_t seed, std::uint64_t frame) {
  const std::uint32_t a = inst[i];
  if (a == 0) return;
  const auto u = static_cast<std::uint32_t>(i % static_cast<std::size_t>(w));
  const auto v = static_cast<std::uint32_t>(i / static_cast<std::size_t>(w));
  atomic_fetch_add(st[a].area, 1u);
  atomic_fetch_min(st[a].u_min, u);
  atomic_fetch_min(st[a].v_min, v);
  atomic_fetch_max(st[a].u_max, u);
  atomic_fetch_max(st[a].v_max, v);
  if (u + 1 < static_cast<std::uint32_t>(w) && inst[i + 1] != 0 && inst[i + 1] != a)
    touch(st, seed, frame, a, inst[i + 1]);
  if (v + 1 < static_cast<std::uint32_t>(h)) {
    const std::uint32_t b = inst[i + static_cast<std::size_t>(w)];
    if (b != 0 && b != a) touch(st, seed, frame, a, b);
  }
}

/// Pass 2, per instance.
DISC_HD inline instance_decision decide(std::uint32_t a, const instance_stats* st,
                                        const std::uint32_t* class_of, const segment_params& p) {
  instance_decision d;
  const instance_stats& s = st[a];
  if (a == 0 || s.area == 0) return d;
  if (!p.segment_structure && is_structural(class_of[a])) return d;
  if (unit_float(hash4(p.seed, p.frame, a, 11)) < p.miss_probability) return d;
  d.target = a;
  const std::uint32_t b = static_cast<std::uint32_t>(s.neighbour & 0xffffffffu);
  if (s.area < p.merge_px && s.neighbour != 0 && st[b].area >= p.merge_px
      && unit_float(hash4(p.seed, p.frame, a, 12)) < p.merge_probability) {
    d.target = b;  // merges only into instances that do not merge themselves: no chains
    return d;
  }
  const std::uint64_t hs = hash4(p.seed, p.frame, a, 13);
  if (s.area >= p.split_px && unit_float(hs) < p.split_probability) {
    d.parts = 2 + static_cast<std::uint32_t>((hs >> 8) & 1);
    d.dir = static_cast<std::uint32_t>((hs >> 16) & 7);
  }
  return d;
}

/// Pass 3, per pixel: the slot (instance * 4 + part) of the pixel's mask, or no_slot.
DISC_HD inline std::uint32_t slot_of(const std::uint32_t* inst, std::size_t i, int w,
                                     const instance_stats* st, const instance_decision* dec) {
  const std::uint32_t a = inst[i];
  if (a == 0) return no_slot;
  const instance_decision& d = dec[a];
  if (d.target == 0) return no_slot;
  if (d.target != a)
    return dec[d.target].target == d.target ? d.target * slots_per_instance : no_slot;
  if (d.parts == 1) return a * slots_per_instance;
  const instance_stats& s = st[a];
  int dx, dy;
  split_dir(d.dir, dx, dy);
  const auto u = static_cast<std::int64_t>(i % static_cast<std::size_t>(w));
  const auto v = static_cast<std::int64_t>(i / static_cast<std::size_t>(w));
  const std::int64_t proj = dx * (2 * u - s.u_min - s.u_max) + dy * (2 * v - s.v_min - s.v_max);
  const std::int64_t ext = (dx < 0 ? -dx : dx) * (std::int64_t{s.u_max} - s.u_min)
                           + (dy < 0 ? -dy : dy) * (std::int64_t{s.v_max} - s.v_min);
  std::int64_t part = (proj + ext) * d.parts / (2 * ext + 1);
  part = part < 0 ? 0 : (part >= d.parts ? d.parts - 1 : part);
  return a * slots_per_instance + static_cast<std::uint32_t>(part);
}

/// Pass 5, per kept slot: the mask's confidence (lower for split parts and small masks).
DISC_HD inline float slot_confidence(std::uint32_t slot, std::uint32_t area, bool split,
                                     const segment_params& p) {
  float c = p.confidence;
  if (split) c = sub_rn(c, 0.15f);
  if (area < 4 * p.min_area) c = sub_rn(c, 0.2f);
  const float jitter = sub_rn(mul_rn(2.0f, unit_float(hash4(p.seed, p.frame, slot, 21))), 1.0f);
  c = add_rn(c, mul_rn(p.confidence_spread, jitter));
  return c < 0.05f ? 0.05f : (c > 1.0f ? 1.0f : c);
}

/// Morphology of one mask: 0 none, 1 erode, 2 dilate.
DISC_HD inline std::uint32_t morph_mode(std::uint32_t slot, const segment_params& p) {
  const float u = unit_float(hash4(p.seed, p.frame, slot, 22));
  return u < mul_rn(0.5f, p.morph_probability) ? 1u : (u < p.morph_probability ? 2u : 0u);
}

/// Pass 7, per pixel: erosion empties boundary pixels of eroding masks; a dilating mask takes
/// the pixels within the radius of it (the lowest such mask wins) unless they are in a dilating
/// mask themselves.
DISC_HD inline std::int32_t morph_pixel(const std::int32_t* pre, std::size_t i, int w, int h,
                                        const std::uint8_t* mode, int radius) {
  const std::int32_t l = pre[i];
  const int u = static_cast<int>(i % static_cast<std::size_t>(w)),
            v = static_cast<int>(i / static_cast<std::size_t>(w));
  const std::uint8_t own = l > 0 ? mode[l - 1] : 0;
  bool boundary = false;
  std::int32_t grow = 0;
  for (int dv = -radius; dv <= radius; ++dv)
    for (int du = -radius; du <= radius; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
      const std::int32_t m = pre[static_cast<std::size_t>(vv) * static_cast<std::size_t>(w)
                                 + static_cast<std::size_t>(uu)];
      if (m == l) continue;
      boundary = true;
      if (m > 0 && mode[m - 1] == 2 && (grow == 0 || m < grow)) grow = m;
    }
  if (own == 2) return l;
  if (grow != 0) return grow;
  if (own == 1 && boundary) return 0;
  return l;
}

}  // namespace disc::sim::detail
