// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/internal/node_array.h"

#include <mutex>
#include <vector>

namespace pocketing::internal {
namespace {

// RetainedMappings is the process's store of retained mappings, oldest
// first, and the bytes of reusable arrays in use. A handful of mappings at
// most (a job's three or four arrays per worker): a linear search will do.
//
// Invariant: nothing is retained, or in_use + total <= limit. So the
// reusable arrays and the store together never hold more than the larger
// of the limit and what the arrays in use hold: retention fills what the
// running marches leave of the limit, and a march that finds nothing to
// reuse first returns what stands in its way.
struct RetainedMappings {
  struct Mapping {
    void* p;
    size_t bytes;
  };
  std::mutex mu;
  size_t limit = 0;
  size_t total = 0;   // retained
  size_t in_use = 0;  // held by reusable arrays
  std::vector<Mapping> mappings;

  // MakeRoom unmaps the oldest mappings until `more` bytes fit beside what
  // is in use and retained, or nothing is retained. mu must be held.
  void MakeRoom(size_t more) {
    size_t drop = 0;
    while (drop < mappings.size() && in_use + total + more > limit) {
      Unmap(mappings[drop].p, mappings[drop].bytes);
      total -= mappings[drop].bytes;
      ++drop;
    }
    mappings.erase(mappings.begin(), mappings.begin() + static_cast<std::ptrdiff_t>(drop));
  }
};

RetainedMappings& Retained() {
  static RetainedMappings* const retained = new RetainedMappings;  // never destroyed
  return *retained;
}

}  // namespace

void RetainNodeMemory(size_t bytes) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  r.limit = bytes;
  r.MakeRoom(0);
}

size_t RetainedNodeMemory() {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  return r.total;
}

size_t NodeMemoryInUse() {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  return r.in_use;
}

void* TakeRetained(size_t bytes, size_t* mapped) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  size_t best = r.mappings.size();
  for (size_t k = 0; k < r.mappings.size(); ++k) {
    const size_t have = r.mappings[k].bytes;
    if (have >= bytes && have - bytes <= bytes / 8 &&
        (best == r.mappings.size() || have < r.mappings[best].bytes)) {
      best = k;
    }
  }
  if (best == r.mappings.size()) {
    r.MakeRoom(bytes);
    return nullptr;
  }
  void* p = r.mappings[best].p;
  *mapped = r.mappings[best].bytes;
  r.total -= *mapped;
  r.in_use += *mapped;
  r.mappings.erase(r.mappings.begin() + static_cast<std::ptrdiff_t>(best));
  return p;
}

void NoteMapped(size_t mapped) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  r.in_use += mapped;
}

void GiveBack(void* p, size_t mapped) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  r.in_use -= mapped;
  r.MakeRoom(mapped);
  if (r.in_use + r.total + mapped > r.limit) {
    Unmap(p, mapped);
    return;
  }
  r.mappings.push_back({p, mapped});
  r.total += mapped;
}

}  // namespace pocketing::internal
