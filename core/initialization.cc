// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/initialization.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <thread>
#include <vector>

#include "core/geometry.h"

namespace pocketing {

namespace {

// Below this many nodes the distances are computed on the calling thread
// alone: a thread costs more to start than a few thousand queries.
constexpr size_t kNodesPerThread = 16384;

}  // namespace

std::vector<InitialNode> InitializeNearBoundary(const Boundary& boundary, const Grid& grid,
                                                double sample_ratio) {
  const double res = std::clamp(sample_ratio, 1e-6, 1.0);
  const double ds = res * grid.h;
  const int64_t w = grid.width;
  const int64_t hgt = grid.height;

  // Mark the 3x3 block around the node nearest each sample, one bit per
  // node; reading the bits in order gives the nodes in increasing index,
  // each once.
  std::vector<uint64_t> marked((static_cast<uint64_t>(w) * hgt + 63) / 64, 0);
  uint64_t first_word = marked.size(), last_word = 0;
  for (const Feature& feature : boundary.features()) {
    for (double t : SampleParameters(feature, ds)) {
      const Vec2 p = PointAt(feature, t);
      const int64_t ci = static_cast<int64_t>(std::llround((p.x - grid.origin.x) / grid.h));
      const int64_t cj = static_cast<int64_t>(std::llround((p.y - grid.origin.y) / grid.h));
      for (int64_t dj = -1; dj <= 1; ++dj) {
        for (int64_t di = -1; di <= 1; ++di) {
          const int64_t i = ci + di;
          const int64_t j = cj + dj;
          if (i < 0 || j < 0 || i >= w || j >= hgt) continue;
          const uint64_t n = static_cast<uint64_t>(j * w + i);
          marked[n / 64] |= uint64_t{1} << (n % 64);
          first_word = std::min(first_word, n / 64);
          last_word = std::max(last_word, n / 64);
        }
      }
    }
  }
  // Counted first so that the list is allocated once: growing it by
  // doubling would fault fresh pages for every copy (a page fault can cost
  // tens of microseconds on a virtual machine).
  size_t count = 0;
  for (uint64_t k = first_word; k <= last_word && k < marked.size(); ++k) {
    count += static_cast<size_t>(std::popcount(marked[k]));
  }
  std::vector<InitialNode> nodes;
  nodes.reserve(count);
  for (uint64_t k = first_word; k <= last_word && k < marked.size(); ++k) {
    for (uint64_t bits = marked[k]; bits != 0; bits &= bits - 1) {
      nodes.push_back({static_cast<uint32_t>(k * 64 + std::countr_zero(bits)), 0.0, 0, 0.0});
    }
  }
  marked = {};

  // Each node's distance is independent of the others': large bands are
  // split between threads (the result does not depend on how).
  auto measure = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      InitialNode& n = nodes[k];
      const Vec2 q = grid.PositionOf(n.node);
      const BoundaryPoint at = boundary.Nearest(q);
      n.value = at.distance > 0.0 ? boundary.Side(q, at) * at.distance : 0.0;
      n.feature = at.feature;
      n.t = at.t;
    }
  };
  const size_t threads = std::min<size_t>({std::max(1u, std::thread::hardware_concurrency()), 4,
                                           std::max<size_t>(1, nodes.size() / kNodesPerThread)});
  if (threads <= 1) {
    measure(0, nodes.size());
    return nodes;
  }
  std::vector<std::thread> helpers;
  const size_t chunk = (nodes.size() + threads - 1) / threads;
  for (size_t t = 1; t < threads; ++t) {
    helpers.emplace_back(measure, std::min(nodes.size(), t * chunk),
                         std::min(nodes.size(), (t + 1) * chunk));
  }
  measure(0, std::min(nodes.size(), chunk));
  for (std::thread& t : helpers) t.join();
  return nodes;
}

}  // namespace pocketing
