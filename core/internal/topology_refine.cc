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
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/internal/bezier.h"
#include "core/internal/geometry_internal.h"

namespace pocketing::internal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr char kDegenerate[] = "the level meets a square's corner";
// kConeMargin: a leaf's directions must fit in an open half-plane with this
// much to spare (radians): phi then grows along e at least sin(margin/2) ~
// 0.005 per unit, so the pairing of crossings never rests on rounding
// (~1e-12 relative), and a level's corner as sharp as the margin (an acute
// spike of the pocket, 0.6 degrees) is still certified.
constexpr double kConeMargin = 0.01;

// A crossing of the level with a leaf's edge, shared by the leaves on either
// side of it.
struct Crossing {
  Vec2 point;
  int64_t next = -1;  // the crossing the loop goes to from here
  int64_t prev = -1;
  std::vector<Vec2> inner;  // points of the level on the way to `next`
  Vec2 e;                   // the axis of the leaf it was found in (and of `inner`'s)
};

// A crossing found on one leaf's edge, before matching.
struct EdgeCrossing {
  Vec2 point;
  Vec2 inward;  // the leaf's inward normal at the edge
  Vec2 into_a;  // along the edge, towards the side where phi >= L
};

// ---------------------------------------------------------------------------
// Splines (design doc, "Splines"): for the refinement only, every Bézier span
// is replaced by chords within `delta` of it, each chord carrying the cone of
// the span's inward normals over its piece of the span.

// SplineChord is what the refinement knows of an approximation's feature.
struct SplineChord {
  uint32_t source = 0;  // the true boundary's feature it stands for
  bool spline = false;  // a chord of a Bézier span
  bool cone = false;    // spline: the normal cone below is valid
  double normal = 0.0;  // spline: angle of the chord's inward normal
  double alpha = 0.0;   // spline: the span's inward normals on the piece are within alpha of it
  bool first = false;   // spline: the chord starts at the span's start (t = 0)
  bool last = false;    // spline: the chord ends at the span's end (t = 1)
};

// Approximation is the line-and-arc boundary the refinement works on.
struct Approximation {
  Boundary boundary;
  std::vector<SplineChord> chords;  // one per feature of `boundary`
  double delta = 0.0;               // Hausdorff distance to the true loops, at most
  bool ok = false;
};

// kMaxConeHalfAngle: a piece is subdivided until its tangent cone's half
// angle about the chord is at most this (and its control points are within
// delta of the chord).
constexpr double kMaxConeHalfAngle = 0.05;
constexpr int kMaxSplineDepth = 30;

// TangentCone returns the largest angle between the chord p0 -> pn of the
// homogeneous piece h and the Bernstein coefficients (degree 2n) of
// N = W·A' - W'·A, whose direction is the curve's derivative (C' = N / W^2);
// +infinity when a coefficient is (nearly) zero or at pi/2 or more from the
// chord: then the cone proves nothing.
double TangentCone(const bezier_internal::HomogeneousBezier& h) {
  using bezier_internal::kMaxBernsteinDegree;
  using bezier_internal::kMaxBezierDegree;
  const int n = h.degree;
  const Vec2 p0 = bezier_internal::ControlPoint(h, 0);
  const Vec2 d = bezier_internal::ControlPoint(h, n) - p0;
  if (!(Norm(d) > 0.0)) return std::numeric_limits<double>::infinity();
  // Relative to p0 (N is translation invariant; this keeps rounding to the
  // piece's size).
  double ax[kMaxBezierDegree + 1], ay[kMaxBezierDegree + 1], w[kMaxBezierDegree + 1];
  double size = 0.0;
  for (int i = 0; i <= n; ++i) {
    ax[i] = h.x[i] - p0.x * h.w[i];
    ay[i] = h.y[i] - p0.y * h.w[i];
    w[i] = h.w[i];
    size = std::max(size, Norm(bezier_internal::ControlPoint(h, i) - p0));
  }
  // Derivatives (degree n - 1) elevated to degree n.
  double dx[kMaxBezierDegree + 1], dy[kMaxBezierDegree + 1], dw[kMaxBezierDegree + 1];
  for (int i = 0; i <= n; ++i) {
    auto c = [&](const double* v, int k) { return k < 0 || k >= n ? 0.0 : n * (v[k + 1] - v[k]); };
    const double u = static_cast<double>(i) / n;
    dx[i] = u * c(ax, i - 1) + (1.0 - u) * c(ax, i);
    dy[i] = u * c(ay, i - 1) + (1.0 - u) * c(ay, i);
    dw[i] = u * c(w, i - 1) + (1.0 - u) * c(w, i);
  }
  double t1[kMaxBernsteinDegree + 1], t2[kMaxBernsteinDegree + 1];
  double nx[kMaxBernsteinDegree + 1], ny[kMaxBernsteinDegree + 1];
  bezier_internal::MultiplyBernstein(w, dx, n, t1);
  bezier_internal::MultiplyBernstein(dw, ax, n, t2);
  for (int k = 0; k <= 2 * n; ++k) nx[k] = t1[k] - t2[k];
  bezier_internal::MultiplyBernstein(w, dy, n, t1);
  bezier_internal::MultiplyBernstein(dw, ay, n, t2);
  for (int k = 0; k <= 2 * n; ++k) ny[k] = t1[k] - t2[k];
  double wmax = 0.0;
  for (int i = 0; i <= n; ++i) wmax = std::max(wmax, w[i]);
  const double zero = 1e-9 * wmax * wmax * size;
  double alpha = 0.0;
  for (int k = 0; k <= 2 * n; ++k) {
    const Vec2 v{nx[k], ny[k]};
    if (!(Norm(v) > zero)) return std::numeric_limits<double>::infinity();
    alpha = std::max(alpha, std::abs(std::atan2(Cross(d, v), Dot(d, v))));
  }
  return alpha < 0.5 * kPi ? alpha : std::numeric_limits<double>::infinity();
}

