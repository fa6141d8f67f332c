// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// gcode_output.h: a milling program from a job's levels.
//
// Program shape:
//   header   units (G21 mm / G20 in), G90 absolute, G17 XY plane, G94 feed per
//            minute; LinuxCNC also gets G40 G49 (no compensation), G64 P<arc
//            tolerance> (path blending) and the % wrappers; then a rapid to
//            safe Z and the spindle (M3 S<rpm>) when a speed is given.
//   per pass (one per step-down, to the full depth), per level in stream
//   order, per contour in the server's order:
//            G0 Z<safe>, G0 X Y (the contour's start), G1 Z<pass depth>
//            F<plunge>, the contour at F<feed> back to its start, G0 Z<safe>.
//   footer   M5 when the spindle was started, M2.
// A job with nothing to cut (NothingToCutReason) gets, where its moves would
// be, the comment "(nothing to cut: <reason>)" (wrapped over several comment
// lines when long) and no moves; when no job has anything to cut the spindle
// is not started, and the program (header, comments, M2) is still valid.
// A job whose stream has passes (a machining plan, GenerateToolpathRequest.
// machining) is written from its passes instead of its levels, per step-down
// layer the whole plan in cut order:
//            first pass and every pass after a retract link: G0 Z<safe>,
//            G0 X Y (the start), G1 Z<layer top> F<plunge>, then the entry
//            down to the layer's depth: helix as G2/G3 with Z (whole turns at
//            no more than the entry's angle, then one flat turn at depth),
//            ramp as G1 with Z out along the pass and back (legs at no more
//            than the angle), plunge (and ENTRY_KIND_NONE) as G1 Z;
//            a stay-down link: G1 X Y at depth to the pass's start;
//            the pass along its segments (G1/G2/G3), closed passes back to
//            their start; after the layer's last pass G0 Z<safe>.
// A contour is cut along its segments when it has them (SCHEME_EXACT): lines
// as G1, arcs and bulge pieces as G2 (clockwise) / G3 (counter-clockwise)
// with I J relative to the arc's start (the default in both grbl and
// LinuxCNC, written explicitly as G91.1 for LinuxCNC), split into pieces of
// at most a half turn; otherwise along its points as G1.
// Coordinates are written in the request's unit, never converted.

#ifndef POCKETING_CLIENT_GCODE_OUTPUT_H_
#define POCKETING_CLIENT_GCODE_OUTPUT_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/drawing.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// GcodeDialect is the controller the program is written for.
enum class GcodeDialect { kGrbl, kLinuxCnc };

// ParseGcodeDialect returns the dialect named "grbl" or "linuxcnc"; false
// for any other name.
bool ParseGcodeDialect(absl::string_view name, GcodeDialect* dialect);

// GcodeOptions are the machining parameters. Lengths are in `unit`, feeds in
// `unit` per minute.
struct GcodeOptions {
  GcodeDialect dialect = GcodeDialect::kGrbl;
  // unit is the unit of the request's coordinates: selects G21 or G20.
  LengthUnit unit = LengthUnit::kMillimetre;
  // feed_rate is the cutting feed (> 0).
  double feed_rate = 600.0;
  // plunge_rate is the feed of the downward move into the material (> 0).
  double plunge_rate = 150.0;
  // depth is how deep below Z = 0 (the stock top) the pocket is cut (> 0).
  double depth = 1.0;
  // step_down is the most a pass cuts deeper than the previous; 0 or >=
  // depth: one pass at the full depth.
  double step_down = 0.0;
  // safe_z is the height of rapid moves (> 0).
  double safe_z = 5.0;
  // spindle_rpm: > 0 writes M3 S<rpm> after the header and M5 at the end.
  double spindle_rpm = 0.0;
  // decimals is the number of decimals of coordinates (1..8).
  int decimals = 4;
  // use_arcs: write G2/G3 for arc segments; false: flatten them to G1.
  bool use_arcs = true;
  // arc_tolerance is the chord error of flattened arcs and curves, and
  // LinuxCNC's G64 P value; > 0.
  double arc_tolerance = 0.01;
  // feed_by_engagement: a pass that carries its engagement (the request
  // asked for report_engagement) is written as one G1 per move, each at
  // feed_rate scaled by 1/sin(engagement) below 90 degrees (chip thinning:
  // the same largest chip as a full-width cut), at most max_feed_scale, in 5%
  // steps; its stay-down link likewise. Arcs of such passes are their points.
  bool feed_by_engagement = false;
  // max_feed_scale in [1, 10]: the largest feed scale by engagement.
  double max_feed_scale = 2.0;
  // notes are written as comments after the header, one or more comment
  // lines each (the CLI names the pockets whose job failed, so that a
  // program missing a pocket says so).
  std::vector<std::string> notes;
};

// NothingToCutReason returns why a job's stream (its responses in order)
// gives nothing to cut: no level has a contour with a point or segment and
// no machining pass has a point. The reason is taken from the JobSummary's
// warnings (the one saying the tool does not fit, else all of them joined
// by "; "), else "no level" or "no contour" from the stream itself.
// nullopt when there is something to cut.
std::optional<std::string> NothingToCutReason(
    const std::vector<v1::GenerateToolpathResponse>& responses);

// WriteGcode returns the program for the levels in `responses` (a job's
// stream; responses other than levels are ignored). `request` supplies the
// header comment (label, tool radius, stepover). INVALID_ARGUMENT when an
// option is out of range.
absl::StatusOr<std::string> WriteGcode(const v1::GenerateToolpathRequest& request,
                                       const std::vector<v1::GenerateToolpathResponse>& responses,
                                       const GcodeOptions& options);

// WriteGcodeJobs returns one program for several jobs (the pockets of one
// drawing): the header once, then each job in order (a comment naming its
// label), all of its passes before the next job's, then the footer. With one
// job it is WriteGcode's program. INVALID_ARGUMENT when `jobs` is empty or
// an option is out of range.
absl::StatusOr<std::string> WriteGcodeJobs(const std::vector<ToolpathJobView>& jobs,
                                           const GcodeOptions& options);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_GCODE_OUTPUT_H_
