// Fault tests of the mapper and its files (docs/reliability.md): a frame that fails validation
// leaves the map as it was (the saved map is the same byte for byte); an allocation that fails
// anywhere inside integrate or finalize gives disc::error and an intact map; and an interrupted
// save (the temporary cannot be created, the disk fills mid-write, a crash left a temporary behind)
// never destroys the previous file.
#include "scene_support.hpp"

#include <disc/io/npy.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/map/serialize.hpp>

#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory_resource>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace map_fault_test {
using namespace map_scene_test;
namespace fs = std::filesystem;
using frame_in = disc::frame_input<float>;

/// Two boxes: the table and a box on it.
inline const std::vector<box_object>& table_scene() {
  static const std::vector<box_object> b{{{-0.5f, -0.3f, 0.0f}, {0.5f, 0.3f, 0.3f}, 1},
                                         {{-0.1f, -0.1f, 0.3f}, {0.1f, 0.1f, 0.5f}, 2}};
  return b;
}

/// Frame k of a short orbit. Frame 0 sees the table as two masks (left and right halves) and the
/// box as a third; later frames see each object as one mask, so frame 1 associates segments with
/// instances, merges the table's halves and fuses features.
template <class P>
frame_data<P> table_frame(const P& policy, int k) {
  static const feature_model dino(31, 2), clip(32, 2);
  const float a = -0.25f + 0.25f * static_cast<float>(k);
  const auto pose = look_at({1.6f * std::cos(a), 1.6f * std::sin(a), 0.9f}, {0, 0, 0.3f});
  if (k == 0) {
    return make_frame(
        policy, table_scene(), pose, dino, clip, 3,
        [](int id, int u, int) { return id == 2 ? 3 : (u < W / 2 ? 1 : 2); }, 70);
  }
  return make_frame(
      policy, table_scene(), pose, dino, clip, 2, [](int id, int, int) { return id; },
      70 + static_cast<std::uint64_t>(k));
}

inline disc::mapper_config table_config() {
  auto c = small_config();
  c.merge_overlap = 0.2f;
  return c;
}

/// The bytes save_map writes for `m` (through a file in `dir`).
template <class P, class Mapper>
std::string saved_bytes(const P& policy, const Mapper& m, const disc_test::temp_dir& dir) {
  const fs::path file = dir / "snapshot.discmap";
  disc::save_map(policy, m.map(), m.frames(), file);
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// The offset of the first byte where two saved maps differ, or -1 when they are equal (a short
/// failure message instead of two binary strings).
inline long first_difference(const std::string& a, const std::string& b) {
  if (a == b) return -1;
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i])
    ++i;
  return static_cast<long>(i);
}

inline std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// A host resource that, once armed, fails allocation number n (counted from arming) and every
/// later one, as an exhausted heap would; thread-safe.
class failing_resource final : public std::pmr::memory_resource {
 public:
  static constexpr std::size_t never = std::numeric_limits<std::size_t>::max();
  void fail_from(std::size_t n) {
    std::lock_guard lock(mutex_);
    seen_ = 0;
    failed_ = 0;
    fail_at_ = n;
  }
  void disarm() { fail_from(never); }
  [[nodiscard]] std::size_t failed() const {
    std::lock_guard lock(mutex_);
    return failed_;
  }

 private:
  void* do_allocate(std::size_t bytes, std::size_t align) override {
    {
      std::lock_guard lock(mutex_);
      if (seen_++ >= fail_at_) {
        ++failed_;
        throw std::bad_alloc();
      }
    }
    return std::pmr::new_delete_resource()->allocate(bytes, align);
  }
  void do_deallocate(void* p, std::size_t bytes, std::size_t align) override {
    std::pmr::new_delete_resource()->deallocate(p, bytes, align);
  }
  bool do_is_equal(const std::pmr::memory_resource& o) const noexcept override {
    return this == &o;
  }

  mutable std::mutex mutex_;
  std::size_t seen_ = 0, failed_ = 0, fail_at_ = never;
};

/// Lowers the process's file size limit (RLIMIT_FSIZE) to `bytes` for its lifetime, with SIGXFSZ
/// ignored, so a write past the limit fails with EFBIG as on a full disk.
class file_size_limit {
 public:
  explicit file_size_limit(rlim_t bytes) {
    REQUIRE(getrlimit(RLIMIT_FSIZE, &saved_) == 0);
    handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit lower = saved_;
    lower.rlim_cur = bytes;
    REQUIRE(setrlimit(RLIMIT_FSIZE, &lower) == 0);
  }
  ~file_size_limit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, handler_);
  }
  file_size_limit(const file_size_limit&) = delete;
  file_size_limit& operator=(const file_size_limit&) = delete;

 private:
  rlimit saved_{};
  void (*handler_)(int) = SIG_DFL;
};

}  // namespace map_fault_test

