// An array that one thread appends to while others read what was appended before: elements live
// in fixed-size blocks that never move once allocated, and the directory of blocks is sized for
// the array's capacity up front, so an append never invalidates what a reader holds. Publishing
// (telling readers how far they may read) is the owner's business: the settled store counts its
// grains in an atomic that it advances, with release order, after every array of a grain has been
// written (settled_store.h).
//
// Appends come in runs that never straddle a block (a run's length divides the block length), so
// a grain's vertices, say, are contiguous and one pointer reaches all of them.
#pragma once

#include <cassert>
#include <cstddef>
#include <memory>
#include <stdexcept>

namespace s3d {

template <class T>
class AppendOnlyArray {
 public:
  AppendOnlyArray() = default;
  AppendOnlyArray(std::size_t block_elements, std::size_t capacity_elements)
      : block_(block_elements),
        max_blocks_(capacity_elements / block_elements + 1),
        blocks_(std::make_unique<std::unique_ptr<T[]>[]>(max_blocks_)) {}

  // Appends n elements (n divides the block length) and returns where to write them.
  T* append(std::size_t n) {
    assert(block_ % n == 0);
    const std::size_t b = size_ / block_;
    if (b >= max_blocks_) throw std::length_error("settled store: capacity exceeded");
    if (size_ % block_ == 0) blocks_[b].reset(new T[block_]);
    T* out = blocks_[b].get() + size_ % block_;
    size_ += n;
    return out;
  }

  // Element i, of those appended before the reader's snapshot; or the start of block b.
  const T* at(std::size_t i) const { return blocks_[i / block_].get() + i % block_; }
  const T* block(std::size_t b) const { return blocks_[b].get(); }

 private:
  std::size_t block_ = 1, max_blocks_ = 0, size_ = 0;
  std::unique_ptr<std::unique_ptr<T[]>[]> blocks_;
};

}  // namespace s3d