// Approximate builds the approximation of `boundary` (which has a Bézier
// span) with chords within delta of the spans.
Approximation Approximate(const Boundary& boundary, double delta) {
  Approximation out;
  out.delta = delta;
  const std::span<const Feature> features = boundary.features();
  Pocket pocket;
  for (LoopId l = 0; l < boundary.loop_count(); ++l) {
    Loop& loop = l == 0 ? pocket.boundary : pocket.islands.emplace_back();
    const auto [begin, end] = boundary.LoopFeatures(l);
    const double side = boundary.region_on_left(l) ? 1.0 : -1.0;
    for (uint32_t f = begin; f < end; ++f) {
      const Feature& feature = features[f];
      if (feature.kind == FeatureKind::kLine) {
        loop.segments.push_back(Line{feature.a, feature.b});
        out.chords.push_back({f});
        continue;
      }
      if (feature.kind == FeatureKind::kArc) {
        loop.segments.push_back(
            Arc{feature.center, feature.radius, feature.start_angle, feature.sweep_angle});
        out.chords.push_back({f});
        continue;
      }
      // A Bézier span: subdivide at halves until every piece's control
      // points are within delta of its chord (the piece is in their convex
      // hull: weights > 0) and its tangent cone is narrow.
      struct Piece {
        bezier_internal::HomogeneousBezier h;
        int depth;
        bool first, last;
      };
      std::vector<Piece> stack;
      stack.push_back({bezier_internal::MakeHomogeneous(feature.points.data(),
                                                        feature.weights.data(), feature.degree),
                       0, true, true});
      while (!stack.empty()) {
        const Piece piece = stack.back();
        stack.pop_back();
        const int n = piece.h.degree;
        const Vec2 p0 = bezier_internal::ControlPoint(piece.h, 0);
        const Vec2 pn = bezier_internal::ControlPoint(piece.h, n);
        bool flat = true;
        for (int k = 1; k < n && flat; ++k) {
          flat = ClosestPointOnLine(p0, pn, bezier_internal::ControlPoint(piece.h, k)).distance <=
                 delta;
        }
        const double alpha = flat ? TangentCone(piece.h) : 0.0;
        if (!flat || !(alpha <= kMaxConeHalfAngle)) {
          if (piece.depth < kMaxSplineDepth) {
            bezier_internal::HomogeneousBezier left, right;
            bezier_internal::Subdivide(piece.h, 0.5, &left, &right);
            stack.push_back({right, piece.depth + 1, false, piece.last});
            stack.push_back({left, piece.depth + 1, piece.first, false});
            continue;
          }
          if (!flat) return out;  // not within delta: no approximation
        }
        // The span's own end points, exactly, at its ends.
        const Vec2 a = piece.first ? feature.points.front() : p0;
        const Vec2 b = piece.last ? feature.points.back() : pn;
        if (!(a != b)) return out;
        loop.segments.push_back(Line{a, b});
        SplineChord chord{f, true};
        chord.cone = alpha <= kMaxConeHalfAngle;
        const Vec2 normal = LeftNormal(b - a) * side;
        chord.normal = std::atan2(normal.y, normal.x);
        chord.alpha = alpha;
        chord.first = piece.first;
        chord.last = piece.last;
        out.chords.push_back(chord);
      }
    }
  }
  const Box& bounds = boundary.bounds();
  const double scale = std::max({1.0, bounds.width(), bounds.height()});
  out.boundary = Boundary::Build(pocket, 1e-12 * scale);
  if (out.boundary.features().size() != out.chords.size()) return out;
  for (LoopId l = 0; l < boundary.loop_count(); ++l) {
    if (out.boundary.region_on_left(l) != boundary.region_on_left(l)) return out;
  }
  out.ok = true;
  return out;
}

// FeatureGrid is a uniform grid of buckets over the features' pieces
// (geometry_internal::CoverBoxes): Near lists, in increasing order, a
// superset of the features with a point at a distance in [inner, outer] of
// q, visiting only the buckets that meet that annulus.
class FeatureGrid {
 public:
  FeatureGrid(std::span<const Feature> features, double cell) {
    Box all;
    std::vector<std::vector<Box>> covers(features.size());
    for (uint32_t f = 0; f < features.size(); ++f) {
      geometry_internal::CoverBoxes(features[f], cell, &covers[f]);
      for (const Box& b : covers[f]) all.Extend(b);
    }
    count_ = static_cast<uint32_t>(features.size());
    if (all.empty()) return;
    pad_ = 1e-9 * std::max({1.0, all.width(), all.height()});
    origin_ = all.min - Vec2{pad_, pad_};
    cell_ = std::max({cell, all.width() / 256.0, all.height() / 256.0, pad_});
    nx_ = static_cast<int64_t>(std::floor((all.width() + 2.0 * pad_) / cell_)) + 1;
    ny_ = static_cast<int64_t>(std::floor((all.height() + 2.0 * pad_) / cell_)) + 1;
    std::vector<std::pair<int64_t, uint32_t>> entries;
    for (uint32_t f = 0; f < features.size(); ++f) {
      int64_t last = -1;
      for (const Box& b0 : covers[f]) {
        const Box b = b0.Inflated(pad_);
        for (int64_t j = Clip(b.min.y - origin_.y, ny_); j <= Clip(b.max.y - origin_.y, ny_); ++j) {
          for (int64_t i = Clip(b.min.x - origin_.x, nx_); i <= Clip(b.max.x - origin_.x, nx_);
               ++i) {
            const int64_t k = j * nx_ + i;
            if (k != last) entries.push_back({k, f});
            last = k;
          }
        }
      }
    }
    std::sort(entries.begin(), entries.end());
    entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
    begin_.assign(static_cast<size_t>(nx_ * ny_) + 1, 0);
    for (const auto& e : entries) ++begin_[e.first + 1];
    for (size_t k = 1; k < begin_.size(); ++k) begin_[k] += begin_[k - 1];
    items_.reserve(entries.size());
    for (const auto& e : entries) items_.push_back(e.second);
    stamp_.assign(features.size(), 0);
  }

  // Near fills `out` (sorted) and returns the buckets visited.
  uint64_t Near(Vec2 q, double inner, double outer, std::vector<uint32_t>* out) {
    out->clear();
    const int64_t i0 = Clip(q.x - outer - origin_.x, nx_), i1 = Clip(q.x + outer - origin_.x, nx_);
    const int64_t j0 = Clip(q.y - outer - origin_.y, ny_), j1 = Clip(q.y + outer - origin_.y, ny_);
    if (begin_.empty() || (i1 - i0 + 1) * (j1 - j0 + 1) > static_cast<int64_t>(count_)) {
      for (uint32_t f = 0; f < count_; ++f) out->push_back(f);  // the grid would cost more
      return 0;
    }
    ++epoch_;
    uint64_t visited = 0;
    const double lo = inner - 2.0 * pad_, hi = outer + 2.0 * pad_;
    // Row by row, only the buckets that meet the annulus lo <= |x - q| <=
    // hi: those meeting the outer disc's chord of the row, less those
    // inside the inner disc's chord at the row's far side (one bucket to
    // spare at each end of both).
    for (int64_t j = j0; j <= j1; ++j) {
      const double ya = origin_.y + static_cast<double>(j) * cell_;
      const double yb = origin_.y + static_cast<double>(j + 1) * cell_;
      const double dy_near = std::max({0.0, ya - q.y, q.y - yb});
      const double dy_far = std::max(std::abs(ya - q.y), std::abs(yb - q.y));
      if (dy_near > hi) continue;
      const double wx = std::sqrt(hi * hi - dy_near * dy_near) + pad_;
      const int64_t ia = std::max(i0, Clip(q.x - wx - origin_.x, nx_) - 1);
      const int64_t ib = std::min(i1, Clip(q.x + wx - origin_.x, nx_) + 1);
      // Buckets strictly between the ones holding q.x -+ wi lie inside the
      // inner disc (wi: its half chord at the row's far side).
      int64_t skip_a = ib + 1, skip_b = ib;
      if (lo > dy_far) {
        const double wi = std::sqrt(lo * lo - dy_far * dy_far) * (1.0 - 1e-12) - pad_;
        if (wi > 0.0) {
          skip_a = Clip(q.x - wi - origin_.x, nx_) + 2;
          skip_b = Clip(q.x + wi - origin_.x, nx_) - 2;
        }
      }
      for (int64_t i = ia; i <= ib; ++i) {
        if (i >= skip_a && i <= skip_b) {
          i = skip_b;
          continue;
        }
        ++visited;
        const int64_t k = j * nx_ + i;
        for (uint32_t p = begin_[k]; p < begin_[k + 1]; ++p) {
          const uint32_t f = items_[p];
          if (stamp_[f] == epoch_) continue;
          stamp_[f] = epoch_;
          out->push_back(f);
        }
      }
    }
    std::sort(out->begin(), out->end());
    return visited;
  }

