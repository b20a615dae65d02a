// disc::buffer: owning, uninitialised storage in one memory space, allocated through a policy.
#pragma once

#include <disc/core/detail/memory_handle.hpp>
#include <disc/core/execution.hpp>
#include <disc/core/view.hpp>

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <utility>

namespace disc {

/// A contiguous array of `T` in memory space `M` (disc::host_memory or disc::device_memory),
/// allocated from the policy's memory resource and freed by the destructor (on the policy's
/// stream for device memory). Elements are not initialised: fill or copy into them. Move-only.
/// `T` must be trivially copyable, since elements move between spaces by byte copies.
template <class T, memory_space M>
class buffer {
  static_assert(std::is_trivially_copyable_v<T>, "disc::buffer holds trivially copyable types");

 public:
  using value_type = T;
  using memory_space = M;

  buffer() = default;

  /// `n` uninitialised elements. Throws `disc::error` if the allocation fails.
  template <policy_for<M> P>
  buffer(const P& policy, std::size_t n)
      : handle_(detail::memory_handle<M>(policy)), size_(n), capacity_(n) {
    data_ = static_cast<T*>(handle_.allocate(n * sizeof(T), "disc::buffer"));
  }

  buffer(const buffer&) = delete;
  buffer& operator=(const buffer&) = delete;
  buffer(buffer&& other) noexcept
      : handle_(other.handle_),
        data_(std::exchange(other.data_, nullptr)),
        size_(std::exchange(other.size_, 0)),
        capacity_(std::exchange(other.capacity_, 0)) {}
  buffer& operator=(buffer&& other) noexcept {
    if (this != &other) {
      release();
      handle_ = other.handle_;
      data_ = std::exchange(other.data_, nullptr);
      size_ = std::exchange(other.size_, 0);
      capacity_ = std::exchange(other.capacity_, 0);
    }
    return *this;
  }
  ~buffer() { release(); }

  [[nodiscard]] T* data() noexcept { return data_; }
  [[nodiscard]] const T* data() const noexcept { return data_; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }

  [[nodiscard]] disc::view<T> view() noexcept { return {data_, size_}; }
  [[nodiscard]] disc::view<const T> view() const noexcept { return {data_, size_}; }
  /// Implicit conversions so a buffer can be passed wherever a view is taken.
  operator disc::view<T>() noexcept { return view(); }              // NOLINT
  operator disc::view<const T>() const noexcept { return view(); }  // NOLINT

  /// Host buffers only: element access and iteration.
  T& operator[](std::size_t i) noexcept requires std::same_as<M, host_memory> { return data_[i]; }
  const T& operator[](std::size_t i) const noexcept requires std::same_as<M, host_memory> {
    return data_[i];
  }
  T* begin() noexcept requires std::same_as<M, host_memory> { return data_; }
  T* end() noexcept requires std::same_as<M, host_memory> { return data_ + size_; }

  /// Makes the buffer `n` elements long keeping the first min(n, size(), keep) of them; the rest
  /// are uninitialised. Within the allocation (a buffer cut to the count a compaction found, the
  /// common case) nothing moves and nothing is copied: the allocation is kept until the buffer
  /// dies. Past it the buffer reallocates, and a buffer used as capacity passes how much of it is
  /// in use as `keep`, so its uninitialised tail is never copied. On failure the buffer is
  /// unchanged and `disc::error` is thrown.
  template <policy_for<M> P>
  void resize(const P& policy, std::size_t n, std::size_t keep = ~std::size_t(0)) {
    if (n <= capacity_) {
      size_ = n;
      return;
    }
    buffer next(policy, n);
    const std::size_t kept = std::min(std::min(n, size_), keep);
    next.handle_.copy(next.data_, data_, kept * sizeof(T), "disc::buffer::resize");
    *this = std::move(next);
  }

 private:
  void release() noexcept {
    if (data_ != nullptr) handle_.deallocate(data_, capacity_ * sizeof(T));
    data_ = nullptr;
    size_ = 0;
    capacity_ = 0;
  }

  friend disc::view<T> as_view(buffer& b) noexcept { return b.view(); }
  friend disc::view<const T> as_view(const buffer& b) noexcept { return b.view(); }

  detail::memory_handle<M> handle_{};
  T* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;  ///< elements allocated
};

}  // namespace disc
