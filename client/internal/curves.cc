// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/curves.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

namespace pocketing::client::internal {
namespace {

constexpr double kPi = std::numbers::pi;

// kMaxPointsPerSegment bounds flattening work and output size.
constexpr size_t kMaxPointsPerSegment = 100000;

Vec2 ArcPoint(Vec2 center, double radius, double angle) {
  return center + radius * Vec2{std::cos(angle), std::sin(angle)};
}

Vec2 CubicPointAt(const v1::CubicBezier& c, double t) {
  const double s = 1.0 - t;
  return s * s * s * ToVec2(c.p0()) + 3.0 * s * s * t * ToVec2(c.p1()) +
         3.0 * s * t * t * ToVec2(c.p2()) + t * t * t * ToVec2(c.p3());
}

// DistanceToChord returns the distance from p to the segment [a, b].
double DistanceToChord(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double len2 = SquaredNorm(d);
  if (len2 == 0.0) return Distance(p, a);
  const double t = std::clamp(Dot(p - a, d) / len2, 0.0, 1.0);
  return Distance(p, a + t * d);
}

// AppendAdaptive flattens the curve `at` over [s0, s1] by bisection: a piece
// is split while its midpoint is farther than `tolerance` from its chord, at
// least `min_depth` and at most `max_depth` times.
void AppendAdaptive(const std::function<Vec2(double)>& at, double s0, double s1, double tolerance,
                    int min_depth, int max_depth, size_t budget, std::vector<Vec2>* points) {
  struct Piece {
    double s0, s1;
    Vec2 p0, p1;
    int depth;
  };
  // Depth-first with an explicit stack, right half pushed first so points come
  // out in curve order.
  std::vector<Piece> stack;
  stack.push_back({s0, s1, at(s0), at(s1), 0});
  const size_t limit = points->size() + budget;
  while (!stack.empty()) {
    const Piece piece = stack.back();
    stack.pop_back();
    const double sm = 0.5 * (piece.s0 + piece.s1);
    const Vec2 pm = at(sm);
    const bool flat =
        piece.depth >= min_depth && DistanceToChord(pm, piece.p0, piece.p1) <= tolerance;
    if (flat || piece.depth >= max_depth || points->size() + stack.size() >= limit) {
      points->push_back(piece.p1);
      continue;
    }
    stack.push_back({sm, piece.s1, pm, piece.p1, piece.depth + 1});
    stack.push_back({piece.s0, sm, piece.p0, pm, piece.depth + 1});
  }
}

void AppendArc(Vec2 center, double radius, double start, double sweep, double tolerance,
               std::vector<Vec2>* points) {
  double max_step = 2.0 * kPi / 3.0;
  if (tolerance < radius) max_step = std::min(max_step, 2.0 * std::acos(1.0 - tolerance / radius));
  const double wanted = std::ceil(std::abs(sweep) / max_step);
  const int n =
      static_cast<int>(std::clamp(wanted, 1.0, static_cast<double>(kMaxPointsPerSegment)));
  for (int i = 1; i <= n; ++i) points->push_back(ArcPoint(center, radius, start + sweep * i / n));
}

// Span returns the index k of the knot span [knots[k], knots[k+1]) holding s,
// degree <= k <= n - 1.
int FindSpan(const v1::Nurbs& nurbs, double s) {
  const int p = static_cast<int>(nurbs.degree());
  const int n = nurbs.control_points_size();
  if (s >= nurbs.knots(n)) {
    int k = n - 1;
    while (k > p && nurbs.knots(k) >= nurbs.knots(n)) --k;
    return k;
  }
  int k = p;
  while (k < n - 1 && nurbs.knots(k + 1) <= s) ++k;
  return k;
}

}  // namespace

v1::Segment MakeLine(Vec2 a, Vec2 b) {
  v1::Segment s;
  SetPoint(a, s.mutable_line()->mutable_start());
  SetPoint(b, s.mutable_line()->mutable_end());
  return s;
}

v1::Segment MakeArc(Vec2 center, double radius, double start_angle, double sweep_angle) {
  v1::Segment s;
  v1::Arc* arc = s.mutable_arc();
  SetPoint(center, arc->mutable_center());
  arc->set_radius(radius);
  arc->set_start_angle(start_angle);
  arc->set_sweep_angle(sweep_angle);
  return s;
}

v1::Segment MakeCubic(Vec2 p0, Vec2 p1, Vec2 p2, Vec2 p3) {
  v1::Segment s;
  v1::CubicBezier* c = s.mutable_cubic();
  SetPoint(p0, c->mutable_p0());
  SetPoint(p1, c->mutable_p1());
  SetPoint(p2, c->mutable_p2());
  SetPoint(p3, c->mutable_p3());
  return s;
}

Vec2 StartPoint(const v1::Segment& segment) {
  switch (segment.curve_case()) {
    case v1::Segment::kLine:
      return ToVec2(segment.line().start());
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      return ArcPoint(ToVec2(a.center()), a.radius(), a.start_angle());
    }
    case v1::Segment::kCubic:
      return ToVec2(segment.cubic().p0());
    case v1::Segment::kNurbs: {
      const v1::Nurbs& n = segment.nurbs();
      if (!IsWellFormed(n))
        return n.control_points_size() > 0 ? ToVec2(n.control_points(0)) : Vec2{};
      return NurbsPointAt(n, n.knots(static_cast<int>(n.degree())));
    }
    case v1::Segment::kPolyline:
      return segment.polyline().points_size() > 0 ? ToVec2(segment.polyline().points(0)) : Vec2{};
    case v1::Segment::CURVE_NOT_SET:
      break;
  }
  return {};
}

