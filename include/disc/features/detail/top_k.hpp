// Top-k per column of a row-major score matrix, in two rounds of the same sequential scan:
// round 1 gives one thread per (query, chunk of rows) its chunk's top k, round 2 one thread per
// query the top k of its chunks' candidates. Threads of neighbouring queries read neighbouring
// scores of a row, so round 1 is coalesced; each scan keeps its k best in a sorted array in global
// memory and touches it only when a score beats the current k-th, which soon becomes rare.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace disc {

/// "No instance" / "no class" in ranking outputs.
inline constexpr std::uint32_t no_index = std::numeric_limits<std::uint32_t>::max();

namespace detail {

/// (s, i) ranks before (t, j): higher score, then lower index. NaN never ranks before anything.
DISC_HD inline bool ranks_before(float s, std::uint32_t i, float t, std::uint32_t j) {
  return s > t || (s == t && i < j);
}

/// Inserts (s, id) into the sorted k-array (score, ids) if it ranks before its last entry.
DISC_HD inline void insert_ranked(float s, std::uint32_t id, float* score, std::uint32_t* ids,
                                  std::size_t k) {
  if (!ranks_before(s, id, score[k - 1], ids[k - 1])) return;
  std::size_t j = k - 1;
  while (j > 0 && ranks_before(s, id, score[j - 1], ids[j - 1])) {
    score[j] = score[j - 1];
    ids[j] = ids[j - 1];
    --j;
  }
  score[j] = s;
  ids[j] = id;
}

/// Round 1 of top_k_columns: work item w = b * queries + q keeps the top k of query q over the
/// rows of chunk b in its candidate slots (cs, ci).
struct chunk_top_k {
  view<const float> scores;
  view<std::uint32_t> ci;
  view<float> cs;
  std::size_t rows, queries, k, chunk, chunks;
  DISC_HD void operator()(std::size_t w) const {
    const std::size_t q = w % queries, b = w / queries;
    const std::size_t end = (b + 1) * chunk < rows ? (b + 1) * chunk : rows;
    float* s = cs.data() + (q * chunks + b) * k;
    std::uint32_t* id = ci.data() + (q * chunks + b) * k;
    for (std::size_t r = b * chunk; r < end; ++r)
      insert_ranked(scores[r * queries + q], static_cast<std::uint32_t>(r), s, id, k);
  }
};

/// Round 2 of top_k_columns: query q's top k over its chunks' candidates.
struct merge_chunk_top_k {
  view<const std::uint32_t> ci;
  view<const float> cs;
  view<std::uint32_t> ids;
  view<float> values;
  std::size_t k, chunks;
  DISC_HD void operator()(std::size_t q) const {
    float* s = values.data() + q * k;
    std::uint32_t* id = ids.data() + q * k;
    for (std::size_t e = q * chunks * k; e < (q + 1) * chunks * k; ++e)
      if (ci[e] != no_index) insert_ranked(cs[e], ci[e], s, id, k);
  }
};

template <execution_policy P>
void top_k_columns(const P& policy, view<const float> scores, std::size_t rows, std::size_t queries,
                   std::size_t k, view<std::uint32_t> ids, view<float> values) {
  fill(policy, ids, no_index);
  fill(policy, values, -INFINITY);
  if (rows == 0 || queries == 0) return;
  // Enough chunks to occupy a GPU when queries are few, few enough that round 2 is cheap.
  const std::size_t chunk = std::max<std::size_t>(1024, 64 * k);
  const std::size_t chunks = (rows + chunk - 1) / chunk;
  using M = memory_space_t<P>;
  buffer<std::uint32_t, M> cand_ids(policy, queries * chunks * k);
  buffer<float, M> cand(policy, queries * chunks * k);
  fill(policy, cand_ids, no_index);
  fill(policy, cand, -INFINITY);
  for_each_index(
      policy, queries * chunks,
      chunk_top_k{scores, cand_ids.view(), cand.view(), rows, queries, k, chunk, chunks});
  for_each_index(policy, queries,
                 merge_chunk_top_k{cand_ids.view(), cand.view(), ids, values, k, chunks});
}

}  // namespace detail
}  // namespace disc
