// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/job_memory.h: the memory of one large job's per-level scratch
// vectors (the tracer's and the projector's buffers, the topology check's
// hash grid, the lists of nodes near a level), carved out of transparent
// huge pages. Callers outside core/ must not use it.
//
// Why: those vectors are filled once per job, and malloc hands them fresh
// 4 KiB pages, a page fault each. On this project's virtual machine a 4 KiB
// fault costs ~12 us and a whole 2 MiB huge page ~0.2-0.4 ms: a Fig. 10
// exact job at 4e6 nodes took 2,709 page faults, 1,423 with this scratch
// here. Huge pages per vector would waste up to 2 MiB each (the vectors are
// 0.1-1 MB); one arena wastes only what its vectors leave behind when they
// grow (it never reuses) and the unused tail of its last huge page: +2.2
// bytes per node on that job (15.7 -> 17.9), but +6.7 at 1e6 nodes, so
// GenerateToolpath uses it only from kJobMemoryNodes nodes up. The march's
// queue stays on the heap: its 64 buckets grow all through the march, and
// in an arena that left 6-9 MB behind (multi_stencil 11.2 -> 15.0 B/node).

#ifndef POCKETING_CORE_INTERNAL_JOB_MEMORY_H_
#define POCKETING_CORE_INTERNAL_JOB_MEMORY_H_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory_resource>

#include "core/internal/node_array.h"

namespace pocketing::internal {

// kJobMemoryNodes is the grid size (nodes) from which a job's scratch comes
// from a JobMemory.
inline constexpr uint64_t kJobMemoryNodes = uint64_t{1} << 21;

// HugePageResource hands out 2 MiB-aligned huge-page mappings (MapZeroed
// of at least kHugePage bytes) and returns them to the kernel on
// deallocation. The upstream of JobMemory's arena.
class HugePageResource final : public std::pmr::memory_resource {
 private:
  void* do_allocate(size_t bytes, size_t /*alignment, at most a page*/) override {
    return MapZeroed(std::max(bytes, kHugePage));
  }
  void do_deallocate(void* p, size_t bytes, size_t /*alignment*/) override {
    Unmap(p, std::max(bytes, kHugePage));
  }
  bool do_is_equal(const std::pmr::memory_resource& other) const noexcept override {
    return this == &other;
  }
};

// JobMemory is a monotonic arena over huge pages: allocation bumps a pointer,
// deallocation does nothing, and everything goes back to the kernel when the
// JobMemory does. Nothing is mapped until the first allocation. Not
// thread-safe: one per thread (a job with a level thread has two). It must
// outlive every vector that uses resource().
class JobMemory {
 public:
  JobMemory() = default;
  JobMemory(const JobMemory&) = delete;
  JobMemory& operator=(const JobMemory&) = delete;

  // resource returns the arena, for the job's std::pmr vectors.
  std::pmr::memory_resource* resource() { return &arena_; }

 private:
  HugePageResource pages_;
  std::pmr::monotonic_buffer_resource arena_{kHugePage, &pages_};
};

}  // namespace pocketing::internal

#endif  // POCKETING_CORE_INTERNAL_JOB_MEMORY_H_
