// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// region.cc: ResolveRegion, the exact boolean of a drawing's loops (see
// region.h for the contract).
//
// Method (a planar arrangement of the curves themselves, never of chords):
//  1. Every loop is checked and decomposed into features; loops of one group
//     that are the same closed curve within the tolerance are dropped but one.
//  2. Broad phase: feature boxes (CoverBoxes pieces) in a uniform grid give
//     candidate pairs; narrow phase: line/line, line/arc and arc/arc
//     crossings and tangencies in closed form, anything with a spline span by
//     subdividing both curves to boxes below tolerance / 4 and refining with
//     Newton's method; every end point of one feature that lies within the
//     tolerance of the other is a contact too (T-junctions, shared corners,
//     and the ends of coincident stretches).
//  3. Loops with no contact at all pass through unchanged; the others are
//     split at every contact. Split points closer than the tolerance are one
//     vertex (union-find), so every piece joins two vertices at least the
//     tolerance apart (or is a closed piece, a full circle).
//  4. Pieces that join the same two vertices and stay within the tolerance of
//     each other are one coincident group, classified once.
//  5. Each group is classified by counting, for every loop, the signed
//     crossings of a ray that starts on the group's piece and leaves it to the
//     right: that is every loop's winding number just right of the piece;
//     just left, the group's own loops add their pieces' directions. The
//     group's fill rules (even-odd or non-zero of the summed winding numbers)
//     then say whether each side is in the region. Crossings of the group's
//     own loops nearer than 1.5 tolerance to the ray's start are the group's
//     pieces themselves and are skipped, so coincident pieces need no
//     perturbed sample point.
//  6. Pieces with the region on one side only are kept, directed with the
//     region on their left, and chained: at a vertex the next piece is the
//     first one clockwise from the reversed incoming tangent (ties broken by
//     curvature), so loops never cross and separate where the region pinches.
//  7. Loops are nested (counter-clockwise: boundaries; clockwise: islands,
//     each in the smallest boundary around it), rebuilt from the input
//     segments (whole segments where a loop runs along all of one), checked
//     for pinches and with CheckPocket.

#include "core/region.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/geometry.h"
#include "core/internal/bezier.h"
#include "core/internal/geometry_internal.h"
#include "core/pocket.h"

