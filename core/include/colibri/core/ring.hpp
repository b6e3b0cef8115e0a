// A first-in first-out queue over one reused array.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace colibri {

/// A FIFO queue indexed from its oldest element (0) to its newest, over one array of a power-of-two
/// size that doubles when full and is reused as elements come and go: no allocation once it has
/// reached its working size. Hand-written because std::deque allocates a node per element above
/// 512 bytes (the filter's history entries are about 0.8 KB, one a navdata cycle) and neither the
/// standard library nor Eigen has a ring buffer. T must be default-constructible and copyable.
template <class T>
class Ring {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  void clear() { head_ = size_ = 0; }
  /// The i-th oldest element, i < size().
  T& operator[](std::size_t i) { return buf_[(head_ + i) & (buf_.size() - 1)]; }
  const T& operator[](std::size_t i) const { return buf_[(head_ + i) & (buf_.size() - 1)]; }
  T& front() { return (*this)[0]; }
  const T& front() const { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void push_back(const T& v) { append() = v; }
  /// Adds an element and returns it, left as the slot's last occupant had it: the caller assigns
  /// every field (one copy of a large T instead of push_back's two).
  T& append() {
    if (size_ == buf_.size()) grow();
    ++size_;
    return back();
  }
  /// Drops the oldest element; the queue must not be empty.
  void pop_front() {
    head_ = (head_ + 1) & (buf_.size() - 1);
    --size_;
  }

 private:
  void grow() {
    std::vector<T> b(std::max<std::size_t>(16, 2 * buf_.size()));
    for (std::size_t i = 0; i < size_; ++i) b[i] = (*this)[i];
    buf_.swap(b);
    head_ = 0;
  }
  std::vector<T> buf_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace colibri
