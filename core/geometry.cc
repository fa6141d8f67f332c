// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// geometry.cc: evaluation, lengths, boxes and closest points of segments and
// features.
//
// Tolerances (lengths in the segment's unit, "size" = the diagonal of the
// feature's control box):
//  - closest points on Bézier spans: certified global to 1e-12·size by
//    branch-and-bound on the Bernstein coefficients of the squared distance,
//    then refined by safeguarded Newton to ~1e-15 in t;
//  - lengths of splines: adaptive 16-point Gauss-Legendre, relative error
//    <= 1e-12 (absolute 1e-14·control polygon length per span);
//  - boxes of splines: contain the curve and exceed the tightest box by at
//    most 1e-10·size per side;
//  - bulges with |bulge| < 1e-8 are straight (they deviate from their chord by
//    less than 5e-9·chord, below the rounding error of the arc form).

#include "core/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/internal/bezier.h"
#include "core/internal/geometry_internal.h"

namespace pocketing {
namespace {

using bezier_internal::Evaluate;
using bezier_internal::HomogeneousBezier;
using bezier_internal::kMaxBernsteinDegree;
using bezier_internal::kMaxBezierDegree;

constexpr double kPi = 3.14159265358979323846264338327950288;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// kStraightBulge: bulges smaller than this in magnitude are straight pieces.
constexpr double kStraightBulge = 1e-8;

// kMaxSweep: the largest accepted |sweep| (2·pi plus a few ulps, so that
// 2*M_PI computed any usual way is a full circle).
constexpr double kMaxSweep = kTwoPi * (1.0 + 8.0 * kEps);

double Clamp(double t, double lo, double hi) { return t > lo ? (t < hi ? t : hi) : lo; }
double Clamp01(double t) { return Clamp(t, 0.0, 1.0); }

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Indexed(const char* field, size_t i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

// ---------------------------------------------------------------------------
// Gauss-Legendre quadrature.

constexpr int kGaussOrder = 16;

struct GaussRule {
  double x[kGaussOrder];  // nodes on [-1, 1]
  double w[kGaussOrder];
};

// Gauss16 returns the 16-point Gauss-Legendre rule, computed once by Newton's
// method on the Legendre polynomial (nodes exact to ~1e-16).
const GaussRule& Gauss16() {
  static const GaussRule rule = [] {
    GaussRule r{};
    const int n = kGaussOrder;
    for (int i = 0; i < n; ++i) {
      double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
      double dp = 1.0;
      for (int iter = 0; iter < 100; ++iter) {
        double p0 = 1.0, p1 = x;
        for (int k = 1; k < n; ++k) {
          const double p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1.0);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-17) break;
      }
      r.x[i] = x;
      r.w[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    return r;
  }();
  return rule;
}

template <class F>
double GaussOn(const F& f, double a, double b) {
  const GaussRule& g = Gauss16();
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  double sum = 0.0;
  for (int i = 0; i < kGaussOrder; ++i) sum += g.w[i] * f(mid + half * g.x[i]);
  return sum * half;
}

// IntegrateAdaptive returns the integral of f over [a, b] with absolute error
// about <= abs_tol: each interval is accepted when its 16-point value agrees
// with the sum over its halves to abs_tol·(its share of [a, b]), or to the
// rounding level (64 ulps of the halves' magnitude). Work is bounded: depth
// <= 40 and at most 2048 splits (about 10^5 evaluations of f).
template <class F>
double IntegrateAdaptive(const F& f, double a, double b, double abs_tol) {
  if (!(b > a)) return 0.0;
  struct Item {
    double a, b, whole;
    int depth;
  };
  constexpr int kStack = 96;
  Item stack[kStack];
  int n = 0;
  double total = 0.0;
  constexpr int kStart = 4;
  for (int i = kStart - 1; i >= 0; --i) {
    const double lo = a + (b - a) * i / kStart;
    const double hi = i + 1 == kStart ? b : a + (b - a) * (i + 1) / kStart;
    stack[n++] = {lo, hi, GaussOn(f, lo, hi), 0};
  }
  int budget = 2048;
  while (n > 0) {
    const Item it = stack[--n];
    const double m = 0.5 * (it.a + it.b);
    const double l = GaussOn(f, it.a, m);
    const double r = GaussOn(f, m, it.b);
    const double err = std::abs(l + r - it.whole);
    const double allowed =
        std::max(abs_tol * (it.b - it.a) / (b - a), 64.0 * kEps * (std::abs(l) + std::abs(r)));
    if (!(err > allowed) || it.depth >= 40 || n + 2 > kStack || --budget < 0) {
      total += l + r;
      continue;
    }
    stack[n++] = {m, it.b, r, it.depth + 1};
    stack[n++] = {it.a, m, l, it.depth + 1};
  }
  return total;
}

// ---------------------------------------------------------------------------
// Arcs.

// AngleInSweep reports whether angle phi is reached by the arc from `start`
// through `sweep`.
bool AngleInSweep(double phi, double start, double sweep) {
  double u = phi - start;
  if (sweep < 0.0) u = -u;
  u -= kTwoPi * std::floor(u / kTwoPi);
  return u <= std::abs(sweep);
}

Vec2 ArcPoint(Vec2 center, double radius, double angle) {
  return center + Vec2{std::cos(angle), std::sin(angle)} * radius;
}

Box ArcBox(Vec2 center, double radius, double start, double sweep) {
  Box box;
  box.Extend(ArcPoint(center, radius, start));
  box.Extend(ArcPoint(center, radius, start + sweep));
  const Vec2 extremes[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  for (int k = 0; k < 4; ++k) {
    if (AngleInSweep(k * 0.5 * kPi, start, sweep)) box.Extend(center + extremes[k] * radius);
  }
  return box;
}

// BulgeArc is the arc of a polyline piece.
struct BulgeArc {
  Vec2 center;
  double radius = 0.0;
  double start_angle = 0.0;
  double sweep_angle = 0.0;
};

// MakeBulgeArc returns the arc from p0 to p1 with DXF bulge b (|b| >=
// kStraightBulge). The centre is offset from the chord midpoint along the
// chord's left normal by (1/b - b)/4 chords; radius = chord·(1/|b| + |b|)/4.
BulgeArc MakeBulgeArc(Vec2 p0, Vec2 p1, double b) {
  const Vec2 chord = p1 - p0;
  const double c = Norm(chord);
  BulgeArc arc;
  arc.center = (p0 + p1) * 0.5 + LeftNormal(chord) * ((1.0 / b - b) * 0.25);
  arc.radius = c * (1.0 / std::abs(b) + std::abs(b)) * 0.25;
  arc.start_angle = std::atan2(p0.y - arc.center.y, p0.x - arc.center.x);
  arc.sweep_angle = 4.0 * std::atan(b);
  return arc;
}

bool IsStraightBulge(double b) { return !(std::abs(b) >= kStraightBulge); }

double BulgeAt(const Polyline& pl, size_t piece) {
  return piece < pl.bulges.size() ? pl.bulges[piece] : 0.0;
}

// ---------------------------------------------------------------------------
// NURBS.

// NurbsShapeOk reports whether the sizes and degree allow evaluation (O(1)).
bool NurbsShapeOk(const Nurbs& c) {
  const int p = c.degree;
  const size_t n = c.control_points.size();
  if (p < 1 || p > kMaxBezierDegree) return false;
  if (n < static_cast<size_t>(p) + 1) return false;
  if (c.knots.size() != n + p + 1) return false;
  if (!c.weights.empty() && c.weights.size() != n) return false;
  return c.knots[p] < c.knots[n];
}

// FindSpan returns k in [p, n - 1] with knots[k] <= u < knots[k + 1] (u in the
// domain); at the domain's end, the last non-empty span.
size_t FindSpan(const Nurbs& c, double u) {
  const size_t p = c.degree, n = c.control_points.size();
  const auto first = c.knots.begin() + p, last = c.knots.begin() + n + 1;
  size_t k = static_cast<size_t>(std::upper_bound(first, last, u) - c.knots.begin());
  k = k == 0 ? 0 : k - 1;
  if (k < p) k = p;
  if (k >= n) k = n - 1;
  while (k > p && !(c.knots[k] < c.knots[k + 1])) --k;
  return k;
}

// NurbsPointAndDerivative evaluates the curve at u by de Boor's algorithm on
// the homogeneous control points.
void NurbsPointAndDerivative(const Nurbs& c, double u, Vec2* point, Vec2* derivative) {
  const int p = c.degree;
  const size_t k = FindSpan(c, u);
  const std::vector<double>& U = c.knots;
  double x[kMaxBezierDegree + 1], y[kMaxBezierDegree + 1], w[kMaxBezierDegree + 1];
  for (int j = 0; j <= p; ++j) {
    const size_t i = k - p + j;
    const double wi = c.weights.empty() ? 1.0 : c.weights[i];
    x[j] = c.control_points[i].x * wi;
    y[j] = c.control_points[i].y * wi;
    w[j] = wi;
  }
  double sx0 = 0.0, sy0 = 0.0, sw0 = 1.0, sx1 = 0.0, sy1 = 0.0, sw1 = 1.0;
  for (int r = 1; r <= p; ++r) {
    if (r == p) {
      sx0 = x[p - 1], sy0 = y[p - 1], sw0 = w[p - 1];
      sx1 = x[p], sy1 = y[p], sw1 = w[p];
    }
    for (int j = p; j >= r; --j) {
      const size_t i = k - p + j;
      const double a = (u - U[i]) / (U[i + p + 1 - r] - U[i]);
      x[j] = (1.0 - a) * x[j - 1] + a * x[j];
      y[j] = (1.0 - a) * y[j - 1] + a * y[j];
      w[j] = (1.0 - a) * w[j - 1] + a * w[j];
    }
  }
  const Vec2 pt{x[p] / w[p], y[p] / w[p]};
  if (point != nullptr) *point = pt;
  if (derivative != nullptr) {
    const double scale = p / (U[k + 1] - U[k]);
    const double dx = scale * (sx1 - sx0), dy = scale * (sy1 - sy0), dw = scale * (sw1 - sw0);
    *derivative = {(dx - pt.x * dw) / w[p], (dy - pt.y * dw) / w[p]};
  }
}

// NurbsSpans returns the rational Bézier spans of a NURBS curve (shape
// checked), one per non-empty knot span, by blossoming: control point m of
// span [U_k, U_k+1] is the blossom at (U_k x (p - m), U_k+1 x m), i.e. what
// Boehm insertion of both span ends to multiplicity p produces, computed
// locally in O(p^3) per span.
std::vector<Feature> NurbsSpans(const Nurbs& c, uint32_t segment_index) {
  std::vector<Feature> out;
  const int p = c.degree;
  const size_t n = c.control_points.size();
  const std::vector<double>& U = c.knots;
  const bool rational = !c.weights.empty();
  for (size_t k = p; k < n; ++k) {
    if (!(U[k] < U[k + 1])) continue;
    Feature f;
    f.kind = FeatureKind::kBezier;
    f.degree = p;
    f.points.resize(p + 1);
    f.weights.assign(p + 1, 1.0);
    f.segment_index = segment_index;
    f.source_begin = U[k];
    f.source_end = U[k + 1];
    for (int m = 0; m <= p; ++m) {
      double x[kMaxBezierDegree + 1], y[kMaxBezierDegree + 1], w[kMaxBezierDegree + 1];
      for (int j = 0; j <= p; ++j) {
        const size_t i = k - p + j;
        const double wi = rational ? c.weights[i] : 1.0;
        x[j] = c.control_points[i].x * wi;
        y[j] = c.control_points[i].y * wi;
        w[j] = wi;
      }
      for (int r = 1; r <= p; ++r) {
        const double xr = r <= p - m ? U[k] : U[k + 1];
        for (int j = p; j >= r; --j) {
          const size_t i = k - p + j;
          const double a = (xr - U[i]) / (U[i + p + 1 - r] - U[i]);
          x[j] = (1.0 - a) * x[j - 1] + a * x[j];
          y[j] = (1.0 - a) * y[j - 1] + a * y[j];
          w[j] = (1.0 - a) * w[j - 1] + a * w[j];
        }
      }
      f.points[m] = {x[p] / w[p], y[p] / w[p]};
      if (rational) f.weights[m] = w[p];
    }
    // Consecutive spans share their joint exactly.
    if (!out.empty()) f.points.front() = out.back().points.back();
    out.push_back(std::move(f));
  }
  return out;
}

// ---------------------------------------------------------------------------
// Bézier spans.

const double* WeightsOf(const Feature& f) {
  return f.weights.size() == f.points.size() ? f.weights.data() : nullptr;
}

bool BezierShapeOk(const Feature& f) {
  return f.degree >= 1 && f.degree <= kMaxBezierDegree &&
         f.points.size() == static_cast<size_t>(f.degree) + 1;
}

HomogeneousBezier HomogeneousOf(const Feature& f) {
  return bezier_internal::MakeHomogeneous(f.points.data(), WeightsOf(f), f.degree);
}

Box PointsBox(const std::vector<Vec2>& pts) {
  Box b;
  for (const Vec2& p : pts) b.Extend(p);
  return b;
}

double BoxDiagonal(const Box& b) { return b.empty() ? 0.0 : std::hypot(b.width(), b.height()); }

double PolygonLength(const std::vector<Vec2>& pts) {
  double l = 0.0;
  for (size_t i = 1; i < pts.size(); ++i) l += Distance(pts[i - 1], pts[i]);
  return l;
}

bezier_internal::BezierJet BezierJetAt(const Feature& f, double t) {
  bezier_internal::BezierJet jet = Evaluate(f.points.data(), WeightsOf(f), f.degree, t);
  if (t == 0.0) jet.point = f.points.front();
  if (t == 1.0) jet.point = f.points.back();
  return jet;
}

// DistanceSample is the squared distance g(t) = |C(t) - q|^2 at t with
// f = g'/2 = (C - q)·C' and fp = g''/2 = |C'|^2 + (C - q)·C''.
struct DistanceSample {
  double t = 0.0;
  Vec2 p;
  double g = kInf;
  double f = 0.0;
  double fp = 0.0;
};

DistanceSample SampleDistance(const Feature& ft, Vec2 q, double t) {
  const bezier_internal::BezierJet jet = BezierJetAt(ft, t);
  const Vec2 diff = jet.point - q;
  DistanceSample s;
  s.t = t;
  s.p = jet.point;
  s.g = SquaredNorm(diff);
  s.f = Dot(diff, jet.d1);
  s.fp = SquaredNorm(jet.d1) + Dot(diff, jet.d2);
  return s;
}

// LocalMinimize returns the smallest-distance point seen while searching a
// local minimum of the distance on [lo, hi] from t0: Newton-Raphson on
// g'(t) = 0, kept inside a bracket [a, b] with g' < 0 at a and > 0 at b
// (domain ends count as bracket ends until evaluated), bisecting when a step
// would leave the bracket or increase the distance. The result is never
// farther than the point at t0. At most 40 iterations.
DistanceSample LocalMinimize(const Feature& ft, Vec2 q, double lo, double hi, double t0) {
  double a = lo, b = hi;
  bool a_known = false, b_known = false;
  const DistanceSample seed = SampleDistance(ft, q, Clamp(t0, lo, hi));
  DistanceSample cur = seed;
  DistanceSample best = cur;
  for (int iter = 0; iter < 40; ++iter) {
    if (cur.f > 0.0) {
      b = cur.t;
      b_known = true;
    } else if (cur.f < 0.0) {
      a = cur.t;
      a_known = true;
    } else {
      break;  // stationary (or NaN: give up with the best so far)
    }
    if (b - a <= 4.0 * kEps * std::max(1.0, std::abs(a))) break;
    double next = 0.0;
    bool newton = false;
    if (cur.fp > 0.0) {
      const double step = cur.f / cur.fp;
      if (std::abs(step) <= 2.0 * kEps * std::max(1.0, std::abs(cur.t))) break;  // converged
      next = cur.t - step;
      newton = next > a && next < b;
    }
    if (!newton) {
      // The step leaves the bracket. If it heads for a domain end that was
      // never evaluated, that end may be the local minimum: test it. It is
      // one when g does not decrease into the domain there and is no larger
      // than here; otherwise a minimum lies between, and bisection finds it.
      if (cur.f > 0.0 && !a_known) {
        const DistanceSample e = SampleDistance(ft, q, lo);
        if (e.g < best.g) best = e;
        if (!(e.f < 0.0) && e.g <= cur.g) break;
        a_known = true;
      } else if (cur.f < 0.0 && !b_known) {
        const DistanceSample e = SampleDistance(ft, q, hi);
        if (e.g < best.g) best = e;
        if (!(e.f > 0.0) && e.g <= cur.g) break;
        b_known = true;
      }
      next = 0.5 * (a + b);
    }
    DistanceSample nx = SampleDistance(ft, q, next);
    if (newton && nx.g > cur.g * (1.0 + 1e-12)) {
      // Newton went uphill (beyond rounding): bisect the half-bracket on the
      // descent side.
      next = cur.f > 0.0 ? 0.5 * (a + cur.t) : 0.5 * (cur.t + b);
      nx = SampleDistance(ft, q, next);
    }
    const double step = std::abs(nx.t - cur.t);
    cur = nx;
    // Ties within rounding go to the later, more converged iterate.
    if (cur.g <= best.g * (1.0 + 4.0 * kEps)) best = cur;
    if (step <= 2.0 * kEps) break;
  }
  return best.g <= seed.g ? best : seed;
}

// GlobalBezier returns the global closest point of a Bézier span to q if it is
// closer than `upper` (else distance +inf).
//
// Branch and bound over subdivided pieces. On a piece, the squared distance is
// N(t)/V(t) with N = |A - q·W|^2 and V = W^2 (A, W the homogeneous numerator
// and weight), both Bernstein polynomials of degree 2p; V's coefficients are
// positive (weights > 0), so min_k N_k / V_k is a lower bound of the squared
// distance on the piece. The bound converges quadratically with the piece
// size and is exact where the distance is constant (q at the centre of an
// exact rational circle). Pieces whose bound is within eps = 1e-12·size of
// the best distance found are dropped; pieces of depth >= 2 are refined with
// LocalMinimize. t = 0, t = 1 and the best of 9 samples are always tried.
CurvePoint GlobalBezier(const Feature& ft, Vec2 q, double upper) {
  CurvePoint none{0.0, q, kInf};
  if (!BezierShapeOk(ft)) return none;
  const int d = ft.degree;
  const int m = 2 * d;
  const double* weights = WeightsOf(ft);
  const double size = BoxDiagonal(PointsBox(ft.points));
  const double eps_d = 1e-12 * size;

  DistanceSample best;
  best.t = -1.0;
  best.g = upper < kInf ? upper * upper : kInf;
  auto consider = [&best](const DistanceSample& s) {
    if (s.g < best.g) best = s;
  };
  auto pruned = [&best, eps_d](double lb) {
    return std::sqrt(std::max(lb, 0.0)) >= std::sqrt(best.g) - eps_d;
  };
  consider(SampleDistance(ft, q, 0.0));
  consider(SampleDistance(ft, q, 1.0));
  if (size == 0.0) {
    if (best.t < 0.0) return none;
    return {best.t, best.p, std::sqrt(best.g)};
  }

  struct Piece {
    double t0, t1, lb;
    int depth;
    double n[kMaxBernsteinDegree + 1];
    double v[kMaxBernsteinDegree + 1];
  };
  auto lower_bound = [m](const Piece& pc) {
    double lb = kInf;
    for (int k = 0; k <= m; ++k) lb = std::min(lb, pc.n[k] / pc.v[k]);
    return std::max(lb, 0.0);
  };
  Piece root;
  root.t0 = 0.0;
  root.t1 = 1.0;
  root.depth = 0;
  {
    double dx[kMaxBezierDegree + 1], dy[kMaxBezierDegree + 1], w[kMaxBezierDegree + 1];
    for (int i = 0; i <= d; ++i) {
      w[i] = weights != nullptr ? weights[i] : 1.0;
      dx[i] = w[i] * (ft.points[i].x - q.x);
      dy[i] = w[i] * (ft.points[i].y - q.y);
    }
    double tmp[kMaxBernsteinDegree + 1];
    bezier_internal::MultiplyBernstein(dx, dx, d, root.n);
    bezier_internal::MultiplyBernstein(dy, dy, d, tmp);
    for (int k = 0; k <= m; ++k) root.n[k] += tmp[k];
    bezier_internal::MultiplyBernstein(w, w, d, root.v);
  }
  root.lb = lower_bound(root);
  if (pruned(root.lb)) {
    if (best.t < 0.0) return none;
    return {best.t, best.p, std::sqrt(best.g)};
  }
  {
    // Seed: Newton from the best of 9 samples.
    DistanceSample seed = SampleDistance(ft, q, 0.5);
    for (int k = 1; k < 8; ++k) {
      if (k == 4) continue;
      const DistanceSample s = SampleDistance(ft, q, k / 8.0);
      if (s.g < seed.g) seed = s;
    }
    consider(seed);
    consider(LocalMinimize(ft, q, 0.0, 1.0, seed.t));
  }

  std::vector<Piece> heap;
  heap.reserve(64);
  auto cmp = [](const Piece& x, const Piece& y) { return x.lb > y.lb; };
  heap.push_back(root);
  constexpr int kMaxPops = 4096;
  constexpr int kMaxDepth = 48;
  for (int pops = 0; pops < kMaxPops && !heap.empty(); ++pops) {
    std::pop_heap(heap.begin(), heap.end(), cmp);
    const Piece pc = heap.back();
    heap.pop_back();
    if (pruned(pc.lb)) break;  // every remaining piece has a larger bound
    if (pc.depth >= 2) {
      double start;
      if (best.t >= pc.t0 && best.t <= pc.t1) {
        start = best.t;
      } else {
        int kmin = 0;
        for (int k = 1; k <= m; ++k) {
          if (pc.n[k] / pc.v[k] < pc.n[kmin] / pc.v[kmin]) kmin = k;
        }
        start = pc.t0 + (pc.t1 - pc.t0) * kmin / m;
      }
      consider(LocalMinimize(ft, q, pc.t0, pc.t1, start));
      if (pruned(pc.lb)) continue;
    }
    if (pc.depth >= kMaxDepth) continue;
    Piece left, right;
    left.t0 = pc.t0;
    left.t1 = right.t0 = 0.5 * (pc.t0 + pc.t1);
    right.t1 = pc.t1;
    left.depth = right.depth = pc.depth + 1;
    bezier_internal::SplitBernsteinHalf(pc.n, m, left.n, right.n);
    bezier_internal::SplitBernsteinHalf(pc.v, m, left.v, right.v);
    left.lb = lower_bound(left);
    right.lb = lower_bound(right);
    for (const Piece* child : {&left, &right}) {
      if (pruned(child->lb)) continue;
      heap.push_back(*child);
      std::push_heap(heap.begin(), heap.end(), cmp);
    }
  }
  if (best.t < 0.0) return none;
  return {best.t, best.p, std::sqrt(best.g)};
}

// BezierBox returns a box containing the span and within 1e-10·size of the
// tightest: the union of the control boxes of subdivided pieces, each piece
// split until its control box lies within the box of the curve points found
// so far grown by 1e-10·size (or depth 40, or after 4096 splits in all; only
// non-finite input gets near that).
Box BezierBox(const Feature& ft) {
  const Box control = PointsBox(ft.points);
  if (!BezierShapeOk(ft)) return control;
  const double eps = 1e-10 * std::max(control.width(), control.height());
  if (!(eps > 0.0)) return control;
  Box inner;
  for (int k = 0; k <= 16; ++k) inner.Extend(PointAt(ft, k / 16.0));
  Box result = inner;
  struct Item {
    HomogeneousBezier h;
    int depth;
  };
  constexpr int kStack = 48;
  Item stack[kStack];
  int n = 0;
  stack[n++] = {HomogeneousOf(ft), 0};
  int budget = 4096;
  while (n > 0) {
    const Item it = stack[--n];
    const Box cb = bezier_internal::ControlBox(it.h);
    const Box allowed = inner.Inflated(eps);
    const bool inside = cb.min.x >= allowed.min.x && cb.min.y >= allowed.min.y &&
                        cb.max.x <= allowed.max.x && cb.max.y <= allowed.max.y;
    if (inside || it.depth >= 40 || n + 2 > kStack || --budget < 0) {
      result.Extend(cb);
      continue;
    }
    HomogeneousBezier l, r;
    bezier_internal::Subdivide(it.h, 0.5, &l, &r);
    inner.Extend(bezier_internal::ControlPoint(r, 0));
    stack[n++] = {r, it.depth + 1};
    stack[n++] = {l, it.depth + 1};
  }
  result.Extend(inner);
  return result;
}

double BezierLength(const Feature& ft) {
  if (!BezierShapeOk(ft)) return 0.0;
  const double poly = PolygonLength(ft.points);
  if (!(poly > 0.0)) return 0.0;
  auto speed = [&ft](double t) {
    return Norm(Evaluate(ft.points.data(), WeightsOf(ft), ft.degree, t).d1);
  };
  return IntegrateAdaptive(speed, 0.0, 1.0, 1e-14 * poly);
}

// BezierLengthBetween returns the arc length of the span over [t0, t1].
double BezierLengthBetween(const Feature& ft, double t0, double t1, double abs_tol) {
  auto speed = [&ft](double t) {
    return Norm(Evaluate(ft.points.data(), WeightsOf(ft), ft.degree, t).d1);
  };
  return IntegrateAdaptive(speed, t0, t1, abs_tol);
}

// ---------------------------------------------------------------------------
// Segment -> features.

Feature LineFeature(Vec2 a, Vec2 b, uint32_t segment_index, double s0, double s1) {
  Feature f;
  f.kind = FeatureKind::kLine;
  f.a = a;
  f.b = b;
  f.segment_index = segment_index;
  f.source_begin = s0;
  f.source_end = s1;
  return f;
}

Feature ArcFeature(Vec2 center, double radius, double start, double sweep, uint32_t segment_index,
                   double s0, double s1) {
  Feature f;
  f.kind = FeatureKind::kArc;
  f.center = center;
  f.radius = radius;
  f.start_angle = start;
  f.sweep_angle = sweep;
  f.segment_index = segment_index;
  f.source_begin = s0;
  f.source_end = s1;
  return f;
}

Feature PolylinePiece(const Polyline& pl, size_t i, uint32_t segment_index) {
  const Vec2 p0 = pl.points[i], p1 = pl.points[i + 1];
  const double b = BulgeAt(pl, i);
  const double s0 = static_cast<double>(i), s1 = static_cast<double>(i + 1);
  if (IsStraightBulge(b)) return LineFeature(p0, p1, segment_index, s0, s1);
  const BulgeArc arc = MakeBulgeArc(p0, p1, b);
  return ArcFeature(arc.center, arc.radius, arc.start_angle, arc.sweep_angle, segment_index, s0,
                    s1);
}

Feature CubicFeature(const CubicBezier& c, uint32_t segment_index) {
  Feature f;
  f.kind = FeatureKind::kBezier;
  f.degree = 3;
  f.points = {c.p0, c.p1, c.p2, c.p3};
  f.weights = {1.0, 1.0, 1.0, 1.0};
  f.segment_index = segment_index;
  return f;
}

// PolylinePieceAt returns the piece index and local parameter for t.
size_t PolylinePieceAt(const Polyline& pl, double t, double* local) {
  const size_t pieces = pl.points.size() - 1;
  t = Clamp(t, 0.0, static_cast<double>(pieces));
  size_t i = static_cast<size_t>(std::floor(t));
  if (i >= pieces) i = pieces - 1;
  *local = t - static_cast<double>(i);
  return i;
}

Box FeaturesBox(const std::vector<Feature>& fs) {
  Box b;
  for (const Feature& f : fs) b.Extend(BoundingBox(f));
  return b;
}

}  // namespace

// ---------------------------------------------------------------------------
// Segments.

Interval ParameterDomain(const Segment& segment) {
  if (const auto* n = std::get_if<Nurbs>(&segment)) {
    const size_t cp = n->control_points.size();
    if (n->degree < 0 || n->knots.size() <= cp || static_cast<size_t>(n->degree) >= cp) {
      return {0.0, 0.0};
    }
    return {n->knots[n->degree], n->knots[cp]};
  }
  if (const auto* pl = std::get_if<Polyline>(&segment)) {
    return {0.0, pl->points.empty() ? 0.0 : static_cast<double>(pl->points.size() - 1)};
  }
  return {0.0, 1.0};
}

Vec2 PointAt(const Segment& segment, double t) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      t = Clamp01(t);
      return l.start * (1.0 - t) + l.end * t;
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      return ArcPoint(a.center, a.radius, a.start_angle + Clamp01(t) * a.sweep_angle);
    }
    case 2: {
      const CubicBezier& c = std::get<CubicBezier>(segment);
      t = Clamp01(t);
      if (t == 0.0) return c.p0;
      if (t == 1.0) return c.p3;
      const Vec2 pts[4] = {c.p0, c.p1, c.p2, c.p3};
      return Evaluate(pts, nullptr, 3, t).point;
    }
    case 3: {
      const Nurbs& n = std::get<Nurbs>(segment);
      if (!NurbsShapeOk(n)) return {kNaN, kNaN};
      const Interval dom = ParameterDomain(segment);
      Vec2 p;
      NurbsPointAndDerivative(n, Clamp(t, dom.begin, dom.end), &p, nullptr);
      return p;
    }
    default: {
      const Polyline& pl = std::get<Polyline>(segment);
      if (pl.points.empty()) return {kNaN, kNaN};
      if (pl.points.size() == 1) return pl.points[0];
      double s;
      const size_t i = PolylinePieceAt(pl, t, &s);
      return PointAt(PolylinePiece(pl, i, 0), s);
    }
  }
}

Vec2 DerivativeAt(const Segment& segment, double t) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      return l.end - l.start;
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      const double th = a.start_angle + Clamp01(t) * a.sweep_angle;
      return Vec2{-std::sin(th), std::cos(th)} * (a.radius * a.sweep_angle);
    }
    case 2: {
      const CubicBezier& c = std::get<CubicBezier>(segment);
      const Vec2 pts[4] = {c.p0, c.p1, c.p2, c.p3};
      return Evaluate(pts, nullptr, 3, Clamp01(t)).d1;
    }
    case 3: {
      const Nurbs& n = std::get<Nurbs>(segment);
      if (!NurbsShapeOk(n)) return {kNaN, kNaN};
      const Interval dom = ParameterDomain(segment);
      Vec2 d;
      NurbsPointAndDerivative(n, Clamp(t, dom.begin, dom.end), nullptr, &d);
      return d;
    }
    default: {
      const Polyline& pl = std::get<Polyline>(segment);
      if (pl.points.size() < 2) return {kNaN, kNaN};
      double s;
      const size_t i = PolylinePieceAt(pl, t, &s);
      return DerivativeAt(PolylinePiece(pl, i, 0), s);
    }
  }
}