namespace pocketing {
namespace {

using bezier_internal::HomogeneousBezier;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

// Bounds on the work (region.h states them): features over all loops,
// contacts, broad-phase candidate pairs, leaf pairs of one spline pair's
// subdivision, and feature tests of the classification rays.
constexpr size_t kMaxFeatures = size_t{1} << 20;
constexpr size_t kMaxHits = size_t{1} << 20;
constexpr size_t kMaxCandidatePairs = size_t{1} << 24;
constexpr int kMaxLeavesPerPair = 1 << 12;
constexpr uint64_t kMaxRayWork = uint64_t{1} << 28;

// kRayTurn (radians) turns each classification ray off the piece's normal so
// that rays from axis-aligned drawings do not run through vertices that share
// a coordinate with the ray's start.
constexpr double kRayTurn = 0.0731;

// Pt formats a point for a message, rounded to a hundredth of the tolerance
// (so that rounding noise such as 1e-15 prints as 0).
std::string Pt(Vec2 p, double tolerance) {
  const double q = 0.01 * tolerance;
  auto r = [q](double v) {
    const double k = std::round(v / q);
    return std::isfinite(k) && std::abs(k) < 9e15 ? k * q + 0.0 : v;
  };
  return absl::StrCat("(", r(p.x), ", ", r(p.y), ")");
}

// SourceList formats loop sources for a message: "loop 3" or "loops 3, 7".
std::string SourceList(const std::vector<uint32_t>& sources) {
  return absl::StrCat(sources.size() == 1 ? "loop " : "loops ", absl::StrJoin(sources, ", "));
}

Vec2 Rotate(Vec2 v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

// ---------------------------------------------------------------------------
// Feature helpers.

const double* WeightsOf(const Feature& f) { return f.weights.empty() ? nullptr : f.weights.data(); }

HomogeneousBezier HomogeneousOf(const Feature& f) {
  return bezier_internal::MakeHomogeneous(f.points.data(), WeightsOf(f), f.degree);
}

// SubBezier returns the span [lo, hi] (0 <= lo < hi <= 1) of a Bézier
// feature, by de Casteljau on the homogeneous points (exact to rounding).
HomogeneousBezier SubBezier(const Feature& f, double lo, double hi) {
  HomogeneousBezier h = HomogeneousOf(f);
  if (hi < 1.0) bezier_internal::Subdivide(h, hi, &h, nullptr);
  if (lo > 0.0) bezier_internal::Subdivide(h, lo / hi, nullptr, &h);
  return h;
}

// SubFeatureBox returns a box that contains the feature over [lo, hi].
Box SubFeatureBox(const Feature& f, double lo, double hi) {
  switch (f.kind) {
    case FeatureKind::kLine: {
      Box b;
      b.Extend(PointAt(f, lo));
      b.Extend(PointAt(f, hi));
      return b;
    }
    case FeatureKind::kArc: {
      Feature sub = f;
      sub.start_angle = f.start_angle + lo * f.sweep_angle;
      sub.sweep_angle = (hi - lo) * f.sweep_angle;
      return BoundingBox(sub);
    }
    case FeatureKind::kBezier:
      break;
  }
  return bezier_internal::ControlBox(SubBezier(f, lo, hi));
}

// Curvature returns the signed curvature at t in the direction of
// increasing t (> 0 turning left).
double Curvature(const Feature& f, double t) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return 0.0;
    case FeatureKind::kArc:
      return (f.sweep_angle > 0.0 ? 1.0 : -1.0) / f.radius;
    case FeatureKind::kBezier:
      break;
  }
  const bezier_internal::BezierJet jet =
      bezier_internal::Evaluate(f.points.data(), WeightsOf(f), f.degree, t);
  const double n = Norm(jet.d1);
  if (!(n > 0.0)) return 0.0;
  return Cross(jet.d1, jet.d2) / (n * n * n);
}

// ArcParameter returns the arc's t of the point of its circle in the
// direction of p, or nothing when that direction is outside the sweep by
// more than `slack` (a length along the arc).
std::optional<double> ArcParameter(const Feature& f, Vec2 p, double slack) {
  double u = std::atan2(p.y - f.center.y, p.x - f.center.x) - f.start_angle;
  if (f.sweep_angle < 0.0) u = -u;
  u -= kTwoPi * std::floor(u / kTwoPi);
  const double sweep = std::abs(f.sweep_angle);
  if (u <= sweep) return u / sweep;
  if ((u - sweep) * f.radius <= slack) return 1.0;
  if ((kTwoPi - u) * f.radius <= slack) return 0.0;
  return std::nullopt;
}

// LineParameter returns the line's t of the projection of p, or nothing when
// it is beyond an end by more than `slack`.
std::optional<double> LineParameter(const Feature& f, Vec2 p, double slack) {
  const Vec2 d = f.b - f.a;
  const double len2 = SquaredNorm(d);
  const double s = Dot(p - f.a, d) / len2;
  const double margin = slack / std::sqrt(len2);
  if (s < -margin || s > 1.0 + margin) return std::nullopt;
  return std::clamp(s, 0.0, 1.0);
}

// ---------------------------------------------------------------------------
// Ray crossings: the winding number of a loop about a point is the signed
// number of times the loop crosses a ray from the point (+1 where it crosses
// from the ray's right to its left). v = Cross(r, p - q) is the signed
// distance from the ray's line; a crossing is a change of (v > 0).

void BernsteinRoots(const double* c, int n, double lo, double hi, int depth,
                    std::vector<std::pair<double, int>>* roots) {
  int changes = 0;
  for (int i = 0; i < n; ++i) changes += (c[i] > 0.0) != (c[i + 1] > 0.0);
  if (changes == 0) return;
  const bool ends_differ = (c[0] > 0.0) != (c[n] > 0.0);
  const int sign = c[n] > 0.0 ? 1 : -1;
  if (changes == 1 && ends_differ) {
    // Exactly one root (Descartes' rule for Bernstein coefficients): bisect.
    double a = 0.0, b = 1.0;
    for (int it = 0; it < 60 && b - a > 1e-16; ++it) {
      const double m = 0.5 * (a + b);
      double w[bezier_internal::kMaxBernsteinDegree + 1];
      std::copy(c, c + n + 1, w);
      for (int level = n; level > 0; --level) {
        for (int i = 0; i < level; ++i) w[i] = (1.0 - m) * w[i] + m * w[i + 1];
      }
      if ((w[0] > 0.0) == (c[0] > 0.0)) {
        a = m;
      } else {
        b = m;
      }
    }
    roots->push_back({lo + 0.5 * (a + b) * (hi - lo), sign});
    return;
  }
  if (depth >= 48) {
    if (ends_differ) roots->push_back({0.5 * (lo + hi), sign});
    return;
  }
  double left[bezier_internal::kMaxBernsteinDegree + 1];
  double right[bezier_internal::kMaxBernsteinDegree + 1];
  bezier_internal::SplitBernsteinHalf(c, n, left, right);
  const double mid = 0.5 * (lo + hi);
  BernsteinRoots(left, n, lo, mid, depth + 1, roots);
  BernsteinRoots(right, n, mid, hi, depth + 1, roots);
}

// AddRayCrossings adds to *sum the signed crossings of the ray q + u·r
// (u > min_u, |r| = 1) with the feature.
void AddRayCrossings(const Feature& f, Vec2 q, Vec2 r, double min_u, int* sum) {
  switch (f.kind) {
    case FeatureKind::kLine: {
      const double va = Cross(r, f.a - q), vb = Cross(r, f.b - q);
      if ((va > 0.0) == (vb > 0.0)) return;
      const Vec2 p = f.a + (f.b - f.a) * (va / (va - vb));
      if (Dot(p - q, r) > min_u) *sum += vb > 0.0 ? 1 : -1;
      return;
    }
    case FeatureKind::kArc: {
      const Vec2 w = q - f.center;
      const double b = Dot(r, w);
      const double disc = b * b - (SquaredNorm(w) - f.radius * f.radius);
      if (!(disc > 0.0)) return;  // a tangency crosses nothing
      const double sq = std::sqrt(disc);
      for (const double u : {-b - sq, -b + sq}) {
        if (!(u > min_u)) continue;
        const Vec2 p = q + r * u;
        double a = std::atan2(p.y - f.center.y, p.x - f.center.x) - f.start_angle;
        if (f.sweep_angle < 0.0) a = -a;
        a -= kTwoPi * std::floor(a / kTwoPi);
        if (!(a < std::abs(f.sweep_angle))) continue;
        const Vec2 d = DerivativeAt(f, a / std::abs(f.sweep_angle));
        *sum += Cross(r, d) > 0.0 ? 1 : -1;
      }
      return;
    }
    case FeatureKind::kBezier:
      break;
  }
  const HomogeneousBezier h = HomogeneousOf(f);
  double c[bezier_internal::kMaxBezierDegree + 1];
  for (int i = 0; i <= h.degree; ++i) {
    c[i] = Cross(r, Vec2{h.x[i], h.y[i]} - q * h.w[i]);
  }
  std::vector<std::pair<double, int>> roots;
  BernsteinRoots(c, h.degree, 0.0, 1.0, 0, &roots);
  for (const auto& [t, sign] : roots) {
    if (Dot(PointAt(f, t) - q, r) > min_u) *sum += sign;
  }
}

// RayMissesBox reports whether the ray q + u·r, u > min_u, cannot meet the
// box (all of it on one side of the ray's line, or behind min_u).
bool RayMissesBox(const Box& b, Vec2 q, Vec2 r, double min_u) {
  const Vec2 corners[4] = {b.min, {b.max.x, b.min.y}, b.max, {b.min.x, b.max.y}};
  int above = 0;
  bool ahead = false;
  for (const Vec2& c : corners) {
    above += Cross(r, c - q) > 0.0;
    ahead = ahead || Dot(c - q, r) > min_u;
  }
  return above == 0 || above == 4 || !ahead;
}

// ---------------------------------------------------------------------------
// The work state.

struct InputLoop {
  const RegionLoop* in = nullptr;
  uint32_t group = 0;
  uint32_t begin = 0, end = 0;  // features [begin, end)
  Box box;
  double area = 0.0;  // signed (> 0 counter-clockwise)
  bool duplicate = false;
  bool touched = false;
};

// Hit is a contact: feature f at tf meets feature g at tg.
struct Hit {
  uint32_t f = 0, g = 0;
  double tf = 0.0, tg = 0.0;
};

// Piece is a sub-edge: feature f over [t0, t1] (t0 < t1) from vertex u to v.
struct Piece {
  uint32_t f = 0;
  double t0 = 0.0, t1 = 1.0;
  uint32_t u = 0, v = 0;
};

// Directed is a kept piece with the region on its left.
struct Directed {
  uint32_t piece = 0;
  bool forward = true;
  uint32_t from = 0, to = 0;
  Vec2 start_tangent, end_tangent;
  double start_curvature = 0.0, end_curvature = 0.0;
};

// OutLoop is a loop of the result.
struct OutLoop {
  Loop loop;
  std::vector<SegmentOrigin> origins;
  std::vector<Feature> features;  // the loop's segments decomposed
  double signed_area = 0.0;       // > 0 counter-clockwise
  double area = 0.0;              // |signed_area|
  Box box;
  bool boundary = true;
  std::pair<uint32_t, double> key;  // first input feature and parameter it uses
  std::vector<uint32_t> vertices;   // arrangement vertices it passes
  std::set<uint32_t> loops;         // input loops it is made of
};

class Resolver {
 public:
  Resolver(const std::vector<LoopGroup>& groups, double tolerance, FillRule across_groups)
      : groups_(groups), tol_(tolerance), across_groups_(across_groups) {}

  absl::StatusOr<Region> Run();

 private:
  absl::Status Load();
  void DropDuplicates();
  bool SameCurve(const InputLoop& a, const InputLoop& b) const;
  double DistanceToLoop(const InputLoop& l, Vec2 p) const;
  absl::Status FindContacts();
  absl::Status Narrow(uint32_t f, uint32_t g);
  void AddHit(uint32_t f, double tf, uint32_t g, double tg);
  void EndpointContacts(uint32_t f, uint32_t g);
  void LineLine(uint32_t f, uint32_t g);
  void LineArc(uint32_t f, uint32_t g);
  void ArcArc(uint32_t f, uint32_t g);
  absl::Status Subdivided(uint32_t f, uint32_t g);
  absl::Status Winding(Vec2 q, Vec2 r, const std::vector<uint8_t>& member, double excl,
                       std::vector<int>* wind);
  bool Inside(const std::vector<int>& wind) const;
  absl::Status Classify(Vec2 q, Vec2 tangent, const std::vector<std::pair<uint32_t, int>>& members,
                        bool* left, bool* right);
  absl::Status PassThrough();
  absl::Status Arrange();
  absl::Status Chain(const std::vector<Directed>& kept);
  OutLoop Emit(const std::vector<Directed>& edges);
  void Finish(OutLoop* out);
  absl::StatusOr<Region> Assemble();
  uint32_t Find(uint32_t p) {
    while (parent_[p] != p) p = parent_[p] = parent_[parent_[p]];
    return p;
  }
  void Unite(uint32_t a, uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }
  uint32_t AddPoint(Vec2 p) {
    points_.push_back(p);
    parent_.push_back(static_cast<uint32_t>(parent_.size()));
    return static_cast<uint32_t>(points_.size() - 1);
  }
  uint32_t Next(uint32_t f) const {
    const InputLoop& l = loops_[loop_of_[f]];
    return f + 1 == l.end ? l.begin : f + 1;
  }
  uint32_t Source(uint32_t loop) const { return loops_[loop].in->source; }

