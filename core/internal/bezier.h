// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/bezier.h: rational Bézier curves in homogeneous form (evaluation
// with two derivatives, subdivision, control boxes) and scalar Bernstein
// polynomials. Allocation-free: every array is sized for kMaxBezierDegree.
// Callers outside core/ must not use this header.

#ifndef POCKETING_CORE_INTERNAL_BEZIER_H_
#define POCKETING_CORE_INTERNAL_BEZIER_H_

#include <algorithm>
#include <cmath>

#include "core/vec2.h"

namespace pocketing {
namespace bezier_internal {

// kMaxBezierDegree is the largest degree of a Bézier span (and of a NURBS
// curve).
inline constexpr int kMaxBezierDegree = 10;

// HomogeneousBezier is a rational Bézier curve of `degree` stored as the
// homogeneous control points (w·x, w·y, w), parameter t in [0, 1].
struct HomogeneousBezier {
  int degree = 0;
  double x[kMaxBezierDegree + 1];
  double y[kMaxBezierDegree + 1];
  double w[kMaxBezierDegree + 1];
};

// MakeHomogeneous returns the homogeneous form of the curve with `degree + 1`
// control points `points` and weights `weights` (nullptr: all 1).
inline HomogeneousBezier MakeHomogeneous(const Vec2* points, const double* weights, int degree) {
  HomogeneousBezier h;
  h.degree = degree;
  for (int i = 0; i <= degree; ++i) {
    const double wi = weights != nullptr ? weights[i] : 1.0;
    h.x[i] = points[i].x * wi;
    h.y[i] = points[i].y * wi;
    h.w[i] = wi;
  }
  return h;
}

// ControlPoint returns control point i projected to the plane.
inline Vec2 ControlPoint(const HomogeneousBezier& h, int i) {
  return {h.x[i] / h.w[i], h.y[i] / h.w[i]};
}

// ControlBox returns the box of the projected control points. With positive
// weights the curve lies in their convex hull, hence in this box.
inline Box ControlBox(const HomogeneousBezier& h) {
  Box b;
  for (int i = 0; i <= h.degree; ++i) b.Extend(ControlPoint(h, i));
  return b;
}

// BezierJet is a curve's point and first two derivatives at a parameter.
struct BezierJet {
  Vec2 point;
  Vec2 d1;
  Vec2 d2;
};

// Evaluate returns the point and the first two derivatives of the rational
// Bézier curve (points, weights or nullptr for all 1, degree >= 1) at t, by de
// Casteljau's algorithm on the homogeneous points: the last three
// intermediate points give the homogeneous derivatives, and the quotient rule
// the rational ones. Stable for t in [0, 1]. Works relative to points[0], so
// that rounding scales with the curve's extent, not with its distance from
// the origin.
inline BezierJet Evaluate(const Vec2* points, const double* weights, int degree, double t) {
  double x[kMaxBezierDegree + 1];
  double y[kMaxBezierDegree + 1];
  double w[kMaxBezierDegree + 1];
  const Vec2 origin = points[0];
  for (int i = 0; i <= degree; ++i) {
    const double wi = weights != nullptr ? weights[i] : 1.0;
    x[i] = (points[i].x - origin.x) * wi;
    y[i] = (points[i].y - origin.y) * wi;
    w[i] = wi;
  }
  const double s = 1.0 - t;
  for (int level = degree; level > 2; --level) {
    for (int i = 0; i < level; ++i) {
      x[i] = s * x[i] + t * x[i + 1];
      y[i] = s * y[i] + t * y[i + 1];
      w[i] = s * w[i] + t * w[i + 1];
    }
  }
  double ax, ay, aw, dx, dy, dw, ddx = 0.0, ddy = 0.0, ddw = 0.0;
  if (degree == 1) {
    ax = s * x[0] + t * x[1];
    ay = s * y[0] + t * y[1];
    aw = s * w[0] + t * w[1];
    dx = x[1] - x[0];
    dy = y[1] - y[0];
    dw = w[1] - w[0];
  } else {
    const double n = degree;
    const double lx = s * x[0] + t * x[1], rx = s * x[1] + t * x[2];
    const double ly = s * y[0] + t * y[1], ry = s * y[1] + t * y[2];
    const double lw = s * w[0] + t * w[1], rw = s * w[1] + t * w[2];
    ax = s * lx + t * rx;
    ay = s * ly + t * ry;
    aw = s * lw + t * rw;
    dx = n * (rx - lx);
    dy = n * (ry - ly);
    dw = n * (rw - lw);
    const double k = n * (n - 1.0);
    ddx = k * (x[2] - 2.0 * x[1] + x[0]);
    ddy = k * (y[2] - 2.0 * y[1] + y[0]);
    ddw = k * (w[2] - 2.0 * w[1] + w[0]);
  }
  BezierJet jet;
  const double inv = 1.0 / aw;
  const Vec2 local{ax * inv, ay * inv};
  jet.d1 = {(dx - local.x * dw) * inv, (dy - local.y * dw) * inv};
  jet.d2 = {(ddx - 2.0 * jet.d1.x * dw - local.x * ddw) * inv,
            (ddy - 2.0 * jet.d1.y * dw - local.y * ddw) * inv};
  jet.point = origin + local;
  return jet;
}

// Subdivide splits h at t into the curves over [0, t] (left) and [t, 1]
// (right), each reparametrized to [0, 1]. Either output may be nullptr.
inline void Subdivide(const HomogeneousBezier& h, double t, HomogeneousBezier* left,
                      HomogeneousBezier* right) {
  HomogeneousBezier work = h;
  HomogeneousBezier l, r;
  l.degree = r.degree = h.degree;
  const int n = h.degree;
  const double s = 1.0 - t;
  l.x[0] = work.x[0];
  l.y[0] = work.y[0];
  l.w[0] = work.w[0];
  r.x[n] = work.x[n];
  r.y[n] = work.y[n];
  r.w[n] = work.w[n];
  for (int level = 1; level <= n; ++level) {
    for (int i = 0; i <= n - level; ++i) {
      work.x[i] = s * work.x[i] + t * work.x[i + 1];
      work.y[i] = s * work.y[i] + t * work.y[i + 1];
      work.w[i] = s * work.w[i] + t * work.w[i + 1];
    }
    l.x[level] = work.x[0];
    l.y[level] = work.y[0];
    l.w[level] = work.w[0];
    r.x[n - level] = work.x[n - level];
    r.y[n - level] = work.y[n - level];
    r.w[n - level] = work.w[n - level];
  }
  if (left != nullptr) *left = l;
  if (right != nullptr) *right = r;
}

// kMaxBernsteinDegree is the largest degree of a scalar Bernstein polynomial
// handled here (the squared distance to a span of kMaxBezierDegree).
inline constexpr int kMaxBernsteinDegree = 2 * kMaxBezierDegree;

// Binomial returns C(n, k) for 0 <= k <= n <= kMaxBernsteinDegree, exactly.
inline double Binomial(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return std::round(r);
}

// MultiplyBernstein sets out (degree 2n) to the product of the degree-n
// Bernstein polynomials with coefficients f and g.
inline void MultiplyBernstein(const double* f, const double* g, int n, double* out) {
  double bn[kMaxBezierDegree + 1];
  double b2n[kMaxBernsteinDegree + 1];
  for (int i = 0; i <= n; ++i) bn[i] = Binomial(n, i);
  for (int k = 0; k <= 2 * n; ++k) b2n[k] = Binomial(2 * n, k);
  for (int k = 0; k <= 2 * n; ++k) out[k] = 0.0;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) out[i + j] += bn[i] * bn[j] * f[i] * g[j];
  }
  for (int k = 0; k <= 2 * n; ++k) out[k] /= b2n[k];
}

// SplitBernsteinHalf splits the degree-m Bernstein polynomial c at t = 1/2
// into the coefficients of its halves (each over [0, 1]).
inline void SplitBernsteinHalf(const double* c, int m, double* left, double* right) {
  double work[kMaxBernsteinDegree + 1];
  std::copy(c, c + m + 1, work);
  left[0] = work[0];
  right[m] = work[m];
  for (int level = 1; level <= m; ++level) {
    for (int i = 0; i <= m - level; ++i) work[i] = 0.5 * (work[i] + work[i + 1]);
    left[level] = work[0];
    right[m - level] = work[m - level];
  }
}

}  // namespace bezier_internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_BEZIER_H_
