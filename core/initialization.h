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

#ifndef POCKETING_CORE_INITIALIZATION_H_
#define POCKETING_CORE_INITIALIZATION_H_

#include <cstdint>
#include <vector>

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

}  // namespace pocketing

#endif  // POCKETING_CORE_INITIALIZATION_H_
