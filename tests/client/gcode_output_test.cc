// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/gcode_output.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "client/internal/curves.h"
#include "client/internal/gcode_reader.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/plan_job.h"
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
using ::testing::Not;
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

// EmptyJob is the stream of a job whose tool fits nowhere: accepted, then a
// summary with no level and the runner's warning.
std::vector<v1::GenerateToolpathResponse> EmptyJob(const std::string& warning) {
  std::vector<v1::GenerateToolpathResponse> out(2);
  out[0].mutable_accepted()->set_job_id("empty");
  out[1].mutable_summary()->set_level_count(0);
  if (!warning.empty()) out[1].mutable_summary()->add_warnings(warning);
  return out;
}

constexpr char kDoesNotFit[] =
    "the tool (radius 11) does not fit anywhere in the pocket: the largest distance from the "
    "boundary is 3.5";

TEST(GcodeOutputTest, NothingToCutReasonComesFromTheSummary) {
  EXPECT_FALSE(NothingToCutReason(testing::Fig10Responses(2)).has_value());
  EXPECT_EQ(NothingToCutReason(EmptyJob(kDoesNotFit)), std::string(kDoesNotFit));
  // The warning that says why wins over the others.
  std::vector<v1::GenerateToolpathResponse> both = EmptyJob("grid note");
  both[1].mutable_summary()->add_warnings(kDoesNotFit);
  EXPECT_EQ(NothingToCutReason(both), std::string(kDoesNotFit));
  EXPECT_EQ(NothingToCutReason(EmptyJob("a; b")), "a; b");
  EXPECT_EQ(NothingToCutReason(EmptyJob("")), "no level");
  // A level without any contour cuts nothing either.
  std::vector<v1::GenerateToolpathResponse> hollow = EmptyJob("");
  hollow.insert(hollow.begin() + 1, v1::GenerateToolpathResponse());
  hollow[1].mutable_level()->set_offset(11);
  hollow[1].mutable_level()->add_contours();
  EXPECT_EQ(NothingToCutReason(hollow), "no level has a contour");
  // One pass with points is something to cut.
  std::vector<v1::GenerateToolpathResponse> planned = EmptyJob("");
  planned[0].mutable_passes()->add_passes()->add_points()->set_x(1);
  EXPECT_FALSE(NothingToCutReason(planned).has_value());
}

TEST(GcodeOutputTest, NothingToCutIsACommentWhereTheJobsMovesWouldBe) {
  const v1::GenerateToolpathRequest first = testing::Fig10Request();
  v1::GenerateToolpathRequest second = testing::Fig10Request();
  second.set_label("tiny");
  const auto a = testing::Fig10Responses(2);
  const auto b = EmptyJob(kDoesNotFit);
  GcodeOptions options;
  options.spindle_rpm = 12000;
  options.step_down = 0.5;  // two passes: the comment is written once, not per pass
  absl::StatusOr<std::string> text = WriteGcodeJobs({{&first, &a}, {&second, &b}}, options);
  ASSERT_TRUE(text.ok()) << text.status();
  const std::vector<std::string> lines = absl::StrSplit(*text, '\n');
  auto index_of = [&lines](absl::string_view prefix) {
    for (size_t i = 0; i < lines.size(); ++i) {
      if (absl::StartsWith(lines[i], prefix)) return i;
    }
    return lines.size();
  };
  const size_t pocket2 = index_of("(pocket 2 of 2: tiny)");
  const size_t nothing = index_of("(nothing to cut: the tool [radius 11] does not fit");
  const size_t end = index_of("M2");
  ASSERT_LT(pocket2, lines.size()) << *text;
  EXPECT_EQ(nothing, pocket2 + 1) << *text;
  ASSERT_LT(end, lines.size());
  // The reason is whole, wrapped over comment lines of at most 72 characters,
  // and no move follows it: only the spindle stop and the end.
  std::string joined;
  for (size_t i = nothing; i < end - 1; ++i) {
    EXPECT_LE(lines[i].size(), 72u) << lines[i];
    ASSERT_TRUE(absl::StartsWith(lines[i], "(")) << lines[i];
    absl::StrAppend(&joined, i == nothing ? "" : " ", lines[i].substr(1, lines[i].size() - 2));
  }
  EXPECT_THAT(joined, HasSubstr("the largest distance from the boundary is 3.5"));
  EXPECT_EQ(lines[end - 1], "M5");
  absl::StatusOr<GcodeProgram> program = ParseGcode(*text);
  ASSERT_TRUE(program.ok()) << program.status();
  EXPECT_EQ(CuttingPaths(*program, 1e-3).size(), 2 * AllContours(a).size());
  EXPECT_EQ(program->spindle_starts, 1);
}