  const std::vector<LoopGroup>& groups_;
  const double tol_;
  // across_groups_ combines the groups' regions: union (kNonZero) or
  // symmetric difference (kEvenOdd).
  const FillRule across_groups_;
  std::vector<InputLoop> loops_;
  std::vector<Feature> features_;
  std::vector<uint32_t> loop_of_;
  std::vector<Box> feature_box_;
  std::vector<Hit> hits_;
  uint64_t ray_work_ = 0;
  // Arrangement.
  std::vector<Vec2> points_;
  std::vector<uint32_t> parent_;
  std::vector<Piece> pieces_;
  std::vector<OutLoop> out_;
  std::vector<RegionNote> notes_;
};

// ---------------------------------------------------------------------------
// Loading and duplicates.

absl::Status Resolver::Load() {
  for (size_t g = 0; g < groups_.size(); ++g) {
    for (const RegionLoop& rl : groups_[g].loops) {
      InputLoop l;
      l.in = &rl;
      l.group = static_cast<uint32_t>(g);
      const std::vector<Segment>& segs = rl.loop.segments;
      if (segs.empty()) {
        return absl::InvalidArgumentError(absl::StrCat("loop ", rl.source, " has no segments"));
      }
      for (size_t s = 0; s < segs.size(); ++s) {
        if (std::optional<SegmentDefect> d = FindDefect(segs[s], tol_)) {
          return absl::InvalidArgumentError(
              absl::StrCat("loop ", rl.source, ", segment ", s, " (", d->field, "): ", d->message));
        }
      }
      for (size_t s = 0; s < segs.size(); ++s) {
        const Vec2 e = EndPoint(segs[s]), b = StartPoint(segs[(s + 1) % segs.size()]);
        if (!(Distance(e, b) <= tol_)) {
          return absl::InvalidArgumentError(
              absl::StrCat("loop ", rl.source, " is not closed: segment ", s, " ends at ",
                           Pt(e, tol_), ", ", Distance(e, b), " from the start of segment ",
                           (s + 1) % segs.size(), " (tolerance ", tol_, ")"));
        }
      }
      l.begin = static_cast<uint32_t>(features_.size());
      for (size_t s = 0; s < segs.size(); ++s) {
        for (Feature& f : Decompose(segs[s], static_cast<uint32_t>(s))) {
          features_.push_back(std::move(f));
          if (features_.size() > kMaxFeatures) {
            return absl::InvalidArgumentError(absl::StrCat(
                "the drawing has more than ", kMaxFeatures, " curve pieces (the limit)"));
          }
        }
      }
      l.end = static_cast<uint32_t>(features_.size());
      const Vec2 origin = StartPoint(features_[l.begin]);
      for (uint32_t f = l.begin; f < l.end; ++f) {
        loop_of_.push_back(static_cast<uint32_t>(loops_.size()));
        feature_box_.push_back(BoundingBox(features_[f]));
        l.box.Extend(feature_box_.back());
        l.area += geometry_internal::AreaIntegral(features_[f], origin);
      }
      // The same bound as CheckPocket's: beyond it a double cannot resolve
      // the tolerance (and the hash grids' cell indices would overflow).
      const double reach = std::min(1e12 * tol_, 1e100);
      if (!(std::max({std::abs(l.box.min.x), std::abs(l.box.min.y), std::abs(l.box.max.x),
                      std::abs(l.box.max.y)}) <= reach)) {
        return absl::InvalidArgumentError(
            absl::StrCat("loop ", rl.source, " reaches beyond ", reach,
                         " from the origin, too far to resolve the tolerance ", tol_));
      }
      loops_.push_back(l);
    }
  }
  return absl::OkStatus();
}

double Resolver::DistanceToLoop(const InputLoop& l, Vec2 p) const {
  double best = std::numeric_limits<double>::infinity();
  for (uint32_t f = l.begin; f < l.end; ++f) {
    if (DistanceToBox(p, feature_box_[f]) >= best) continue;
    best = std::min(best, ClosestPoint(features_[f], p).distance);
  }
  return best;
}

// SameCurve reports whether every sample of each loop (at most tolerance
// apart along it, or 1/512 of its length for long loops) is within the
// tolerance of the other loop.
bool Resolver::SameCurve(const InputLoop& a, const InputLoop& b) const {
  for (const InputLoop* x : {&a, &b}) {
    const InputLoop& y = x == &a ? b : a;
    double len = 0.0;
    for (uint32_t f = x->begin; f < x->end; ++f) len += Length(features_[f]);
    const double step = std::max(tol_, len / 512.0);
    for (uint32_t f = x->begin; f < x->end; ++f) {
      for (double t : SampleParameters(features_[f], step)) {
        if (!(DistanceToLoop(y, PointAt(features_[f], t)) < tol_)) return false;
      }
    }
  }
  return true;
}

void Resolver::DropDuplicates() {
  std::vector<uint32_t> order(loops_.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](uint32_t i, uint32_t j) { return loops_[i].box.min.x < loops_[j].box.min.x; });
  auto near = [&](const Box& p, const Box& q) {
    return std::abs(p.min.x - q.min.x) < tol_ && std::abs(p.min.y - q.min.y) < tol_ &&
           std::abs(p.max.x - q.max.x) < tol_ && std::abs(p.max.y - q.max.y) < tol_;
  };
  for (size_t i = 0; i < order.size(); ++i) {
    for (size_t j = i + 1;
         j < order.size() && loops_[order[j]].box.min.x < loops_[order[i]].box.min.x + tol_; ++j) {
      uint32_t a = std::min(order[i], order[j]), b = std::max(order[i], order[j]);
      if (loops_[a].duplicate || loops_[b].duplicate) continue;
      if (loops_[a].group != loops_[b].group || !near(loops_[a].box, loops_[b].box)) continue;
      if (!SameCurve(loops_[a], loops_[b])) continue;
      loops_[b].duplicate = true;
      notes_.push_back(
          {StartPoint(features_[loops_[b].begin]),
           {Source(b), Source(a)},
           absl::StrCat("loop ", Source(b), " is loop ", Source(a),
                        " drawn again (the same closed curve within ", tol_, "); it counts once")});
    }
  }
}

// ---------------------------------------------------------------------------
// Contacts.

void Resolver::AddHit(uint32_t f, double tf, uint32_t g, double tg) {
  // Adjacent features of one loop meet at their joint: not a contact.
  if (loop_of_[f] == loop_of_[g]) {
    const Vec2 p = PointAt(features_[f], tf);
    if ((Next(f) == g && Distance(p, EndPoint(features_[f])) < tol_) ||
        (Next(g) == f && Distance(p, StartPoint(features_[f])) < tol_)) {
      return;
    }
  }
  hits_.push_back({f, g, std::clamp(tf, 0.0, 1.0), std::clamp(tg, 0.0, 1.0)});
}

void Resolver::EndpointContacts(uint32_t f, uint32_t g) {
  for (int side = 0; side < 2; ++side) {
    const uint32_t a = side == 0 ? f : g, b = side == 0 ? g : f;
    for (double t : {0.0, 1.0}) {
      const Vec2 p = PointAt(features_[a], t);
      if (DistanceToBox(p, feature_box_[b]) >= tol_) continue;
      const CurvePoint cp = ClosestPoint(features_[b], p);
      if (cp.distance < tol_) {
        if (side == 0) {
          AddHit(a, t, b, cp.parameter);
        } else {
          AddHit(b, cp.parameter, a, t);
        }
      }
    }
  }
}

