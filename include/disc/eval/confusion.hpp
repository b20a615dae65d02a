// disc::eval::confusion_matrix: per-point counts of (ground-truth class, predicted class), the
// input of every dense semantic-segmentation metric, accumulated in bulk on either backend.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/accessible.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/numeric.hpp>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace disc::eval {

/// The label of a point that has none (no ground truth, or no prediction).
inline constexpr std::int32_t unlabelled = -1;

/// Counts of points by (ground-truth class, predicted class) over `classes()` classes; rows are
/// ground truth, columns predictions, as in the published protocols. A point whose ground truth
/// is unlabelled is not counted; a labelled point whose prediction is unlabelled goes to a
/// separate "no prediction" count of its row (a miss of that class, in no column). `present(c)`
/// says that class c occurs in the scene's ground truth (rows with points are always present;
/// point_cloud_confusion also marks classes of ground-truth points that no prediction reached).
class confusion_matrix {
 public:
  confusion_matrix() = default;
  explicit confusion_matrix(std::size_t classes)
      : classes_(classes), counts_(classes * (classes + 1), 0), present_(classes, 0) {}

  [[nodiscard]] std::size_t classes() const noexcept { return classes_; }
  /// Points of ground truth `gt` predicted as `pred` (pred == unlabelled: with no prediction).
  [[nodiscard]] std::uint64_t operator()(std::size_t gt, std::int32_t pred) const {
    return counts_[index(gt, pred)];
  }
  /// Adds `n` points of ground truth `gt` predicted as `pred` (or unlabelled), marking gt present.
  void add(std::size_t gt, std::int32_t pred, std::uint64_t n = 1) {
    counts_[index(gt, pred)] += n;
    present_[gt] = 1;
  }
  void mark_present(std::size_t c) { present_.at(c) = 1; }
  [[nodiscard]] bool present(std::size_t c) const { return present_.at(c) != 0; }

  /// All points of ground truth c, the unpredicted ones included.
  [[nodiscard]] std::uint64_t row_sum(std::size_t c) const {
    std::uint64_t s = 0;
    for (std::size_t j = 0; j <= classes_; ++j)
      s += counts_[c * (classes_ + 1) + j];
    return s;
  }
  /// All points predicted as c.
  [[nodiscard]] std::uint64_t column_sum(std::size_t c) const {
    std::uint64_t s = 0;
    for (std::size_t i = 0; i < classes_; ++i)
      s += counts_[i * (classes_ + 1) + c];
    return s;
  }
  /// All counted points.
  [[nodiscard]] std::uint64_t total() const {
    std::uint64_t s = 0;
    for (auto v : counts_)
      s += v;
    return s;
  }
  /// Row-major classes x (classes + 1) counts; column `classes()` holds the unpredicted points.
  [[nodiscard]] std::span<const std::uint64_t> counts() const noexcept { return counts_; }

  /// Sums another scene's matrix into this one (the pooled "all scenes" matrix); presence is
  /// the union. Throws `disc::error` when the class counts differ.
  confusion_matrix& operator+=(const confusion_matrix& other) {
    require(other.classes_ == classes_, "disc::eval::confusion_matrix::operator+=",
            "matrices of " + std::to_string(classes_) + " and " + std::to_string(other.classes_)
                + " classes");
    for (std::size_t i = 0; i < counts_.size(); ++i)
      counts_[i] += other.counts_[i];
    for (std::size_t i = 0; i < classes_; ++i)
      present_[i] = static_cast<std::uint8_t>(present_[i] | other.present_[i]);
    return *this;
  }
  friend bool operator==(const confusion_matrix&, const confusion_matrix&) = default;

 private:
  [[nodiscard]] std::size_t index(std::size_t gt, std::int32_t pred) const {
    const std::size_t col = pred < 0 ? classes_ : static_cast<std::size_t>(pred);
    require(gt < classes_ && col <= classes_ && pred >= unlabelled, "disc::eval::confusion_matrix",
            "class out of range");
    return gt * (classes_ + 1) + col;
  }