TEMPLATE_TEST_CASE("a frame that fails validation leaves the saved map byte for byte the same",
                   "[map][fault]", DISC_TEST_POLICIES) {
  using namespace map_fault_test;
  const auto policy = disc_test::make_policy<TestType>();
  const disc_test::temp_dir dir("disc_fault_");
  disc::mapper<TestType> m(policy, table_config(), channels, channels);
  disc::mapper<TestType> reference(policy, table_config(), channels, channels);
  const auto f0 = table_frame(policy, 0), f1 = table_frame(policy, 1);
  m.integrate(f0.input());
  reference.integrate(f0.input());
  const std::string before = saved_bytes(policy, m, dir);
  REQUIRE(m.map().alive_count() >= 2);

  using M = disc::memory_space_t<TestType>;
  const auto nan_grid = [&] {
    auto h = disc::to_host(policy, f1.clip);
    h[h.size() / 2] = std::numeric_limits<float>::quiet_NaN();
    return disc::to_buffer(policy, h);
  }();
  const auto nan_inf_dino = [&] {
    auto h = disc::to_host(policy, f1.dino);
    h[3] = std::numeric_limits<float>::quiet_NaN();
    h[h.size() - 1] = -std::numeric_limits<float>::infinity();
    return disc::to_buffer(policy, h);
  }();
  const auto inf_global = [&] {
    auto h = disc::to_host(policy, f1.input().clip.global_embedding);
    h.back() = std::numeric_limits<float>::infinity();
    return disc::to_buffer(policy, h);
  }();
  const auto zero_global = [&] {
    auto h = disc::to_host(policy, f1.input().clip.global_embedding);
    std::fill(h.begin(), h.end(), 0.0f);
    return disc::to_buffer(policy, h);
  }();
  const auto bad_labels = [&] {
    auto h = disc::to_host(policy, f1.labels);
    h[h.size() / 2] = static_cast<std::int32_t>(f1.masks) + 1;
    return disc::to_buffer(policy, h);
  }();
  const auto negative_labels = [&] {
    auto h = disc::to_host(policy, f1.labels);
    h[7] = -3;
    return disc::to_buffer(policy, h);
  }();
  const auto huge_grid = [&] {
    auto h = disc::to_host(policy, f1.dino);
    for (auto& x : h)
      x = 3e38f;  // finite, but pooling's sums overflow to inf, and normalising gives NaN
    return disc::to_buffer(policy, h);
  }();
  const disc::buffer<float, M> three_confidences = disc_test::on(policy, std::vector<float>(3, 1));
  const disc::buffer<std::uint8_t, M> short_colour =
      disc_test::on(policy, std::vector<std::uint8_t>(W * H * 3 - 1, 7));
  const disc::buffer<std::uint16_t, M> raw_depth =
      disc_test::on(policy, std::vector<std::uint16_t>(W * H, 1000));

  struct bad_frame {
    const char* what;
    std::function<void(frame_in&)> spoil;
  };
  const std::vector<bad_frame> bad{
      {"DINO channels",
       [](frame_in& in) {
         in.dino.channels = channels - 1;
       }},
      {"CLIP image size",
       [](frame_in& in) {
         in.clip.image_rows = H / 2;
       }},
      {"no global embedding",
       [](frame_in& in) {
         in.clip.global_embedding = {};
       }},
      {"NaN in the CLIP grid",
       [&](frame_in& in) {
         in.clip.features = nan_grid;
       }},
      {"DINO values whose pooled sums overflow",
       [&](frame_in& in) {
         in.dino.features = huge_grid;
       }},
      {"NaN pose",
       [](frame_in& in) {
         in.camera_to_world(1, 3) = std::nanf("");
       }},
      {"scaled pose",
       [](frame_in& in) {
         in.camera_to_world.topLeftCorner<3, 3>() *= 1.1f;
       }},
      {"label above the mask count",
       [&](frame_in& in) {
         in.masks.labels = bad_labels;
       }},
      {"negative label",
       [&](frame_in& in) {
         in.masks.labels = negative_labels;
       }},
      {"confidence count",
       [&](frame_in& in) {
         in.masks.confidence = three_confidences;
       }},
      {"mask size",
       [](frame_in& in) {
         in.masks.width = W - 1;
       }},
      {"depth size",
       [](frame_in& in) {
         in.depth.height = H + 1;
       }},
      {"camera focal length",
       [](frame_in& in) {
         in.camera.fx = 0;
       }},
      {"camera size",
       [](frame_in& in) {
         in.camera.width = W + 2;
       }},
      {"colour size",
       [&](frame_in& in) {
         in.colour = short_colour;
       }},
      {"uint16 depth scale 0",
       [&](frame_in& in) {
         in.depth = disc::depth_view::scaled(raw_depth, W, H, 0.0f);
       }},
      {"empty depth range",
       [&](frame_in& in) {
         in.depth = disc::depth_view::metres(f1.depth, W, H, 2.0f, 1.0f);
       }},
  };
  for (const auto& b : bad) {
    INFO("bad frame: " << b.what);
    auto in = f1.input();
    b.spoil(in);
    REQUIRE_THROWS_AS(m.integrate(in), disc::error);
    REQUIRE(m.frames() == 1);
    REQUIRE(first_difference(saved_bytes(policy, m, dir), before) == -1);
  }
  // One scan counts the non-finite values of all three feature arrays; the error names the array.
  const std::pair<std::function<void(frame_in&)>, const char*> named[] = {
      {[&](frame_in& in) { in.dino.features = nan_inf_dino; },
       "the DINO grid's features holds 2 non-finite values"},
      {[&](frame_in& in) { in.clip.features = nan_grid; },
       "the CLIP grid's features holds 1 non-finite values"},
      {[&](frame_in& in) { in.clip.global_embedding = inf_global; },
       "the CLIP grid's global_embedding holds 1 non-finite values"},
      {[&](frame_in& in) { in.clip.global_embedding = zero_global; },
       "the CLIP grid's global_embedding has zero length"},
  };
  for (const auto& [spoil, says] : named) {
    auto in = f1.input();
    spoil(in);
    disc_test::require_disc_error([&] { m.integrate(in); }, says);
    REQUIRE(first_difference(saved_bytes(policy, m, dir), before) == -1);
  }
  // The rejected frames left nothing behind: the good frame gives what it gives on a mapper
  // that never saw them.
  m.integrate(f1.input());
  reference.integrate(f1.input());
  REQUIRE(first_difference(saved_bytes(policy, m, dir), saved_bytes(policy, reference, dir)) == -1);
}