TEST(GcodeOutputTest, AProgramWithNothingToCutIsStillValidAndSaysWhy) {
  const v1::GenerateToolpathRequest request = testing::Fig10Request();
  const auto empty = EmptyJob(kDoesNotFit);
  for (GcodeDialect dialect : {GcodeDialect::kGrbl, GcodeDialect::kLinuxCnc}) {
    GcodeOptions options;
    options.dialect = dialect;
    options.spindle_rpm = 12000;
    options.notes = {"pocket 2 of 2 (x#2) failed: not in this program"};
    absl::StatusOr<std::string> text = WriteGcode(request, empty, options);
    ASSERT_TRUE(text.ok()) << text.status();
    EXPECT_THAT(*text, HasSubstr("(nothing to cut: the tool [radius 11] does not fit"));
    EXPECT_THAT(*text, HasSubstr("(pocket 2 of 2 [x#2] failed: not in this program)"));
    absl::StatusOr<GcodeProgram> program = ParseGcode(*text);
    ASSERT_TRUE(program.ok()) << program.status() << "\n" << *text;
    EXPECT_TRUE(program->saw_units);
    EXPECT_TRUE(program->saw_end);
    EXPECT_TRUE(CuttingPaths(*program, 1e-3).empty());
    // No spindle for a program that cuts nothing.
    EXPECT_EQ(program->spindle_starts, 0);
    EXPECT_THAT(*text, Not(HasSubstr("M3")));
  }
}

// --- Machining plans.

// PlanProgram writes and parses the program of a real plan.
struct PlanProgram {
  std::vector<v1::GenerateToolpathResponse> events;
  std::vector<const v1::MachiningPass*> passes;
  std::string text;
  GcodeProgram program;
};

PlanProgram WritePlan(const v1::MachiningOptions& machining, const GcodeOptions& options) {
  PlanProgram out;
  const v1::GenerateToolpathRequest request = testing::SquarePlanRequest(machining);
  out.events = testing::RunPlan(request);
  out.passes = testing::Passes(out.events);
  EXPECT_FALSE(out.passes.empty());
  absl::StatusOr<std::string> text = WriteGcode(request, out.events, options);
  EXPECT_TRUE(text.ok()) << text.status();
  if (!text.ok()) return out;
  out.text = *text;
  absl::StatusOr<GcodeProgram> program = ParseGcode(out.text);
  EXPECT_TRUE(program.ok()) << program.status();
  if (program.ok()) out.program = *program;
  return out;
}

bool IsArc(const GcodeMove& m) {
  return m.kind == GcodeMove::kArcClockwise || m.kind == GcodeMove::kArcCounterClockwise;
}

