// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/gcode_output.h"

#include <cmath>
#include <numbers>

#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "client/internal/curves.h"
#include "client/internal/gcode_reader.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/synthetic_job.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using internal::CuttingPath;
using internal::CuttingPaths;
using internal::GcodeMove;
using internal::GcodeProgram;
using internal::ParseGcode;
using internal::ToVec2;
using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;
constexpr double kQuantum = 1e-4;  // 4 decimals

struct Written {
  std::string text;
  GcodeProgram program;
  std::vector<CuttingPath> paths;
};

Written Write(const std::vector<v1::GenerateToolpathResponse>& responses,
              const GcodeOptions& options) {
  Written w;
  absl::StatusOr<std::string> text = WriteGcode(testing::Fig10Request(), responses, options);
  EXPECT_TRUE(text.ok()) << text.status();
  if (!text.ok()) return w;
  w.text = *text;
  absl::StatusOr<GcodeProgram> program = ParseGcode(w.text);
  EXPECT_TRUE(program.ok()) << program.status() << "\n" << w.text;
  if (!program.ok()) return w;
  w.program = *program;
  w.paths = CuttingPaths(w.program, 1e-3);
  return w;
}

std::vector<const v1::Contour*> AllContours(
    const std::vector<v1::GenerateToolpathResponse>& responses) {
  std::vector<const v1::Contour*> out;
  for (const auto& r : responses) {
    if (!r.has_level()) continue;
    for (const v1::Contour& c : r.level().contours()) out.push_back(&c);
  }
  return out;
}

TEST(GcodeOutputTest, PointContoursRoundTripWithinOutputPrecision) {
  const auto responses = testing::Fig10Responses(6);
  GcodeOptions options;
  options.use_arcs = false;  // every contour along its points or flattened arcs
  const Written w = Write(responses, options);
  const std::vector<const v1::Contour*> contours = AllContours(responses);
  ASSERT_EQ(w.paths.size(), contours.size());
  for (size_t i = 0; i < contours.size(); ++i) {
    const v1::Contour& c = *contours[i];
    if (c.segments_size() > 0) continue;  // checked in the arc tests
    const CuttingPath& p = w.paths[i];
    EXPECT_EQ(p.z, -options.depth);
    ASSERT_EQ(p.points.size(), static_cast<size_t>(c.points_size()) + 1) << i;
    for (int k = 0; k < c.points_size(); ++k)
      EXPECT_VEC_NEAR(p.points[k], ToVec2(c.points(k)), 0.5 * kQuantum);
    EXPECT_VEC_NEAR(p.points.back(), ToVec2(c.points(0)), 0.5 * kQuantum);  // closed
  }
  EXPECT_TRUE(w.program.metric);
  EXPECT_TRUE(w.program.saw_end);
  EXPECT_EQ(w.program.moves.back().to_z, options.safe_z);
}

TEST(GcodeOutputTest, ArcSegmentsBecomeG2G3OnTheArcsGeometry) {
  const auto responses = testing::Fig10Responses(2);
  const Written w = Write(responses, GcodeOptions{});
  const std::vector<const v1::Contour*> contours = AllContours(responses);
  ASSERT_EQ(w.paths.size(), contours.size());
  int arcs_checked = 0;
  for (size_t i = 0; i < contours.size(); ++i) {
    const v1::Contour& c = *contours[i];
    if (c.segments_size() == 0) continue;
    // One move per segment: 4 lines, 4 quarter arcs.
    const CuttingPath& p = w.paths[i];
    ASSERT_EQ(p.moves.size(), 8u) << i;
    for (int k = 0; k < 8; ++k) {
      const v1::Segment& s = c.segments(k);
      const GcodeMove& m = p.moves[k];
      EXPECT_VEC_NEAR((Vec2{m.to_x, m.to_y}), internal::EndPoint(s), 0.5 * kQuantum);
      if (!s.has_arc()) {
        EXPECT_EQ(m.kind, GcodeMove::kLinear);
        continue;
      }
      ++arcs_checked;
      // Islands' contours run clockwise: G2, about the arc's own center, with
      // both ends on its radius.
      EXPECT_EQ(m.kind, s.arc().sweep_angle() < 0 ? GcodeMove::kArcClockwise
                                                  : GcodeMove::kArcCounterClockwise);
      EXPECT_EQ(m.kind, GcodeMove::kArcClockwise);
      EXPECT_VEC_NEAR(m.center, ToVec2(s.arc().center()), kQuantum);
      EXPECT_NEAR(Distance({m.from_x, m.from_y}, m.center), s.arc().radius(), kQuantum);
      EXPECT_NEAR(Distance({m.to_x, m.to_y}, m.center), s.arc().radius(), kQuantum);
    }
    // Every point cut lies on the exact contour: the set at distance d from
    // the island, whose corners are the arc centers.
    Box island;
    double d = 0;
    for (const v1::Segment& s : c.segments()) {
      if (!s.has_arc()) continue;
      island.Extend(ToVec2(s.arc().center()));
      d = s.arc().radius();
    }
    for (Vec2 q : p.points)
      EXPECT_NEAR(DistanceToBox(q, island), d, kQuantum) << q.x << ", " << q.y;
  }
  EXPECT_EQ(arcs_checked, 2 * 2 * 4);
}

