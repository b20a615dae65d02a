// Fuzzes frame ingestion: the input decodes into a mapper configuration and one to four small
// frames (random sizes, cameras, poses, NaN/inf/negative depth in float or uint16, label or
// binary masks with confidences, DINO/CLIP grids of any shape with non-finite values, colour),
// integrated by disc::mapper<disc::host> and finalized. Checked:
//  - integrate either succeeds or throws disc::error;
//  - a frame that throws leaves the map (records, voxel sets, banks, counters) as it was;
//  - after every call the map is consistent: one bank row per id, counters equal to the records,
//    alive instances are their own parent with a sorted voxel set inside their box, finite
//    features;
//  - finalize keeps it consistent and the map saves and loads back identically.
#include "fuzz_support.hpp"

#include <disc/map.hpp>

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <limits>

namespace {

using disc_fuzz::fuzz_fail;
using host_mapper = disc::mapper<disc::host>;

/// A value of [lo, hi], or now and then one that breaks things (NaN, infinities, zero, signed
/// zero, a denormal, huge values). Exhausted input gives lo.
float value(FuzzedDataProvider& p, float lo, float hi, int special_one_in = 16) {
  if (p.ConsumeIntegralInRange<int>(0, special_one_in - 1) == special_one_in - 1) {
    constexpr float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                                  std::numeric_limits<float>::infinity(),
                                  -std::numeric_limits<float>::infinity(),
                                  0.0f,
                                  -0.0f,
                                  1e-40f,
                                  1e30f,
                                  -1e30f,
                                  std::numeric_limits<float>::max(),
                                  -1.0f};
    return p.PickValueInArray(specials);
  }
  return lo + (hi - lo) * p.ConsumeProbability<float>();
}

/// True one time in n (never once the input is exhausted, so short inputs give sane frames).
bool rarely(FuzzedDataProvider& p, int n) {
  return p.ConsumeIntegralInRange<int>(0, n - 1) == n - 1;
}

/// One frame's storage; input() views it.
struct frame_store {
  disc::pinhole_camera camera;
  int depth_w = 0, depth_h = 0, mask_w = 0, mask_h = 0;
  bool u16 = false;
  float scale = 1000, min_depth = 0, max_depth = std::numeric_limits<float>::infinity();
  std::uint16_t invalid = 0;
  std::vector<float> depth;
  std::vector<std::uint16_t> depth16;
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
  bool binary = false;
  std::uint32_t masks = 0;
  std::vector<std::int32_t> labels;
  std::vector<std::uint8_t> stack;
  std::vector<float> confidence;
  std::uint32_t grid_rows[2] = {1, 1}, grid_cols[2] = {1, 1}, grid_channels[2] = {1, 1};
  std::uint32_t image_rows[2] = {1, 1}, image_cols[2] = {1, 1};
  std::vector<float> grid[2], global;
  std::vector<std::uint8_t> colour;

  disc::frame_input<float> input() const {
    disc::frame_input<float> f;
    f.camera = camera;
    f.depth = u16 ? disc::depth_view::scaled(depth16, depth_w, depth_h, scale, invalid, min_depth,
                                             max_depth)
                  : disc::depth_view::metres(depth, depth_w, depth_h, min_depth, max_depth);
    f.camera_to_world = pose;
    f.masks = binary ? disc::frame_masks::from_binary(stack, masks, mask_w, mask_h, confidence)
                     : disc::frame_masks::from_labels(labels, masks, mask_w, mask_h, confidence);
    f.dino = {disc::as_view(grid[0]), {},           grid_rows[0], grid_cols[0], grid_channels[0],
              image_rows[0],          image_cols[0]};
    f.clip = {disc::as_view(grid[1]), disc::as_view(global), grid_rows[1], grid_cols[1],
              grid_channels[1],       image_rows[1],         image_cols[1]};
    f.colour = disc::as_view(colour);
    return f;
  }
};