Vec2 EndPoint(const v1::Segment& segment) {
  switch (segment.curve_case()) {
    case v1::Segment::kLine:
      return ToVec2(segment.line().end());
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      return ArcPoint(ToVec2(a.center()), a.radius(), a.start_angle() + a.sweep_angle());
    }
    case v1::Segment::kCubic:
      return ToVec2(segment.cubic().p3());
    case v1::Segment::kNurbs: {
      const v1::Nurbs& n = segment.nurbs();
      if (!IsWellFormed(n)) {
        return n.control_points_size() > 0 ? ToVec2(n.control_points(n.control_points_size() - 1))
                                           : Vec2{};
      }
      return NurbsPointAt(n, n.knots(n.control_points_size()));
    }
    case v1::Segment::kPolyline: {
      const v1::Polyline& p = segment.polyline();
      return p.points_size() > 0 ? ToVec2(p.points(p.points_size() - 1)) : Vec2{};
    }
    case v1::Segment::CURVE_NOT_SET:
      break;
  }
  return {};
}

v1::Segment Reversed(const v1::Segment& segment) {
  switch (segment.curve_case()) {
    case v1::Segment::kLine:
      return MakeLine(ToVec2(segment.line().end()), ToVec2(segment.line().start()));
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      return MakeArc(ToVec2(a.center()), a.radius(), a.start_angle() + a.sweep_angle(),
                     -a.sweep_angle());
    }
    case v1::Segment::kCubic: {
      const v1::CubicBezier& c = segment.cubic();
      return MakeCubic(ToVec2(c.p3()), ToVec2(c.p2()), ToVec2(c.p1()), ToVec2(c.p0()));
    }
    case v1::Segment::kNurbs: {
      const v1::Nurbs& n = segment.nurbs();
      v1::Segment out;
      v1::Nurbs* r = out.mutable_nurbs();
      r->set_degree(n.degree());
      const int m = n.knots_size();
      const double sum = m > 0 ? n.knots(0) + n.knots(m - 1) : 0.0;
      for (int i = m - 1; i >= 0; --i) r->add_knots(sum - n.knots(i));
      for (int i = n.control_points_size() - 1; i >= 0; --i) {
        *r->add_control_points() = n.control_points(i);
      }
      for (int i = n.weights_size() - 1; i >= 0; --i) r->add_weights(n.weights(i));
      return out;
    }
    case v1::Segment::kPolyline: {
      const v1::Polyline& p = segment.polyline();
      v1::Segment out;
      v1::Polyline* r = out.mutable_polyline();
      const int n = p.points_size();
      for (int i = n - 1; i >= 0; --i) *r->add_points() = p.points(i);
      // Piece i of the reversed chain is piece n - 2 - i of the original, run
      // backwards: same arc, opposite turning sense.
      bool any_bulge = false;
      for (int i = 0; i + 1 < n; ++i) {
        const int j = n - 2 - i;
        any_bulge = any_bulge || (j < p.bulges_size() && p.bulges(j) != 0.0);
      }
      if (any_bulge) {
        for (int i = 0; i + 1 < n; ++i) {
          const int j = n - 2 - i;
          r->add_bulges(j < p.bulges_size() ? -p.bulges(j) : 0.0);
        }
      }
      return out;
    }
    case v1::Segment::CURVE_NOT_SET:
      break;
  }
  return segment;
}

