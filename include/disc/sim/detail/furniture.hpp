// Procedural models of the object classes: each a few boxes, vertical cylinders and spheres in a
// local frame (footprint centred on the origin, standing on z = 0, back towards +y), with the
// support surfaces that small objects may be put on.
#pragma once

#include <disc/sim/classes.hpp>
#include <disc/sim/detail/random.hpp>
#include <disc/sim/scene_types.hpp>

#include <utility>
#include <vector>

namespace disc::sim::detail {

struct part {
  shape kind = shape::box;
  aabb<float> b;
};

/// A horizontal rectangle at height z with free space `clearance` above it.
struct support_surface {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0, z = 0, clearance = 0;
};

struct model {
  std::vector<part> parts;
  std::vector<support_surface> surfaces;

  void box(float x0, float y0, float z0, float x1, float y1, float z1) {
    parts.push_back({shape::box, {{x0, y0, z0}, {x1, y1, z1}}});
  }
  void cylinder(float cx, float cy, float r, float z0, float z1) {
    parts.push_back({shape::cylinder, {{cx - r, cy - r, z0}, {cx + r, cy + r, z1}}});
  }
  void sphere(float cx, float cy, float cz, float r) {
    parts.push_back({shape::sphere, {{cx - r, cy - r, cz - r}, {cx + r, cy + r, cz + r}}});
  }
  void top_surface(float hw, float hd, float z, float clearance) {
    surfaces.push_back({-hw, -hd, hw, hd, z, clearance});
  }
};

/// A top of half sizes (hw, hd) at height h, thickness t, on four square legs of side s.
inline void table_like(model& m, float hw, float hd, float h, float t, float s, bool round_legs) {
  m.box(-hw, -hd, h - t, hw, hd, h);
  for (int i = 0; i < 4; ++i) {
    const float x = (i & 1) ? hw - 0.03f - s : -hw + 0.03f;
    const float y = (i & 2) ? hd - 0.03f - s : -hd + 0.03f;
    if (round_legs) {
      m.cylinder(x + s / 2, y + s / 2, s / 2, 0, h - t);
    } else {
      m.box(x, y, 0, x + s, y + s, h - t);
    }
  }
  m.top_surface(hw - 0.02f, hd - 0.02f, h, 0.6f);
}

/// A seat base, a back at +y and two arms (sofas and armchairs).
inline void sofa_like(model& m, float hw, float hd) {
  const float back = 0.2f, arm = 0.18f;
  m.box(-hw + arm, -hd, 0, hw - arm, hd - back, 0.42f);
  m.box(-hw, hd - back, 0, hw, hd, 0.85f);
  m.box(-hw, -hd, 0, -hw + arm, hd - back, 0.62f);
  m.box(hw - arm, -hd, 0, hw, hd - back, 0.62f);
}

inline void furniture(model& m, std::uint32_t c, rng& r) {
  namespace k = class_id;
  switch (c) {
    case k::table:
      table_like(m, r.uniform(0.5f, 0.9f), r.uniform(0.35f, 0.5f), r.uniform(0.72f, 0.78f), 0.04f,
                 0.05f, false);
      break;
    case k::coffee_table:
      table_like(m, r.uniform(0.45f, 0.6f), r.uniform(0.25f, 0.35f), 0.42f, 0.03f, 0.05f, true);
      break;
    case k::chair: {
      const float h = 0.45f, hw = 0.22f;
      m.box(-hw, -hw, h - 0.04f, hw, hw, h);
      for (int i = 0; i < 4; ++i) {
        const float x = (i & 1) ? hw - 0.04f : -hw, y = (i & 2) ? hw - 0.04f : -hw;
        m.box(x, y, 0, x + 0.04f, y + 0.04f, h - 0.04f);
      }
      m.box(-hw, hw - 0.04f, h, hw, hw, r.uniform(0.85f, 0.95f));
      break;
    }
    case k::sofa:
      sofa_like(m, r.uniform(0.8f, 1.1f), 0.43f);
      break;
    case k::armchair:
      sofa_like(m, 0.43f, 0.43f);
      break;
    case k::bed: {
      const float hw = r.uniform(0.7f, 0.9f), hd = 1.0f;
      m.box(-hw, -hd, 0, hw, hd - 0.06f, 0.3f);
      m.box(-hw + 0.03f, -hd + 0.03f, 0.3f, hw - 0.03f, hd - 0.09f, 0.5f);
      m.box(-hw, hd - 0.06f, 0, hw, hd, 1.0f);
      break;
    }
    case k::nightstand:
      m.box(-0.23f, -0.2f, 0, 0.23f, 0.2f, 0.55f);
      m.top_surface(0.21f, 0.18f, 0.55f, 0.5f);
      break;
    case k::cabinet: {
      const float hw = r.uniform(0.4f, 0.6f), h = r.uniform(0.8f, 1.0f);
      m.box(-hw, -0.23f, 0, hw, 0.23f, h);
      m.top_surface(hw - 0.02f, 0.21f, h, 0.5f);
      break;
    }
    case k::wardrobe:
      m.box(-r.uniform(0.5f, 0.8f), -0.3f, 0, r.uniform(0.5f, 0.8f), 0.3f, 2.0f);
      break;
    case k::bookshelf: {
      const float hw = r.uniform(0.4f, 0.6f), hd = 0.17f, h = r.uniform(1.6f, 2.0f), t = 0.02f;
      m.box(-hw, -hd, 0, -hw + t, hd, h);
      m.box(hw - t, -hd, 0, hw, hd, h);
      m.box(-hw + t, hd - 0.01f, 0, hw - t, hd, h);
      const int boards = 5;
      for (int i = 0; i < boards; ++i) {
        const float z = h * static_cast<float>(i) / (boards - 1);
        const float z0 = i == boards - 1 ? h - t : z, z1 = i == 0 ? t : z0 + t;
        m.box(-hw + t, -hd, i == 0 ? 0.0f : z0, hw - t, hd - 0.01f, z1);
        const float gap = i == boards - 1 ? 0.5f : h / (boards - 1) - 2 * t - 0.01f;
        m.surfaces.push_back({-hw + t + 0.01f, -hd + 0.01f, hw - t - 0.01f, hd - 0.02f, z1, gap});
      }
      break;
    }
    case k::desk: {
      const float hw = r.uniform(0.6f, 0.8f), hd = 0.35f, h = 0.75f;
      m.box(-hw, -hd, h - 0.03f, hw, hd, h);
      m.box(-hw, -hd, 0, -hw + 0.03f, hd, h - 0.03f);
      m.box(hw - 0.03f, -hd, 0, hw, hd, h - 0.03f);
      m.top_surface(hw - 0.02f, hd - 0.02f, h, 0.6f);
      break;
    }
    case k::stool:
      m.cylinder(0, 0, 0.15f, 0, 0.02f);
      m.cylinder(0, 0, 0.03f, 0.02f, 0.42f);
      m.cylinder(0, 0, 0.18f, 0.42f, 0.47f);
      break;
    case k::bench: {
      const float hw = r.uniform(0.6f, 0.8f);
      m.box(-hw, -0.2f, 0.41f, hw, 0.2f, 0.45f);
      m.box(-hw + 0.05f, -0.18f, 0, -hw + 0.09f, 0.18f, 0.41f);
      m.box(hw - 0.09f, -0.18f, 0, hw - 0.05f, 0.18f, 0.41f);
      break;
    }
    case k::floor_lamp:
      m.cylinder(0, 0, 0.15f, 0, 0.03f);
      m.cylinder(0, 0, 0.015f, 0.03f, 1.45f);
      m.cylinder(0, 0, 0.2f, 1.45f, 1.75f);
      break;
    case k::plant: {
      const float pr = r.uniform(0.13f, 0.2f), ph = r.uniform(0.3f, 0.4f),
                  fr = r.uniform(0.25f, 0.33f);
      m.cylinder(0, 0, pr, 0, ph);
      m.sphere(0, 0, ph + fr * 0.8f, fr);
      break;
    }
    case k::tv: {
      const float hw = r.uniform(0.5f, 0.65f);
      m.box(-0.6f, -0.2f, 0, 0.6f, 0.2f, 0.5f);
      m.box(-hw, 0.05f, 0.5f, hw, 0.11f, 0.5f + r.uniform(0.6f, 0.75f));
      break;
    }
    case k::box: {
      const float s = r.uniform(0.15f, 0.3f);
      m.box(-s, -s * 0.8f, 0, s, s * 0.8f, 2 * s * r.uniform(0.6f, 1.0f));
      break;
    }
    case k::trash_bin:
      m.cylinder(0, 0, 0.15f, 0, r.uniform(0.3f, 0.4f));
      break;
    case k::ball: {
      const float br = r.uniform(0.11f, 0.15f);
      m.sphere(0, 0, br, br);
      break;
    }
    case k::refrigerator:
      m.box(-0.35f, -0.35f, 0, 0.35f, 0.35f, 1.8f);
      break;
    case k::washing_machine:
      m.box(-0.3f, -0.3f, 0, 0.3f, 0.3f, 0.85f);
      m.top_surface(0.28f, 0.28f, 0.85f, 0.5f);
      break;
    case k::radiator: {
      const float hw = r.uniform(0.4f, 0.6f);
      m.box(-hw, -0.05f, 0.12f, hw, 0.05f, 0.7f);
      m.box(-hw + 0.05f, -0.04f, 0, -hw + 0.09f, 0.04f, 0.12f);
      m.box(hw - 0.09f, -0.04f, 0, hw - 0.05f, 0.04f, 0.12f);
      break;
    }
    default:
      break;
  }
}

inline void small_object(model& m, std::uint32_t c, rng& r) {
  namespace k = class_id;
  switch (c) {
    case k::monitor:
      m.box(-0.1f, -0.08f, 0, 0.1f, 0.08f, 0.02f);
      m.box(-0.02f, 0.0f, 0.02f, 0.02f, 0.03f, 0.12f);
      m.box(-0.26f, 0.03f, 0.12f, 0.26f, 0.06f, 0.44f);
      break;
    case k::laptop:
      m.box(-0.17f, -0.12f, 0, 0.17f, 0.11f, 0.02f);
      m.box(-0.17f, 0.11f, 0, 0.17f, 0.12f, 0.23f);
      break;
    case k::book: {
      const float w = r.uniform(0.02f, 0.03f), d = r.uniform(0.07f, 0.1f),
                  h = r.uniform(0.2f, 0.28f);
      m.box(-w, -d, 0, w, d, h);
      break;
    }
    case k::bottle:
      m.cylinder(0, 0, 0.035f, 0, 0.2f);
      m.cylinder(0, 0, 0.013f, 0.2f, 0.28f);
      break;
    case k::cup:
      m.cylinder(0, 0, 0.04f, 0, 0.1f);
      break;
    case k::vase:
      m.cylinder(0, 0, 0.07f, 0, 0.15f);
      m.cylinder(0, 0, 0.035f, 0.15f, 0.28f);
      break;
    case k::bowl:
      m.cylinder(0, 0, 0.09f, 0, 0.06f);
      break;
    case k::speaker:
      m.box(-0.08f, -0.08f, 0, 0.08f, 0.08f, 0.25f);
      break;
    case k::globe:
      m.cylinder(0, 0, 0.08f, 0, 0.02f);
      m.cylinder(0, 0, 0.01f, 0.02f, 0.1f);
      m.sphere(0, 0, 0.23f, 0.13f);
      break;
    case k::table_lamp:
      m.cylinder(0, 0, 0.07f, 0, 0.02f);
      m.cylinder(0, 0, 0.01f, 0.02f, 0.25f);
      m.cylinder(0, 0, 0.12f, 0.25f, 0.42f);
      break;
    default:
      break;
  }
}

/// The model of class `c` (an object class) with random proportions from `r`.
inline model make_model(std::uint32_t c, rng& r) {
  model m;
  if (classes[c].where == placement::surface) {
    small_object(m, c, r);
  } else {
    furniture(m, c, r);
  }
  return m;
}

/// Rotates a local box by quarter turns (k * 90 degrees about z) and translates it.
inline aabb<float> place_box(const aabb<float>& b, int quarter, vec3f at) {
  float x0 = b.min.x, y0 = b.min.y, x1 = b.max.x, y1 = b.max.y;
  for (int i = 0; i < quarter; ++i) {  // (x, y) -> (-y, x)
    const float nx0 = -y1, nx1 = -y0, ny0 = x0, ny1 = x1;
    x0 = nx0, x1 = nx1, y0 = ny0, y1 = ny1;
  }
  return {{x0 + at.x, y0 + at.y, b.min.z + at.z}, {x1 + at.x, y1 + at.y, b.max.z + at.z}};
}

}  // namespace disc::sim::detail
