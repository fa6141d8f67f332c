// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/exact_offset.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "core/fast_marcher.h"

namespace pocketing {
namespace {

// An element of the boundary whose offset is one smooth piece of a level.
enum class ElementKind : uint8_t {
  kFeature,  // the interior of a feature: its offset
  kJoint,    // the corner joint at the start of `feature`: a circle about it
  kChord,    // no exact piece was found: a straight chord (counted in stats)
};

struct Element {
  ElementKind kind = ElementKind::kFeature;
  uint32_t feature = 0;
  friend bool operator==(const Element&, const Element&) = default;
};

// A point of the output loop: a projected grid vertex (before == after) or a
// break between two pieces.
struct LoopPoint {
  Vec2 point;
  Element before;
  Element after;
  bool is_break = false;
  // Foot parameters on before.feature and after.feature (kFeature elements):
  // they seed the local closest-point searches of the pieces on either side.
  double t_before = 0.0;
  double t_after = 0.0;
};

// ElementDistance is the distance from x to an element and its gradient.
struct ElementDistance {
  double distance = 0.0;
  Vec2 gradient;
  double t = 0.0;
};

double SignedAngle(Vec2 a, Vec2 b) { return std::atan2(Cross(a, b), Dot(a, b)); }

}  // namespace

// Scratch holds the vectors Project fills for every loop; they keep their
// capacity between calls.
struct OffsetProjector::Scratch {
  explicit Scratch(std::pmr::memory_resource* memory) : pts(memory), seq(memory), inner(memory) {}
  std::pmr::vector<LoopPoint> pts;  // the projected grid vertices
  std::pmr::vector<LoopPoint> seq;  // the same with the breaks inserted
  std::pmr::vector<Vec2> inner;     // one piece's points between its breaks
};

OffsetProjector::OffsetProjector(OffsetProjector&&) noexcept = default;
OffsetProjector::~OffsetProjector() = default;

OffsetProjector::OffsetProjector(const Boundary& boundary, double h, double tolerance,
                                 std::pmr::memory_resource* scratch_memory)
    : boundary_(boundary),
      h_(h),
      tolerance_(tolerance),
      scratch_(std::make_unique<Scratch>(scratch_memory)) {
  const Box& box = boundary.bounds();
  scale_ = std::max({1.0, box.width(), box.height()});
  const auto features = boundary.features();
  corner_at_start_.assign(features.size(), 0);
  for (uint32_t f = 0; f < features.size(); ++f) {
    const Vec2 in = TangentAt(features[boundary.PreviousFeature(f)], 1.0);
    const Vec2 out = TangentAt(features[f], 0.0);
    // A joint is a corner when the tangents differ by more than ~1e-9 rad.
    corner_at_start_[f] = std::abs(Cross(in, out)) > 1e-9 || Dot(in, out) < 0.0;
  }
  // An island of lines and arcs that turns one way only, by one full turn,
  // with the region outside it: convex.
  convex_island_.assign(boundary.loop_count(), 0);
  for (LoopId l = 1; l < boundary.loop_count(); ++l) {
    const auto [begin, end] = boundary.LoopFeatures(l);
    double turn = 0.0;
    int sign = 0;
    bool ok = end > begin;
    for (uint32_t f = begin; f < end && ok; ++f) {
      const Feature& feature = features[f];
      if (feature.kind == FeatureKind::kBezier) {
        ok = false;
        break;
      }
      const Vec2 in = TangentAt(features[boundary.PreviousFeature(f)], 1.0);
      const Vec2 out = TangentAt(feature, 0.0);
      const double joint = std::atan2(Cross(in, out), Dot(in, out));
      const double sweep = feature.kind == FeatureKind::kArc ? feature.sweep_angle : 0.0;
      for (const double a : {joint, sweep}) {
        if (std::abs(a) <= 1e-12) continue;
        const int s = a > 0.0 ? 1 : -1;
        if (sign != 0 && s != sign) ok = false;
        sign = s;
        turn += a;
      }
    }
    ok = ok && sign != 0 && std::abs(turn - sign * 2.0 * std::numbers::pi) < 1e-6 &&
         boundary.region_on_left(l) == (sign < 0);
    convex_island_[l] = ok ? 1 : 0;
  }
}

namespace {

// ParamAt returns the marcher's closest-point parameter of `node`, or 0 when
// the marcher keeps none (no Bézier feature: lines and arcs need no seed).
float ParamAt(NodeView<float> node_params, uint32_t node) {
  return node_params.empty() ? 0.0f : node_params[node];
}

// Projection is the state of one Project() call.
class Projection {
 public:
  Projection(const Boundary& boundary, const std::vector<uint8_t>& corner_at_start,
             const std::vector<uint8_t>& convex_island, double level, double h, double tolerance,
             double scale)
      : b_(boundary),
        features_(boundary.features()),
        corner_at_start_(corner_at_start),
        convex_island_(convex_island),
        level_(level),
        h_(h),
        tolerance_(tolerance),
        eps_(1e-9 * scale) {}

  // Projects grid vertex p from the features of its edge's nodes.
  std::optional<LoopPoint> ProjectVertex(Vec2 p, const uint32_t* cand, const float* seeds,
                                         int count) const {
    uint32_t f = kNoFeature;
    CurvePoint foot;
    foot.distance = std::numeric_limits<double>::infinity();
    for (int k = 0; k < count; ++k) {
      if (cand[k] == kNoFeature) continue;
      if (k > 0 && cand[k] == cand[k - 1] && seeds[k] == seeds[k - 1]) continue;  // measured
      const CurvePoint cp = ClosestPointNear(features_[cand[k]], p, seeds[k]);
      if (cp.distance < foot.distance) {
        foot = cp;
        f = cand[k];
      }
    }
    if (f == kNoFeature) return std::nullopt;
    for (int attempt = 0; attempt < 4; ++attempt) {
      const std::optional<LoopPoint> q = OntoOffset(p, f, foot);
      if (!q) return std::nullopt;
      // A foot inside a line or an arc of a convex island: q lies on that
      // point's normal, outside the island, whose nearest point to q is
      // then the foot (the normal cone of a convex set at a smooth point is
      // that ray), so only the other loops can be nearer.
      const LoopId loop = b_.loop_of(f);
      const bool own_is_nearest = convex_island_[loop] && foot.parameter > 0.0 &&
                                  foot.parameter < 1.0 && features_[f].kind != FeatureKind::kBezier;
      const std::optional<BoundaryPoint> nearer =
          own_is_nearest ? b_.NearestWithin(q->point, level_ - eps_, loop)
                         : b_.NearestWithin(q->point, level_ - eps_);
      if (!nearer) return q;
      // A nearer feature: try its offset instead.
      f = nearer->feature;
      foot = ClosestPoint(features_[f], p);
    }
    return std::nullopt;
  }

