// The mapper's bounded stages against their definitions on seeded random scenes: the frame's
// region of the active instances (detail::region_items: instance voxels inside paired segment
// boxes, then segment voxels) and the changed components' voxel sets built by merging
// (detail::plan_frame, then detail::gather_component_voxels: the sorted union of every member's
// voxels, with hit counts summed over the members and saturating, and its box); and the
// voxels every two nodes share (detail::overlap_pairs) against a count over sets.
#include "../support/test_support.hpp"

#include <disc/map/detail/component_voxels.hpp>
#include <disc/map/detail/overlap.hpp>
#include <disc/map/detail/region.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace map_components_test {

using key = disc::voxel_key;
using box = disc::aabb<float>;
constexpr float voxel = 0.05f;

/// Voxel sets in CSR form with their cube boxes: instances (records over one heap) and segments.
struct scene {
  std::vector<std::vector<key>> instances, segments;
  std::vector<disc::instance_record> records;
  std::vector<key> heap, seg_keys;
  std::vector<std::uint16_t> hits;  ///< parallel to heap
  std::vector<std::uint32_t> seg_begin, seg_count;
  std::vector<box> seg_boxes;
};

box cubes_of(const std::vector<key>& v) {
  box b = box::empty();
  for (const key k : v) {
    const disc::vec3f lo = k.corner(voxel);
    b = disc::merge(b, box{lo, lo + disc::vec3f{voxel, voxel, voxel}});
  }
  return b;
}

/// A random blob of voxels around a random centre (negative coordinates included), sorted and
/// unique; `flat` makes a one-voxel-thick wall, which stresses the slab search.
/// `at` shifts the scene (to the ends of the coordinate range, within 11 voxels).
std::vector<key> random_set(std::mt19937_64& rng, int max_size, bool flat, disc::vec3<int> at) {
  std::uniform_int_distribution<int> c(-5, 5), e(0, 6), n(0, max_size);
  const int cx = at.x + c(rng), cy = at.y + c(rng), cz = at.z + c(rng), ex = e(rng), ey = e(rng),
            ez = flat ? 0 : e(rng);
  std::set<key> s;
  for (int i = n(rng); i > 0; --i) {
    std::uniform_int_distribution<int> dx(-ex, ex), dy(-ey, ey), dz(-ez, ez);
    s.insert(key::pack(cx + dx(rng), cy + dy(rng), cz + dz(rng)));
  }
  return {s.begin(), s.end()};
}

scene random_scene(std::mt19937_64& rng, int instances, int segments, disc::vec3<int> at = {}) {
  scene sc;
  for (int i = 0; i < instances; ++i) {
    auto v = random_set(rng, 120, i % 3 == 0, at);
    if (v.empty()) v.push_back(key::pack(at.x + i, at.y, at.z));
    disc::instance_record r;
    r.voxel_begin = static_cast<std::uint32_t>(sc.heap.size());
    r.voxel_count = static_cast<std::uint32_t>(v.size());
    r.box = cubes_of(v);
    r.parent = static_cast<std::uint32_t>(i);
    r.alive = 1;
    r.observations = 1;
    sc.heap.insert(sc.heap.end(), v.begin(), v.end());
    // Mostly small counts, some near the top so that sums saturate.
    for (std::size_t k = 0; k < v.size(); ++k)
      sc.hits.push_back(rng() % 3 == 0 ? std::uint16_t(65534 + rng() % 2)
                                       : std::uint16_t(1 + rng() % 9));
    sc.records.push_back(r);
    sc.instances.push_back(std::move(v));
  }
  for (int s = 0; s < segments; ++s) {
    auto v = random_set(rng, 60, s % 4 == 1, at);
    if (v.empty()) v.push_back(key::pack(at.x, at.y + s, at.z));
    sc.seg_begin.push_back(static_cast<std::uint32_t>(sc.seg_keys.size()));
    sc.seg_count.push_back(static_cast<std::uint32_t>(v.size()));
    sc.seg_boxes.push_back(cubes_of(v));
    sc.seg_keys.insert(sc.seg_keys.end(), v.begin(), v.end());
    sc.segments.push_back(std::move(v));
  }
  return sc;
}

