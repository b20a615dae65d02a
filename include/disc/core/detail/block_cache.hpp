// Free memory blocks by key, up to a byte budget: the bookkeeping that the caching host and device
// resources share. Thread-safe; it never touches the memory it holds.
//
// A key's free blocks sit in one vector of a hash map whose entries outlive their last block, so
// the steady state of a mapper (each frame takes and returns its scratch blocks in the same size
// classes) allocates nothing here. An ordered multimap allocated a node on every put and freed it
// on every take: about a microsecond a pair on the CUDA frame, hundreds of times a frame.
#pragma once

#include <cstddef>
#include <functional>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace disc::detail {

template <class Key, class Hash = std::hash<Key>>
class block_cache {
 public:
  explicit block_cache(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  block_cache(const block_cache&) = delete;
  block_cache& operator=(const block_cache&) = delete;

  /// The block last kept under `key`, or null when none is free.
  void* take(const Key& key) {
    std::lock_guard lock(mutex_);
    const auto it = free_.find(key);
    if (it == free_.end() || it->second.empty()) return nullptr;
    const block b = it->second.back();
    it->second.pop_back();
    cached_ -= b.bytes;
    return b.p;
  }
  /// Keeps `p` (`bytes` bytes) under `key` unless the budget is full or the bookkeeping cannot
  /// grow; false when it is not kept (the caller then frees it).
  bool put(const Key& key, void* p, std::size_t bytes) noexcept {
    std::lock_guard lock(mutex_);
    if (cached_ + bytes > max_bytes_) return false;
    try {
      free_[key].push_back(block{p, bytes});
    } catch (...) {
      return false;
    }
    cached_ += bytes;
    return true;
  }
  /// Removes the blocks whose key satisfies `select`, with their keys' entries, and calls
  /// `give_back(key, p, bytes)` for each, outside the lock.
  template <class Select, class GiveBack>
  void drain(Select select, GiveBack give_back) {
    std::vector<std::pair<Key, std::vector<block>>> drained;
    {
      std::lock_guard lock(mutex_);
      for (auto it = free_.begin(); it != free_.end();) {
        if (!select(it->first)) {
          ++it;
          continue;
        }
        for (const block& b : it->second)
          cached_ -= b.bytes;
        drained.emplace_back(it->first, std::move(it->second));
        it = free_.erase(it);
      }
    }
    for (const auto& [key, blocks] : drained)
      for (const block& b : blocks)
        give_back(key, b.p, b.bytes);
  }
  [[nodiscard]] std::size_t cached_bytes() const {
    std::lock_guard lock(mutex_);
    return cached_;
  }

 private:
  struct block {
    void* p;
    std::size_t bytes;
  };
  mutable std::mutex mutex_;
  std::unordered_map<Key, std::vector<block>, Hash> free_;
  std::size_t cached_ = 0;
  std::size_t max_bytes_;
};

}  // namespace disc::detail
