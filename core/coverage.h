// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// coverage.h: the material a toolpath leaves uncut.
//
// Notation. phi is the pocket's signed distance (positive in the region), R
// the tool radius, W >= R the offset of the first level (R, or R + stock when
// the stock is meant to stay), P the toolpath (every position of the tool's
// centre at depth: the passes and the helix circles), d_P(p) = min over x in P
// of |p - x|, and tol the stated tolerance (lengths in the pocket's unit).
//
// What a tool can reach at all. The centre may only go where phi >= W (closer
// would cut the wall or the stock), so the tool can remove exactly the points
// within R of {phi >= W}. Corners of the pocket sharper than the tool, and the
// stock, are farther than that from every admissible centre: no toolpath cuts
// them, and they are not residual.
//
// Residual. Res = {p : phi(p) >= W and d_P(p) > R + tol}.
// Why the condition phi >= W loses nothing: the first level {phi = W} is part
// of P, and a reachable point p with phi(p) < W is within R of {phi >= W},
// whose closest point to p lies on {phi = W}, so d_P(p) <= R. Conversely,
// inside {phi >= W} the segment from p to its nearest wall point crosses
// {phi = W} after phi(p) - W, so d_P(p) <= phi(p) - W: every residual point
// has phi >= W + R + tol. A residual region is therefore never clipped by the
// condition, and the whole tool fits anywhere in it (clear_residuals relies on
// that). The cusp height of a residual point is d_P(p) - R (how far it is from
// being cut); of a region, its maximum.
//
// On the grid (spacing h, finer than the job's: min(R, S)/16 by default):
//  - phi: PocketField, a Scheme::kExact march of the whole grid.
//  - d_P: a second kExact march with P's lines and arcs as the features,
//    seeded at every node within one node of P with its exact distance to the
//    feature that sampled it (samples at most h apart), marched to
//    R + tol + 2h. Marched values are distances to actual points of P, hence
//    >= d_P: every node with phi >= W whose marched value exceeds R + tol is
//    measured again exactly (nearest feature, exact to ~1e-12 relative). The
//    residual nodes are then exactly the nodes of Res.
//  - Regions: the loops of f = min(phi - W, d_P - R - tol) at level 0+
//    (marching squares; outer loops counter-clockwise, holes clockwise) are
//    the outlines; every residual node belongs to the smallest outer loop
//    around it.
//  - Area: a grid cell whose four corners are residual counts whole; every
//    other cell within 3 cells of a residual node that may hold a residual
//    point is integrated on a 6x6 sub-grid of exact values of f (linear on
//    each sub-triangle), so the area error is O((h/6)^2) per unit of
//    outline, acute corners of the outline included (marching squares alone
//    cuts them: ~10% of a small cusp's area at h = R/16).
//  - Cusp: the largest d_P - R over a region's nodes, refined around the best
//    node by 9x9 patterns of exact evaluations (spacing h/4, h/16, h/64,
//    each repeated from its best point while it improves, at most 8 times),
//    so it is within about h/64 of the region's true maximum. A refined
//    region (below) starts from its deepest sample at its local spacing; a
//    ridge thinner than that spacing may keep the search below the region's
//    maximum, so its cusp is an exact value attained in it, not always the
//    largest.
//  - Certification between the nodes (docs/design/certified_topology.md,
//    §1): f is 1-Lipschitz, so a square of side s whose centre value f(c)
//    satisfies f(c) + s/sqrt(2) <= eps holds no point with f > eps. Every
//    grid cell that its corners' values (upper bounds of f) cannot clear
//    that way, and that has no corner next to a residual node, is refined
//    by a quadtree of exact evaluations (centre values, four children)
//    until each square is cleared or holds an exact point with f > 0. The
//    squares stop at side eps·sqrt(2), where a centre with f <= 0 clears
//    them, so the depth is at most log2(h / (eps·sqrt(2))) + 1. Finds in
//    cells that share a node make one region (ResidualRegion::refined),
//    outlined and integrated on a local grid of exact values (spacing
//    min(h/8, half the smallest quadtree square), at most 64 nodes a side).
//
// Guarantee. Let t = CertifiedThickness(tol, h) (tol itself unless tol <
// h/1024 or tol > h·sqrt(2)) and eps = t/2. If a residual region holds a
// disc of diameter > t (its "thickness" exceeds t), its centre c has
// f(c) > eps (phi - W and d_P - R - tol are distances to the complements of
// their sets, offset; docs/design/certified_topology.md), and then the grid
// cell containing c either lies within 3 cells of a residual node (it is
// part of that node's region, whose area integrates it; c is within
// 4·sqrt(2)·h of a reported sample) or its quadtree found a residual point.
// So a report with no region means: no uncut material thicker than t, i.e.
// every point where the tool can reach has d_P <= R + tol + t/2. Thinner
// residual (f <= eps everywhere) may go unreported. A separate residual
// piece within 3 cells of a grid region counts with that region; clearing
// the region cuts within R of its samples and the next check sees the rest.
// A refined region thinner than its local grid's spacing (see above;
// coarser than h/8 for regions longer than about 8 cells) may show no
// local node: its outline is then the quadtree square of its deepest find
// and its area an underestimate (its samples and cusp are still exact).
//
// Cost: two marches of the coverage grid (17 bytes per node each, plus 9 for
// f), one exact query per candidate node and 49 per outline cell, plus the
// quadtree: about 2 evaluations per level of depth per unit of length
// (in cells) of the set where -h/sqrt(2) < f <= 0 away from the residual.

