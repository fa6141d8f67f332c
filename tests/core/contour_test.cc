// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/contour.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

namespace pocketing {
namespace {

Grid MakeGrid(double x0, double y0, double h, uint32_t w, uint32_t hgt) {
  Grid g;
  g.origin = {x0, y0};
  g.h = h;
  g.width = w;
  g.height = hgt;
  return g;
}

std::vector<double> Sample(const Grid& g, const std::function<double(Vec2)>& f) {
  std::vector<double> v(g.node_count());
  for (uint32_t n = 0; n < g.node_count(); ++n) v[n] = f(g.PositionOf(n));
  return v;
}

// Properly crossing: segments ab and cd share an interior point.
bool SegmentsCross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 &&
         d4 != 0;
}

// Checks every invariant TraceContours promises: closed loops of >= 3
// vertices, no repeated point, no crossing of any two edges of any loops,
// every vertex on its grid edge with the above side on the left.
void ExpectWellFormed(const Grid& g, const std::vector<double>& values, double level,
                      const std::vector<ContourLoop>& loops) {
  std::vector<std::pair<Vec2, Vec2>> edges;
  for (const ContourLoop& loop : loops) {
    ASSERT_GE(loop.vertices.size(), 3u);
    const size_t n = loop.vertices.size();
    for (size_t k = 0; k < n; ++k) {
      const ContourVertex& v = loop.vertices[k];
      edges.push_back({v.point, loop.vertices[(k + 1) % n].point});
      EXPECT_NE(v.point, loop.vertices[(k + 1) % n].point);
      if (v.below == v.above) continue;  // an edge to the virtual padding ring
      EXPECT_LT(values[v.below], level);
      EXPECT_GE(values[v.above], level);
      // On the edge between its two nodes, strictly inside it.
      const Vec2 a = g.PositionOf(v.below), b = g.PositionOf(v.above);
      EXPECT_NEAR(Distance(a, v.point) + Distance(v.point, b), Distance(a, b), 1e-12);
      EXPECT_NEAR(Distance(a, b), g.h, 1e-12);
    }
  }
  for (size_t i = 0; i < edges.size(); ++i) {
    for (size_t j = i + 1; j < edges.size(); ++j) {
      ASSERT_FALSE(SegmentsCross(edges[i].first, edges[i].second, edges[j].first, edges[j].second))
          << "edges " << i << " and " << j << " cross";
    }
  }
}

TEST(ContourTest, CircleIsOneCounterClockwiseLoopOnTheCircle) {
  const Grid g = MakeGrid(-10, -10, 0.5, 41, 41);
  // phi = 6 - |p|: above (phi >= 2) inside the circle of radius 4.
  const auto values = Sample(g, [](Vec2 p) { return 6.0 - Norm(p); });
  const auto loops = TraceContours(g, values, 2.0);
  ASSERT_EQ(loops.size(), 1u);
  ExpectWellFormed(g, values, 2.0, loops);
  EXPECT_GT(loops[0].signed_area, 0.0);
  // Linear interpolation of the exact distance along grid lines: the vertex
  // lies on the chord of the circle between the two nodes, within h^2/(8r) of
  // the circle... plus the interpolation error along an edge, bounded by h^2/(2r).
  for (const ContourVertex& v : loops[0].vertices) {
    EXPECT_NEAR(Norm(v.point), 4.0, 0.5 * 0.5 * 0.5 / 4.0);
  }
  // The polygon's area approaches pi r^2.
  EXPECT_NEAR(loops[0].signed_area, std::numbers::pi * 16.0, 0.2);
}

TEST(ContourTest, HoleRunsClockwise) {
  const Grid g = MakeGrid(-10, -10, 0.5, 41, 41);
  // phi = |p| - 1: above outside the circle of radius 3 (level 2); the field
  // is above on the grid border too, so the outer loop runs along the
  // virtual padding ring.
  const auto values = Sample(g, [](Vec2 p) { return Norm(p) - 1.0; });
  const auto loops = TraceContours(g, values, 2.0);
  ASSERT_EQ(loops.size(), 2u);
  int holes = 0, outers = 0;
  for (const auto& loop : loops) (loop.signed_area < 0 ? holes : outers)++;
  EXPECT_EQ(holes, 1);
  EXPECT_EQ(outers, 1);
}

TEST(ContourTest, TwoCirclesMergeWhenTheLevelDrops) {
  const Grid g = MakeGrid(-10, -6, 0.25, 81, 49);
  // Two cones with apexes at (+-3, 0): phi = 5 - distance to nearest apex.
  const auto values = Sample(g, [](Vec2 p) {
    return 5.0 - std::min(Distance(p, {-3, 0}), Distance(p, {3, 0}));
  });
  // At level 2.5 the discs (radius 2.5) are separate: two loops.
  auto loops = TraceContours(g, values, 2.5);
  ExpectWellFormed(g, values, 2.5, loops);
  EXPECT_EQ(loops.size(), 2u);
  // At level 1 (radius 4) they overlap: one loop.
  loops = TraceContours(g, values, 1.0);
  ExpectWellFormed(g, values, 1.0, loops);
  EXPECT_EQ(loops.size(), 1u);
  EXPECT_GT(loops[0].signed_area, 0.0);
}

TEST(ContourTest, SaddleCellsFollowTheAsymptoticDecider) {
  // One cell with corners (0,0) = +1, (1,0) = -1, (1,1) = +1, (0,1) = -1,
  // inside a 4x4 grid of nodes padded with -1 (below): the saddle.
  const Grid g = MakeGrid(0, 0, 1.0, 4, 4);
  std::vector<double> v(16, -1.0);
  v[g.Index(1, 1)] = 1.0;
  v[g.Index(2, 2)] = 1.0;
  v[g.Index(2, 1)] = -1.0;
  v[g.Index(1, 2)] = -1.0;
  // Saddle value (1·1 - (-1)(-1)) / (1 + 1 + 1 + 1) = 0: at level 0 the
  // decider joins the above corners (saddle >= level): one loop.
  auto loops = TraceContours(g, v, 0.0);
  ExpectWellFormed(g, v, 0.0, loops);
  EXPECT_EQ(loops.size(), 1u);
  // Lower the diagonal (2,1)-(1,2) further: saddle value
  // (1 - 4) / (2 + 4) < 0: the above corners separate into two loops.
  v[g.Index(2, 1)] = -2.0;
  v[g.Index(1, 2)] = -2.0;
  loops = TraceContours(g, v, 0.0);
  ExpectWellFormed(g, v, 0.0, loops);
  EXPECT_EQ(loops.size(), 2u);
}

TEST(ContourTest, RandomFieldsGiveWellFormedLoops) {
  // A sum of random bumps has many saddles, touching values and tiny loops.
  const Grid g = MakeGrid(0, 0, 1.0, 40, 40);
  uint64_t state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> v(g.node_count());
    for (double& x : v) x = std::floor(next() * 5.0);  // many exact ties at the level
    const double level = 2.0;
    const auto loops = TraceContours(g, v, level);
    ExpectWellFormed(g, v, level, loops);
    EXPECT_FALSE(loops.empty());
  }
}

