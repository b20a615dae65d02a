// The voxels of a primitive's exposed surface (coverage's full voxel model) and the voxel a
// rendered ray hits, defined together so that every hit lands in the model:
// - a box face owns the voxels floor(c / s) of its points c (the face's own coordinate on its
//   axis, exact; the other two over the face's closed extent), and a box hit is snapped onto the
//   face the ray entered and clamped to the box, so its voxel is one of that face's;
// - a cylinder or sphere owns the voxels whose cell comes within `surface_eps` of its surface;
//   a hit, off the exact surface by rounding only, falls in one of them.
// A voxel's piece of a surface that lies inside or on another single primitive (grown by
// surface_eps) can never be seen (a foot on the floor, a back against a wall) and is left out.
#pragma once

#include <disc/core/config.hpp>
#include <disc/sim/detail/bvh.hpp>
#include <disc/sim/voxel_codes.hpp>

#include <cmath>
#include <cstdint>

namespace disc::sim::detail {

inline constexpr float surface_eps = 1e-4f;

/// A primitive in scene order, for the model's enumeration.
struct surface_primitive {
  vec3f lo, hi;
  std::uint32_t instance = 0, index = 0, kind = 0;
};

DISC_HD inline float axis_of(vec3f v, int a) {
  return a == 0 ? v.x : (a == 1 ? v.y : v.z);
}
DISC_HD inline void set_axis(vec3f& v, int a, float x) {
  (a == 0 ? v.x : (a == 1 ? v.y : v.z)) = x;
}
DISC_HD inline float clampf(float x, float lo, float hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}
/// The voxel coordinate of c: floor(c / s), as disc::voxel_of computes it.
DISC_HD inline std::int64_t cell_of(float c, float s) {
  return static_cast<std::int64_t>(std::floor(c / s));
}
/// Voxels floor(lo / s) .. floor(hi / s) on one axis.
DISC_HD inline std::uint64_t cell_count(float lo, float hi, float s) {
  return static_cast<std::uint64_t>(cell_of(hi, s) - cell_of(lo, s) + 1);
}

/// The candidate voxels of a box face (axis a, side 0: min, 1: max): the face's cell rectangle.
struct face_cells {
  int a, u, v;
  float c;  ///< the face's coordinate on axis a
  std::uint64_t nu, nv;
};
DISC_HD inline face_cells face_of(const surface_primitive& p, int face, float s) {
  const int a = face / 2, u = (a + 1) % 3, v = (a + 2) % 3;
  return {a,
          u,
          v,
          axis_of(face % 2 ? p.hi : p.lo, a),
          cell_count(axis_of(p.lo, u), axis_of(p.hi, u), s),
          cell_count(axis_of(p.lo, v), axis_of(p.hi, v), s)};
}
/// The centre of [lo, hi], rounded as written (no fused multiply-adds on the device), like every
/// distance test here, so that both backends keep exactly the same voxels.
DISC_HD inline vec3f centre_rn(vec3f lo, vec3f hi) {
  return {mul_rn(0.5f, add_rn(lo.x, hi.x)), mul_rn(0.5f, add_rn(lo.y, hi.y)),
          mul_rn(0.5f, add_rn(lo.z, hi.z))};
}
DISC_HD inline vec3f grown(vec3f v, float e) {
  return {v.x + e, v.y + e, v.z + e};
}

/// Candidate voxels of primitive p: its six faces' rectangles (box), or every voxel of its
/// bounds grown by surface_eps (cylinder, sphere).
DISC_HD inline std::uint64_t candidate_count(const surface_primitive& p, float s) {
  if (static_cast<shape>(p.kind) != shape::box) {
    const vec3f lo = grown(p.lo, -surface_eps), hi = grown(p.hi, surface_eps);
    return cell_count(lo.x, hi.x, s) * cell_count(lo.y, hi.y, s) * cell_count(lo.z, hi.z, s);
  }
  std::uint64_t n = 0;
  for (int f = 0; f < 6; ++f) {
    const face_cells fc = face_of(p, f, s);
    n += fc.nu * fc.nv;
  }
  return n;
}

/// Whether the closed box [lo, hi] lies inside or on primitive q grown by surface_eps.
DISC_HD inline bool contains(const render_primitive& q, vec3f lo, vec3f hi) {
  const float e = surface_eps;
  if (lo.x < q.lo.x - e || lo.y < q.lo.y - e || lo.z < q.lo.z - e || hi.x > q.hi.x + e
      || hi.y > q.hi.y + e || hi.z > q.hi.z + e)
    return false;
  const auto kind = static_cast<shape>(q.kind);
  if (kind == shape::box) return true;
  const vec3f c = centre_rn(q.lo, q.hi);
  const float r = add_rn(mul_rn(0.5f, sub_rn(q.hi.x, q.lo.x)), e);
  for (int k = 0; k < 8; ++k) {  // a convex solid holds a box when it holds its corners
    const float dx = sub_rn(k & 1 ? hi.x : lo.x, c.x), dy = sub_rn(k & 2 ? hi.y : lo.y, c.y),
                dz = kind == shape::sphere ? sub_rn(k & 4 ? hi.z : lo.z, c.z) : 0.0f;
    if (dot3({dx, dy, dz}, {dx, dy, dz}) > mul_rn(r, r)) return false;
  }
  return true;
}

/// Whether some primitive other than scene index `self` holds the box [lo, hi] (BVH descent
/// through the nodes whose box holds it).
DISC_HD inline bool hidden(vec3f lo, vec3f hi, std::uint32_t self, const bvh_node* nodes,
                           const render_primitive* prims) {
  const float e = surface_eps;
  std::uint32_t stack[stack_size];
  int sp = 0;
  std::uint32_t node = 0;
  for (;;) {
    const bvh_node& n = nodes[node];
    for (int c = 0; c < 2; ++c) {
      const std::uint32_t ch = n.child[c];
      if (ch == no_child || lo.x < n.lo[c].x - e || lo.y < n.lo[c].y - e || lo.z < n.lo[c].z - e
          || hi.x > n.hi[c].x + e || hi.y > n.hi[c].y + e || hi.z > n.hi[c].z + e)
        continue;
      if (!(ch & leaf_flag)) {
        stack[sp++] = ch;
        continue;
      }
      const std::uint32_t first = (ch & ~leaf_flag) >> 3, count = (ch & 7u) + 1;
      for (std::uint32_t k = first; k < first + count; ++k)
        if (prims[k].index != self && contains(prims[k], lo, hi)) return true;
    }
    if (sp == 0) return false;
    node = stack[--sp];
  }
}

/// The closed cell of voxel k clamped into [lo, hi] (degenerate on an axis it lies beyond).
DISC_HD inline void clamped_cell(const std::int64_t k[3], float s, vec3f lo, vec3f hi, vec3f& a,
                                 vec3f& b) {
  for (int ax = 0; ax < 3; ++ax) {
    const float l = axis_of(lo, ax), h = axis_of(hi, ax), c = static_cast<float>(k[ax]) * s;
    set_axis(a, ax, clampf(c, l, h));
    set_axis(b, ax, clampf(static_cast<float>(k[ax] + 1) * s, l, h));
  }
}

/// Distances from c to the nearest and farthest points of the closed cell of k, over the first
/// `dims` axes (2: the xy footprint).
DISC_HD inline void cell_distances(const std::int64_t k[3], float s, vec3f c, int dims, float& dmin,
                                   float& dmax) {
  float n2 = 0, f2 = 0;
  for (int ax = 0; ax < dims; ++ax) {
    const float l = sub_rn(mul_rn(static_cast<float>(k[ax]), s), axis_of(c, ax)),
                h = sub_rn(mul_rn(static_cast<float>(k[ax] + 1), s), axis_of(c, ax));
    const float near = l > 0 ? l : (h < 0 ? -h : 0.0f), far = fmax_(std::abs(l), std::abs(h));
    n2 = add_rn(n2, mul_rn(near, near)), f2 = add_rn(f2, mul_rn(far, far));
  }
  dmin = sqrt_rn(n2), dmax = sqrt_rn(f2);
}

/// Candidate `j` of a cylinder or sphere: its code when the surface reaches the cell and some of
/// it there is exposed, else voxel_coder::invalid.
DISC_HD inline std::uint64_t curved_candidate(const surface_primitive& p, std::uint64_t j,
                                              const voxel_coder& coder, const bvh_node* nodes,
                                              const render_primitive* prims) {
  const float s = coder.voxel_size, e = surface_eps;
  const vec3f glo = grown(p.lo, -e), ghi = grown(p.hi, e);
  const std::uint64_t ny = cell_count(glo.y, ghi.y, s), nz = cell_count(glo.z, ghi.z, s);
  const std::int64_t k[3] = {cell_of(glo.x, s) + static_cast<std::int64_t>(j / nz / ny),
                             cell_of(glo.y, s) + static_cast<std::int64_t>(j / nz % ny),
                             cell_of(glo.z, s) + static_cast<std::int64_t>(j % nz)};
  const vec3f c = centre_rn(p.lo, p.hi);
  const float r = mul_rn(0.5f, sub_rn(p.hi.x, p.lo.x));
  const bool sphere = static_cast<shape>(p.kind) == shape::sphere;
  float dmin = 0, dmax = 0;
  cell_distances(k, s, c, sphere ? 3 : 2, dmin, dmax);
  vec3f a{}, b{};
  clamped_cell(k, s, p.lo, p.hi, a, b);
  bool visible = false;
  if (dmin <= add_rn(r, e)) {
    const float zlo = static_cast<float>(k[2]) * s, zhi = static_cast<float>(k[2] + 1) * s;
    const bool side = dmax >= sub_rn(r, e) && zhi >= p.lo.z - e && zlo <= p.hi.z + e;
    visible = side && !hidden(a, b, p.index, nodes, prims);
    for (int cap = 0; cap < 2 && !sphere && !visible; ++cap) {
      const float z = cap ? p.hi.z : p.lo.z;
      if (z < zlo - e || z > zhi + e) continue;
      visible = !hidden({a.x, a.y, z}, {b.x, b.y, z}, p.index, nodes, prims);
    }
  }
  const std::uint64_t v = coder.index(k[0], k[1], k[2]);
  return visible && v != voxel_coder::invalid ? coder.code(v, p.instance) : voxel_coder::invalid;
}

/// Candidate `j` of a box: the code of that cell of one of its faces when the face's piece in
/// the cell is exposed, else voxel_coder::invalid.
DISC_HD inline std::uint64_t box_candidate(const surface_primitive& p, std::uint64_t j,
                                           const voxel_coder& coder, const bvh_node* nodes,
                                           const render_primitive* prims) {
  const float s = coder.voxel_size;
  face_cells fc{};
  for (int f = 0; f < 6; ++f) {
    fc = face_of(p, f, s);
    if (j < fc.nu * fc.nv) break;
    j -= fc.nu * fc.nv;
  }
  std::int64_t k[3];
  k[fc.a] = cell_of(fc.c, s);
  k[fc.u] = cell_of(axis_of(p.lo, fc.u), s) + static_cast<std::int64_t>(j / fc.nv);
  k[fc.v] = cell_of(axis_of(p.lo, fc.v), s) + static_cast<std::int64_t>(j % fc.nv);
  vec3f a{}, b{};
  clamped_cell(k, s, p.lo, p.hi, a, b);
  set_axis(a, fc.a, fc.c);
  set_axis(b, fc.a, fc.c);
  const std::uint64_t v = coder.index(k[0], k[1], k[2]);
  if (v == voxel_coder::invalid || hidden(a, b, p.index, nodes, prims)) return voxel_coder::invalid;
  return coder.code(v, p.instance);
}

/// The point where ray r meets primitive p at t, on p's surface: for a box, snapped onto the
/// face the ray entered (the axis of the latest slab entry, computed as clip_box does); always
/// clamped into p's bounds.
DISC_HD inline vec3f surface_hit(const ray& r, float t, const render_primitive& p) {
  vec3f q{add_rn(r.o.x, mul_rn(t, r.d.x)), add_rn(r.o.y, mul_rn(t, r.d.y)),
          add_rn(r.o.z, mul_rn(t, r.d.z))};
  if (static_cast<shape>(p.kind) == shape::box) {
    int best = -1;
    float entry = -no_hit;
    for (int ax = 0; ax < 3; ++ax) {
      const float d = axis_of(r.d, ax), o = axis_of(r.o, ax), inv = axis_of(r.inv, ax);
      if (d == 0.0f) continue;
      const float lo = mul_rn(sub_rn(axis_of(p.lo, ax), o), inv),
                  hi = mul_rn(sub_rn(axis_of(p.hi, ax), o), inv);
      const float en = fmin_(lo, hi);
      if (en > entry) entry = en, best = ax;
    }
    if (best >= 0) set_axis(q, best, axis_of(axis_of(r.d, best) > 0 ? p.lo : p.hi, best));
  }
  for (int ax = 0; ax < 3; ++ax)
    set_axis(q, ax, clampf(axis_of(q, ax), axis_of(p.lo, ax), axis_of(p.hi, ax)));
  return q;
}

}  // namespace disc::sim::detail