  // The break point(s) between consecutive points a and b on different
  // elements, appended to `out`. Returns false when none could be found.
  bool Breaks(const LoopPoint& a, const LoopPoint& b, int depth, std::vector<LoopPoint>* out) {
    if (std::optional<LoopPoint> x = TangentialBreak(a, b)) {
      out->push_back(*x);
      return true;
    }
    std::optional<LoopPoint> x = Intersection(a, b);
    if (!x) return false;
    // Two features that meet at a corner are both at the corner's distance
    // all along the circle about it, so the intersection can be a point of
    // that circle: it belongs to the corner's joint, with a tangential break
    // on either side (a and b may lie on a third element's far side).
    for (const bool first : {true, false}) {
      const Element e = first ? x->before : x->after;
      if (e.kind != ElementKind::kFeature) continue;
      const double t = first ? x->t_before : x->t_after;
      const Element joint =
          ElementOf(e.feature, CurvePoint{t, PointAt(features_[e.feature], t), level_});
      if (joint.kind != ElementKind::kJoint || joint == a.after || joint == b.before) continue;
      if (depth >= 3) return false;
      LoopPoint c = *x;
      c.before = c.after = joint;
      c.is_break = false;
      std::vector<LoopPoint> left, right;
      if (!Breaks(a, c, depth + 1, &left) || !Breaks(c, b, depth + 1, &right)) return false;
      out->insert(out->end(), left.begin(), left.end());
      out->push_back(c);
      out->insert(out->end(), right.begin(), right.end());
      return true;
    }
    const std::optional<BoundaryPoint> nearer = b_.NearestWithin(x->point, level_ - eps_);
    if (!nearer) {
      out->push_back(*x);
      return true;
    }
    // A third element reaches nearer at the intersection: it has a piece of
    // the offset between a and b. Put a point of it in between and break on
    // both sides.
    if (depth >= 3) return false;
    const CurvePoint foot = ClosestPoint(features_[nearer->feature], x->point);
    std::optional<LoopPoint> c = OntoOffset(x->point, nearer->feature, foot);
    if (!c || c->before == a.after || c->before == b.before) return false;
    // c seeds the searches for the corners on either side of the third
    // element's piece; it is a point of that piece only if it is valid
    // itself (the piece may be shorter than c's distance from x).
    std::vector<LoopPoint> left, right;
    if (!Breaks(a, *c, depth + 1, &left) || !Breaks(*c, b, depth + 1, &right)) return false;
    out->insert(out->end(), left.begin(), left.end());
    if (!b_.NearestWithin(c->point, level_ - eps_)) out->push_back(*c);
    out->insert(out->end(), right.begin(), right.end());
    return true;
  }

  // ChainBreaks finds the breaks between a and b when the elements between
  // them along one boundary loop have pieces shorter than the grid shows (a
  // fine polygon's edges and corner circles at a small offset): a chain of
  // tangential breaks, one at every joint from a's element to b's, in loop
  // order one way or the other. Every break and the midpoint of every piece
  // in between must lie on the level (no feature nearer), and the pieces
  // must be short (together at most twice the chord a-b plus 2h), so a
  // chain through a concave corner, around a loop the wrong way or across a
  // piece another feature cuts is refused; so are splines. Appends the
  // breaks and returns true, or returns false with `out` unchanged.
  bool ChainBreaks(const LoopPoint& a, const LoopPoint& b, std::vector<LoopPoint>* out) const {
    const Element ea = a.after, eb = b.before;
    if (ea.kind == ElementKind::kChord || eb.kind == ElementKind::kChord || ea == eb) return false;
    if (b_.loop_of(ea.feature) != b_.loop_of(eb.feature)) return false;
    const double side = b_.region_on_left(b_.loop_of(ea.feature)) ? 1.0 : -1.0;
    // The offset point of feature f's end t on the region's side.
    auto offset_at = [&](uint32_t f, double t) {
      return PointAt(features_[f], t) + LeftNormal(TangentAt(features_[f], t)) * (side * level_);
    };
    // On a convex island every break and midpoint below lies on a normal
    // of the island at its own point (a corner's between the normals of
    // its two sides): only the other loops can be nearer.
    const LoopId loop = b_.loop_of(ea.feature);
    auto on_level = [&](Vec2 x) {
      return convex_island_[loop] ? !b_.NearestWithin(x, level_ - eps_, loop)
                                  : !b_.NearestWithin(x, level_ - eps_);
    };
    const double budget = 2.0 * (Distance(a.point, b.point) + h_);
    // At most 64 elements (32 edges and their corners), and only the ways
    // round the loop that are that short (a feature and its corner are two).
    constexpr int kMaxSteps = 64;
    const auto [begin, end] = b_.LoopFeatures(b_.loop_of(ea.feature));
    const uint32_t n = end - begin;
    const uint32_t ahead = (eb.feature + n - ea.feature) % n;  // features from ea to eb, forward
    std::vector<LoopPoint> chain;
    const bool forward_first = ahead <= n - ahead;
    for (const bool forward : {forward_first, !forward_first}) {
      const uint32_t apart = forward ? ahead : (n - ahead) % n;
      if (2 * static_cast<uint64_t>(apart) > kMaxSteps) continue;
      chain.clear();
      Element e = ea;
      Vec2 last = a.point;
      double length = 0.0;
      bool ok = false;
      for (int step = 0; step < kMaxSteps; ++step) {
        // Splines' offsets can fold at a joint (TangentialBreak's checks):
        // not for a chain.
        if (features_[e.feature].kind == FeatureKind::kBezier) break;
        // The next element along the loop, and the joint between them: the
        // end t_from of e's feature (a joint's: its centre) and the end
        // t_to of the next one's.
        Element next;
        double t_from = 0.0, t_to = 0.0;
        if (forward) {
          if (e.kind == ElementKind::kFeature) {
            const uint32_t n = b_.NextFeature(e.feature);
            next = {corner_at_start_[n] ? ElementKind::kJoint : ElementKind::kFeature, n};
            t_from = 1.0;
          } else {
            next = {ElementKind::kFeature, e.feature};
          }
          t_to = 0.0;
        } else {
          if (e.kind == ElementKind::kFeature) {
            next = corner_at_start_[e.feature]
                       ? Element{ElementKind::kJoint, e.feature}
                       : Element{ElementKind::kFeature, b_.PreviousFeature(e.feature)};
            t_from = 0.0;
          } else {
            next = {ElementKind::kFeature, b_.PreviousFeature(e.feature)};
          }
          t_to = 1.0;
        }
        if (features_[next.feature].kind == FeatureKind::kBezier) break;
        // The break lies on the feature side's normal at the joint.
        const Vec2 x = e.kind == ElementKind::kFeature ? offset_at(e.feature, t_from)
                                                       : offset_at(next.feature, t_to);
        if (!on_level(x)) break;
        if (step > 0) {
          // The whole piece of e between the previous break and this one.
          Vec2 mid;
          if (e.kind == ElementKind::kFeature) {
            mid = offset_at(e.feature, 0.5);
          } else {
            const Vec2 c = PointAt(features_[e.feature], 0.0);
            const Vec2 d = (last - c) + (x - c);
            if (!(Norm(d) > 0.0)) break;
            mid = c + d * (level_ / Norm(d));
          }
          if (!on_level(mid)) break;
        }
        length += Distance(last, x);
        if (length > budget) break;
        chain.push_back(MakeBreak(x, e, e.kind == ElementKind::kFeature ? t_from : 0.0, next,
                                  next.kind == ElementKind::kFeature ? t_to : 0.0));
        last = x;
        e = next;
        if (e == eb) {
          ok = Distance(last, b.point) <= budget;
          break;
        }
      }
      if (ok) {
        out->insert(out->end(), chain.begin(), chain.end());
        return true;
      }
    }
    return false;
  }

