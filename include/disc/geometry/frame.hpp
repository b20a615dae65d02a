// The per-frame inputs of the geometry front end: a depth image and instance masks, as views over
// caller memory on either backend (nothing is copied).
#pragma once

#include <disc/core/detail/accessible.hpp>
#include <disc/core/error.hpp>
#include <disc/core/view.hpp>
#include <disc/geometry/camera.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

namespace disc {

/// A row-major depth image over caller memory: float metres, or uint16 values with
/// metres = value / scale (6553.5 for Replica, 1000 for millimetres). A pixel is valid when its
/// depth is finite, positive and in [min_depth, max_depth]; uint16 values 0 and `invalid_value`
/// (when non-zero, e.g. 65535 in 7-Scenes) are invalid. Build one with depth_view::metres or
/// depth_view::scaled.
struct depth_view {
  view<const float> f32;            ///< float metres, or empty
  view<const std::uint16_t> u16;    ///< scaled integers, or empty
  float scale = 1;                  ///< u16 only: values per metre
  std::uint16_t invalid_value = 0;  ///< u16 only: a non-zero value marking invalid pixels
  float min_depth = 0;              ///< valid range, metres (inclusive)
  float max_depth = std::numeric_limits<float>::infinity();  ///< valid range, metres (inclusive)
  int width = 0;                                             ///< columns
  int height = 0;                                            ///< rows

  /// A float depth image in metres.
  static depth_view metres(view<const float> d, int width, int height, float min_depth = 0,
                           float max_depth = std::numeric_limits<float>::infinity()) {
    depth_view out;
    out.f32 = d;
    out.width = width;
    out.height = height;
    out.min_depth = min_depth;
    out.max_depth = max_depth;
    return out;
  }
  /// A uint16 depth image, metres = value / scale.
  static depth_view scaled(view<const std::uint16_t> d, int width, int height, float scale,
                           std::uint16_t invalid_value = 0, float min_depth = 0,
                           float max_depth = std::numeric_limits<float>::infinity()) {
    depth_view out;
    out.u16 = d;
    out.width = width;
    out.height = height;
    out.scale = scale;
    out.invalid_value = invalid_value;
    out.min_depth = min_depth;
    out.max_depth = max_depth;
    return out;
  }

  /// The depth of pixel i (row-major) in metres, or 0 when the pixel is invalid.
  DISC_HD float at(std::size_t i) const {
    float z;
    if (!u16.empty()) {
      const std::uint16_t raw = u16[i];
      if (raw == 0 || (invalid_value != 0 && raw == invalid_value)) return 0.0f;
      z = static_cast<float>(raw) / scale;
    } else {
      z = f32[i];
    }
    const bool ok = z > 0.0f && z >= min_depth && z <= max_depth && std::isfinite(z);
    return ok ? z : 0.0f;
  }
  /// The depth at column u, row v (unchecked), 0 when invalid.
  DISC_HD float at(int u, int v) const {
    return at(static_cast<std::size_t>(v) * static_cast<std::size_t>(width)
              + static_cast<std::size_t>(u));
  }
  /// width * height.
  DISC_HD std::size_t pixel_count() const {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
};

/// The instance masks of one frame over caller memory: either an instance label image (one int32
/// per pixel, 0 = none, k > 0 = mask k - 1; labels outside [0, count] are an error) or a stack of
/// `count` binary masks (uint8, mask-major count x H x W, nonzero = inside; masks may overlap),
/// with an optional confidence per mask (empty = every mask has confidence 1).
struct frame_masks {
  view<const std::int32_t> labels;  ///< H * W labels, or empty
  view<const std::uint8_t> binary;  ///< count * H * W bytes, or empty
  view<const float> confidence;     ///< count values, or empty
  std::uint32_t count = 0;          ///< number of masks
  int width = 0;                    ///< columns
  int height = 0;                   ///< rows

