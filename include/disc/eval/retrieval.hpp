// Object retrieval under the HOV-SG protocol (HM3DSEM): per-query ranks of the true class,
// Acc@k and AUC_top-k, the cosine rankings that produce the ranks, and the whole evaluation
// from an object overlap matrix (host code; see object_overlap.hpp for the overlaps).
#pragma once

#include <disc/core/error.hpp>
#include <disc/eval/hungarian.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace disc::eval {

/// HOV-SG's k values for Acc@k.
inline std::vector<std::size_t> hovsg_top_ks() {
  return {5, 10, 25, 100, 250, 500};
}

/// Acc@k for each k of `ks`, AUC_top-k, the number of queries and of classes.
struct retrieval_scores {
  std::vector<std::size_t> ks;
  std::vector<double> accuracy;
  double auc = std::numeric_limits<double>::quiet_NaN();
  std::size_t queries = 0;
  std::size_t classes = 0;
};

namespace detail {
inline void check_ranks(std::span<const std::size_t> ranks, std::size_t classes,
                        const char* where) {
  for (std::size_t q = 0; q < ranks.size(); ++q) {
    require(ranks[q] <= classes, where,
            "rank " + std::to_string(ranks[q]) + " of query " + std::to_string(q) + " exceeds the "
                + std::to_string(classes) + " classes");
  }
}
/// hits[k] = the number of queries of rank in [1, k], for k in [0, classes].
inline std::vector<std::size_t> cumulative_hits(std::span<const std::size_t> ranks,
                                                std::size_t classes) {
  std::vector<std::size_t> hits(classes + 1, 0);
  for (std::size_t r : ranks)
    if (r != 0) ++hits[r];
  for (std::size_t k = 1; k <= classes; ++k)
    hits[k] += hits[k - 1];
  return hits;
}
}  // namespace detail

