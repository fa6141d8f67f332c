// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// loop_assembly.h: turns the curves a drawing holds (DXF entities, SVG
// subpaths) into pockets, the same way for every format:
//
//  1. Chaining: open pieces are joined end to end where their end points lie
//     within the tolerance of each other (a piece is reversed when needed);
//     every end must meet exactly one other end. A piece whose own ends meet
//     is a loop by itself.
//  2. Nesting: a loop inside no other loop (depth 0) is a pocket's boundary;
//     loops directly inside it (depth 1) are its islands; a loop inside an
//     island (depth 2) is the boundary of another pocket, and so on (the
//     even-odd rule). Orientation does not matter.
//
// Internal to the client.

#ifndef POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_
#define POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client::internal {

// Piece is a chain of segments read from one place of a drawing, each segment
// starting where the previous one ends. `source` names that place for error
// messages ("LINE at line 40", "<path id=\"a\"> at line 7, subpath 2").
struct Piece {
  std::vector<v1::Segment> segments;
  std::string source;
};

// AssembledLoop is a closed loop and the places it was made from ("LINE at
// line 40 and 3 more").
struct AssembledLoop {
  v1::Loop loop;
  std::string source;
};

// ChainPieces joins the pieces into closed loops, in the order of each loop's
// first piece. `tolerance` (> 0, in the drawing's unit) is how far apart two
// ends may be and still meet; segment coordinates are kept as read (joints are
// not snapped), so each joint of a result is within `tolerance`.
// Errors (INVALID_ARGUMENT): an end that meets no other end ("open chain",
// naming the piece, the point and the nearest other end and its distance), or
// three or more ends meeting at one point (a branch).
absl::StatusOr<std::vector<AssembledLoop>> ChainPieces(const std::vector<Piece>& pieces,
                                                       double tolerance);

// NestLoops sorts closed loops into pockets by the even-odd rule above, in
// the order of each pocket's boundary in `loops`; each pocket's islands in
// the order of `loops`. Containment is decided on polygons within a quarter
// of `tolerance` of the curves, at three points of each loop (majority), so
// loops that cross are not detected here (the server's checks report them).
std::vector<v1::Pocket> NestLoops(const std::vector<AssembledLoop>& loops, double tolerance);

}  // namespace pocketing::client::internal

#endif  // POCKETING_CLIENT_INTERNAL_LOOP_ASSEMBLY_H_