void Resolver::LineLine(uint32_t f, uint32_t g) {
  const Feature &A = features_[f], &B = features_[g];
  const Vec2 da = A.b - A.a, db = B.b - B.a;
  const double la = Norm(da), lb = Norm(db);
  auto off_a = [&](Vec2 p) { return std::abs(Cross(da, p - A.a)) / la; };
  auto off_b = [&](Vec2 p) { return std::abs(Cross(db, p - B.a)) / lb; };
  // Collinear within the tolerance: the overlap's ends are end points of one
  // on the other, which EndpointContacts finds.
  if (off_a(B.a) < tol_ && off_a(B.b) < tol_ && off_b(A.a) < tol_ && off_b(A.b) < tol_) return;
  const double denom = Cross(da, db);
  if (denom == 0.0) return;
  const Vec2 w = B.a - A.a;
  const double s = Cross(w, db) / denom, t = Cross(w, da) / denom;
  const double ms = tol_ / la, mt = tol_ / lb;
  if (s < -ms || s > 1.0 + ms || t < -mt || t > 1.0 + mt) return;
  AddHit(f, s, g, t);
}

void Resolver::LineArc(uint32_t f, uint32_t g) {
  const Feature &L = features_[f], &C = features_[g];
  const Vec2 d = L.b - L.a;
  const double len = Norm(d);
  const double s0 = Dot(C.center - L.a, d) / (len * len);
  const Vec2 foot = L.a + d * s0;
  const double h = Distance(C.center, foot);
  if (h > C.radius + tol_) return;
  const double half2 = C.radius * C.radius - h * h;
  const double half = half2 > 0.0 ? std::sqrt(half2) : 0.0;
  std::vector<Vec2> candidates;
  if (2.0 * half < tol_) {
    // Tangent, or crossing at two points closer than the tolerance: one
    // contact at the foot of the perpendicular.
    if (h > C.radius + 0.5 * tol_) return;
    candidates.push_back(foot);
  } else {
    candidates.push_back(foot - d * (half / len));
    candidates.push_back(foot + d * (half / len));
  }
  for (const Vec2& p : candidates) {
    const std::optional<double> s = LineParameter(L, p, tol_);
    const std::optional<double> t = ArcParameter(C, p, tol_);
    if (s && t) AddHit(f, *s, g, *t);
  }
}

void Resolver::ArcArc(uint32_t f, uint32_t g) {
  const Feature &A = features_[f], &B = features_[g];
  const double d = Distance(A.center, B.center);
  const double r1 = A.radius, r2 = B.radius;
  // The same circle within the tolerance: EndpointContacts finds the ends
  // of the overlap. Concentric circles of other radii never meet.
  if (d < tol_ && std::abs(r1 - r2) < tol_) return;
  if (!(d > 0.0)) return;
  if (d > r1 + r2 + tol_ || d < std::abs(r1 - r2) - tol_) return;
  const Vec2 u = (B.center - A.center) / d;
  const double a = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
  const double h2 = r1 * r1 - a * a;
  const double h = h2 > 0.0 ? std::sqrt(h2) : 0.0;
  std::vector<Vec2> candidates;
  if (2.0 * h < tol_) {
    // Tangent (or two crossings closer than the tolerance): the contact is on
    // the line of centres, on A's circle.
    const double gap = std::min(std::abs(d - (r1 + r2)), std::abs(d - std::abs(r1 - r2)));
    if (h2 < 0.0 && gap > 0.5 * tol_) return;
    candidates.push_back(A.center + u * (a >= 0.0 ? r1 : -r1));
  } else {
    const Vec2 m = A.center + u * a;
    candidates.push_back(m + LeftNormal(u) * h);
    candidates.push_back(m - LeftNormal(u) * h);
  }
  for (const Vec2& p : candidates) {
    const std::optional<double> s = ArcParameter(A, p, tol_);
    const std::optional<double> t = ArcParameter(B, p, tol_);
    if (s && t) AddHit(f, *s, g, *t);
  }
}

// Subdivided finds the contacts of two features one of which is a spline
// span: both are subdivided (boxes of sub-ranges, inflated by tolerance / 2)
// down to boxes below tolerance / 4, and each leaf pair is refined by
// Newton's method on the exact curves. A leaf that does not converge is a
// contact when its curves come within tolerance / 2 (a tangency). Contacts
// closer than the tolerance along f are one.
absl::Status Resolver::Subdivided(uint32_t f, uint32_t g) {
  const Feature &A = features_[f], &B = features_[g];
  struct Job {
    double a0, a1, b0, b1;
    int depth;
  };
  std::vector<Job> stack = {{0.0, 1.0, 0.0, 1.0, 0}};
  std::vector<std::pair<double, double>> leaves;
  const double leaf = 0.25 * tol_;
  while (!stack.empty()) {
    const Job j = stack.back();
    stack.pop_back();
    const Box ba = SubFeatureBox(A, j.a0, j.a1), bb = SubFeatureBox(B, j.b0, j.b1);
    const Box ia = ba.Inflated(0.25 * tol_), ib = bb.Inflated(0.25 * tol_);
    if (ia.max.x < ib.min.x || ib.max.x < ia.min.x || ia.max.y < ib.min.y || ib.max.y < ia.min.y) {
      continue;
    }
    const double sa = std::max(ba.width(), ba.height()), sb = std::max(bb.width(), bb.height());
    if ((sa < leaf && sb < leaf) || j.depth > 80) {
      leaves.push_back({0.5 * (j.a0 + j.a1), 0.5 * (j.b0 + j.b1)});
      if (leaves.size() > static_cast<size_t>(kMaxLeavesPerPair)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "the curves of ", SourceList({Source(loop_of_[f]), Source(loop_of_[g])}),
            " run together within the tolerance near ", Pt(PointAt(A, leaves[0].first), tol_),
            ": partially coincident splines are not supported"));
      }
      continue;
    }
    if (sa >= sb) {
      const double m = 0.5 * (j.a0 + j.a1);
      stack.push_back({j.a0, m, j.b0, j.b1, j.depth + 1});
      stack.push_back({m, j.a1, j.b0, j.b1, j.depth + 1});
    } else {
      const double m = 0.5 * (j.b0 + j.b1);
      stack.push_back({j.a0, j.a1, j.b0, m, j.depth + 1});
      stack.push_back({j.a0, j.a1, m, j.b1, j.depth + 1});
    }
  }
  std::vector<std::pair<double, double>> found;
  for (auto [s, t] : leaves) {
    double best_s = s, best_t = t;
    double best = Distance(PointAt(A, s), PointAt(B, t));
    for (int it = 0; it < 30 && best > 0.0; ++it) {
      const Vec2 F = PointAt(A, s) - PointAt(B, t);
      const Vec2 da = DerivativeAt(A, s), db = DerivativeAt(B, t);
      const double det = Cross(db, da);  // of [da, -db]
      if (det == 0.0) break;
      // Cramer's rule for da·ds - db·dt = -F.
      const double ds = Cross(-F, -db) / det;
      const double dt = Cross(da, -F) / det;
      s = std::clamp(s + ds, 0.0, 1.0);
      t = std::clamp(t + dt, 0.0, 1.0);
      const double dist = Distance(PointAt(A, s), PointAt(B, t));
      if (dist < best) {
        best = dist;
        best_s = s;
        best_t = t;
      }
    }
    if (best < 0.5 * tol_) found.push_back({best_s, best_t});
  }
  std::sort(found.begin(), found.end());
  std::vector<std::pair<double, double>> kept;
  for (const auto& c : found) {
    bool same = false;
    for (const auto& k : kept) {
      if (Distance(PointAt(A, c.first), PointAt(A, k.first)) < tol_) same = true;
    }
    if (!same) kept.push_back(c);
  }
  for (const auto& [s, t] : kept) AddHit(f, s, g, t);
  return absl::OkStatus();
}

