// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// validation.h: the rules a GenerateToolpathRequest must satisfy before a job
// is queued. Each broken rule is a FieldViolation naming the request field by
// its full path in the message ("pocket.islands[2].segments[0].arc.radius").
//
// Rules (lengths in the request's unit):
//  - tool_radius: finite, > 0.
//  - stepover: finite, 0 < stepover <= 2 * tool_radius (the tool diameter).
//  - grid_resolution: finite, >= 0 (0: the server chooses).
//  - scheme: a value of pocketing.v1.Scheme.
//  - boundary_sample_ratio: finite, in [0, 1] (0: 1).
//  - tolerance: finite, >= 0 (0: kDefaultTolerance), and smaller than
//    tool_radius (a closure gap as wide as the tool is not a closed loop).
//  - label: at most RequestLimits::max_label_bytes bytes.
//  - pocket: set; at most RequestLimits::max_segments segment pieces (see
//    CountSegmentPieces); every segment has a curve; every number in it is
//    finite; a polyline has at most one bulge per piece.
//  - then the geometry rules of core's CheckPocket (degenerate segments, bad
//    NURBS knots or weights, loops that do not close within the tolerance or
//    intersect themselves, islands outside the boundary, crossing it or
//    another island), run only when every rule above about the pocket and the
//    tolerance holds.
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

// RequestLimits are the request-size limits a server states in GetServerInfo.
struct RequestLimits {
  uint32_t max_segments = kDefaultMaxSegments;
  uint32_t max_label_bytes = kDefaultMaxLabelBytes;
};

// CountSegmentPieces returns the size of a pocket as the segment limit counts
// it: a line, an arc or a cubic is one piece, a polyline one per piece
// (points - 1), a NURBS curve one per possible knot span (control points -
// degree, at least 1).
uint64_t CountSegmentPieces(const v1::Pocket& pocket);

// PocketDefectPath returns the request path of a core defect: "pocket" (loop
// -1), "pocket.boundary" (loop 0) or "pocket.islands[i]" (loop i + 1), then
// ".segments[s]" when segment >= 0, then "." + field when field is not empty.
std::string PocketDefectPath(const PocketDefect& defect);

// ValidateRequest returns every violation of the rules above, in field order
// (the pocket first, then the scalars); empty when the request is valid. When
// the request is valid and `pocket` is not null, *pocket receives the
// converted pocket (the one CheckPocket accepted).
std::vector<FieldViolation> ValidateRequest(const v1::GenerateToolpathRequest& request,
                                            const RequestLimits& limits, Pocket* pocket = nullptr);

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_VALIDATION_H_
