// Free memory blocks by key, up to a byte budget: the bookkeeping that the caching host and device
// resources share. Thread-safe; it never touches the memory it holds.
#pragma once

#include <cstddef>
#include <map>
#include <mutex>

namespace disc::detail {

template <class Key>
class block_cache {
 public:
  explicit block_cache(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  block_cache(const block_cache&) = delete;
  block_cache& operator=(const block_cache&) = delete;

  /// A cached block under `key`, or null when none is free.
  void* take(const Key& key) {
    std::lock_guard lock(mutex_);
    auto it = free_.find(key);
    if (it == free_.end()) return nullptr;
    auto [p, bytes] = it->second;
    free_.erase(it);
    cached_ -= bytes;
    return p;
  }
  /// Keeps `p` (`bytes` bytes) under `key` unless the budget is full; false when it is not kept.
  bool put(const Key& key, void* p, std::size_t bytes) {
    std::lock_guard lock(mutex_);
    if (cached_ + bytes > max_bytes_) return false;
    free_.emplace(key, block{p, bytes});
    cached_ += bytes;
    return true;
  }
  /// Removes the blocks whose key satisfies `select` and calls `give_back(key, p, bytes)` for
  /// each, outside the lock.
  template <class Select, class GiveBack>
  void drain(Select select, GiveBack give_back) {
    std::multimap<Key, block> drained;
    {
      std::lock_guard lock(mutex_);
      for (auto it = free_.begin(); it != free_.end();) {
        if (!select(it->first)) {
          ++it;
          continue;
        }
        cached_ -= it->second.bytes;
        drained.insert(free_.extract(it++));
      }
    }
    for (auto& [key, b] : drained)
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
  std::multimap<Key, block> free_;
  std::size_t cached_ = 0;
  std::size_t max_bytes_;
};

}  // namespace disc::detail