  /// Masks from an instance label image with labels in [0, count].
  static frame_masks from_labels(view<const std::int32_t> labels, std::uint32_t count, int width,
                                 int height, view<const float> confidence = {}) {
    return {labels, {}, confidence, count, width, height};
  }
  /// Masks from a stack of `count` binary masks.
  static frame_masks from_binary(view<const std::uint8_t> binary, std::uint32_t count, int width,
                                 int height, view<const float> confidence = {}) {
    return {{}, binary, confidence, count, width, height};
  }
  /// Whether the masks come from a label image.
  DISC_HD bool is_label_image() const { return !labels.empty() || binary.empty(); }
  /// width * height.
  DISC_HD std::size_t pixel_count() const {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  /// The number of (mask, pixel) elements a pass visits: H * W, or count * H * W for a stack.
  DISC_HD std::size_t element_count() const {
    return is_label_image() ? pixel_count() : pixel_count() * count;
  }
  /// The mask of element e (see element_count), or -1 when the element is in no mask; `pixel`
  /// receives its pixel index.
  DISC_HD std::int64_t mask_of(std::size_t e, std::size_t& pixel) const {
    if (is_label_image()) {
      pixel = e;
      const std::int32_t l = labels[e];
      return (l > 0 && static_cast<std::uint32_t>(l) <= count) ? l - 1 : -1;
    }
    const std::size_t hw = pixel_count();
    pixel = e % hw;
    return binary[e] != 0 ? static_cast<std::int64_t>(e / hw) : -1;
  }
};

namespace detail {

inline std::string size_text(int w, int h) {
  return std::to_string(w) + " x " + std::to_string(h);
}

/// Checks a depth view against the camera and the policy (sizes, scale, range, memory).
template <execution_policy P>
void validate_depth(const P& policy, const pinhole_camera& cam, const depth_view& d,
                    std::string_view where) {
  require(d.f32.empty() != d.u16.empty(), where,
          "depth must hold exactly one of float metres or uint16 values");
  require(d.width == cam.width && d.height == cam.height, where,
          "depth is " + size_text(d.width, d.height) + " but the camera is "
              + size_text(cam.width, cam.height));
  const std::size_t n = d.f32.empty() ? d.u16.size() : d.f32.size();
  require(n == cam.pixel_count(), where,
          "depth has " + std::to_string(n) + " values but the image has "
              + std::to_string(cam.pixel_count()) + " pixels");
  require(d.u16.empty() || (std::isfinite(d.scale) && d.scale > 0), where,
          "depth scale must be positive and finite, got " + std::to_string(d.scale));
  require(!std::isnan(d.min_depth) && !std::isnan(d.max_depth) && d.min_depth <= d.max_depth, where,
          "depth range [min_depth, max_depth] is empty or NaN");
  require_accessible(policy, d.f32, where, "depth");
  require_accessible(policy, d.u16, where, "depth");
}

/// Checks masks against the camera and the policy (sizes, confidence count, memory).
template <execution_policy P>
void validate_masks(const P& policy, const pinhole_camera& cam, const frame_masks& m,
                    std::string_view where) {
  require(m.labels.empty() || m.binary.empty(), where,
          "masks must be a label image or a binary stack, not both");
  require(m.width == cam.width && m.height == cam.height, where,
          "masks are " + size_text(m.width, m.height) + " but the camera is "
              + size_text(cam.width, cam.height));
  if (m.is_label_image()) {
    require(m.labels.size() == cam.pixel_count(), where,
            "labels has " + std::to_string(m.labels.size()) + " values but the image has "
                + std::to_string(cam.pixel_count()) + " pixels");
  } else {
    require(m.binary.size() == cam.pixel_count() * m.count, where,
            "binary masks have " + std::to_string(m.binary.size()) + " bytes but "
                + std::to_string(m.count) + " masks of " + size_text(m.width, m.height) + " need "
                + std::to_string(cam.pixel_count() * m.count));
  }
  require(m.confidence.empty() || m.confidence.size() == m.count, where,
          "confidence has " + std::to_string(m.confidence.size()) + " values but there are "
              + std::to_string(m.count) + " masks");
  require(m.count < (1u << 31), where, "at most 2^31 - 1 masks");
  require_accessible(policy, m.labels, where, "labels");
  require_accessible(policy, m.binary, where, "binary masks");
  require_accessible(policy, m.confidence, where, "confidence");
}

}  // namespace detail
}  // namespace disc
