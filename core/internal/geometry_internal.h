// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/geometry_internal.h: the parts of geometry.cc that pocket.cc needs
// and callers outside core/ must not use: bounded global closest points,
// flattening, covering boxes for spatial indexes and area integrals.

#ifndef POCKETING_CORE_INTERNAL_GEOMETRY_INTERNAL_H_
#define POCKETING_CORE_INTERNAL_GEOMETRY_INTERNAL_H_

#include <vector>

#include "core/geometry.h"
#include "core/vec2.h"

namespace pocketing {
namespace geometry_internal {

// ClosestPointBelow returns ClosestPoint(feature, q) when that point is closer
// than `upper`, and otherwise a CurvePoint with distance +infinity. Cheaper
// than ClosestPoint when `upper` prunes the search (Bézier spans).
CurvePoint ClosestPointBelow(const Feature& feature, Vec2 q, double upper);

// FlattenFeature appends to `out` the vertices of a polyline that stays
// within `max_deviation` of the feature (and the feature within it of the
// polyline): first the feature's start point, last its end point, at least
// one chord, at most `max_chords` (when the cap binds, the deviation may be
// larger). Arcs get at least one chord per pi/8 of sweep.
void FlattenFeature(const Feature& feature, double max_deviation, int max_chords,
                    std::vector<Vec2>* out);

// EstimateChords returns about how many chords FlattenFeature would make
// (exact for lines and arcs; from the control polygon's second differences
// for Bézier spans), at most max_chords.
int EstimateChords(const Feature& feature, double max_deviation, int max_chords);

// CoverBoxes appends to `out` boxes whose union contains the feature, each no
// larger than about `cell` on a side (a line or an arc is cut into pieces of
// length <= cell, a Bézier span subdivided until its control box fits),
// for registering the feature in the buckets of a uniform grid of that cell
// size. At most 65536 boxes per feature.
void CoverBoxes(const Feature& feature, double cell, std::vector<Box>* out);

// AreaIntegral returns (1/2)·∮ cross(p - origin, dp) along the feature: the
// feature's contribution to the signed area of a closed loop (positive for a
// counter-clockwise loop). Closed form for lines and arcs, adaptive
// Gauss-Legendre quadrature for Bézier spans (relative error <= 1e-12).
double AreaIntegral(const Feature& feature, Vec2 origin);

}  // namespace geometry_internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_GEOMETRY_INTERNAL_H_
