// Simulated models for synthetic scenes, so that a demo exercises every stage of the mapping
// pipeline without running a network: a SAM-like segmenter, CLIP-like and DINO-like patch grids
// and CLIP-like text embeddings, all derived from the renderer's ground truth.
//
// NOT CLIP, NOT DINO, NOT SAM. These are stochastic stand-ins with a known structure: every class
// has a random prototype direction, every instance a random offset from it; a patch feature is
// the pixel-weighted mix of the instances it covers plus per-view noise. Retrieval numbers
// measured with them say how the pipeline handles this structure, nothing about real models.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/accessible.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/patch_grid.hpp>
#include <disc/geometry/frame.hpp>
#include <disc/sim/detail/patch_model.hpp>
#include <disc/sim/detail/segmenter.hpp>
#include <disc/sim/scene_types.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace disc::sim {

/// The SAM-like segmenter's imperfections. Areas are fractions of the image.
struct segmenter_config {
  float split_area = 0.04f;         ///< instances at least this large may be split...
  float split_probability = 0.35f;  ///< ...into 2 or 3 parts along a random direction
  float merge_area = 0.003f;        ///< smaller instances may merge into a touching larger one
  float merge_probability = 0.5f;
  std::uint32_t min_area = 30;      ///< final masks below this many pixels are dropped
  float miss_probability = 0.03f;   ///< instances with no mask at all
  float morph_probability = 0.5f;   ///< masks whose boundary is eroded or dilated (half each)
  int morph_radius = 1;             ///< pixels, in [0, 3]
  bool segment_structure = true;    ///< walls, floors, ceilings and stairs get masks too
  float confidence = 0.92f;         ///< base; split parts -0.15, masks under 4 min_area -0.2
  float confidence_spread = 0.06f;  ///< uniform jitter
};

/// The CLIP-like and DINO-like embeddings.
struct feature_model_config {
  std::uint32_t clip_channels = 512, dino_channels = 384;
  /// CLIP patch grid: ViT-L/14 at 336 px on the short side of a 4:3 frame (448 x 336).
  std::uint32_t grid_rows = 24, grid_cols = 32;
  /// DINO patch grid: DINOv2 ViT-S/14 (the paper's dinov2_vits14_reg) at the frame's own
  /// resolution, 644 x 476 for 640 x 480. Finer than CLIP's: at CLIP's grid, a small object's
  /// DINO descriptor is mostly the surface it stands on.
  std::uint32_t dino_grid_rows = 34, dino_grid_cols = 46;
  float clip_instance_spread = 0.6f;  ///< instance offset norm relative to its class prototype
  float clip_view_noise = 0.25f;      ///< per-view patch noise norm (relative)
  float clip_bleed = 0.3f;            ///< mixing towards uniform in multi-instance patches
  float dino_class_share = 0.3f;      ///< class component of DINO instance directions
  float dino_view_noise = 0.15f;
  float text_noise = 0.5f;  ///< text embedding offset from the class prototype
};

struct model_config {
  std::uint64_t seed = 0;
  segmenter_config segmenter;
  feature_model_config features;
};

/// Masks of one frame: a label image (0 = none, k = mask k - 1) in memory space M.
template <memory_space M>
struct simulated_masks {
  buffer<std::int32_t, M> labels;            ///< H x W
  buffer<float, M> confidence;               ///< per mask
  buffer<std::uint32_t, M> source_instance;  ///< per mask: the scene instance it came from
  std::uint32_t count = 0;
  int width = 0, height = 0;
  /// The masks as the geometry front end takes them.
  [[nodiscard]] frame_masks masks() const {
    return frame_masks::from_labels(labels.view(), count, width, height, confidence.view());
  }
};

/// A patch grid and its global embedding in memory space M (unit vectors).
template <memory_space M>
struct simulated_grid {
  buffer<float, M> features;          ///< rows x cols x channels, channel fastest
  buffer<float, M> global_embedding;  ///< channels
  std::uint32_t rows = 0, cols = 0, channels = 0, image_rows = 0, image_cols = 0;
  [[nodiscard]] patch_grid<float> grid() const {
    return {features.view(), global_embedding.view(), rows, cols, channels, image_rows, image_cols};
  }
};