 private:
  int64_t Clip(double v, int64_t n) const {
    const double k = std::floor(v / cell_);
    if (!(k > 0.0)) return 0;
    return k >= static_cast<double>(n - 1) ? n - 1 : static_cast<int64_t>(k);
  }

  uint32_t count_ = 0;
  double pad_ = 0.0;
  double cell_ = 1.0;
  Vec2 origin_;
  int64_t nx_ = 0, ny_ = 0;
  std::vector<uint32_t> begin_;
  std::vector<uint32_t> items_;
  std::vector<uint32_t> stamp_;
  uint32_t epoch_ = 0;
};

class Refiner {
 public:
  // `boundary` is what the refinement measures: the true boundary, or its
  // approximation (then `truth` is the true boundary, `chords` says what each
  // feature stands for and `eps` bounds |phi_true - phi| everywhere).
  Refiner(const Boundary& boundary, const Boundary& truth, const std::vector<SplineChord>* chords,
          double eps, const Box& box, double h, double level, const RefineLimits& limits,
          Vec2 shift)
      : b_(boundary),
        truth_(truth),
        chords_(chords),
        eps_(eps),
        features_(boundary.features()),
        max_leaf_(limits.max_leaf > 0.0 ? limits.max_leaf : h),
        level_(level),
        limits_(limits),
        grid_(boundary.features(), h) {
    // The joint at the start of every feature: the tangents arriving (the
    // previous feature's at its end) and leaving (design doc, "Joints").
    // Without splines only: an approximation's chord ends stand for points
    // of a true span, whose own cones are added as they are.
    if (chords_ == nullptr) {
      joint_in_.resize(features_.size());
      joint_stamp_.assign(features_.size(), 0);
      joint_out_.resize(features_.size());
      for (uint32_t f = 0; f < features_.size(); ++f) {
        joint_in_[f] = TangentAt(features_[b_.PreviousFeature(f)], 1.0);
        joint_out_[f] = TangentAt(features_[f], 0.0);
      }
    }
    const Box& bounds = truth.bounds();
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
    // A square's candidates are a subset of its parent's (design doc,
    // "Candidate index": a child's reach ball about its centre lies in the
    // parent's): `cand` is the range of pool_ holding the nearest ancestor's
    // list (empty: none yet, the feature grid is asked). The pool is a
    // stack: a square popped truncates it to its own range, dropping the
    // lists of its siblings' finished subtrees.
    struct Cell {
      int64_t i, j;  // lower-left corner, in units of the finest level
      int depth;
      uint32_t cand_begin = 0, cand_end = 0;
      bool inherited = false;
    };
    std::vector<Cell> stack = {{0, 0, 0}};
    pool_.clear();
    const double sqrt_half = std::sqrt(0.5);
    while (!stack.empty()) {
      const Cell cell = stack.back();
      stack.pop_back();
      pool_.resize(cell.cand_end);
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
      // Lipschitz: no point of the level in the closed square (of phi, and
      // of phi_true when it is within eps_ of phi). A square whose centre
      // has nothing within L + r (+ margins) is cleared by the bounded
      // search alone (|phi(c)| > L + r either side of the boundary).
      const double bound = level_ + r + eps_ + 2.0 * tiny_;
      const std::optional<BoundaryPoint> nearest = b_.NearestWithin(c, bound);
      if (!nearest) continue;
      const double phi_c = nearest->distance < std::numeric_limits<double>::infinity()
                               ? nearest->distance * b_.Side(c, *nearest)
                               : b_.SignedDistance(c);
      if (!(std::abs(phi_c - level_) <= r + eps_ + tiny_)) continue;
      bool certified = false;
      uint32_t cand_begin = cell.cand_begin, cand_end = cell.cand_end;
      bool inherited = cell.inherited;
      if (side <= max_leaf_ * (1.0 + 1e-12)) {
        const std::span<const uint32_t> from =
            inherited ? std::span<const uint32_t>(pool_.data() + cand_begin, cand_end - cand_begin)
                      : std::span<const uint32_t>();
        const Leaf leaf = Classify(lo, hi, c, phi_c, r, cell.depth >= depth_, inherited, from);
        if (leaf.measured && !leaf.ok) {
          // The children filter this square's list.
          cand_begin = static_cast<uint32_t>(pool_.size());
          pool_.insert(pool_.end(), leaf.features.begin(), leaf.features.end());
          cand_end = static_cast<uint32_t>(pool_.size());
          inherited = true;
        }
        if (leaf.ok) {
          if (!Crossings(lo, hi, cell.i, cell.j, span, leaf)) {
            return Fail(result, absl::StrCat(kDegenerate, " (or two crossings lie within ", tiny_,
                                             ") near (", c.x, ", ", c.y, ")"));
          }
          certified = true;
        } else if (leaf.spline) {
          // No cone for a spline's normals there (a cusp or a degenerate
          // control polygon): splitting cannot help.
          return Fail(result, absl::StrCat("a spline is near the level at (", c.x, ", ", c.y,
                                           "), and its normals could not be bounded there"));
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
        stack.push_back({cell.i + (k & 1) * half, cell.j + (k >> 1) * half, cell.depth + 1,
                         cand_begin, cand_end, inherited});
      }
    }
    result.leaves = leaves_;
    if (!Assemble(result)) return result;
    // Crossings alone (no follow_level): left on the approximation's level,
    // within eps of the true one (design doc, "Splines", Points).
    if (chords_ != nullptr && limits_.follow_level && !OntoTrueLevel(result)) return result;
    result.certified = true;
    result.measurements = measurements_;
    return result;
  }

 private:
  // Leaf is what Classify finds out about a square.
  struct Leaf {
    bool ok = false;
    bool spline = false;
    Vec2 e;                 // phi increases strictly along e in the square
    Vec2 cone_lo, cone_hi;  // unit: the extremes of the directions' arc
    bool measured = false;  // `features` is complete
    // every feature that is nearest somewhere in it (Classify's scratch:
    // valid until the next Classify)
    std::span<const uint32_t> features;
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
                      std::vector<Vec2>* directions) {
    if (SquaredNorm(p - c) > reach * reach) return true;
    if (box.Inflated(1e-12 * std::max(1.0, box.width())).Contains(p)) return false;
    for (int k = 0; k < 4; ++k) directions->push_back(corners[k] - p);
    return true;
  }

  // RayMeetsBox reports whether the ray from p along w meets `box` (slab
  // test; the caller inflates the box for rounding).
  static bool RayMeetsBox(Vec2 p, Vec2 w, const Box& box) {
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 2; ++axis) {
      const double o = axis == 0 ? p.x : p.y, d = axis == 0 ? w.x : w.y;
      const double a = axis == 0 ? box.min.x : box.min.y, b = axis == 0 ? box.max.x : box.max.y;
      if (d == 0.0) {
        if (o < a || o > b) return false;
        continue;
      }
      const double u = (a - o) / d, v = (b - o) / d;
      t0 = std::max(t0, std::min(u, v));
      t1 = std::min(t1, std::max(u, v));
    }
    return t0 <= t1;
  }