Eigen::Matrix4f make_pose(FuzzedDataProvider& p, const Eigen::Matrix4f& previous) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  switch (p.ConsumeIntegralInRange<int>(0, 5)) {
    case 0:
      return m;
    case 1:
      return previous;  // the same view again: overlaps, associations, merges
    case 2: {           // a small motion from the previous pose
      Eigen::Matrix4f d = Eigen::Matrix4f::Identity();
      d.topLeftCorner<3, 3>() =
          Eigen::AngleAxisf(value(p, -0.3f, 0.3f, 64), Eigen::Vector3f::UnitY()).toRotationMatrix();
      d(0, 3) = value(p, -0.2f, 0.2f, 64);
      return previous * d;
    }
    case 3: {  // a random rigid pose, translations up to 1e7 m (voxel keys out of range)
      Eigen::Quaternionf q(value(p, -1, 1), value(p, -1, 1), value(p, -1, 1), value(p, -1, 1));
      if (!(q.norm() > 1e-3f) || !std::isfinite(q.norm())) q = Eigen::Quaternionf::Identity();
      m.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
      const float reach = p.ConsumeBool() ? 5.0f : 1e7f;
      for (int a = 0; a < 3; ++a)
        m(a, 3) = value(p, -reach, reach);
      return m;
    }
    case 4:  // slightly or badly non-rigid
      m = previous;
      m(p.ConsumeIntegralInRange<int>(0, 3), p.ConsumeIntegralInRange<int>(0, 3)) +=
          value(p, -0.01f, 0.01f);
      return m;
    default:  // 16 raw values
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
          m(r, c) = value(p, -2, 2);
      return m;
  }
}

