// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// topology_refine.h: the loops of one level {phi = L} of a pocket's exact
// signed distance, decided from exact evaluations alone (no grid values), for
// the levels whose grid topology is in doubt (toolpath.cc). Internal: callers
// outside core must not use it.
//
// The argument is docs/design/certified_topology.md, "Level topology". In
// short: a quadtree over the grid's box drops every square whose centre value
// differs from L by more than half its diagonal (phi is 1-Lipschitz, so it
// holds no point of the level), splits the others down to side <= h, and
// keeps a square Q of the band as a leaf once every direction from a nearest
// boundary point of a point of Q to that point lies in one open half-plane
// {p · e > 0} (then phi increases strictly along e in Q, so the level in Q is
// a union of graphs over the line perpendicular to e, each joining two points
// of Q's edges). The crossings of the level with a leaf's edges are found in
// closed form (the level there lies on the offset lines and circles of the
// candidate features), paired within each leaf by their position across e,
// and matched between neighbouring leaves into loops. A square that the
// half-plane test cannot certify holds a critical point of phi near the level
// (a pinch or a local maximum); it is split until the test passes or its
// side is below `min_cell`.
//
// Splines (design doc, "Splines"): a boundary with Bézier spans is refined on
// an approximation by chords within min_cell/8 of them (|phi_true - phi| <=
// min_cell/4 everywhere; the band is widened by that), each chord carrying
// the cone of its span's normals, so that one axis e certifies both the
// approximation and the true distance in every leaf; the loops are then the
// true level's (same count, same nesting), and their points are moved onto
// the true level.

#ifndef POCKETING_CORE_INTERNAL_TOPOLOGY_REFINE_H_
#define POCKETING_CORE_INTERNAL_TOPOLOGY_REFINE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/pocket.h"
#include "core/vec2.h"

namespace pocketing::internal {

// RefineLimits bound one level's refinement.
struct RefineLimits {
  // min_cell: squares whose side would drop below it are not split (pocket
  // units; the request's tolerance).
  double min_cell = 1e-3;
  // chord_tolerance: the points of a loop are dense enough that each chord's
  // midpoint is within it of the level (pocket units; the request's
  // tolerance).
  double chord_tolerance = 1e-3;
  // follow_level: trace the level between crossings (RefinedLoop::points
  // dense to chord_tolerance); false keeps only the crossings with the
  // leaves' edges (each chord then within a leaf: enough to count and
  // compare loops, at a fraction of the cost). Without it, with splines, the
  // crossings stay on the approximation's level (within min_cell/4 of the
  // true one, not moved onto it), and RefinedLoop::features and ::params
  // are empty.
  bool follow_level = true;
  // max_leaf: the largest square kept as a leaf (0: h, RefineLevel's
  // argument). Any size is sound for the loops (a leaf is one the
  // half-plane test certifies, whatever its side); h keeps the traced
  // points at least as dense as the grid's.
  double max_leaf = 0.0;
  // max_cells: squares visited (each costs one exact signed distance).
  uint64_t max_cells = uint64_t{1} << 21;
  // max_measurements: feature distances measured (candidate searches and
  // crossing tests).
  uint64_t max_measurements = uint64_t{1} << 26;
};

// RefinedLoop is one loop of the level: points on the exact offset (to
// ~1e-12 relative; ~1e-11 of the pocket's size with splines), in order, the
// region above the level on the left, no chord's midpoint farther than
// RefineLimits::chord_tolerance (+ min_cell/4 with splines) from the level;
// and the nearest feature of each point, on the Boundary given to
// RefineLevel (never the approximation's).
struct RefinedLoop {
  std::vector<Vec2> points;
  std::vector<uint32_t> features;
  // params[k]: the parameter of points[k]'s nearest point on features[k]
  // (Boundary::Nearest), a seed for a Bézier feature's local search.
  std::vector<double> params;
  double signed_area = 0.0;  // shoelace: > 0 counter-clockwise (an outer loop)
};

// RefineResult is the outcome of RefineLevel.
struct RefineResult {
  // certified: every square of the box was either cleared or certified, and
  // the crossings matched into closed loops; `loops` are then the level's
  // loops. Otherwise `note` says why (and where) and `loops` is empty.
  bool certified = false;
  std::string note;
  std::vector<RefinedLoop> loops;
  uint64_t cells = 0;         // squares visited
  uint64_t measurements = 0;  // feature distances measured
  uint32_t leaves = 0;        // certified squares holding a crossing
};

// RefineLevel returns the loops of {SignedDistance = level} inside `box`
// (which must contain every point of the level: the grid's box), with leaves
// no larger than `h`. `level` > 0. Never aborts; every loop is bounded by
// `limits`.
RefineResult RefineLevel(const Boundary& boundary, const Box& box, double h, double level,
                         const RefineLimits& limits);

}  // namespace pocketing::internal

#endif  // POCKETING_CORE_INTERNAL_TOPOLOGY_REFINE_H_
