// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// vec2.h: the plane's value types. Lengths are in the caller's unit (the
// request's unit); nothing here knows or converts units.

#ifndef POCKETING_CORE_VEC2_H_
#define POCKETING_CORE_VEC2_H_

#include <algorithm>
#include <cmath>
#include <limits>

namespace pocketing {

// Vec2 is a point or a vector of the plane.
struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2& operator+=(Vec2 o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  constexpr Vec2& operator-=(Vec2 o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  constexpr Vec2& operator*=(double s) {
    x *= s;
    y *= s;
    return *this;
  }
  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator*(double s, Vec2 a) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator/(Vec2 a, double s) { return {a.x / s, a.y / s}; }
  friend constexpr bool operator==(Vec2 a, Vec2 b) = default;
};

// Dot returns a·b.
constexpr double Dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }

// Cross returns the z component of a×b: positive when b is counter-clockwise
// of a.
constexpr double Cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// SquaredNorm returns |a|².
constexpr double SquaredNorm(Vec2 a) { return Dot(a, a); }

// Norm returns |a|, without overflow for large components.
inline double Norm(Vec2 a) { return std::hypot(a.x, a.y); }

// Distance returns |a - b|.
inline double Distance(Vec2 a, Vec2 b) { return Norm(a - b); }

// LeftNormal returns a rotated by +pi/2 (same length).
constexpr Vec2 LeftNormal(Vec2 a) { return {-a.y, a.x}; }

// Normalized returns a / |a|, or the zero vector when |a| == 0.
inline Vec2 Normalized(Vec2 a) {
  const double n = Norm(a);
  return n > 0.0 ? a / n : Vec2{};
}

// Lerp returns a + t·(b - a).
constexpr Vec2 Lerp(Vec2 a, Vec2 b, double t) { return a + (b - a) * t; }

// IsFinite reports whether both coordinates are finite.
inline bool IsFinite(Vec2 a) { return std::isfinite(a.x) && std::isfinite(a.y); }

// Box is an axis-aligned bounding box. A default Box is empty (min > max) and
// absorbs the first point it is extended with.
struct Box {
  Vec2 min{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2 max{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};

  // empty reports whether the box holds no point.
  bool empty() const { return min.x > max.x || min.y > max.y; }
  double width() const { return empty() ? 0.0 : max.x - min.x; }
  double height() const { return empty() ? 0.0 : max.y - min.y; }

  // Extend grows the box to contain p.
  void Extend(Vec2 p) {
    min.x = std::min(min.x, p.x);
    min.y = std::min(min.y, p.y);
    max.x = std::max(max.x, p.x);
    max.y = std::max(max.y, p.y);
  }
  // Extend grows the box to contain b.
  void Extend(const Box& b) {
    if (b.empty()) return;
    Extend(b.min);
    Extend(b.max);
  }
  // Contains reports whether p lies in the closed box.
  bool Contains(Vec2 p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y;
  }
  // Inflated returns the box grown by d on every side.
  Box Inflated(double d) const {
    if (empty()) return *this;
    return Box{{min.x - d, min.y - d}, {max.x + d, max.y + d}};
  }
};

// DistanceToBox returns the distance from p to the closed box b (0 inside).
inline double DistanceToBox(Vec2 p, const Box& b) {
  const double dx = std::max({b.min.x - p.x, 0.0, p.x - b.max.x});
  const double dy = std::max({b.min.y - p.y, 0.0, p.y - b.max.y});
  return std::hypot(dx, dy);
}

}  // namespace pocketing

#endif  // POCKETING_CORE_VEC2_H_