  // AddEnd adds the directions an end of feature f (its start, or its end)
  // can give to the square's points. With joint tangents (no splines), a
  // point p whose nearest boundary point is the joint z satisfies
  // (p - z)·t_out <= 0 and (p - z)·t_in >= 0 (else the distance decreases
  // along one of the two features from z; design doc, "Joints"): the
  // directions are those of the square met with that wedge W, whose cone
  // is generated by the corner directions in W and the rays of W's two
  // lines that meet the square. A convex corner of a fine polygon gives a
  // wedge as narrow as its turn; a concave one gives nothing on the
  // region's side. Otherwise every corner direction (AddCone).
  // A joint is measured once per square (the two features that share it
  // would add the same directions).
  bool AddEnd(uint32_t f, bool start, const Vec2 corners[4], const Box& box, Vec2 c, double reach,
              std::vector<Vec2>* directions) {
    const Feature& feature = features_[f];
    const Vec2 z = PointAt(feature, start ? 0.0 : 1.0);
    if (joint_in_.empty()) return AddCone(z, corners, box, c, reach, directions);
    const uint32_t joint = start ? f : b_.NextFeature(f);
    if (joint_stamp_[joint] == classify_epoch_) return true;
    joint_stamp_[joint] = classify_epoch_;
    if (SquaredNorm(z - c) > reach * reach) return true;
    const Box loose = box.Inflated(1e-12 * std::max(1.0, box.width()));
    if (loose.Contains(z)) return false;
    const Vec2 t_in = joint_in_[joint], t_out = joint_out_[joint];
    // Generous by 1e-9 (relative) at W's lines: more directions is safe.
    constexpr double kSlack = 1e-9;
    for (int k = 0; k < 4; ++k) {
      const Vec2 d = corners[k] - z;
      const double n = std::abs(d.x) + std::abs(d.y);  // >= |d|: generous
      if (Dot(d, t_out) <= kSlack * n && Dot(d, t_in) >= -kSlack * n) directions->push_back(d);
    }
    const Box wide = box.Inflated(1e-9 * std::max(1.0, box.width()));
    for (const Vec2 w : {LeftNormal(t_out), LeftNormal(t_out) * -1.0}) {
      if (Dot(w, t_in) >= -kSlack && RayMeetsBox(z, w, wide)) directions->push_back(w);
    }
    for (const Vec2 w : {LeftNormal(t_in), LeftNormal(t_in) * -1.0}) {
      if (Dot(w, t_out) <= kSlack && RayMeetsBox(z, w, wide)) directions->push_back(w);
    }
    return true;
  }

  // FeatureDistance is the distance from x to f: a line's from its squared
  // distance (one square root, within an ulp or two of ClosestPoint's),
  // anything else ClosestPoint's. Phi and PhiKeep measure with it alone, so
  // the same feature and point give the same double wherever they are met.
  static double FeatureDistance(const Feature& f, Vec2 x) {
    if (f.kind != FeatureKind::kLine) return ClosestPoint(f, x).distance;
    const Vec2 d = f.b - f.a;
    const double len2 = SquaredNorm(d);
    const double t = len2 > 0.0 ? std::clamp(Dot(x - f.a, d) / len2, 0.0, 1.0) : 0.0;
    return std::sqrt(SquaredNorm(x - (f.a + d * t)));
  }

  // WithinReach: the feature has a point within `reach` of c (a line by
  // squared distances, generous by 1e-12 relative; anything else by
  // ClosestPoint).
  static bool WithinReach(const Feature& f, Vec2 c, double reach) {
    if (f.kind != FeatureKind::kLine) return ClosestPoint(f, c).distance <= reach;
    const Vec2 d = f.b - f.a;
    const double len2 = SquaredNorm(d);
    const double t = len2 > 0.0 ? std::clamp(Dot(c - f.a, d) / len2, 0.0, 1.0) : 0.0;
    return SquaredNorm(c - (f.a + d * t)) <= reach * reach * (1.0 + 1e-12);
  }

  // Direction returns the unit vector at angle a.
  static Vec2 Direction(double a) { return {std::cos(a), std::sin(a)}; }

