// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/node_array.h: the per-node arrays of the march (one element per
// grid node, up to 2^32 of them). From a huge page up they are allocated
// straight from the kernel so that they start zero-filled and, on Linux, are
// backed by transparent huge pages where the system allows it
// (MADV_HUGEPAGE): a 16-million-node grid's values then take 64 page faults
// instead of 32768 (page faults were the largest single cost of setting a
// march up). Smaller ones, a small job's, come zeroed from the heap
// (kHeapArrayBytes). Callers outside core/ must not use it.

#ifndef POCKETING_CORE_INTERNAL_NODE_ARRAY_H_
#define POCKETING_CORE_INTERNAL_NODE_ARRAY_H_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <span>
#include <type_traits>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#include <cstdlib>

namespace pocketing {
namespace internal {

// kHugePage is the size of a transparent huge page (x86-64, and arm64 with
// 4 KiB pages).
inline constexpr size_t kHugePage = size_t{2} << 20;

// MappedBytes returns the length MapZeroed maps for `bytes`: `bytes` below
// kHugePage, whole huge pages from there up.
inline size_t MappedBytes(size_t bytes) {
  return bytes < kHugePage ? bytes : (bytes + kHugePage - 1) / kHugePage * kHugePage;
}

// MapZeroed returns `bytes` (> 0) of zero-filled memory straight from the
// kernel; give Unmap the same `bytes`. From kHugePage up
// the mapping is 2 MiB-aligned and rounded up to whole huge pages, and
// hinted MADV_HUGEPAGE: a huge page only backs a 2 MiB-aligned 2 MiB range
// of the mapping, and an unaligned start or end would be faulted 4 KiB at a
// time (up to 511 faults each; on a virtual machine a fault can cost tens
// of microseconds). The rounding is virtual until touched and at most 2
// MiB. Throws std::bad_alloc when the kernel refuses.
inline void* MapZeroed(size_t bytes) {
#if defined(__linux__)
  if (bytes < kHugePage) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return p;
  }
  bytes = MappedBytes(bytes);
  void* p =
      mmap(nullptr, bytes + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t at = reinterpret_cast<uintptr_t>(p);
  const uintptr_t aligned = (at + kHugePage - 1) / kHugePage * kHugePage;
  if (aligned > at) munmap(p, aligned - at);
  if (aligned + bytes < at + bytes + kHugePage) {
    munmap(reinterpret_cast<void*>(aligned + bytes), at + kHugePage - aligned);
  }
  // Only a hint: without transparent huge pages the memory works the same.
  madvise(reinterpret_cast<void*>(aligned), bytes, MADV_HUGEPAGE);
  return reinterpret_cast<void*>(aligned);
#else
  void* p = std::calloc(bytes, 1);
  if (p == nullptr) throw std::bad_alloc();
  return p;
#endif
}

// Unmap returns memory from MapZeroed(bytes).
inline void Unmap(void* p, size_t bytes) {
#if defined(__linux__)
  munmap(p, MappedBytes(bytes));
#else
  (void)bytes;
  std::free(p);
#endif
}

// Retained mappings. A process may keep the huge-page mappings of freed
// NodeArrays (those built with kMayReuse) for later arrays to reuse, up to a
// byte limit (RetainNodeMemory, behind the public RetainMarchMemory; 0, the
// default, keeps none). Why: a fresh mapping's pages are zeroed and backed
// by the kernel on first touch, which on this project's virtual machine
// costs 5-9 ms for a 4e6-node exact march's 52 MB when the host is quiet and
// up to 90 ms when it is busy; a reused mapping is only written by its new
// march. A server running job after job wants that; a one-shot caller does
// not (the memory would stay mapped after its job). Thread-safe.

// RetainNodeMemory sets the limit (bytes) and unmaps retained mappings,
// oldest first, until what reusable arrays in use hold and what is
// retained fit in it (or nothing is retained). The store keeps that
// invariant throughout (node_array.cc), so retention never takes a process
// past the larger of the limit and what its running marches hold.
void RetainNodeMemory(size_t bytes);

// RetainedNodeMemory returns the bytes currently retained, NodeMemoryInUse
// those of the reusable arrays that exist now.
size_t RetainedNodeMemory();
size_t NodeMemoryInUse();

// TakeRetained returns the smallest retained mapping of at least `bytes` (a
// MappedBytes value) and at most 1/8 more, counted in use from now, and sets
// *mapped to its length; its contents are whatever its last array left.
// When there is none it unmaps retained mappings, oldest first, to make
// room for `bytes`, and returns nullptr: map fresh, then NoteMapped.
void* TakeRetained(size_t bytes, size_t* mapped);

// NoteMapped counts a fresh mapping of a reusable array in use.
void NoteMapped(size_t mapped);

// GiveBack takes back a reusable array's mapping [p, p + mapped): it is
// retained if it fits in the limit beside what is in use (older mappings
// are unmapped to make room), else unmapped.
void GiveBack(void* p, size_t mapped);

// kHeapArrayBytes is the size below which a NodeArray comes from the heap
// (std::calloc) instead of a mapping of its own: the arrays that would not
// get a huge page anyway. A small job's arrays then cost no mmap, munmap or
// fresh page faults, and reuse what earlier jobs freed (in pocketd, whose
// heap keeps what jobs free: KeepFreedHeap in server/server_main.cc; a
// process with glibc's defaults still gets its own mapping from malloc from
// 128 KiB up). Measured with bench/fixed_cost_bench on a 19 x 19 grid:
// three fresh mappings made, touched and unmapped took 0.045 ms of a
// 0.137 ms job.
inline constexpr size_t kHeapArrayBytes = kHugePage;

// NodeMemory says where a NodeArray's memory may come from.
enum class NodeMemory {
  kFresh,     // always a fresh zero-filled mapping, unmapped when freed
  kMayReuse,  // a retained mapping when there is one (see RetainNodeMemory)
};

// NodeArray is a fixed-size array of trivially copyable T: from the heap
// below kHeapArrayBytes, a mapping of its own (MapZeroed) from there up.
// Built kFresh, or when zeroed() says so, its elements all start with every
// byte zero; a kMayReuse array may instead start with a retained mapping's
// old contents (zeroed() false), which its owner must overwrite. Movable,
// not copyable. Allocation failure throws std::bad_alloc, as std::vector
// would.
template <typename T>
class NodeArray {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  NodeArray() = default;
  explicit NodeArray(size_t size, NodeMemory memory = NodeMemory::kFresh) : size_(size) {
    if (size == 0) return;
    if (size * sizeof(T) < kHeapArrayBytes) {
      data_ = static_cast<T*>(std::calloc(size, sizeof(T)));
      if (data_ == nullptr) throw std::bad_alloc();
      bytes_ = size * sizeof(T);
      heap_ = true;
      return;
    }
    bytes_ = MappedBytes(size * sizeof(T));
    if (memory == NodeMemory::kMayReuse && bytes_ >= kHugePage) {
      reusable_ = true;
      size_t mapped = 0;
      if (void* p = TakeRetained(bytes_, &mapped)) {
        data_ = static_cast<T*>(p);
        bytes_ = mapped;
        zeroed_ = false;
        return;
      }
    }
    data_ = static_cast<T*>(MapZeroed(size * sizeof(T)));
    if (reusable_) NoteMapped(bytes_);
  }
  ~NodeArray() { Release(); }
  NodeArray(const NodeArray&) = delete;
  NodeArray& operator=(const NodeArray&) = delete;
  NodeArray(NodeArray&& o) noexcept
      : data_(o.data_),
        size_(o.size_),
        bytes_(o.bytes_),
        zeroed_(o.zeroed_),
        reusable_(o.reusable_),
        heap_(o.heap_) {
    o.data_ = nullptr;
    o.size_ = o.bytes_ = 0;
  }
  NodeArray& operator=(NodeArray&& o) noexcept {
    if (this != &o) {
      Release();
      data_ = o.data_;
      size_ = o.size_;
      bytes_ = o.bytes_;
      zeroed_ = o.zeroed_;
      reusable_ = o.reusable_;
      heap_ = o.heap_;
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
  // zeroed reports whether every element started with every byte zero (a
  // fresh mapping); false for a retained one.
  bool zeroed() const { return zeroed_; }
  // from_heap reports whether the memory came from the heap (below
  // kHeapArrayBytes) rather than a mapping.
  bool from_heap() const { return heap_; }

  // TouchPages writes a zero element at `begin` and then every 4 KiB from
  // there, up to `end` (clamped to size()): in a fresh array that is what
  // has the kernel zero and back each page now, not at the first use.
  void TouchPages(size_t begin, size_t end) {
    constexpr size_t kStep = std::max<size_t>(1, 4096 / sizeof(T));
    for (size_t k = begin; k < std::min(end, size_); k += kStep) {
      std::memset(&data_[k], 0, sizeof(T));
    }
  }

  // ZeroRange makes every element in [begin, end) (clamped to size()) all
  // zero bytes: in a zeroed() array it only touches the pages (TouchPages),
  // in a retained one it writes every element.
  void ZeroRange(size_t begin, size_t end) {
    if (zeroed_) {
      TouchPages(begin, end);
    } else if (begin < std::min(end, size_)) {
      std::memset(data_ + begin, 0, (std::min(end, size_) - begin) * sizeof(T));
    }
  }

 private:
  void Release() {
    if (data_ == nullptr) return;
    if (heap_) {
      std::free(data_);
    } else if (reusable_) {
      GiveBack(data_, bytes_);
    } else {
      Unmap(data_, bytes_);
    }
    data_ = nullptr;
  }

  T* data_ = nullptr;
  size_t size_ = 0;
  size_t bytes_ = 0;
  bool zeroed_ = true;
  bool reusable_ = false;
  bool heap_ = false;  // from std::calloc
};

}  // namespace internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_NODE_ARRAY_H_
