// Ray-primitive intersection for the renderer, in arithmetic rounded exactly as written (no fused
// multiply-adds on the device), so the host and CUDA backends produce bit-identical images.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/vec.hpp>
#include <disc/sim/scene_types.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

namespace disc::sim::detail {

DISC_HD inline float mul(float a, float b) {
#if defined(__CUDA_ARCH__)
  return __fmul_rn(a, b);
#else
  return a * b;
#endif
}
DISC_HD inline float add(float a, float b) {
#if defined(__CUDA_ARCH__)
  return __fadd_rn(a, b);
#else
  return a + b;
#endif
}
DISC_HD inline float sub(float a, float b) {
#if defined(__CUDA_ARCH__)
  return __fsub_rn(a, b);
#else
  return a - b;
#endif
}
DISC_HD inline float div(float a, float b) {
#if defined(__CUDA_ARCH__)
  return __fdiv_rn(a, b);
#else
  return a / b;
#endif
}
DISC_HD inline float sqrt_rn(float a) {
#if defined(__CUDA_ARCH__)
  return __fsqrt_rn(a);
#else
  return std::sqrt(a);
#endif
}
DISC_HD inline float dot3(vec3f a, vec3f b) {
  return add(add(mul(a.x, b.x), mul(a.y, b.y)), mul(a.z, b.z));
}
DISC_HD inline vec3f sub3(vec3f a, vec3f b) {
  return {sub(a.x, b.x), sub(a.y, b.y), sub(a.z, b.z)};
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
  return {o, d, {div(1.0f, d.x), div(1.0f, d.y), div(1.0f, d.z)}};
}

/// Clips [t0, t1] to the slab [lo, hi] of one axis; false when the interval becomes empty.
DISC_HD inline bool clip_axis(float o, float d, float inv, float lo, float hi, float& t0,
                              float& t1) {
  if (d == 0.0f) return o >= lo && o <= hi;
  float a = mul(sub(lo, o), inv), b = mul(sub(hi, o), inv);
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
  const float cx = mul(0.5f, add(lo.x, hi.x)), cy = mul(0.5f, add(lo.y, hi.y));
  const float rad = mul(0.5f, sub(hi.x, lo.x)), rr = mul(rad, rad);
  const float ox = sub(r.o.x, cx), oy = sub(r.o.y, cy);
  float best = no_hit;
  const float a = add(mul(r.d.x, r.d.x), mul(r.d.y, r.d.y));
  if (a > 0.0f) {
    // Closest approach in the xy plane first: far better conditioned than b^2 - ac.
    const float tc = div(-add(mul(ox, r.d.x), mul(oy, r.d.y)), a);
    const float lx = add(ox, mul(tc, r.d.x)), ly = add(oy, mul(tc, r.d.y));
    const float h = sub(rr, add(mul(lx, lx), mul(ly, ly)));
    if (h >= 0.0f) {
      const float t = sub(tc, sqrt_rn(div(h, a)));
      const float z = add(r.o.z, mul(t, r.d.z));
      if (t > 0.0f && z >= lo.z && z <= hi.z) best = t;
    }
  }
  if (r.d.z != 0.0f) {
    const bool above = r.o.z > hi.z && r.d.z < 0.0f, below = r.o.z < lo.z && r.d.z > 0.0f;
    if (above || below) {
      const float t = div(sub(above ? hi.z : lo.z, r.o.z), r.d.z);
      const float px = add(ox, mul(t, r.d.x)), py = add(oy, mul(t, r.d.y));
      if (t > 0.0f && t < best && add(mul(px, px), mul(py, py)) <= rr) best = t;
    }
  }
  return best;
}

/// The first t > 0 on the sphere inscribed in [lo, hi], or no_hit.
DISC_HD inline float hit_sphere(const ray& r, vec3f lo, vec3f hi) {
  const vec3f c{mul(0.5f, add(lo.x, hi.x)), mul(0.5f, add(lo.y, hi.y)), mul(0.5f, add(lo.z, hi.z))};
  const float rad = mul(0.5f, sub(hi.x, lo.x));
  const vec3f oc = sub3(r.o, c);
  const float a = dot3(r.d, r.d);
  const float tc = div(-dot3(oc, r.d), a);
  const vec3f l{add(oc.x, mul(tc, r.d.x)), add(oc.y, mul(tc, r.d.y)), add(oc.z, mul(tc, r.d.z))};
  const float h = sub(mul(rad, rad), dot3(l, l));
  if (h < 0.0f) return no_hit;
  const float t = sub(tc, sqrt_rn(div(h, a)));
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