  // NeedsBreak reports whether consecutive points a and b are on different
  // pieces: different elements, or the same feature reached from feet far
  // apart (the inner offset of a curved feature folding at its medial axis).
  bool NeedsBreak(const LoopPoint& a, const LoopPoint& b) const {
    if (!(a.after == b.before)) return true;
    if (a.after.kind != ElementKind::kFeature) return false;
    const Feature& f = features_[a.after.feature];
    if (f.kind == FeatureKind::kLine) return false;
    const double feet = Distance(PointAt(f, a.t_after), PointAt(f, b.t_before));
    if (feet <= 4.0 * (Distance(a.point, b.point) + h_)) return false;
    // Feet far apart: either the offset folds between them (a corner), or
    // the curve's radius of curvature is just above the level and the feet
    // race ahead of the offset (no corner). Tell them apart by the offset's
    // speed along the feet between them.
    OffsetCurve c;
    c.e = a.after;
    c.side = Cross(TangentAt(f, a.t_after), a.point - PointAt(f, a.t_after)) >= 0.0 ? 1.0 : -1.0;
    for (int k = 0; k <= 16; ++k) {
      const double t = a.t_after + (b.t_before - a.t_after) * k / 16.0;
      if (Dot(c.Derivative(*this, t), DerivativeAt(f, t)) <= 0.0) return true;
    }
    return false;
  }

  // Emits the piece of element e from s to the next break `end`, through
  // the reference points `inner` (which only tell the direction), as points
  // (s included, end excluded) and one segment.
  void EmitPiece(const LoopPoint& s, const LoopPoint& end, std::span<const Vec2> inner, Element e,
                 Contour* out) const {
    const Vec2 a = s.point, z = end.point;
    switch (e.kind) {
      case ElementKind::kChord:
        out->points.push_back(a);
        out->segments.push_back(Line{a, z});
        return;
      case ElementKind::kJoint:
        EmitArc(PointAt(features_[e.feature], 0.0), a, z, inner, out);
        return;
      case ElementKind::kFeature:
        break;
    }
    const Feature& f = features_[e.feature];
    switch (f.kind) {
      case FeatureKind::kLine:
        out->points.push_back(a);
        out->segments.push_back(Line{a, z});
        return;
      case FeatureKind::kArc:
        EmitArc(f.center, a, z, inner, out);
        return;
      case FeatureKind::kBezier:
        EmitSplineOffset(f, s, end, out);
        return;
    }
  }

  // The whole loop is the offset of one element (a circle pocket, a
  // circular island, a closed smooth spline): emit it from the element's own
  // start so that the output does not depend on the grid.
  bool EmitWholeElement(std::span<const LoopPoint> pts, double orientation, Contour* out) const {
    const Element e = pts[0].before;
    if (e.kind != ElementKind::kFeature) return false;
    const Feature& f = features_[e.feature];
    if (f.kind == FeatureKind::kLine) return false;
    // Only when the points go all the way round: a loop smaller than the
    // grid can show points of one element only, and it is not that
    // element's whole offset.
    double turn = 0.0, travel = 0.0;
    for (size_t k = 0; k < pts.size(); ++k) {
      const LoopPoint& a = pts[k];
      const LoopPoint& b = pts[(k + 1) % pts.size()];
      if (f.kind == FeatureKind::kArc) {
        turn += SignedAngle(a.point - f.center, b.point - f.center);
      } else {
        travel += std::abs(b.t_before - a.t_after);
      }
    }
    if (f.kind == FeatureKind::kArc ? std::abs(turn) < std::numbers::pi : travel < 0.5) {
      return false;
    }
    // The start: the offset of the feature's t = 0 point, on the loop's side.
    const Vec2 foot0 = PointAt(f, 0.0);
    const Vec2 n0 = LeftNormal(TangentAt(f, 0.0));
    // The side of the curve the loop is on, from a projected point and the
    // tangent at its own foot.
    const Vec2 ref = pts[0].point - PointAt(f, pts[0].t_after);
    const double side = Cross(TangentAt(f, pts[0].t_after), ref) >= 0.0 ? 1.0 : -1.0;
    const Vec2 start = foot0 + n0 * (side * level_);
    if (f.kind == FeatureKind::kArc) {
      const Vec2 c = f.center;
      const double r = Distance(start, c);
      const double sweep = orientation >= 0 ? 2.0 * std::numbers::pi : -2.0 * std::numbers::pi;
      AppendArcPoints(c, r, std::atan2(start.y - c.y, start.x - c.x), sweep, out);
      return true;
    }
    // A closed spline feature: t from 0 to 1 or from 1 to 0, whichever runs
    // the loop's way. The loop keeps the region (the side `side` of the
    // curve) on its left, so it runs with the curve when side > 0.
    const bool forward = side > 0;
    (void)orientation;
    EmitSplineRange(f, forward ? 0.0 : 1.0, forward ? 1.0 : 0.0, side, start, start, out);
    return true;
  }

