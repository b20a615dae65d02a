// The neighbour grid of disc::dbscan: points sorted by (segment, cell), cells of side ~eps, and
// the lookups that visit every point of the 3 x 3 x 3 cells around a point.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace disc::detail {

/// The grid's cell side: eps enlarged by 2^-20 relative, so that two points that pass
/// `within_eps` (whose float differences may round down by 2^-24 relative) always fall into
/// cells at most one apart per axis, even after the rounding of the double divisions.
inline double dbscan_cell_side(float eps) {
  return double(eps) * (1.0 + 0x1p-20);
}

/// The neighbour predicate, identical on both backends: float differences, then squares and
/// sums in double. Products of floats are exact in double, so FMA contraction cannot change
/// the result; distance == eps counts.
DISC_HD inline bool within_eps(vec3f p, vec3f q, double eps2) {
  const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
  const double d2 = (double(dx) * double(dx) + double(dy) * double(dy)) + double(dz) * double(dz);
  return d2 <= eps2;
}

/// floor(p / side) per axis in double; false when outside the voxel_key range.
DISC_HD inline bool dbscan_cell(vec3f p, double side, vec3<std::int64_t>& out) {
  const double fx = std::floor(double(p.x) / side), fy = std::floor(double(p.y) / side),
               fz = std::floor(double(p.z) / side);
  constexpr double lo = voxel_key::min_coordinate, hi = voxel_key::max_coordinate;
  if (!(fx >= lo && fx <= hi && fy >= lo && fy <= hi && fz >= lo && fz <= hi)) return false;
  out = {static_cast<std::int64_t>(fx), static_cast<std::int64_t>(fy),
         static_cast<std::int64_t>(fz)};
  return true;
}

/// The cell key of a point already checked by census.
DISC_HD inline voxel_key dbscan_key(vec3f p, double side) {
  vec3<std::int64_t> c{};
  dbscan_cell(p, side, c);
  return voxel_key::pack(static_cast<std::int32_t>(c.x), static_cast<std::int32_t>(c.y),
                         static_cast<std::int32_t>(c.z));
}

/// First non-finite point, first point whose cell is out of range, and the cells' bounds.
struct dbscan_census {
  std::uint64_t first_non_finite = ~std::uint64_t(0);
  std::uint64_t first_out_of_range = ~std::uint64_t(0);
  vec3<std::int64_t> lo{voxel_key::max_coordinate, voxel_key::max_coordinate,
                        voxel_key::max_coordinate};
  vec3<std::int64_t> hi{voxel_key::min_coordinate, voxel_key::min_coordinate,
                        voxel_key::min_coordinate};
  DISC_HD friend dbscan_census operator+(dbscan_census a, dbscan_census b) {
    return {
        a.first_non_finite < b.first_non_finite ? a.first_non_finite : b.first_non_finite,
        a.first_out_of_range < b.first_out_of_range ? a.first_out_of_range : b.first_out_of_range,
        min(a.lo, b.lo), max(a.hi, b.hi)};
  }
};

/// Point i's census term: non-finite, out of the cell range, or its cell as both bounds.
struct cell_census_of {
  view<const vec3f> points;
  double side;
  DISC_HD dbscan_census operator()(std::size_t i) const {
    dbscan_census c;
    vec3<std::int64_t> cell{};
    if (!is_finite(points[i])) {
      c.first_non_finite = i;
    } else if (!dbscan_cell(points[i], side, cell)) {
      c.first_out_of_range = i;
    } else {
      c.lo = c.hi = cell;
    }
    return c;
  }
};

template <class P>
dbscan_census census_cells(const P& policy, view<const vec3f> points, double side) {
  return transform_reduce(policy, points.size(), cell_census_of{points, side}, dbscan_census{},
                          plus{});
}

/// Sorted positions [begin, end) of a run of points.
struct point_range {
  std::uint32_t begin = 0, end = 0;
};

/// Kernel-side view of the grid. Sorted position j holds point order[j].
struct grid_ref {
  view<const std::uint32_t> order;       ///< sorted position -> input index
  view<const vec3f> points;              ///< points in sorted order
  view<const std::uint32_t> cell_of;     ///< cell per sorted position
  view<const std::uint32_t> cell_seg;    ///< per cell: segment
  view<const std::uint64_t> cell_key;    ///< per cell: key bits
  view<const std::uint32_t> cell_start;  ///< per cell: first sorted position; one extra entry
  view<const point_range> columns;       ///< per cell: its 9 columns (see column)