// ExpectPlanProgram checks what a plan's program must do at each of its
// `layers` depths: every rapid is at safe Z or goes to it; each layer has
// one rapid XY move per retract link (the approach included) and a G1 at the
// layer's depth from each stay-down link's start to its end, with no rapid
// between; feed moves stay between the stock top and the layer's depth, and
// every descending feed move is no steeper than the entry angle (helix
// pieces as arcs, ramp legs as lines) unless it is a straight plunge.
void ExpectPlanProgram(const PlanProgram& plan, const GcodeOptions& options, int layers,
                       double entry_angle) {
  const std::vector<GcodeMove>& moves = plan.program.moves;
  ASSERT_FALSE(moves.empty());
  size_t rapid_xy = 0;
  for (const GcodeMove& m : moves) {
    if (m.kind != GcodeMove::kRapid) {
      EXPECT_LE(m.to_z, 0.0) << "line " << m.line;
      EXPECT_GE(m.to_z, -options.depth - 1e-12) << "line " << m.line;
      continue;
    }
    // (The program's first moves start where nothing is known yet: NaN.)
    if (std::isnan(m.from_z)) continue;
    auto moved = [](double from, double to) {
      return !std::isnan(to) && (std::isnan(from) || from != to);
    };
    const bool xy = moved(m.from_x, m.to_x) || moved(m.from_y, m.to_y);
    if (xy) {
      ++rapid_xy;
      EXPECT_EQ(m.from_z, options.safe_z) << "rapid below safe Z at line " << m.line;
      EXPECT_EQ(m.to_z, options.safe_z) << "line " << m.line;
    } else {
      EXPECT_EQ(m.to_z, options.safe_z) << "a rapid Z move not to safe Z at line " << m.line;
    }
  }
  size_t retracts = 0, stay_down = 0;
  for (size_t i = 0; i < plan.passes.size(); ++i) {
    (i == 0 || plan.passes[i]->link().kind() == v1::LINK_KIND_RETRACT ? retracts : stay_down) += 1;
  }
  const v1::MachiningSummary& m = plan.events.back().summary().machining();
  EXPECT_EQ(retracts, m.retracts());
  EXPECT_EQ(stay_down, m.stay_down_links());
  EXPECT_EQ(rapid_xy, layers * retracts);

  // Every stay-down link is one G1 at depth in each layer.
  const double q = kQuantum;
  for (int layer = 1; layer <= layers; ++layer) {
    const double z = -options.depth * layer / layers;
    for (size_t i = 1; i < plan.passes.size(); ++i) {
      const v1::MachiningPass::Link& link = plan.passes[i]->link();
      if (link.kind() != v1::LINK_KIND_STAY_DOWN) continue;
      const Vec2 from = ToVec2(link.from()), to = ToVec2(link.to());
      if (Distance(from, to) < 2 * q) continue;  // too short to write
      int found = 0;
      for (const GcodeMove& g : moves) {
        if (g.kind == GcodeMove::kLinear && g.from_z == z && g.to_z == z &&
            Distance({g.from_x, g.from_y}, from) <= q && Distance({g.to_x, g.to_y}, to) <= q) {
          ++found;
        }
      }
      EXPECT_GE(found, 1) << "stay-down link " << i << " at Z " << z;
    }
  }
  // Descents: no steeper than the entry angle, except straight plunges.
  const double slope = std::tan(entry_angle);
  for (const GcodeMove& g : moves) {
    if (g.kind == GcodeMove::kRapid || !(g.to_z < g.from_z)) continue;
    double horizontal = 0.0;
    if (IsArc(g)) {
      const Vec2 c = g.center;
      const double r = Distance({g.from_x, g.from_y}, c);
      double sweep =
          std::atan2(g.to_y - c.y, g.to_x - c.x) - std::atan2(g.from_y - c.y, g.from_x - c.x);
      if (g.kind == GcodeMove::kArcCounterClockwise) {
        while (sweep <= 0) sweep += 2 * kPi;
      } else {
        while (sweep >= 0) sweep -= 2 * kPi;
      }
      horizontal = r * std::abs(sweep);
    } else {
      horizontal = Distance({g.from_x, g.from_y}, {g.to_x, g.to_y});
      if (horizontal == 0.0) continue;  // a plunge
    }
    EXPECT_LE(g.from_z - g.to_z, slope * horizontal * (1 + 1e-6) + 2 * q) << "line " << g.line;
  }
}

TEST(GcodeOutputTest, PlanWithHelixEntriesIsTheWholeToolpath) {
  v1::MachiningOptions machining;
  machining.set_clear_residuals(true);
  machining.set_entry(v1::ENTRY_KIND_HELIX);
  machining.set_entry_angle(0.1);
  GcodeOptions options;
  options.depth = 2;
  options.step_down = 1;  // two layers
  const PlanProgram plan = WritePlan(machining, options);
  ASSERT_FALSE(HasFailure());
  EXPECT_THAT(plan.text, HasSubstr("(machining plan: "));
  ExpectPlanProgram(plan, options, 2, 0.1);
  // The first pass goes in by a helix: arcs with Z, about its centre.
  const v1::MachiningPass& first = *plan.passes.front();
  ASSERT_EQ(first.entry().kind(), v1::ENTRY_KIND_HELIX);
  int helix_pieces = 0;
  for (const GcodeMove& g : plan.program.moves) {
    if (IsArc(g) && g.to_z != g.from_z) {
      ++helix_pieces;
      EXPECT_EQ(g.kind == GcodeMove::kArcCounterClockwise, first.entry().counter_clockwise());
    }
  }
  EXPECT_GE(helix_pieces, 2);
  bool around_first_centre = false;
  for (const GcodeMove& g : plan.program.moves) {
    if (IsArc(g) && g.to_z != g.from_z) {
      around_first_centre |= Distance(g.center, ToVec2(first.entry().center())) <= 2 * kQuantum;
    }
  }
  EXPECT_TRUE(around_first_centre);
  // Residual passes are written too: the program's feed moves reach every
  // residual pass's end.
  for (const v1::MachiningPass* p : plan.passes) {
    if (p->kind() != v1::PASS_KIND_RESIDUAL) continue;
    const Vec2 end = ToVec2(p->points(p->points_size() - 1));
    bool reached = false;
    for (const GcodeMove& g : plan.program.moves) {
      reached |= g.kind != GcodeMove::kRapid && Distance({g.to_x, g.to_y}, end) <= kQuantum;
    }
    EXPECT_TRUE(reached) << "residual pass " << p->index();
  }
}

