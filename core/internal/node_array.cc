// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/internal/node_array.h"

#include <mutex>
#include <vector>

namespace pocketing::internal {
namespace {

// RetainedMappings is the process's store of retained mappings, oldest
// first. A handful at most (a job's three or four arrays per worker), so a
// linear search is enough.
struct RetainedMappings {
  struct Mapping {
    void* p;
    size_t bytes;
  };
  std::mutex mu;
  size_t limit = 0;
  size_t total = 0;
  std::vector<Mapping> mappings;

  // EvictTo unmaps the oldest mappings until at most `target` bytes are
  // retained. mu must be held.
  void EvictTo(size_t target) {
    size_t drop = 0;
    while (total > target && drop < mappings.size()) {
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
  r.EvictTo(bytes);
}

size_t RetainedNodeMemory() {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  return r.total;
}

void* TakeRetained(size_t bytes, size_t* mapped) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  size_t best = r.mappings.size();
  for (size_t k = 0; k < r.mappings.size(); ++k) {
    const size_t have = r.mappings[k].bytes;
    if (have >= bytes && have / 2 <= bytes &&
        (best == r.mappings.size() || have < r.mappings[best].bytes)) {
      best = k;
    }
  }
  if (best == r.mappings.size()) return nullptr;
  void* p = r.mappings[best].p;
  *mapped = r.mappings[best].bytes;
  r.total -= *mapped;
  r.mappings.erase(r.mappings.begin() + static_cast<std::ptrdiff_t>(best));
  return p;
}

void GiveBack(void* p, size_t mapped) {
  RetainedMappings& r = Retained();
  std::lock_guard<std::mutex> lock(r.mu);
  if (mapped > r.limit) {
    Unmap(p, mapped);
    return;
  }
  r.EvictTo(r.limit - mapped);
  r.mappings.push_back({p, mapped});
  r.total += mapped;
}

}  // namespace pocketing::internal