  // A loop too small for its grid vertices to show its pieces (typically a
  // last level near a maximum of the distance, smaller than a cell): its
  // corners are the valid pairwise intersections of the offsets of the
  // elements near it, in order around it, and its pieces run between them.
  bool EmitSmallLoop(const ContourLoop& loop, NodeView<uint32_t> node_features,
                     NodeView<float> node_params, Contour* out) const {
    struct Candidate {
      Element e;
      double t;
    };
    std::vector<Candidate> elements;
    auto add = [&](uint32_t f, const CurvePoint& foot) {
      const Element e = ElementOf(f, foot);
      for (const Candidate& c : elements) {
        if (c.e == e) return;
      }
      elements.push_back({e, foot.parameter});
    };
    Vec2 centre;
    for (const ContourVertex& v : loop.vertices) {
      centre += v.point / static_cast<double>(loop.vertices.size());
      const BoundaryPoint nb = b_.Nearest(v.point);
      add(nb.feature, CurvePoint{nb.t, nb.point, nb.distance});
      for (uint32_t node : {v.below, v.above}) {
        const uint32_t f = node_features[node];
        if (f == kNoFeature) continue;
        add(f, ClosestPointNear(features_[f], v.point, ParamAt(node_params, node)));
      }
    }
    if (elements.size() < 2 || elements.size() > 8) return false;
    struct Corner {
      LoopPoint p;
      int i, j;  // the two elements
      double angle;
    };
    std::vector<Corner> corners;
    for (size_t i = 0; i < elements.size(); ++i) {
      for (size_t j = i + 1; j < elements.size(); ++j) {
        std::vector<Vec2> starts = {centre};
        for (const ContourVertex& v : loop.vertices) starts.push_back(v.point);
        // Two offsets that meet at one corner of a small loop often meet
        // at another across it (a lens): start from the first's reflection
        // through the centre too.
        for (size_t k = 0; k < starts.size(); ++k) {
          const Vec2 x0 = starts[k];
          LoopPoint a, b;
          a.point = b.point = x0;
          a.after = elements[i].e;
          a.t_after = elements[i].t;
          b.before = elements[j].e;
          b.t_before = elements[j].t;
          std::optional<LoopPoint> x = Intersection(a, b);
          if (!x || b_.NearestWithin(x->point, level_ - eps_)) continue;
          if (Distance(x->point, centre) > 2.0 * h_) continue;
          bool seen = false;
          for (const Corner& c : corners) seen |= Distance(c.p.point, x->point) < 1e-9 * h_;
          if (seen) continue;
          const Vec2 d = x->point - centre;
          corners.push_back({*x, static_cast<int>(i), static_cast<int>(j), std::atan2(d.y, d.x)});
          if (starts.size() < 64) starts.push_back(centre * 2.0 - x->point);
        }
      }
    }
    if (corners.size() < 2) return false;
    std::sort(corners.begin(), corners.end(),
              [](const Corner& a, const Corner& b) { return a.angle < b.angle; });
    if (loop.signed_area < 0.0) std::reverse(corners.begin(), corners.end());
    Contour result;
    for (size_t k = 0; k < corners.size(); ++k) {
      const Corner& a = corners[k];
      const Corner& b = corners[(k + 1) % corners.size()];
      // The element the two corners share (for a lens of two corners, the
      // one whose piece keeps the loop's orientation: tried both ways).
      int shared = -1;
      for (int e : {a.i, a.j}) {
        if ((e == b.i || e == b.j) && shared < 0) shared = e;
      }
      if (corners.size() == 2 && k == 1) shared = shared == a.i ? a.j : a.i;
      if (shared < 0) return false;
      LoopPoint s = a.p, z = b.p;
      s.after = elements[shared].e;
      s.t_after = elements[shared].t;
      z.before = elements[shared].e;
      z.t_before = elements[shared].t;
      s.is_break = z.is_break = true;
      EmitPiece(s, z, {}, elements[shared].e, &result);
    }
    if (result.points.size() < 3) return false;
    const double area = SignedArea(result.points);
    if ((area > 0) != (loop.signed_area > 0)) return false;
    *out = std::move(result);
    return true;
  }

  const std::vector<uint8_t>& corner_at_start() const { return corner_at_start_; }

 private:
  LoopPoint MakeBreak(Vec2 x, Element before, double t_before, Element after,
                      double t_after) const {
    LoopPoint p;
    p.point = x;
    p.before = before;
    p.after = after;
    p.t_before = t_before;
    p.t_after = t_after;
    p.is_break = true;
    return p;
  }

  // The element a foot point (feature f, parameter t) belongs to.
  Element ElementOf(uint32_t f, const CurvePoint& foot) const {
    const Feature& feature = features_[f];
    const double near = 1e-12 * std::max(1.0, level_);
    if (corner_at_start_[f] && Distance(foot.point, PointAt(feature, 0.0)) <= near) {
      return {ElementKind::kJoint, f};
    }
    const uint32_t next = b_.NextFeature(f);
    if (corner_at_start_[next] && Distance(foot.point, PointAt(feature, 1.0)) <= near) {
      return {ElementKind::kJoint, next};
    }
    return {ElementKind::kFeature, f};
  }

