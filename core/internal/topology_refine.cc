// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The math is docs/design/certified_topology.md, "Level topology"; comments
// here say only which step each part is.

#include "core/internal/topology_refine.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

namespace pocketing::internal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr char kDegenerate[] = "the level meets a square's corner";
// kConeMargin: a leaf's directions must fit in an open half-plane with this
// much to spare (radians): phi then grows along e at least sin(margin/2) ~
// 0.05 per unit, so the pairing of crossings never rests on rounding.
constexpr double kConeMargin = 0.1;

// A crossing of the level with a leaf's edge, shared by the leaves on either
// side of it.
struct Crossing {
  Vec2 point;
  int64_t next = -1;  // the crossing the loop goes to from here
  int64_t prev = -1;
  std::vector<Vec2> inner;  // points of the level on the way to `next`
};

// A crossing found on one leaf's edge, before matching.
struct EdgeCrossing {
  Vec2 point;
  Vec2 inward;  // the leaf's inward normal at the edge
  Vec2 into_a;  // along the edge, towards the side where phi >= L
};

class Refiner {
 public:
  Refiner(const Boundary& boundary, const Box& box, double h, double level,
          const RefineLimits& limits, Vec2 shift)
      : b_(boundary), features_(boundary.features()), h_(h), level_(level), limits_(limits) {
    const Box& bounds = boundary.bounds();
    scale_ = std::max({1.0, bounds.width(), bounds.height(), std::abs(level)});
    tiny_ = 1e-12 * scale_;
    match_ = 1e-10 * scale_;
    // The root square: side h·2^k covering the box, its corner moved by
    // `shift` (< h) off the grid's nodes, where a level through a node (a
    // round number) would meet a square's corner.
    origin_ = box.min - shift;
    root_ = h;
    const double extent = std::max(box.width(), box.height()) + h;
    for (int k = 0; k < 64 && root_ < extent; ++k) root_ *= 2.0;
    // The finest level D: side root/2^D just below min_cell and at most h
    // (cells are never split below it), capped so that integer corners stay
    // exact in a double.
    depth_ = 0;
    while (depth_ < 50 && (std::ldexp(root_, -depth_) >= std::max(limits.min_cell, tiny_) ||
                           std::ldexp(root_, -depth_) > h)) {
      ++depth_;
    }
    unit_ = std::ldexp(root_, -depth_);
  }

  RefineResult Run() {
    RefineResult result;
    struct Cell {
      int64_t i, j;  // lower-left corner, in units of the finest level
      int depth;
    };
    std::vector<Cell> stack = {{0, 0, 0}};
    const double sqrt_half = std::sqrt(0.5);
    while (!stack.empty()) {
      const Cell cell = stack.back();
      stack.pop_back();
      if (++result.cells > limits_.max_cells || measurements_ > limits_.max_measurements) {
        return Fail(result,
                    absl::StrCat("the refinement would exceed its work bound (", limits_.max_cells,
                                 " squares, ", limits_.max_measurements, " feature distances)"));
      }
      const int64_t span = int64_t{1} << (depth_ - cell.depth);
      const Vec2 lo = At(cell.i, cell.j), hi = At(cell.i + span, cell.j + span);
      const double side = hi.x - lo.x;
      const double r = side * sqrt_half;
      const Vec2 c = (lo + hi) * 0.5;
      const double phi_c = b_.SignedDistance(c);
      // Lipschitz: no point of the level in the closed square.
      if (!(std::abs(phi_c - level_) <= r + tiny_)) continue;
      bool certified = false;
      if (side <= h_ * (1.0 + 1e-12)) {
        const Leaf leaf = Classify(lo, hi, c, phi_c, r);
        if (leaf.ok) {
          if (!Crossings(lo, hi, leaf)) {
            return Fail(result, absl::StrCat(kDegenerate, " (or two crossings lie within ", tiny_,
                                             ") near (", c.x, ", ", c.y, ")"));
          }
          certified = true;
        } else if (leaf.spline) {
          // No generators for a spline's directions: splitting cannot help.
          return Fail(result, absl::StrCat("a spline is near the level at (", c.x, ", ", c.y,
                                           "), and spline offsets have no certificate yet"));
        } else if (cell.depth >= depth_) {
          return Fail(result, absl::StrCat("a feature of the level below the tolerance (",
                                           limits_.min_cell, ") near (", c.x, ", ", c.y,
                                           "): a pinch, peak or ridge of the distance"));
        }
      }
      if (certified) continue;
      if (cell.depth >= depth_) {
        return Fail(result, absl::StrCat("a square below the tolerance near (", c.x, ", ", c.y,
                                         ") still larger than h"));
      }
      const int64_t half = span / 2;
      for (int k = 0; k < 4; ++k) {
        stack.push_back({cell.i + (k & 1) * half, cell.j + (k >> 1) * half, cell.depth + 1});
      }
    }
    result.leaves = leaves_;
    if (!Assemble(result)) return result;
    result.certified = true;
    result.measurements = measurements_;
    return result;
  }