TEST(GcodeOutputTest, PlanWithRampEntriesDescendsAlongThePass) {
  v1::MachiningOptions machining;
  machining.set_entry(v1::ENTRY_KIND_RAMP);
  machining.set_entry_angle(0.05);
  machining.set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
  GcodeOptions options;
  options.depth = 1;
  const PlanProgram plan = WritePlan(machining, options);
  ASSERT_FALSE(HasFailure());
  ExpectPlanProgram(plan, options, 1, 0.05);
  int ramp_moves = 0;
  for (const GcodeMove& g : plan.program.moves) {
    ramp_moves += g.kind == GcodeMove::kLinear && g.to_z != g.from_z && g.to_z < 0 &&
                  (g.to_x != g.from_x || g.to_y != g.from_y);
  }
  EXPECT_GE(ramp_moves, 2);  // out and back at least
  EXPECT_GE(plan.events.back().summary().machining().ramp_entries(), 1u);
}

TEST(GcodeOutputTest, PlanWithPlungeEntriesGoesStraightDown) {
  v1::MachiningOptions machining;
  machining.set_entry(v1::ENTRY_KIND_PLUNGE);
  GcodeOptions options;
  const PlanProgram plan = WritePlan(machining, options);
  ASSERT_FALSE(HasFailure());
  ExpectPlanProgram(plan, options, 1, 0.05);
  for (const GcodeMove& g : plan.program.moves) {
    if (g.to_z < g.from_z && g.kind != GcodeMove::kRapid) {
      EXPECT_EQ(g.kind, GcodeMove::kLinear);
      EXPECT_EQ(g.to_x, g.from_x);
      EXPECT_EQ(g.to_y, g.from_y);
    }
  }
}

TEST(GcodeOutputTest, FeedByEngagementScalesEachMoveByOneOverSineBelowNinetyDegrees) {
  v1::MachiningOptions machining;
  machining.set_report_engagement(true);
  GcodeOptions options;
  options.feed_by_engagement = true;
  options.max_feed_scale = 2.5;
  const PlanProgram plan = WritePlan(machining, options);
  ASSERT_FALSE(HasFailure());
  // The moves at depth, in order, against the passes' moves in order: each
  // pass's moves are one G1 each at feed_rate · min(2.5, 1/sin(e)) (5% steps,
  // 1 from 90 degrees), after its link.
  std::vector<double> want;
  for (const v1::MachiningPass* p : plan.passes) {
    const int moves = p->closed() ? p->points_size() : p->points_size() - 1;
    ASSERT_EQ(p->engagement_size(), moves);
    for (int i = 0; i < moves; ++i) {
      const double e = p->engagement(i);
      double scale = 1.0;
      if (e < 0.5 * std::numbers::pi) {
        scale = std::sin(e) > 0.0 ? std::min(2.5, 1.0 / std::sin(e)) : 2.5;
        scale = std::max(1.0, std::floor(scale * 20.0) / 20.0);
      }
      want.push_back(options.feed_rate * scale);
    }
  }
  double lowest = 1e300, highest = 0.0;
  for (double f : want) {
    lowest = std::min(lowest, f);
    highest = std::max(highest, f);
  }
  // The square plan cuts at full width somewhere and lightly elsewhere.
  EXPECT_EQ(lowest, options.feed_rate);
  EXPECT_GT(highest, options.feed_rate);
  // Every cutting G1 in the XY plane runs at one of the feeds the moves ask.
  int checked = 0;
  for (const GcodeMove& g : plan.program.moves) {
    if (g.kind != GcodeMove::kLinear || g.to_z >= 0.0 || g.from_z != g.to_z) continue;
    if (g.from_x == g.to_x && g.from_y == g.to_y) continue;
    EXPECT_TRUE(std::find(want.begin(), want.end(), g.feed) != want.end()) << g.line;
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(want.size()) / 2);
  // Off by default: one feed.
  GcodeOptions plain;
  const PlanProgram flat = WritePlan(machining, plain);
  for (const GcodeMove& g : flat.program.moves) {
    if (g.kind == GcodeMove::kLinear && g.to_z < 0.0 && g.from_z == g.to_z) {
      EXPECT_EQ(g.feed, plain.feed_rate) << g.line;
    }
  }
}

TEST(GcodeOutputTest, MaxFeedScaleOutOfRangeIsRejected) {
  GcodeOptions options;
  options.max_feed_scale = 0.5;
  const v1::GenerateToolpathRequest request = testing::Fig10Request();
  absl::StatusOr<std::string> text = WriteGcode(request, testing::Fig10Responses(2), options);
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(std::string(text.status().message()), HasSubstr("max feed scale"));
}

}  // namespace
}  // namespace pocketing::client