absl::Status Resolver::Narrow(uint32_t f, uint32_t g) {
  const FeatureKind kf = features_[f].kind, kg = features_[g].kind;
  EndpointContacts(f, g);
  if (kf == FeatureKind::kLine && kg == FeatureKind::kLine) {
    LineLine(f, g);
  } else if (kf == FeatureKind::kLine && kg == FeatureKind::kArc) {
    LineArc(f, g);
  } else if (kf == FeatureKind::kArc && kg == FeatureKind::kLine) {
    const size_t before = hits_.size();
    LineArc(g, f);
    for (size_t i = before; i < hits_.size(); ++i) {
      std::swap(hits_[i].f, hits_[i].g);
      std::swap(hits_[i].tf, hits_[i].tg);
    }
  } else if (kf == FeatureKind::kArc && kg == FeatureKind::kArc) {
    ArcArc(f, g);
  } else {
    return Subdivided(f, g);
  }
  return absl::OkStatus();
}

absl::Status Resolver::FindContacts() {
  Box all;
  size_t count = 0;
  for (const InputLoop& l : loops_) {
    if (l.duplicate) continue;
    all.Extend(l.box);
    count += l.end - l.begin;
  }
  if (count == 0) return absl::OkStatus();
  const double extent = std::max({all.width(), all.height(), tol_});
  double cell = std::max(extent / std::sqrt(static_cast<double>(count)), 4.0 * tol_);
  cell = std::max(cell, extent / 65536.0);
  const int64_t nx = static_cast<int64_t>(std::floor(all.width() / cell)) + 1;
  std::vector<std::pair<int64_t, uint32_t>> entries;
  std::vector<Box> boxes;
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    if (loops_[li].duplicate) continue;
    for (uint32_t f = loops_[li].begin; f < loops_[li].end; ++f) {
      boxes.clear();
      geometry_internal::CoverBoxes(features_[f], cell, &boxes);
      std::vector<int64_t> cells;
      for (const Box& b0 : boxes) {
        const Box b = b0.Inflated(tol_);
        const int64_t x0 = static_cast<int64_t>(std::floor((b.min.x - all.min.x) / cell));
        const int64_t x1 = static_cast<int64_t>(std::floor((b.max.x - all.min.x) / cell));
        const int64_t y0 = static_cast<int64_t>(std::floor((b.min.y - all.min.y) / cell));
        const int64_t y1 = static_cast<int64_t>(std::floor((b.max.y - all.min.y) / cell));
        for (int64_t y = y0; y <= y1; ++y) {
          for (int64_t x = x0; x <= x1; ++x) cells.push_back((y + 1) * (nx + 2) + (x + 1));
        }
      }
      std::sort(cells.begin(), cells.end());
      cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
      for (int64_t c : cells) entries.push_back({c, f});
      if (entries.size() > kMaxCandidatePairs) {
        return absl::InvalidArgumentError("the drawing needs too many grid cells (the limit is " +
                                          absl::StrCat(kMaxCandidatePairs) + ")");
      }
    }
  }
  std::sort(entries.begin(), entries.end());
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (size_t i = 0; i < entries.size();) {
    size_t j = i;
    while (j < entries.size() && entries[j].first == entries[i].first) ++j;
    for (size_t a = i; a < j; ++a) {
      for (size_t b = a + 1; b < j; ++b) {
        const uint32_t f = entries[a].second, g = entries[b].second;
        const Box bf = feature_box_[f].Inflated(tol_);
        const Box& bg = feature_box_[g];
        if (bf.max.x < bg.min.x || bg.max.x < bf.min.x || bf.max.y < bg.min.y ||
            bg.max.y < bf.min.y) {
          continue;
        }
        pairs.push_back({std::min(f, g), std::max(f, g)});
        if (pairs.size() > kMaxCandidatePairs) {
          return absl::InvalidArgumentError(absl::StrCat(
              "too many curve pieces lie close together near ", Pt(feature_box_[f].min, tol_),
              " (more than ", kMaxCandidatePairs, " candidate pairs, the limit)"));
        }
      }
    }
    i = j;
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (const auto& [f, g] : pairs) {
    if (absl::Status s = Narrow(f, g); !s.ok()) return s;
    if (hits_.size() > kMaxHits) {
      return absl::InvalidArgumentError(
          absl::StrCat("the loops cross or touch at more than ", kMaxHits, " points (the limit)"));
    }
  }
  for (const Hit& h : hits_) {
    loops_[loop_of_[h.f]].touched = true;
    loops_[loop_of_[h.g]].touched = true;
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// Classification.

absl::Status Resolver::Winding(Vec2 q, Vec2 r, const std::vector<uint8_t>& member, double excl,
                               std::vector<int>* wind) {
  wind->assign(loops_.size(), 0);
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    const InputLoop& l = loops_[li];
    if (l.duplicate) continue;
    const double min_u = member[li] ? excl : 0.0;
    ++ray_work_;
    if (RayMissesBox(l.box, q, r, min_u)) continue;
    for (uint32_t f = l.begin; f < l.end; ++f) {
      ++ray_work_;
      if (RayMissesBox(feature_box_[f], q, r, min_u)) continue;
      AddRayCrossings(features_[f], q, r, min_u, &(*wind)[li]);
    }
  }
  if (ray_work_ > kMaxRayWork) {
    return absl::InvalidArgumentError(
        absl::StrCat("classifying the drawing's pieces takes more than ", kMaxRayWork,
                     " curve tests (the limit): too many loops meet"));
  }
  return absl::OkStatus();
}

bool Resolver::Inside(const std::vector<int>& wind) const {
  std::vector<int64_t> sum(groups_.size(), 0);
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    if (!loops_[li].duplicate) sum[loops_[li].group] += wind[li];
  }
  size_t enclosing = 0;  // groups that enclose the point
  for (size_t g = 0; g < groups_.size(); ++g) {
    if (groups_[g].rule == FillRule::kEvenOdd ? (sum[g] % 2 != 0) : (sum[g] != 0)) ++enclosing;
  }
  return across_groups_ == FillRule::kEvenOdd ? enclosing % 2 != 0 : enclosing > 0;
}

// Classify says whether the region is just left and just right of the point
// q of a piece travelling along `tangent`, where `members` (loop, +1 / -1:
// along or against `tangent`) are the pieces that run through q.
absl::Status Resolver::Classify(Vec2 q, Vec2 tangent,
                                const std::vector<std::pair<uint32_t, int>>& members, bool* left,
                                bool* right) {
  std::vector<uint8_t> member(loops_.size(), 0);
  for (const auto& [l, dir] : members) member[l] = 1;
  const Vec2 r = Rotate(-LeftNormal(Normalized(tangent)), kRayTurn);
  std::vector<int> wind;
  if (absl::Status s = Winding(q, r, member, 1.5 * tol_, &wind); !s.ok()) return s;
  *right = Inside(wind);
  for (const auto& [l, dir] : members) wind[l] += dir;
  *left = Inside(wind);
  return absl::OkStatus();
}