 private:
  // Leaf is what Classify finds out about a square.
  struct Leaf {
    bool ok = false;
    bool spline = false;
    Vec2 e;                          // phi increases strictly along e in the square
    std::vector<uint32_t> features;  // every feature that is nearest somewhere in it
  };

  Vec2 At(int64_t i, int64_t j) const {
    return {origin_.x + static_cast<double>(i) * unit_, origin_.y + static_cast<double>(j) * unit_};
  }

  RefineResult Fail(RefineResult& result, std::string note) {
    result.certified = false;
    result.note = std::move(note);
    result.loops.clear();
    result.measurements = measurements_;
    return result;
  }

  // AddCone adds the directions from an end p to the square's points (the
  // convex cone of the corner directions; false when p is in the square).
  // An end farther than `reach` from the centre c is nobody's nearest point
  // in the square, and adds nothing.
  static bool AddCone(Vec2 p, const Vec2 corners[4], const Box& box, Vec2 c, double reach,
                      std::vector<double>* angles) {
    if (Distance(p, c) > reach) return true;
    if (box.Inflated(1e-12 * std::max(1.0, box.width())).Contains(p)) return false;
    for (int k = 0; k < 4; ++k) {
      const Vec2 d = corners[k] - p;
      angles->push_back(std::atan2(d.y, d.x));
    }
    return true;
  }