bool inside(key k, const box& b) {
  const disc::vec3f lo = k.corner(voxel), c = lo + disc::vec3f{voxel / 2, voxel / 2, voxel / 2};
  return c.x > b.min.x && c.x < b.max.x && c.y > b.min.y && c.y < b.max.y && c.z > b.min.z
         && c.z < b.max.z;
}

/// Device copies of a scene and the node view over `active` instances and every segment.
template <class P>
struct device_scene {
  using M = disc::memory_space_t<P>;
  disc::buffer<disc::instance_record, M> records;
  disc::buffer<key, M> heap, seg_keys;
  disc::buffer<std::uint16_t, M> hits;
  disc::buffer<std::uint32_t, M> active, seg_begin, seg_count;
  disc::buffer<box, M> seg_boxes;

  device_scene(const P& p, const scene& sc, const std::vector<std::uint32_t>& act)
      : records(disc::to_buffer(p, sc.records)),
        heap(disc::to_buffer(p, sc.heap)),
        seg_keys(disc::to_buffer(p, sc.seg_keys)),
        hits(disc::to_buffer(p, sc.hits)),
        active(disc::to_buffer(p, act)),
        seg_begin(disc::to_buffer(p, sc.seg_begin)),
        seg_count(disc::to_buffer(p, sc.seg_count)),
        seg_boxes(disc::to_buffer(p, sc.seg_boxes)) {}
  /// Without segment boxes the nodes' extent is unknown (bring_voxels sorts twice).
  disc::detail::node_voxels nodes(bool with_boxes = true) const {
    return {active.view(),    records.view(),
            heap.view(),      hits.view(),
            seg_begin.view(), seg_count.view(),
            seg_keys.view(),  with_boxes ? seg_boxes.view() : disc::view<const box>{}};
  }
};

}  // namespace map_components_test

TEMPLATE_TEST_CASE("region items are the instance voxels inside paired segment boxes",
                   "[map][region]", DISC_TEST_POLICIES) {
  using namespace map_components_test;
  const auto policy = disc_test::make_policy<TestType>();
  std::mt19937_64 rng(2026);
  std::size_t clipped = 0;  // instance items over all rounds: the test must exercise the clip
  std::size_t repeats = 0;  // repeated items over all rounds: overlap_pairs must meet them
  std::size_t framed = 0;   // rounds named by frame code
  for (int round = 0; round < 40; ++round) {
    const int n_inst = round == 0 ? 0 : static_cast<int>(rng() % 12) + 1;
    const int n_seg = round == 1 ? 0 : static_cast<int>(rng() % 8) + 1;
    const scene sc = random_scene(rng, n_inst, n_seg);
    std::vector<std::uint64_t> pairs;  // a random subset of the box-intersecting pairs
    for (int i = 0; i < n_inst; ++i)
      for (int s = 0; s < n_seg; ++s)
        if (disc::intersects(sc.records[i].box, sc.seg_boxes[s]) && rng() % 4 != 0)
          pairs.push_back(std::uint64_t(i) << 32 | std::uint64_t(s));
    std::vector<std::uint32_t> active;
    for (const auto p : pairs)
      if (active.empty() || active.back() != p >> 32) active.push_back(std::uint32_t(p >> 32));
    std::set<std::pair<std::uint64_t, std::uint32_t>> expect;
    for (const auto p : pairs) {
      const auto i = std::uint32_t(p >> 32), s = std::uint32_t(p & 0xffffffffu);
      const auto node =
          std::uint32_t(std::lower_bound(active.begin(), active.end(), i) - active.begin());
      for (const key k : sc.instances[i])
        if (inside(k, sc.seg_boxes[s])) expect.insert({k.bits, node});
    }
    clipped += expect.size();
    for (std::size_t s = 0; s < sc.segments.size(); ++s)
      for (const key k : sc.segments[s])
        expect.insert({k.bits, std::uint32_t(active.size() + s)});
    const device_scene<TestType> d(policy, sc, active);
    const auto pairs_dev = disc::to_buffer(policy, pairs);
    const disc::detail::region_pairs rp{pairs_dev.view(), d.seg_boxes.view(), d.records.view(),
                                        d.heap.view(), voxel};
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> keys;
    disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> owners;
    const std::size_t seg_total = sc.seg_keys.size();
    // Odd rounds name voxels by key, even ones by frame code over the segments' voxel bounds
    // (as the mapper does with the frame's), which every item lies in.
    disc::vec3<std::int32_t> lo{1, 1, 1}, hi{0, 0, 0};
    for (std::size_t i = 0; i < sc.seg_keys.size(); ++i) {
      lo = i == 0 ? sc.seg_keys[i].coordinates() : disc::min(lo, sc.seg_keys[i].coordinates());
      hi = i == 0 ? sc.seg_keys[i].coordinates() : disc::max(hi, sc.seg_keys[i].coordinates());
    }
    const auto coder =
        round % 2 == 0 ? disc::detail::region_coder::of(lo, hi) : disc::detail::region_coder{};
    framed += coder.framed;
    disc::detail::region_items(policy, rp, d.nodes(), seg_total, coder, keys, owners);
    const auto hk = disc::to_host(policy, keys);
    const auto ho = disc::to_host(policy, owners);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> got;
    for (std::size_t j = 0; j < hk.size(); ++j)
      got.emplace_back(coder.framed ? coder.code.decode(std::uint32_t(hk[j])).bits : hk[j], ho[j]);
    CAPTURE(round, n_inst, n_seg, pairs.size());
    // Sorted by (voxel, node); an instance voxel inside two of its pairs' boxes may repeat.
    REQUIRE(std::is_sorted(got.begin(), got.end()));
    repeats += got.size();
    got.erase(std::unique(got.begin(), got.end()), got.end());
    repeats -= got.size();
    REQUIRE(got
            == std::vector<std::pair<std::uint64_t, std::uint32_t>>(expect.begin(), expect.end()));
  }
  REQUIRE(clipped > 500);
  REQUIRE(repeats > 0);
  REQUIRE(framed > 10);
}

