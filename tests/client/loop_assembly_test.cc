// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/loop_assembly.h"

#include <numbers>
#include <string>
#include <vector>

#include "client/internal/curves.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client::internal {
namespace {

using ::testing::AllOf;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kPi = std::numbers::pi;

Piece LinePiece(Vec2 a, Vec2 b, const std::string& name) { return Piece{{MakeLine(a, b)}, name}; }

Piece CirclePiece(Vec2 c, double r, double start, double sweep, const std::string& name) {
  return Piece{{MakeArc(c, r, start, sweep)}, name};
}

// SquarePieces returns a square as four LINE pieces named name0..name3
// (counter-clockwise from (x0, y0)).
std::vector<Piece> SquarePieces(double x0, double y0, double size, const std::string& name) {
  const Vec2 p[4] = {{x0, y0}, {x0 + size, y0}, {x0 + size, y0 + size}, {x0, y0 + size}};
  std::vector<Piece> out;
  for (int i = 0; i < 4; ++i) {
    out.push_back(LinePiece(p[i], p[(i + 1) % 4], name + std::to_string(i)));
  }
  return out;
}

void Append(std::vector<Piece>* pieces, const std::vector<Piece>& more) {
  pieces->insert(pieces->end(), more.begin(), more.end());
}

// ExpectClosedChain checks that every segment starts where the previous one
// ends and the last ends at the first's start, within tol.
void ExpectClosedChain(const v1::Loop& loop, double tol) {
  ASSERT_GT(loop.segments_size(), 0);
  for (int i = 0; i < loop.segments_size(); ++i) {
    const int next = (i + 1) % loop.segments_size();
    EXPECT_LE(Distance(EndPoint(loop.segments(i)), StartPoint(loop.segments(next))), tol)
        << "joint after segment " << i;
  }
}

absl::StatusOr<AssembledDrawing> Assemble(const std::vector<Piece>& pieces, double tolerance,
                                          bool strict = false) {
  AssemblyOptions options;
  options.tolerance = tolerance;
  options.strict = strict;
  return AssemblePockets(pieces, options);
}

// LoopCount returns the number of loops (boundaries and islands) of all
// pockets.
int LoopCount(const AssembledDrawing& d) {
  int n = 0;
  for (const v1::Pocket& p : d.pockets) n += 1 + p.islands_size();
  return n;
}

// SourcesOfLoop returns segment_sources[k][j], checked to have one entry per
// segment.
std::vector<std::string> SourcesOfLoop(const AssembledDrawing& d, size_t k, size_t j) {
  EXPECT_LT(k, d.segment_sources.size());
  if (k >= d.segment_sources.size() || j >= d.segment_sources[k].size()) return {};
  const v1::Loop& loop =
      j == 0 ? d.pockets[k].boundary() : d.pockets[k].islands(static_cast<int>(j) - 1);
  EXPECT_EQ(d.segment_sources[k][j].size(), static_cast<size_t>(loop.segments_size()));
  return d.segment_sources[k][j];
}

TEST(AssemblePocketsTest, JoinsShuffledAndReversedPieces) {
  // A square drawn as four lines in a scrambled order, two of them backwards.
  std::vector<Piece> pieces = {
      LinePiece({10, 0}, {10, 10}, "right"),
      LinePiece({0, 10}, {10, 10}, "top (backwards)"),
      LinePiece({0, 0}, {10, 0}, "bottom"),
      LinePiece({0, 0}, {0, 10}, "left (backwards)"),
  };
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-6);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].boundary().segments_size(), 4);
  EXPECT_EQ(d->pockets[0].islands_size(), 0);
  ExpectClosedChain(d->pockets[0].boundary(), 0.0);  // exact coordinates: exact joints
  EXPECT_TRUE(d->warnings.empty()) << d->warnings[0];
}

