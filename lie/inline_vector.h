// InlineVector<T, N>: a sequence of T that keeps up to N elements in the
// object itself and only a longer one on the heap, as
// boost::container::small_vector and absl::InlinedVector do (dclipse depends
// on neither). For the short lists that objects built at every epoch carry:
// a factor's blocks (one or two for almost every measurement; an S1 trial
// with 17 robots builds 816,000 range factors per estimator), where a
// std::vector's heap allocation and its free were a tenth of a filter's run.
//
// Contract: the subset of std::vector's interface below, with its meaning;
// T is default-constructible and copyable. Elements are contiguous (data()).
// A copy owns its elements; a move leaves its source empty. Iterators and
// references are invalidated by push_back (as std::vector's may be) and, for
// a vector whose elements are inline, by a move (unlike std::vector's).
// clear() keeps the inline elements' objects (for the small trivially
// copyable T this is for).
//
// Why in lie/: it is the lowest layer, which every user depends on (as
// lie/matrix_checks.h).
#ifndef DCLIPSE_LIE_INLINE_VECTOR_H_
#define DCLIPSE_LIE_INLINE_VECTOR_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace dclipse::lie {

template <class T, std::size_t N>
class InlineVector {
  static_assert(N > 0, "InlineVector keeps at least one element inline");

 public:
  using value_type = T;
  using size_type = std::size_t;
  using iterator = T*;
  using const_iterator = const T*;

  InlineVector() = default;
  InlineVector(std::initializer_list<T> items) : InlineVector(items.begin(), items.end()) {}
  template <class Iterator>
  InlineVector(Iterator first, Iterator last) {
    for (; first != last; ++first) push_back(*first);
  }
  InlineVector(const InlineVector&) = default;
  InlineVector& operator=(const InlineVector&) = default;
  InlineVector(InlineVector&& other) noexcept(std::is_nothrow_move_constructible_v<T>)
      : inline_(std::move(other.inline_)), heap_(std::move(other.heap_)), size_(other.size_) {
    other.clear();
  }
  InlineVector& operator=(InlineVector&& other) noexcept(std::is_nothrow_move_assignable_v<T>) {
    if (this != &other) {
      inline_ = std::move(other.inline_);
      heap_ = std::move(other.heap_);
      size_ = other.size_;
      other.clear();
    }
    return *this;
  }

  size_type size() const { return size_; }
  bool empty() const { return size_ == 0; }
  static constexpr size_type inline_capacity() { return N; }

  // Elements live inline while there are at most N, on the heap (all of
  // them) once there are more.
  T* data() { return size_ <= N ? inline_.data() : heap_.data(); }
  const T* data() const { return size_ <= N ? inline_.data() : heap_.data(); }

  iterator begin() { return data(); }
  iterator end() { return data() + size_; }
  const_iterator begin() const { return data(); }
  const_iterator end() const { return data() + size_; }

  T& operator[](size_type i) { return data()[i]; }
  const T& operator[](size_type i) const { return data()[i]; }
  const T& at(size_type i) const {
    if (i >= size_) {
      throw std::out_of_range("InlineVector::at: index " + std::to_string(i) + " of " +
                              std::to_string(size_) + " elements");
    }
    return data()[i];
  }
  T& front() { return data()[0]; }
  const T& front() const { return data()[0]; }
  T& back() { return data()[size_ - 1]; }
  const T& back() const { return data()[size_ - 1]; }

  void push_back(const T& item) {
    if (size_ < N) {
      inline_[size_++] = item;
      return;
    }
    if (size_ == N) heap_.assign(inline_.begin(), inline_.end());
    heap_.push_back(item);  // `item` may be an element: std::vector takes care of that
    ++size_;
  }
  void clear() {
    heap_.clear();
    size_ = 0;
  }

  friend bool operator==(const InlineVector& a, const InlineVector& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  }
  friend bool operator!=(const InlineVector& a, const InlineVector& b) { return !(a == b); }

 private:
  std::array<T, N> inline_{};
  std::vector<T> heap_;  // empty while size_ <= N
  size_type size_ = 0;
};

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_INLINE_VECTOR_H_