#ifndef POCKETING_CORE_COVERAGE_H_
#define POCKETING_CORE_COVERAGE_H_

#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/fast_marcher.h"
#include "core/geometry.h"
#include "core/grid.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "core/vec2.h"

namespace pocketing {

// PocketField is phi on a grid, marched to the end with Scheme::kExact from
// the exact initialization (initialization.h). It keeps the marcher's
// per-node features so that contours traced on it can be projected onto exact
// offsets (exact_offset.h).
class PocketField {
 public:
  // PocketField prepares the field of `boundary` (which must outlive it) on
  // `grid`; nothing is marched until Solve().
  PocketField(const Boundary& boundary, const Grid& grid);

  PocketField(const PocketField&) = delete;
  PocketField& operator=(const PocketField&) = delete;

  // Solve marches every node. Returns false when `stop` asked to stop.
  bool Solve(const StopRequested& stop = nullptr);

  const Boundary& boundary() const { return *boundary_; }
  const Grid& grid() const { return marcher_.grid(); }
  // values returns phi per node (kUnreached outside the region).
  NodeView<double> values() const { return marcher_.values(); }
  // features and feature_params are the marcher's (FastMarcher::features()).
  NodeView<uint32_t> features() const { return marcher_.features(); }
  NodeView<float> feature_params() const { return marcher_.feature_params(); }
  // max_value returns the largest phi of any node.
  double max_value() const { return marcher_.max_value(); }

