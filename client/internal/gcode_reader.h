// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// gcode_reader.h: reads back the G-code subset gcode_output.h writes (and
// what hand-written programs of that shape use), for tests: G0 G1 G2 G3 with
// X Y Z I J F, G17 G20 G21 G90 G91 G90.1 G91.1 G94 G40 G49 G64, M2 M3 M5
// M30, N line numbers, (comments), ; comments and % lines. Anything else is
// an error naming the line, so a writer bug cannot slip through.
//
// Internal to the client; used by the client and integration tests.

#ifndef POCKETING_CLIENT_INTERNAL_GCODE_READER_H_
#define POCKETING_CLIENT_INTERNAL_GCODE_READER_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/vec2.h"

namespace pocketing::client::internal {

// GcodeMove is one motion: from the position before it to `to` (absolute
// coordinates in the program's unit). Arcs carry their absolute center.
struct GcodeMove {
  enum Kind { kRapid, kLinear, kArcClockwise, kArcCounterClockwise } kind = kRapid;
  double from_x = 0, from_y = 0, from_z = 0;
  double to_x = 0, to_y = 0, to_z = 0;
  Vec2 center;        // arcs only
  double feed = 0.0;  // the modal feed rate in force (0: none yet)
  int line = 0;       // 1-based source line
};

// GcodeProgram is a parsed program.
struct GcodeProgram {
  std::vector<GcodeMove> moves;
  // metric: G21 seen last (true) or G20 (false); true when neither.
  bool metric = true;
  bool saw_units = false;
  bool saw_end = false;  // M2 or M30
  int spindle_starts = 0;
};

// ParseGcode parses a program; INVALID_ARGUMENT with the line number for a
// word it does not know, a malformed number, an arc without I/J, or a motion
// before any position is known on an axis it needs.
absl::StatusOr<GcodeProgram> ParseGcode(absl::string_view text);

// CuttingPath is one run of feed moves below Z = 0 between a plunge and the
// next retract: `points` are the XY positions (the start, then every move's
// end; arcs flattened within the given chord tolerance), `moves` the moves.
struct CuttingPath {
  double z = 0.0;
  std::vector<Vec2> points;
  std::vector<GcodeMove> moves;
};

// CuttingPaths splits a program into its cutting paths, in order.
std::vector<CuttingPath> CuttingPaths(const GcodeProgram& program, double chord_tolerance);

}  // namespace pocketing::client::internal

#endif  // POCKETING_CLIENT_INTERNAL_GCODE_READER_H_