  /// The first cell not less than (s, k).
  DISC_HD std::uint32_t lower(std::uint32_t s, std::uint64_t k) const {
    std::size_t lo = 0, hi = cell_seg.size();
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      const bool less = cell_seg[mid] < s || (cell_seg[mid] == s && cell_key[mid] < k);
      if (less)
        lo = mid + 1;
      else
        hi = mid;
    }
    return static_cast<std::uint32_t>(lo);
  }

  /// The sorted positions of the cells (x+dx, y+dy, z-1..z+1) of cell `cell`'s segment, column
  /// c in [0, 9): consecutive keys, hence one contiguous range, found by two binary searches.
  DISC_HD point_range search_column(std::uint32_t cell, int c) const {
    const voxel_key k{cell_key[cell]};
    const std::int64_t x = std::int64_t{k.x()} + c / 3 - 1, y = std::int64_t{k.y()} + c % 3 - 1;
    if (!voxel_key::in_range(x, y, 0)) return {};
    const std::int32_t z0 = k.z() > voxel_key::min_coordinate ? k.z() - 1 : k.z();
    const std::int32_t z1 = k.z() < voxel_key::max_coordinate ? k.z() + 1 : k.z();
    const auto xi = static_cast<std::int32_t>(x), yi = static_cast<std::int32_t>(y);
    const std::uint32_t s = cell_seg[cell];
    return {cell_start[lower(s, voxel_key::pack(xi, yi, z0).bits)],
            cell_start[lower(s, voxel_key::pack(xi, yi, z1).bits + 1)]};
  }

  /// Column c of sorted point j's cell, searched once per cell when the grid was built.
  DISC_HD void column(std::size_t j, int c, std::uint32_t& begin, std::uint32_t& end) const {
    const point_range r = columns[std::size_t{cell_of[j]} * 9 + static_cast<std::size_t>(c)];
    begin = r.begin;
    end = r.end;
  }
};

/// The grid's storage (see grid_ref).
template <class M>
struct sorted_grid {
  buffer<std::uint32_t, M> order;
  buffer<vec3f, M> points;
  buffer<std::uint32_t, M> cell_of;
  buffer<std::uint32_t, M> cell_seg;
  buffer<std::uint64_t, M> cell_key;
  buffer<std::uint32_t, M> cell_start;
  buffer<point_range, M> columns;

  grid_ref ref() const {
    return {order.view(),    points.view(),     cell_of.view(), cell_seg.view(),
            cell_key.view(), cell_start.view(), columns.view()};
  }
};

/// Writes kv[i] = point i's segment above its cell's code relative to lo (ny * nz cells per x),
/// the one-key sort of sort_by_segment_and_cell.
struct write_segment_cell_code {
  view<const vec3f> points;
  double side;
  vec3<std::int64_t> lo;
  std::uint64_t ny, nz;
  int cell_bits;
  view<const std::uint32_t> seg;
  view<std::uint64_t> kv;
  DISC_HD void operator()(std::size_t i) const {
    const voxel_key k = dbscan_key(points[i], side);
    const std::uint64_t code = (std::uint64_t(k.x() - lo.x) * ny + std::uint64_t(k.y() - lo.y)) * nz
                               + std::uint64_t(k.z() - lo.z);
    kv[i] = (cell_bits == 64 ? 0 : std::uint64_t(seg[i]) << cell_bits) | code;
  }
};

/// Writes kv[i] = the key bits of point i's cell.
struct write_cell_key_bits {
  view<const vec3f> points;
  double side;
  view<std::uint64_t> kv;
  DISC_HD void operator()(std::size_t i) const { kv[i] = dbscan_key(points[i], side).bits; }
};

/// Sorts the point ids by (segment, cell), stably. With one 64-bit key (segment above the
/// cell's frame-relative code) when both fit, else two stable passes: by cell key, then by
/// segment. Both give the same order. `seg[i]` is point i's segment.
template <class P, class M>
void sort_by_segment_and_cell(const P& policy, view<const vec3f> points,
                              view<const std::uint32_t> seg, std::size_t n_segments,
                              const dbscan_census& c, double side, buffer<std::uint32_t, M>& ids) {
  const std::size_t n = points.size();
  const std::uint64_t ny = std::uint64_t(c.hi.y - c.lo.y + 1),
                      nz = std::uint64_t(c.hi.z - c.lo.z + 1);
  const std::uint64_t cells = std::uint64_t(c.hi.x - c.lo.x + 1) * ny * nz;  // < 2^63
  const int cell_bits = std::bit_width(cells - 1);
  const int seg_bits = std::bit_width(std::uint64_t(n_segments) - 1);
  buffer<std::uint64_t, M> keys(policy, n);
  if (cell_bits + seg_bits <= 64) {
    for_each_indices(policy, sequence_loop(ids.view(), std::uint32_t{0}),
                     index_loop{n, write_segment_cell_code{points, side, c.lo, ny, nz, cell_bits,
                                                           seg, keys.view()}});
    sort_by_key_bits(policy, keys, ids, std::max(1, cell_bits + seg_bits));
    return;
  }
  for_each_indices(policy, sequence_loop(ids.view(), std::uint32_t{0}),
                   index_loop{n, write_cell_key_bits{points, side, keys.view()}});
  sort_by_key(policy, keys, ids);
  buffer<std::uint32_t, M> seg_keys(policy, n);
  gather(policy, ids, seg, seg_keys);
  sort_by_key_bits(policy, seg_keys, ids, key_bits_for(n_segments - 1));
}