  // Classify decides whether the square [lo, hi] is a leaf (design doc,
  // "Leaves"): the candidate features (every feature that is nearest to some
  // point of it) and the cone of gradient directions they can give.
  Leaf Classify(Vec2 lo, Vec2 hi, Vec2 c, double phi_c, double r) {
    Leaf leaf;
    if (!(phi_c - r > 0.0)) return leaf;  // the square may leave the region
    const double reach = phi_c + 2.0 * r + tiny_;
    measurements_ += features_.size();
    for (uint32_t f = 0; f < features_.size(); ++f) {
      if (ClosestPoint(features_[f], c).distance <= reach) leaf.features.push_back(f);
    }
    const Box box{lo, hi};
    const Vec2 corners[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
    std::vector<double> angles;
    for (uint32_t f : leaf.features) {
      const Feature& feature = features_[f];
      if (feature.kind == FeatureKind::kBezier) {
        leaf.spline = true;
        return leaf;
      }
      if (feature.kind == FeatureKind::kLine) {
        const Vec2 dir = feature.b - feature.a;
        const double len2 = SquaredNorm(dir);
        double tmin = 0.0, tmax = 0.0;
        bool left = false, right = false;
        if (len2 > 0.0) {
          tmin = std::numeric_limits<double>::infinity();
          tmax = -tmin;
          for (const Vec2& q : corners) {
            const double t = Dot(q - feature.a, dir) / len2;
            tmin = std::min(tmin, t);
            tmax = std::max(tmax, t);
            const double side = Cross(dir, q - feature.a);
            left |= side > 0.0;
            right |= side < 0.0;
          }
        }
        if (len2 > 0.0 && tmax > 0.0 && tmin < 1.0) {
          const Vec2 n = LeftNormal(dir);
          if (left) angles.push_back(std::atan2(n.y, n.x));
          if (right) angles.push_back(std::atan2(-n.y, -n.x));
        }
        if (tmin <= 0.0 && !AddCone(feature.a, corners, box, c, reach, &angles)) return leaf;
        if (tmax >= 1.0 && !AddCone(feature.b, corners, box, c, reach, &angles)) return leaf;
        continue;
      }
      // An arc: radial directions where the angle is within its span, the
      // cones of its ends elsewhere.
      const Vec2 z = feature.center;
      if (box.Inflated(tiny_).Contains(z)) return leaf;
      const double dmin = DistanceToBox(z, box);
      double dmax = 0.0;
      for (const Vec2& q : corners) dmax = std::max(dmax, Distance(q, z));
      // The square's angular range about z (< pi: z is outside it), from
      // the arc's start in its own direction: [umin, umax], or through 0
      // when it wraps.
      const double sweep = std::abs(feature.sweep_angle);
      bool radial = true, ends = false;
      if (sweep < 2.0 * kPi * (1.0 - 1e-12)) {
        const double sign = feature.sweep_angle >= 0.0 ? 1.0 : -1.0;
        double umin = std::numeric_limits<double>::infinity(), umax = -umin;
        for (const Vec2& q : corners) {
          double u = sign * (std::atan2(q.y - z.y, q.x - z.x) - feature.start_angle);
          u = std::fmod(u, 2.0 * kPi);
          if (u < 0.0) u += 2.0 * kPi;
          umin = std::min(umin, u);
          umax = std::max(umax, u);
        }
        const bool wraps = umax - umin >= kPi;
        radial = wraps || umin <= sweep + 1e-9;  // some point's foot may be inside
        ends = !(!wraps && umin > 1e-9 && umax < sweep - 1e-9);
      }
      if (radial) {
        const bool outside = dmax > feature.radius, inside = dmin < feature.radius;
        for (const Vec2& q : corners) {
          const Vec2 d = q - z;
          if (outside) angles.push_back(std::atan2(d.y, d.x));
          if (inside) angles.push_back(std::atan2(-d.y, -d.x));
        }
      }
      if (ends && (!AddCone(PointAt(feature, 0.0), corners, box, c, reach, &angles) ||
                   !AddCone(PointAt(feature, 1.0), corners, box, c, reach, &angles))) {
        return leaf;
      }
    }
    if (angles.empty()) return leaf;
    // The cone is the circle less its largest gap between directions; it
    // must be narrower than pi (by a margin) for an open half-plane.
    std::sort(angles.begin(), angles.end());
    double gap = angles.front() + 2.0 * kPi - angles.back();
    double start = angles.front();
    for (size_t k = 1; k < angles.size(); ++k) {
      if (angles[k] - angles[k - 1] > gap) {
        gap = angles[k] - angles[k - 1];
        start = angles[k];
      }
    }
    const double width = 2.0 * kPi - gap;
    if (!(width < kPi - kConeMargin)) return leaf;
    const double axis = start + 0.5 * width;
    leaf.e = {std::cos(axis), std::sin(axis)};
    leaf.ok = true;
    return leaf;
  }

  // phi at x from the leaf's candidates (exact in the leaf).
  double Phi(const Leaf& leaf, Vec2 x) {
    measurements_ += leaf.features.size();
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t f : leaf.features) best = std::min(best, ClosestPoint(features_[f], x).distance);
    return best;
  }

  // Where the axis-parallel line {coordinate `axis` = w} meets the circle
  // about z of radius rho, as values of the other coordinate.
  static void CircleBreaks(Vec2 z, double rho, int axis, double w, std::vector<double>* out) {
    const double d = axis == 1 ? w - z.y : w - z.x;
    const double disc = rho * rho - d * d;
    if (!(disc >= 0.0)) return;
    const double s = std::sqrt(disc), m = axis == 1 ? z.x : z.y;
    out->push_back(m - s);
    out->push_back(m + s);
  }

