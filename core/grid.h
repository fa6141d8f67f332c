// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// grid.h: the uniform Cartesian grid the distance field lives on.
//
// Node (i, j), 0 <= i < width, 0 <= j < height, sits at origin + h·(i, j) and
// has index j·width + i. Cell (i, j) is the square with corners (i, j) and
// (i + 1, j + 1).

#ifndef POCKETING_CORE_GRID_H_
#define POCKETING_CORE_GRID_H_

#include <cmath>
#include <cstdint>

#include "core/vec2.h"

namespace pocketing {

// Grid is the geometry of a node lattice; it owns no values.
struct Grid {
  Vec2 origin;
  double h = 1.0;  // node spacing, in the pocket's unit
  uint32_t width = 0;
  uint32_t height = 0;

  // node_count returns width·height.
  uint64_t node_count() const { return uint64_t{width} * height; }

  // Index returns the index of node (i, j).
  uint32_t Index(uint32_t i, uint32_t j) const { return j * width + i; }

  // Position returns the coordinates of node (i, j).
  Vec2 Position(uint32_t i, uint32_t j) const { return {origin.x + h * i, origin.y + h * j}; }

  // PositionOf returns the coordinates of the node with index `node`.
  Vec2 PositionOf(uint32_t node) const { return Position(node % width, node / width); }

  // finite reports whether every node's coordinates are finite (a spacing
  // near the largest double overflows them).
  bool finite() const {
    return std::isfinite(origin.x) && std::isfinite(origin.y) &&
           std::isfinite(origin.x + (width - 1.0) * h) &&
           std::isfinite(origin.y + (height - 1.0) * h);
  }
};

// GridMargin is the number of cells a pocket's grid extends beyond the
// pocket's bounding box on every side, so that every node of the region has
// all eight neighbours and the grid border is outside the region.
inline constexpr int kGridMargin = 2;

// GridFor returns the grid of spacing h covering `bounds` with kGridMargin
// cells to spare on every side, or a grid with width 0 when h is not positive
// and finite, when either dimension would exceed 2^31 nodes, or when the
// nodes' coordinates would not be finite (Grid::finite). Cheap: callers
// use it to refuse oversized jobs before anything is allocated.
inline Grid GridFor(const Box& bounds, double h) {
  Grid grid;
  if (!(h > 0.0) || !std::isfinite(h) || bounds.empty()) return grid;
  const double w = std::ceil(bounds.width() / h) + 1 + 2 * kGridMargin;
  const double hh = std::ceil(bounds.height() / h) + 1 + 2 * kGridMargin;
  if (!(w < 2147483648.0) || !(hh < 2147483648.0)) return grid;
  grid.h = h;
  grid.origin = {bounds.min.x - kGridMargin * h, bounds.min.y - kGridMargin * h};
  grid.width = static_cast<uint32_t>(w);
  grid.height = static_cast<uint32_t>(hh);
  return grid.finite() ? grid : Grid{};
}

// GridNodeCount returns the node count GridFor(bounds, h) would have, as a
// double so that absurd requests (10^12 nodes) are represented exactly enough
// to be refused.
inline double GridNodeCount(const Box& bounds, double h) {
  if (!(h > 0.0) || !std::isfinite(h) || bounds.empty()) return 0.0;
  return (std::ceil(bounds.width() / h) + 1 + 2 * kGridMargin) *
         (std::ceil(bounds.height() / h) + 1 + 2 * kGridMargin);
}

}  // namespace pocketing

#endif  // POCKETING_CORE_GRID_H_