/// The fraction of queries whose true class ranks in the top k (ranks are 1-based; 0 means the
/// class was not ranked: never a hit). NaN for no queries.
inline double accuracy_at_k(std::span<const std::size_t> ranks, std::size_t k) {
  if (ranks.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::size_t hits = 0;
  for (std::size_t r : ranks)
    hits += r != 0 && r <= k;
  return static_cast<double>(hits) / static_cast<double>(ranks.size());
}

/// Acc@k for `ks` and AUC_top-k = the trapezoid integral of Acc(k) over k = 0, step, 2 step, ...
/// (every multiple of `step` below `classes`, Acc(0) = 0), divided by `classes`: a perfect
/// ranking scores (s J - s / 2) / K, s J the largest multiple of s = step below K = classes
/// (1615 / 1624 for HM3DSEM), just below 1. Throws
/// `disc::error` ("disc::eval::retrieval_metrics: ...") for classes == 0, step == 0 or a rank
/// above classes. No queries give NaN figures.
inline retrieval_scores retrieval_metrics(std::span<const std::size_t> ranks, std::size_t classes,
                                          std::vector<std::size_t> ks = hovsg_top_ks(),
                                          std::size_t step = 10) {
  constexpr const char* where = "disc::eval::retrieval_metrics";
  require(classes > 0, where, "classes must be at least 1");
  require(step > 0, where, "step must be at least 1");
  detail::check_ranks(ranks, classes, where);
  retrieval_scores s{
      std::move(ks), {}, std::numeric_limits<double>::quiet_NaN(), ranks.size(), classes};
  for (std::size_t k : s.ks)
    s.accuracy.push_back(accuracy_at_k(ranks, k));
  if (ranks.empty()) return s;
  const auto hits = detail::cumulative_hits(ranks, classes);
  const auto n = static_cast<double>(ranks.size());
  double area = 0;
  for (std::size_t k = step; k < classes; k += step) {
    const double lo = static_cast<double>(hits[k - step]) / n;
    const double hi = static_cast<double>(hits[k]) / n;
    area += 0.5 * (lo + hi) * static_cast<double>(step);
  }
  s.auc = area / static_cast<double>(classes);
  return s;
}

/// The 1-based position of `true_class` in `ranking` (class ids, best first; a full ranking or
/// a top-L prefix), 0 when it is not there.
inline std::size_t rank_in(std::span<const std::int32_t> ranking, std::int32_t true_class) {
  for (std::size_t i = 0; i < ranking.size(); ++i)
    if (ranking[i] == true_class) return i + 1;
  return 0;
}

/// The 1-based rank of class `true_class` by descending `scores` (one per class), ties to the
/// smaller class id (a stable descending sort): 1 + #{j: s_j > s_t} + #{j < t: s_j == s_t}.
/// Throws `disc::error` ("disc::eval::rank_of: ...") for a NaN score or a class out of range.
inline std::size_t rank_of(std::span<const double> scores, std::int32_t true_class) {
  constexpr const char* where = "disc::eval::rank_of";
  require(true_class >= 0 && static_cast<std::size_t>(true_class) < scores.size(), where,
          "class " + std::to_string(true_class) + " is outside [0, " + std::to_string(scores.size())
              + ")");
  const auto t = static_cast<std::size_t>(true_class);
  std::size_t above = 0;
  for (std::size_t j = 0; j < scores.size(); ++j) {
    require(!std::isnan(scores[j]), where, "score " + std::to_string(j) + " is NaN");
    above += scores[j] > scores[t] || (scores[j] == scores[t] && j < t);
  }
  return above + 1;
}

/// The N x K row-major cosines between the rows of `features` (N x dims) and of `text`
/// (K x dims), accumulated in double; a zero row scores 0 against everything. Throws
/// `disc::error` ("disc::eval::cosine_matrix: ...") for dims == 0, sizes that are not
/// multiples of dims, or a non-finite value.
inline std::vector<double> cosine_matrix(std::span<const float> features,
                                         std::span<const float> text, std::size_t dims) {
  constexpr const char* where = "disc::eval::cosine_matrix";
  require(dims > 0, where, "dims must be at least 1");
  require(features.size() % dims == 0 && text.size() % dims == 0, where,
          "features (" + std::to_string(features.size()) + ") and text ("
              + std::to_string(text.size())
              + ") must be multiples of dims = " + std::to_string(dims));
  auto check_finite = [&](std::span<const float> x, const char* name) {
    for (std::size_t i = 0; i < x.size(); ++i)
      require(std::isfinite(x[i]), where,
              std::string(name) + " value " + std::to_string(i) + " is not finite");
  };
  check_finite(features, "features");
  check_finite(text, "text");
  const std::size_t n = features.size() / dims, k = text.size() / dims;
  auto inv_norms = [&](std::span<const float> x, std::size_t rows) {
    std::vector<double> out(rows);
    for (std::size_t r = 0; r < rows; ++r) {
      double sq = 0;
      for (std::size_t c = 0; c < dims; ++c)
        sq += double(x[r * dims + c]) * double(x[r * dims + c]);
      out[r] = sq > 0 ? 1 / std::sqrt(sq) : 0;
    }
    return out;
  };
  const auto fn = inv_norms(features, n), tn = inv_norms(text, k);
  std::vector<double> out(n * k);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t t = 0; t < k; ++t) {
      double d = 0;
      for (std::size_t c = 0; c < dims; ++c)
        d += double(features[i * dims + c]) * double(text[t * dims + c]);
      out[i * k + t] = d * fn[i] * tn[t];
    }
  }
  return out;
}

/// Each object's class: the argmax of its cosine with the class texts over the `allowed`
/// classes (empty: all; ties to the smaller id) -- ConceptGraphs sets the logits of excluded
/// classes and of classes absent from the scene to -inf, which `allowed` expresses. -1 when no
/// class is allowed. Throws as cosine_matrix does, and for `allowed` not of K entries.
inline std::vector<std::int32_t> classify_by_cosine(std::span<const float> features,
                                                    std::span<const float> text, std::size_t dims,
                                                    std::span<const std::uint8_t> allowed = {}) {
  const auto s = cosine_matrix(features, text, dims);
  const std::size_t n = features.size() / dims, k = text.size() / dims;
  require(allowed.empty() || allowed.size() == k, "disc::eval::classify_by_cosine",
          "allowed has " + std::to_string(allowed.size()) + " entries for " + std::to_string(k)
              + " classes");
  std::vector<std::int32_t> out(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    double best = -INFINITY;
    for (std::size_t t = 0; t < k; ++t) {
      if (!allowed.empty() && allowed[t] == 0) continue;
      if (out[i] < 0 || s[i * k + t] > best) best = s[i * k + t], out[i] = std::int32_t(t);
    }
  }
  return out;
}

