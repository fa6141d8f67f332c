// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/initialization.h"

#include <algorithm>
#include <cmath>

#include "core/geometry.h"

namespace pocketing {

std::vector<InitialNode> InitializeNearBoundary(const Boundary& boundary, const Grid& grid,
                                                double sample_ratio) {
  const double res = std::clamp(sample_ratio, 1e-6, 1.0);
  const double ds = res * grid.h;
  const int64_t w = grid.width;
  const int64_t hgt = grid.height;

  // Mark the 3x3 block around the node nearest each sample.
  std::vector<uint32_t> marked;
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
          marked.push_back(static_cast<uint32_t>(j * w + i));
        }
      }
    }
  }
  std::sort(marked.begin(), marked.end());
  marked.erase(std::unique(marked.begin(), marked.end()), marked.end());

  std::vector<InitialNode> nodes;
  nodes.reserve(marked.size());
  for (uint32_t node : marked) {
    const Vec2 q = grid.PositionOf(node);
    const BoundaryPoint at = boundary.Nearest(q);
    const double value = at.distance > 0.0 ? boundary.Side(q, at) * at.distance : 0.0;
    nodes.push_back({node, value, at.feature, at.t});
  }
  return nodes;
}

}  // namespace pocketing
