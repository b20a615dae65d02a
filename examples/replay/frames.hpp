// disc_replay's frames: a dataset frame's depth and pose with masks and features either from the
// caller's model outputs (disc/io/datasets/inference.hpp) or, without them, from the geometric
// segmenter with constant features, all copied into the policy's memory.
#pragma once

#include <disc/geometry/depth_segments.hpp>
#include <disc/io/dataset.hpp>
#include <disc/io/datasets/inference.hpp>
#include <disc/map/mapper_config.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace disc_replay {

/// The features of the geometric fallback: one patch covering the image, the same unit vector
/// everywhere, so every DINO cosine is 1 and every CLIP view has the same semantics.
constexpr std::uint32_t constant_channels = 4;

/// One frame's inputs in memory space M; input() views them as the mapper's frame_input.
template <disc::memory_space M>
struct replay_frame {
  disc::pinhole_camera camera;
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
  disc::buffer<float, M> depth, confidences, dino, clip, clip_global;
  disc::buffer<std::int32_t, M> labels;
  std::uint32_t masks = 0;
  std::uint32_t dino_rows = 1, dino_cols = 1, dino_channels = constant_channels;
  std::uint32_t clip_rows = 1, clip_cols = 1, clip_channels = constant_channels;

  [[nodiscard]] disc::frame_input<float> input() const {
    disc::frame_input<float> f;
    f.camera = camera;
    f.depth = disc::depth_view::metres(depth, camera.width, camera.height);
    f.camera_to_world = pose;
    f.masks = disc::frame_masks::from_labels(labels, masks, camera.width, camera.height,
                                             disc::view<const float>(confidences.view()));
    f.dino = grid(dino, {}, dino_rows, dino_cols, dino_channels);
    f.clip = grid(clip, clip_global, clip_rows, clip_cols, clip_channels);
    return f;
  }

 private:
  /// A grid over the camera's image.
  [[nodiscard]] disc::patch_grid<float> grid(disc::view<const float> features,
                                             disc::view<const float> global, std::uint32_t rows,
                                             std::uint32_t cols, std::uint32_t channels) const {
    return {features,
            global,
            rows,
            cols,
            channels,
            static_cast<std::uint32_t>(camera.height),
            static_cast<std::uint32_t>(camera.width)};
  }
};

/// Masks from disc::depth_segments, full confidence, constant features.
template <class P>
void segment_geometrically(const P& policy, replay_frame<disc::memory_space_t<P>>& f) {
  const auto depth = disc::depth_view::metres(f.depth, f.camera.width, f.camera.height);
  auto seg = disc::depth_segments(policy, f.camera, depth);
  f.labels = std::move(seg.labels);
  f.masks = seg.count;
  f.confidences = disc::to_buffer(policy, std::vector<float>(seg.count, 1.0f));
  std::vector<float> unit(constant_channels, 0.0f);
  unit[0] = 1.0f;
  f.dino = disc::to_buffer(policy, unit);
  f.clip = disc::to_buffer(policy, unit);
  f.clip_global = disc::to_buffer(policy, unit);
}

/// Masks and features from the model outputs of frame `id` in `dir`; the mask image must have
/// the camera's size.
template <class P>
void read_model_outputs(const P& policy, const std::filesystem::path& dir, std::int64_t id,
                        replay_frame<disc::memory_space_t<P>>& f) {
  const disc::io::inference_frame in = disc::io::read_inference_frame(dir, id);
  if (in.width != f.camera.width || in.height != f.camera.height)
    throw disc::error("disc_replay", (disc::io::inference_frame_dir(dir, id) / "masks.png").string()
                                         + " is " + std::to_string(in.width) + " x "
                                         + std::to_string(in.height) + " but the camera is "
                                         + std::to_string(f.camera.width) + " x "
                                         + std::to_string(f.camera.height));
  f.labels = disc::to_buffer(policy, in.labels);
  f.masks = in.mask_count();
  f.confidences = disc::to_buffer(policy, in.confidences);
  f.dino = disc::to_buffer(policy, in.dino.values);
  f.clip = disc::to_buffer(policy, in.clip.values);
  f.clip_global = disc::to_buffer(policy, in.clip_global);
  f.dino_rows = in.dino.rows, f.dino_cols = in.dino.cols, f.dino_channels = in.dino.channels;
  f.clip_rows = in.clip.rows, f.clip_cols = in.clip.cols, f.clip_channels = in.clip.channels;
}

/// Frame `i` of `data`: depth and pose, then masks and features (from `inference` when given).
template <class P>
replay_frame<disc::memory_space_t<P>> load_frame(const P& policy, const disc::io::dataset& data,
                                                 std::size_t i,
                                                 const std::filesystem::path& inference) {
  const disc::io::frame_info& info = data.info(i);
  replay_frame<disc::memory_space_t<P>> f;
  f.camera = data.camera();
  f.pose = info.pose;
  f.depth = disc::to_buffer(policy, data.read_depth(i).metres);
  if (inference.empty())
    segment_geometrically(policy, f);
  else
    read_model_outputs(policy, inference, info.id, f);
  return f;
}

}  // namespace disc_replay
