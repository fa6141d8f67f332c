// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fixtures.h: the reference problems that the tests and the benchmarks share,
// each with its exact answer where one exists.

#ifndef POCKETING_TESTS_TESTING_FIXTURES_H_
#define POCKETING_TESTS_TESTING_FIXTURES_H_

#include <cstdint>
#include <vector>

#include "core/fast_marcher.h"
#include "core/grid.h"
#include "core/pocket.h"
#include "core/toolpath.h"

namespace pocketing::testing {

// PointSourceGrid returns the grid of the paper's error analysis (section
// 3.4.2): nodes at multiples of h covering the box [0, side]^2.
Grid PointSourceGrid(double side, double h);

// PointSourceSeedNodes returns the nodes SeedPointSource seeds: the four
// corners of the grid cell `source` falls in (clamped to the grid).
std::vector<uint32_t> PointSourceSeedNodes(const Grid& grid, Vec2 source);

// SeedPointSource seeds `marcher` as the paper's section 3.1 does for a point
// source at `source`: the four corners of the cell the point falls in, each
// with its exact distance. For Scheme::kExact the seeds carry feature 0, which
// must be the degenerate line {source, source}.
void SeedPointSource(FastMarcher& marcher, Vec2 source);

// PointSourceFeature returns the degenerate line at `source`: the feature a
// point source is measured to.
Feature PointSourceFeature(Vec2 source);

// FieldError is the error of a field against an exact one: the paper's L1
// (max |T - T_exact|, Eq. 8) and L2 (mean |T - T_exact|, Eq. 9) over the nodes
// compared.
struct FieldError {
  double mean = 0.0;
  double max = 0.0;
  uint64_t nodes = 0;
};

// PointSourceError compares a marched field with the exact distance to
// `source` over every node of the grid.
FieldError PointSourceError(const FastMarcher& marcher, Vec2 source);

// RectangleLoop returns the axis-aligned rectangle [x0, x1] x [y0, y1] as four
// lines, counter-clockwise.
Loop RectangleLoop(double x0, double y0, double x1, double y1);

// CircleLoop returns the full circle of `radius` about `center` as one arc.
Loop CircleLoop(Vec2 center, double radius);

// Fig10Pocket returns the paper's Fig. 10 pocket: the square [0, 500]^2 with
// two 100 x 100 square islands, [125, 225] x [200, 300] and
// [300, 400] x [200, 300]. The paper does not give the islands' positions;
// ours are side by side at mid-height with unequal gaps (75 between the
// islands, 125 and 100 to the side walls, 200 above and below) so that every
// topological event happens at its own offset: the islands' offsets merge at
// 37.5, join the right wall at 50 and the left wall at 62.5, which splits the
// region in two.
Pocket Fig10Pocket();

// Fig10Distance returns the exact signed distance of Fig10Pocket() at p
// (positive in the region), in closed form.
double Fig10Distance(Vec2 p);

// ThreeIslandsPocket returns a circle pocket (radius 100 about the origin)
// with three circular islands of radius 10, 50 from its centre at 120
// degrees: (-50, 0), (25, 43.30), (25, -43.30).
Pocket ThreeIslandsPocket();

// ThreeIslandsDistance returns the exact signed distance of
// ThreeIslandsPocket() at p, in closed form.
double ThreeIslandsDistance(Vec2 p);

// ThreeIslandsCentres returns the three islands' centres.
std::vector<Vec2> ThreeIslandsCentres();

// BlobCurve returns a closed rational cubic NURBS (6 spans, one weight of 2
// and one of 0.7, tangent-continuous where it closes at (0, -50)).
Nurbs BlobCurve();

// BlobPocket returns the pocket bounded by BlobCurve().
Pocket BlobPocket();

// RectangleDistance returns the distance from p to the closed rectangle
// [x0, x1] x [y0, y1] (0 inside).
double RectangleDistance(Vec2 p, double x0, double y0, double x1, double y1);

// ManyIslandsPocket returns the "many islands" benchmark pocket: the square
// [0, 1000]^2 with 400 islands on a 20 x 20 lattice, island (i, j) centred
// at (25 + 50i, 25 + 50j), each the regular 64-gon inscribed in the circle of
// radius kManyIslandsRadius about its centre (vertex k at angle 2·pi·k/64),
// as 64 lines. With R = 3 and S = 4 (levels 3, 7, ..., 23) no topological
// event is within 1 of a level: the islands' offsets meet the walls' at 8
// (vertex to wall 16) and each other at 16 (vertex to vertex 32), and the
// largest distance, at the lattice cells' centres, is 25·sqrt(2) - 9 = 26.36.
Pocket ManyIslandsPocket();

// kManyIslandsRadius is the circumradius of ManyIslandsPocket()'s islands.
inline constexpr double kManyIslandsRadius = 9.0;

// ManyIslandsDistance returns the exact signed distance of
// ManyIslandsPocket() at p (positive in the region), from the walls and the
// polygons of the islands near p.
double ManyIslandsDistance(Vec2 p);

}  // namespace pocketing::testing

#endif  // POCKETING_TESTS_TESTING_FIXTURES_H_