Vec2 StartPoint(const Segment& segment) { return PointAt(segment, ParameterDomain(segment).begin); }
Vec2 EndPoint(const Segment& segment) { return PointAt(segment, ParameterDomain(segment).end); }

double Length(const Segment& segment) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      return Distance(l.start, l.end);
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      return std::abs(a.radius * a.sweep_angle);
    }
    case 2:
      return BezierLength(CubicFeature(std::get<CubicBezier>(segment), 0));
    default: {
      double total = 0.0;
      for (const Feature& f : Decompose(segment, 0)) total += Length(f);
      return total;
    }
  }
}

Box BoundingBox(const Segment& segment) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      Box b;
      b.Extend(l.start);
      b.Extend(l.end);
      return b;
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      return ArcBox(a.center, a.radius, a.start_angle, a.sweep_angle);
    }
    case 2:
      return BezierBox(CubicFeature(std::get<CubicBezier>(segment), 0));
    default:
      return FeaturesBox(Decompose(segment, 0));
  }
}

CurvePoint ClosestPoint(const Segment& segment, Vec2 q) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      return ClosestPointOnLine(l.start, l.end, q);
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      return ClosestPointOnArc(a.center, a.radius, a.start_angle, a.sweep_angle, q);
    }
    case 2:
      return ClosestPoint(CubicFeature(std::get<CubicBezier>(segment), 0), q);
    default: {
      std::vector<Feature> fs = Decompose(segment, 0);
      CurvePoint best{ParameterDomain(segment).begin, q, kInf};
      if (fs.empty()) {
        best.point = PointAt(segment, best.parameter);
        best.distance = Distance(q, best.point);
        return best;
      }
      // Visit the features nearest first so that the bound prunes the rest.
      std::vector<std::pair<double, size_t>> order;
      order.reserve(fs.size());
      for (size_t i = 0; i < fs.size(); ++i) {
        order.push_back({DistanceToBox(q, BoundingBox(fs[i])), i});
      }
      std::sort(order.begin(), order.end());
      for (const auto& [lb, i] : order) {
        if (lb >= best.distance) break;
        const CurvePoint c = geometry_internal::ClosestPointBelow(fs[i], q, best.distance);
        if (c.distance < best.distance) {
          best = c;
          best.parameter = ToSourceParameter(fs[i], c.parameter);
        }
      }
      return best;
    }
  }
}

