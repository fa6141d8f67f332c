// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// loop_assembly.h: turns the curves a drawing holds (DXF entities, SVG
// subpaths) into pockets, the same way for every format.
//
//  1. Joining. Two piece ends meet when they lie within the tolerance of each
//     other (transitively: the ends that meet form a cluster). Segment
//     coordinates are kept as read (joints are not snapped); a piece is
//     reversed when needed. A piece whose own ends meet is a loop by itself.
//  2. Duplicates. The same piece drawn twice (the same curve within the
//     tolerance, in either direction, for a closed piece from any start) is
//     used once, with a warning naming both.
//  3. Strays. A piece with a free end (its cluster holds no other end) is a
//     stray; removing it can free another end, so this repeats (leaf
//     pruning): open strokes, centre lines, leaders and the tails of
//     T-junctions go, the loops they touch stay. Where 4, 6, ... ends meet
//     (two loops touching at a point, a figure 8, squares sharing a corner),
//     the ends are paired so that chains do not cross: in the angle order of
//     the directions leaving the point, preferring pairs whose chains come
//     back to each other (separate loops rather than one pinched loop). Where
//     an odd number (3, 5, ...) of ends is left after pruning, which two
//     belong together is ambiguous: every piece ending there is a stray.
//     Strays are skipped with a warning naming each piece, where its ends
//     are and, for a gap wider than the tolerance but within 10x of it, the
//     `--tolerance` that would close it; AssemblyOptions::strict refuses the
//     drawing instead. A drawing in which every piece is a stray is refused.
//  4. Region. The loops go to core's ResolveRegion (core/region.h), one
//     LoopGroup per Piece::group with the group's fill rule (DXF: everything
//     even-odd in group 0; SVG: each element by its fill-rule), the groups
//     combined by AssemblyOptions::across_groups (even-odd). It resolves
//     crossings, overlaps and loops drawn twice by an exact boolean, so the
//     pockets never overlap; its notes become warnings naming the pieces and
//     the point. A loop with an unusable segment (core's FindDefect with
//     min_length = tolerance) is skipped like a stray.
//
// Internal to the client.

#ifndef POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_
#define POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/region.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client::internal {

// Piece is a chain of segments read from one place of a drawing, each segment
// starting where the previous one ends. `source` names that place for error
// messages ("LINE at line 40", "<path id=\"a\"> at line 7, subpath 2").
// `group` is the fill group the piece belongs to (AssemblyOptions::group_rules;
// DXF: 0 for every piece; SVG: one group per element).
struct Piece {
  std::vector<v1::Segment> segments;
  std::string source;
  uint32_t group = 0;
};

// AssemblyOptions controls AssemblePockets.
struct AssemblyOptions {
  // tolerance (> 0, in the drawing's unit) is how far apart two ends may be
  // and still meet, and how close two curves must come to meet.
  double tolerance = 0.001;
  // strict refuses the drawing on any stray piece instead of skipping it.
  bool strict = false;
  // group_rules[g] is the fill rule of the pieces with Piece::group g; a
  // group beyond the list is even-odd. A loop chained from pieces of several
  // groups belongs to the group of its first piece.
  std::vector<FillRule> group_rules;
  // across_groups combines the groups' regions (core/region.h). Even-odd by
  // default: a loop drawn inside another group's region is a hole, as in an
  // outline drawing for a CAM program (an SVG hole drawn as a <circle> of its
  // own); a union (kNonZero) would fill it and cut straight through it.
  FillRule across_groups = FillRule::kEvenOdd;
};

// AssembledDrawing is a drawing's pieces as pockets.
struct AssembledDrawing {
  // pockets never overlap (see core/region.h), in the order of the first
  // piece of each pocket's boundary.
  std::vector<v1::Pocket> pockets;
  // segment_sources[k][j][s] is the Piece::source of segment s of loop j of
  // pockets[k] (j = 0 the boundary, 1 + i island i).
  std::vector<std::vector<std::vector<std::string>>> segment_sources;
  // warnings: what was skipped, merged or joined, each naming its place.
  std::vector<std::string> warnings;
};

// AssemblePockets joins `pieces` into loops and resolves the region they
// enclose into pockets (see the file comment).
// Errors, naming the place in the drawing: NOT_FOUND when no loop closes at
// all (every piece a stray, listing them); INVALID_ARGUMENT for a tolerance
// that is not positive and finite, with `strict` the first stray piece (and
// how many more there are), and loops that enclose nothing (every one
// cancelled by even-odd).
absl::StatusOr<AssembledDrawing> AssemblePockets(const std::vector<Piece>& pieces,
                                                 const AssemblyOptions& options);

}  // namespace pocketing::client::internal

#endif  // POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_