/// Sorted point j of the grid: its point, segment and cell key, and head[j] = 1 where j > 0
/// starts a cell (a new segment or cell key), 0 elsewhere, so that the heads' inclusive scan is
/// the cell ids. Point j - 1's segment and key are recomputed, not read: one launch.
struct write_sorted_point {
  view<const std::uint32_t> order;
  view<const vec3f> in;
  view<const std::uint32_t> seg;
  double side;
  view<vec3f> points;
  view<std::uint32_t> ss;
  view<std::uint64_t> sk;
  view<std::uint32_t> head;
  DISC_HD void operator()(std::size_t j) const {
    const vec3f p = in[order[j]];
    const std::uint32_t s = seg[order[j]];
    const std::uint64_t k = dbscan_key(p, side).bits;
    points[j] = p;
    ss[j] = s;
    sk[j] = k;
    head[j] =
        j > 0 && (seg[order[j - 1]] != s || dbscan_key(in[order[j - 1]], side).bits != k) ? 1u : 0u;
  }
};

/// Whether sorted point j starts a cell (head as write_sorted_point leaves it).
struct is_cell_start {
  view<const std::uint32_t> head;
  DISC_HD bool operator()(std::uint32_t j) const { return j == 0 || head[j] != 0; }
};

/// Cell c of the grid, whose first sorted position the cell starts hold (`count` of them, a
/// value in device memory): its segment and key. The arrays are sized for one cell a point, so
/// nobody waits for the count; past it, sentinels (segment and key all ones, start n) that come
/// after every cell, so a search over all n entries ends where it would over the cells.
struct write_cell {
  view<const std::int64_t> count;
  view<const std::uint32_t> ss;
  view<const std::uint64_t> sk;
  view<std::uint32_t> start;  ///< n + 1 entries
  view<std::uint32_t> seg;
  view<std::uint64_t> key;
  DISC_HD void operator()(std::size_t c) const {
    if (c < static_cast<std::size_t>(count[0])) {
      seg[c] = ss[start[c]];
      key[c] = sk[start[c]];
      return;
    }
    if (c < seg.size()) {
      seg[c] = ~std::uint32_t{0};
      key[c] = ~std::uint64_t{0};
    }
    start[c] = static_cast<std::uint32_t>(seg.size());
  }
};

/// Writes cols[t] = column t % 9 of cell t / 9 (see grid_ref::search_column); empty for a
/// sentinel cell, which no point is in.
struct write_cell_column {
  grid_ref r;
  view<point_range> cols;
  DISC_HD void operator()(std::size_t t) const {
    if (r.cell_seg[t / 9] == ~std::uint32_t{0}) {
      cols[t] = {};
      return;
    }
    cols[t] = r.search_column(static_cast<std::uint32_t>(t / 9), static_cast<int>(t % 9));
  }
};

/// Builds the grid of `points` (checked by census_cells) for cells of side `side`.
template <class P, class M = memory_space_t<P>>
sorted_grid<M> build_grid(const P& policy, view<const vec3f> points, view<const std::uint32_t> seg,
                          std::size_t n_segments, const dbscan_census& c, double side) {
  const std::size_t n = points.size();
  sorted_grid<M> g{buffer<std::uint32_t, M>(policy, n),
                   buffer<vec3f, M>(policy, n),
                   buffer<std::uint32_t, M>(policy, n),
                   {},
                   {},
                   {},
                   {}};
  sort_by_segment_and_cell<P, M>(policy, points, seg, n_segments, c, side, g.order);
  buffer<std::uint32_t, M> segment(policy, n);
  buffer<std::uint64_t, M> key(policy, n);
  const auto ss = segment.view();
  const auto sk = key.view();
  for_each_index(policy, n,
                 write_sorted_point{g.order.view(), points, seg, side, g.points.view(), ss, sk,
                                    g.cell_of.view()});
  g.cell_start = buffer<std::uint32_t, M>(policy, n + 1);
  buffer<std::int64_t, M> cells(policy, 1);
  select_indices_into(policy, n, g.cell_start.view().first(n), is_cell_start{g.cell_of.view()},
                      cells.view());
  inclusive_scan(policy, g.cell_of, g.cell_of);
  g.cell_seg = buffer<std::uint32_t, M>(policy, n);
  g.cell_key = buffer<std::uint64_t, M>(policy, n);
  for_each_index(
      policy, n + 1,
      write_cell{cells.view(), ss, sk, g.cell_start.view(), g.cell_seg.view(), g.cell_key.view()});
  g.columns = buffer<point_range, M>(policy, n * 9);
  for_each_index(policy, n * 9, write_cell_column{g.ref(), g.columns.view()});
  return g;
}

}  // namespace disc::detail
