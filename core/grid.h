// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// grid.h: the uniform Cartesian grid the distance field lives on.
//
// Node (i, j), 0 <= i < width, 0 <= j < height, sits at origin + h·(i, j) and
// has index j·width + i. Cell (i, j) is the square with corners (i, j) and
// (i + 1, j + 1). Node indices are always this row-major index; where a
// per-node array is stored in another order (the march's, NodeLayout below),
// it is read through a NodeView, which takes node indices or (i, j).

#ifndef POCKETING_CORE_GRID_H_
#define POCKETING_CORE_GRID_H_

#include <cmath>
#include <cstdint>
#include <span>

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

// NodeLayout is where node (i, j) of a grid sits in a per-node array.
// RowMajor() is j·width + i. Grouped() stores the rows in groups of
// kGroupRows = 8: node (i, j) at (j / 8)·8·width + 8·i + j mod 8, so a
// 64-byte line of doubles is one column of 8 rows, and a line of bytes 8
// columns of 8 rows. The march uses it (fast_marcher.h, "Layout"): its
// neighbours above and below are then mostly in a line it is already
// reading, where row-major they are a whole row away. A grouped array has
// slot_count() = width · (height rounded up to 8) elements; the padding rows
// are never nodes.
struct NodeLayout {
  static constexpr uint32_t kGroupShift = 3;
  static constexpr uint32_t kGroupRows = uint32_t{1} << kGroupShift;

  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t shift = 0;  // log2 of the rows per group: 0 row-major, 3 grouped

  static NodeLayout RowMajor(const Grid& grid) { return {grid.width, grid.height, 0}; }
  static NodeLayout Grouped(const Grid& grid) { return {grid.width, grid.height, kGroupShift}; }

  // Slot returns where node (i, j) is stored.
  uint64_t Slot(uint32_t i, uint32_t j) const {
    const uint32_t mask = (uint32_t{1} << shift) - 1;
    return ((uint64_t{j >> shift} * width + i) << shift) + (j & mask);
  }
  // SlotOf returns where the node with (row-major) index `node` is stored.
  uint64_t SlotOf(uint64_t node) const {
    return shift == 0
               ? node
               : Slot(static_cast<uint32_t>(node % width), static_cast<uint32_t>(node / width));
  }
  // slot_count returns the number of elements of an array in this layout.
  uint64_t slot_count() const {
    const uint64_t rows = (uint64_t{height} + (uint64_t{1} << shift) - 1) >> shift << shift;
    return rows * width;
  }
};

// NodeView is a read-only per-node array of a grid stored in `layout`. It
// does not own the elements; they must outlive it. An empty view (no
// array) has size() 0.
template <typename T>
class NodeView {
 public:
  NodeView() = default;
  NodeView(const T* data, NodeLayout layout) : data_(data), layout_(layout) {}
  // NodeView over a row-major array of width·height elements.
  NodeView(std::span<const T> row_major, const Grid& grid)
      : data_(row_major.data()), layout_(NodeLayout::RowMajor(grid)) {}

  // operator[] returns the element of the node with (row-major) index `node`.
  T operator[](uint64_t node) const { return data_[layout_.SlotOf(node)]; }
  // at returns the element of node (i, j).
  T at(uint32_t i, uint32_t j) const { return data_[layout_.Slot(i, j)]; }

  // size returns the number of nodes, 0 for an empty view.
  uint64_t size() const { return data_ == nullptr ? 0 : uint64_t{layout_.width} * layout_.height; }
  bool empty() const { return size() == 0; }
  const NodeLayout& layout() const { return layout_; }

 private:
  const T* data_ = nullptr;
  NodeLayout layout_;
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
