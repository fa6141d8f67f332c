// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// geometry.h: the curves a pocket is made of, and what the solver asks of
// them: a point and a derivative at a parameter, a length, a bounding box and
// the closest point to a query point.
//
// Two levels:
//  - Segment: what a caller writes (a line, an arc, a cubic Bézier, a NURBS
//    curve, a polyline with DXF bulges). Its parameter domain is
//    ParameterDomain(segment).
//  - Feature: one smooth piece of a segment (a line, an arc, or one rational
//    Bézier span of a spline), parameter t in [0, 1]. The solver measures
//    distances to features; every segment decomposes into features with
//    Decompose(), in order, so that the features of a loop form the same
//    closed curve.
//
// Units: lengths in the caller's unit, angles in radians. Tolerances are
// stated where a result is iterative.

#ifndef POCKETING_CORE_GEOMETRY_H_
#define POCKETING_CORE_GEOMETRY_H_

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/vec2.h"

namespace pocketing {

// Line is the straight segment from start to end; t in [0, 1].
struct Line {
  Vec2 start;
  Vec2 end;
};

// Arc is the circular arc of `radius` about `center` from `start_angle`
// through `sweep_angle` (radians; > 0 counter-clockwise, |sweep| = 2·pi a full
// circle); t in [0, 1] maps to the angle start_angle + t·sweep_angle.
struct Arc {
  Vec2 center;
  double radius = 0.0;
  double start_angle = 0.0;
  double sweep_angle = 0.0;
};

// CubicBezier is the cubic Bézier curve with control points p0..p3; t in [0, 1].
struct CubicBezier {
  Vec2 p0, p1, p2, p3;
};

// Nurbs is a rational B-spline of `degree` with n = control_points.size()
// control points and n + degree + 1 non-decreasing knots. Empty weights mean
// every weight is 1. Its parameter domain is [knots[degree], knots[n]].
struct Nurbs {
  int degree = 3;
  std::vector<double> knots;
  std::vector<Vec2> control_points;
  std::vector<double> weights;
};

// Polyline is the open chain points[0] -> points[1] -> ... -> points.back().
// bulges[i] (DXF convention: tan(sweep / 4), > 0 counter-clockwise) bends the
// piece from points[i] to points[i + 1] into an arc; missing bulges are 0
// (straight). Its parameter domain is [0, points.size() - 1]: piece i covers
// [i, i + 1].
struct Polyline {
  std::vector<Vec2> points;
  std::vector<double> bulges;
};

// Segment is one curve of a loop.
using Segment = std::variant<Line, Arc, CubicBezier, Nurbs, Polyline>;

// Interval is a closed parameter range [begin, end].
struct Interval {
  double begin = 0.0;
  double end = 0.0;
};

// FeatureKind says which smooth curve a Feature holds.
enum class FeatureKind : uint8_t { kLine, kArc, kBezier };

// Feature is one smooth piece of a segment, parameter t in [0, 1]:
//  - kLine: a + t·(b - a).
//  - kArc: center + radius·(cos θ, sin θ), θ = start_angle + t·sweep_angle.
//  - kBezier: the rational Bézier curve of `degree` (1..10) over
//    `points` (degree + 1 of them) with positive `weights` (same count).
// `segment_index` is the index of the Segment it came from within its loop and
// [source_begin, source_end] the part of that segment's parameter domain it
// covers (t maps linearly onto it).
struct Feature {
  FeatureKind kind = FeatureKind::kLine;
  Vec2 a, b;                    // kLine: the end points.
  Vec2 center;                  // kArc
  double radius = 0.0;          // kArc
  double start_angle = 0.0;     // kArc
  double sweep_angle = 0.0;     // kArc
  int degree = 0;               // kBezier
  std::vector<Vec2> points;     // kBezier control points
  std::vector<double> weights;  // kBezier weights, all > 0
  uint32_t segment_index = 0;
  double source_begin = 0.0;
  double source_end = 1.0;
};

// CurvePoint is a point of a curve: its parameter, its position and its
// distance to the query point that found it.
struct CurvePoint {
  double parameter = 0.0;
  Vec2 point;
  double distance = 0.0;
};

// ---------------------------------------------------------------------------
// Segments.

// ParameterDomain returns the segment's parameter range (see each type).
Interval ParameterDomain(const Segment& segment);

// PointAt returns the segment's point at parameter t (clamped to the domain).
Vec2 PointAt(const Segment& segment, double t);

// DerivativeAt returns d(point)/dt at t (clamped to the domain; one-sided at
// the ends and at polyline joints, from the piece that starts at t).
Vec2 DerivativeAt(const Segment& segment, double t);

// StartPoint and EndPoint return PointAt at the domain's ends.
Vec2 StartPoint(const Segment& segment);
Vec2 EndPoint(const Segment& segment);

// Length returns the arc length: closed form for lines, arcs and bulges;
// adaptive Gauss-Legendre quadrature for splines (relative error <= 1e-12).
double Length(const Segment& segment);

// BoundingBox returns the smallest axis-aligned box that contains the curve
// (exact for lines, arcs and bulges; for splines it contains the curve and is
// within 1e-9 · size of the tightest box).
Box BoundingBox(const Segment& segment);

// ClosestPoint returns the point of the segment closest to q over its whole
// domain (the global minimum; the parameter is in the segment's domain).
CurvePoint ClosestPoint(const Segment& segment, Vec2 q);

// Reversed returns the same curve traversed the other way.
Segment Reversed(const Segment& segment);

// SegmentDefect describes why a segment cannot be used. `field` is the path of
// the offending value relative to the segment in the API's naming
// ("arc.radius", "nurbs.knots", "polyline.bulges[3]", "line.end"), `message`
// says what is wrong in words a user can act on.
struct SegmentDefect {
  std::string field;
  std::string message;
};

// FindDefect returns the first defect of the segment, or nullopt when it is
// usable: every number finite; a line or a polyline piece not shorter than
// `min_length`; an arc with radius >= min_length and 0 < |sweep| <= 2·pi; a
// cubic not collapsed to a point; a NURBS curve with 1 <= degree <= 10, at
// least degree + 1 control points, n + degree + 1 non-decreasing knots and a
// non-empty domain, and weights (if any) one per control point, all > 0.
// Lengths must also be > 0 when min_length is 0. Beyond the list above (so
// that every usable segment is a connected curve at least min_length long):
// an arc's length r·|sweep| and a cubic's or NURBS curve's arc length must be
// >= min_length ("arc.sweep_angle", "cubic", "nurbs.control_points"), a knot
// strictly inside the domain may not have multiplicity > degree (the curve
// would break; "nurbs.knots[i]" at its first copy), and a bulge may not make
// an arc too large to represent. |sweep| may exceed 2·pi by 8 ulps (2*M_PI
// computed any usual way is a full circle). Fields: "line.start|end",
// "arc.center|radius|start_angle|sweep_angle", "cubic.p0".."cubic.p3",
// "cubic", "nurbs.degree", "nurbs.control_points[i]", "nurbs.knots[i]",
// "nurbs.knots", "nurbs.weights[i]", "nurbs.weights", "polyline.points",
// "polyline.points[i]" (point i, or the end of a too-short piece i - 1),
// "polyline.bulges", "polyline.bulges[i]".
std::optional<SegmentDefect> FindDefect(const Segment& segment, double min_length);

// Decompose splits a usable segment (FindDefect returned nullopt) into its
// smooth features, in curve order: a line into one kLine, an arc into one
// kArc, a cubic into one kBezier, a NURBS curve into one kBezier per non-empty
// knot span (Boehm knot insertion), a polyline into one kLine or kArc per
// piece (a bulge with |bulge| < 1e-8 is a kLine: it deviates from the chord by
// less than 5e-9·chord, below the rounding error of the arc form). Every
// feature gets `segment_index`. Consecutive features share their joint point
// exactly (NURBS spans) or to rounding (bulge arcs). A NURBS curve whose sizes
// are inconsistent gives no feature; other defective segments give features
// that are harmless to evaluate.
std::vector<Feature> Decompose(const Segment& segment, uint32_t segment_index);

// ---------------------------------------------------------------------------
// Features.

// PointAt returns the feature's point at t in [0, 1] (clamped).
Vec2 PointAt(const Feature& feature, double t);

// DerivativeAt returns d(point)/dt at t in [0, 1] (clamped).
Vec2 DerivativeAt(const Feature& feature, double t);

// TangentAt returns the unit tangent at t in the direction of increasing t.
// Where the derivative vanishes (a Bézier with coincident control points) it
// returns the limit direction.
Vec2 TangentAt(const Feature& feature, double t);

// Length returns the feature's arc length (see Length(Segment)).
double Length(const Feature& feature);

// BoundingBox returns a box containing the feature (see BoundingBox(Segment)).
Box BoundingBox(const Feature& feature);

// ClosestPoint returns the global closest point of the feature to q: closed
// form for lines and arcs; for Bézier spans, branch and bound over subdivided
// pieces followed by safeguarded Newton-Raphson, so it never returns a local
// minimum that is not the closest. The bound on a piece is the smallest ratio
// of the Bernstein coefficients of |A - q·W|^2 and W^2 (A, W the homogeneous
// numerator and weight; valid because weights > 0, like the convex hull, but
// tighter: exact where the distance is constant, e.g. at the centre of an
// exact rational circle). t = 0 and t = 1 are always candidates. Distances
// are exact to ~1e-12 relative to the feature's size (pieces whose bound is
// within 1e-12·size of the best are dropped). Cost: about 3 us for a cubic.
CurvePoint ClosestPoint(const Feature& feature, Vec2 q);

// ClosestPointNear returns a local closest point of the feature to q found
// from the parameter `seed` (Newton-Raphson bracketed to [0, 1], with bisection
// when a step would leave the bracket or increase the distance). Cheaper than
// ClosestPoint; closed form (hence global) for lines and arcs. Allocation-free;
// inline for lines and arcs. For a Bézier span the result is never farther
// from q than the seed's point, and it is a stationary point of the distance
// (or an end of [0, 1]) to ~1e-15 in t after at most 40 iterations (3 to 6
// from a seed close to the answer).
inline CurvePoint ClosestPointNear(const Feature& feature, Vec2 q, double seed);

// ClosestPointOnLine returns the closest point to q of the segment a -> b
// (parameter in [0, 1]; 0 when a == b). Closed form.
inline CurvePoint ClosestPointOnLine(Vec2 a, Vec2 b, Vec2 q) {
  const Vec2 ab = b - a;
  const double len2 = SquaredNorm(ab);
  double t = len2 > 0.0 ? Dot(q - a, ab) / len2 : 0.0;
  t = t > 0.0 ? (t < 1.0 ? t : 1.0) : 0.0;
  const Vec2 p = t == 1.0 ? b : a + ab * t;
  return {t, p, std::sqrt(SquaredNorm(q - p))};
}

// ClosestPointOnArc returns the closest point to q of the arc of `radius`
// about `center` from `start_angle` through `sweep_angle` (parameter t maps to
// start_angle + t·sweep_angle, as for Arc). Closed form: the radial projection
// when it falls inside the sweep, else the nearer end. When q is the centre
// every point is equally close and t = 0 is returned.
inline CurvePoint ClosestPointOnArc(Vec2 center, double radius, double start_angle,
                                    double sweep_angle, Vec2 q) {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  const Vec2 d = q - center;
  const double rho = std::sqrt(SquaredNorm(d));
  const double abs_sweep = std::abs(sweep_angle);
  if (rho > 0.0 && abs_sweep > 0.0) {
    double u = std::atan2(d.y, d.x) - start_angle;
    if (sweep_angle < 0.0) u = -u;
    u -= kTwoPi * std::floor(u / kTwoPi);  // u in [0, 2·pi]: angle travelled from the start
    if (u <= abs_sweep) {
      return {u / abs_sweep, center + d * (radius / rho), std::abs(rho - radius)};
    }
    // Outside the sweep: the nearer end is the one with the smaller angular gap
    // (distance to a point of the circle grows with the angle to it).
    if (u - abs_sweep < kTwoPi - u) {
      const double end = start_angle + sweep_angle;
      const Vec2 p = center + Vec2{std::cos(end), std::sin(end)} * radius;
      return {1.0, p, std::sqrt(SquaredNorm(q - p))};
    }
  }
  const Vec2 p = center + Vec2{std::cos(start_angle), std::sin(start_angle)} * radius;
  return {0.0, p, std::sqrt(SquaredNorm(q - p))};
}

namespace geometry_internal {
// ClosestPointNearBezier is ClosestPointNear for kBezier features.
CurvePoint ClosestPointNearBezier(const Feature& feature, Vec2 q, double seed);
}  // namespace geometry_internal

inline CurvePoint ClosestPointNear(const Feature& feature, Vec2 q, double seed) {
  switch (feature.kind) {
    case FeatureKind::kLine:
      return ClosestPointOnLine(feature.a, feature.b, q);
    case FeatureKind::kArc:
      return ClosestPointOnArc(feature.center, feature.radius, feature.start_angle,
                               feature.sweep_angle, q);
    case FeatureKind::kBezier:
      break;
  }
  return geometry_internal::ClosestPointNearBezier(feature, q, seed);
}

// StartPoint and EndPoint return the feature's points at t = 0 and t = 1
// (exactly its end points / control points for lines and Bézier spans).
Vec2 StartPoint(const Feature& feature);
Vec2 EndPoint(const Feature& feature);

// SampleParameters returns increasing parameters t_0 = 0 < ... < t_k = 1 of
// the feature such that the arc length between consecutive ones is at most
// max_step (> 0). k >= 1.
std::vector<double> SampleParameters(const Feature& feature, double max_step);

// ToSourceParameter maps the feature's t to the parameter of the segment it
// came from.
inline double ToSourceParameter(const Feature& feature, double t) {
  return feature.source_begin + t * (feature.source_end - feature.source_begin);
}

}  // namespace pocketing

#endif  // POCKETING_CORE_GEOMETRY_H_
