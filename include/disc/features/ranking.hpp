// Open-vocabulary queries against a feature bank: cosine scores by one GEMM, top-k instances per
// text query, and the best class per instance.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/features/detail/gemm.hpp>
#include <disc/features/detail/top_k.hpp>
#include <disc/features/feature_bank.hpp>
#include <disc/features/patch_grid.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace disc {

namespace detail {
/// out[r] = 1 / |row r of x| (0 for a zero row).
template <class T>
struct write_inverse_row_norm {
  view<const T> x;
  std::size_t channels;
  view<float> out;
  DISC_HD void operator()(std::size_t r) const {
    float sq = 0.0f;
    for (std::size_t c = 0; c < channels; ++c)
      sq += to_float(x[r * channels + c]) * to_float(x[r * channels + c]);
    out[r] = sq > 0.0f ? 1.0f / sqrtf(sq) : 0.0f;
  }
};

/// Row-wise inverse L2 norms (0 for a zero row, so its cosine scores are 0, not NaN).
template <execution_policy P, feature_scalar T>
void inverse_row_norms(const P& policy, view<const T> x, std::size_t channels, view<float> out) {
  for_each_index(policy, out.size(), write_inverse_row_norm<T>{x, channels, out});
}

/// ut[i] = text[i] * ti[i / c]: the text rows scaled to unit length before the GEMM.
struct write_unit_text {
  view<float> ut;
  view<const float> text, ti;
  std::size_t c;
  DISC_HD void operator()(std::size_t i) const { ut[i] = text[i] * ti[i / c]; }
};

/// scores[i] *= bi[i / t]: the GEMM's dot products divided by the bank rows' lengths.
struct scale_by_row_inverse {
  view<float> scores;
  view<const float> bi;
  std::size_t t;
  DISC_HD void operator()(std::size_t i) const { scores[i] *= bi[i / t]; }
};
}  // namespace detail

/// scores[i * T + t] = cos(features row i, text row t) for N = features.size() / channels
/// instances (float or half) and T = text.size() / channels text embeddings (float); all in the
/// policy's memory; zero rows score 0. On CUDA a half bank is multiplied on tensor cores with the
/// text rounded to half (scores then agree with float to about 1e-3). Throws `disc::error`
/// ("disc::cosine_scores: ...") on channels == 0, sizes that are not multiples of channels, an
/// `scores` not N x T, non-finite text, or a cuBLAS failure. Blocks.
template <execution_policy P, feature_scalar T, viewable Text, viewable Out>
void cosine_scores(const P& policy, view<const T> features, std::uint32_t channels, Text&& text_arg,
                   Out&& scores_arg) {
  constexpr const char* where = "disc::cosine_scores";
  auto text = view<const float>(as_view(text_arg));
  auto scores = view<float>(as_view(scores_arg));
  require(channels > 0, where, "C = 0 channels");
  require(features.size() % channels == 0 && text.size() % channels == 0, where,
          "features (" + std::to_string(features.size()) + ") and text ("
              + std::to_string(text.size())
              + ") must be multiples of C = " + std::to_string(channels));
  const std::size_t n = features.size() / channels, t = text.size() / channels;
  require(scores.size() == n * t, where,
          "scores has " + std::to_string(scores.size()) + " values but " + std::to_string(n)
              + " instances x " + std::to_string(t) + " queries were expected");
  require(n < (1u << 31) && t < (1u << 31) && channels < (1u << 31), where,
          "dimensions must be < 2^31");
  detail::require_accessible(policy, features, where, "features");
  detail::require_accessible(policy, text, where, "text");
  detail::require_accessible(policy, scores, where, "scores");
  detail::require_finite(policy, text, where, "text");
  using M = memory_space_t<P>;
  buffer<float, M> text_inv(policy, t), bank_inv(policy, n), unit_text(policy, text.size());
  detail::inverse_row_norms(policy, text, channels, text_inv.view());
  detail::inverse_row_norms(policy, features, channels, bank_inv.view());
  auto ut = unit_text.view();
  const std::size_t c = channels;
  for_each_index(policy, text.size(), detail::write_unit_text{ut, text, text_inv.view(), c});
  detail::gemm_abt(policy, features, view<const float>(ut), scores, n, t, c);
  for_each_index(policy, scores.size(), detail::scale_by_row_inverse{scores, bank_inv.view(), t});
}

