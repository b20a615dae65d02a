// A 2-D occupancy grid over a floor or a room: free cells, rectangles blocked or freed by their
// cell centres, 8-connected breadth-first search. Shared by placement (connectivity checks) and
// the trajectory planner, so both agree on what is walkable.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <vector>

namespace disc::sim::detail {

struct point2 {
  float x = 0, y = 0;
};

/// A closed rectangle [x0, x1] x [y0, y1].
struct rect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  [[nodiscard]] rect inflated(float m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
  [[nodiscard]] bool contains(point2 p) const {
    return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1;
  }
};

/// True when the interiors of a and b intersect (touching rectangles do not overlap).
inline bool overlaps(const rect& a, const rect& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

class occupancy_grid {
 public:
  occupancy_grid() = default;
  /// A grid of `res`-sized cells covering `area`, every cell blocked. Cells lie on one world
  /// lattice (multiples of res), so a room's grid and its floor's grid agree cell by cell.
  occupancy_grid(rect area, float res)
      : kx_(static_cast<int>(std::floor(area.x0 / res))),
        ky_(static_cast<int>(std::floor(area.y0 / res))),
        res_(res),
        nx_(std::max(1, static_cast<int>(std::ceil(area.x1 / res)) - kx_)),
        ny_(std::max(1, static_cast<int>(std::ceil(area.y1 / res)) - ky_)),
        free_(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), 0) {}

  [[nodiscard]] int nx() const { return nx_; }
  [[nodiscard]] int ny() const { return ny_; }
  [[nodiscard]] point2 centre(int i, int j) const {
    return {(static_cast<float>(kx_ + i) + 0.5f) * res_,
            (static_cast<float>(ky_ + j) + 0.5f) * res_};
  }
  [[nodiscard]] std::size_t index(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_)
           + static_cast<std::size_t>(i);
  }
  [[nodiscard]] bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < nx_ && j < ny_; }
  [[nodiscard]] bool is_free(int i, int j) const { return inside(i, j) && free_[index(i, j)] != 0; }
  /// The cell holding p (may be outside the grid).
  void cell_of(point2 p, int& i, int& j) const {
    i = static_cast<int>(std::floor(p.x / res_)) - kx_;
    j = static_cast<int>(std::floor(p.y / res_)) - ky_;
  }
  [[nodiscard]] bool is_free(point2 p) const {
    int i, j;
    cell_of(p, i, j);
    return is_free(i, j);
  }
  /// Sets every cell whose centre lies in r (closed) to `value`.
  void set(const rect& r, bool value) {
    // Global lattice indices, so every grid makes the same decision for the same cell.
    const int i0 = std::max(0, static_cast<int>(std::ceil(r.x0 / res_ - 0.5f)) - kx_);
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor(r.x1 / res_ - 0.5f)) - kx_);
    const int j0 = std::max(0, static_cast<int>(std::ceil(r.y0 / res_ - 0.5f)) - ky_);
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor(r.y1 / res_ - 0.5f)) - ky_);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        free_[index(i, j)] = value ? 1 : 0;
  }

  /// Breadth-first search from `from`; the parent of every reached cell (-1: unreached, the
  /// start is its own parent). Empty when `from` is not free.
  [[nodiscard]] std::vector<std::int32_t> search(point2 from) const {
    std::vector<std::int32_t> parent(free_.size(), -1);
    int si, sj;
    cell_of(from, si, sj);
    if (!is_free(si, sj)) return {};
    std::deque<std::int32_t> queue{static_cast<std::int32_t>(index(si, sj))};
    parent[index(si, sj)] = static_cast<std::int32_t>(index(si, sj));
    while (!queue.empty()) {
      const std::int32_t c = queue.front();
      queue.pop_front();
      const int ci = c % nx_, cj = c / nx_;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int i = ci + di, j = cj + dj;
          if ((di == 0 && dj == 0) || !is_free(i, j)) continue;
          // Diagonal moves only between free orthogonal neighbours: no corner cutting.
          if (di != 0 && dj != 0 && (!is_free(ci + di, cj) || !is_free(ci, cj + dj))) continue;
          const std::size_t n = index(i, j);
          if (parent[n] >= 0) continue;
          parent[n] = c;
          queue.push_back(static_cast<std::int32_t>(n));
        }
    }
    return parent;
  }
  /// Whether every point in `pts` is free and reachable from the first.
  [[nodiscard]] bool connected(const std::vector<point2>& pts) const {
    if (pts.empty()) return true;
    const auto parent = search(pts[0]);
    if (parent.empty()) return false;
    for (const point2& p : pts) {
      int i, j;
      cell_of(p, i, j);
      if (!is_free(i, j) || parent[index(i, j)] < 0) return false;
    }
    return true;
  }
  /// The cell centres of a shortest 8-connected path from `from` to `to` (both snapped to their
  /// cells), empty when there is none.
  [[nodiscard]] std::vector<point2> path(point2 from, point2 to) const {
    const auto parent = search(from);
    int ti, tj;
    cell_of(to, ti, tj);
    if (parent.empty() || !is_free(ti, tj) || parent[index(ti, tj)] < 0) return {};
    std::vector<point2> out;
    for (std::int32_t c = static_cast<std::int32_t>(index(ti, tj));;) {
      out.push_back(centre(c % nx_, c / nx_));
      if (parent[static_cast<std::size_t>(c)] == c) break;
      c = parent[static_cast<std::size_t>(c)];
    }
    std::reverse(out.begin(), out.end());
    return out;
  }
  /// Whether the segment a-b stays in free cells (sampled every res / 4).
  [[nodiscard]] bool line_free(point2 a, point2 b) const {
    const float len = std::hypot(b.x - a.x, b.y - a.y);
    const int n = std::max(1, static_cast<int>(std::ceil(len / (res_ * 0.25f))));
    for (int k = 0; k <= n; ++k) {
      const float s = static_cast<float>(k) / static_cast<float>(n);
      if (!is_free(point2{a.x + s * (b.x - a.x), a.y + s * (b.y - a.y)})) return false;
    }
    return true;
  }

 private:
  int kx_ = 0, ky_ = 0;  ///< the first cell's global lattice index
  float res_ = 0.1f;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> free_;
};

}  // namespace disc::sim::detail