  // Where the line {coordinate `axis` = w} meets segment p -> q.
  static void SegmentBreak(Vec2 p, Vec2 q, int axis, double w, std::vector<double>* out) {
    const double pa = axis == 1 ? p.y : p.x, qa = axis == 1 ? q.y : q.x;
    if (pa == qa) return;
    const double t = (w - pa) / (qa - pa);
    if (!(t >= -1e-12 && t <= 1.0 + 1e-12)) return;
    out->push_back(axis == 1 ? p.x + t * (q.x - p.x) : p.y + t * (q.y - p.y));
  }

  // Crossings finds the level's crossings with the leaf's four edges (they
  // lie on the candidates' offset lines and circles: every change of the
  // side of L along an edge is at one of those breaks), pairs them across
  // e, and records the pieces. False when two crossings are too close to
  // tell apart.
  bool Crossings(Vec2 lo, Vec2 hi, const Leaf& leaf) {
    // Edges counter-clockwise: bottom, right, top, left; each a fixed
    // coordinate (axis 1: y, axis 0: x) and a range of the other.
    struct Edge {
      int axis;
      double w, v0, v1;
      Vec2 inward;
    };
    const Edge edges[4] = {{1, lo.y, lo.x, hi.x, {0.0, 1.0}},
                           {0, hi.x, lo.y, hi.y, {-1.0, 0.0}},
                           {1, hi.y, lo.x, hi.x, {0.0, -1.0}},
                           {0, lo.x, lo.y, hi.y, {1.0, 0.0}}};
    std::vector<EdgeCrossing> found;
    std::vector<double> breaks;
    for (const Edge& edge : edges) {
      breaks.clear();
      for (uint32_t f : leaf.features) {
        const Feature& feature = features_[f];
        if (feature.kind == FeatureKind::kLine) {
          const Vec2 d = feature.b - feature.a;
          const double len = Norm(d);
          if (len > 0.0) {
            const Vec2 n = LeftNormal(d) * (level_ / len);
            SegmentBreak(feature.a + n, feature.b + n, edge.axis, edge.w, &breaks);
            SegmentBreak(feature.a - n, feature.b - n, edge.axis, edge.w, &breaks);
          }
          CircleBreaks(feature.a, level_, edge.axis, edge.w, &breaks);
          CircleBreaks(feature.b, level_, edge.axis, edge.w, &breaks);
        } else {
          CircleBreaks(feature.center, feature.radius + level_, edge.axis, edge.w, &breaks);
          CircleBreaks(feature.center, std::abs(feature.radius - level_), edge.axis, edge.w,
                       &breaks);
          CircleBreaks(PointAt(feature, 0.0), level_, edge.axis, edge.w, &breaks);
          CircleBreaks(PointAt(feature, 1.0), level_, edge.axis, edge.w, &breaks);
        }
      }
      std::erase_if(breaks, [&](double v) { return !(v > edge.v0 && v < edge.v1); });
      std::sort(breaks.begin(), breaks.end());
      auto point = [&](double v) -> Vec2 {
        return edge.axis == 1 ? Vec2{v, edge.w} : Vec2{edge.w, v};
      };
      // The side of L at the edge's start and on each piece between breaks.
      bool above = Phi(leaf, point(edge.v0)) >= level_;
      double last = edge.v0;
      for (size_t k = 0; k <= breaks.size(); ++k) {
        const double next = k < breaks.size() ? breaks[k] : edge.v1;
        if (next - last <= tiny_) {
          // A piece too short to test: the sides on either end must agree.
          continue;
        }
        const bool piece = Phi(leaf, point(0.5 * (last + next))) >= level_;
        if (piece != above) {
          if (last == edge.v0) return false;  // a crossing at a corner
          const Vec2 along = edge.axis == 1 ? Vec2{1.0, 0.0} : Vec2{0.0, 1.0};
          found.push_back({point(last), edge.inward, piece ? along : along * -1.0});
          above = piece;
        }
        last = next;
      }
      if ((Phi(leaf, point(edge.v1)) >= level_) != above) return false;
    }
    if (found.empty()) return true;
    if (found.size() % 2 != 0) return false;
    // Pieces are graphs over the line across e: pair the crossings in order
    // along it.
    const Vec2 across = LeftNormal(leaf.e);
    std::sort(found.begin(), found.end(), [&](const EdgeCrossing& a, const EdgeCrossing& b) {
      return Dot(a.point, across) < Dot(b.point, across);
    });
    for (size_t k = 0; k + 1 < found.size(); k += 2) {
      if (k + 2 < found.size() &&
          Dot(found[k + 2].point, across) - Dot(found[k + 1].point, across) <= tiny_) {
        return false;
      }
      const EdgeCrossing& a = found[k];
      const EdgeCrossing& b = found[k + 1];
      // The piece leaves a into the leaf (along a.inward) with phi >= L on
      // its left, and enters b from inside.
      const bool from_a = Cross(a.inward, a.into_a) > 0.0;
      const bool into_b = Cross(b.inward * -1.0, b.into_a) > 0.0;
      if (from_a != into_b) return false;  // the sides disagree
      const int64_t ia = Intern(a.point), ib = Intern(b.point);
      if (ia == ib) return false;
      const int64_t from = from_a ? ia : ib, to = from_a ? ib : ia;
      if (crossings_[from].next >= 0 || crossings_[to].prev >= 0) return false;
      crossings_[from].next = to;
      crossings_[to].prev = from;
      Follow(lo, hi, leaf, crossings_[from].point, crossings_[to].point, &crossings_[from].inner);
    }
    ++leaves_;
    return true;
  }