  std::size_t classes_ = 0;
  std::vector<std::uint64_t> counts_;
  std::vector<std::uint8_t> present_;
};

namespace detail {

inline constexpr std::uint64_t no_bad_label = std::numeric_limits<std::uint64_t>::max();

/// i if label i is outside [-1, classes), else no_bad_label (reduced with minimum).
struct bad_label_index {
  const std::int32_t* labels;
  std::int32_t classes;
  DISC_HD std::uint64_t operator()(std::size_t i) const {
    const std::int32_t l = labels[i];
    return l < unlabelled || l >= classes ? static_cast<std::uint64_t>(i) : no_bad_label;
  }
};

/// Adds point i to its (gt, pred) cell; unlabelled ground truth is skipped.
struct count_pass {
  const std::int32_t* gt;
  const std::int32_t* pred;
  std::int32_t classes;
  unsigned long long* counts;
  DISC_HD void operator()(std::size_t i) const {
    const std::int32_t g = gt[i];
    if (g < 0) return;
    const std::int32_t p = pred[i] < 0 ? classes : pred[i];
    atomic_fetch_add(counts[static_cast<std::size_t>(g) * (classes + 1) + p], 1ull);
  }
};

/// Throws naming the first label of `labels` outside [-1, classes).
template <execution_policy P>
void check_labels(const P& policy, view<const std::int32_t> labels, std::size_t classes,
                  const char* where, const char* name) {
  const auto bad = transform_reduce(
      policy, labels.size(), bad_label_index{labels.data(), static_cast<std::int32_t>(classes)},
      no_bad_label, minimum{});
  if (bad == no_bad_label) return;
  const std::int32_t value = to_host(policy, labels.subview(bad, 1))[0];
  throw error(where, std::string(name) + " label " + std::to_string(value) + " at index "
                         + std::to_string(bad) + " is outside [-1, " + std::to_string(classes)
                         + ")");
}

}  // namespace detail

/// The confusion matrix of per-point labels `gt` and `pred` (int32, equal sizes, in the policy's
/// memory; -1 = unlabelled) over `classes` classes, counted with integer atomics (exact, the
/// same on both backends). Throws `disc::error` ("disc::eval::confusion: ...") for different
/// sizes, classes == 0 or >= 2^16, a label outside [-1, classes) (naming its index), or a view
/// the policy cannot reach. Blocks.
template <execution_policy P, viewable Gt, viewable Pred>
confusion_matrix confusion(const P& policy, Gt&& gt_arg, Pred&& pred_arg, std::size_t classes) {
  constexpr const char* where = "disc::eval::confusion";
  const auto gt = view<const std::int32_t>(as_view(gt_arg));
  const auto pred = view<const std::int32_t>(as_view(pred_arg));
  require(classes > 0 && classes < (1u << 16), where, "classes must be in [1, 65536)");
  disc::detail::require_equal_sizes(gt.size(), pred.size(), where, "gt", "pred");
  disc::detail::require_accessible(policy, gt, where, "gt");
  disc::detail::require_accessible(policy, pred, where, "pred");
  detail::check_labels(policy, gt, classes, where, "gt");
  detail::check_labels(policy, pred, classes, where, "pred");
  buffer<unsigned long long, memory_space_t<P>> counts(policy, classes * (classes + 1));
  fill(policy, counts, 0ull);
  for_each_index(policy, gt.size(),
                 detail::count_pass{gt.data(), pred.data(), static_cast<std::int32_t>(classes),
                                    counts.data()});
  const auto host_counts = to_host(policy, counts);
  confusion_matrix out(classes);
  for (std::size_t g = 0; g < classes; ++g) {
    for (std::size_t j = 0; j <= classes; ++j) {
      const auto n = host_counts[g * (classes + 1) + j];
      if (n != 0) out.add(g, j == classes ? unlabelled : static_cast<std::int32_t>(j), n);
    }
  }
  return out;
}

}  // namespace disc::eval