  // p moved along its foot's normal onto the level's offset.
  std::optional<LoopPoint> OntoOffset(Vec2 p, uint32_t f, const CurvePoint& foot) const {
    const Vec2 d = p - foot.point;
    const double n = Norm(d);
    if (!(n > 0.0)) return std::nullopt;
    LoopPoint q;
    q.point = foot.point + d * (level_ / n);
    q.before = q.after = ElementOf(f, foot);
    q.t_before = q.t_after = foot.parameter;
    return q;
  }

  ElementDistance DistanceTo(Element e, Vec2 x, double seed) const {
    ElementDistance d;
    Vec2 foot;
    if (e.kind == ElementKind::kJoint) {
      foot = PointAt(features_[e.feature], 0.0);
    } else {
      const CurvePoint cp = ClosestPointNear(features_[e.feature], x, seed);
      foot = cp.point;
      d.t = cp.parameter;
    }
    d.distance = Distance(x, foot);
    d.gradient = d.distance > 0.0 ? (x - foot) / d.distance : Vec2{};
    return d;
  }

  // The unit normal of feature f at parameter t on the side of `toward`.
  Vec2 SideNormal(uint32_t f, double t, Vec2 toward) const {
    const Vec2 n = LeftNormal(TangentAt(features_[f], t));
    return Dot(n, toward) >= 0.0 ? n : -n;
  }

  // Tangential transitions: across a smooth joint between two features, or
  // from a feature's offset into the circle about its own corner end. The
  // break is the joint's offset along the feature's normal there.
  std::optional<LoopPoint> TangentialBreak(const LoopPoint& a, const LoopPoint& b) const {
    const Element ea = a.after, eb = b.before;
    if (ea.kind == ElementKind::kChord || eb.kind == ElementKind::kChord) return std::nullopt;
    if (ea == eb) return std::nullopt;  // a fold of one feature: a true corner
    uint32_t f = 0;                     // the feature whose end is the joint
    double t = 0.0;                     // that end
    Vec2 ref;                           // a normal on the region's side
    if (ea.kind == ElementKind::kFeature && eb.kind == ElementKind::kFeature) {
      const uint32_t fa = ea.feature, fb = eb.feature;
      if (b_.NextFeature(fa) == fb && !corner_at_start_[fb]) {
        t = 1.0;
      } else if (b_.NextFeature(fb) == fa && !corner_at_start_[fa]) {
        t = 0.0;
      } else {
        return std::nullopt;
      }
      f = fa;
      ref = a.point - PointAt(features_[fa], a.t_after);
    } else if (ea.kind == ElementKind::kFeature || eb.kind == ElementKind::kFeature) {
      const bool a_on_feature = ea.kind == ElementKind::kFeature;
      const LoopPoint& on_feature = a_on_feature ? a : b;
      const uint32_t joint = a_on_feature ? eb.feature : ea.feature;
      f = a_on_feature ? ea.feature : eb.feature;
      if (joint == f) {
        t = 0.0;
      } else if (joint == b_.NextFeature(f)) {
        t = 1.0;
      } else {
        return std::nullopt;
      }
      ref = on_feature.point -
            PointAt(features_[f], a_on_feature ? on_feature.t_after : on_feature.t_before);
    } else {
      return std::nullopt;
    }
    const Vec2 normal = SideNormal(f, t, ref);
    const Vec2 x = PointAt(features_[f], t) + normal * level_;
    if (b_.NearestWithin(x, level_ - eps_)) return std::nullopt;
    // A spline's offset must be regular at the joint on either side: where
    // the curve's radius of curvature on the region's side is below the
    // level, the offset folds back there (a swallowtail) and the transition
    // is a true corner, found by intersection instead. (Folds further from
    // the joint are trimmed when the piece is emitted.)
    const double side = Cross(TangentAt(features_[f], t), normal) >= 0.0 ? 1.0 : -1.0;
    for (const Element e : {ea, eb}) {
      if (e.kind != ElementKind::kFeature || features_[e.feature].kind != FeatureKind::kBezier) {
        continue;
      }
      OffsetCurve c;
      c.e = e;
      c.side = side;
      const double t_joint = e.feature == f ? t : 1.0 - t;
      const double inward = t_joint == 1.0 ? 1.0 - 1e-6 : 1e-6;
      if (Dot(c.Derivative(*this, inward), DerivativeAt(features_[e.feature], inward)) <= 0.0) {
        return std::nullopt;
      }
    }
    // The parameter on the other side: the joint is t = 0 of the next
    // feature or t = 1 of the previous one.
    const double t_other = 1.0 - t;
    const bool f_is_a = ea.kind == ElementKind::kFeature && ea.feature == f;
    return MakeBreak(x, ea, f_is_a ? t : t_other, eb, f_is_a ? t_other : t);
  }

  // The intersection of the two elements' offsets nearest the chord a-b
  // (Newton-Raphson on d_a(x) = L, d_b(x) = L, with steps capped at the
  // chord's length plus h), or nullopt when it does not converge near them.
  std::optional<LoopPoint> Intersection(const LoopPoint& a, const LoopPoint& b) const {
    const Element ea = a.after, eb = b.before;
    if (ea.kind == ElementKind::kChord || eb.kind == ElementKind::kChord) return std::nullopt;
    const bool spline =
        (ea.kind == ElementKind::kFeature && features_[ea.feature].kind == FeatureKind::kBezier) ||
        (eb.kind == ElementKind::kFeature && features_[eb.feature].kind == FeatureKind::kBezier);
    if (spline) {
      // Distances to a spline jump between branches where its offset folds;
      // follow the two offset curves by their parameters instead.
      if (std::optional<LoopPoint> x = ParametricIntersection(a, b)) return x;
    }
    return DistanceIntersection(a, b);
  }

  // An element's offset curve at the level, by its own parameter: the
  // feature's parameter t (point + L·side·normal), or for a joint the angle
  // about it.
  struct OffsetCurve {
    Element e;
    double side = 1.0;
    Vec2 At(const Projection& p, double u) const {
      if (e.kind == ElementKind::kJoint) {
        return PointAt(p.features_[e.feature], 0.0) + Vec2{std::cos(u), std::sin(u)} * p.level_;
      }
      const Feature& f = p.features_[e.feature];
      return PointAt(f, u) + LeftNormal(TangentAt(f, u)) * (side * p.level_);
    }
    // d/du by central differences (the Newton steps use the exact residual,
    // so an approximate Jacobian only slows convergence a little).
    Vec2 Derivative(const Projection& p, double u) const {
      const double d = 1e-7;
      if (e.kind == ElementKind::kJoint) return (At(p, u + d) - At(p, u - d)) / (2 * d);
      const double lo = std::max(0.0, u - d), hi = std::min(1.0, u + d);
      return (At(p, hi) - At(p, lo)) / (hi - lo);
    }
    double Clamp(double u) const {
      return e.kind == ElementKind::kJoint ? u : std::clamp(u, 0.0, 1.0);
    }
  };