// PassThrough classifies every loop that meets nothing and emits it as drawn.
absl::Status Resolver::PassThrough() {
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    const InputLoop& l = loops_[li];
    if (l.duplicate || l.touched) continue;
    const Feature& f = features_[l.begin];
    bool left = false, right = false;
    if (absl::Status s = Classify(PointAt(f, 0.5), DerivativeAt(f, 0.5), {{li, 1}}, &left, &right);
        !s.ok()) {
      return s;
    }
    if (left == right) {
      notes_.push_back({PointAt(f, 0.0),
                        {Source(li)},
                        absl::StrCat("loop ", Source(li), " has the region ",
                                     left ? "on both sides" : "on neither side",
                                     " (by the fill rules) and was dropped")});
      continue;
    }
    OutLoop o;
    o.loop = l.in->loop;
    for (size_t s = 0; s < o.loop.segments.size(); ++s) {
      o.origins.push_back({l.in->source, static_cast<uint32_t>(s)});
    }
    o.boundary = (l.area > 0.0) == left;
    o.key = {l.begin, 0.0};
    o.loops.insert(li);
    Finish(&o);
    out_.push_back(std::move(o));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// Arrangement.

absl::Status Resolver::Arrange() {
  // Vertices: every feature's ends (joints united), every contact's two
  // points (united), and any two closer than the tolerance.
  std::vector<uint32_t> start_id(features_.size(), 0), end_id(features_.size(), 0);
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    const InputLoop& l = loops_[li];
    if (l.duplicate || !l.touched) continue;
    for (uint32_t f = l.begin; f < l.end; ++f) {
      start_id[f] = AddPoint(StartPoint(features_[f]));
      end_id[f] = AddPoint(EndPoint(features_[f]));
    }
    for (uint32_t f = l.begin; f < l.end; ++f) Unite(end_id[f], start_id[Next(f)]);
  }
  std::vector<std::vector<std::pair<double, uint32_t>>> splits(features_.size());
  std::vector<std::pair<uint32_t, uint32_t>> hit_points;
  for (const Hit& h : hits_) {
    const uint32_t a = AddPoint(PointAt(features_[h.f], h.tf));
    const uint32_t b = AddPoint(PointAt(features_[h.g], h.tg));
    Unite(a, b);
    splits[h.f].push_back({h.tf, a});
    splits[h.g].push_back({h.tg, b});
    hit_points.push_back({a, b});
  }
  {
    std::unordered_map<int64_t, std::vector<uint32_t>> grid;
    auto key = [&](int64_t x, int64_t y) {
      return static_cast<int64_t>(static_cast<uint64_t>(x) * 73856093u ^
                                  static_cast<uint64_t>(y) * 19349663u);
    };
    for (uint32_t p = 0; p < points_.size(); ++p) {
      const int64_t x = static_cast<int64_t>(std::floor(points_[p].x / tol_));
      const int64_t y = static_cast<int64_t>(std::floor(points_[p].y / tol_));
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dx = -1; dx <= 1; ++dx) {
          auto it = grid.find(key(x + dx, y + dy));
          if (it == grid.end()) continue;
          for (uint32_t o : it->second) {
            if (Distance(points_[o], points_[p]) < tol_) Unite(o, p);
          }
        }
      }
      grid[key(x, y)].push_back(p);
    }
  }
  // Pieces.
  for (uint32_t li = 0; li < loops_.size(); ++li) {
    const InputLoop& l = loops_[li];
    if (l.duplicate || !l.touched) continue;
    for (uint32_t f = l.begin; f < l.end; ++f) {
      std::vector<std::pair<double, uint32_t>>& s = splits[f];
      s.push_back({0.0, start_id[f]});
      s.push_back({1.0, end_id[f]});
      std::sort(s.begin(), s.end());
      size_t i = 0;
      while (i + 1 < s.size()) {
        // The piece from s[i] to the next split point of another vertex, or
        // to the end; pieces within one vertex's reach are dropped.
        size_t j = i + 1;
        while (j + 1 < s.size() && Find(s[j].second) == Find(s[i].second)) {
          // Pass over split points of the same vertex unless the curve leaves
          // it in between (a full circle comes back to its start).
          const Vec2 m = PointAt(features_[f], 0.5 * (s[i].first + s[j].first));
          if (Distance(m, points_[Find(s[i].second)]) >= tol_) break;
          ++j;
        }
        const uint32_t u = Find(s[i].second), v = Find(s[j].second);
        const double t0 = s[i].first, t1 = s[j].first;
        const Vec2 m = PointAt(features_[f], 0.5 * (t0 + t1));
        if (t1 > t0 && (u != v || Distance(m, points_[u]) >= tol_)) {
          pieces_.push_back({f, t0, t1, u, v});
        }
        i = j;
      }
    }
  }
  // Coincident groups.
  const size_t np = pieces_.size();
  std::vector<uint32_t> group(np);
  std::iota(group.begin(), group.end(), 0u);
  std::vector<int> dir(np, 1);
  {
    std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> by_ends;
    for (uint32_t p = 0; p < np; ++p) {
      by_ends[{std::min(pieces_[p].u, pieces_[p].v), std::max(pieces_[p].u, pieces_[p].v)}]
          .push_back(p);
    }
    auto along = [&](uint32_t a, uint32_t b, int* d) {
      // Whether piece a stays within the tolerance of piece b; *d: +1 along.
      const Piece &pa = pieces_[a], &pb = pieces_[b];
      const Feature &fa = features_[pa.f], &fb = features_[pb.f];
      const double slack = 1e-9;
      for (double w : {0.25, 0.5, 0.75}) {
        const double t = pa.t0 + w * (pa.t1 - pa.t0);
        const CurvePoint cp = ClosestPoint(fb, PointAt(fa, t));
        if (!(cp.distance < tol_) || cp.parameter < pb.t0 - slack || cp.parameter > pb.t1 + slack) {
          return false;
        }
        if (w == 0.5) *d = Dot(TangentAt(fa, t), TangentAt(fb, cp.parameter)) > 0.0 ? 1 : -1;
      }
      return true;
    };
    std::set<std::pair<uint32_t, uint32_t>> noted;
    for (auto& [ends, list] : by_ends) {
      if (list.size() < 2) continue;
      if (list.size() > 4096) {
        return absl::InvalidArgumentError(absl::StrCat(
            "more than 4096 pieces of the drawing join ", Pt(points_[ends.first], tol_), " and ",
            Pt(points_[ends.second], tol_), " (the limit)"));
      }
      for (size_t i = 0; i < list.size(); ++i) {
        const uint32_t a = list[i];
        if (group[a] != a) continue;
        for (size_t k = i + 1; k < list.size(); ++k) {
          const uint32_t b = list[k];
          int d1 = 1, d2 = 1;
          if (group[b] != b || !along(b, a, &d1) || !along(a, b, &d2)) continue;
          group[b] = a;
          dir[b] = d1;
          const uint32_t la = loop_of_[pieces_[a].f], lb = loop_of_[pieces_[b].f];
          if (la != lb && noted.insert({std::min(la, lb), std::max(la, lb)}).second) {
            notes_.push_back(
                {PointAt(features_[pieces_[b].f], 0.5 * (pieces_[b].t0 + pieces_[b].t1)),
                 {Source(la), Source(lb)},
                 absl::StrCat("loops ", Source(la), " and ", Source(lb), " run together from ",
                              Pt(points_[pieces_[a].u], tol_), " to ",
                              Pt(points_[pieces_[a].v], tol_),
                              "; the shared stretch was classified once")});
          }
        }
      }
    }
  }
  // Notes on contacts: one per pair of loops.
  {
    std::map<std::pair<uint32_t, uint32_t>, std::set<uint32_t>> met;
    for (size_t i = 0; i < hits_.size(); ++i) {
      const uint32_t la = loop_of_[hits_[i].f], lb = loop_of_[hits_[i].g];
      met[{std::min(la, lb), std::max(la, lb)}].insert(Find(hit_points[i].first));
    }
    for (const auto& [pair, vertices] : met) {
      const auto [la, lb] = pair;
      const Vec2 where = points_[*vertices.begin()];
      const std::string rest =
          vertices.size() > 1 ? absl::StrCat(" and ", vertices.size() - 1, " more points") : "";
      std::string rule;
      if (loops_[la].group != loops_[lb].group) {
        rule = across_groups_ == FillRule::kEvenOdd
                   ? "resolved by the even-odd rule between elements"
                   : "their groups were united";
      } else {
        rule = absl::StrCat(
            "resolved by the ",
            groups_[loops_[la].group].rule == FillRule::kEvenOdd ? "even-odd" : "non-zero",
            " rule");
      }
      if (la == lb) {
        notes_.push_back({where,
                          {Source(la)},
                          absl::StrCat("loop ", Source(la), " crosses or touches itself at ",
                                       Pt(where, tol_), rest, "; it was cut there and ", rule)});
      } else {
        notes_.push_back(
            {where,
             {Source(la), Source(lb)},
             absl::StrCat("loops ", Source(la), " and ", Source(lb), " cross or touch at ",
                          Pt(where, tol_), rest, "; they were cut there and ", rule)});
      }
    }
  }
  // Classification of each group.
  std::vector<std::vector<std::pair<uint32_t, int>>> members(np);
  for (uint32_t p = 0; p < np; ++p) members[group[p]].push_back({loop_of_[pieces_[p].f], dir[p]});
  std::vector<Directed> kept;
  for (uint32_t p = 0; p < np; ++p) {
    if (group[p] != p) continue;
    const Piece& pc = pieces_[p];
    const Feature& f = features_[pc.f];
    const double tm = 0.5 * (pc.t0 + pc.t1);
    bool left = false, right = false;
    if (absl::Status s = Classify(PointAt(f, tm), DerivativeAt(f, tm), members[p], &left, &right);
        !s.ok()) {
      return s;
    }
    if (left == right) continue;
    Directed d;
    d.piece = p;
    d.forward = left;
    const double sg = d.forward ? 1.0 : -1.0;
    d.from = d.forward ? pc.u : pc.v;
    d.to = d.forward ? pc.v : pc.u;
    const double ts = d.forward ? pc.t0 : pc.t1, te = d.forward ? pc.t1 : pc.t0;
    d.start_tangent = TangentAt(f, ts) * sg;
    d.end_tangent = TangentAt(f, te) * sg;
    d.start_curvature = Curvature(f, ts) * sg;
    d.end_curvature = Curvature(f, te) * sg;
    kept.push_back(d);
  }
  return Chain(kept);
}