frame_store make_frame(FuzzedDataProvider& p, std::uint32_t dino_c, std::uint32_t clip_c,
                       const Eigen::Matrix4f& previous) {
  frame_store s;
  const int w = p.ConsumeIntegralInRange<int>(1, 16), h = p.ConsumeIntegralInRange<int>(1, 16);
  const auto sized = [&](int v) {  // usually v; now and then off by one or zero
    switch (31 - p.ConsumeIntegralInRange<int>(0, 31)) {
      case 0:
        return v + 1;
      case 1:
        return v - 1;
      case 2:
        return 0;
      default:
        return v;
    }
  };
  s.camera = {value(p, 0.5f * w, 2.0f * w, 32),
              value(p, 0.5f * w, 2.0f * w, 32),
              value(p, 0, static_cast<float>(w - 1), 32),
              value(p, 0, static_cast<float>(h - 1), 32),
              sized(w),
              sized(h)};
  s.depth_w = sized(w);
  s.depth_h = sized(h);
  s.mask_w = sized(w);
  s.mask_h = sized(h);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const std::size_t depth_n = rarely(p, 32) ? n + 1 : n;
  // Depth: a tilted plane (segments with real surfaces) or noise, plus special values.
  const bool plane = p.ConsumeBool();
  const float d0 = value(p, 0.3f, 4.0f, 32), du = value(p, -0.1f, 0.1f, 32),
              dv = value(p, -0.1f, 0.1f, 32);
  const int special = p.ConsumeIntegralInRange<int>(2, 64);
  s.u16 = rarely(p, 4);
  if (s.u16) {
    constexpr float scales[] = {
        1000.0f, 5000.0f, 6553.5f, 0.0f, -1.0f, 1e-30f, std::numeric_limits<float>::quiet_NaN()};
    s.scale = rarely(p, 8) ? p.PickValueInArray(scales) : 1000.0f;
    s.invalid = p.ConsumeBool() ? 0 : 65535;
    s.depth16.resize(depth_n);
    for (std::size_t i = 0; i < depth_n; ++i) {
      const float z = plane ? d0 + du * static_cast<float>(i % w) + dv * static_cast<float>(i / w)
                            : value(p, 0.2f, 5.0f, 1 << 30);
      s.depth16[i] = p.ConsumeIntegralInRange<int>(0, special) == special
                         ? p.ConsumeIntegral<std::uint16_t>()
                         : static_cast<std::uint16_t>(
                             std::isfinite(z) ? std::clamp(z * 1000.0f, 0.0f, 65535.0f) : 0.0f);
    }
  } else {
    s.depth.resize(depth_n);
    for (std::size_t i = 0; i < depth_n; ++i) {
      const float z = plane ? d0 + du * static_cast<float>(i % w) + dv * static_cast<float>(i / w)
                            : value(p, 0.2f, 5.0f, 1 << 30);
      s.depth[i] = p.ConsumeIntegralInRange<int>(0, special) == special ? value(p, -1, 1, 2) : z;
    }
  }
  if (rarely(p, 8)) {
    s.min_depth = value(p, 0, 2);
    s.max_depth = value(p, 0, 8);
  }
  s.pose = make_pose(p, previous);
  // Masks: blocks of a label image (a few columns and rows of blocks) or a binary stack of
  // rectangles, plus noise pixels; labels may leave [0, count].
  s.masks = p.ConsumeIntegralInRange<std::uint32_t>(0, 6);
  s.binary = rarely(p, 4);
  const std::size_t mask_n = rarely(p, 32) ? n + 1 : n;
  if (s.binary) {
    const std::size_t count = rarely(p, 32) ? s.masks + 1 : s.masks;
    s.stack.assign(count * mask_n, 0);
    for (std::size_t k = 0; k < count; ++k) {
      const int u0 = p.ConsumeIntegralInRange<int>(0, w - 1), u1 = p.ConsumeIntegralInRange(u0, w);
      const int v0 = p.ConsumeIntegralInRange<int>(0, h - 1), v1 = p.ConsumeIntegralInRange(v0, h);
      for (int v = v0; v < v1; ++v)
        for (int u = u0; u < u1; ++u)
          s.stack[k * mask_n + static_cast<std::size_t>(v * w + u)] = 1;
    }
  } else {
    const int bu = p.ConsumeIntegralInRange<int>(1, 4), bv = p.ConsumeIntegralInRange<int>(1, 4);
    std::int32_t block[16];
    for (auto& b : block)
      b = p.ConsumeIntegralInRange<std::int32_t>(-1, static_cast<std::int32_t>(s.masks) + 1);
    const int noise = p.ConsumeIntegralInRange<int>(4, 1 << 20);
    s.labels.resize(mask_n);
    for (std::size_t i = 0; i < mask_n; ++i) {
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const int k = std::min(3, u * bu / w) + 4 * std::min(3, v * bv / h);
      s.labels[i] = p.ConsumeIntegralInRange<int>(0, noise) == noise
                        ? p.ConsumeIntegral<std::int32_t>()
                        : std::clamp(block[k], 0, static_cast<std::int32_t>(s.masks));
    }
  }
  if (p.ConsumeBool()) {
    s.confidence.resize(rarely(p, 16) ? s.masks + 1 : s.masks);
    for (auto& c : s.confidence)
      c = value(p, 0.0f, 1.0f);
  }
  // Grids: any shape up to one patch per pixel (now and then finer), the map's channels (now and
  // then not), values in [-1, 1] with rare non-finite ones.
  const std::uint32_t channels[2] = {dino_c, clip_c};
  const int grid_special = p.ConsumeIntegralInRange<int>(16, 1 << 16);
  for (int g = 0; g < 2; ++g) {
    s.grid_rows[g] = rarely(p, 32) ? 0 : p.ConsumeIntegralInRange<std::uint32_t>(1, h + 1u);
    s.grid_cols[g] = rarely(p, 32) ? 0 : p.ConsumeIntegralInRange<std::uint32_t>(1, w + 1u);
    s.grid_channels[g] = rarely(p, 32) ? channels[g] + 1 : channels[g];
    s.image_rows[g] = static_cast<std::uint32_t>(sized(h));
    s.image_cols[g] = static_cast<std::uint32_t>(sized(w));
    std::size_t values = std::size_t{s.grid_rows[g]} * s.grid_cols[g] * s.grid_channels[g];
    if (rarely(p, 32)) ++values;
    s.grid[g].resize(values);
    for (auto& x : s.grid[g])
      x = value(p, -1, 1, grid_special);
  }
  s.global.resize(rarely(p, 32) ? 0 : s.grid_channels[1]);
  for (auto& x : s.global)
    x = value(p, -1, 1, grid_special);
  switch (7 - p.ConsumeIntegralInRange<int>(0, 7)) {
    case 0:
      s.colour.resize(3 * n + 1);
      break;
    case 1:
    case 2:
    case 3:
      s.colour.resize(3 * n);
      break;
    default:
      break;
  }
  for (auto& c : s.colour)
    c = p.ConsumeIntegral<std::uint8_t>();
  return s;
}

/// Everything observable of a map, voxel ranges resolved (a compaction moves them, legally).
struct snapshot {
  std::size_t size = 0, alive = 0, voxels = 0;
  std::uint32_t frames = 0;
  std::vector<std::uint32_t> fields;  ///< per id: count, obs, first, last, parent, alive
  std::vector<float> boxes;
  std::vector<std::uint64_t> keys;  ///< alive instances' voxels, in id order
  std::vector<float> features;      ///< every bank: features, quality, weight
  std::vector<std::uint32_t> counts;

