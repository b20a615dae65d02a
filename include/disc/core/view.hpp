// disc::view: a non-owning, trivially copyable span over host or device memory.
#pragma once

#include <disc/core/config.hpp>

#include <cstddef>
#include <iterator>
#include <ranges>
#include <span>
#include <type_traits>
#include <utility>

namespace disc {

/// A pointer and a length, like std::span, with every accessor callable in CUDA kernels and host
/// loops alike. A view does not know which memory it points into; a bulk call documents that its
/// views must be accessible to its policy (host memory for disc::host, device memory for
/// disc::cuda). Views are trivially copyable, so kernels and functors capture them by value.
template <class T>
class view {
 public:
  using element_type = T;
  using value_type = std::remove_cv_t<T>;
  using size_type = std::size_t;
  using pointer = T*;
  using reference = T&;
  using iterator = T*;

  constexpr view() noexcept = default;
  DISC_HD constexpr view(T* data, std::size_t size) noexcept : data_(data), size_(size) {}

  /// view<T> converts to view<const T>.
  template <class U>
  requires(!std::is_same_v<U, T> && std::is_convertible_v<U (*)[], T (*)[]>)
      DISC_HD constexpr view(view<U> other) noexcept
      : data_(other.data()), size_(other.size()) {}

  /// From any contiguous, sized host range of compatible elements (std::vector, std::array,
  /// std::span, ...). The range must outlive the view.
  template <class R>
  requires(std::ranges::contiguous_range<R> && std::ranges::sized_range<R> &&
             !std::is_same_v<std::remove_cvref_t<R>, view> &&
             std::is_convertible_v<std::remove_reference_t<std::ranges::range_reference_t<R>> (*)[],
                                   T (*)[]>)
  constexpr view(R&& range) noexcept  // NOLINT(google-explicit-constructor): span-like
      : data_(std::ranges::data(range)), size_(std::ranges::size(range)) {}

  DISC_HD constexpr T* data() const noexcept { return data_; }
  DISC_HD constexpr std::size_t size() const noexcept { return size_; }
  DISC_HD constexpr std::size_t size_bytes() const noexcept { return size_ * sizeof(T); }
  DISC_HD constexpr bool empty() const noexcept { return size_ == 0; }
  DISC_HD constexpr T& operator[](std::size_t i) const noexcept { return data_[i]; }
  DISC_HD constexpr T* begin() const noexcept { return data_; }
  DISC_HD constexpr T* end() const noexcept { return data_ + size_; }

  /// Elements [offset, offset + count); the caller keeps the range inside the view.
  DISC_HD constexpr view subview(std::size_t offset, std::size_t count) const noexcept {
    return view(data_ + offset, count);
  }
  DISC_HD constexpr view first(std::size_t count) const noexcept { return view(data_, count); }

  /// The same elements as a std::span (for host code and std algorithms).
  constexpr std::span<T> span() const noexcept { return std::span<T>(data_, size_); }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

template <class R>
view(R&&) -> view<std::remove_reference_t<std::ranges::range_reference_t<R>>>;

static_assert(std::is_trivially_copyable_v<view<int>>);

/// The view of anything the bulk calls accept: a view itself, a disc::buffer (see buffer.hpp) or a
/// contiguous host range. Bulk calls take their array arguments through as_view, so a caller
/// passes buffers, vectors and views alike.
template <class T>
DISC_HD constexpr view<T> as_view(view<T> v) noexcept {
  return v;
}
template <class R>
requires(std::ranges::contiguous_range<R>&& std::ranges::sized_range<R>) constexpr auto as_view(
    R&& range) noexcept {
  return view<std::remove_reference_t<std::ranges::range_reference_t<R>>>(std::forward<R>(range));
}

/// Anything as_view accepts.
template <class R>
concept viewable = requires(R&& r) {
  as_view(std::forward<R>(r));
};

/// The view type of a viewable argument, and its element type (const for read-only arguments).
template <viewable R>
using view_t = decltype(as_view(std::declval<R>()));
template <viewable R>
using element_t = typename view_t<R>::element_type;

}  // namespace disc