  // The level's point in the leaf on the line through m along e (the
  // piece is a graph across e, so that line meets it once; phi increases
  // along it): bisection on the exact phi, to ~1e-15 of the leaf.
  Vec2 OnLevel(Vec2 lo, Vec2 hi, const Leaf& leaf, Vec2 m) {
    // The line m + t·e inside the leaf: t in [t0, t1].
    double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
    for (int axis = 0; axis < 2; ++axis) {
      const double e = axis == 0 ? leaf.e.x : leaf.e.y;
      const double x = axis == 0 ? m.x : m.y;
      const double a = axis == 0 ? lo.x : lo.y, b = axis == 0 ? hi.x : hi.y;
      if (std::abs(e) < 1e-300) continue;
      const double u = (a - x) / e, v = (b - x) / e;
      t0 = std::max(t0, std::min(u, v));
      t1 = std::min(t1, std::max(u, v));
    }
    for (int iter = 0; iter < 64 && t1 - t0 > 1e-15 * (hi.x - lo.x); ++iter) {
      const double t = 0.5 * (t0 + t1);
      (Phi(leaf, m + leaf.e * t) >= level_ ? t1 : t0) = t;
    }
    return m + leaf.e * (0.5 * (t0 + t1));
  }

  // Follow appends the level's points strictly between crossings a and b of
  // one piece, so that no chord is farther than the tolerance from the
  // level at its midpoint (checked after at least 2 halvings; at most 12).
  void Follow(Vec2 lo, Vec2 hi, const Leaf& leaf, Vec2 a, Vec2 b, std::vector<Vec2>* out) {
    struct Span {
      Vec2 a, b;
      int depth;
    };
    std::vector<Span> stack = {{a, b, 0}};
    while (!stack.empty()) {
      const Span sp = stack.back();
      stack.pop_back();
      const Vec2 mid = Lerp(sp.a, sp.b, 0.5);
      const Vec2 on = OnLevel(lo, hi, leaf, mid);
      if (sp.depth < 12 && (sp.depth < 2 || Distance(on, mid) > limits_.chord_tolerance)) {
        stack.push_back({on, sp.b, sp.depth + 1});
        stack.push_back({sp.a, on, sp.depth + 1});
        continue;
      }
      if (!(sp.b == b)) out->push_back(sp.b);
    }
  }