TEST_CASE("allocation failures inside integrate give disc::error and leave the map intact",
          "[map][fault]") {
  using namespace map_fault_test;
  // Found by this test (docs/reliability.md): integrate used to commit the geometry before the
  // features and the broad phase allocated; it is transactional now (mapper::apply).
  const disc_test::temp_dir dir("disc_fault_");
  failing_resource resource;
  const disc::host policy(0, &resource);
  disc::mapper<disc::host> reference(disc::host{}, table_config(), channels, channels);
  disc::mapper<disc::host> m(policy, table_config(), channels, channels);
  const auto f0 = table_frame(disc::host{}, 0), f1 = table_frame(disc::host{}, 1);
  reference.integrate(f0.input());
  m.integrate(f0.input());
  const std::string before = saved_bytes(policy, m, dir);
  reference.integrate(f1.input());
  const std::string after = saved_bytes(disc::host{}, reference, dir);
  // Fail the k-th allocation of the frame (and all after it) for k = 0, 1, ... until the frame
  // needs fewer: every failure must be a disc::error with the map as it was.
  std::size_t k = 0;
  for (;; ++k) {
    resource.fail_from(k);
    std::optional<std::string> message;
    try {
      m.integrate(f1.input());
    } catch (const disc::error& e) {
      message = e.what();
    }
    resource.disarm();
    if (!message) break;
    INFO("allocation " << k << " failed: " << *message << "; the map now has " << m.map().size()
                       << " ids, " << m.map().alive_count() << " alive, " << m.map().dino().size()
                       << " DINO rows");
    REQUIRE(m.frames() == 1);
    REQUIRE(m.map().dino().size() == m.map().size());
    REQUIRE(m.map().clip().size() == m.map().size());
    REQUIRE(first_difference(saved_bytes(policy, m, dir), before) == -1);
  }
  REQUIRE(k > 10);  // the frame allocates; each of those allocations was made to fail once
  REQUIRE(resource.failed() == 0);
  // The frame that finally went through gives the reference map: nothing stale was left behind.
  REQUIRE(first_difference(saved_bytes(policy, m, dir), after) == -1);
}

