// Probing schemes of the open-addressing tables: where the i-th probe for a hash lands.
//
// Tables have power-of-two capacities, so a probe position is reduced with a mask. Each scheme
// visits every slot exactly once in `capacity` probes (step 1, or an odd step, is coprime with a
// power of two), which is what lets a probe loop stop after `capacity` steps with "full".
#pragma once

#include <disc/core/config.hpp>

#include <cstddef>
#include <cstdint>

namespace disc {

/// Position and stride of a probe sequence.
struct probe_sequence {
  std::size_t position;
  std::size_t step;
  std::size_t mask;

  DISC_HD constexpr void advance() { position = (position + step) & mask; }
};

/// Probes consecutive slots: the best locality (neighbouring slots share a 32-byte sector), the
/// default, and good with a well-mixing hash.
struct linear_probing {
  DISC_HD static constexpr probe_sequence start(std::uint64_t hash, std::size_t mask) {
    return {static_cast<std::size_t>(hash) & mask, 1, mask};
  }
};

/// Probes with a key-dependent odd stride taken from the hash's high bits: long runs of occupied
/// slots (primary clustering) cannot form, at the cost of locality.
struct double_hashing {
  DISC_HD static constexpr probe_sequence start(std::uint64_t hash, std::size_t mask) {
    return {static_cast<std::size_t>(hash) & mask, static_cast<std::size_t>((hash >> 32) | 1u),
            mask};
  }
};

}  // namespace disc
