// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// validation.h: the rules a GenerateToolpathRequest must satisfy before a job
// is queued. Each broken rule is a FieldViolation naming the request field by
// its full path in the message ("pocket.islands[2].segments[0].arc.radius").
//
// Rules (lengths in the request's unit):
//  - tool_radius: finite, > 0.
//  - stepover: finite, 0 < stepover <= 2 * tool_radius (the tool diameter),
//    and not below the tolerance (levels closer than it cannot be told
//    apart, and a grid fine enough for them cannot be planned).
//  - grid_resolution: finite, >= 0 (0: the server chooses).
//  - scheme: a value of pocketing.v1.Scheme.
//  - boundary_sample_ratio: finite, 0 (meaning 1) or in
//    [kMinBoundarySampleRatio, 1]: initialization samples the boundary every
//    ratio * h, so its time and memory grow as 1 / ratio, and a finer sampling
//    marks no more nodes (each sample marks the 3 x 3 nodes around it).
//  - tolerance: finite, >= 0 (0: kDefaultTolerance), and smaller than
//    tool_radius (a closure gap as wide as the tool is not a closed loop).
//  - label: at most RequestLimits::max_label_bytes bytes.
//  - machining (when set; see CheckMachining): enums known, entry one of
//    helix, ramp, plunge (or unspecified), stock_to_leave, entry_depth and
//    coverage_resolution finite and >= 0, entry_angle 0 or in (0, pi/2),
//    helix_radius in [0, tool_radius], lead_in (when set) in
//    [0, 2 * tool_radius]. Each violation is "machining.<field>".
//  - pocket: set; at most RequestLimits::max_segments segment pieces (see
//    CountSegmentPieces); every segment has a curve; every number in it is
//    finite; a polyline has at most one bulge per piece.
//  - then the geometry rules of core's CheckPocket (degenerate segments, bad
//    NURBS knots or weights, loops that do not close within the tolerance or
//    intersect themselves, islands outside the boundary, crossing it or
//    another island), run only when every rule above about the pocket and the
//    tolerance holds.
//  - then the level count: a pocket whose outer loop's box has smaller side
//    d has at most LevelCountBound(d / 2, tool_radius, stepover, h) levels;
//    unless max_levels caps it, that bound may not exceed
//    RequestLimits::max_levels (reported on "stepover"); with
//    machining.adapt_stepover the bound is taken for stepover / 8, the
//    smallest step it may use.
//
// Cost: linear in the request's size, plus CheckPocket's near-linear cost.

#ifndef POCKETING_SERVER_VALIDATION_H_
#define POCKETING_SERVER_VALIDATION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/pocket.h"
#include "pocketing/v1/pocketing.pb.h"
#include "server/rpc_status.h"

namespace pocketing::server {

// kDefaultMaxSegments is the default limit on a pocket's segment pieces; core
// checks 10^5 features in well under a second.
inline constexpr uint32_t kDefaultMaxSegments = 100000;

// kDefaultMaxLabelBytes is the default limit on a request's label.
inline constexpr uint32_t kDefaultMaxLabelBytes = 256;

// kDefaultMaxLevels is the default limit on a job's level count (see
// LevelCountBound); a 10 m pocket at a 0.05 mm stepover has 10^5 levels.
inline constexpr uint32_t kDefaultMaxLevels = 100000;

// kMinBoundarySampleRatio is the smallest boundary_sample_ratio accepted
// (besides 0, which means 1).
inline constexpr double kMinBoundarySampleRatio = 0.01;

// RequestLimits are the request-size limits a server states in GetServerInfo
// (max_levels is not stated there yet).
struct RequestLimits {
  uint32_t max_segments = kDefaultMaxSegments;
  uint32_t max_label_bytes = kDefaultMaxLabelBytes;
  uint32_t max_levels = kDefaultMaxLevels;
};

// LevelCountBound returns an upper bound on the number of levels of a pocket
// whose largest distance from the boundary is at most `max_distance` (half
// the smaller side of the outer loop's box bounds it), solved on a grid of
// spacing `h` (0 when not known yet): the levels are at R + k * S while the
// field exceeds them, and a first-order march overestimates distances by
// less than a factor 1.5 plus 2h. The result is a double (it may be huge)
// and at least 1.
double LevelCountBound(double max_distance, double tool_radius, double stepover, double h);

// RequestLevelBound is LevelCountBound for `request` on a pocket whose outer
// loop's box is `outer`, on a grid of spacing `h`: the distance is bounded by
// half the box's smaller side, and the step is the stepover, or stepover / 8
// (its smallest step) with machining.adapt_stepover.
double RequestLevelBound(const v1::GenerateToolpathRequest& request, const Box& outer, double h);

// OuterBox returns the bounding box of a pocket's outer loop.
Box OuterBox(const Pocket& pocket);

// CountSegmentPieces returns the size of a pocket as the segment limit counts
// it: a line, an arc or a cubic is one piece, a polyline one per piece
// (points - 1), a NURBS curve one per possible knot span (control points -
// degree, at least 1).
uint64_t CountSegmentPieces(const v1::Pocket& pocket);

// PocketDefectPath returns the request path of a core defect: "pocket" (loop
// -1), "pocket.boundary" (loop 0) or "pocket.islands[i]" (loop i + 1), then
// ".segments[s]" when segment >= 0, then "." + field when field is not empty;
// except that a defect of the pocket as a whole (loop -1) with a field names
// that request field alone ("tolerance").
std::string PocketDefectPath(const PocketDefect& defect);

// CheckMachining appends to *violations one FieldViolation per machining
// option out of range ("machining.entry_angle"), each message naming the
// allowed range. `tool_radius` <= 0 means not known (itself invalid): the
// checks bounded by it are skipped.
void CheckMachining(const v1::MachiningOptions& machining, double tool_radius,
                    std::vector<FieldViolation>* violations);

// ValidateRequest returns every violation of the rules above, in field order
// (the pocket first, then the scalars); empty when the request is valid. When
// the request is valid and `pocket` is not null, *pocket receives the
// converted pocket (the one CheckPocket accepted).
std::vector<FieldViolation> ValidateRequest(const v1::GenerateToolpathRequest& request,
                                            const RequestLimits& limits, Pocket* pocket = nullptr);

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_VALIDATION_H_