Segment Reversed(const Segment& segment) {
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      return Line{l.end, l.start};
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      return Arc{a.center, a.radius, a.start_angle + a.sweep_angle, -a.sweep_angle};
    }
    case 2: {
      const CubicBezier& c = std::get<CubicBezier>(segment);
      return CubicBezier{c.p3, c.p2, c.p1, c.p0};
    }
    case 3: {
      Nurbs n = std::get<Nurbs>(segment);
      std::reverse(n.control_points.begin(), n.control_points.end());
      std::reverse(n.weights.begin(), n.weights.end());
      // u' = lo + hi - u keeps the domain [lo, hi].
      const Interval dom = ParameterDomain(segment);
      std::reverse(n.knots.begin(), n.knots.end());
      for (double& k : n.knots) k = dom.begin + dom.end - k;
      return n;
    }
    default: {
      const Polyline& pl = std::get<Polyline>(segment);
      Polyline r;
      r.points.assign(pl.points.rbegin(), pl.points.rend());
      if (!pl.bulges.empty() && pl.points.size() >= 2) {
        const size_t pieces = pl.points.size() - 1;
        r.bulges.resize(pieces);
        for (size_t j = 0; j < pieces; ++j) r.bulges[j] = -BulgeAt(pl, pieces - 1 - j);
      }
      return r;
    }
  }
}