  OffsetCurve CurveOf(Element e, const LoopPoint& on, double t) const {
    OffsetCurve c;
    c.e = e;
    if (e.kind == ElementKind::kFeature) {
      const Feature& f = features_[e.feature];
      c.side = Cross(TangentAt(f, t), on.point - PointAt(f, t)) >= 0.0 ? 1.0 : -1.0;
    }
    return c;
  }

  double StartParameter(Element e, const LoopPoint& on, double t) const {
    if (e.kind != ElementKind::kJoint) return t;
    const Vec2 d = on.point - PointAt(features_[e.feature], 0.0);
    return std::atan2(d.y, d.x);
  }

  // Newton-Raphson on O_a(s) = O_b(u) from the two points' own parameters.
  std::optional<LoopPoint> ParametricIntersection(const LoopPoint& a, const LoopPoint& b) const {
    const Element ea = a.after, eb = b.before;
    const OffsetCurve ca = CurveOf(ea, a, a.t_after);
    const OffsetCurve cb = CurveOf(eb, b, b.t_before);
    double s = StartParameter(ea, a, a.t_after);
    double u = StartParameter(eb, b, b.t_before);
    const Vec2 mid = Lerp(a.point, b.point, 0.5);
    const double reach = Distance(a.point, b.point) + 2.0 * h_;
    // Two features that share a smooth joint meet there trivially; that is
    // not the corner wanted (the tangential case was already ruled out).
    const bool share_joint =
        ea.kind == ElementKind::kFeature && eb.kind == ElementKind::kFeature &&
        (b_.NextFeature(ea.feature) == eb.feature || b_.NextFeature(eb.feature) == ea.feature);
    // Steps are capped (a trust region of 0.05 in each feature parameter)
    // so that Newton stays with the branches the two points are on.
    constexpr double kMaxStep = 0.05;
    for (int iter = 0; iter < 200; ++iter) {
      const Vec2 pa = ca.At(*this, s), pb = cb.At(*this, u);
      const Vec2 r = pa - pb;
      if (Norm(r) <= 1e-12 * std::max(1.0, level_)) {
        if (Distance(pa, mid) > reach) return std::nullopt;
        if (share_joint && (s == 0.0 || s == 1.0) && (u == 0.0 || u == 1.0)) return std::nullopt;
        return MakeBreak(pa, ea, ea.kind == ElementKind::kFeature ? s : 0.0, eb,
                         eb.kind == ElementKind::kFeature ? u : 0.0);
      }
      const Vec2 da = ca.Derivative(*this, s), db = cb.Derivative(*this, u);
      // Solve [da, -db] (ds, du) = -r.
      const double det = Cross(da, -db);
      if (std::abs(det) < 1e-14 * std::max(1.0, SquaredNorm(da) + SquaredNorm(db))) {
        return std::nullopt;
      }
      double ds = Cross(-r, -db) / det;
      double du = Cross(da, -r) / det;
      const double biggest = std::max(ea.kind == ElementKind::kFeature ? std::abs(ds) : 0.0,
                                      eb.kind == ElementKind::kFeature ? std::abs(du) : 0.0);
      if (biggest > kMaxStep) {
        ds *= kMaxStep / biggest;
        du *= kMaxStep / biggest;
      }
      s = ca.Clamp(s + ds);
      u = cb.Clamp(u + du);
    }
    return std::nullopt;
  }

  std::optional<LoopPoint> DistanceIntersection(const LoopPoint& a, const LoopPoint& b) const {
    const Element ea = a.after, eb = b.before;
    const Vec2 mid = Lerp(a.point, b.point, 0.5);
    const double reach = Distance(a.point, b.point) + 2.0 * h_;
    Vec2 x = mid;
    double ta = a.t_after, tb = b.t_before;
    for (int iter = 0; iter < 50; ++iter) {
      const ElementDistance da = DistanceTo(ea, x, ta);
      const ElementDistance db = DistanceTo(eb, x, tb);
      ta = da.t;
      tb = db.t;
      const double fa = da.distance - level_, fb = db.distance - level_;
      if (std::max(std::abs(fa), std::abs(fb)) <= 1e-13 * std::max(1.0, level_)) {
        if (Distance(x, mid) > reach) return std::nullopt;
        return MakeBreak(x, ea, ta, eb, tb);
      }
      const Vec2 ga = da.gradient, gb = db.gradient;
      const double det = Cross(ga, gb);
      if (std::abs(det) < 1e-12) return std::nullopt;  // parallel offsets: no corner
      Vec2 dx{(-fa * gb.y + fb * ga.y) / det, (-fb * ga.x + fa * gb.x) / det};
      const double step = Norm(dx);
      if (step > reach) dx = dx * (reach / step);
      x += dx;
      if (Distance(x, mid) > 2.0 * reach) return std::nullopt;
    }
    return std::nullopt;
  }

