// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// initialization.h: the exact signed distance at the grid nodes next to the
// boundary (paper section 3.1), which seeds the march.
//
// The paper samples every boundary curve at ds = res·h, takes the four
// corners of the cell each sample falls in, removes duplicates and computes
// each corner's distance to the curve by Newton-Raphson. We do the same with
// two differences, both for robustness on odd geometry:
//  1. Each sample marks the 3x3 nodes around the grid node nearest to it (a
//     superset of the paper's four corners). The boundary between consecutive
//     samples stays within ds/2 <= h/2 of one of them, and a disc of radius
//     h/2 meets at most the 2x2 cells around the node nearest its centre, so
//     every cell the boundary passes through has all four corners
//     initialized. Hence no grid edge or cell diagonal joins a region node to
//     an outside node except through initialized nodes, and the march, which
//     expands only from positive nodes, can never leak out of the region.
//  2. Each node's distance is the global nearest boundary point
//     (Boundary::Nearest, Newton-Raphson seeded from the nearest samples), not
//     only the nearest point of the curve whose sample marked it: a node
//     between a thin wall and an island is then measured to whichever is
//     nearer. Its sign is the side of that nearest point (Boundary::Side).
// Distances are exact to the closest-point solver's tolerance (~1e-12
// relative).
//
// For the exact scheme, SeedExactBand (below) replaces this narrow band with
// a wide one, measured directly on all cores, that already holds the first
// toolpath level; the grid schemes keep the paper's band, so that their
// accuracy stays the paper's.

#ifndef POCKETING_CORE_INITIALIZATION_H_
#define POCKETING_CORE_INITIALIZATION_H_

#include <cstdint>
#include <vector>

#include "core/fast_marcher.h"
#include "core/grid.h"
#include "core/pocket.h"

namespace pocketing {

// InitialNode is one initialized node: its index, signed distance (positive in
// the region) and the nearest boundary point's feature and parameter.
struct InitialNode {
  uint32_t node = 0;
  double value = 0.0;
  uint32_t feature = 0;
  double t = 0.0;
};

// InitializeNearBoundary returns the initialized nodes, in increasing node
// index, each once. `sample_ratio` is the paper's res in (0, 1]. Samples that
// fall outside the grid are ignored (a grid from GridFor contains them all).
std::vector<InitialNode> InitializeNearBoundary(const Boundary& boundary, const Grid& grid,
                                                double sample_ratio);

// ExactBand is what SeedExactBand seeded.
struct ExactBand {
  // seeded is false when the band was not used (nothing was written; seed
  // the march with InitializeNearBoundary instead).
  bool seeded = false;
  uint64_t nodes = 0;    // nodes seeded, both signs
  double largest = 0.0;  // the largest value seeded
  // near lists the positive seeds with phi >= `keep_from`, in increasing
  // node index.
  std::vector<uint32_t> near;
};

// SeedExactBand seeds a kExact march with the exact signed distance of every
// region node within `width` of the boundary, and of every outside node
// within 1.5h (the wall that keeps the march in the region and that
// MarkOutside floods from), in place of InitializeNearBoundary, on a marcher
// nothing has been seeded into. Each value is
// the global minimum over every feature of the closest-point distance
// (closed form for lines and arcs), measured only at the nodes a feature can
// be within `width` of: each feature is cut into pieces (a line whole, an
// arc into sweeps of at most pi/4), and on grid row y a piece with box B can
// only be within `width` of the nodes with |x - B.x| <= sqrt(width^2 -
// dist(y, B.y)^2), lines clipped to the rows within `width` first. Signs are
// those of Boundary::Side. Row ranges of about equal work are split between
// threads; the result does not depend on how.
//
// Why: the march's cost is its queue and its scattered memory traffic (about
// 50 ns per node); a node of the band costs a few closed-form distances on
// one thread of several. With `width` = the first level's offset plus the
// release margin, the first level is final before the march starts.
//
// Not used (seeded = false, nothing written) when a feature is a Bézier span
// (its closest point is iterative and seed-dependent), when `width` is below
// 2h, or when it would measure more than about four distances per band node
// (features much shorter than `width`, whose reaches overlap heavily: there
// the march is cheaper).
ExactBand SeedExactBand(const Boundary& boundary, double width, double keep_from,
                        FastMarcher& marcher);

}  // namespace pocketing

#endif  // POCKETING_CORE_INITIALIZATION_H_