TEMPLATE_TEST_CASE("region items refuse frame bounds that a pair's box leaves", "[map][region]",
                   DISC_TEST_POLICIES) {
  // The mapper sizes the slabs by the frame's x columns without reading their count; bounds
  // narrower than the pairs' boxes must throw, not write past the slabs.
  using namespace map_components_test;
  const auto policy = disc_test::make_policy<TestType>();
  std::mt19937_64 rng(77);
  int refused = 0;
  for (int round = 0; round < 20; ++round) {
    const scene sc = random_scene(rng, 6, 4);
    std::vector<std::uint64_t> pairs;
    std::size_t slabs = 0;
    for (std::uint32_t i = 0; i < 6; ++i)
      for (std::uint32_t s = 0; s < 4; ++s)
        if (disc::intersects(sc.records[i].box, sc.seg_boxes[s])) {
          pairs.push_back(std::uint64_t(i) << 32 | s);
          slabs += (disc::detail::voxel_range::of(sc.seg_boxes[s], voxel)
                    & disc::detail::voxel_range::of(sc.records[i].box, voxel))
                       .slabs();
        }
    std::vector<std::uint32_t> active;
    for (const auto p : pairs)
      if (active.empty() || active.back() != p >> 32) active.push_back(std::uint32_t(p >> 32));
    disc::vec3<std::int32_t> lo = sc.seg_keys[0].coordinates(), hi = lo;
    for (const key k : sc.seg_keys)
      lo = disc::min(lo, k.coordinates()), hi = disc::max(hi, k.coordinates());
    const auto coder = disc::detail::region_coder::of(lo, {lo.x, hi.y, hi.z});  // one x column
    const device_scene<TestType> d(policy, sc, active);
    const auto pairs_dev = disc::to_buffer(policy, pairs);
    const disc::detail::region_pairs rp{pairs_dev.view(), d.seg_boxes.view(), d.records.view(),
                                        d.heap.view(), voxel};
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> keys;
    disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> owners;
    const auto run = [&] {
      disc::detail::region_items(policy, rp, d.nodes(), sc.seg_keys.size(), coder, keys, owners);
    };
    CAPTURE(round, pairs.size(), slabs);
    if (slabs > pairs.size()) {
      REQUIRE_THROWS_WITH(run(), Catch::Contains("leaves the frame's voxel bounds"));
      ++refused;
    } else {
      REQUIRE_NOTHROW(run());
    }
  }
  REQUIRE(refused > 5);
}