BulgeArc ArcFromBulge(Vec2 a, Vec2 b, double bulge) {
  const Vec2 chord = b - a;
  const double c = Norm(chord);
  BulgeArc arc;
  arc.sweep_angle = 4.0 * std::atan(bulge);
  arc.radius = c * (1.0 + bulge * bulge) / (4.0 * std::abs(bulge));
  // The center lies on the chord's perpendicular bisector, to the left of a->b
  // for a counter-clockwise arc shorter than a half circle.
  const double offset = 0.5 * c * (1.0 - bulge * bulge) / (2.0 * bulge);
  arc.center = 0.5 * (a + b) + LeftNormal(chord / c) * offset;
  arc.start_angle = std::atan2(a.y - arc.center.y, a.x - arc.center.x);
  return arc;
}

Vec2 PointAt(const EllipticalArc& arc, double t) {
  return arc.center + arc.u * std::cos(t) + arc.v * std::sin(t);
}

v1::Segment ToSegment(const EllipticalArc& arc) {
  const double nu = Norm(arc.u);
  const double nv = Norm(arc.v);
  const double scale = std::max(nu, nv);
  if (scale > 0.0 && std::abs(nu - nv) <= 1e-9 * scale &&
      std::abs(Dot(arc.u, arc.v)) <= 1e-9 * scale * scale) {
    const Vec2 start = PointAt(arc, arc.start) - arc.center;
    const double turn = Cross(arc.u, arc.v) >= 0.0 ? 1.0 : -1.0;
    return MakeArc(arc.center, 0.5 * (nu + nv), std::atan2(start.y, start.x), turn * arc.sweep);
  }
  const int pieces =
      std::max(1, static_cast<int>(std::ceil(std::abs(arc.sweep) / (kPi / 2) - 1e-9)));
  const double step = arc.sweep / pieces;
  const double middle_weight = std::cos(step / 2);
  v1::Segment out;
  v1::Nurbs* n = out.mutable_nurbs();
  n->set_degree(2);
  for (int k = 0; k < 3; ++k) n->add_knots(0.0);
  SetPoint(PointAt(arc, arc.start), n->add_control_points());
  n->add_weights(1.0);
  for (int i = 0; i < pieces; ++i) {
    const double t0 = arc.start + i * step;
    const double tm = t0 + step / 2;
    const Vec2 shoulder =
        arc.center + (arc.u * std::cos(tm) + arc.v * std::sin(tm)) / middle_weight;
    SetPoint(shoulder, n->add_control_points());
    n->add_weights(middle_weight);
    SetPoint(PointAt(arc, t0 + step), n->add_control_points());
    n->add_weights(1.0);
    const int repeat = i + 1 < pieces ? 2 : 3;
    for (int k = 0; k < repeat; ++k) n->add_knots(i + 1.0);
  }
  return out;
}

bool Affine::IsSimilarity() const {
  const double n1 = a * a + b * b;
  const double n2 = c * c + d * d;
  const double scale = std::max(n1, n2);
  return scale > 0.0 && std::abs(n1 - n2) <= 1e-12 * scale &&
         std::abs(a * c + b * d) <= 1e-12 * scale;
}

Affine Compose(const Affine& o, const Affine& i) {
  return Affine{o.a * i.a + o.c * i.b, o.b * i.a + o.d * i.b,       o.a * i.c + o.c * i.d,
                o.b * i.c + o.d * i.d, o.a * i.e + o.c * i.f + o.e, o.b * i.e + o.d * i.f + o.f};
}