absl::Status Resolver::Chain(const std::vector<Directed>& kept) {
  std::unordered_map<uint32_t, std::vector<uint32_t>> outgoing;
  for (uint32_t k = 0; k < kept.size(); ++k) outgoing[kept[k].from].push_back(k);
  std::vector<uint8_t> used(kept.size(), 0);
  // Choose returns the out piece at the end of `in` that is first clockwise
  // from the reversed incoming tangent (see the file comment), among all or
  // only unused ones.
  auto choose = [&](const Directed& in, bool unused_only) -> int64_t {
    const Vec2 ref = -in.end_tangent;
    const double ref_curvature = -in.end_curvature;
    int64_t best = -1;
    double best_angle = 0.0, best_curvature = 0.0;
    for (uint32_t k : outgoing[in.to]) {
      if (unused_only && used[k]) continue;
      const Directed& o = kept[k];
      double a = std::atan2(Cross(o.start_tangent, ref), Dot(ref, o.start_tangent));
      if (a < 0.0) a += kTwoPi;
      if (a < 1e-9 || a > kTwoPi - 1e-9) a = o.start_curvature < ref_curvature ? 0.0 : kTwoPi;
      const bool better = best < 0 || a < best_angle - 1e-9 ||
                          (a <= best_angle + 1e-9 && o.start_curvature > best_curvature);
      if (better) {
        best = k;
        best_angle = a;
        best_curvature = o.start_curvature;
      }
    }
    return best;
  };
  for (uint32_t k0 = 0; k0 < kept.size(); ++k0) {
    if (used[k0]) continue;
    std::vector<Directed> loop;
    uint32_t k = k0;
    for (size_t steps = 0;; ++steps) {
      used[k] = 1;
      loop.push_back(kept[k]);
      int64_t next = choose(kept[k], false);
      if (next == k0) break;
      if (next >= 0 && used[next]) next = choose(kept[k], true);
      if (next < 0 || steps > kept.size()) {
        if (kept[k].to == kept[k0].from) break;
        const Vec2 at = points_[kept[k].to];
        return absl::InvalidArgumentError(
            absl::StrCat("the region's outline cannot be closed at ", Pt(at, tol_), " (",
                         SourceList({Source(loop_of_[pieces_[kept[k].piece].f])}),
                         "): the curves there are too close to resolve at tolerance ", tol_));
      }
      k = static_cast<uint32_t>(next);
    }
    OutLoop o = Emit(loop);
    out_.push_back(std::move(o));
  }
  return absl::OkStatus();
}

// Entry is a stretch of one feature in a result loop: from ts to te.
struct Entry {
  uint32_t f = 0;
  double ts = 0.0, te = 1.0;
  uint32_t from = 0, to = 0;
};

OutLoop Resolver::Emit(const std::vector<Directed>& edges) {
  OutLoop o;
  std::vector<Entry> entries;
  for (const Directed& d : edges) {
    const Piece& p = pieces_[d.piece];
    entries.push_back({p.f, d.forward ? p.t0 : p.t1, d.forward ? p.t1 : p.t0, d.from, d.to});
    o.vertices.push_back(d.from);
    o.loops.insert(loop_of_[p.f]);
  }
  auto joins = [&](const Entry& a, const Entry& b) { return a.f == b.f && a.te == b.ts; };
  auto starts_segment = [&](const Entry& e) {
    const Feature& f = features_[e.f];
    const InputLoop& l = loops_[loop_of_[e.f]];
    if (e.ts < e.te) {
      return e.ts == 0.0 && (e.f == l.begin || features_[e.f - 1].segment_index != f.segment_index);
    }
    return e.ts == 1.0 && (e.f + 1 == l.end || features_[e.f + 1].segment_index != f.segment_index);
  };
  // Start where a stretch of the loop begins (preferably a whole segment's
  // start), so that runs of one feature or segment are contiguous.
  const size_t n = entries.size();
  size_t start = n;
  for (size_t i = 0; i < n && start == n; ++i) {
    if (!joins(entries[(i + n - 1) % n], entries[i]) && starts_segment(entries[i])) start = i;
  }
  for (size_t i = 0; i < n && start == n; ++i) {
    if (!joins(entries[(i + n - 1) % n], entries[i])) start = i;
  }
  if (start == n) {
    for (size_t i = 0; i < n && start == n; ++i) {
      if (entries[i].ts == 0.0 || entries[i].ts == 1.0) start = i;
    }
  }
  if (start == n) start = 0;
  std::rotate(entries.begin(), entries.begin() + static_cast<std::ptrdiff_t>(start), entries.end());
  std::vector<Entry> merged;
  for (const Entry& e : entries) {
    if (!merged.empty() && joins(merged.back(), e)) {
      merged.back().te = e.te;
      merged.back().to = e.to;
    } else {
      merged.push_back(e);
    }
  }
  o.key = {std::numeric_limits<uint32_t>::max(), 0.0};
  for (const Entry& e : merged) {
    o.key = std::min(o.key, std::make_pair(e.f, std::min(e.ts, e.te)));
  }
  for (size_t i = 0; i < merged.size();) {
    const Entry& e = merged[i];
    const Feature& f = features_[e.f];
    const uint32_t li = loop_of_[e.f];
    const InputLoop& l = loops_[li];
    const Segment& seg = l.in->loop.segments[f.segment_index];
    const SegmentOrigin origin{l.in->source, f.segment_index};
    // A whole segment, in order or reversed?
    uint32_t first = e.f, last = e.f;
    while (first > l.begin && features_[first - 1].segment_index == f.segment_index) --first;
    while (last + 1 < l.end && features_[last + 1].segment_index == f.segment_index) ++last;
    const size_t count = last - first + 1;
    bool whole = i + count <= merged.size();
    const bool forward = e.ts < e.te;
    for (size_t k = 0; whole && k < count; ++k) {
      const Entry& x = merged[i + k];
      const uint32_t want =
          forward ? first + static_cast<uint32_t>(k) : last - static_cast<uint32_t>(k);
      whole =
          x.f == want && (forward ? (x.ts == 0.0 && x.te == 1.0) : (x.ts == 1.0 && x.te == 0.0));
    }
    if (whole) {
      o.loop.segments.push_back(forward ? seg : Reversed(seg));
      o.origins.push_back(origin);
      i += count;
      continue;
    }
    // A piece of one feature.
    const double lo = std::min(e.ts, e.te), hi = std::max(e.ts, e.te);
    switch (f.kind) {
      case FeatureKind::kLine:
        o.loop.segments.push_back(Line{points_[e.from], points_[e.to]});
        break;
      case FeatureKind::kArc:
        o.loop.segments.push_back(Arc{f.center, f.radius, f.start_angle + e.ts * f.sweep_angle,
                                      (e.te - e.ts) * f.sweep_angle});
        break;
      case FeatureKind::kBezier: {
        const HomogeneousBezier h = SubBezier(f, lo, hi);
        bool rational = false;
        for (double w : f.weights) rational = rational || w != 1.0;
        std::vector<Vec2> pts;
        std::vector<double> ws;
        for (int k = 0; k <= h.degree; ++k) {
          pts.push_back(bezier_internal::ControlPoint(h, k));
          ws.push_back(h.w[k]);
        }
        if (!forward) {
          std::reverse(pts.begin(), pts.end());
          std::reverse(ws.begin(), ws.end());
        }
        if (!rational && h.degree == 3) {
          o.loop.segments.push_back(CubicBezier{pts[0], pts[1], pts[2], pts[3]});
        } else {
          Nurbs nb;
          nb.degree = h.degree;
          nb.knots.assign(static_cast<size_t>(h.degree) + 1, 0.0);
          nb.knots.resize(2 * (static_cast<size_t>(h.degree) + 1), 1.0);
          nb.control_points = std::move(pts);
          if (rational) nb.weights = std::move(ws);
          o.loop.segments.push_back(std::move(nb));
        }
        break;
      }
    }
    o.origins.push_back(origin);
    ++i;
  }
  Finish(&o);
  o.boundary = o.signed_area > 0.0;  // the region is on the left
  return o;
}