TEMPLATE_TEST_CASE("overlap pairs count the voxels every two nodes share", "[map][region]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  std::mt19937_64 rng(4242);
  for (int round = 0; round < 60; ++round) {
    // Round 0 has no items, round 1 one, round 2 one voxel of every node (a long run), the
    // rest random items over few voxels, with repeats (as region_items leaves them).
    const std::uint32_t nodes = round == 2 ? 64 : std::uint32_t(1 + rng() % 40);
    const std::size_t n = round == 0 ? 0 : round == 1 ? 1 : round == 2 ? 64 : rng() % 400;
    const std::uint64_t voxels = 1 + rng() % 30;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> items;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t k = round == 2 ? 7 : (rng() % voxels) * 0x9e3779b97f4a7c15ull;
      items.emplace_back(k, round == 2 ? std::uint32_t(i) : std::uint32_t(rng() % nodes));
    }
    std::sort(items.begin(), items.end());
    std::map<std::uint64_t, std::set<std::uint32_t>> owners_of;
    for (const auto& [k, o] : items)
      owners_of[k].insert(o);
    std::map<std::uint64_t, std::uint32_t> expect;
    for (const auto& [k, os] : owners_of)
      for (auto a = os.begin(); a != os.end(); ++a)
        for (auto b = std::next(a); b != os.end(); ++b)
          ++expect[std::uint64_t(*a) << 32 | *b];
    std::vector<std::uint64_t> hk;
    std::vector<std::uint32_t> ho;
    for (const auto& [k, o] : items) {
      hk.push_back(k);
      ho.push_back(o);
    }
    const disc::buffer<std::uint64_t, M> keys = disc::to_buffer(policy, hk);
    const disc::buffer<std::uint32_t, M> owners = disc::to_buffer(policy, ho);
    const auto ov = disc::detail::overlap_pairs(policy, keys, owners, nodes);
    CAPTURE(round, n, nodes);
    REQUIRE(ov.size == expect.size());
    REQUIRE(ov.pairs.size() == ov.size);
    REQUIRE(ov.shared.size() == ov.size);
    const auto gp = disc::to_host(policy, ov.pairs);
    const auto gs = disc::to_host(policy, ov.shared);
    std::size_t j = 0;
    for (const auto& [p, c] : expect) {
      REQUIRE(gp[j] == p);
      REQUIRE(gs[j] == c);
      ++j;
    }
  }
}

