// The mapper's broad phase (detail::box_index) against brute force over every record, through
// a long random history of created, grown and dying instances that cascades the pending list
// through several tree levels, with stale entries, empty boxes and margins.
#include "../support/test_support.hpp"

#include <disc/map/detail/box_index.hpp>

#include <algorithm>
#include <random>
#include <vector>

namespace map_broad_phase_test {

using record = disc::instance_record;
using box = disc::aabb<float>;

/// The (id, query) pairs, as id << 32 | query, of alive records whose box grown by margin meets
/// a query: the definition.
std::vector<std::uint64_t> brute_force_pairs(const std::vector<record>& rec,
                                             const std::vector<box>& queries, float margin) {
  std::vector<std::uint64_t> out;
  for (std::uint32_t i = 0; i < rec.size(); ++i) {
    if (!rec[i].alive) continue;
    const box b = disc::inflate(rec[i].box, margin);
    for (std::uint32_t q = 0; q < queries.size(); ++q)
      if (disc::intersects(b, queries[q])) out.push_back(std::uint64_t{i} << 32 | q);
  }
  return out;
}

/// The ids of those pairs, ascending and distinct.
std::vector<std::uint32_t> ids_of(const std::vector<std::uint64_t>& pairs) {
  std::vector<std::uint32_t> out;
  for (std::uint64_t p : pairs)
    if (out.empty() || out.back() != p >> 32) out.push_back(static_cast<std::uint32_t>(p >> 32));
  return out;
}

box random_box(std::mt19937_64& rng, float extent) {
  std::uniform_real_distribution<float> pos(0.0f, 40.0f), size(0.0f, extent);
  const disc::vec3f lo{pos(rng), pos(rng), pos(rng) / 8};
  return {lo, {lo.x + size(rng), lo.y + size(rng), lo.z + size(rng)}};
}

/// Checks candidates against brute force for a few query sets and margins.
template <class P>
void check_queries(const P& policy, const disc::detail::box_index<disc::memory_space_t<P>>& index,
                   const std::vector<record>& rec, std::mt19937_64& rng) {
  const auto rec_dev = disc::to_buffer(policy, rec);
  for (const float margin : {0.0f, 0.05f, 1.0f}) {
    std::vector<box> queries(std::uniform_int_distribution<int>(0, 40)(rng));
    for (auto& q : queries)
      q = random_box(rng, 3.0f);
    const auto q_dev = disc::to_buffer(policy, queries);
    const auto got = index.candidates(policy, rec_dev.view(), q_dev.view(), margin);
    const auto want = brute_force_pairs(rec, queries, margin);
    REQUIRE(disc::to_host(policy, got.pairs) == want);
    REQUIRE(disc::to_host(policy, got.instances) == ids_of(want));
  }
}

}  // namespace map_broad_phase_test

TEMPLATE_TEST_CASE("broad phase equals brute force through cascades", "[map][broad]",
                   DISC_TEST_POLICIES) {
  using namespace map_broad_phase_test;
  using disc::detail::indexable;
  const auto policy = disc_test::make_policy<TestType>();
  using index_t = disc::detail::box_index<disc::memory_space_t<TestType>>;
  index_t index(policy);
  std::mt19937_64 rng(20261213);
  std::vector<record> rec;
  std::size_t max_levels = 0;
  std::vector<std::uint32_t> last;
  for (int frame = 0; frame < 60; ++frame) {
    std::vector<std::uint32_t> changed;
    const int created = frame < 40 ? 400 : 20;
    for (int k = 0; k < created; ++k) {
      record r;
      r.alive = 1;
      // Some instances start with an empty box (no voxels yet): they meet nothing.
      r.box = (k % 97 == 0) ? box::empty() : random_box(rng, 2.0f);
      changed.push_back(static_cast<std::uint32_t>(rec.size()));
      rec.push_back(r);
    }
    std::uniform_int_distribution<std::size_t> pick(0, rec.size() - 1);
    for (int k = 0; k < 60; ++k) {  // grow some, kill some: old tree entries go stale
      const std::size_t i = pick(rng);
      if (!rec[i].alive) continue;
      if (k % 3 == 0) {
        rec[i].alive = 0;
        continue;
      }
      rec[i].box = disc::merge(rec[i].box, random_box(rng, 4.0f));
      changed.push_back(static_cast<std::uint32_t>(i));
    }
    // Duplicates in one update are allowed; late frames repeat the previous frame's ids too, so
    // the pending list holds repeats across updates.
    if (!changed.empty()) changed.push_back(changed.front());
    const std::vector<std::uint32_t> now = changed;
    if (frame >= 40) changed.insert(changed.end(), last.begin(), last.end());
    last = now;
    const auto changed_dev = disc::to_buffer(policy, changed);
    const auto rec_dev = disc::to_buffer(policy, rec);
    index.update(policy, rec_dev.view(), changed_dev.view());
    max_levels = std::max(max_levels, index.sizes().size() - 1);
    if (frame % 6 == 0 || frame == 59) check_queries(policy, index, rec, rng);
  }
  // 16 k ids pass base * fan = 4 k: the history reached a second level.
  REQUIRE(max_levels >= 2);
  const auto rec_dev = disc::to_buffer(policy, rec);
  index.rebuild(policy, rec_dev.view());
  const auto sizes = index.sizes();
  const auto alive = static_cast<std::size_t>(
      std::count_if(rec.begin(), rec.end(), [](const record& r) { return indexable(r); }));
  REQUIRE(sizes.back() == 0);  // the pending list is empty after a rebuild
  std::size_t held = 0;
  for (std::size_t k = 0; k + 1 < sizes.size(); ++k)
    held += sizes[k];
  REQUIRE(held == alive);  // every alive instance with a box, once, no stale entry
  check_queries(policy, index, rec, rng);
}

TEMPLATE_TEST_CASE("broad phase edge cases", "[map][broad]", DISC_TEST_POLICIES) {
  using namespace map_broad_phase_test;
  const auto policy = disc_test::make_policy<TestType>();
  disc::detail::box_index<disc::memory_space_t<TestType>> index(policy);
  std::vector<record> rec;
  std::mt19937_64 rng(7);
  check_queries(policy, index, rec, rng);  // empty index, empty map
  record r;
  r.alive = 1;
  r.box = {{0, 0, 0}, {1, 1, 1}};
  rec.push_back(r);
  const auto rec_dev = disc::to_buffer(policy, rec);
  const std::vector<std::uint32_t> one{0};
  index.update(policy, rec_dev.view(), disc::to_buffer(policy, one).view());
  // Touching counts; a margin closes a gap exactly up to its size.
  const std::vector<box> touching{{{1, 0, 0}, {2, 1, 1}}}, gap{{{1.5f, 0, 0}, {2, 1, 1}}};
  const auto t = disc::to_buffer(policy, touching), g = disc::to_buffer(policy, gap);
  REQUIRE(disc::to_host(policy, index.candidates(policy, rec_dev.view(), t.view(), 0.0f).instances)
          == one);
  REQUIRE(index.candidates(policy, rec_dev.view(), g.view(), 0.25f).instances.size() == 0);
  REQUIRE(disc::to_host(policy, index.candidates(policy, rec_dev.view(), g.view(), 0.5f).instances)
          == one);
  REQUIRE(index.candidates(policy, rec_dev.view(), {}, 1.0f).pairs.size() == 0);  // no queries
}