TEST(ContourTest, EveryLayoutGivesTheSameLoops) {
  // The march stores its field in row groups (NodeLayout::Grouped); traced
  // through a NodeView, it must give the loops the row-major copy gives,
  // vertex for vertex, whole-grid and near-node tracing alike. 37 x 21
  // nodes: the last row group is partial.
  const Grid g = MakeGrid(0, 0, 0.5, 37, 21);
  const auto row_major =
      Sample(g, [](Vec2 p) { return std::sin(0.7 * p.x) * std::cos(0.9 * p.y) + 0.05 * p.x; });
  const NodeLayout grouped = NodeLayout::Grouped(g);
  std::vector<double> stored(grouped.slot_count(), std::numeric_limits<double>::quiet_NaN());
  std::vector<uint32_t> all(g.node_count());
  for (uint32_t n = 0; n < g.node_count(); ++n) {
    stored[grouped.SlotOf(n)] = row_major[n];
    all[n] = n;
  }
  const NodeView<double> view(stored.data(), grouped);
  for (const double level : {-0.5, 0.0, 0.3}) {
    const auto expected = TraceContours(g, row_major, level);
    ASSERT_FALSE(expected.empty());
    bool complete = false;
    const auto traced = {TraceContours(g, view, level),
                         TraceContoursNear(g, view, level, all, nullptr, &complete)};
    EXPECT_TRUE(complete);
    for (const auto& loops : traced) {
      ASSERT_EQ(loops.size(), expected.size()) << level;
      for (size_t k = 0; k < loops.size(); ++k) {
        ASSERT_EQ(loops[k].vertices.size(), expected[k].vertices.size());
        for (size_t v = 0; v < loops[k].vertices.size(); ++v) {
          EXPECT_EQ(loops[k].vertices[v].point, expected[k].vertices[v].point);
          EXPECT_EQ(loops[k].vertices[v].below, expected[k].vertices[v].below);
          EXPECT_EQ(loops[k].vertices[v].above, expected[k].vertices[v].above);
        }
      }
    }
  }
}