namespace {

std::optional<SegmentDefect> Defect(std::string field, std::string message) {
  return SegmentDefect{std::move(field), std::move(message)};
}

// TooShort reports whether a length is zero, not finite or below min_length.
bool TooShort(double length, double min_length) {
  return !(length > 0.0) || !std::isfinite(length) || length < min_length;
}

std::optional<SegmentDefect> LineDefect(const Line& l, double min_length) {
  if (!IsFinite(l.start)) return Defect("line.start", "start point is not finite");
  if (!IsFinite(l.end)) return Defect("line.end", "end point is not finite");
  const double len = Distance(l.start, l.end);
  if (TooShort(len, min_length)) {
    return Defect("line.end", "line is shorter than the tolerance (length " + Num(len) + " < " +
                                  Num(min_length) + "): its end is at its start");
  }
  return std::nullopt;
}

std::optional<SegmentDefect> ArcDefect(const Arc& a, double min_length) {
  if (!IsFinite(a.center)) return Defect("arc.center", "center is not finite");
  if (!std::isfinite(a.radius)) return Defect("arc.radius", "radius is not finite");
  if (!std::isfinite(a.start_angle)) return Defect("arc.start_angle", "start angle is not finite");
  if (!std::isfinite(a.sweep_angle)) return Defect("arc.sweep_angle", "sweep angle is not finite");
  if (TooShort(a.radius, min_length)) {
    return Defect("arc.radius", "radius " + Num(a.radius) +
                                    " must be positive and at least the tolerance " +
                                    Num(min_length));
  }
  if (a.sweep_angle == 0.0) return Defect("arc.sweep_angle", "sweep angle is zero");
  if (std::abs(a.sweep_angle) > kMaxSweep) {
    return Defect("arc.sweep_angle",
                  "sweep angle " + Num(a.sweep_angle) + " exceeds a full turn (|sweep| <= 2*pi)");
  }
  const double len = std::abs(a.radius * a.sweep_angle);
  if (TooShort(len, min_length)) {
    return Defect("arc.sweep_angle", "arc is shorter than the tolerance (length " + Num(len) +
                                         " < " + Num(min_length) + ")");
  }
  if (!IsFinite(ArcPoint(a.center, a.radius, a.start_angle + a.sweep_angle))) {
    return Defect("arc.radius", "arc points overflow");
  }
  return std::nullopt;
}

std::optional<SegmentDefect> CubicDefect(const CubicBezier& c, double min_length) {
  const Vec2 pts[4] = {c.p0, c.p1, c.p2, c.p3};
  for (int i = 0; i < 4; ++i) {
    if (!IsFinite(pts[i])) {
      return Defect("cubic.p" + std::to_string(i), "control point is not finite");
    }
  }
  const double len = BezierLength(CubicFeature(c, 0));
  if (TooShort(len, min_length)) {
    return Defect("cubic", "cubic is collapsed to a point (length " + Num(len) + " < tolerance " +
                               Num(min_length) + ")");
  }
  return std::nullopt;
}

std::optional<SegmentDefect> NurbsDefect(const Nurbs& c, double min_length) {
  const size_t n = c.control_points.size();
  const int p = c.degree;
  if (p < 1 || p > kMaxBezierDegree) {
    return Defect("nurbs.degree", "degree " + std::to_string(p) + " is not in 1..10");
  }
  if (n < static_cast<size_t>(p) + 1) {
    return Defect("nurbs.control_points", "a degree-" + std::to_string(p) +
                                              " curve needs at least " + std::to_string(p + 1) +
                                              " control points, got " + std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!IsFinite(c.control_points[i])) {
      return Defect(Indexed("nurbs.control_points", i), "control point is not finite");
    }
  }
  if (c.knots.size() != n + p + 1) {
    return Defect("nurbs.knots", "expected " + std::to_string(n + p + 1) +
                                     " knots (control points + degree + 1), got " +
                                     std::to_string(c.knots.size()));
  }
  for (size_t i = 0; i < c.knots.size(); ++i) {
    if (!std::isfinite(c.knots[i])) return Defect(Indexed("nurbs.knots", i), "knot is not finite");
    if (i > 0 && c.knots[i] < c.knots[i - 1]) {
      return Defect(Indexed("nurbs.knots", i),
                    "knots decrease (" + Num(c.knots[i]) + " after " + Num(c.knots[i - 1]) + ")");
    }
  }
  if (!(c.knots[p] < c.knots[n])) {
    return Defect("nurbs.knots",
                  "empty parameter domain: knots[degree] = knots[n] = " + Num(c.knots[p]));
  }
  // A knot strictly inside the domain with multiplicity > degree makes the
  // curve discontinuous.
  for (size_t i = 0; i < c.knots.size();) {
    size_t j = i;
    while (j + 1 < c.knots.size() && c.knots[j + 1] == c.knots[i]) ++j;
    const bool interior = c.knots[i] > c.knots[p] && c.knots[i] < c.knots[n];
    if (interior && j - i + 1 > static_cast<size_t>(p)) {
      return Defect(Indexed("nurbs.knots", i),
                    "interior knot " + Num(c.knots[i]) + " has multiplicity " +
                        std::to_string(j - i + 1) + " > degree: the curve would break");
    }
    i = j + 1;
  }
  if (!c.weights.empty()) {
    if (c.weights.size() != n) {
      return Defect("nurbs.weights", "expected " + std::to_string(n) +
                                         " weights (one per control point) or none, got " +
                                         std::to_string(c.weights.size()));
    }
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(c.weights[i]) || !(c.weights[i] > 0.0)) {
        return Defect(Indexed("nurbs.weights", i),
                      "weight " + Num(c.weights[i]) + " must be positive and finite");
      }
    }
  }
  double len = 0.0;
  for (const Feature& f : NurbsSpans(c, 0)) {
    for (const Vec2& pt : f.points) {
      if (!IsFinite(pt)) return Defect("nurbs.weights", "curve points overflow");
    }
    len += BezierLength(f);
  }
  if (TooShort(len, min_length)) {
    return Defect("nurbs.control_points", "curve is collapsed to a point (length " + Num(len) +
                                              " < tolerance " + Num(min_length) + ")");
  }
  return std::nullopt;
}