TEST(AssemblePocketsTest, GapsWithinTheToleranceAreJoinedWithoutMovingPoints) {
  std::vector<Piece> pieces = {LinePiece({0, 0}, {10, 0}, "a"),
                               LinePiece({10.0004, 0}, {5, 8}, "b"),
                               LinePiece({5, 8}, {0.0003, 0.0002}, "c")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  ExpectClosedChain(d->pockets[0].boundary(), 1e-3);
  bool found = false;
  for (const v1::Segment& s : d->pockets[0].boundary().segments()) {
    found = found || s.line().start().x() == 10.0004 || s.line().end().x() == 10.0004;
  }
  EXPECT_TRUE(found) << "the point (10.0004, 0) was moved";
}

TEST(AssemblePocketsTest, SelfClosedPieceIsALoopOfItsOwn) {
  absl::StatusOr<AssembledDrawing> d =
      Assemble({CirclePiece({0, 0}, 1, 0, 2 * kPi, "circle")}, 1e-6);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].boundary().segments_size(), 1);
  EXPECT_EQ(SourcesOfLoop(*d, 0, 0), std::vector<std::string>{"circle"});
}

TEST(AssemblePocketsTest, EvenOddNestingMakesBoundariesIslandsAndMorePockets) {
  std::vector<Piece> pieces;
  Append(&pieces, SquarePieces(20, 20, 20, "island-a"));  // depth 1
  Append(&pieces, SquarePieces(0, 0, 100, "outer"));      // depth 0
  Append(&pieces, SquarePieces(60, 60, 30, "island-b"));  // depth 1
  Append(&pieces, SquarePieces(65, 65, 10, "inner"));     // depth 2: inside island-b
  Append(&pieces, SquarePieces(200, 0, 10, "far"));       // depth 0, disjoint
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-6);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 3u);
  // Pocket k's loops come from the named squares.
  auto square_of = [&](size_t k, size_t j) {
    const std::vector<std::string> s = SourcesOfLoop(*d, k, j);
    return s.empty() ? std::string() : s[0].substr(0, s[0].size() - 1);
  };
  ASSERT_EQ(d->pockets[0].islands_size(), 2);
  EXPECT_EQ(square_of(0, 0), "outer");
  EXPECT_EQ(square_of(0, 1), "island-a");
  EXPECT_EQ(square_of(0, 2), "island-b");
  EXPECT_EQ(square_of(1, 0), "inner");
  EXPECT_EQ(d->pockets[1].islands_size(), 0);
  EXPECT_EQ(square_of(2, 0), "far");
  EXPECT_EQ(d->pockets[2].islands_size(), 0);
}

TEST(AssemblePocketsTest, CurvedIslandInsideCurvedBoundary) {
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 1, 0, 2 * kPi, "small"),
                               CirclePiece({0.5, 0}, 3, 1, -2 * kPi, "big")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-6);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(SourcesOfLoop(*d, 0, 0), std::vector<std::string>{"big"});
  ASSERT_EQ(d->pockets[0].islands_size(), 1);
  EXPECT_EQ(SourcesOfLoop(*d, 0, 1), std::vector<std::string>{"small"});
}

TEST(AssemblePocketsTest, StrayLineIsSkippedWithAWarningNamingItAndItsEnds) {
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "LINE at line ");
  pieces.push_back(LinePiece({20, 0}, {30, 5}, "LINE at line 40"));
  Append(&pieces, {CirclePiece({50, 0}, 3, 0, 2 * kPi, "CIRCLE at line 60")});
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->pockets.size(), 2u);
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0],
              AllOf(HasSubstr("open chain"), HasSubstr("LINE at line 40"), HasSubstr("(20, 0)"),
                    HasSubstr("(30, 5)"), Not(HasSubstr("--tolerance"))));
}