  bool operator==(const snapshot& o) const {
    return size == o.size && alive == o.alive && voxels == o.voxels && frames == o.frames
           && fields == o.fields && disc_fuzz::same_bytes(boxes, o.boxes) && keys == o.keys
           && disc_fuzz::same_bytes(features, o.features) && counts == o.counts;
  }
};

template <class Bank>
void add_bank(const disc::host& policy, const Bank& b, snapshot& s) {
  for (const auto& v : {b.features(), b.quality(), b.weight()}) {
    const auto h = disc::to_host(policy, v);
    s.features.insert(s.features.end(), h.begin(), h.end());
  }
  const auto k = disc::to_host(policy, b.counts());
  s.counts.insert(s.counts.end(), k.begin(), k.end());
}

snapshot take(const disc::host& policy, const host_mapper& m) {
  snapshot s;
  const auto& map = m.map();
  s.size = map.size();
  s.alive = map.alive_count();
  s.voxels = map.voxel_count();
  s.frames = m.frames();
  const auto rec = disc::to_host(policy, map.records());
  const auto heap = disc::to_host(policy, map.heap());
  for (const auto& r : rec) {
    s.fields.insert(s.fields.end(), {r.alive ? r.voxel_count : 0u, r.observations, r.first_frame,
                                     r.last_frame, r.parent, r.alive});
    s.boxes.insert(s.boxes.end(),
                   {r.box.min.x, r.box.min.y, r.box.min.z, r.box.max.x, r.box.max.y, r.box.max.z});
    if (r.alive)
      for (std::uint32_t k = 0; k < r.voxel_count; ++k)
        s.keys.push_back(heap[r.voxel_begin + k].bits);
  }
  add_bank(policy, map.dino(), s);
  add_bank(policy, map.clip(), s);
  add_bank(policy, map.colour(), s);
  return s;
}

