// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// curves.h: what the client's readers and writers need to know about the
// API's curves (pocketing::v1::Segment): end points, reversal, affine maps,
// exact conversions (bulges to arcs, elliptical arcs to rational quadratic
// NURBS) and flattening to points for pictures and containment tests.
//
// Internal to the client: callers outside client/ must not use it. Lengths in
// the drawing's unit, angles in radians.

#ifndef POCKETING_CLIENT_INTERNAL_CURVES_H_
#define POCKETING_CLIENT_INTERNAL_CURVES_H_

#include <vector>

#include "core/vec2.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client::internal {

// ToVec2 returns the proto point as a Vec2.
inline Vec2 ToVec2(const v1::Point& p) { return {p.x(), p.y()}; }

// SetPoint stores v into the proto point.
inline void SetPoint(Vec2 v, v1::Point* p) {
  p->set_x(v.x);
  p->set_y(v.y);
}

// MakeLine returns the Segment holding the line from a to b.
v1::Segment MakeLine(Vec2 a, Vec2 b);

// MakeArc returns the Segment holding the circular arc (see v1::Arc).
v1::Segment MakeArc(Vec2 center, double radius, double start_angle, double sweep_angle);

// MakeCubic returns the Segment holding the cubic Bézier p0..p3.
v1::Segment MakeCubic(Vec2 p0, Vec2 p1, Vec2 p2, Vec2 p3);

// StartPoint and EndPoint return where a segment begins and ends (for NURBS:
// the curve's points at knots[degree] and knots[n]; for an empty polyline or
// NURBS: the origin).
Vec2 StartPoint(const v1::Segment& segment);
Vec2 EndPoint(const v1::Segment& segment);

// Reversed returns the same curve traversed the other way (exact: no
// re-approximation).
v1::Segment Reversed(const v1::Segment& segment);

// BulgeArc is the circular arc a polyline piece with a nonzero bulge makes.
struct BulgeArc {
  Vec2 center;
  double radius = 0.0;
  double start_angle = 0.0;
  double sweep_angle = 0.0;
};

// ArcFromBulge returns the arc from a to b with DXF bulge b = tan(sweep / 4)
// (b != 0, > 0 counter-clockwise; |b| = 1 a half circle).
BulgeArc ArcFromBulge(Vec2 a, Vec2 b, double bulge);

// EllipticalArc is the curve center + u·cos(t) + v·sin(t) for t from start to
// start + sweep. u and v are conjugate semi-diameters (for an ellipse with
// axes: the semi-axes as vectors); any affine map carries it to another
// EllipticalArc by mapping center, u and v.
struct EllipticalArc {
  Vec2 center;
  Vec2 u;
  Vec2 v;
  double start = 0.0;
  double sweep = 0.0;
};

// PointAt returns the elliptical arc's point at parameter t.
Vec2 PointAt(const EllipticalArc& arc, double t);

// ToSegment returns the elliptical arc exactly: an Arc when it is circular
// (|u| = |v| and u ⊥ v within a relative 1e-9), otherwise a degree-2 rational
// NURBS made of one rational quadratic Bézier span per at most pi/2 of
// parameter (the affine image of the circle's exact rational form: middle
// weights cos(span / 2)).
v1::Segment ToSegment(const EllipticalArc& arc);

// Affine is the map (x, y) -> (a·x + c·y + e, b·x + d·y + f) (SVG's matrix
// order).
struct Affine {
  double a = 1.0, b = 0.0, c = 0.0, d = 1.0, e = 0.0, f = 0.0;

  // Apply maps a point.
  Vec2 Apply(Vec2 p) const { return {a * p.x + c * p.y + e, b * p.x + d * p.y + f}; }
  // ApplyLinear maps a vector (no translation).
  Vec2 ApplyLinear(Vec2 p) const { return {a * p.x + c * p.y, b * p.x + d * p.y}; }
  // Determinant returns a·d - b·c (< 0: the map mirrors).
  double Determinant() const { return a * d - b * c; }
  // IsSimilarity reports whether the map keeps circles circles (orthogonal
  // columns of equal length, within a relative 1e-12).
  bool IsSimilarity() const;
};

// Compose returns the map "first `inner`, then `outer`".
Affine Compose(const Affine& outer, const Affine& inner);

// Scaling returns the map p -> s·p.
inline Affine Scaling(double s) { return Affine{s, 0.0, 0.0, s, 0.0, 0.0}; }

// Transformed returns the segment mapped by `map`, exactly: lines, cubics and
// NURBS through their control points (affine invariance); arcs and bulge
// pieces stay arcs under a similarity (a mirror flips their sweep) and become
// rational quadratic NURBS otherwise, which is why the result can hold more
// than one segment (a polyline with bulges under a non-similarity becomes one
// segment per piece).
std::vector<v1::Segment> Transformed(const v1::Segment& segment, const Affine& map);

// NurbsPointAt returns the NURBS curve's point at parameter s (clamped to the
// domain), by de Boor's algorithm in homogeneous coordinates. The NURBS must
// be well formed (knots.size() == n + degree + 1, weights empty or n).
Vec2 NurbsPointAt(const v1::Nurbs& nurbs, double s);

// IsWellFormed reports whether a NURBS can be evaluated: 1 <= degree, at
// least degree + 1 control points, n + degree + 1 non-decreasing finite
// knots, a non-empty domain, weights empty or one per control point, all > 0.
bool IsWellFormed(const v1::Nurbs& nurbs);

// AppendFlattened appends points of the segment, excluding its start point,
// such that the polygon through the segment's start and them deviates from
// the curve by at most `chord_tolerance` (> 0) for lines, arcs and bulges
// (exact bound) and for NURBS and cubics up to the 2^12-fold bisection limit
// of each span. At most about 10^5 points per segment: coarser when the
// tolerance would ask for more.
void AppendFlattened(const v1::Segment& segment, double chord_tolerance, std::vector<Vec2>* points);

// FlattenLoop returns the closed polygon of a loop (first point once, not
// repeated at the end) within `chord_tolerance`.
std::vector<Vec2> FlattenLoop(const v1::Loop& loop, double chord_tolerance);

// PolygonBox returns the box of a polygon.
Box PolygonBox(const std::vector<Vec2>& polygon);

// SignedArea returns the polygon's area (> 0 counter-clockwise).
double SignedArea(const std::vector<Vec2>& polygon);

// PointInPolygon reports whether p lies inside the closed polygon (even-odd
// crossing rule; points on an edge may go either way).
bool PointInPolygon(const std::vector<Vec2>& polygon, Vec2 p);

}  // namespace pocketing::client::internal

#endif  // POCKETING_CLIENT_INTERNAL_CURVES_H_