TEST(ContourTest, ScratchKeptBetweenCallsGivesTheSameLoops) {
  // One ContourScratch through calls on two grids of different widths, at
  // different levels, and through a call left incomplete: each call must
  // give the loops a fresh whole-grid trace gives, and leave the cell marks
  // all zero as documented.
  const Grid a = MakeGrid(0, 0, 0.5, 37, 21);
  const Grid b = MakeGrid(-3, 1, 0.25, 64, 50);
  auto field = [](Vec2 p) { return std::sin(0.7 * p.x) * std::cos(0.9 * p.y) + 0.05 * p.x; };
  const auto va = Sample(a, field);
  const auto vb = Sample(b, field);
  auto all_nodes = [](const Grid& g) {
    std::vector<uint32_t> n(g.node_count());
    for (uint32_t k = 0; k < n.size(); ++k) n[k] = k;
    return n;
  };
  ContourScratch scratch;
  struct Call {
    const Grid* grid;
    const std::vector<double>* values;
    double level;
    bool partial;  // hand in only the first half of the nodes
  };
  const Call calls[] = {{&a, &va, 0.3, false},
                        {&b, &vb, -0.2, false},
                        {&a, &va, 0.3, true},
                        {&a, &va, -0.5, false},
                        {&b, &vb, 0.0, false}};
  for (const Call& c : calls) {
    std::vector<uint32_t> nodes = all_nodes(*c.grid);
    if (c.partial) nodes.resize(nodes.size() / 2);
    bool complete = !c.partial;
    const auto traced = TraceContoursNear(*c.grid, NodeView<double>(*c.values, *c.grid), c.level,
                                          nodes, nullptr, &complete, &scratch);
    for (uint64_t word : scratch.cell_marks) ASSERT_EQ(word, 0u);
    if (c.partial) {
      EXPECT_FALSE(complete) << "half the nodes leave chains open at " << c.level;
      continue;
    }
    EXPECT_TRUE(complete);
    const auto expected = TraceContours(*c.grid, *c.values, c.level);
    ASSERT_FALSE(expected.empty());
    ASSERT_EQ(traced.size(), expected.size()) << c.level;
    for (size_t k = 0; k < traced.size(); ++k) {
      ASSERT_EQ(traced[k].vertices.size(), expected[k].vertices.size());
      EXPECT_EQ(traced[k].signed_area, expected[k].signed_area);
      for (size_t v = 0; v < traced[k].vertices.size(); ++v) {
        EXPECT_EQ(traced[k].vertices[v].point, expected[k].vertices[v].point);
        EXPECT_EQ(traced[k].vertices[v].below, expected[k].vertices[v].below);
        EXPECT_EQ(traced[k].vertices[v].above, expected[k].vertices[v].above);
      }
    }
  }
}

TEST(ContourTest, NonFiniteValuesAreFarAboveOrBelow) {
  const Grid g = MakeGrid(0, 0, 1.0, 5, 5);
  std::vector<double> v(25, -std::numeric_limits<double>::infinity());
  v[g.Index(2, 2)] = std::numeric_limits<double>::infinity();
  v[g.Index(2, 1)] = std::numeric_limits<double>::quiet_NaN();
  auto loops = TraceContours(g, v, 0.0);
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].vertices.size(), 4u);
  for (const auto& vert : loops[0].vertices) {
    // +inf against -inf (or NaN): nothing says where, the edge's midpoint.
    EXPECT_NEAR(Distance(vert.point, g.PositionOf(vert.below)), 0.5, 1e-12);
  }
  // +inf against a finite value: the level is next to the finite node.
  v.assign(25, -1.0);
  v[g.Index(2, 2)] = std::numeric_limits<double>::infinity();
  loops = TraceContours(g, v, 0.0);
  ASSERT_EQ(loops.size(), 1u);
  for (const auto& vert : loops[0].vertices) {
    EXPECT_LT(Distance(vert.point, g.PositionOf(vert.below)), 1e-5);
  }
  // A finite value against -inf: next to the finite node.
  v.assign(25, -std::numeric_limits<double>::infinity());
  v[g.Index(2, 2)] = 1.0;
  loops = TraceContours(g, v, 0.0);
  ASSERT_EQ(loops.size(), 1u);
  for (const auto& vert : loops[0].vertices) {
    EXPECT_LT(Distance(vert.point, g.PositionOf(vert.above)), 1e-5);
  }
}

TEST(ContourTest, NoLoopsWhenNothingCrosses) {
  const Grid g = MakeGrid(0, 0, 1.0, 5, 5);
  EXPECT_TRUE(TraceContours(g, std::vector<double>(25, -1.0), 0.0).empty());
}

TEST(ContourTest, ContainsPointAndSignedArea) {
  const std::vector<Vec2> square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(SignedArea(square), 4.0);
  EXPECT_TRUE(ContainsPoint(square, {1, 1}));
  EXPECT_FALSE(ContainsPoint(square, {3, 1}));
  const std::vector<Vec2> cw(square.rbegin(), square.rend());
  EXPECT_DOUBLE_EQ(SignedArea(cw), -4.0);
  EXPECT_TRUE(ContainsPoint(cw, {1, 1}));
}

}  // namespace
}  // namespace pocketing
