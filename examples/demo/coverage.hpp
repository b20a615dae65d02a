// Observed coverage of scene instances (issue 8, item 6), on the host: each primitive's surface
// is sampled on a grid of about one sample per voxel-size square; samples inside or on another
// primitive (a table leg's foot on the floor, a shelf's back against the wall) can never be
// seen and are left out; an instance's coverage is the fraction of its remaining samples whose
// voxel (or a voxel the sample touches within a tenth of a voxel, so a surface on a voxel
// boundary counts on either side) it was observed in. Area-weighted, and against the whole
// exposed surface, so faces no camera pose of the trajectory can see (tops above the sensor,
// the underside of a table) count as unobserved: a conservative figure.
#pragma once

#include "truth.hpp"

#include <disc/sim/scene_types.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace disc_demo {

namespace detail {

/// True when p lies inside or on primitive q (grown by eps).
inline bool inside(const disc::sim::primitive& q, disc::vec3f p, float eps) {
  const auto& b = q.bounds;
  if (p.x < b.min.x - eps || p.x > b.max.x + eps || p.y < b.min.y - eps || p.y > b.max.y + eps
      || p.z < b.min.z - eps || p.z > b.max.z + eps)
    return false;
  const float cx = 0.5f * (b.min.x + b.max.x), cy = 0.5f * (b.min.y + b.max.y),
              r = 0.5f * (b.max.x - b.min.x) + eps;
  if (q.kind == disc::sim::shape::cylinder)
    return (p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy) <= r * r;
  if (q.kind == disc::sim::shape::sphere) {
    const float cz = 0.5f * (b.min.z + b.max.z);
    return (p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy) + (p.z - cz) * (p.z - cz) <= r * r;
  }
  return true;
}

/// Samples of the surface of primitive q, about one per h x h of area, passed to emit(point).
template <class Emit>
void sample_surface(const disc::sim::primitive& q, float h, Emit&& emit) {
  const auto& b = q.bounds;
  const float ex[3] = {b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z};
  const float lo[3] = {b.min.x, b.min.y, b.min.z};
  const auto steps = [&](float len) {
    return std::max(1, static_cast<int>(std::ceil(len / h)));
  };
  using disc::sim::shape;
  if (q.kind == shape::box) {
    for (int a = 0; a < 3; ++a) {  // the two faces normal to axis a
      const int u = (a + 1) % 3, v = (a + 2) % 3, nu = steps(ex[u]), nv = steps(ex[v]);
      for (int side = 0; side < 2; ++side)
        for (int i = 0; i < nu; ++i)
          for (int j = 0; j < nv; ++j) {
            float p[3];
            p[a] = lo[a] + (side ? ex[a] : 0.0f);
            p[u] = lo[u] + (static_cast<float>(i) + 0.5f) * ex[u] / static_cast<float>(nu);
            p[v] = lo[v] + (static_cast<float>(j) + 0.5f) * ex[v] / static_cast<float>(nv);
            emit(disc::vec3f{p[0], p[1], p[2]});
          }
    }
    return;
  }
  const float r = 0.5f * ex[0], cx = lo[0] + r, cy = lo[1] + r;
  if (q.kind == shape::cylinder) {
    const int around = steps(2.0f * std::numbers::pi_v<float> * r), up = steps(ex[2]);
    for (int i = 0; i < around; ++i) {
      const float t = 2.0f * std::numbers::pi_v<float> * (static_cast<float>(i) + 0.5f)
                      / static_cast<float>(around);
      for (int j = 0; j < up; ++j)
        emit(disc::vec3f{cx + r * std::cos(t), cy + r * std::sin(t),
                         lo[2] + (static_cast<float>(j) + 0.5f) * ex[2] / static_cast<float>(up)});
    }
    const int n = steps(2.0f * r);  // the two discs, on a square grid clipped to the circle
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const float x = lo[0] + (static_cast<float>(i) + 0.5f) * ex[0] / static_cast<float>(n),
                      y = lo[1] + (static_cast<float>(j) + 0.5f) * ex[1] / static_cast<float>(n);
          if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r)
            emit(disc::vec3f{x, y, lo[2] + (side ? ex[2] : 0.0f)});
        }
    return;
  }
  // Sphere: a Fibonacci lattice, equal area per sample.
  const float cz = lo[2] + r;
  const int n =
      std::max(1, static_cast<int>(std::ceil(4.0f * std::numbers::pi_v<float> * r * r / (h * h))));
  const float golden = std::numbers::pi_v<float> * (3.0f - std::sqrt(5.0f));
  for (int i = 0; i < n; ++i) {
    const float z = 1.0f - 2.0f * (static_cast<float>(i) + 0.5f) / static_cast<float>(n);
    const float rho = std::sqrt(std::max(0.0f, 1.0f - z * z)), t = golden * static_cast<float>(i);
    emit(disc::vec3f{cx + r * rho * std::cos(t), cy + r * rho * std::sin(t), cz + r * z});
  }
}