/// One matched (predicted, ground-truth) object pair of a retrieval evaluation.
struct retrieval_pair {
  std::uint32_t pred = 0;
  std::uint32_t gt = 0;
  double overlap = 0;
  std::size_t rank = 0;  ///< of the ground-truth class among all classes for the pred feature
};

struct retrieval_result {
  std::vector<retrieval_pair> pairs;
  retrieval_scores scores;
};

/// HOV-SG's object retrieval: the Hungarian matching of the P predicted to the G ground-truth
/// objects maximising `overlaps` (P x G row-major, from object_overlaps); every one of the
/// min(P, G) matched pairs counts, zero-overlap ones included; each pair's rank is that of its
/// ground-truth class (`gt_classes`, G ids in [0, K)) by cosine of its predicted feature
/// (`pred_features`, P x dims) with the K class texts (`text`, K x dims); then
/// retrieval_metrics over the ranks. Throws `disc::error` ("disc::eval::evaluate_retrieval:
/// ...") for inconsistent sizes, a class out of range, or as the steps do.
inline retrieval_result evaluate_retrieval(std::span<const double> overlaps, std::size_t pred,
                                           std::size_t gt, std::span<const float> pred_features,
                                           std::span<const float> text, std::size_t dims,
                                           std::span<const std::int32_t> gt_classes,
                                           std::vector<std::size_t> ks = hovsg_top_ks(),
                                           std::size_t step = 10) {
  constexpr const char* where = "disc::eval::evaluate_retrieval";
  require(dims > 0 && pred_features.size() == pred * dims, where,
          "pred_features has " + std::to_string(pred_features.size()) + " values, not "
              + std::to_string(pred) + " x dims");
  require(gt_classes.size() == gt, where,
          std::to_string(gt_classes.size()) + " ground-truth classes for " + std::to_string(gt)
              + " objects");
  require(!text.empty() && text.size() % dims == 0, where,
          "text has " + std::to_string(text.size()) + " values, not K x dims with K >= 1");
  const std::size_t k = text.size() / dims;
  for (std::size_t b = 0; b < gt; ++b) {
    require(gt_classes[b] >= 0 && static_cast<std::size_t>(gt_classes[b]) < k, where,
            "class " + std::to_string(gt_classes[b]) + " of ground-truth object "
                + std::to_string(b) + " is outside [0, " + std::to_string(k) + ")");
  }
  const assignment match = max_weight_assignment(overlaps, pred, gt);
  retrieval_result r;
  std::vector<float> matched;  // the matched objects' features, in row order
  for (std::size_t a = 0; a < pred; ++a) {
    if (match.row_to_col[a] < 0) continue;
    const auto b = static_cast<std::size_t>(match.row_to_col[a]);
    r.pairs.push_back(
        {static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), overlaps[a * gt + b], 0});
    const auto f = pred_features.subspan(a * dims, dims);
    matched.insert(matched.end(), f.begin(), f.end());
  }
  const auto s = cosine_matrix(matched, text, dims);
  std::vector<std::size_t> ranks;
  for (std::size_t q = 0; q < r.pairs.size(); ++q) {
    auto& p = r.pairs[q];
    p.rank = rank_of(std::span<const double>(s).subspan(q * k, k), gt_classes[p.gt]);
    ranks.push_back(p.rank);
  }
  r.scores = retrieval_metrics(ranks, k, std::move(ks), step);
  return r;
}

}  // namespace disc::eval
