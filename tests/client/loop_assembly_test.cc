// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/loop_assembly.h"

#include "client/internal/curves.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client::internal {
namespace {

using ::testing::HasSubstr;

Piece LinePiece(Vec2 a, Vec2 b, const std::string& name) { return Piece{{MakeLine(a, b)}, name}; }

std::vector<Piece> SquarePieces(double x0, double y0, double size, const std::string& name) {
  const Vec2 p[4] = {{x0, y0}, {x0 + size, y0}, {x0 + size, y0 + size}, {x0, y0 + size}};
  std::vector<Piece> out;
  for (int i = 0; i < 4; ++i)
    out.push_back(LinePiece(p[i], p[(i + 1) % 4], name + std::to_string(i)));
  return out;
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

TEST(ChainPiecesTest, JoinsShuffledAndReversedPieces) {
  // A square drawn as four lines in a scrambled order, two of them backwards.
  std::vector<Piece> pieces = {
      LinePiece({10, 0}, {10, 10}, "right"),
      LinePiece({0, 10}, {10, 10}, "top (backwards)"),
      LinePiece({0, 0}, {10, 0}, "bottom"),
      LinePiece({0, 0}, {0, 10}, "left (backwards)"),
  };
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-6);
  ASSERT_TRUE(loops.ok()) << loops.status();
  ASSERT_EQ(loops->size(), 1u);
  EXPECT_EQ((*loops)[0].loop.segments_size(), 4);
  ExpectClosedChain((*loops)[0].loop, 0.0);  // exact coordinates: exact joints
  EXPECT_THAT((*loops)[0].source, HasSubstr("right and 3 more"));
}

TEST(ChainPiecesTest, GapsWithinTheToleranceAreJoinedWithoutMovingPoints) {
  std::vector<Piece> pieces = {LinePiece({0, 0}, {10, 0}, "a"),
                               LinePiece({10.0004, 0}, {5, 8}, "b"),
                               LinePiece({5, 8}, {0.0003, 0.0002}, "c")};
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-3);
  ASSERT_TRUE(loops.ok()) << loops.status();
  ASSERT_EQ(loops->size(), 1u);
  ExpectClosedChain((*loops)[0].loop, 1e-3);
  EXPECT_EQ((*loops)[0].loop.segments(1).line().start().x(), 10.0004);
}

TEST(ChainPiecesTest, OpenChainSaysWhereTheGapIs) {
  std::vector<Piece> pieces = {LinePiece({0, 0}, {10, 0}, "LINE at line 4"),
                               LinePiece({10, 0}, {10, 10}, "LINE at line 12"),
                               LinePiece({10, 10.5}, {0, 0}, "LINE at line 20")};
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-3);
  ASSERT_FALSE(loops.ok());
  EXPECT_EQ(loops.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(loops.status().message());
  EXPECT_THAT(message, HasSubstr("open chain"));
  EXPECT_THAT(message, HasSubstr("the end (10, 10) of LINE at line 12"));
  EXPECT_THAT(message, HasSubstr("the start (10, 10.5) of LINE at line 20, 0.5 away"));
  EXPECT_THAT(message, HasSubstr("1 more open ends"));
}

TEST(ChainPiecesTest, ThreeEndsAtOnePointAreABranch) {
  std::vector<Piece> pieces = {LinePiece({0, 0}, {5, 0}, "p"), LinePiece({5, 0}, {5, 5}, "q"),
                               LinePiece({5, 0}, {9, 0}, "r")};
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-3);
  ASSERT_FALSE(loops.ok());
  EXPECT_THAT(std::string(loops.status().message()), HasSubstr("3 ends meet at (5, 0)"));
}

TEST(ChainPiecesTest, SelfClosedPieceIsALoopOfItsOwn) {
  std::vector<Piece> pieces = {Piece{{MakeArc({0, 0}, 1, 0, 2 * std::numbers::pi)}, "circle"}};
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-6);
  ASSERT_TRUE(loops.ok()) << loops.status();
  ASSERT_EQ(loops->size(), 1u);
  EXPECT_EQ((*loops)[0].source, "circle");
}

TEST(NestLoopsTest, EvenOddNestingMakesBoundariesIslandsAndMorePockets) {
  std::vector<Piece> pieces;
  auto add = [&pieces](std::vector<Piece> more) {
    pieces.insert(pieces.end(), more.begin(), more.end());
  };
  add(SquarePieces(20, 20, 20, "island-a"));  // depth 1
  add(SquarePieces(0, 0, 100, "outer"));      // depth 0
  add(SquarePieces(60, 60, 30, "island-b"));  // depth 1
  add(SquarePieces(65, 65, 10, "inner"));     // depth 2: inside island-b
  add(SquarePieces(200, 0, 10, "far"));       // depth 0, disjoint
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-6);
  ASSERT_TRUE(loops.ok()) << loops.status();
  ASSERT_EQ(loops->size(), 5u);
  const std::vector<v1::Pocket> pockets = NestLoops(*loops, 1e-6);
  ASSERT_EQ(pockets.size(), 3u);
  // Pocket order follows the boundaries' order in the input: outer, inner, far.
  EXPECT_EQ(pockets[0].boundary().segments(0).line().start().x(), 0);
  ASSERT_EQ(pockets[0].islands_size(), 2);
  EXPECT_EQ(pockets[0].islands(0).segments(0).line().start().x(), 20);
  EXPECT_EQ(pockets[0].islands(1).segments(0).line().start().x(), 60);
  EXPECT_EQ(pockets[1].boundary().segments(0).line().start().x(), 65);
  EXPECT_EQ(pockets[1].islands_size(), 0);
  EXPECT_EQ(pockets[2].boundary().segments(0).line().start().x(), 200);
  EXPECT_EQ(pockets[2].islands_size(), 0);
}

TEST(NestLoopsTest, CurvedIslandInsideCurvedBoundary) {
  std::vector<Piece> pieces = {Piece{{MakeArc({0, 0}, 1, 0, 2 * std::numbers::pi)}, "small"},
                               Piece{{MakeArc({0.5, 0}, 3, 1, -2 * std::numbers::pi)}, "big"}};
  absl::StatusOr<std::vector<AssembledLoop>> loops = ChainPieces(pieces, 1e-6);
  ASSERT_TRUE(loops.ok());
  const std::vector<v1::Pocket> pockets = NestLoops(*loops, 1e-6);
  ASSERT_EQ(pockets.size(), 1u);
  EXPECT_EQ(pockets[0].boundary().segments(0).arc().radius(), 3);
  ASSERT_EQ(pockets[0].islands_size(), 1);
  EXPECT_EQ(pockets[0].islands(0).segments(0).arc().radius(), 1);
}

}  // namespace
}  // namespace pocketing::client::internal