std::vector<v1::Segment> Transformed(const v1::Segment& segment, const Affine& map) {
  auto mapped = [&map](const v1::Point& p, v1::Point* out) { SetPoint(map.Apply(ToVec2(p)), out); };
  std::vector<v1::Segment> out;
  switch (segment.curve_case()) {
    case v1::Segment::kLine: {
      v1::Segment s;
      mapped(segment.line().start(), s.mutable_line()->mutable_start());
      mapped(segment.line().end(), s.mutable_line()->mutable_end());
      out.push_back(std::move(s));
      break;
    }
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      if (map.IsSimilarity()) {
        // map = s·(rotation by phi), or s·(reflection about the line at
        // phi / 2) when it mirrors: angles map to theta + phi or phi - theta.
        // A pure scale keeps the angles bit for bit.
        const double s = std::sqrt(std::abs(map.Determinant()));
        const double phi = (map.b == 0.0 && map.a > 0.0) ? 0.0 : std::atan2(map.b, map.a);
        const bool mirror = map.Determinant() < 0.0;
        out.push_back(MakeArc(map.Apply(ToVec2(a.center())), a.radius() * s,
                              mirror ? phi - a.start_angle() : a.start_angle() + phi,
                              mirror ? -a.sweep_angle() : a.sweep_angle()));
        break;
      }
      EllipticalArc e{map.Apply(ToVec2(a.center())), map.ApplyLinear({a.radius(), 0.0}),
                      map.ApplyLinear({0.0, a.radius()}), a.start_angle(), a.sweep_angle()};
      out.push_back(ToSegment(e));
      break;
    }
    case v1::Segment::kCubic: {
      const v1::CubicBezier& c = segment.cubic();
      v1::Segment s;
      mapped(c.p0(), s.mutable_cubic()->mutable_p0());
      mapped(c.p1(), s.mutable_cubic()->mutable_p1());
      mapped(c.p2(), s.mutable_cubic()->mutable_p2());
      mapped(c.p3(), s.mutable_cubic()->mutable_p3());
      out.push_back(std::move(s));
      break;
    }
    case v1::Segment::kNurbs: {
      v1::Segment s = segment;
      for (v1::Point& p : *s.mutable_nurbs()->mutable_control_points()) mapped(p, &p);
      out.push_back(std::move(s));
      break;
    }
    case v1::Segment::kPolyline: {
      const v1::Polyline& p = segment.polyline();
      if (map.IsSimilarity()) {
        v1::Segment s = segment;
        for (v1::Point& q : *s.mutable_polyline()->mutable_points()) mapped(q, &q);
        if (map.Determinant() < 0.0) {
          for (double& b : *s.mutable_polyline()->mutable_bulges()) b = -b;
        }
        out.push_back(std::move(s));
        break;
      }
      for (int i = 0; i + 1 < p.points_size(); ++i) {
        const Vec2 a = ToVec2(p.points(i));
        const Vec2 b = ToVec2(p.points(i + 1));
        const double bulge = i < p.bulges_size() ? p.bulges(i) : 0.0;
        if (bulge == 0.0) {
          out.push_back(MakeLine(map.Apply(a), map.Apply(b)));
          continue;
        }
        const BulgeArc arc = ArcFromBulge(a, b, bulge);
        EllipticalArc e{map.Apply(arc.center), map.ApplyLinear({arc.radius, 0.0}),
                        map.ApplyLinear({0.0, arc.radius}), arc.start_angle, arc.sweep_angle};
        out.push_back(ToSegment(e));
      }
      break;
    }
    case v1::Segment::CURVE_NOT_SET:
      out.push_back(segment);
      break;
  }
  return out;
}

bool IsWellFormed(const v1::Nurbs& nurbs) {
  const int p = static_cast<int>(nurbs.degree());
  const int n = nurbs.control_points_size();
  if (p < 1 || n < p + 1 || nurbs.knots_size() != n + p + 1) return false;
  if (nurbs.weights_size() != 0 && nurbs.weights_size() != n) return false;
  for (int i = 0; i < nurbs.knots_size(); ++i) {
    if (!std::isfinite(nurbs.knots(i))) return false;
    if (i > 0 && nurbs.knots(i) < nurbs.knots(i - 1)) return false;
  }
  for (double w : nurbs.weights()) {
    if (!(w > 0.0) || !std::isfinite(w)) return false;
  }
  return nurbs.knots(p) < nurbs.knots(n);
}

