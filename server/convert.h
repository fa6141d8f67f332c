// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// convert.h: conversions between the pocketing.v1 messages and core's types.
//
// Conversions are exact: coordinates and parameters are copied as doubles, in
// the request's unit (nothing is scaled). Proto -> core conversions are total
// (any message converts); whether the result is usable is decided by
// validation.h, which callers run first.

#ifndef POCKETING_SERVER_CONVERT_H_
#define POCKETING_SERVER_CONVERT_H_

#include <optional>

#include "core/coverage.h"
#include "core/geometry.h"
#include "core/machining.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::server {

// ToCorePoint returns the point (x, y).
Vec2 ToCorePoint(const v1::Point& point);

// ToCoreSegment returns the curve of a segment, or nullopt when the segment
// has no curve set. A NURBS degree beyond INT_MAX saturates (FindDefect then
// reports it out of range).
std::optional<Segment> ToCoreSegment(const v1::Segment& segment);

// ToCoreLoop returns the loop's curves; segments with no curve set are
// skipped (validation reports them first).
Loop ToCoreLoop(const v1::Loop& loop);

// ToCorePocket returns the pocket's boundary and islands, in order.
Pocket ToCorePocket(const v1::Pocket& pocket);

// ToCoreScheme returns the core scheme for a known, specified scheme, or
// nullopt (SCHEME_UNSPECIFIED or a number this build does not know).
std::optional<Scheme> ToCoreScheme(v1::Scheme scheme);

// ToProtoScheme returns the API value of a core scheme.
v1::Scheme ToProtoScheme(Scheme scheme);

// ToCoreOptions returns the job parameters of a request with the API's
// defaults applied: SCHEME_UNSPECIFIED -> kDefaultScheme, tolerance 0 ->
// kDefaultTolerance, boundary_sample_ratio 0 -> 1. Unknown schemes map to
// kDefaultScheme (validation refuses them first).
ToolpathOptions ToCoreOptions(const v1::GenerateToolpathRequest& request);

// ToProtoPoint writes p into `out`.
void ToProtoPoint(Vec2 p, v1::Point* out);

// ToProtoSegment writes a core segment into `out` (replacing its curve).
void ToProtoSegment(const Segment& segment, v1::Segment* out);

// ToProtoContour writes a core contour into `out`.
void ToProtoContour(const Contour& contour, v1::Contour* out);

// ToProtoLevel writes a core level into `out`. Consumes `level` (its point
// vectors are released as they are copied).
void ToProtoLevel(OffsetLevel&& level, v1::OffsetLevel* out);

// kDefaultEntryAngle is the entry slope used when MachiningOptions.entry_angle
// is 0, in radians (about 2.9 degrees).
inline constexpr double kDefaultEntryAngle = 0.05;

// ToCoreMachiningOptions returns the plan parameters of `options` with the
// API's defaults applied (unspecified enums -> inside-out, climb, helix;
// entry_angle 0 -> kDefaultEntryAngle; lead_in absent -> core's default R)
// and the coverage grid capped at `max_coverage_nodes`. Values out of range
// are copied as they are (validation refuses them first); unknown enum
// numbers map to the defaults.
MachiningOptions ToCoreMachiningOptions(const v1::MachiningOptions& options,
                                        uint64_t max_coverage_nodes);

// ToProtoEntryKind, ToProtoLinkKind and ToProtoPassKind return the API
// values of core's kinds.
v1::EntryKind ToProtoEntryKind(EntryKind kind);
v1::LinkKind ToProtoLinkKind(LinkKind kind);
v1::PassKind ToProtoPassKind(PassKind kind);

// ToProtoPass writes a core pass, at position `index` of the cut order, into
// `out`. Consumes `pass` (its vectors are released as they are copied).
void ToProtoPass(MachiningPass&& pass, uint32_t index, v1::MachiningPass* out);

// ToProtoCoverage writes a coverage report into `out` (regions without their
// samples: sample_count says how many there were).
void ToProtoCoverage(const CoverageReport& coverage, v1::Coverage* out);

// ToProtoMachiningSummary writes the plan's counts, offsets, stepovers,
// coverage and timings into `out` (the warnings and the solver's summary
// go into JobSummary's own fields, see job_runner.cc).
void ToProtoMachiningSummary(const MachiningSummary& summary, v1::MachiningSummary* out);

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_CONVERT_H_
