// The settings, per-frame input and statistics of disc::mapper.
#pragma once

#include <disc/features/patch_grid.hpp>
#include <disc/features/view_quality.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/geometry/frame.hpp>
#include <disc/map/detail/associate.hpp>
#include <disc/map/frontend.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace disc {

/// Every threshold of the mapper. Defaults and their sources are in docs/api/map.md: the front
/// end and the final filters follow ConceptGraphs and BBQ (../shared/notes/peer-protocols.md),
/// the quality score the paper.
struct mapper_config {
  frontend_config frontend{};     ///< filters, stride, DBSCAN, voxel size (0.025 m)
  view_quality_config quality{};  ///< Q = S_size * S_angle * S_sem * S_dist (paper)
  /// Segments with fewer voxels are not integrated (counted in frame_stats).
  std::uint32_t min_segment_voxels = 5;
  /// Broad phase: instance boxes grown by this many metres find the candidates of a segment.
  float candidate_margin = 0.05f;
  /// A segment joins an instance when shared voxels / the smaller set >= assoc_overlap and the
  /// DINO cosine >= assoc_dino (BBQ's association gate: 0.5).
  float assoc_overlap = 0.25f;
  float assoc_dino = 0.5f;
  /// Two instances (or two segments) merge on the spot at merge_overlap and merge_dino.
  float merge_overlap = 0.5f;
  float merge_dino = 0.5f;
  /// finalize(): merge where shared / the larger set >= final_overlap (BBQ: 0.3 both ways) and
  /// the DINO cosine >= final_dino; then drop instances below min_voxels or min_observations
  /// (ConceptGraphs and BBQ: 3 detections).
  float final_overlap = 0.3f;
  float final_dino = 0.5f;
  std::uint32_t min_voxels = 10;
  std::uint32_t min_observations = 3;
  /// finalize(), before the drops: an instance observed at least min_voxel_hits times loses its
  /// voxels that fewer than min_voxel_hits of its observations contained (noise and voxels bled
  /// in at mask edges, which thicken it); 1 keeps every voxel. Must be >= 1.
  std::uint16_t min_voxel_hits = 1;
  /// Time every stage (synchronising the stream between stages).
  bool time_stages = true;

  [[nodiscard]] detail::association_rule rule() const {
    return {assoc_overlap, assoc_dino, merge_overlap, merge_dino, false};
  }
};

/// Checks every setting; throws disc::error naming the first bad one.
inline void validate(const mapper_config& c) {
  constexpr const char* where = "disc::mapper_config";
  auto ratio = [&](float v, const char* name) {
    require(v >= 0.0f && v <= 1.0f, where,
            std::string(name) + " must lie in [0, 1], got " + std::to_string(v));
  };
  auto cosine = [&](float v, const char* name) {
    require(v >= -1.0f && v <= 1.0f, where,
            std::string(name) + " must lie in [-1, 1], got " + std::to_string(v));
  };
  require(std::isfinite(c.frontend.voxel_size) && c.frontend.voxel_size > 0, where,
          "frontend.voxel_size must be positive and finite");
  require(std::isfinite(c.candidate_margin) && c.candidate_margin >= 0, where,
          "candidate_margin must be >= 0 and finite");
  ratio(c.assoc_overlap, "assoc_overlap");
  ratio(c.merge_overlap, "merge_overlap");
  ratio(c.final_overlap, "final_overlap");
  cosine(c.assoc_dino, "assoc_dino");
  cosine(c.merge_dino, "merge_dino");
  cosine(c.final_dino, "final_dino");
  require(c.frontend.stride >= 1, where, "frontend.stride must be >= 1");
  require(c.min_voxel_hits >= 1, where, "min_voxel_hits must be >= 1");
  // The front end's own settings too, so that a bad one fails here and not on every frame.
  require(std::isfinite(c.frontend.dbscan_eps) && c.frontend.dbscan_eps > 0, where,
          "frontend.dbscan_eps must be positive and finite, got "
              + std::to_string(c.frontend.dbscan_eps));
  require(c.frontend.dbscan_min_points >= 1, where, "frontend.dbscan_min_points must be >= 1");
  require(c.frontend.min_keep_fraction >= 0.0 && c.frontend.min_keep_fraction <= 1.0, where,
          "frontend.min_keep_fraction must lie in [0, 1]");
  require(!std::isnan(c.frontend.filter.min_confidence), where,
          "frontend.filter.min_confidence must not be NaN");
  require(c.frontend.filter.max_bbox_ratio >= 0.0 && c.frontend.filter.max_aspect_ratio >= 0.0,
          where, "frontend.filter.max_bbox_ratio and max_aspect_ratio must be >= 0 (not NaN)");
}

/// One RGB-D frame with the caller's model outputs, as views in the policy's memory: depth,
/// camera, camera-to-world pose, masks (+ confidences), a DINO patch grid and a CLIP patch grid
/// with its global embedding, both covering the camera's image; optionally the colour image.
template <feature_scalar T = float>
struct frame_input {
  pinhole_camera camera;
  depth_view depth;
  Eigen::Matrix4f camera_to_world = Eigen::Matrix4f::Identity();
  frame_masks masks;
  patch_grid<T> dino;
  patch_grid<T> clip;
  /// RGB bytes, row-major, width * height * 3, or empty: the instances' colours stay unchanged.
  view<const std::uint8_t> colour{};
};

/// Milliseconds per stage of one integrate (0 when config.time_stages is off).
struct stage_times {
  double frontend_ms = 0, features_ms = 0, broad_phase_ms = 0, overlap_ms = 0, update_ms = 0;
  [[nodiscard]] double total_ms() const {
    return frontend_ms + features_ms + broad_phase_ms + overlap_ms + update_ms;
  }
};

/// What one integrate did.
struct frame_stats {
  std::size_t masks = 0;              ///< masks given
  std::size_t segments_kept = 0;      ///< masks that passed the filters
  std::size_t segments_used = 0;      ///< segments integrated (enough voxels after DBSCAN)
  std::size_t active = 0;             ///< instances in the broad phase's active set
  std::size_t overlapping_pairs = 0;  ///< node pairs sharing voxels
  std::size_t unions = 0;             ///< pairs that passed the overlap and DINO gates
  std::size_t associated = 0;         ///< segments that joined an existing instance
  std::size_t new_instances = 0;      ///< instances created
  std::size_t merged = 0;             ///< instances merged into another
  std::size_t instances = 0;          ///< alive instances after the frame
  std::size_t voxels = 0;             ///< voxels of all alive instances after the frame
  stage_times time;
};

/// What finalize did.
struct finalize_stats {
  std::size_t merged = 0;         ///< instances merged into another
  std::size_t pruned_voxels = 0;  ///< voxels removed by the min_voxel_hits filter
  std::size_t dropped = 0;        ///< instances dropped by the size and observation filters
  std::size_t instances = 0;      ///< alive instances after
};

}  // namespace disc