TEST(GcodeOutputTest, FullCircleAndBulgesAreSplitIntoHalfTurns) {
  std::vector<v1::GenerateToolpathResponse> responses(1);
  v1::Contour* c = responses[0].mutable_level()->add_contours();
  *c->add_segments() = internal::MakeArc({50, 50}, 20, 0, 2 * kPi);
  v1::Contour* slot = responses[0].mutable_level()->add_contours();
  v1::Segment poly;
  for (Vec2 p : {Vec2{0, 0}, Vec2{10, 0}, Vec2{10, 4}, Vec2{0, 4}, Vec2{0, 0}}) {
    internal::SetPoint(p, poly.mutable_polyline()->add_points());
  }
  for (double b : {0.0, 1.0, 0.0, 1.0}) poly.mutable_polyline()->add_bulges(b);
  *slot->add_segments() = poly;
  const Written w = Write(responses, GcodeOptions{});
  ASSERT_EQ(w.paths.size(), 2u);
  ASSERT_EQ(w.paths[0].moves.size(), 2u);
  for (const GcodeMove& m : w.paths[0].moves) {
    EXPECT_EQ(m.kind, GcodeMove::kArcCounterClockwise);
    EXPECT_VEC_NEAR(m.center, (Vec2{50, 50}), kQuantum);
  }
  EXPECT_VEC_NEAR((Vec2{w.paths[0].moves[0].to_x, w.paths[0].moves[0].to_y}), (Vec2{30, 50}),
                  kQuantum);
  ASSERT_EQ(w.paths[1].moves.size(), 4u);
  EXPECT_EQ(w.paths[1].moves[1].kind, GcodeMove::kArcCounterClockwise);
  EXPECT_VEC_NEAR(w.paths[1].moves[1].center, (Vec2{10, 2}), kQuantum);
  EXPECT_VEC_NEAR(w.paths[1].moves[3].center, (Vec2{0, 2}), kQuantum);
  for (Vec2 q : w.paths[0].points) EXPECT_NEAR(Distance(q, {50, 50}), 20, 2 * kQuantum);
}

TEST(GcodeOutputTest, FlattenedArcsStayWithinTheArcTolerance) {
  std::vector<v1::GenerateToolpathResponse> responses(1);
  *responses[0].mutable_level()->add_contours()->add_segments() =
      internal::MakeArc({0, 0}, 30, 0, -2 * kPi);
  GcodeOptions options;
  options.use_arcs = false;
  options.arc_tolerance = 0.005;
  const Written w = Write(responses, options);
  EXPECT_THAT(w.text, ::testing::Not(HasSubstr("\nG2 ")));
  EXPECT_THAT(w.text, ::testing::Not(HasSubstr("\nG3 ")));
  ASSERT_EQ(w.paths.size(), 1u);
  const std::vector<Vec2>& pts = w.paths[0].points;
  ASSERT_GT(pts.size(), 100u);
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    EXPECT_NEAR(Norm(pts[i]), 30, kQuantum);
    EXPECT_LE(30 - Norm(0.5 * (pts[i] + pts[i + 1])), options.arc_tolerance + kQuantum);
    EXPECT_LT(Cross(pts[i], pts[i + 1]), 0);  // clockwise
  }
}

