// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// contour.h: marching squares (paper section 3.3): the closed loops where a
// grid field crosses a level.
//
// A node is "above" when its value is >= level, "below" otherwise. Each cell
// edge joining a below node a and an above node b holds one vertex, at the
// linear interpolation a + s·(b - a), s = (level - v_a) / (v_b - v_a), clamped
// to [1e-6, 1 - 1e-6] so that a vertex never sits exactly on a node (two
// vertices are never equal). Each cell joins its vertices pairwise inside it.
//
// Saddle cells (above and below corners alternating) are decided by the
// asymptotic decider: the value at the saddle point of the cell's bilinear
// interpolant, (v00·v11 - v10·v01) / (v00 + v11 - v10 - v01), joins the above
// corners when it is >= level and separates them otherwise. Each cell decides
// alone, yet the result is consistent: vertices live on edges, which cells
// share, and the decider agrees with the topology of the bilinear
// interpolant, whose two branches in a saddle cell are disjoint.
//
// Every loop is closed, has no repeated point and does not intersect itself or
// another loop. Loops run with the above side on their left: a loop around an
// above region runs counter-clockwise, a loop around a below region (a hole)
// clockwise.

#ifndef POCKETING_CORE_CONTOUR_H_
#define POCKETING_CORE_CONTOUR_H_

#include <cstdint>
#include <memory_resource>
#include <span>
#include <vector>

#include "core/grid.h"
#include "core/vec2.h"

namespace pocketing {

// ContourVertex is a vertex of a traced loop: its position and the grid edge
// it lies on, `below` and `above` being the edge's nodes on either side of the
// level.
struct ContourVertex {
  Vec2 point;
  uint32_t below = 0;
  uint32_t above = 0;
};

// ContourLoop is one closed loop (the last vertex joins the first).
struct ContourLoop {
  std::vector<ContourVertex> vertices;
  // signed_area is the shoelace area: > 0 counter-clockwise (an outer loop).
  double signed_area = 0.0;
};

// ContourStats describes what tracing met on the way.
struct ContourStats {
  // saddle_cells counts the cells whose corners alternate above/below: the
  // level pinches within one cell there, so the grid alone decides whether
  // the two sides connect. first_saddle is the centre of the first one.
  uint32_t saddle_cells = 0;
  Vec2 first_saddle;
};

// ContourScratch is the tracer's working memory, kept from one call to the
// next so that repeated calls on one grid allocate it and fault it in once
// rather than once per call (on a virtual machine a fresh page costs about
// as much as tracing a few hundred cells). Its members are the tracer's
// business: callers only construct one (its memory from `memory`, which
// must outlive it) and pass it, one per thread. The cell marks (one bit per
// cell) are all zero between calls; a call clears them at a cost in
// proportion to its nodes.
struct ContourScratch {
  explicit ContourScratch(std::pmr::memory_resource* memory = std::pmr::get_default_resource())
      : cell_marks(memory),
        vertices(memory),
        next(memory),
        bottom(memory),
        top(memory),
        vertical(memory),
        touched_bottom(memory),
        touched_top(memory),
        touched_vertical(memory),
        seen(memory) {}

  std::pmr::vector<uint64_t> cell_marks;
  std::pmr::vector<ContourVertex> vertices;
  std::pmr::vector<uint32_t> next;
  std::pmr::vector<uint32_t> bottom, top, vertical;
  std::pmr::vector<uint32_t> touched_bottom, touched_top, touched_vertical;
  std::pmr::vector<uint8_t> seen;
};

// TraceContours returns every loop of `values` (one per node of `grid`, in
// any NodeLayout) at `level`. Non-finite values count as far above (+inf) or
// far below (-inf, NaN). `stats`, when given, receives what ContourStats
// describes.
std::vector<ContourLoop> TraceContours(const Grid& grid, NodeView<double> values, double level,
                                       ContourStats* stats = nullptr);

// TraceContours over row-major values (width·height of them).
inline std::vector<ContourLoop> TraceContours(const Grid& grid, std::span<const double> values,
                                              double level, ContourStats* stats = nullptr) {
  return TraceContours(grid, NodeView<double>(values, grid), level, stats);
}

// TraceContoursNear returns what TraceContours returns (the same loops,
// vertices and order, bit for bit) provided every cell crossing the level
// has a corner among `nodes` (grid node indices, any order, repeats
// allowed), visiting only the cells with a corner among them: its cost
// grows with nodes.size() and the loops' length, not with the grid (plus
// one bit per cell of scratch). A crossing cell left out breaks the chains
// through it; *complete (when given) is then false and the loops must not
// be used. A loop all of whose cells were left out is simply missing, so
// the caller must know where the level can be (see toolpath.cc).
// `scratch`, when given, is the working memory kept between calls (see
// ContourScratch).
std::vector<ContourLoop> TraceContoursNear(const Grid& grid, NodeView<double> values, double level,
                                           std::span<const uint32_t> nodes,
                                           ContourStats* stats = nullptr, bool* complete = nullptr,
                                           ContourScratch* scratch = nullptr);

// SignedArea returns the shoelace area of a closed polygon (> 0: counter-
// clockwise).
double SignedArea(std::span<const Vec2> points);

// ContainsPoint reports whether p is inside the closed polygon (crossing
// number; points on the polygon may go either way).
bool ContainsPoint(std::span<const Vec2> polygon, Vec2 p);

}  // namespace pocketing

#endif  // POCKETING_CORE_CONTOUR_H_