TEST_CASE("allocation failures inside finalize give disc::error and leave the map intact",
          "[map][fault]") {
  using namespace map_fault_test;
  // Found by this test (docs/reliability.md): finalize used to commit its merges and drops
  // before the broad phase was rebuilt; the rebuild now runs inside the transaction.
  const disc_test::temp_dir dir("disc_fault_");
  failing_resource resource;
  const disc::host policy(0, &resource);
  auto cfg = table_config();
  cfg.min_observations = 3;  // finalize drops what was seen less often
  cfg.min_voxel_hits = 2;    // and prunes (the hits are restored with the heap's end)
  disc::mapper<disc::host> reference(disc::host{}, cfg, channels, channels);
  disc::mapper<disc::host> m(policy, cfg, channels, channels);
  for (int k = 0; k < 2; ++k) {
    const auto f = table_frame(disc::host{}, k == 0 ? 0 : 2);
    reference.integrate(f.input());
    m.integrate(f.input());
  }
  const std::string before = saved_bytes(policy, m, dir);
  REQUIRE(reference.finalize().pruned_voxels > 0);
  const std::string after = saved_bytes(disc::host{}, reference, dir);
  REQUIRE(first_difference(after, before) != -1);
  std::size_t k = 0;
  for (;; ++k) {
    resource.fail_from(k);
    bool failed = false;
    try {
      m.finalize();
    } catch (const disc::error&) {
      failed = true;
    }
    resource.disarm();
    if (!failed) break;
    INFO("allocation " << k << " failed; the map now has " << m.map().size() << " ids, "
                       << m.map().alive_count() << " alive, " << m.map().voxel_count()
                       << " voxels");
    REQUIRE(first_difference(saved_bytes(policy, m, dir), before) == -1);
  }
  REQUIRE(k > 5);
  REQUIRE(first_difference(saved_bytes(policy, m, dir), after) == -1);
}

TEST_CASE("an interrupted save never destroys the previous map file", "[map][fault]") {
  using namespace map_fault_test;
  const disc::host policy;
  const disc_test::temp_dir dir("disc_fault_");
  disc::mapper<disc::host> m(policy, table_config(), channels, channels);
  const auto f0 = table_frame(policy, 0);
  m.integrate(f0.input());
  const fs::path file = dir.path / "map.discmap", tmp = dir.path / "map.discmap.tmp";
  disc::save_map(policy, m.map(), m.frames(), file);
  const std::string old_bytes = file_bytes(file);
  const auto f1 = table_frame(policy, 1);
  m.integrate(f1.input());  // the map now differs from the file

  SECTION("the temporary cannot be created") {
    fs::create_directory(tmp);  // a directory where the temporary goes (root ignores modes)
    disc_test::require_disc_error([&] { disc::save_map(policy, m.map(), m.frames(), file); },
                                  "cannot be opened for writing");
    REQUIRE(first_difference(file_bytes(file), old_bytes) == -1);
    fs::remove(tmp);
  }
  SECTION("the disk fills up in the middle of the write") {
    REQUIRE(old_bytes.size() > 4096);
    {
      const file_size_limit limit(1000);
      disc_test::require_disc_error([&] { disc::save_map(policy, m.map(), m.frames(), file); },
                                    "write failed");
    }
    REQUIRE(first_difference(file_bytes(file), old_bytes) == -1);
    REQUIRE(!fs::exists(tmp));
    REQUIRE(disc::load_map(policy, file).frames == 1);
    // The other writers share the write-then-rename helper.
    const fs::path npy = dir.path / "a.npy", ply = dir.path / "a.ply";
    const std::vector<float> small(4, 1.0f), large(4096, 2.0f);
    disc::io::write_npy<float>(npy, std::span<const float>(small), {4});
    const std::vector<disc::vec3f> one{{1, 2, 3}}, many(1000, disc::vec3f{4, 5, 6});
    disc::io::write_ply(ply, one);
    const std::string npy_bytes = file_bytes(npy), ply_bytes = file_bytes(ply);
    {
      const file_size_limit limit(1000);
      disc_test::require_disc_error(
          [&] { disc::io::write_npy<float>(npy, std::span<const float>(large), {4096}); },
          "write failed");
      disc_test::require_disc_error([&] { disc::io::write_ply(ply, many); }, "write failed");
    }
    REQUIRE(first_difference(file_bytes(npy), npy_bytes) == -1);
    REQUIRE(first_difference(file_bytes(ply), ply_bytes) == -1);
  }
  SECTION("a crash left a half-written temporary behind") {
    const std::string half = file_bytes(file).substr(0, old_bytes.size() / 2);
    std::ofstream(tmp, std::ios::binary) << half;
    REQUIRE(disc::load_map(policy, file).frames == 1);  // the previous file is what loads
    disc::save_map(policy, m.map(), m.frames(), file);  // and the next save goes through
    REQUIRE(disc::load_map(policy, file).frames == 2);
    REQUIRE(!fs::exists(tmp));
  }
  SECTION("a failed rename leaves no temporary") {
    const fs::path target = dir.path / "taken";
    fs::create_directories(target / "inside");  // a non-empty directory cannot be replaced
    disc_test::require_disc_error([&] { disc::save_map(policy, m.map(), m.frames(), target); },
                                  "cannot rename");
    REQUIRE(!fs::exists(dir.path / "taken.tmp"));
    REQUIRE(fs::is_directory(target / "inside"));
  }
}
