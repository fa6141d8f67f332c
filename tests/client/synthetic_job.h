// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// synthetic_job.h: a job's stream made by hand for the writer tests (no
// solver involved). The pocket is the paper's Fig. 10 square (500 x 500, two
// 100 x 100 islands, R = 11, S = 22). Its first two levels (offsets 11 and
// 33, before the offsets of walls and islands meet at 50) are exact: the
// boundary's inward offset is a square, each island's outward offset a
// rounded square, given both as points and (for the islands) as segments of
// lines and quarter arcs, the way SCHEME_EXACT reports them. Further levels
// hold only the boundary's square (a stand-in, not the true topology).

#ifndef POCKETING_TESTS_CLIENT_SYNTHETIC_JOB_H_
#define POCKETING_TESTS_CLIENT_SYNTHETIC_JOB_H_

#include <cmath>
#include <numbers>
#include <vector>

#include "client/internal/curves.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client::testing {

inline v1::Loop SquareLoop(double x0, double y0, double x1, double y1) {
  v1::Loop loop;
  const Vec2 p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int i = 0; i < 4; ++i) *loop.add_segments() = internal::MakeLine(p[i], p[(i + 1) % 4]);
  return loop;
}

inline v1::GenerateToolpathRequest Fig10Request() {
  v1::GenerateToolpathRequest r;
  *r.mutable_pocket()->mutable_boundary() = SquareLoop(0, 0, 500, 500);
  *r.mutable_pocket()->add_islands() = SquareLoop(100, 300, 200, 400);
  *r.mutable_pocket()->add_islands() = SquareLoop(300, 100, 400, 200);
  r.set_tool_radius(11);
  r.set_stepover(22);
  r.set_label("fig10");
  return r;
}

// RoundedSquareContour returns the outward offset by d of the square [x0,x1]
// x [y0,y1], clockwise (a hole: the material is to its left), starting on its
// bottom edge, as segments and as points (arcs sampled every 1/16 turn).
inline v1::Contour RoundedSquareContour(double x0, double y0, double x1, double y1, double d,
                                        int parent) {
  constexpr double kPi = std::numbers::pi;
  v1::Contour c;
  c.set_is_hole(true);
  c.set_parent(parent);
  // Built counter-clockwise, then reversed into the clockwise loop.
  std::vector<v1::Segment> ccw;
  ccw.push_back(internal::MakeLine({x0, y0 - d}, {x1, y0 - d}));
  ccw.push_back(internal::MakeArc({x1, y0}, d, -kPi / 2, kPi / 2));
  ccw.push_back(internal::MakeLine({x1 + d, y0}, {x1 + d, y1}));
  ccw.push_back(internal::MakeArc({x1, y1}, d, 0, kPi / 2));
  ccw.push_back(internal::MakeLine({x1, y1 + d}, {x0, y1 + d}));
  ccw.push_back(internal::MakeArc({x0, y1}, d, kPi / 2, kPi / 2));
  ccw.push_back(internal::MakeLine({x0 - d, y1}, {x0 - d, y0}));
  ccw.push_back(internal::MakeArc({x0, y0}, d, kPi, kPi / 2));
  for (auto it = ccw.rbegin(); it != ccw.rend(); ++it) *c.add_segments() = internal::Reversed(*it);
  std::vector<Vec2> points{internal::StartPoint(c.segments(0))};
  for (const v1::Segment& s : c.segments()) {
    if (s.has_arc()) {
      for (int k = 1; k <= 4; ++k) {
        const double a = s.arc().start_angle() + s.arc().sweep_angle() * k / 4;
        points.push_back(internal::ToVec2(s.arc().center()) + d * Vec2{std::cos(a), std::sin(a)});
      }
    } else {
      points.push_back(internal::EndPoint(s));
    }
  }
  points.pop_back();  // last == first
  for (Vec2 p : points) internal::SetPoint(p, c.add_points());
  return c;
}

inline v1::Contour InsetSquareContour(double size, double d) {
  v1::Contour c;
  c.set_parent(-1);
  for (Vec2 p : {Vec2{d, d}, Vec2{size - d, d}, Vec2{size - d, size - d}, Vec2{d, size - d}}) {
    internal::SetPoint(p, c.add_points());
  }
  return c;
}

// Fig10Responses returns JobAccepted, `levels` levels and a JobSummary.
inline std::vector<v1::GenerateToolpathResponse> Fig10Responses(int levels = 6) {
  std::vector<v1::GenerateToolpathResponse> out;
  v1::GenerateToolpathResponse accepted;
  accepted.mutable_accepted()->set_job_id("job-1");
  accepted.mutable_accepted()->set_grid_width(501);
  accepted.mutable_accepted()->set_grid_height(501);
  accepted.mutable_accepted()->set_grid_resolution(1);
  accepted.mutable_accepted()->set_scheme(v1::SCHEME_EXACT);
  out.push_back(accepted);
  for (int k = 0; k < levels; ++k) {
    const double d = 11 + 22 * k;
    v1::GenerateToolpathResponse r;
    v1::OffsetLevel* level = r.mutable_level();
    level->set_index(k);
    level->set_offset(d);
    *level->add_contours() = InsetSquareContour(500, d);
    if (d < 50) {
      *level->add_contours() = RoundedSquareContour(100, 300, 200, 400, d, k == 0 ? -1 : 0);
      *level->add_contours() = RoundedSquareContour(300, 100, 400, 200, d, k == 0 ? -1 : 0);
    }
    out.push_back(r);
  }
  v1::GenerateToolpathResponse summary;
  summary.mutable_summary()->set_level_count(levels);
  summary.mutable_summary()->set_grid_nodes(501 * 501);
  summary.mutable_summary()->set_total_seconds(0.25);
  summary.mutable_summary()->set_march_seconds(0.125);
  summary.mutable_summary()->set_job_id("job-1");
  summary.mutable_summary()->set_max_distance(250);
  out.push_back(summary);
  return out;
}

}  // namespace pocketing::client::testing

#endif  // POCKETING_TESTS_CLIENT_SYNTHETIC_JOB_H_