  // Classify decides whether the square [lo, hi] is a leaf (design doc,
  // "Leaves"): the candidate features (every feature that is nearest to some
  // point of it) and the cone of gradient directions they can give.
  // `inherited`: `from` is an ancestor's candidate list (a superset of
  // this square's); otherwise the feature grid gives one.
  Leaf Classify(Vec2 lo, Vec2 hi, Vec2 c, double phi_c, double r, bool finest, bool inherited,
                std::span<const uint32_t> from) {
    Leaf leaf;
    if (!(phi_c - r > eps_)) return leaf;  // the square may leave the region
    // With an approximation, the reach covers the true features' nearest
    // points too (design doc, "Splines": 1.5 eps = 3 delta more).
    const double reach = phi_c + 2.0 * r + 1.5 * eps_ + tiny_;
    ++classify_epoch_;
    if (!inherited) {
      grid_.Near(c, phi_c, reach, &near_);
      from = near_;
    }
    measurements_ += from.size();
    leaf_features_.clear();
    for (uint32_t f : from) {
      if (WithinReach(features_[f], c, reach)) leaf_features_.push_back(f);
    }
    leaf.features = leaf_features_;
    leaf.measured = true;
    const Box box{lo, hi};
    const Vec2 corners[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
    // Gradient directions (any length): `angles` always, `old_only` and
    // `new_only` as below.
    std::vector<Vec2>& angles = angles_;
    std::vector<Vec2>& old_only = old_only_;
    std::vector<Vec2>& new_only = new_only_;
    angles.clear();
    old_only.clear();
    new_only.clear();
    for (uint32_t f : leaf.features) {
      const Feature& feature = features_[f];
      if (feature.kind == FeatureKind::kBezier) {
        leaf.spline = true;
        return leaf;
      }
      if (chords_ != nullptr && (*chords_)[f].spline) {
        // The true span's directions on this chord's piece: its inward
        // normals (within alpha of the chord's), and the cones of the span's
        // own ends.
        const SplineChord& chord = (*chords_)[f];
        if (!chord.cone) {
          leaf.spline = true;
          return leaf;
        }
        angles.push_back(Direction(chord.normal - chord.alpha));
        angles.push_back(Direction(chord.normal + chord.alpha));
        if (chord.first && !AddCone(feature.a, corners, box, c, reach, &angles)) return leaf;
        if (chord.last && !AddCone(feature.b, corners, box, c, reach, &angles)) return leaf;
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
          if (left) angles.push_back(n);
          if (right) angles.push_back(n * -1.0);
        }
        if (tmin <= 0.0 && !AddEnd(f, true, corners, box, c, reach, &angles)) return leaf;
        if (tmax >= 1.0 && !AddEnd(f, false, corners, box, c, reach, &angles)) return leaf;
        continue;
      }
      // An arc: radial directions where the angle is within its span, the
      // cones of its ends elsewhere.
      const Vec2 z = feature.center;
      if (box.Inflated(tiny_).Contains(z)) {
        // The centre in the square (design doc, "Arc centres"): tried only
        // at the finest depth, so that a square the test certified before
        // is certified the same way. A point's foot inside the span is at
        // an angle of the span: the direction to the point is the span's
        // radial (outside the circle) or its opposite (inside).
        const double sweep = feature.sweep_angle;
        if (!finest || !(std::abs(sweep) < kPi - kConeMargin)) return leaf;
        double dmax = 0.0;
        for (const Vec2& q : corners) dmax = std::max(dmax, Distance(q, z));
        const int steps = 1 + static_cast<int>(std::abs(sweep) / (kPi / 8.0));
        for (int k = 0; k <= steps; ++k) {
          const double a = feature.start_angle + sweep * k / steps;
          angles.push_back(Direction(a) * -1.0);
          if (dmax > feature.radius) angles.push_back(Direction(a));
        }
        if (!AddCone(PointAt(feature, 0.0), corners, box, c, reach, &angles) ||
            !AddCone(PointAt(feature, 1.0), corners, box, c, reach, &angles)) {
          return leaf;
        }
        continue;
      }
      const double dmin = DistanceToBox(z, box);
      double dmax = 0.0;
      for (const Vec2& q : corners) dmax = std::max(dmax, Distance(q, z));
      // The square's angular range about z (< pi: z is outside it), from
      // the arc's start in its own direction: [umin, umax], or through 0
      // when it wraps.
      const double sweep = std::abs(feature.sweep_angle);
      const bool partial = sweep < 2.0 * kPi * (1.0 - 1e-12);
      const double sign = feature.sweep_angle >= 0.0 ? 1.0 : -1.0;
      double umin = std::numeric_limits<double>::infinity(), umax = -umin;
      bool radial = true, ends = false;
      if (partial) {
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
      if (radial && finest && partial) {
        // At the finest depth (design doc, "Arc centres"): only the radials
        // of the span's part of the square's angular range.
        const bool outside = dmax > feature.radius, inside = dmin < feature.radius;
        if (umax - umin < kPi) {
          const double u0 = std::max(0.0, umin - 1e-9), u1 = std::min(sweep, umax + 1e-9);
          const int steps = 1 + static_cast<int>((u1 - u0) / (kPi / 8.0));
          for (int k = 0; k <= steps && u1 >= u0; ++k) {
            const double a = feature.start_angle + sign * (u0 + (u1 - u0) * k / steps);
            if (outside) angles.push_back(Direction(a));
            if (inside) angles.push_back(Direction(a) * -1.0);
          }
          radial = false;
        } else {
          // The square's range holds the span's start direction (u wraps
          // through 0): the old generators (its corners' radials) go to
          // `old_only`, the span's part of the range to `new_only`; the
          // latter are tried only where the former fail (design doc, "Arc
          // centres").
          SpanRadials(feature, z, corners, c, outside, inside, &new_only);
          for (const Vec2& q : corners) {
            const Vec2 d = q - z;
            if (outside) old_only.push_back(d);
            if (inside) old_only.push_back(d * -1.0);
          }
          radial = false;
        }
      }
      if (radial) {
        const bool outside = dmax > feature.radius, inside = dmin < feature.radius;
        for (const Vec2& q : corners) {
          const Vec2 d = q - z;
          if (outside) angles.push_back(d);
          if (inside) angles.push_back(d * -1.0);
        }
      }
      if (ends && (!AddEnd(f, true, corners, box, c, reach, &angles) ||
                   !AddEnd(f, false, corners, box, c, reach, &angles))) {
        return leaf;
      }
    }
    std::optional<Cone> cone = ConeAxis(angles, old_only);
    if (!cone && !old_only.empty()) cone = ConeAxis(angles, new_only);
    if (cone) {
      leaf.e = cone->axis;
      leaf.cone_lo = cone->lo;
      leaf.cone_hi = cone->hi;
      leaf.ok = true;
    }
    return leaf;
  }

  // ConeAxis returns the unit axis of the smallest arc holding every
  // direction of `first` and `second` when that arc is narrower than pi -
  // kConeMargin (an open half-plane with the margin to spare), else nothing.
  // An arc narrower than pi holds the first direction d0, so it is [min,
  // max] of the directions' angles from d0 in (-pi, pi]: they are ordered by
  // a pseudo-angle (monotone in the angle, no trigonometry), and the arc's
  // width is measured once, between its two extreme directions.
  struct Cone {
    Vec2 axis;    // unit: the arc's bisector
    Vec2 lo, hi;  // unit: its two extreme directions
  };
  static std::optional<Cone> ConeAxis(std::span<const Vec2> first, std::span<const Vec2> second) {
    if (first.empty() && second.empty()) return std::nullopt;
    const Vec2 d0 = first.empty() ? second.front() : first.front();
    double pmin = 0.0, pmax = 0.0;
    Vec2 vmin = d0, vmax = d0;
    for (const std::span<const Vec2> part : {first, second}) {
      for (const Vec2 d : part) {
        const double x = Dot(d0, d), y = Cross(d0, d);
        const double s = std::abs(x) + std::abs(y);
        if (!(s > 0.0)) return std::nullopt;  // a zero or NaN direction
        // 0 along d0, 1 at a quarter turn, 2 at a half turn; negative
        // clockwise.
        const double p = y >= 0.0 ? 1.0 - x / s : x / s - 1.0;
        if (p < pmin) {
          pmin = p;
          vmin = d;
        } else if (p > pmax) {
          pmax = p;
          vmax = d;
        }
        if (pmax - pmin >= 2.0) return std::nullopt;  // half a turn or more
      }
    }
    const double width = std::atan2(Cross(vmin, vmax), Dot(vmin, vmax));
    if (!(width >= 0.0 && width < kPi - kConeMargin)) return std::nullopt;
    Cone cone;
    cone.lo = vmin / Norm(vmin);
    cone.hi = vmax / Norm(vmax);
    const Vec2 axis = cone.lo + cone.hi;
    cone.axis = axis / Norm(axis);
    return cone;
  }

  // SpanRadials adds the radials of an arc's span over the part of it in
  // the angular range of the square (corners, centre c) about the arc's
  // centre z, which lies outside the square (design doc, "Arc centres"):
  // the range is measured from the direction z -> c, where it cannot wrap
  // (it is narrower than pi and holds that direction), and met with the
  // span's copies shifted by multiples of 2 pi. Outward radials when the
  // square reaches outside the circle, inward when inside.
  static void SpanRadials(const Feature& arc, Vec2 z, const Vec2 corners[4], Vec2 c, bool outside,
                          bool inside, std::vector<Vec2>* out) {
    const Vec2 r = c - z;
    const double ref = std::atan2(r.y, r.x);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int k = 0; k < 4; ++k) {
      const Vec2 d = corners[k] - z;
      const double u = std::atan2(Cross(r, d), Dot(r, d));
      lo = std::min(lo, u);
      hi = std::max(hi, u);
    }
    lo -= 1e-9;
    hi += 1e-9;
    // The span counter-clockwise from s0, relative to ref.
    const double sweep = std::abs(arc.sweep_angle);
    const double from =
        arc.sweep_angle >= 0.0 ? arc.start_angle : arc.start_angle + arc.sweep_angle;
    const double s0 = std::remainder(from - ref, 2.0 * kPi);
    for (int k = -2; k <= 2; ++k) {
      const double u0 = std::max(lo, s0 + 2.0 * kPi * k);
      const double u1 = std::min(hi, s0 + sweep + 2.0 * kPi * k);
      if (!(u1 >= u0)) continue;
      const int steps = 1 + static_cast<int>((u1 - u0) / (kPi / 8.0));
      for (int j = 0; j <= steps; ++j) {
        const double a = ref + u0 + (u1 - u0) * j / steps;
        if (outside) out->push_back(Direction(a));
        if (inside) out->push_back(Direction(a) * -1.0);
      }
    }
  }

