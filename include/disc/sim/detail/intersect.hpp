// Ray-primitive intersection for the renderer, in arithmetic rounded exactly as written (no fused
// multiply-adds on the device), so the host and CUDA backends produce bit-identical images.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/exact_arithmetic.hpp>
#include <disc/core/vec.hpp>
#include <disc/sim/scene_types.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

namespace disc::sim::detail {

using disc::detail::add_rn;
using disc::detail::div_rn;
using disc::detail::mul_rn;
using disc::detail::sqrt_rn;
using disc::detail::sub_rn;

DISC_HD inline float dot3(vec3f a, vec3f b) {
  return add_rn(add_rn(mul_rn(a.x, b.x), mul_rn(a.y, b.y)), mul_rn(a.z, b.z));
}
DISC_HD inline vec3f sub3(vec3f a, vec3f b) {
  return {sub_rn(a.x, b.x), sub_rn(a.y, b.y), sub_rn(a.z, b.z)};
}
DISC_HD inline float fmin_(float a, float b) {
  return b < a ? b : a;
}
DISC_HD inline float fmax_(float a, float b) {
  return a < b ? b : a;
}

/// A ray o + t d; `inv` holds 1 / d per axis (unused where d is 0).
struct ray {
  vec3f o, d, inv;
};

DISC_HD inline ray make_ray(vec3f o, vec3f d) {
  return {o, d, {div_rn(1.0f, d.x), div_rn(1.0f, d.y), div_rn(1.0f, d.z)}};
}

/// Clips [t0, t1] to the slab [lo, hi] of one axis; false when the interval becomes empty.
DISC_HD inline bool clip_axis(float o, float d, float inv, float lo, float hi, float& t0,
                              float& t1) {
  if (d == 0.0f) return o >= lo && o <= hi;
  float a = mul_rn(sub_rn(lo, o), inv), b = mul_rn(sub_rn(hi, o), inv);
  if (a > b) {
    const float tmp = a;
    a = b;
    b = tmp;
  }
  t0 = fmax_(t0, a);
  t1 = fmin_(t1, b);
  return t0 <= t1;
}

/// Whether the ray meets box b at some t in [t0, t1]; t0 becomes the entry parameter.
DISC_HD inline bool clip_box(const ray& r, vec3f lo, vec3f hi, float& t0, float& t1) {
  return clip_axis(r.o.x, r.d.x, r.inv.x, lo.x, hi.x, t0, t1)
         && clip_axis(r.o.y, r.d.y, r.inv.y, lo.y, hi.y, t0, t1)
         && clip_axis(r.o.z, r.d.z, r.inv.z, lo.z, hi.z, t0, t1);
}

inline constexpr float no_hit = std::numeric_limits<float>::infinity();

/// The entry parameter t > 0 of the ray into a box, or no_hit (a ray starting inside misses).
DISC_HD inline float hit_box(const ray& r, vec3f lo, vec3f hi) {
  float t0 = -no_hit, t1 = no_hit;
  if (!clip_box(r, lo, hi, t0, t1)) return no_hit;
  return t0 > 0.0f ? t0 : no_hit;
}

/// The first t > 0 on a vertical cylinder inscribed in [lo, hi] (side or caps), or no_hit.
DISC_HD inline float hit_cylinder(const ray& r, vec3f lo, vec3f hi) {
  const float cx = mul_rn(0.5f, add_rn(lo.x, hi.x)), cy = mul_rn(0.5f, add_rn(lo.y, hi.y));
  const float rad = mul_rn(0.5f, sub_rn(hi.x, lo.x)), rr = mul_rn(rad, rad);
  const float ox = sub_rn(r.o.x, cx), oy = sub_rn(r.o.y, cy);
  float best = no_hit;
  const float a = add_rn(mul_rn(r.d.x, r.d.x), mul_rn(r.d.y, r.d.y));
  if (a > 0.0f) {
    // Closest approach in the xy plane first: far better conditioned than b^2 - ac.
    const float tc = div_rn(-add_rn(mul_rn(ox, r.d.x), mul_rn(oy, r.d.y)), a);
    const float lx = add_rn(ox, mul_rn(tc, r.d.x)), ly = add_rn(oy, mul_rn(tc, r.d.y));
    const float h = sub_rn(rr, add_rn(mul_rn(lx, lx), mul_rn(ly, ly)));
    if (h >= 0.0f) {
      const float t = sub_rn(tc, sqrt_rn(div_rn(h, a)));
      const float z = add_rn(r.o.z, mul_rn(t, r.d.z));
      if (t > 0.0f && z >= lo.z && z <= hi.z) best = t;
    }
  }
  if (r.d.z != 0.0f) {
    const bool above = r.o.z > hi.z && r.d.z < 0.0f, below = r.o.z < lo.z && r.d.z > 0.0f;
    if (above || below) {
      const float t = div_rn(sub_rn(above ? hi.z : lo.z, r.o.z), r.d.z);
      const float px = add_rn(ox, mul_rn(t, r.d.x)), py = add_rn(oy, mul_rn(t, r.d.y));
      if (t > 0.0f && t < best && add_rn(mul_rn(px, px), mul_rn(py, py)) <= rr) best = t;
    }
  }
  return best;
}

/// The first t > 0 on the sphere inscribed in [lo, hi], or no_hit.
DISC_HD inline float hit_sphere(const ray& r, vec3f lo, vec3f hi) {
  const vec3f c{mul_rn(0.5f, add_rn(lo.x, hi.x)), mul_rn(0.5f, add_rn(lo.y, hi.y)),
                mul_rn(0.5f, add_rn(lo.z, hi.z))};
  const float rad = mul_rn(0.5f, sub_rn(hi.x, lo.x));
  const vec3f oc = sub3(r.o, c);
  const float a = dot3(r.d, r.d);
  const float tc = div_rn(-dot3(oc, r.d), a);
  const vec3f l{add_rn(oc.x, mul_rn(tc, r.d.x)), add_rn(oc.y, mul_rn(tc, r.d.y)),
                add_rn(oc.z, mul_rn(tc, r.d.z))};
  const float h = sub_rn(mul_rn(rad, rad), dot3(l, l));
  if (h < 0.0f) return no_hit;
  const float t = sub_rn(tc, sqrt_rn(div_rn(h, a)));
  return t > 0.0f ? t : no_hit;
}

DISC_HD inline float hit_primitive(const ray& r, shape kind, vec3f lo, vec3f hi) {
  switch (kind) {
    case shape::cylinder:
      return hit_cylinder(r, lo, hi);
    case shape::sphere:
      return hit_sphere(r, lo, hi);
    default:
      return hit_box(r, lo, hi);
  }
}

}  // namespace disc::sim::detail