TEST(GcodeOutputTest, PlungeFeedAndSafeZ) {
  GcodeOptions options;
  options.feed_rate = 800;
  options.plunge_rate = 120;
  options.safe_z = 3;
  options.depth = 2;
  const Written w = Write(testing::Fig10Responses(3), options);
  int plunges = 0;
  for (const GcodeMove& m : w.program.moves) {
    // Before the first XY move the position is unknown (NaN): no XY motion.
    auto changed = [](double a, double b) { return !(std::isnan(a) && std::isnan(b)) && a != b; };
    const bool xy = changed(m.from_x, m.to_x) || changed(m.from_y, m.to_y);
    if (m.kind == GcodeMove::kRapid && xy) {
      EXPECT_EQ(m.from_z, 3) << "rapid at line " << m.line;
    }
    if (m.kind == GcodeMove::kLinear && !xy && m.to_z < 0) {
      ++plunges;
      EXPECT_EQ(m.to_z, -2);
      EXPECT_EQ(m.feed, 120);
    } else if (m.kind != GcodeMove::kRapid) {
      EXPECT_EQ(m.feed, 800) << "line " << m.line;
    }
  }
  EXPECT_EQ(plunges, static_cast<int>(AllContours(testing::Fig10Responses(3)).size()));
}

TEST(GcodeOutputTest, StepDownMakesEqualPasses) {
  GcodeOptions options;
  options.depth = 3;
  options.step_down = 1.2;
  const auto responses = testing::Fig10Responses(2);
  const Written w = Write(responses, options);
  const size_t n = AllContours(responses).size();
  ASSERT_EQ(w.paths.size(), 3 * n);
  for (size_t i = 0; i < w.paths.size(); ++i) EXPECT_NEAR(w.paths[i].z, -1.0 * (i / n + 1), 1e-12);
}

TEST(GcodeOutputTest, DialectsAndUnits) {
  GcodeOptions options;
  const Written grbl = Write(testing::Fig10Responses(1), options);
  std::vector<std::string> lines = absl::StrSplit(grbl.text, '\n', absl::SkipEmpty());
  EXPECT_NE(lines.front(), "%");
  EXPECT_THAT(grbl.text, HasSubstr("\nG21\n"));
  EXPECT_THAT(grbl.text, HasSubstr("\nG90 G17 G94\n"));
  EXPECT_THAT(grbl.text, ::testing::Not(HasSubstr("G64")));
  EXPECT_EQ(lines.back(), "M2");
  for (const std::string& l : lines) EXPECT_LE(l.size(), 80u) << l;  // grbl's line buffer

  options.dialect = GcodeDialect::kLinuxCnc;
  options.unit = LengthUnit::kInch;
  options.spindle_rpm = 12000;
  const Written cnc = Write(testing::Fig10Responses(1), options);
  lines = absl::StrSplit(cnc.text, '\n', absl::SkipEmpty());
  EXPECT_EQ(lines.front(), "%");
  EXPECT_EQ(lines.back(), "%");
  EXPECT_THAT(cnc.text, HasSubstr("\nG20\n"));
  EXPECT_THAT(cnc.text, HasSubstr("G91.1"));
  EXPECT_THAT(cnc.text, HasSubstr("\nG64 P0.01\n"));
  EXPECT_THAT(cnc.text, HasSubstr("\nM3 S12000\n"));
  EXPECT_THAT(cnc.text, HasSubstr("\nM5\nM2\n"));
  EXPECT_FALSE(cnc.program.metric);
  EXPECT_EQ(cnc.program.spindle_starts, 1);

  GcodeDialect d;
  EXPECT_TRUE(ParseGcodeDialect("linuxcnc", &d));
  EXPECT_EQ(d, GcodeDialect::kLinuxCnc);
  EXPECT_FALSE(ParseGcodeDialect("fanuc", &d));
}