TEMPLATE_TEST_CASE("component voxels are the sorted union of their members", "[map][region]",
                   DISC_TEST_POLICIES) {
  using namespace map_components_test;
  const auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  std::mt19937_64 rng(77);
  std::size_t merged = 0;     // components holding several instances: the merges must be exercised
  std::size_t saturated = 0;  // sums past 65535: saturation must be exercised
  constexpr int lo = key::min_coordinate + 11, hi = key::max_coordinate - 11;
  const disc::vec3<int> places[] = {{0, 0, 0}, {hi, lo, 0}, {lo, lo, lo}, {hi, hi, hi}};
  for (int round = 0; round < 48; ++round) {
    const int n_inst = static_cast<int>(rng() % 10), n_seg = static_cast<int>(rng() % 8);
    const scene sc = random_scene(rng, n_inst, n_seg, places[round % 4]);
    const bool boxed = round % 8 < 4;   // with the nodes' boxes: one sort of the pairs
    std::vector<std::uint32_t> active;  // a random subset of the instances
    for (int i = 0; i < n_inst; ++i)
      if (rng() % 3 != 0) active.push_back(std::uint32_t(i));
    // Random components over the nodes; the survivor is the smallest instance id, else a new id.
    const auto a = std::uint32_t(active.size()), nodes = a + std::uint32_t(n_seg);
    std::vector<std::uint32_t> comp(nodes);
    for (auto& c : comp)
      c = std::uint32_t(rng() % (nodes / 2 + 1));
    const auto first_new = std::uint32_t(n_inst);
    std::vector<std::vector<std::uint32_t>> members(nodes);
    for (std::uint32_t n = 0; n < nodes; ++n)
      members[comp[n]].push_back(n);
    // Roots as unite_nodes leaves them: every node points to its component's smallest node.
    std::vector<std::uint32_t> root(nodes);
    for (std::uint32_t n = 0; n < nodes; ++n)
      root[n] = members[comp[n]][0];
    const auto untouched = [&](std::uint32_t n) {
      return members[comp[n]].size() == 1 && n < a;
    };
    // Survivors: the root instance's id, else new ids in the order of the root segments.
    std::uint32_t next_new = first_new;
    std::vector<std::uint32_t> surv_of(nodes, 0);
    for (std::uint32_t n = 0; n < nodes; ++n)
      if (root[n] == n && !untouched(n)) surv_of[n] = n < a ? active[n] : next_new++;
    std::vector<std::uint32_t> changed, survivor, merged_at;
    std::size_t associated = 0, base_voxels = 0, brought_voxels = 0, old_voxels = 0;
    std::map<std::uint32_t, std::map<std::uint64_t, std::uint32_t>> expect;  // voxel -> hits
    std::set<std::uint32_t> fused_into, merged_into;  // the banks' distinct targets
    for (std::uint32_t n = 0; n < nodes; ++n) {
      if (untouched(n)) continue;
      if (root[n] != n) (n < a ? merged_into : fused_into).insert(surv_of[root[n]]);
      const auto& v = n < a ? sc.instances[active[n]] : sc.segments[n - a];
      if (n < a && root[n] != n) merged_at.push_back(std::uint32_t(changed.size()));
      merged += n < a && root[n] != n;
      associated += n >= a && root[n] < a;
      (n < a && root[n] == n ? base_voxels : brought_voxels) += v.size();
      old_voxels += n < a ? v.size() : 0;
      changed.push_back(n);
      survivor.push_back(surv_of[root[n]]);
      for (std::size_t k = 0; k < v.size(); ++k) {
        const std::uint32_t h = n < a ? sc.hits[sc.records[active[n]].voxel_begin + k] : 1u;
        auto& sum = expect[surv_of[root[n]]][v[k].bits];
        saturated += sum + h > 65535;
        sum = std::min<std::uint32_t>(sum + h, 65535);
      }
    }
    const device_scene<TestType> d(policy, sc, active);
    const disc::detail::node_components<M> comps{
        disc::to_buffer(policy, root), disc::to_buffer(policy, std::vector<std::uint32_t>{7})};
    const auto plan = disc::detail::plan_frame(policy, d.nodes(boxed), comps, first_new);
    CAPTURE(round, n_inst, n_seg, changed.size(), boxed);
    const auto code = disc::detail::pair_sort_code::of(plan.brought_box, voxel, plan.id_bits());
    CHECK(code.fits == (brought_voxels > 0 && (boxed || n_seg == 0)));  // segments are brought
    CHECK(disc::to_host(policy, plan.nodes) == changed);
    CHECK(disc::to_host(policy, plan.survivor) == survivor);
    CHECK(disc::to_host(policy, plan.merged_at) == merged_at);
    CHECK(plan.new_instances == next_new - first_new);
    CHECK(plan.id_end == next_new);
    CHECK(plan.unions == (nodes > 0 ? 7u : 0u));  // without nodes there is nothing to unite
    CHECK(plan.associated == associated);
    CHECK(plan.base_voxels == base_voxels);
    CHECK(plan.brought_voxels == brought_voxels);
    CHECK(plan.old_voxels == old_voxels);
    CHECK(plan.fused_targets == fused_into.size());
    CHECK(plan.merged_targets == merged_into.size());
    const auto cv =
        disc::detail::gather_component_voxels(policy, d.nodes(boxed), plan, first_new, voxel);
    const auto keys = disc::to_host(policy, cv.keys);
    const auto hits = disc::to_host(policy, cv.hits);
    REQUIRE(hits.size() == keys.size());
    const auto survivors = disc::to_host(policy, plan.survivors);
    const auto start = disc::to_host(policy, cv.start);
    const auto boxes = disc::to_host(policy, cv.boxes);
    REQUIRE(survivors.size() == expect.size());
    REQUIRE(start.size() == survivors.size() + 1);
    std::size_t p = 0;
    for (const auto& [s, counted] : expect) {
      REQUIRE(survivors[p] == s);
      std::vector<std::uint64_t> want;
      std::vector<std::uint16_t> want_hits;
      for (const auto& [k, h] : counted) {
        want.push_back(k);
        want_hits.push_back(std::uint16_t(h));
      }
      REQUIRE(std::vector<std::uint64_t>(keys.begin() + start[p], keys.begin() + start[p + 1])
              == want);
      REQUIRE(std::vector<std::uint16_t>(hits.begin() + start[p], hits.begin() + start[p + 1])
              == want_hits);
      std::vector<key> as_keys;
      for (const auto b : want)
        as_keys.push_back(key{b});
      const box wb = cubes_of(as_keys);
      REQUIRE((boxes[p].min.x == wb.min.x && boxes[p].min.y == wb.min.y
               && boxes[p].min.z == wb.min.z && boxes[p].max.x == wb.max.x
               && boxes[p].max.y == wb.max.y && boxes[p].max.z == wb.max.z));
      ++p;
    }
    REQUIRE(start.back() == keys.size());
  }
  REQUIRE(merged > 10);
  REQUIRE(saturated > 10);
}