std::optional<SegmentDefect> PolylineDefect(const Polyline& pl, double min_length) {
  const size_t n = pl.points.size();
  if (n < 2) {
    return Defect("polyline.points",
                  "a polyline needs at least 2 points, got " + std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!IsFinite(pl.points[i]))
      return Defect(Indexed("polyline.points", i), "point is not finite");
  }
  if (pl.bulges.size() > n - 1) {
    return Defect("polyline.bulges", "at most " + std::to_string(n - 1) +
                                         " bulges (one per piece), got " +
                                         std::to_string(pl.bulges.size()));
  }
  for (size_t i = 0; i < pl.bulges.size(); ++i) {
    if (!std::isfinite(pl.bulges[i])) {
      return Defect(Indexed("polyline.bulges", i), "bulge is not finite");
    }
  }
  for (size_t i = 0; i + 1 < n; ++i) {
    const double chord = Distance(pl.points[i], pl.points[i + 1]);
    if (TooShort(chord, min_length)) {
      return Defect(Indexed("polyline.points", i + 1),
                    "piece " + std::to_string(i) + " is shorter than the tolerance (points " +
                        std::to_string(i) + " and " + std::to_string(i + 1) + " are " + Num(chord) +
                        " apart, tolerance " + Num(min_length) + ")");
    }
    const double b = BulgeAt(pl, i);
    if (!IsStraightBulge(b)) {
      const BulgeArc arc = MakeBulgeArc(pl.points[i], pl.points[i + 1], b);
      if (!std::isfinite(arc.radius) || !IsFinite(arc.center)) {
        return Defect(Indexed("polyline.bulges", i), "bulge makes an arc too large to represent");
      }
      // The arc's points are computed from its centre, so a radius beyond
      // 1e12 times the tolerance cannot put them within the tolerance of the
      // given points (CheckPocket's rule for coordinates).
      if (min_length > 0.0 && arc.radius > 1e12 * min_length) {
        return Defect(Indexed("polyline.bulges", i),
                      "bulge " + Num(b) + " makes an arc of radius " + Num(arc.radius) +
                          ", beyond 1e12 times the tolerance " + Num(min_length) +
                          ": its points cannot be computed to the tolerance");
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<SegmentDefect> FindDefect(const Segment& segment, double min_length) {
  switch (segment.index()) {
    case 0:
      return LineDefect(std::get<Line>(segment), min_length);
    case 1:
      return ArcDefect(std::get<Arc>(segment), min_length);
    case 2:
      return CubicDefect(std::get<CubicBezier>(segment), min_length);
    case 3:
      return NurbsDefect(std::get<Nurbs>(segment), min_length);
    default:
      return PolylineDefect(std::get<Polyline>(segment), min_length);
  }
}

std::vector<Feature> Decompose(const Segment& segment, uint32_t segment_index) {
  std::vector<Feature> out;
  switch (segment.index()) {
    case 0: {
      const Line& l = std::get<Line>(segment);
      out.push_back(LineFeature(l.start, l.end, segment_index, 0.0, 1.0));
      break;
    }
    case 1: {
      const Arc& a = std::get<Arc>(segment);
      out.push_back(
          ArcFeature(a.center, a.radius, a.start_angle, a.sweep_angle, segment_index, 0.0, 1.0));
      break;
    }
    case 2:
      out.push_back(CubicFeature(std::get<CubicBezier>(segment), segment_index));
      break;
    case 3: {
      const Nurbs& n = std::get<Nurbs>(segment);
      if (NurbsShapeOk(n)) out = NurbsSpans(n, segment_index);
      break;
    }
    default: {
      const Polyline& pl = std::get<Polyline>(segment);
      for (size_t i = 0; i + 1 < pl.points.size(); ++i) {
        out.push_back(PolylinePiece(pl, i, segment_index));
      }
      break;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Features.

Vec2 PointAt(const Feature& f, double t) {
  t = Clamp01(t);
  switch (f.kind) {
    case FeatureKind::kLine:
      return f.a * (1.0 - t) + f.b * t;
    case FeatureKind::kArc:
      return ArcPoint(f.center, f.radius, f.start_angle + t * f.sweep_angle);
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return {kNaN, kNaN};
  return BezierJetAt(f, t).point;
}

Vec2 DerivativeAt(const Feature& f, double t) {
  t = Clamp01(t);
  switch (f.kind) {
    case FeatureKind::kLine:
      return f.b - f.a;
    case FeatureKind::kArc: {
      const double th = f.start_angle + t * f.sweep_angle;
      return Vec2{-std::sin(th), std::cos(th)} * (f.radius * f.sweep_angle);
    }
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return {kNaN, kNaN};
  return Evaluate(f.points.data(), WeightsOf(f), f.degree, t).d1;
}

Vec2 TangentAt(const Feature& f, double t) {
  t = Clamp01(t);
  switch (f.kind) {
    case FeatureKind::kLine:
      return Normalized(f.b - f.a);
    case FeatureKind::kArc: {
      const double th = f.start_angle + t * f.sweep_angle;
      const Vec2 dir{-std::sin(th), std::cos(th)};
      return f.sweep_angle < 0.0 ? -dir : dir;
    }
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return {};
  const double scale = BoxDiagonal(PointsBox(f.points));
  const Vec2 d1 = Evaluate(f.points.data(), WeightsOf(f), f.degree, t).d1;
  const double speed = Norm(d1);
  if (speed > 1e-9 * scale) return d1 / speed;
  // The derivative vanishes: the direction of travel is that of the first
  // control point of the piece starting at t that differs from its start
  // (the last one before the end of the piece ending at t when t = 1).
  const HomogeneousBezier h = HomogeneousOf(f);
  const double tiny = 1e-13 * scale;
  if (t < 1.0) {
    HomogeneousBezier right;
    bezier_internal::Subdivide(h, t, nullptr, &right);
    const Vec2 p0 = bezier_internal::ControlPoint(right, 0);
    for (int k = 1; k <= f.degree; ++k) {
      const Vec2 v = bezier_internal::ControlPoint(right, k) - p0;
      if (Norm(v) > tiny) return Normalized(v);
    }
  } else {
    const Vec2 pn = f.points.back();
    for (int k = f.degree - 1; k >= 0; --k) {
      const Vec2 v = pn - f.points[k];
      if (Norm(v) > tiny) return Normalized(v);
    }
  }
  return Normalized(f.points.back() - f.points.front());
}

Vec2 StartPoint(const Feature& f) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return f.a;
    case FeatureKind::kArc:
      return ArcPoint(f.center, f.radius, f.start_angle);
    case FeatureKind::kBezier:
      break;
  }
  return f.points.empty() ? Vec2{kNaN, kNaN} : f.points.front();
}

Vec2 EndPoint(const Feature& f) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return f.b;
    case FeatureKind::kArc:
      return ArcPoint(f.center, f.radius, f.start_angle + f.sweep_angle);
    case FeatureKind::kBezier:
      break;
  }
  return f.points.empty() ? Vec2{kNaN, kNaN} : f.points.back();
}

double Length(const Feature& f) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return Distance(f.a, f.b);
    case FeatureKind::kArc:
      return std::abs(f.radius * f.sweep_angle);
    case FeatureKind::kBezier:
      break;
  }
  return BezierLength(f);
}

Box BoundingBox(const Feature& f) {
  switch (f.kind) {
    case FeatureKind::kLine: {
      Box b;
      b.Extend(f.a);
      b.Extend(f.b);
      return b;
    }
    case FeatureKind::kArc:
      return ArcBox(f.center, f.radius, f.start_angle, f.sweep_angle);
    case FeatureKind::kBezier:
      break;
  }
  return BezierBox(f);
}

CurvePoint ClosestPoint(const Feature& f, Vec2 q) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return ClosestPointOnLine(f.a, f.b, q);
    case FeatureKind::kArc:
      return ClosestPointOnArc(f.center, f.radius, f.start_angle, f.sweep_angle, q);
    case FeatureKind::kBezier:
      break;
  }
  CurvePoint c = GlobalBezier(f, q, kInf);
  if (!(c.distance < kInf)) {
    // Only reachable for malformed spans (NaN coordinates).
    c.parameter = 0.0;
    c.point = StartPoint(f);
    c.distance = Distance(q, c.point);
  }
  return c;
}

namespace geometry_internal {

CurvePoint ClosestPointNearBezier(const Feature& f, Vec2 q, double seed) {
  if (!BezierShapeOk(f)) return {0.0, {kNaN, kNaN}, kNaN};
  const DistanceSample s = LocalMinimize(f, q, 0.0, 1.0, Clamp01(seed));
  return {s.t, s.p, std::sqrt(s.g)};
}

CurvePoint ClosestPointBelow(const Feature& f, Vec2 q, double upper) {
  if (f.kind != FeatureKind::kBezier) {
    CurvePoint c = ClosestPoint(f, q);
    if (!(c.distance < upper)) c.distance = kInf;
    return c;
  }
  return GlobalBezier(f, q, upper);
}

namespace {

int ArcChords(const Feature& f, double max_deviation, int max_chords) {
  const double sweep = std::abs(f.sweep_angle);
  double n = std::ceil(sweep / (kPi / 8.0));
  if (max_deviation < f.radius) {
    const double step = 2.0 * std::acos(1.0 - max_deviation / f.radius);
    if (step > 0.0) n = std::max(n, std::ceil(sweep / step));
  }
  return static_cast<int>(Clamp(n, 1.0, static_cast<double>(max_chords)));
}

}  // namespace

int EstimateChords(const Feature& f, double max_deviation, int max_chords) {
  max_chords = std::max(max_chords, 1);
  switch (f.kind) {
    case FeatureKind::kLine:
      return 1;
    case FeatureKind::kArc:
      return ArcChords(f, max_deviation, max_chords);
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return 1;
  // FlattenFeature's flatness measure (the control points' distance from the
  // chord) shrinks about 4x per halving: n pieces take it from m to m / n^2.
  double m = 0.0;
  for (int k = 1; k < f.degree; ++k) {
    m = std::max(m, ClosestPointOnLine(f.points.front(), f.points.back(), f.points[k]).distance);
  }
  const double n = max_deviation > 0.0 ? std::ceil(std::sqrt(m / max_deviation)) : max_chords;
  return static_cast<int>(Clamp(n, 2.0, static_cast<double>(max_chords)));
}

void FlattenFeature(const Feature& f, double max_deviation, int max_chords,
                    std::vector<Vec2>* out) {
  max_chords = std::max(max_chords, 1);
  switch (f.kind) {
    case FeatureKind::kLine:
      out->push_back(f.a);
      out->push_back(f.b);
      return;
    case FeatureKind::kArc: {
      const int chords = ArcChords(f, max_deviation, max_chords);
      for (int i = 0; i < chords; ++i) out->push_back(PointAt(f, static_cast<double>(i) / chords));
      out->push_back(EndPoint(f));
      return;
    }
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return;
  int max_depth = 0;
  while (max_depth < 30 && (1 << (max_depth + 1)) <= max_chords) ++max_depth;
  struct Item {
    HomogeneousBezier h;
    int depth;
  };
  constexpr int kStack = 40;
  Item stack[kStack];
  int n = 0;
  stack[n++] = {HomogeneousOf(f), 0};
  out->push_back(f.points.front());
  while (n > 0) {
    const Item it = stack[--n];
    const Vec2 p0 = bezier_internal::ControlPoint(it.h, 0);
    const Vec2 pn = bezier_internal::ControlPoint(it.h, it.h.degree);
    bool flat = true;
    for (int k = 1; k < it.h.degree && flat; ++k) {
      flat = ClosestPointOnLine(p0, pn, bezier_internal::ControlPoint(it.h, k)).distance <=
             max_deviation;
    }
    if ((flat && it.depth >= 1) || it.depth >= max_depth || n + 2 > kStack) {
      out->push_back(pn);
      continue;
    }
    HomogeneousBezier l, r;
    bezier_internal::Subdivide(it.h, 0.5, &l, &r);
    stack[n++] = {r, it.depth + 1};
    stack[n++] = {l, it.depth + 1};
  }
  out->back() = f.points.back();
}

void CoverBoxes(const Feature& f, double cell, std::vector<Box>* out) {
  constexpr int kMaxBoxes = 65536;
  if (!(cell > 0.0)) cell = kInf;
  switch (f.kind) {
    case FeatureKind::kLine: {
      const double len = Distance(f.a, f.b);
      const int k = static_cast<int>(Clamp(std::ceil(len / cell), 1.0, kMaxBoxes));
      Vec2 prev = f.a;
      for (int i = 1; i <= k; ++i) {
        const Vec2 next = i == k ? f.b : PointAt(f, static_cast<double>(i) / k);
        Box b;
        b.Extend(prev);
        b.Extend(next);
        out->push_back(b);
        prev = next;
      }
      return;
    }
    case FeatureKind::kArc: {
      const double len = std::abs(f.radius * f.sweep_angle);
      const int k = static_cast<int>(Clamp(std::ceil(len / cell), 1.0, kMaxBoxes));
      const double step = f.sweep_angle / k;
      for (int i = 0; i < k; ++i) {
        out->push_back(ArcBox(f.center, f.radius, f.start_angle + i * step, step));
      }
      return;
    }
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return;
  struct Item {
    HomogeneousBezier h;
    int depth;
  };
  constexpr int kStack = 24;
  Item stack[kStack];
  int n = 0;
  stack[n++] = {HomogeneousOf(f), 0};
  while (n > 0) {
    const Item it = stack[--n];
    const Box cb = bezier_internal::ControlBox(it.h);
    if (std::max(cb.width(), cb.height()) <= cell || it.depth >= 16 || n + 2 > kStack) {
      out->push_back(cb);
      continue;
    }
    HomogeneousBezier l, r;
    bezier_internal::Subdivide(it.h, 0.5, &l, &r);
    stack[n++] = {r, it.depth + 1};
    stack[n++] = {l, it.depth + 1};
  }
}

double AreaIntegral(const Feature& f, Vec2 origin) {
  switch (f.kind) {
    case FeatureKind::kLine:
      return 0.5 * Cross(f.a - origin, f.b - origin);
    case FeatureKind::kArc: {
      const Vec2 c = f.center - origin;
      const double t0 = f.start_angle, t1 = f.start_angle + f.sweep_angle;
      return 0.5 * (f.radius * f.radius * f.sweep_angle +
                    f.radius * (c.x * (std::sin(t1) - std::sin(t0)) -
                                c.y * (std::cos(t1) - std::cos(t0))));
    }
    case FeatureKind::kBezier:
      break;
  }
  if (!BezierShapeOk(f)) return 0.0;
  auto integrand = [&f, origin](double t) {
    const bezier_internal::BezierJet jet = Evaluate(f.points.data(), WeightsOf(f), f.degree, t);
    return 0.5 * Cross(jet.point - origin, jet.d1);
  };
  const Box b = PointsBox(f.points);
  const double scale = BoxDiagonal(b) * (BoxDiagonal(b) + DistanceToBox(origin, b));
  return IntegrateAdaptive(integrand, 0.0, 1.0, 1e-14 * scale);
}

}  // namespace geometry_internal

std::vector<double> SampleParameters(const Feature& f, double max_step) {
  const double len = Length(f);
  if (!(max_step > 0.0) || !(len > 0.0) || !std::isfinite(len)) return {0.0, 1.0};
  // k is capped at 2^24 samples (then steps exceed max_step).
  const double kd = std::ceil(len / max_step * (1.0 + 1e-9));
  const size_t k = static_cast<size_t>(Clamp(kd, 1.0, 16777216.0));
  std::vector<double> ts(k + 1);
  ts[0] = 0.0;
  ts[k] = 1.0;
  if (f.kind != FeatureKind::kBezier) {
    // Constant speed: uniform in t.
    for (size_t i = 1; i < k; ++i) ts[i] = static_cast<double>(i) / k;
    return ts;
  }
  // Tabulate the arc length on a uniform t grid, then invert per target by
  // Newton's method inside the table cell (bisection-safeguarded).
  const size_t cells = std::min<size_t>(std::max<size_t>(2 * k, 16), 65536);
  std::vector<double> cum(cells + 1, 0.0);
  const double abs_tol = 1e-13 * len;
  for (size_t j = 0; j < cells; ++j) {
    cum[j + 1] = cum[j] + BezierLengthBetween(f, static_cast<double>(j) / cells,
                                              static_cast<double>(j + 1) / cells, abs_tol / cells);
  }
  const double total = cum[cells];
  size_t j = 0;
  for (size_t i = 1; i < k; ++i) {
    const double target = total * static_cast<double>(i) / k;
    while (j + 1 < cells && cum[j + 1] < target) ++j;
    double lo = static_cast<double>(j) / cells, hi = static_cast<double>(j + 1) / cells;
    const double base = cum[j];
    const double span = cum[j + 1] - cum[j];
    double t = span > 0.0 ? lo + (hi - lo) * (target - base) / span : lo;
    for (int iter = 0; iter < 30; ++iter) {
      const double s =
          base + BezierLengthBetween(f, static_cast<double>(j) / cells, t, abs_tol / cells);
      const double err = s - target;
      if (err > 0.0)
        hi = t;
      else
        lo = t;
      if (std::abs(err) <= 1e-14 * len) break;
      const double speed = Norm(DerivativeAt(f, t));
      double next = speed > 0.0 ? t - err / speed : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (next == t) break;
      t = next;
    }
    ts[i] = std::max(t, std::nextafter(ts[i - 1], 2.0));
  }
  for (size_t i = k; i-- > 1;) {
    // Keep strictly increasing below 1 (only binds on absurdly small steps).
    if (!(ts[i] < ts[i + 1])) ts[i] = std::nextafter(ts[i + 1], -1.0);
  }
  return ts;
}

}  // namespace pocketing