Vec2 NurbsPointAt(const v1::Nurbs& nurbs, double s) {
  const int p = static_cast<int>(nurbs.degree());
  const int n = nurbs.control_points_size();
  s = std::clamp(s, nurbs.knots(p), nurbs.knots(n));
  const int k = FindSpan(nurbs, s);
  // Homogeneous control points (w·x, w·y, w) of the span.
  struct H {
    double x, y, w;
  };
  std::vector<H> d(p + 1);
  for (int j = 0; j <= p; ++j) {
    const int i = k - p + j;
    const double w = nurbs.weights_size() > 0 ? nurbs.weights(i) : 1.0;
    d[j] = {w * nurbs.control_points(i).x(), w * nurbs.control_points(i).y(), w};
  }
  for (int r = 1; r <= p; ++r) {
    for (int j = p; j >= r; --j) {
      const int i = k - p + j;
      const double denom = nurbs.knots(i + p - r + 1) - nurbs.knots(i);
      const double alpha = denom > 0.0 ? (s - nurbs.knots(i)) / denom : 0.0;
      d[j] = {(1 - alpha) * d[j - 1].x + alpha * d[j].x, (1 - alpha) * d[j - 1].y + alpha * d[j].y,
              (1 - alpha) * d[j - 1].w + alpha * d[j].w};
    }
  }
  return {d[p].x / d[p].w, d[p].y / d[p].w};
}

void AppendFlattened(const v1::Segment& segment, double chord_tolerance,
                     std::vector<Vec2>* points) {
  const double tol = chord_tolerance > 0.0 ? chord_tolerance : 1e-3;
  switch (segment.curve_case()) {
    case v1::Segment::kLine:
      points->push_back(ToVec2(segment.line().end()));
      return;
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      AppendArc(ToVec2(a.center()), a.radius(), a.start_angle(), a.sweep_angle(), tol, points);
      return;
    }
    case v1::Segment::kCubic: {
      const v1::CubicBezier& c = segment.cubic();
      AppendAdaptive([&c](double t) { return CubicPointAt(c, t); }, 0.0, 1.0, tol, 3, 12,
                     kMaxPointsPerSegment, points);
      return;
    }
    case v1::Segment::kNurbs: {
      const v1::Nurbs& n = segment.nurbs();
      if (!IsWellFormed(n)) {
        for (int i = 1; i < n.control_points_size(); ++i)
          points->push_back(ToVec2(n.control_points(i)));
        return;
      }
      const int p = static_cast<int>(n.degree());
      const int count = n.control_points_size();
      const size_t spans = static_cast<size_t>(count - p);
      for (int k = p; k < count; ++k) {
        if (n.knots(k + 1) <= n.knots(k)) continue;
        AppendAdaptive([&n](double s) { return NurbsPointAt(n, s); }, n.knots(k), n.knots(k + 1),
                       tol, 2, 12, std::max<size_t>(kMaxPointsPerSegment / spans, 4), points);
      }
      return;
    }
    case v1::Segment::kPolyline: {
      const v1::Polyline& p = segment.polyline();
      for (int i = 0; i + 1 < p.points_size(); ++i) {
        const Vec2 a = ToVec2(p.points(i));
        const Vec2 b = ToVec2(p.points(i + 1));
        const double bulge = i < p.bulges_size() ? p.bulges(i) : 0.0;
        if (bulge == 0.0 || a == b) {
          points->push_back(b);
          continue;
        }
        const BulgeArc arc = ArcFromBulge(a, b, bulge);
        AppendArc(arc.center, arc.radius, arc.start_angle, arc.sweep_angle, tol, points);
        points->back() = b;  // the exact end, not the rounded arc end
      }
      return;
    }
    case v1::Segment::CURVE_NOT_SET:
      return;
  }
}

std::vector<Vec2> FlattenLoop(const v1::Loop& loop, double chord_tolerance) {
  std::vector<Vec2> polygon;
  if (loop.segments_size() == 0) return polygon;
  polygon.push_back(StartPoint(loop.segments(0)));
  for (const v1::Segment& s : loop.segments()) AppendFlattened(s, chord_tolerance, &polygon);
  // The loop is closed: drop the repeated first point.
  if (polygon.size() > 1) polygon.pop_back();
  return polygon;
}

Box PolygonBox(const std::vector<Vec2>& polygon) {
  Box box;
  for (Vec2 p : polygon) box.Extend(p);
  return box;
}

double SignedArea(const std::vector<Vec2>& polygon) {
  double twice = 0.0;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) twice += Cross(polygon[i], polygon[(i + 1) % n]);
  return 0.5 * twice;
}

bool PointInPolygon(const std::vector<Vec2>& polygon, Vec2 p) {
  bool inside = false;
  const size_t n = polygon.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = polygon[i];
    const Vec2 b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

}  // namespace pocketing::client::internal