  // Appends points of the arc about c of radius r from angle a0 through
  // `sweep`, the first included, the last excluded, at the chord tolerance,
  // and the Arc segment.
  void AppendArcPoints(Vec2 c, double r, double a0, double sweep, Contour* out) const {
    const double ratio = tolerance_ / r;
    const double step = ratio >= 1.0 ? std::numbers::pi / 2 : 2.0 * std::acos(1.0 - ratio);
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / step - 1e-9)));
    for (int k = 0; k < n; ++k) {
      const double a = a0 + sweep * k / n;
      out->points.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
    }
    out->segments.push_back(Arc{c, r, a0, sweep});
  }

  // An arc about c from a to z (same radius up to rounding) in the direction
  // the inner points go.
  void EmitArc(Vec2 c, Vec2 a, Vec2 z, std::span<const Vec2> inner, Contour* out) const {
    double sweep = 0.0;
    Vec2 prev = a;
    for (Vec2 p : inner) {
      sweep += SignedAngle(prev - c, p - c);
      prev = p;
    }
    sweep += SignedAngle(prev - c, z - c);
    const double r = Distance(a, c);
    const size_t first = out->points.size();
    AppendArcPoints(c, r, std::atan2(a.y - c.y, a.x - c.x), sweep, out);
    out->points[first] = a;  // the break itself, exactly
  }

  void EmitSplineOffset(const Feature& f, const LoopPoint& s, const LoopPoint& end,
                        Contour* out) const {
    // Local closest points seeded from the pieces' own sides, so that a
    // break equidistant from two parts of the feature takes the right one.
    const CurvePoint fs = ClosestPointNear(f, s.point, s.t_after);
    const CurvePoint fe = ClosestPointNear(f, end.point, end.t_before);
    const double side = Cross(TangentAt(f, fs.parameter), s.point - fs.point) >= 0.0 ? 1.0 : -1.0;
    EmitSplineRange(f, fs.parameter, fe.parameter, side, s.point, end.point, out);
  }

  // Offset point of a spline at t on `side` (+1: left of the curve).
  Vec2 SplineOffsetAt(const Feature& f, double t, double side) const {
    return PointAt(f, t) + LeftNormal(TangentAt(f, t)) * (side * level_);
  }

  // Emits the spline's offset from t0 to t1 (p0 and p1 its ends), trimming
  // every swallowtail: where the curve's radius of curvature on the
  // region's side drops below the level, the offset runs backwards
  // (its speed against the curve's turns negative) and crosses itself; the
  // level follows it only up to the crossing and resumes after it.
  void EmitSplineRange(const Feature& f, double t0, double t1, double side, Vec2 p0, Vec2 p1,
                       Contour* out) const {
    OffsetCurve curve;
    curve.e = {ElementKind::kFeature, 0};
    curve.side = side;
    const uint32_t index = static_cast<uint32_t>(&f - features_.data());
    curve.e.feature = index;
    auto t_at = [t0, t1](double lambda) { return t0 + (t1 - t0) * lambda; };
    auto backwards = [&](double t) {
      return Dot(curve.Derivative(*this, t), DerivativeAt(f, t)) < 0.0;
    };
    // Reversed stretches, in lambda, from 256 samples.
    constexpr int kScan = 256;
    std::vector<std::pair<double, double>> folds;
    double fold_start = -1.0;
    for (int k = 0; k <= kScan; ++k) {
      const double lambda = static_cast<double>(k) / kScan;
      const bool back = backwards(t_at(lambda));
      if (back && fold_start < 0.0) fold_start = std::max(0.0, lambda - 1.0 / kScan);
      if (!back && fold_start >= 0.0) {
        folds.push_back({fold_start, lambda});
        fold_start = -1.0;
      }
    }
    Polyline poly;
    poly.points.push_back(p0);
    out->points.push_back(p0);
    double from = 0.0;
    Vec2 from_point = p0;
    for (const auto& [r0, r1] : folds) {
      if (r0 <= from) continue;
      const double width = r1 - r0;
      double u1 = t_at(std::max(from, r0 - width)), u2 = t_at(std::min(1.0, r1 + width));
      bool found = false;
      for (int iter = 0; iter < 200 && !found; ++iter) {
        const Vec2 r = curve.At(*this, u1) - curve.At(*this, u2);
        if (Norm(r) <= 1e-12 * std::max(1.0, level_)) {
          found = true;
          break;
        }
        const Vec2 d1 = curve.Derivative(*this, u1), d2 = curve.Derivative(*this, u2);
        const double det = Cross(d1, -d2);
        if (std::abs(det) < 1e-300) break;
        double a = Cross(-r, -d2) / det, b = Cross(d1, -r) / det;
        const double biggest = std::max(std::abs(a), std::abs(b)), cap = 0.25 * std::abs(t1 - t0);
        if (biggest > cap) a *= cap / biggest, b *= cap / biggest;
        u1 = std::clamp(u1 + a, std::min(t0, t1), std::max(t0, t1));
        u2 = std::clamp(u2 + b, std::min(t0, t1), std::max(t0, t1));
      }
      const double l1 = (u1 - t0) / (t1 - t0), l2 = (u2 - t0) / (t1 - t0);
      if (!found || !(l1 >= from && l1 < r0 + 1.0 / kScan && l2 > r1 - 1.0 / kScan && l2 <= 1.0) ||
          l2 - l1 < 1e-12) {
        continue;  // not a clean crossing: leave the stretch as it is
      }
      const Vec2 x = curve.At(*this, u1);
      SampleSplineRange(f, t_at(from), u1, side, from_point, x, &poly, out);
      poly.points.push_back(x);
      out->points.push_back(x);
      from = l2;
      from_point = x;
    }
    SampleSplineRange(f, t_at(from), t1, side, from_point, p1, &poly, out);
    poly.points.push_back(p1);
    out->segments.push_back(std::move(poly));
  }

  // Appends the offset's points strictly between t0 and t1 (p0 and p1 its
  // ends) so that no chord strays more than the tolerance (checked at chord
  // midpoints after at least 4 subdivisions; depth bounded at 16).
  void SampleSplineRange(const Feature& f, double t0, double t1, double side, Vec2 p0, Vec2 p1,
                         Polyline* poly, Contour* out) const {
    struct Span {
      double a, b;
      Vec2 pa, pb;
      int depth;
    };
    std::vector<Span> stack;
    const int initial = 4;
    std::vector<Vec2> seeds;
    for (int k = 0; k <= initial; ++k) {
      seeds.push_back(k == 0         ? p0
                      : k == initial ? p1
                                     : SplineOffsetAt(f, t0 + (t1 - t0) * k / initial, side));
    }
    for (int k = initial - 1; k >= 0; --k) {
      stack.push_back({t0 + (t1 - t0) * k / initial, t0 + (t1 - t0) * (k + 1) / initial, seeds[k],
                       seeds[k + 1], 0});
    }
    while (!stack.empty()) {
      const Span sp = stack.back();
      stack.pop_back();
      const double tm = 0.5 * (sp.a + sp.b);
      const Vec2 pm = SplineOffsetAt(f, tm, side);
      if (sp.depth < 16 && Distance(pm, Lerp(sp.pa, sp.pb, 0.5)) > tolerance_) {
        stack.push_back({tm, sp.b, pm, sp.pb, sp.depth + 1});
        stack.push_back({sp.a, tm, sp.pa, pm, sp.depth + 1});
        continue;
      }
      if (sp.b != t1) {
        out->points.push_back(sp.pb);
        poly->points.push_back(sp.pb);
      }
    }
  }

  const Boundary& b_;
  std::span<const Feature> features_;
  const std::vector<uint8_t>& corner_at_start_;
  const std::vector<uint8_t>& convex_island_;
  double level_;
  double h_;
  double tolerance_;
  double eps_;
};

}  // namespace