TEST_CASE("pair sort keys order pairs by survivor, then voxel", "[map][region]") {
  using namespace map_components_test;
  using disc::detail::pair_sort_code;
  std::mt19937_64 rng(78);
  constexpr int lo = key::min_coordinate, hi = key::max_coordinate;
  // Boxes at the ends of the range, flat, one voxel, and the whole range on one axis.
  const std::pair<disc::vec3<int>, disc::vec3<int>> spans[] = {
      {{-3, 0, 5}, {9, 4, 5}},
      {{lo, lo, lo}, {lo + 20, lo + 3, lo + 40}},
      {{hi - 7, hi - 7, hi - 7}, {hi, hi, hi}},
      {{2, 2, 2}, {2, 2, 2}},
      {{lo, -1, 0}, {hi, 1, 3}}};
  for (const auto& [a, b] : spans) {
    std::vector<key> corners{key::pack(a.x, a.y, a.z), key::pack(b.x, b.y, b.z)};
    const pair_sort_code code = pair_sort_code::of(cubes_of(corners), voxel, 12);
    REQUIRE(code.fits);
    std::vector<std::pair<std::uint32_t, key>> pairs;
    for (int i = 0; i < 400; ++i) {
      const auto pick = [&](int l, int h) {
        return std::uniform_int_distribution<int>(l, h)(rng);
      };
      pairs.emplace_back(static_cast<std::uint32_t>(rng() % 4096),
                         key::pack(pick(a.x, b.x), pick(a.y, b.y), pick(a.z, b.z)));
    }
    pairs.push_back(pairs.front());  // a repeat
    std::size_t wide = 0, misordered = 0;
    for (const auto& x : pairs) {
      wide += code.bits < 64 && code.key(x.first, x.second) >> code.bits != 0;
      for (const auto& y : pairs) {
        const bool before = x.first != y.first ? x.first < y.first : x.second.bits < y.second.bits;
        misordered += before != (code.key(x.first, x.second) < code.key(y.first, y.second));
      }
    }
    CAPTURE(a.x, a.y, a.z, b.x, b.y, b.z, code.bits);
    CHECK(wide == 0);
    CHECK(misordered == 0);
  }
  // An unknown extent, or a range without a 32-bit code, takes the two-sort path.
  CHECK_FALSE(pair_sort_code::of(disc::detail::node_voxels::everywhere(), voxel, 12).fits);
  CHECK_FALSE(pair_sort_code::of(box::empty(), voxel, 12).fits);
  const std::vector<key> far{key::pack(lo, lo, lo), key::pack(hi, hi, hi)};
  CHECK_FALSE(pair_sort_code::of(cubes_of(far), voxel, 1).fits);  // no 32-bit code
}