void check_consistent(const disc::host& policy, const host_mapper& m, const char* after) {
  const auto& map = m.map();
  const std::string when = std::string(" (after ") + after + ")";
  if (map.dino().size() != map.size() || map.clip().size() != map.size()
      || map.colour().size() != map.size()) {
    fuzz_fail("the banks do not hold one row per id" + when);
  }
  const auto rec = disc::to_host(policy, map.records());
  const auto heap = disc::to_host(policy, map.heap());
  std::size_t alive = 0, voxels = 0;
  const float s = map.voxel_size();
  for (std::uint32_t i = 0; i < rec.size(); ++i) {
    const auto& r = rec[i];
    if (r.alive > 1) fuzz_fail("alive flag is not 0 or 1" + when);
    if (!r.alive) {
      if (r.parent != disc::instance_record::none && r.parent >= rec.size())
        fuzz_fail("a merged instance points past the ids" + when);
      continue;
    }
    ++alive;
    voxels += r.voxel_count;
    if (r.parent != i) fuzz_fail("an alive instance is not its own parent" + when);
    if (std::size_t{r.voxel_begin} + r.voxel_count > heap.size())
      fuzz_fail("an instance's voxels run past the heap" + when);
    for (std::uint32_t k = 0; k < r.voxel_count; ++k) {
      const auto key = heap[r.voxel_begin + k];
      if (k > 0 && !(heap[r.voxel_begin + k - 1].bits < key.bits))
        fuzz_fail("an instance's voxels are not strictly ascending" + when);
      const disc::vec3f c = key.centre(s);
      if (!(c.x >= r.box.min.x && c.x <= r.box.max.x && c.y >= r.box.min.y && c.y <= r.box.max.y
            && c.z >= r.box.min.z && c.z <= r.box.max.z))
        fuzz_fail("a voxel lies outside its instance's box" + when);
    }
  }
  if (alive != map.alive_count()) fuzz_fail("alive_count() disagrees with the records" + when);
  if (voxels != map.voxel_count()) fuzz_fail("voxel_count() disagrees with the records" + when);
  for (const auto* bank : {&map.dino(), &map.clip(), &map.colour()}) {
    for (float x : disc::to_host(policy, bank->features()))
      if (!std::isfinite(x)) fuzz_fail("a non-finite feature in the map" + when);
    for (float x : disc::to_host(policy, bank->quality()))
      if (!std::isfinite(x) || x < 0) fuzz_fail("a non-finite or negative quality" + when);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  FuzzedDataProvider p(data, size);
  // new_delete_resource, not the caching default: ASan then sees every use after free, and
  // libFuzzer's leak check is not set off by blocks the cache keeps.
  const disc::host policy(p.ConsumeIntegralInRange<int>(1, 3), std::pmr::new_delete_resource());
  disc::mapper_config c;
  c.time_stages = false;
  constexpr float voxel_sizes[] = {0.05f, 0.1f, 0.2f, 0.5f, 1e-4f, 1e3f};
  c.frontend.voxel_size = p.PickValueInArray(voxel_sizes);
  c.frontend.stride = p.ConsumeIntegralInRange<int>(1, 3);
  c.frontend.denoise = p.ConsumeBool();
  c.frontend.dbscan_eps = 0.01f + p.ConsumeProbability<float>();
  c.frontend.dbscan_min_points = p.ConsumeIntegralInRange<int>(1, 6);
  c.frontend.min_keep_fraction = p.ConsumeBool() ? 0.0 : p.ConsumeProbability<double>();
  c.frontend.filter.min_confidence = p.ConsumeProbability<float>() * 0.5f;
  c.frontend.filter.min_area = p.ConsumeIntegralInRange<std::uint32_t>(0, 8);
  c.frontend.filter.min_depth_points = p.ConsumeIntegralInRange<std::uint32_t>(0, 8);
  c.frontend.filter.max_bbox_ratio = p.ConsumeBool() ? 1.0 : 2.0 * p.ConsumeProbability<double>();
  c.min_segment_voxels = p.ConsumeIntegralInRange<std::uint32_t>(0, 5);
  c.candidate_margin = 0.2f * p.ConsumeProbability<float>();
  c.assoc_overlap = p.ConsumeProbability<float>();
  c.merge_overlap = p.ConsumeProbability<float>();
  c.final_overlap = p.ConsumeProbability<float>();
  c.assoc_dino = 2 * p.ConsumeProbability<float>() - 1;
  c.merge_dino = 2 * p.ConsumeProbability<float>() - 1;
  c.final_dino = 2 * p.ConsumeProbability<float>() - 1;
  c.min_voxels = p.ConsumeIntegralInRange<std::uint32_t>(0, 20);
  c.min_observations = p.ConsumeIntegralInRange<std::uint32_t>(0, 3);
  const std::uint32_t dino_c = p.ConsumeIntegralInRange<std::uint32_t>(1, 4);
  const std::uint32_t clip_c = p.ConsumeIntegralInRange<std::uint32_t>(1, 4);
  std::optional<host_mapper> m;
  try {
    m.emplace(policy, c, dino_c, clip_c);
  } catch (const std::exception& e) {
    fuzz_fail(std::string("a valid config failed: ") + e.what());
  }
  const int frames = p.ConsumeIntegralInRange<int>(1, 4);
  Eigen::Matrix4f previous = Eigen::Matrix4f::Identity();
  for (int k = 0; k < frames && p.remaining_bytes() > 0; ++k) {
    const frame_store f = make_frame(p, dino_c, clip_c, previous);
    previous = f.pose;
    const snapshot before = take(policy, *m);
    if (!accepts([&] { m->integrate(f.input()); })) {
      if (!(take(policy, *m) == before)) fuzz_fail("a rejected frame changed the map");
      continue;
    }
    check_consistent(policy, *m, "integrate");
  }
  if (!accepts([&] { m->finalize(); })) fuzz_fail("finalize threw");
  check_consistent(policy, *m, "finalize");
  const auto file = scratch() / "map.discmap";
  if (!accepts([&] { disc::save_map(policy, m->map(), m->frames(), file); }))
    fuzz_fail("save_map failed");
  disc::loaded_map<disc::host_memory> loaded;
  if (!accepts([&] { loaded = disc::load_map(policy, file); }))
    fuzz_fail("a saved map is rejected");
  host_mapper again(policy, c, dino_c, clip_c);
  const snapshot saved = take(policy, *m);
  again.reset(std::move(loaded.map), loaded.frames);
  if (!(take(policy, again) == saved)) fuzz_fail("a map changed in a save/load round trip");
  return 0;
}