TEST(AssemblePocketsTest, StrictRefusesTheStrayNamingIt) {
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "side");
  pieces.push_back(LinePiece({20, 0}, {30, 5}, "LINE at line 40"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3, /*strict=*/true);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(d.status().message()),
              AllOf(HasSubstr("LINE at line 40"), HasSubstr("(20, 0)"), HasSubstr("(30, 5)")));
}

TEST(AssemblePocketsTest, TJunctionStemIsPrunedAndTheLoopKept) {
  // The bottom edge is drawn in two halves and a stem leaves their joint: 3
  // ends meet at (5, 0); the stem has a free end, so it is the stray.
  std::vector<Piece> pieces = {
      LinePiece({0, 0}, {5, 0}, "bottom-left"), LinePiece({5, 0}, {10, 0}, "bottom-right"),
      LinePiece({10, 0}, {10, 10}, "right"),    LinePiece({10, 10}, {0, 10}, "top"),
      LinePiece({0, 10}, {0, 0}, "left"),       LinePiece({5, -5}, {5, 0}, "stem")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].boundary().segments_size(), 5);
  EXPECT_THAT(SourcesOfLoop(*d, 0, 0), Not(Contains("stem")));
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0], AllOf(HasSubstr("stem"), HasSubstr("(5, -5)"),
                                    HasSubstr("touches other pieces at (5, 0)")));
}

TEST(AssemblePocketsTest, OddClusterLeftAfterPruningIsAnAmbiguousBranch) {
  // A circle of two half arcs with a diameter: 3 ends meet at (-1, 0) and at
  // (1, 0), nothing is free, which arc closes with the line is ambiguous.
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 1, 0, kPi, "upper"),
                               CirclePiece({0, 0}, 1, kPi, kPi, "lower"),
                               LinePiece({-1, 0}, {1, 0}, "diameter")};
  Append(&pieces, SquarePieces(5, 0, 2, "square"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_THAT(SourcesOfLoop(*d, 0, 0), Contains("square0"));
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0], AllOf(HasSubstr("3 ends meet"), HasSubstr("upper"),
                                    HasSubstr("lower"), HasSubstr("diameter")));
  EXPECT_FALSE(Assemble(pieces, 1e-3, /*strict=*/true).ok());
}

TEST(AssemblePocketsTest, SameCircleDrawnTwiceIsOneLoop) {
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 5, 0, 2 * kPi, "CIRCLE at line 10"),
                               CirclePiece({0, 0}, 5, 0, 2 * kPi, "CIRCLE at line 20")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].islands_size(), 0);
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0], AllOf(HasSubstr("CIRCLE at line 10"), HasSubstr("CIRCLE at line 20"),
                                    HasSubstr("drawn again")));
}

TEST(AssemblePocketsTest, SameCircleFromAnotherStartAndBackwardsIsOneLoop) {
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 5, 0, 2 * kPi, "a"),
                               CirclePiece({0, 0.0002}, 5, 2.0, -2 * kPi, "b")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(LoopCount(*d), 1);
  EXPECT_EQ(d->warnings.size(), 1u);
}

TEST(AssemblePocketsTest, CloseButDifferentCirclesAreNotMerged) {
  // 0.01 apart, ten tolerances: an annulus, not a duplicate.
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 5, 0, 2 * kPi, "a"),
                               CirclePiece({0, 0}, 5.01, 0, 2 * kPi, "b")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(LoopCount(*d), 2);
  EXPECT_TRUE(d->warnings.empty());
}

TEST(AssemblePocketsTest, SquareDrawnTwiceIsOneLoop) {
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "first");
  // The second copy backwards and in another order.
  std::vector<Piece> copy = SquarePieces(0, 0, 10, "second");
  for (Piece& p : copy) p.segments[0] = Reversed(p.segments[0]);
  std::swap(copy[0], copy[2]);
  Append(&pieces, copy);
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  EXPECT_EQ(d->pockets[0].boundary().segments_size(), 4);
  EXPECT_EQ(d->pockets[0].islands_size(), 0);
  EXPECT_EQ(d->warnings.size(), 4u);  // one per duplicated line
  for (const std::string& w : d->warnings) {
    EXPECT_THAT(w, AllOf(HasSubstr("first"), HasSubstr("second")));
  }
}