namespace detail {
/// Checks a frame's instance image: size, memory and ids up to `instances` (blocks).
template <execution_policy P>
void check_frame(const P& policy, view<const std::uint32_t> instance, int width, int height,
                 std::uint32_t instances, const char* where);
/// The mixed patch grid of a frame over an embedding table (instances + 1 rows).
template <execution_policy P>
simulated_grid<memory_space_t<P>> mix_grid(const P& policy, view<const std::uint32_t> instance,
                                           int width, int height, std::uint32_t instances,
                                           mix_params p, const float* table, const char* where);
}  // namespace detail

/// The simulated models of one scene, with their embedding tables in memory space M.
template <memory_space M>
class simulated_models {
 public:
  /// Builds the per-instance tables of `s`. Throws disc::error for zero channels or grid sizes,
  /// negative or NaN parameters, probabilities outside [0, 1] or a morph radius outside [0, 3].
  template <policy_for<M> P>
  simulated_models(const P& policy, const scene& s, const model_config& config = {});

  [[nodiscard]] const model_config& config() const { return config_; }
  [[nodiscard]] std::uint32_t instance_count() const { return instances_; }

  /// SAM-like masks of frame `frame` from its ground-truth instance image (render's `instance`).
  template <policy_for<M> P>
  simulated_masks<M> segment(const P& policy, view<const std::uint32_t> instance, int width,
                             int height, std::uint64_t frame) const;
  /// The CLIP-like patch grid and global embedding of a frame.
  template <policy_for<M> P>
  simulated_grid<M> clip(const P& policy, view<const std::uint32_t> instance, int width, int height,
                         std::uint64_t frame) const {
    const auto& f = config_.features;
    return detail::mix_grid(policy, instance, width, height, instances_,
                            {config_.seed ^ (41ull << 48),
                             frame,
                             f.clip_channels,
                             f.clip_view_noise,
                             f.clip_bleed,
                             {f.grid_rows, f.grid_cols, 0, 0}},
                            clip_.data(), "disc::sim::simulated_models::clip");
  }
  /// The DINO-like patch grid (and a global embedding) of a frame.
  template <policy_for<M> P>
  simulated_grid<M> dino(const P& policy, view<const std::uint32_t> instance, int width, int height,
                         std::uint64_t frame) const {
    const auto& f = config_.features;
    return detail::mix_grid(policy, instance, width, height, instances_,
                            {config_.seed ^ (42ull << 48),
                             frame,
                             f.dino_channels,
                             f.dino_view_noise,
                             0.0f,
                             {f.dino_grid_rows, f.dino_grid_cols, 0, 0}},
                            dino_.data(), "disc::sim::simulated_models::dino");
  }
  /// CLIP-like text embeddings, row = class id (class_count x clip_channels, host memory).
  [[nodiscard]] std::vector<float> text_embeddings() const { return text_; }
  /// The text embedding of one class (e.g. of the prompt "a chair"), clip_channels values.
  [[nodiscard]] std::vector<float> text_embedding(std::uint32_t class_id) const {
    require(
        class_id < class_count, "disc::sim::simulated_models::text_embedding",
        "class id " + std::to_string(class_id) + " is not below " + std::to_string(class_count));
    const std::size_t c = config_.features.clip_channels;
    return {text_.begin() + static_cast<std::ptrdiff_t>(class_id * c),
            text_.begin() + static_cast<std::ptrdiff_t>((class_id + 1) * c)};
  }

 private:
  model_config config_;
  std::uint32_t instances_ = 0;
  buffer<std::uint32_t, M> class_of_;  ///< instances + 1 entries, [0] = none
  buffer<float, M> clip_, dino_;       ///< (instances + 1) x channels
  std::vector<float> text_;
};

/// simulated_models in the policy's memory space.
template <execution_policy P>
simulated_models<memory_space_t<P>> make_simulated_models(const P& policy, const scene& s,
                                                          const model_config& config = {}) {
  return simulated_models<memory_space_t<P>>(policy, s, config);
}

}  // namespace disc::sim

#include <disc/sim/detail/models_impl.hpp>