TEST(GcodeOutputTest, LabelCannotBreakTheComment) {
  v1::GenerateToolpathRequest request = testing::Fig10Request();
  request.set_label("part (rev 2)\nG0 Z-50");
  absl::StatusOr<std::string> text =
      WriteGcode(request, testing::Fig10Responses(1), GcodeOptions{});
  ASSERT_TRUE(text.ok());
  EXPECT_THAT(*text, HasSubstr("(pocketing: part [rev 2] G0 Z-50)"));
  absl::StatusOr<GcodeProgram> program = ParseGcode(*text);
  ASSERT_TRUE(program.ok()) << program.status();
  for (const GcodeMove& m : program->moves) EXPECT_NE(m.to_z, -50);
}

TEST(GcodeOutputTest, BadOptionsAreRejected) {
  const auto responses = testing::Fig10Responses(1);
  const auto request = testing::Fig10Request();
  GcodeOptions o;
  o.feed_rate = 0;
  EXPECT_EQ(WriteGcode(request, responses, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.depth = -1;
  EXPECT_EQ(WriteGcode(request, responses, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.safe_z = 0;
  EXPECT_EQ(WriteGcode(request, responses, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.decimals = 0;
  EXPECT_EQ(WriteGcode(request, responses, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.step_down = std::nan("");
  EXPECT_EQ(WriteGcode(request, responses, o).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(GcodeReaderTest, RejectsWhatItDoesNotKnow) {
  EXPECT_FALSE(ParseGcode("G21\nG81 X1 Y1 Z-1\n").ok());
  EXPECT_FALSE(ParseGcode("G21\nG0 X1 Y1\nG2 X2 Y2 R1\n").ok());
  EXPECT_FALSE(ParseGcode("G21\nG0 X1 Y1\nG1 X2 Y2\n").ok());  // feed move without F
  EXPECT_FALSE(ParseGcode("G21 (open comment\n").ok());
  absl::StatusOr<GcodeProgram> p = ParseGcode("G21\nG0 X1 Y1 Z5\nQ7\n");
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(std::string(p.status().message()), HasSubstr("line 3"));
  // Incremental mode and absolute arc centers are understood.
  p = ParseGcode("G21 G90\nG0 X0 Y0 Z1\nG91\nG1 X5 Y0 F100\nG90 G90.1\nG3 X5 Y10 I5 J5\n");
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->moves.size(), 3u);
  EXPECT_EQ(p->moves[1].to_x, 5);
  EXPECT_EQ(p->moves[2].center, (Vec2{5, 5}));
}

TEST(GcodeOutputTest, SeveralJobsAreOneProgramJobAfterJob) {
  const v1::GenerateToolpathRequest first = testing::Fig10Request();
  v1::GenerateToolpathRequest second = testing::Fig10Request();
  second.set_label("second");
  const auto a = testing::Fig10Responses(2), b = testing::Fig10Responses(3);
  GcodeOptions options;
  options.depth = 2;
  options.step_down = 1;  // two passes per job
  absl::StatusOr<std::string> text = WriteGcodeJobs({{&first, &a}, {&second, &b}}, options);
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_THAT(*text, HasSubstr("(pocketing: 2 pockets)"));
  EXPECT_THAT(*text, HasSubstr("(pocket 2 of 2: second)"));
  EXPECT_EQ(std::count(text->begin(), text->end(), '%'), 0);
  absl::StatusOr<GcodeProgram> program = ParseGcode(*text);
  ASSERT_TRUE(program.ok()) << program.status();
  const std::vector<CuttingPath> paths = CuttingPaths(*program, 1e-3);
  const size_t na = AllContours(a).size(), nb = AllContours(b).size();
  ASSERT_EQ(paths.size(), 2 * na + 2 * nb);
  // Job 1's two passes, then job 2's: depths -1, -2 per job.
  for (size_t i = 0; i < paths.size(); ++i) {
    const bool in_first = i < 2 * na;
    const size_t k = in_first ? i : i - 2 * na;
    const size_t per_pass = in_first ? na : nb;
    EXPECT_EQ(paths[i].z, k < per_pass ? -1.0 : -2.0) << i;
  }
  EXPECT_EQ(program->spindle_starts, 0);
  EXPECT_TRUE(program->saw_end);
  // One job through WriteGcodeJobs is WriteGcode.
  EXPECT_EQ(*WriteGcodeJobs({{&first, &a}}, options), *WriteGcode(first, a, options));
  EXPECT_EQ(WriteGcodeJobs({}, options).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace pocketing::client