TEST(AssemblePocketsTest, TwoSquaresSharingACornerAreTwoLoops) {
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "a");
  Append(&pieces, SquarePieces(10, 10, 10, "b"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(LoopCount(*d), 2);
  EXPECT_THAT(d->warnings, Not(Contains(HasSubstr("skipped"))));
  for (size_t k = 0; k < d->pockets.size(); ++k) {
    const std::vector<std::string> sources = SourcesOfLoop(*d, k, 0);
    ASSERT_EQ(sources.size(), 4u);
    for (const std::string& s : sources) EXPECT_EQ(s[0], sources[0][0]) << "loops mixed";
    ExpectClosedChain(d->pockets[k].boundary(), 1e-3);
  }
}

TEST(AssemblePocketsTest, TriangleTouchingACornerIsPairedWithoutMixingLoops) {
  // At (0, 0) the ends leave at -159 (triangle), 0, 90 (square) and 153
  // degrees (triangle): pairing neighbours from -180 would mix the loops.
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "s");
  pieces.push_back(LinePiece({-8, 4}, {-8, -3}, "t0"));
  pieces.push_back(LinePiece({-8, -3}, {0, 0}, "t1"));
  pieces.push_back(LinePiece({0, 0}, {-8, 4}, "t2"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(LoopCount(*d), 2);
  for (size_t k = 0; k < d->pockets.size(); ++k) {
    const std::vector<std::string> sources = SourcesOfLoop(*d, k, 0);
    ASSERT_FALSE(sources.empty());
    for (const std::string& s : sources) EXPECT_EQ(s[0], sources[0][0]) << "loops mixed";
  }
}

TEST(AssemblePocketsTest, FigureEightOfTwoCirclesIsTwoLoops) {
  // Both circles start and end at the touching point (0, 0), with the same
  // tangent there: their curvature orders them.
  std::vector<Piece> pieces = {CirclePiece({-1, 0}, 1, 0, 2 * kPi, "left"),
                               CirclePiece({1, 0}, 1, kPi, 2 * kPi, "right")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(LoopCount(*d), 2);
  EXPECT_THAT(d->warnings, Not(Contains(HasSubstr("skipped"))));
}

TEST(AssemblePocketsTest, UnusableLoopIsSkippedLikeAStray) {
  // A circle of radius 0.0005 is below the tolerance 0.001 (core's
  // FindDefect refuses it).
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "s");
  pieces.push_back(CirclePiece({20, 0}, 0.0005, 0, 2 * kPi, "CIRCLE at line 50"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(LoopCount(*d), 1);
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0], AllOf(HasSubstr("unusable loop"), HasSubstr("CIRCLE at line 50")));
  EXPECT_FALSE(Assemble(pieces, 1e-3, /*strict=*/true).ok());
}

TEST(AssemblePocketsTest, StrictStillMergesDuplicates) {
  std::vector<Piece> pieces = {CirclePiece({0, 0}, 5, 0, 2 * kPi, "a"),
                               CirclePiece({0, 0}, 5, 0, 2 * kPi, "b")};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3, /*strict=*/true);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(LoopCount(*d), 1);
}

// BrokenSquare returns a square whose corner (10, 0) is open by `gap`.
std::vector<Piece> BrokenSquare(double gap) {
  return {LinePiece({0, 0}, {10, 0}, "LINE at line 4"),
          LinePiece({10 + gap, 0}, {10, 10}, "LINE at line 12"),
          LinePiece({10, 10}, {0, 10}, "LINE at line 20"),
          LinePiece({0, 10}, {0, 0}, "LINE at line 28")};
}

TEST(AssemblePocketsTest, GapOfThreeTolerancesSaysWhichToleranceJoinsIt) {
  std::vector<Piece> pieces = BrokenSquare(0.003);
  pieces.push_back(CirclePiece({50, 0}, 3, 0, 2 * kPi, "CIRCLE at line 40"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->pockets.size(), 1u);
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(
      d->warnings[0],
      AllOf(HasSubstr("open chain of 4 pieces"), HasSubstr("the end (10, 0) of LINE at line 4"),
            HasSubstr("the start (10.003, 0) of LINE at line 12"), HasSubstr("0.003 apart"),
            HasSubstr("--tolerance 0.0031 would join them")));
  // The suggestion does join them.
  absl::StatusOr<AssembledDrawing> joined = Assemble(BrokenSquare(0.003), 0.0031);
  ASSERT_TRUE(joined.ok()) << joined.status();
  EXPECT_EQ(joined->pockets.size(), 1u);
  EXPECT_TRUE(joined->warnings.empty());
}

TEST(AssemblePocketsTest, GapOfTwentyTolerancesIsAPlainOpenChain) {
  std::vector<Piece> pieces = BrokenSquare(0.02);
  pieces.push_back(CirclePiece({50, 0}, 3, 0, 2 * kPi, "CIRCLE at line 40"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_THAT(d->warnings[0],
              AllOf(HasSubstr("open chain"), HasSubstr("(10, 0)"), HasSubstr("(10.02, 0)"),
                    HasSubstr("0.02 away"), Not(HasSubstr("--tolerance"))));
}

TEST(AssemblePocketsTest, NothingClosedIsAnErrorListingTheStrays) {
  absl::StatusOr<AssembledDrawing> d = Assemble(BrokenSquare(0.003), 1e-3);
  ASSERT_FALSE(d.ok());
  // NOT_FOUND: the readers then say "no closed loop".
  EXPECT_EQ(d.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(d.status().message()),
              AllOf(HasSubstr("LINE at line 4"), HasSubstr("LINE at line 28"),
                    HasSubstr("--tolerance 0.0031")));
  d = Assemble({LinePiece({0, 0}, {1, 0}, "LINE at line 4")}, 1e-3);
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("LINE at line 4 from (0, 0) to (1, 0)"));
}

TEST(AssemblePocketsTest, ManyStraysGiveABoundedNumberOfWarnings) {
  std::vector<Piece> pieces = SquarePieces(0, 0, 10, "s");
  for (int i = 0; i < 200; ++i) {
    pieces.push_back(LinePiece({20.0 + i, 0}, {20.0 + i, 5}, "hatch " + std::to_string(i)));
  }
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->pockets.size(), 1u);
  ASSERT_EQ(d->warnings.size(), 51u);
  EXPECT_THAT(d->warnings.back(), HasSubstr("150 more"));
}

TEST(AssemblePocketsTest, SegmentSourcesNameEachSegmentsPieceThroughReversal) {
  // A triangle: one forward line, one backward line and a backward
  // two-segment piece (a polyline drawn as one entity).
  Piece two{{MakeLine({0, 10}, {0, 5}), MakeLine({0, 5}, {0, 0})}, "LWPOLYLINE at line 30"};
  Piece backward_two{{Reversed(two.segments[1]), Reversed(two.segments[0])}, two.source};
  std::vector<Piece> pieces = {LinePiece({0, 0}, {10, 0}, "LINE at line 10"),
                               LinePiece({0, 10}, {10, 0}, "LINE at line 20 (backwards)"),
                               backward_two};
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 1u);
  const v1::Loop& loop = d->pockets[0].boundary();
  const std::vector<std::string> sources = SourcesOfLoop(*d, 0, 0);
  ASSERT_EQ(sources.size(), 4u);
  ExpectClosedChain(loop, 1e-3);
  // Each segment is named by the piece that holds its curve (either way).
  for (int s = 0; s < loop.segments_size(); ++s) {
    const Vec2 a = StartPoint(loop.segments(s)), b = EndPoint(loop.segments(s));
    std::string expected;
    for (const Piece& p : pieces) {
      for (const v1::Segment& ps : p.segments) {
        const Vec2 pa = StartPoint(ps), pb = EndPoint(ps);
        if ((pa == a && pb == b) || (pa == b && pb == a)) expected = p.source;
      }
    }
    EXPECT_EQ(sources[s], expected) << "segment " << s;
  }
}

// RectangleLoop returns the rectangle as four LINE pieces.
std::vector<Piece> Rectangle(Vec2 lo, Vec2 hi, const std::string& name) {
  const Vec2 p[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
  std::vector<Piece> out;
  for (int i = 0; i < 4; ++i) {
    out.push_back(LinePiece(p[i], p[(i + 1) % 4], name + " side " + std::to_string(i)));
  }
  return out;
}

// The next two tests need core's boolean (core/region.h); they fail against
// the nesting-only ResolveRegion, which neither sees crossings nor notes them.

TEST(AssemblePocketsTest, OverlappingRectanglesGiveDisjointPocketsCoveringTheEvenOddRegion) {
  std::vector<Piece> pieces = Rectangle({0, 0}, {10, 10}, "rect-a");
  Append(&pieces, Rectangle({5, 5}, {15, 15}, "rect-b"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  struct Flat {
    std::vector<Vec2> boundary;
    std::vector<std::vector<Vec2>> islands;
  };
  std::vector<Flat> flats;
  for (const v1::Pocket& p : d->pockets) {
    Flat f{FlattenLoop(p.boundary(), 1e-4), {}};
    for (const v1::Loop& island : p.islands()) f.islands.push_back(FlattenLoop(island, 1e-4));
    flats.push_back(std::move(f));
  }
  // Cell centres of a 0.1 grid: never on an edge, and exact for these
  // axis-aligned rectangles (the even-odd area 150 is 15000 cells of 0.01).
  int wrong = 0, inside = 0;
  for (int i = -10; i < 160; ++i) {
    for (int j = -10; j < 160; ++j) {
      const Vec2 q{0.05 + 0.1 * i, 0.05 + 0.1 * j};
      const bool in_a = q.x > 0 && q.x < 10 && q.y > 0 && q.y < 10;
      const bool in_b = q.x > 5 && q.x < 15 && q.y > 5 && q.y < 15;
      const bool even_odd = in_a != in_b;
      int covering = 0;
      for (const Flat& f : flats) {
        bool in = PointInPolygon(f.boundary, q);
        for (const std::vector<Vec2>& island : f.islands) in = in && !PointInPolygon(island, q);
        covering += in ? 1 : 0;
      }
      inside += even_odd ? 1 : 0;
      wrong += covering != (even_odd ? 1 : 0) ? 1 : 0;
    }
  }
  EXPECT_EQ(inside, 15000);  // 150 area units of 0.01
  EXPECT_EQ(wrong, 0) << "sample points covered by no pocket or by several, of 28900";
}

TEST(AssemblePocketsTest, RegionNotesBecomeWarningsNamingTheLoops) {
  std::vector<Piece> pieces = Rectangle({0, 0}, {10, 10}, "rect-a");
  Append(&pieces, Rectangle({5, 5}, {15, 15}, "rect-b"));
  absl::StatusOr<AssembledDrawing> d = Assemble(pieces, 1e-3);
  ASSERT_TRUE(d.ok()) << d.status();
  bool named = false;
  for (const std::string& w : d->warnings) {
    named = named || (w.find("rect-a") != std::string::npos &&
                      w.find("rect-b") != std::string::npos && w.find("at (") == 0);
  }
  EXPECT_TRUE(named) << "no warning names both crossing loops and the point";
}

}  // namespace
}  // namespace pocketing::client::internal