Contour OffsetProjector::Project(const ContourLoop& loop, double level,
                                 NodeView<uint32_t> node_features, NodeView<float> node_params,
                                 ProjectionStats* stats) {
  ProjectionStats local;
  if (!stats) stats = &local;
  Projection proj(boundary_, corner_at_start_, convex_island_, level, h_, tolerance_, scale_);

  // 1. Project every grid vertex.
  std::pmr::vector<LoopPoint>& pts = scratch_->pts;
  pts.clear();
  pts.reserve(loop.vertices.size());
  for (const ContourVertex& v : loop.vertices) {
    const uint32_t cand[2] = {node_features[v.below], node_features[v.above]};
    const float seeds[2] = {ParamAt(node_params, v.below), ParamAt(node_params, v.above)};
    if (std::optional<LoopPoint> q = proj.ProjectVertex(v.point, cand, seeds, 2)) {
      pts.push_back(*q);
    } else {
      ++stats->dropped_vertices;
    }
  }
  Contour out;
  if (pts.size() < 2) {
    proj.EmitSmallLoop(loop, node_features, node_params, &out);
    return out;
  }

  // 2. Insert breaks between points on different elements.
  std::pmr::vector<LoopPoint>& seq = scratch_->seq;
  seq.clear();
  seq.reserve(pts.size() + 16);
  for (size_t k = 0; k < pts.size(); ++k) {
    const LoopPoint& a = pts[k];
    const LoopPoint& b = pts[(k + 1) % pts.size()];
    seq.push_back(a);
    if (!proj.NeedsBreak(a, b)) continue;
    std::vector<LoopPoint> breaks;
    // The general search, then a chain along the loop (a fine polygon's
    // pieces shorter than the grid shows).
    if (proj.Breaks(a, b, 0, &breaks) || proj.ChainBreaks(a, b, &breaks)) {
      seq.insert(seq.end(), breaks.begin(), breaks.end());
    } else {
      // Join with a straight chord from a to b.
      ++stats->unresolved_breaks;
      seq.back().is_break = true;
      seq.back().after = {ElementKind::kChord, 0};
      LoopPoint bb = b;
      bb.is_break = true;
      bb.before = {ElementKind::kChord, 0};
      if (k + 1 < pts.size()) {
        pts[k + 1] = bb;
      } else {
        seq.front().is_break = true;
        seq.front().before = bb.before;
      }
    }
  }

  const bool any_break =
      std::any_of(seq.begin(), seq.end(), [](const LoopPoint& p) { return p.is_break; });
  if (!any_break) {
    if (proj.EmitWholeElement(seq, loop.signed_area, &out)) return out;
    proj.EmitSmallLoop(loop, node_features, node_params, &out);
    return out;
  }

  // 3. Rotate to start at a break and emit each piece between breaks.
  const size_t first =
      std::find_if(seq.begin(), seq.end(), [](const LoopPoint& p) { return p.is_break; }) -
      seq.begin();
  std::rotate(seq.begin(), seq.begin() + first, seq.end());
  seq.push_back(seq.front());  // close
  size_t start = 0;
  std::pmr::vector<Vec2>& inner = scratch_->inner;
  inner.clear();
  for (size_t k = 1; k < seq.size(); ++k) {
    if (!seq[k].is_break) {
      inner.push_back(seq[k].point);
      continue;
    }
    const Element e = seq[start].after;
    if (!(e == seq[k].before)) {
      ++stats->unresolved_breaks;
      out.points.push_back(seq[start].point);
      out.segments.push_back(Line{seq[start].point, seq[k].point});
    } else {
      proj.EmitPiece(seq[start], seq[k], inner, e, &out);
    }
    inner.clear();
    start = k;
  }

  // Remove points that coincide with their successor (a break on top of a
  // grid point), keeping the loop closed with last != first.
  std::vector<Vec2> clean;
  clean.reserve(out.points.size());
  const double tiny = 1e-12 * std::max(1.0, level);
  for (Vec2 p : out.points) {
    if (clean.empty() || Distance(clean.back(), p) > tiny) clean.push_back(p);
  }
  while (clean.size() > 1 && Distance(clean.back(), clean.front()) <= tiny) clean.pop_back();
  out.points = std::move(clean);
  // Drop degenerate segments (zero-length lines from coinciding breaks).
  std::erase_if(out.segments, [tiny](const Segment& s) {
    const Line* line = std::get_if<Line>(&s);
    return line && Distance(line->start, line->end) <= tiny;
  });
  if (out.points.size() < 3) {
    out = Contour{};
    proj.EmitSmallLoop(loop, node_features, node_params, &out);
  }
  return out;
}

Contour OffsetProjector::ProjectPoints(std::span<const Vec2> points,
                                       std::span<const uint32_t> features, double signed_area,
                                       double level, ProjectionStats* stats) {
  // Point k stands for a grid edge whose two nodes are both node k of a
  // one-row grid whose node features are `features`.
  ContourLoop loop;
  loop.signed_area = signed_area;
  loop.vertices.reserve(points.size());
  for (size_t k = 0; k < points.size(); ++k) {
    loop.vertices.push_back({points[k], static_cast<uint32_t>(k), static_cast<uint32_t>(k)});
  }
  Grid row;
  row.width = static_cast<uint32_t>(points.size());
  row.height = 1;
  return Project(loop, level, NodeView<uint32_t>(features, row), NodeView<float>(), stats);
}

}  // namespace pocketing