// Finish decomposes a result loop and measures its signed area and box.
void Resolver::Finish(OutLoop* o) {
  o->features.clear();
  for (size_t s = 0; s < o->loop.segments.size(); ++s) {
    for (Feature& f : Decompose(o->loop.segments[s], static_cast<uint32_t>(s))) {
      o->features.push_back(std::move(f));
    }
  }
  o->signed_area = 0.0;
  o->box = Box();
  if (o->features.empty()) return;
  const Vec2 origin = StartPoint(o->features[0]);
  for (const Feature& f : o->features) {
    o->signed_area += geometry_internal::AreaIntegral(f, origin);
    o->box.Extend(BoundingBox(f));
  }
  o->area = std::abs(o->signed_area);
}

absl::StatusOr<Region> Resolver::Assemble() {
  Region region;
  std::vector<uint32_t> boundaries, islands;
  for (uint32_t i = 0; i < out_.size(); ++i) (out_[i].boundary ? boundaries : islands).push_back(i);
  std::vector<std::vector<uint32_t>> pocket_islands(out_.size());
  const Vec2 ray = Rotate({1.0, 0.0}, 0.3827);
  for (uint32_t i : islands) {
    const OutLoop& is = out_[i];
    const Vec2 q = PointAt(is.features[0], 0.5);
    int64_t best = -1;
    for (uint32_t b : boundaries) {
      const OutLoop& bo = out_[b];
      if (!(bo.area > is.area) || !bo.box.Inflated(tol_).Contains(is.box.min) ||
          !bo.box.Inflated(tol_).Contains(is.box.max)) {
        continue;
      }
      if (best >= 0 && !(bo.area < out_[best].area)) continue;
      int w = 0;
      for (const Feature& f : bo.features) {
        ray_work_ += 1;
        AddRayCrossings(f, q, ray, 0.0, &w);
      }
      if (w != 0) best = b;
    }
    if (ray_work_ > kMaxRayWork) {
      return absl::InvalidArgumentError(absl::StrCat("nesting the region's loops takes more than ",
                                                     kMaxRayWork, " curve tests (the limit)"));
    }
    if (best < 0) {
      std::vector<uint32_t> sources;
      for (uint32_t l : is.loops) sources.push_back(Source(l));
      return absl::InvalidArgumentError(absl::StrCat(
          "the region has a hole at ", Pt(q, tol_), " (", SourceList(sources),
          ") that no outline encloses: the curves there are too close to resolve at tolerance ",
          tol_));
    }
    pocket_islands[best].push_back(i);
  }
  auto by_key = [&](uint32_t a, uint32_t b) { return out_[a].key < out_[b].key; };
  std::sort(boundaries.begin(), boundaries.end(), by_key);
  for (uint32_t b : boundaries) {
    std::vector<uint32_t>& isl = pocket_islands[b];
    std::sort(isl.begin(), isl.end(), by_key);
    // A vertex that two loops of the pocket pass (or one passes twice) is a
    // pinch: the pocket's loops would touch.
    std::map<uint32_t, std::vector<uint32_t>> visits;
    std::vector<uint32_t> members = {b};
    members.insert(members.end(), isl.begin(), isl.end());
    for (uint32_t m : members) {
      for (uint32_t v : out_[m].vertices) visits[v].push_back(m);
    }
    for (const auto& [v, who] : visits) {
      if (who.size() < 2) continue;
      std::set<uint32_t> sources;
      for (uint32_t m : who) {
        for (uint32_t l : out_[m].loops) sources.insert(Source(l));
      }
      return absl::InvalidArgumentError(absl::StrCat(
          "the region pinches to a point at ", Pt(points_[v], tol_), " (",
          SourceList(std::vector<uint32_t>(sources.begin(), sources.end())),
          "): an outline or hole would touch another (or itself) there, which no valid pocket "
          "can represent; move the loops apart or overlap them by more than the tolerance ",
          tol_));
    }
    RegionPocket rp;
    rp.pocket.boundary = out_[b].loop;
    rp.origins.push_back(out_[b].origins);
    for (uint32_t i : isl) {
      rp.pocket.islands.push_back(out_[i].loop);
      rp.origins.push_back(out_[i].origins);
    }
    const std::vector<PocketDefect> defects = CheckPocket(rp.pocket, tol_);
    if (!defects.empty()) {
      const PocketDefect& d = defects[0];
      const OutLoop& ol = d.loop >= 1 && static_cast<size_t>(d.loop) <= isl.size()
                              ? out_[isl[static_cast<size_t>(d.loop) - 1]]
                              : out_[b];
      Vec2 where = ol.features.empty() ? Vec2{} : StartPoint(ol.features[0]);
      if (d.segment >= 0 && static_cast<size_t>(d.segment) < ol.loop.segments.size()) {
        where = StartPoint(ol.loop.segments[static_cast<size_t>(d.segment)]);
      }
      std::set<uint32_t> sources;
      for (uint32_t m : members) {
        for (uint32_t l : out_[m].loops) sources.insert(Source(l));
      }
      return absl::InvalidArgumentError(
          absl::StrCat("the region near ", Pt(where, tol_), " (",
                       SourceList(std::vector<uint32_t>(sources.begin(), sources.end())),
                       ") does not form a valid pocket at tolerance ", tol_, ": ", d.message));
    }
    region.pockets.push_back(std::move(rp));
  }
  if (region.pockets.empty()) {
    std::vector<uint32_t> sources;
    for (const InputLoop& l : loops_) sources.push_back(l.in->source);
    region.notes.push_back({loops_.empty() ? Vec2{} : StartPoint(features_[loops_[0].begin]),
                            sources,
                            "the drawing encloses nothing: every loop cancels under its fill "
                            "rule, so there is no pocket"});
  }
  region.notes.insert(region.notes.begin(), notes_.begin(), notes_.end());
  return region;
}

absl::StatusOr<Region> Resolver::Run() {
  if (absl::Status s = Load(); !s.ok()) return s;
  DropDuplicates();
  if (absl::Status s = FindContacts(); !s.ok()) return s;
  if (absl::Status s = PassThrough(); !s.ok()) return s;
  if (absl::Status s = Arrange(); !s.ok()) return s;
  return Assemble();
}

}  // namespace

absl::StatusOr<Region> ResolveRegion(const std::vector<LoopGroup>& groups, double tolerance,
                                     FillRule across_groups) {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the tolerance must be positive and finite (got ", tolerance, ")"));
  }
  Resolver resolver(groups, tolerance, across_groups);
  return resolver.Run();
}

}  // namespace pocketing