/// cosine_scores over the bank's instances.
template <execution_policy P, memory_space M, feature_scalar T, viewable Text, viewable Out>
void cosine_scores(const P& policy, const feature_bank<M, T>& bank, Text&& text, Out&& scores) {
  cosine_scores(policy, bank.features(), bank.channels(), std::forward<Text>(text),
                std::forward<Out>(scores));
}

/// For every query t of an N x T row-major score matrix, the k best instances: ids[t * k + r]
/// and values[t * k + r] for rank r, ordered by descending score and, on equal scores, ascending
/// instance index (exactly a stable sort of the column). Ranks beyond N hold no_index and
/// -infinity. Throws `disc::error` ("disc::top_k: ...") on k == 0 or mismatched sizes. Blocks.
template <execution_policy P, viewable Scores, viewable Ids, viewable Values>
void top_k(const P& policy, Scores&& scores_arg, std::size_t instances, std::size_t queries,
           std::size_t k, Ids&& ids_arg, Values&& values_arg) {
  constexpr const char* where = "disc::top_k";
  auto scores = view<const float>(as_view(scores_arg));
  auto ids = view<std::uint32_t>(as_view(ids_arg));
  auto values = view<float>(as_view(values_arg));
  require(k > 0, where, "k must be > 0");
  detail::require_equal_sizes(scores.size(), instances * queries, where, "scores",
                              "instances x queries");
  detail::require_equal_sizes(ids.size(), queries * k, where, "ids", "queries x k");
  detail::require_equal_sizes(values.size(), queries * k, where, "values", "queries x k");
  detail::require_accessible(policy, scores, where, "scores");
  detail::require_accessible(policy, ids, where, "ids");
  detail::require_accessible(policy, values, where, "values");
  detail::top_k_columns(policy, scores, instances, queries, k, ids, values);
}

namespace detail {
/// best[i], best_score[i] = the first highest-scoring class of instance i that is not excluded.
struct write_best_class {
  view<const float> scores;
  std::size_t classes;
  view<const std::uint8_t> excluded;
  view<std::uint32_t> best;
  view<float> best_score;
  DISC_HD void operator()(std::size_t i) const {
    std::uint32_t arg = no_index;
    float top = -INFINITY;
    for (std::size_t t = 0; t < classes; ++t) {
      if (!excluded.empty() && excluded[t] != 0) continue;
      const float s = scores[i * classes + t];
      if (arg == no_index || s > top) {
        arg = static_cast<std::uint32_t>(t);
        top = s;
      }
    }
    best[i] = arg;
    best_score[i] = top;
  }
};
}  // namespace detail

/// best[i], best_score[i]: the highest-scoring class of instance i over the classes t with
/// excluded[t] == 0 (`excluded` may be empty: none), the lowest class index on ties; no_index and
/// -infinity when every class is excluded. Throws `disc::error` ("disc::best_class: ...") on
/// mismatched sizes. Blocks only on argument checks.
template <execution_policy P, viewable Scores, viewable Excluded, viewable Best, viewable BestScore>
void best_class(const P& policy, Scores&& scores_arg, std::size_t instances, std::size_t classes,
                Excluded&& excluded_arg, Best&& best_arg, BestScore&& best_score_arg) {
  constexpr const char* where = "disc::best_class";
  auto scores = view<const float>(as_view(scores_arg));
  auto excluded = view<const std::uint8_t>(as_view(excluded_arg));
  auto best = view<std::uint32_t>(as_view(best_arg));
  auto best_score = view<float>(as_view(best_score_arg));
  detail::require_equal_sizes(scores.size(), instances * classes, where, "scores",
                              "instances x classes");
  require(excluded.empty() || excluded.size() == classes, where,
          "excluded has " + std::to_string(excluded.size()) + " flags but there are "
              + std::to_string(classes) + " classes");
  detail::require_equal_sizes(best.size(), instances, where, "best", "instances");
  detail::require_equal_sizes(best_score.size(), instances, where, "best_score", "instances");
  detail::require_accessible(policy, scores, where, "scores");
  detail::require_accessible(policy, excluded, where, "excluded");
  detail::require_accessible(policy, best, where, "best");
  detail::require_accessible(policy, best_score, where, "best_score");
  for_each_index(policy, instances,
                 detail::write_best_class{scores, classes, excluded, best, best_score});
}

}  // namespace disc