/// True when instance `id` was observed in the voxel of p or of p moved by +-tol on one axis.
inline bool observed_at(const voxel_coder& coder, const std::vector<std::uint64_t>& codes,
                        disc::vec3f p, float tol, std::uint32_t id) {
  const disc::vec3f probes[7] = {p,
                                 {p.x - tol, p.y, p.z},
                                 {p.x + tol, p.y, p.z},
                                 {p.x, p.y - tol, p.z},
                                 {p.x, p.y + tol, p.z},
                                 {p.x, p.y, p.z - tol},
                                 {p.x, p.y, p.z + tol}};
  std::uint64_t last = voxel_coder::invalid;
  for (const auto& q : probes) {
    disc::voxel_key k;
    if (disc::voxel_of(q, coder.voxel_size, k) != disc::voxel_status::ok) continue;
    const std::uint64_t v = coder.index(k);
    if (v == voxel_coder::invalid || v == last) continue;
    last = v;
    if (std::binary_search(codes.begin(), codes.end(), coder.code(v, id))) return true;
  }
  return false;
}

}  // namespace detail

/// Observed coverage per instance id (index = id; 0 for instances without primitives).
inline std::vector<double> observed_coverage(const disc::sim::scene& s, const voxel_coder& coder,
                                             const std::vector<std::uint64_t>& codes) {
  const auto& prims = s.primitives;
  const float h = coder.voxel_size, eps = 1e-4f;
  // Candidate occluders per primitive: those whose bounds touch its own (sorted sweep on x).
  std::vector<std::uint32_t> order(prims.size());
  for (std::uint32_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return prims[a].bounds.min.x < prims[b].bounds.min.x;
  });
  std::vector<std::uint64_t> seen(coder.radix, 0), total(coder.radix, 0);
  std::vector<std::uint32_t> near;
  for (std::uint32_t i = 0; i < prims.size(); ++i) {
    const auto box = disc::inflate(prims[i].bounds, eps);
    near.clear();
    for (std::uint32_t j : order) {
      if (prims[j].bounds.min.x > box.max.x) break;
      if (j != i && disc::intersects(box, prims[j].bounds)) near.push_back(j);
    }
    const std::uint32_t id = prims[i].instance;
    detail::sample_surface(prims[i], h, [&](disc::vec3f p) {
      for (std::uint32_t j : near)
        if (detail::inside(prims[j], p, eps)) return;
      ++total[id];
      seen[id] += detail::observed_at(coder, codes, p, 0.1f * h, id);
    });
  }
  std::vector<double> out(coder.radix, 0.0);
  for (std::size_t id = 0; id < out.size(); ++id)
    out[id] = total[id] ? static_cast<double>(seen[id]) / static_cast<double>(total[id]) : 0.0;
  return out;
}

}  // namespace disc_demo
