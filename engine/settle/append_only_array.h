// An array that one thread appends to while others read what was appended before: elements live
// in fixed-size blocks that never move once allocated, and the directory of blocks is sized for
// the array's capacity up front, so an append never invalidates what a reader holds. Publishing
// (telling readers how far they may read) is the owner's business: the settled store counts its
// grains in an atomic that it advances, with release order, after every array of a grain has been
// written (settled_store.h).
//
// Appends come in runs that never straddle a block: a run that does not fit into what is left of
// the current block starts the next one (the rest stays unused), so a grain's vertices, say, are
// contiguous and one pointer reaches all of them. Blocks are a power of two long, so finding an
// element is a shift and a mask.
#pragma once

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstddef>
#include <memory>
#include <stdexcept>

namespace s3d {

template <class T>
class AppendOnlyArray {
 public:
  AppendOnlyArray() = default;
  // block_elements is rounded up to a power of two and to at least longest_run; the directory
  // holds enough blocks for capacity_elements appended in runs of at most longest_run.
  AppendOnlyArray(std::size_t block_elements, std::size_t capacity_elements, std::size_t longest_run = 1)
      : shift_(std::countr_zero(std::bit_ceil(std::max({block_elements, longest_run, std::size_t{1}})))),
        block_(std::size_t{1} << shift_),
        longest_run_(std::max<std::size_t>(longest_run, 1)),
        // Every block but the last holds at least block - longest_run + 1 elements.
        max_blocks_(capacity_elements / (block_ - longest_run_ + 1) + 2),
        blocks_(std::make_unique<std::unique_ptr<T[]>[]>(max_blocks_)) {}

  // Appends n contiguous elements (n <= longest_run) and returns the index of the first; they are
  // written through at_mut(index).
  std::size_t append(std::size_t n) {
    assert(n <= longest_run_);
    if ((size_ & (block_ - 1)) + n > block_) size_ = (size_ | (block_ - 1)) + 1;  // start the next block
    const std::size_t b = size_ >> shift_;
    if (b >= max_blocks_) throw std::length_error("settled store: capacity exceeded");
    if (!blocks_[b]) blocks_[b].reset(new T[block_]);
    const std::size_t first = size_;
    size_ += n;
    return first;
  }
  T* at_mut(std::size_t i) { return blocks_[i >> shift_].get() + (i & (block_ - 1)); }

  // Element i, of those appended before the reader's snapshot.
  const T* at(std::size_t i) const { return blocks_[i >> shift_].get() + (i & (block_ - 1)); }

 private:
  int shift_ = 0;
  std::size_t block_ = 1, longest_run_ = 1, max_blocks_ = 0, size_ = 0;
  std::unique_ptr<std::unique_ptr<T[]>[]> blocks_;
};

}  // namespace s3d