  // phi at x from `cand`, a list holding a nearest feature of x (a leaf's
  // candidates: exact in the leaf).
  double Phi(std::span<const uint32_t> cand, Vec2 x) {
    measurements_ += cand.size();
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t f : cand) best = std::min(best, FeatureDistance(features_[f], x));
    return best;
  }

  // PhiKeep is Phi(cand, x), and drops from `cand` every feature that is
  // nearest to no point within `reach` of x (design doc, "Candidate
  // index": d_f(x) > phi(x) + 2 reach, with 8 tiny_ to spare for rounding,
  // so that phi from the shorter list is the same double at those points).
  double PhiKeep(std::vector<uint32_t>& cand, Vec2 x, double reach) {
    measurements_ += cand.size();
    dist_.resize(cand.size());
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < cand.size(); ++k) {
      dist_[k] = FeatureDistance(features_[cand[k]], x);
      best = std::min(best, dist_[k]);
    }
    const double keep = best + 2.0 * reach + 8.0 * tiny_;
    size_t n = 0;
    for (size_t k = 0; k < cand.size(); ++k) {
      if (dist_[k] <= keep) cand[n++] = cand[k];
    }
    cand.resize(n);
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

  // EdgeKey names a leaf's edge in units of the finest level: the axis
  // held fixed (1: y), its coordinate there and the range of the other.
  struct EdgeKey {
    int axis;
    int64_t w, v0, v1;
    friend bool operator==(const EdgeKey&, const EdgeKey&) = default;
    template <typename H>
    friend H AbslHashValue(H h, const EdgeKey& k) {
      return H::combine(std::move(h), k.axis, k.w, k.v0, k.v1);
    }
  };
  struct Edge {
    int axis;
    double w, v0, v1;
    Vec2 inward;
    EdgeKey key;
  };

  // CornerPhi is phi at a corner of the finest level's lattice (`key`:
  // axis 2 and its indices), from candidates that hold a nearest feature of it
  // (the same double from any such list), kept for the leaves that share
  // the corner.
  double CornerPhi(const EdgeKey& key, Vec2 x, std::span<const uint32_t> cand) {
    auto [it, fresh] = corner_cache_.try_emplace(key, 0.0);
    if (fresh) it->second = Phi(cand, x);
    return it->second;
  }

  // EdgeLevel finds where the level crosses one edge of a leaf, as (v,
  // whether phi >= L after it in increasing v), in increasing v: a
  // geometric fact of the edge, the same from either leaf beside it (the
  // cache in Crossings keeps it for the second). False when a crossing
  // lies at a corner. The crossings lie on the candidates' offset lines
  // and circles: every change of the side of L along the edge is at one of
  // those breaks. Where every direction of the leaf's cone has a component
  // of at least sin(kConeMargin/2) along the edge, one way (design doc,
  // "Edges"), phi is strictly monotone on it: the corners' sides decide
  // whether it has a crossing, and a bisection over the breaks finds it.
  bool EdgeLevel(const Edge& edge, const Leaf& leaf, std::vector<std::pair<double, bool>>* out) {
    const Vec2 along = edge.axis == 1 ? Vec2{1.0, 0.0} : Vec2{0.0, 1.0};
    auto point = [&](double v) -> Vec2 {
      return edge.axis == 1 ? Vec2{v, edge.w} : Vec2{edge.w, v};
    };
    const double grow = std::sin(0.5 * kConeMargin);
    const double m0 = Dot(leaf.cone_lo, along), m1 = Dot(leaf.cone_hi, along);
    const bool monotone = (m0 >= grow && m1 >= grow) || (m0 <= -grow && m1 <= -grow);
    double phi0 = 0.0, phi1 = 0.0;
    if (monotone) {
      // A corner's key: its lattice indices (x, y).
      const auto corner = [&](int64_t v) {
        return edge.key.axis == 1 ? EdgeKey{2, v, edge.key.w, 0} : EdgeKey{2, edge.key.w, v, 0};
      };
      phi0 = CornerPhi(corner(edge.key.v0), point(edge.v0), leaf.features);
      phi1 = CornerPhi(corner(edge.key.v1), point(edge.v1), leaf.features);
      if (phi0 != level_ && phi1 != level_ && (phi0 >= level_) == (phi1 >= level_)) return true;
    }
    // The side of L at the edge's start and on each piece between breaks,
    // from the candidates that can be nearest on the edge; a point within
    // |phi(u) - L| of a point u already measured (less 8 tiny_ for
    // rounding) is on u's side (phi is 1-Lipschitz), unmeasured.
    edge_.assign(leaf.features.begin(), leaf.features.end());
    const double v_mid = 0.5 * (edge.v0 + edge.v1);
    const double phi_mid = PhiKeep(edge_, point(v_mid), 0.5 * (edge.v1 - edge.v0));
    double v_last = v_mid, phi_last = phi_mid;
    auto side = [&](double v) {
      for (const auto& [u, phi_u] : {std::pair{v_last, phi_last}, std::pair{v_mid, phi_mid}}) {
        if (std::abs(v - u) < std::abs(phi_u - level_) - 8.0 * tiny_) return phi_u >= level_;
      }
      v_last = v;
      phi_last = Phi(edge_, point(v));
      return phi_last >= level_;
    };
    std::vector<double>& breaks = breaks_;
    breaks.clear();
    // From the candidates left on the edge (PhiKeep above): only they can
    // be nearest there.
    for (uint32_t f : edge_) {
      const Feature& feature = features_[f];
      if (feature.kind == FeatureKind::kLine) {
        const Vec2 d = feature.b - feature.a;
        const double len = std::sqrt(SquaredNorm(d));
        if (len > 0.0) {
          const Vec2 n = LeftNormal(d) * (level_ / len);
          SegmentBreak(feature.a + n, feature.b + n, edge.axis, edge.w, &breaks);
          SegmentBreak(feature.a - n, feature.b - n, edge.axis, edge.w, &breaks);
        }
        CircleBreaks(feature.a, level_, edge.axis, edge.w, &breaks);
        CircleBreaks(feature.b, level_, edge.axis, edge.w, &breaks);
      } else {
        CircleBreaks(feature.center, feature.radius + level_, edge.axis, edge.w, &breaks);
        CircleBreaks(feature.center, std::abs(feature.radius - level_), edge.axis, edge.w, &breaks);
        CircleBreaks(PointAt(feature, 0.0), level_, edge.axis, edge.w, &breaks);
        CircleBreaks(PointAt(feature, 1.0), level_, edge.axis, edge.w, &breaks);
      }
    }
    std::erase_if(breaks, [&](double v) { return !(v > edge.v0 && v < edge.v1); });
    std::sort(breaks.begin(), breaks.end());
    if (monotone && phi0 != level_ && phi1 != level_) {
      // One crossing, at the start of the first piece (longer than tiny_)
      // on phi1's side: pieces before it are on phi0's.
      const bool after = phi1 >= level_;
      std::vector<double>& starts = starts_;  // the testable pieces' starts and ends
      std::vector<double>& ends = ends_;
      starts.clear();
      ends.clear();
      double last = edge.v0;
      for (size_t k = 0; k <= breaks.size(); ++k) {
        const double next = k < breaks.size() ? breaks[k] : edge.v1;
        if (next - last <= tiny_) continue;
        starts.push_back(last);
        ends.push_back(next);
        last = next;
      }
      if (starts.empty()) return false;
      size_t a = 0, b = starts.size() - 1;  // piece b is on `after`'s side (it ends at v1)
      if (!(ends.back() == edge.v1)) return false;
      while (a < b) {
        const size_t m = (a + b) / 2;
        if (side(0.5 * (starts[m] + ends[m])) == after) {
          b = m;
        } else {
          a = m + 1;
        }
      }
      if (a == 0) return false;  // the crossing at the corner v0 (or within tiny_ of it)
      out->push_back({starts[a], after});
      return true;
    }
    bool above = side(edge.v0);
    double last = edge.v0;
    for (size_t k = 0; k <= breaks.size(); ++k) {
      const double next = k < breaks.size() ? breaks[k] : edge.v1;
      if (next - last <= tiny_) {
        // A piece too short to test: the sides on either end must agree.
        continue;
      }
      const bool piece = side(0.5 * (last + next));
      if (piece != above) {
        if (last == edge.v0) return false;  // a crossing at a corner
        out->push_back({last, piece});
        above = piece;
      }
      last = next;
    }
    return side(edge.v1) == above;
  }

  // Crossings finds the level's crossings with the leaf's four edges (they
  // lie on the candidates' offset lines and circles: every change of the
  // side of L along an edge is at one of those breaks), pairs them across
  // e, and records the pieces. False when two crossings are too close to
  // tell apart.
  bool Crossings(Vec2 lo, Vec2 hi, int64_t i, int64_t j, int64_t span, const Leaf& leaf) {
    // Edges counter-clockwise: bottom, right, top, left; each a fixed
    // coordinate (axis 1: y, axis 0: x) and a range of the other, in
    // doubles and in units of the finest level (the cache's key: a
    // neighbour's edge has the same).
    const Edge edges[4] = {{1, lo.y, lo.x, hi.x, {0.0, 1.0}, {1, j, i, i + span}},
                           {0, hi.x, lo.y, hi.y, {-1.0, 0.0}, {0, i + span, j, j + span}},
                           {1, hi.y, lo.x, hi.x, {0.0, -1.0}, {1, j + span, i, i + span}},
                           {0, lo.x, lo.y, hi.y, {1.0, 0.0}, {0, i, j, j + span}}};
    std::vector<EdgeCrossing>& found = found_;
    found.clear();
    for (const Edge& edge : edges) {
      const Vec2 along = edge.axis == 1 ? Vec2{1.0, 0.0} : Vec2{0.0, 1.0};
      auto it = edge_cache_.find(edge.key);
      if (it == edge_cache_.end()) {
        const uint32_t begin = static_cast<uint32_t>(edge_pool_.size());
        if (!EdgeLevel(edge, leaf, &edge_pool_)) {
          edge_pool_.resize(begin);
          return false;
        }
        it = edge_cache_
                 .emplace(edge.key, std::pair{begin, static_cast<uint32_t>(edge_pool_.size())})
                 .first;
      }
      for (uint32_t k = it->second.first; k < it->second.second; ++k) {
        const auto [v, above] = edge_pool_[k];
        const Vec2 x = edge.axis == 1 ? Vec2{v, edge.w} : Vec2{edge.w, v};
        found.push_back({x, edge.inward, above ? along : along * -1.0});
      }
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
      if (limits_.follow_level) {
        Follow(lo, hi, leaf, crossings_[from].point, crossings_[to].point, &crossings_[from].inner);
      }
      crossings_[from].e = leaf.e;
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
    // phi - L increases strictly along e (by >= sin(kConeMargin/2) per
    // unit): regula falsi with the Illinois step on the bracket [t0, t1]
    // (a handful of steps where phi is smooth), stopping once the value is
    // within 1e-13·max(1, L) of the level, or the bracket below 1e-15 of
    // the leaf. Bisection where the ends do not bracket.
    const double width = 1e-15 * (hi.x - lo.x);
    const double close = 1e-13 * std::max(1.0, std::abs(level_));
    // Every evaluation drops the candidates nearest to no point of the
    // bracket (within t1 - t0 of the point; the bracket only shrinks).
    line_.assign(leaf.features.begin(), leaf.features.end());
    double f0 = PhiKeep(line_, m + leaf.e * t0, t1 - t0) - level_;
    double f1 = PhiKeep(line_, m + leaf.e * t1, t1 - t0) - level_;
    if (!(f0 < 0.0 && f1 >= 0.0)) {
      for (int iter = 0; iter < 64 && t1 - t0 > width; ++iter) {
        const double t = 0.5 * (t0 + t1);
        (PhiKeep(line_, m + leaf.e * t, t1 - t0) >= level_ ? t1 : t0) = t;
      }
      return m + leaf.e * (0.5 * (t0 + t1));
    }
    int side = 0;  // which end was kept last (Illinois halves its value)
    for (int iter = 0; iter < 100 && t1 - t0 > width; ++iter) {
      double t = t0 - f0 * (t1 - t0) / (f1 - f0);
      if (!(t > t0 && t < t1)) t = 0.5 * (t0 + t1);
      const double f = PhiKeep(line_, m + leaf.e * t, t1 - t0) - level_;
      if (std::abs(f) <= close) return m + leaf.e * t;
      if (f >= 0.0) {
        t1 = t;
        f1 = f;
        if (side == 1) f0 *= 0.5;
        side = 1;
      } else {
        t0 = t;
        f0 = f;
        if (side == -1) f1 *= 0.5;
        side = -1;
      }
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
        for (int64_t id = it->second; id >= 0; id = bucket_next_[id]) {
          if (Distance(crossings_[id].point, p) <= match_) return id;
        }
      }
    }
    const int64_t id = static_cast<int64_t>(crossings_.size());
    crossings_.push_back(Crossing{p, -1, -1, {}, {}});
    // The bucket's list: its head in bucket_, the rest through bucket_next_.
    auto [it, fresh] = bucket_.try_emplace(Key(qx, qy), id);
    bucket_next_.push_back(fresh ? -1 : it->second);
    it->second = id;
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
        axes_.resize(result.loops.size() + 1);
        axes_.back().insert(axes_.back().end(), 1 + crossings_[at].inner.size(), crossings_[at].e);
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
      // The crossings alone (no follow_level): no nearest features. With
      // splines OntoTrueLevel sets them, at the points it moves.
      if (chords_ != nullptr && limits_.follow_level) {
        loop.features.resize(loop.points.size());
        loop.params.resize(loop.points.size());
      }
      for (size_t k = 0; k < loop.points.size() && limits_.follow_level && chords_ == nullptr;
           ++k) {
        const BoundaryPoint q = truth_.Nearest(loop.points[k]);
        loop.features.push_back(q.feature);
        loop.params.push_back(q.t);
      }
      result.loops.push_back(std::move(loop));
    }
    return true;
  }

  // OntoTrueLevel moves every point of the approximation's level onto the
  // true level (design doc, "Splines", Points): p <- q + L·(p - q)/|p - q|
  // from its true nearest point q (exact where the nearest point stays q),
  // else by bisection on the true distance along its leaf's axis e, between
  // points where it is below and above L.
  bool OntoTrueLevel(RefineResult& result) {
    const double bound = eps_ / std::sin(0.5 * kConeMargin) + match_;
    const double close = 10.0 * tiny_;
    for (size_t l = 0; l < result.loops.size(); ++l) {
      RefinedLoop& loop = result.loops[l];
      for (size_t k = 0; k < loop.points.size(); ++k) {
        const Vec2 start = loop.points[k];
        Vec2 p = start;
        BoundaryPoint q = truth_.Nearest(p);
        bool on = std::abs(q.distance - level_) <= close;
        for (int iter = 0; iter < 2 && !on; ++iter) {
          const Vec2 d = p - q.point;
          const double len = Norm(d);
          if (!(len > 0.0)) break;
          p = q.point + d * (level_ / len);
          q = truth_.Nearest(p);
          ++measurements_;
          on = std::abs(q.distance - level_) <= close;
        }
        if (!on || !(Distance(p, start) <= bound)) {
          const Vec2 e = axes_[l][k];
          on = false;
          for (double span = bound; span <= 8.0 * bound && !on; span *= 2.0) {
            double t0 = -span, t1 = span;
            measurements_ += 2;
            if (!(truth_.SignedDistance(start + e * t0) < level_) ||
                !(truth_.SignedDistance(start + e * t1) > level_)) {
              continue;
            }
            for (int iter = 0; iter < 100; ++iter) {
              const double t = 0.5 * (t0 + t1);
              p = start + e * t;
              q = truth_.Nearest(p);
              ++measurements_;
              if (std::abs(q.distance - level_) <= close) {
                on = true;
                break;
              }
              (q.distance > level_ ? t1 : t0) = t;
            }
          }
        }
        if (!on || !(truth_.SignedDistance(p) > 0.0)) {
          Fail(result, absl::StrCat("a point of the approximated level near (", start.x, ", ",
                                    start.y, ") does not move onto the exact offset"));
          return false;
        }
        loop.points[k] = p;
        loop.features[k] = q.feature;
        loop.params[k] = q.t;
      }
      double area = 0.0;
      for (size_t k = 0; k < loop.points.size(); ++k) {
        area += Cross(loop.points[k], loop.points[(k + 1) % loop.points.size()]);
      }
      loop.signed_area = 0.5 * area;
    }
    return true;
  }

  const Boundary& b_;
  const Boundary& truth_;
  const std::vector<SplineChord>* chords_;
  double eps_;
  std::span<const Feature> features_;
  double max_leaf_;
  double level_;
  RefineLimits limits_;
  FeatureGrid grid_;
  std::vector<uint32_t> near_;
  std::vector<uint32_t> leaf_features_;             // Classify: the square's candidates
  std::vector<EdgeCrossing> found_;                 // Crossings: the leaf's, before pairing
  std::vector<uint32_t> pool_;                      // Run: the ancestors' candidate lists (a stack)
  std::vector<Vec2> angles_, old_only_, new_only_;  // Classify's directions
  std::vector<Vec2> joint_in_, joint_out_;          // AddEnd's tangents, per joint
  std::vector<uint64_t> joint_stamp_;               // AddEnd: the square that measured it last
  uint64_t classify_epoch_ = 0;
  std::vector<uint32_t> edge_;  // Crossings: one edge's candidates
  std::vector<uint32_t> line_;  // OnLevel: the bracket's candidates
  std::vector<double> dist_;    // PhiKeep's distances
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
  std::vector<std::vector<Vec2>> axes_;            // per loop point: its leaf's axis e
  absl::flat_hash_map<uint64_t, int64_t> bucket_;  // Intern: a bucket's newest crossing
  std::vector<int64_t> bucket_next_;               // per crossing: the bucket's next, or -1
  // Crossings' edges, each its range of edge_pool_; CornerPhi's values.
  absl::flat_hash_map<EdgeKey, std::pair<uint32_t, uint32_t>> edge_cache_;
  std::vector<std::pair<double, bool>> edge_pool_;
  absl::flat_hash_map<EdgeKey, double> corner_cache_;
  std::vector<double> breaks_, starts_, ends_;  // EdgeLevel's scratch
};

}  // namespace

