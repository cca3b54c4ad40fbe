// Typed indices (Draco's IndexType, pmp-library's handles): an index of one
// kind of element (a vertex, a face, a half-edge) is a type of its own, so
// passing a half-edge where a vertex is wanted, or indexing a per-face array
// with a vertex, does not compile. No cost: a 32-bit value, all inline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace tempomesh {

/// An index tagged with the kind of element it counts. Default-constructed:
/// invalid (no element).
template <class Tag>
class Index {
 public:
  static constexpr std::uint32_t kInvalid = std::numeric_limits<std::uint32_t>::max();

  constexpr Index() = default;
  constexpr explicit Index(std::uint32_t value) : value_(value) {}

  /// The raw index, for storage outside the typed arrays (and arithmetic).
  [[nodiscard]] constexpr std::uint32_t idx() const { return value_; }
  [[nodiscard]] constexpr bool valid() const { return value_ != kInvalid; }
  // Spelled out (not a defaulted <=>, which clang-tidy 14 misreads as a literal 0 for a null pointer).
  constexpr bool operator==(const Index&) const = default;
  constexpr bool operator<(const Index& other) const { return value_ < other.value_; }
  constexpr bool operator>(const Index& other) const { return value_ > other.value_; }
  constexpr bool operator<=(const Index& other) const { return value_ <= other.value_; }
  constexpr bool operator>=(const Index& other) const { return value_ >= other.value_; }
  constexpr Index& operator++() {
    ++value_;
    return *this;
  }

 private:
  std::uint32_t value_ = kInvalid;
};

/// The indices [0, end) of one kind, for range-for.
template <class I>
class IndexRange {
 public:
  class iterator {
   public:
    constexpr explicit iterator(std::uint32_t i) : i_(i) {}
    constexpr I operator*() const { return I(i_); }
    constexpr iterator& operator++() {
      ++i_;
      return *this;
    }
    constexpr bool operator==(const iterator&) const = default;

   private:
    std::uint32_t i_;
  };
  constexpr explicit IndexRange(std::size_t end) : end_(static_cast<std::uint32_t>(end)) {}
  [[nodiscard]] constexpr iterator begin() const { return iterator(0); }
  [[nodiscard]] constexpr iterator end() const { return iterator(end_); }

 private:
  std::uint32_t end_;
};

/// A std::vector indexed by one kind of Index only.
template <class I, class T>
class IndexedVector {
 public:
  IndexedVector() = default;
  explicit IndexedVector(std::size_t n, const T& value = T()) : data_(n, value) {}

  T& operator[](I i) { return data_[i.idx()]; }
  const T& operator[](I i) const { return data_[i.idx()]; }
  [[nodiscard]] std::size_t size() const { return data_.size(); }
  [[nodiscard]] bool empty() const { return data_.empty(); }
  void resize(std::size_t n) { data_.resize(n); }
  void resize(std::size_t n, const T& value) { data_.resize(n, value); }
  void assign(std::size_t n, const T& value) { data_.assign(n, value); }
  void reserve(std::size_t n) { data_.reserve(n); }
  void push_back(const T& value) { data_.push_back(value); }
  void clear() { data_.clear(); }
  /// The next index: what push_back will add.
  [[nodiscard]] I next_index() const { return I(static_cast<std::uint32_t>(data_.size())); }
  [[nodiscard]] const std::vector<T>& vector() const { return data_; }
  [[nodiscard]] std::vector<T>& vector() { return data_; }

 private:
  std::vector<T> data_;
};

}  // namespace tempomesh