 private:
  const Boundary* boundary_;
  FastMarcher marcher_;
};

// CoverageGrid returns the grid coverage is measured on for a pocket with
// bounds `bounds`: spacing `resolution` when it is > 0, else min(R, S)/16,
// coarsened by 5% steps until the grid has at most `max_nodes` nodes. Width 0
// when no grid can be made (see GridFor).
Grid CoverageGrid(const Box& bounds, double tool_radius, double stepover, double resolution,
                  uint64_t max_nodes);

// AppendPathFeatures appends to `out` the features of one tool-centre path:
// its segments decomposed (lines and arcs for toolpath segments), or, when it
// has none, the lines joining its points, and the closing line from the last
// point to the first when `closed`. A single point is one degenerate line.
void AppendPathFeatures(std::span<const Vec2> points, std::span<const Segment> segments,
                        bool closed, std::vector<Feature>* out);

// CoverageOptions are the constants of the residual's definition (above).
struct CoverageOptions {
  double tool_radius = 0.0;  // R > 0
  // reach_offset is W >= R: the offset of the first level.
  double reach_offset = 0.0;
  // tolerance is tol >= 0: material within R + tol of P counts as cut.
  double tolerance = kDefaultTolerance;
};

// ResidualSample is a grid node of a residual region and its exact distance
// to the toolpath.
struct ResidualSample {
  Vec2 point;
  double distance = 0.0;
};

// ResidualRegion is one connected piece of uncut material.
struct ResidualRegion {
  // area is the region's area (see Area above).
  double area = 0.0;
  // bounds is the box of the outline.
  Box bounds;
  // outline is the region's marching-squares loops: the outer loop first
  // (counter-clockwise), then its holes (clockwise).
  std::vector<std::vector<Vec2>> outline;
  // cusp_height is the largest d_P - R in the region (> tol), attained at
  // deepest_point.
  double cusp_height = 0.0;
  Vec2 deepest_point;
  // samples are the region's residual grid nodes (at least one); for a
  // refined region, its quadtree finds and the residual nodes of its local
  // grid (exact points, d_P > R + tol).
  std::vector<ResidualSample> samples;
  // refined is set for a region no grid node lies in, found by the
  // certification between the nodes (see Guarantee above).
  bool refined = false;
};

// CoverageReport is what a toolpath leaves.
struct CoverageReport {
  std::vector<ResidualRegion> regions;
  // residual_area is the sum of the regions' areas.
  double residual_area = 0.0;
  // max_cusp_height is the largest region cusp height, 0 without residual.
  double max_cusp_height = 0.0;
  // grid is the coverage grid; checked_nodes the nodes with phi >= W.
  Grid grid;
  uint64_t checked_nodes = 0;
  // remeasured_nodes counts the nodes whose marched distance was checked
  // exactly (marched value > R + tol).
  uint64_t remeasured_nodes = 0;
  // certified_thickness is t of the Guarantee above: no residual region
  // thicker than t goes unreported.
  double certified_thickness = 0.0;
  // refined_cells counts the grid cells the certification refined, and
  // refinement_evaluations the exact evaluations it made.
  uint64_t refined_cells = 0;
  uint64_t refinement_evaluations = 0;
};

// CertifiedThickness returns the thickness t below which a residual region
// may go unreported on a coverage grid of spacing h with tolerance
// `tolerance`: min(max(tolerance, h/1024), h·sqrt(2)) (see Guarantee above).
double CertifiedThickness(double tolerance, double h);

// ComputeCoverage returns the residual of `toolpath` (the features of every
// tool-centre path, AppendPathFeatures) in the pocket of `field` (solved).
// InvalidArgument for options out of range or an unsolved field; Cancelled
// when `stop` asked to stop.
absl::StatusOr<CoverageReport> ComputeCoverage(const PocketField& field,
                                               std::span<const Feature> toolpath,
                                               const CoverageOptions& options,
                                               const StopRequested& stop = nullptr);

// UncoveredNode is a grid node and its exact distance to a toolpath.
struct UncoveredNode {
  uint32_t node = 0;
  double distance = 0.0;
};

// FindUncoveredNodes returns, in increasing node order, every node with
// lo <= phi <= hi whose exact distance to `toolpath` exceeds `reach`, measured
// by direct exact queries (no march). `nodes_by_phi` lists the field's region
// nodes in increasing phi (NodesByPhi), so only the band's nodes are visited:
// the local check that adapt_stepover repeats for each candidate level. Same
// set as ComputeCoverage's residual nodes for lo = W, hi = +inf,
// reach = R + tol.
std::vector<UncoveredNode> FindUncoveredNodes(const PocketField& field,
                                              std::span<const uint32_t> nodes_by_phi,
                                              std::span<const Feature> toolpath, double lo,
                                              double hi, double reach);

// NodesByPhi returns the field's nodes with phi > 0 in increasing phi.
std::vector<uint32_t> NodesByPhi(const PocketField& field);

}  // namespace pocketing

#endif  // POCKETING_CORE_COVERAGE_H_