RefineResult RefineLevel(const Boundary& boundary, const Box& box, double h, double level,
                         const RefineLimits& limits) {
  if (!(h > 0.0) || !(level > 0.0) || box.empty() || !std::isfinite(h)) {
    RefineResult result;
    result.note = "no refinement for this grid or level";
    return result;
  }
  // Splines: the refinement runs on chords within delta of them (design
  // doc, "Splines"), with the band widened by eps = 2 delta.
  const bool splines = std::any_of(boundary.features().begin(), boundary.features().end(),
                                   [](const Feature& f) { return f.kind == FeatureKind::kBezier; });
  Approximation approx;
  double eps = 0.0;
  if (splines) {
    approx = Approximate(boundary, limits.min_cell / 8.0);
    if (!approx.ok) {
      RefineResult result;
      result.note = "a spline could not be approximated within the tolerance for the refinement";
      return result;
    }
    eps = 2.0 * approx.delta;
    if (!(level > 2.0 * eps)) {
      RefineResult result;
      result.note = "the level is within the tolerance of a spline boundary";
      return result;
    }
  }
  const Boundary& measured = splines ? approx.boundary : boundary;
  const std::vector<SplineChord>* chords = splines ? &approx.chords : nullptr;
  // A level that meets a square's corner exactly (or touches an edge) is
  // tried once more on squares shifted by another fraction of h.
  RefineResult first = Refiner(measured, boundary, chords, eps, box, h, level, limits,
                               Vec2{0.3183098861837907, 0.2718281828459045} * h)
                           .Run();
  if (first.certified || first.note.rfind(kDegenerate, 0) != 0) return first;
  RefineResult second = Refiner(measured, boundary, chords, eps, box, h, level, limits,
                                Vec2{0.5772156649015329, 0.6180339887498949} * h)
                            .Run();
  second.cells += first.cells;
  second.measurements += first.measurements;
  return second;
}

}  // namespace pocketing::internal