  // Intern returns the index of the crossing at p, the same for the two
  // leaves that find it (within match_).
  int64_t Intern(Vec2 p) {
    const int64_t qx = static_cast<int64_t>(std::floor((p.x - origin_.x) / (4.0 * match_)));
    const int64_t qy = static_cast<int64_t>(std::floor((p.y - origin_.y) / (4.0 * match_)));
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dx = -1; dx <= 1; ++dx) {
        auto it = bucket_.find(Key(qx + dx, qy + dy));
        if (it == bucket_.end()) continue;
        for (int64_t id : it->second) {
          if (Distance(crossings_[id].point, p) <= match_) return id;
        }
      }
    }
    const int64_t id = static_cast<int64_t>(crossings_.size());
    crossings_.push_back(Crossing{p, -1, -1, {}});
    bucket_[Key(qx, qy)].push_back(id);
    return id;
  }

  static uint64_t Key(int64_t x, int64_t y) {
    return static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(y);
  }

  // Assemble follows next links into loops; every crossing must have one
  // piece in and one out.
  bool Assemble(RefineResult& result) {
    std::vector<uint8_t> seen(crossings_.size(), 0);
    for (size_t start = 0; start < crossings_.size(); ++start) {
      if (seen[start]) continue;
      RefinedLoop loop;
      int64_t at = static_cast<int64_t>(start);
      for (size_t steps = 0; steps <= crossings_.size(); ++steps) {
        if (at < 0) break;
        if (seen[at]) break;
        seen[at] = 1;
        loop.points.push_back(crossings_[at].point);
        loop.points.insert(loop.points.end(), crossings_[at].inner.begin(),
                           crossings_[at].inner.end());
        at = crossings_[at].next;
      }
      if (at != static_cast<int64_t>(start) || loop.points.size() < 2) {
        Fail(result, absl::StrCat("the refined crossings do not close into loops near (",
                                  crossings_[start].point.x, ", ", crossings_[start].point.y, ")"));
        return false;
      }
      double area = 0.0;
      for (size_t k = 0; k < loop.points.size(); ++k) {
        area += Cross(loop.points[k], loop.points[(k + 1) % loop.points.size()]);
      }
      loop.signed_area = 0.5 * area;
      for (Vec2 p : loop.points) loop.features.push_back(b_.Nearest(p).feature);
      result.loops.push_back(std::move(loop));
    }
    return true;
  }

  const Boundary& b_;
  std::span<const Feature> features_;
  double h_;
  double level_;
  RefineLimits limits_;
  double scale_ = 1.0;
  double tiny_ = 0.0;
  double match_ = 0.0;
  Vec2 origin_;
  double root_ = 0.0;
  int depth_ = 0;
  double unit_ = 0.0;
  uint64_t measurements_ = 0;
  uint32_t leaves_ = 0;
  std::vector<Crossing> crossings_;
  std::unordered_map<uint64_t, std::vector<int64_t>> bucket_;
};

}  // namespace

RefineResult RefineLevel(const Boundary& boundary, const Box& box, double h, double level,
                         const RefineLimits& limits) {
  if (!(h > 0.0) || !(level > 0.0) || box.empty() || !std::isfinite(h)) {
    RefineResult result;
    result.note = "no refinement for this grid or level";
    return result;
  }
  // A level that meets a square's corner exactly (or touches an edge) is
  // tried once more on squares shifted by another fraction of h.
  RefineResult first =
      Refiner(boundary, box, h, level, limits, Vec2{0.3183098861837907, 0.2718281828459045} * h)
          .Run();
  if (first.certified || first.note.rfind(kDegenerate, 0) != 0) return first;
  RefineResult second =
      Refiner(boundary, box, h, level, limits, Vec2{0.5772156649015329, 0.6180339887498949} * h)
          .Run();
  second.cells += first.cells;
  second.measurements += first.measurements;
  return second;
}

}  // namespace pocketing::internal
