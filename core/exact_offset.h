// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// exact_offset.h: contour projection for Scheme::kExact. The grid decides the
// topology (which loops a level has, how they nest); the geometry of every
// output point comes from the input curves.
//
// A level-L offset of the boundary is made of pieces, each the offset of one
// "element" of the boundary: the interior of a feature (a line's offset is a
// line, an arc's a concentric arc, a spline's a curve) or a corner joint
// between two features (a circle of radius L about the joint, where the
// region wraps around a convex corner of an island). Pieces meet either
// tangentially (at the offset of a smooth joint, or where a feature's offset
// runs into the circle about its end) or at a true corner, where two offsets
// intersect.
//
// OffsetProjector::Project turns one marching-squares loop into that piecewise curve:
//  1. Every grid vertex p moves onto the offset of the feature nearest to it:
//     q = foot + L·(p - foot)/|p - foot|, accepted when the global nearest
//     boundary point of q is L away (Boundary::Nearest), else retried with
//     the feature that was nearer, else dropped (it lies where two offsets
//     cross and neither piece reaches it).
//  2. Between consecutive accepted points on different elements, the break
//     point is inserted: the offset of the shared joint (tangential
//     transitions) or the intersection of the two offsets (corners), found by
//     Newton-Raphson on d_a(x) = L, d_b(x) = L, where d is the distance to
//     the element and its gradient the unit vector from the foot point.
//     A third element nearer at the intersection is inserted in between.
//     Where that fails because several elements lie between the two points
//     along one boundary loop (a fine polygon's edges and corner circles,
//     shorter than h), the chain of their tangential breaks is inserted,
//     each break and each piece's midpoint checked to be on the level.
//  3. Each piece between two break points is regenerated from its element
//     alone: a line from break to break, arcs subdivided so that the chord
//     error is at most the tolerance, spline offsets sampled adaptively to the
//     same tolerance. Grid points inside a piece only tell its direction, so
//     the output does not depend on h (only the topology does).
// Tolerances: points lie on the exact offset to ~1e-12 relative to the
// pocket's size; chords stray from it by at most `tolerance` (pocket units).

#ifndef POCKETING_CORE_EXACT_OFFSET_H_
#define POCKETING_CORE_EXACT_OFFSET_H_

#include <cstdint>
#include <memory>
#include <memory_resource>
#include <span>
#include <vector>

#include "core/contour.h"
#include "core/pocket.h"
#include "core/toolpath.h"

namespace pocketing {

// ProjectionStats counts what the projection could not do exactly.
struct ProjectionStats {
  uint32_t dropped_vertices = 0;   // grid vertices with no valid projection
  uint32_t unresolved_breaks = 0;  // element changes joined by a straight chord
};

// OffsetProjector projects a job's contours onto exact offsets. Build one per
// job (it caches which joints are corners) and use it from one thread at a
// time (see Project).
class OffsetProjector {
 public:
  // OffsetProjector prepares projection for `boundary` (which must outlive
  // it) on a grid of spacing h with chord tolerance `tolerance`.
  // Project's working memory comes from `scratch_memory`, which must
  // outlive the projector.
  OffsetProjector(const Boundary& boundary, double h, double tolerance,
                  std::pmr::memory_resource* scratch_memory = std::pmr::get_default_resource());

  // Project returns the exact level-`level` contour traced by `loop`.
  // `node_features` and `node_params` are the marcher's per-node features and
  // parameters (FastMarcher::features(), feature_params(); empty params
  // when the boundary has no Bézier feature, which need none). The contour has
  // points and segments (lines, arcs, polylines for spline offsets), in the
  // loop's orientation; no points when nothing could be projected.
  // Project keeps its working memory from one call to the next (a job's
  // loops are projected one after another, and fresh memory is slow to fault
  // in on a virtual machine), so calls on one OffsetProjector must not run
  // concurrently: one per thread.
  Contour Project(const ContourLoop& loop, double level, NodeView<uint32_t> node_features,
                  NodeView<float> node_params, ProjectionStats* stats);

  // ProjectPoints is Project for a loop known only by its points (no grid
  // edges): `features[k]` is the nearest feature of points[k] (Boundary::
  // Nearest; a spline feature starts from t = 0 and, where that does not
  // reach, from the feature's global closest point), and `signed_area` the
  // loop's shoelace area (its orientation). Used for the loops of certified
  // levels (internal/topology_refine.h).
  Contour ProjectPoints(std::span<const Vec2> points, std::span<const uint32_t> features,
                        double signed_area, double level, ProjectionStats* stats);

  OffsetProjector(OffsetProjector&&) noexcept;
  OffsetProjector& operator=(OffsetProjector&&) = delete;
  ~OffsetProjector();

 private:
  struct Scratch;  // Project's working memory (exact_offset.cc)

  const Boundary& boundary_;
  double h_;
  double tolerance_;
  double scale_;                          // the pocket's size, for relative tolerances
  std::vector<uint8_t> corner_at_start_;  // per feature: its start joint is a corner
  std::vector<uint8_t> convex_island_;    // per loop: a convex island (region outside)
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace pocketing

#endif  // POCKETING_CORE_EXACT_OFFSET_H_
