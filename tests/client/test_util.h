// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// test_util.h: helpers shared by the client tests.

#ifndef POCKETING_TESTS_CLIENT_TEST_UTIL_H_
#define POCKETING_TESTS_CLIENT_TEST_UTIL_H_

#include <cmath>
#include <string>
#include <vector>

#include "client/internal/curves.h"
#include "core/vec2.h"
#include "gtest/gtest.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client::testing {

// ExamplePath returns the path of a bundled example file.
inline std::string ExamplePath(const std::string& name) {
  return std::string(POCKETING_SOURCE_DIR) + "/examples/" + name;
}

// SamplePoints returns n + 1 points of the segment at evenly spaced
// parameters over its whole domain (n >= 1), computed from the curve's own
// definition (not from the client's flattening).
inline std::vector<Vec2> SamplePoints(const v1::Segment& s, int n) {
  std::vector<Vec2> out;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    switch (s.curve_case()) {
      case v1::Segment::kLine:
        out.push_back(
            Lerp(internal::ToVec2(s.line().start()), internal::ToVec2(s.line().end()), t));
        break;
      case v1::Segment::kArc: {
        const v1::Arc& a = s.arc();
        const double angle = a.start_angle() + t * a.sweep_angle();
        out.push_back(internal::ToVec2(a.center()) +
                      a.radius() * Vec2{std::cos(angle), std::sin(angle)});
        break;
      }
      case v1::Segment::kCubic: {
        const v1::CubicBezier& c = s.cubic();
        const double u = 1 - t;
        out.push_back(
            u * u * u * internal::ToVec2(c.p0()) + 3 * u * u * t * internal::ToVec2(c.p1()) +
            3 * u * t * t * internal::ToVec2(c.p2()) + t * t * t * internal::ToVec2(c.p3()));
        break;
      }
      case v1::Segment::kNurbs: {
        const v1::Nurbs& nb = s.nurbs();
        const double a = nb.knots(nb.degree()), b = nb.knots(nb.control_points_size());
        out.push_back(internal::NurbsPointAt(nb, a + t * (b - a)));
        break;
      }
      default:
        break;
    }
  }
  return out;
}

// VecNear is the predicate of EXPECT_VEC_NEAR.
inline ::testing::AssertionResult VecNear(Vec2 a, Vec2 b, double tol) {
  if (std::abs(a.x - b.x) <= tol && std::abs(a.y - b.y) <= tol)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "(" << a.x << ", " << a.y << ") vs (" << b.x << ", " << b.y << "): differ by ("
         << a.x - b.x << ", " << a.y - b.y << "), more than " << tol;
}

}  // namespace pocketing::client::testing

// EXPECT_VEC_NEAR(a, b, tol) expects |a.x - b.x| <= tol and |a.y - b.y| <=
// tol (variadic so that braced arguments with commas pass through).
#define EXPECT_VEC_NEAR(...) EXPECT_TRUE(::pocketing::client::testing::VecNear(__VA_ARGS__))

#endif  // POCKETING_TESTS_CLIENT_TEST_UTIL_H_
