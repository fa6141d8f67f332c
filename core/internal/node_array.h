// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/node_array.h: the per-node arrays of the march (one element per
// grid node, up to 2^32 of them), allocated straight from the kernel so that
// they start zero-filled and, on Linux, are backed by transparent huge pages
// where the system allows it (MADV_HUGEPAGE). A 16-million-node grid's
// values then take 64 page faults instead of 32768: page faults were the
// largest single cost of setting a march up. Callers outside core/ must not
// use it.

#ifndef POCKETING_CORE_INTERNAL_NODE_ARRAY_H_
#define POCKETING_CORE_INTERNAL_NODE_ARRAY_H_

#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <type_traits>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#include <cstdlib>

namespace pocketing {
namespace internal {

// NodeArray is a fixed-size array of trivially copyable T whose elements all
// start with every byte zero. Movable, not copyable. Allocation failure
// throws std::bad_alloc, as std::vector would.
template <typename T>
class NodeArray {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  NodeArray() = default;
  explicit NodeArray(size_t size) : size_(size) {
    if (size == 0) return;
    bytes_ = size * sizeof(T);
#if defined(__linux__)
    if (bytes_ < kHugePage) {
      void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      data_ = static_cast<T*>(p);
      return;
    }
    // A huge page only backs a 2 MiB-aligned 2 MiB range of the mapping: an
    // unaligned start or end would be faulted 4 KiB at a time (up to 511
    // faults each, and on a virtual machine a fault can cost tens of
    // microseconds). So the mapping is 2 MiB-aligned (over-map, trim) and
    // its length rounded up to whole huge pages; the rounding is virtual
    // until touched and at most 2 MiB per array.
    bytes_ = (bytes_ + kHugePage - 1) / kHugePage * kHugePage;
    void* p = mmap(nullptr, bytes_ + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                   -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    const uintptr_t at = reinterpret_cast<uintptr_t>(p);
    const uintptr_t aligned = (at + kHugePage - 1) / kHugePage * kHugePage;
    if (aligned > at) munmap(p, aligned - at);
    if (aligned + bytes_ < at + bytes_ + kHugePage) {
      munmap(reinterpret_cast<void*>(aligned + bytes_), at + kHugePage - aligned);
    }
    // Only a hint: without transparent huge pages the array works the same.
    madvise(reinterpret_cast<void*>(aligned), bytes_, MADV_HUGEPAGE);
    data_ = reinterpret_cast<T*>(aligned);
#else
    data_ = static_cast<T*>(std::calloc(size, sizeof(T)));
    if (data_ == nullptr) throw std::bad_alloc();
#endif
  }
  ~NodeArray() { Release(); }
  NodeArray(const NodeArray&) = delete;
  NodeArray& operator=(const NodeArray&) = delete;
  NodeArray(NodeArray&& o) noexcept : data_(o.data_), size_(o.size_), bytes_(o.bytes_) {
    o.data_ = nullptr;
    o.size_ = o.bytes_ = 0;
  }
  NodeArray& operator=(NodeArray&& o) noexcept {
    if (this != &o) {
      Release();
      data_ = o.data_;
      size_ = o.size_;
      bytes_ = o.bytes_;
      o.data_ = nullptr;
      o.size_ = o.bytes_ = 0;
    }
    return *this;
  }

  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }
  T* data() { return data_; }
  const T* data() const { return data_; }
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::span<const T> span() const { return {data_, size_}; }
  // bytes returns the bytes reserved (touched or not).
  size_t bytes() const { return bytes_; }

 private:
  static constexpr size_t kHugePage = size_t{2} << 20;

  void Release() {
    if (data_ == nullptr) return;
#if defined(__linux__)
    munmap(data_, bytes_);
#else
    std::free(data_);
#endif
    data_ = nullptr;
  }

  T* data_ = nullptr;
  size_t size_ = 0;
  size_t bytes_ = 0;
};

}  // namespace internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_NODE_ARRAY_H_
