// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/initialization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <vector>

#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

struct Case {
  const char* name;
  Pocket pocket;
  std::function<double(Vec2)> exact;  // signed distance, + in the region
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  {
    Pocket p;
    p.boundary = CircleLoop({3.3, -1.7}, 17.25);
    cases.push_back({"circle", p, [](Vec2 q) { return 17.25 - Distance(q, {3.3, -1.7}); }});
  }
  cases.push_back({"fig10", testing::Fig10Pocket(), testing::Fig10Distance});
  {
    // A square with a circular island 0.2 from the wall: a thin wall.
    Pocket p;
    p.boundary = RectangleLoop(0, 0, 40, 40);
    p.islands.push_back(CircleLoop({10.2, 20}, 10));
    cases.push_back({"thin_wall", p, [](Vec2 q) {
                       const double inside = std::min({q.x, 40 - q.x, q.y, 40 - q.y});
                       const double island = Distance(q, {10.2, 20}) - 10;
                       if (inside <= 0) return -testing::RectangleDistance(q, 0, 0, 40, 40);
                       return island < 0 ? island : std::min(inside, island);
                     }});
  }
  return cases;
}

TEST(InitializationTest, ValuesAreExactSignedDistances) {
  for (const Case& c : Cases()) {
    for (double h : {1.0, 0.37}) {
      const Boundary b = Boundary::Build(c.pocket, 1e-3);
      const Grid g = GridFor(b.bounds(), h);
      const auto nodes = InitializeNearBoundary(b, g, 1.0);
      ASSERT_FALSE(nodes.empty());
      for (size_t k = 0; k < nodes.size(); ++k) {
        if (k > 0) {
          ASSERT_LT(nodes[k - 1].node, nodes[k].node) << "sorted and unique";
        }
        const Vec2 q = g.PositionOf(nodes[k].node);
        ASSERT_NEAR(nodes[k].value, c.exact(q), 1e-9) << c.name << " h=" << h;
        // Within the marked block: at most 1.5 cells (Chebyshev) plus the
        // sample spacing from the boundary.
        ASSERT_LE(std::abs(nodes[k].value), 2.5 * h * std::sqrt(2.0)) << c.name;
        // The feature and parameter name the nearest point.
        const Feature& f = b.features()[nodes[k].feature];
        ASSERT_NEAR(Distance(PointAt(f, nodes[k].t), q), std::abs(nodes[k].value), 1e-9);
      }
    }
  }
}

// The guarantee the march relies on: every grid edge and every cell diagonal
// whose two nodes lie on opposite sides of the boundary has both nodes
// initialized, so no region node touches an outside node except through
// initialized nodes.
TEST(InitializationTest, BandIsWatertight) {
  for (const Case& c : Cases()) {
    for (double h : {1.0, 0.61, 0.25}) {
      for (double res : {1.0, 0.5}) {
        const Boundary b = Boundary::Build(c.pocket, 1e-3);
        const Grid g = GridFor(b.bounds(), h);
        std::vector<uint8_t> init(g.node_count(), 0);
        for (const InitialNode& n : InitializeNearBoundary(b, g, res)) init[n.node] = 1;
        int crossings = 0;
        for (uint32_t j = 0; j + 1 < g.height; ++j) {
          for (uint32_t i = 0; i + 1 < g.width; ++i) {
            const uint32_t a = g.Index(i, j);
            for (uint32_t n : {g.Index(i + 1, j), g.Index(i, j + 1), g.Index(i + 1, j + 1)}) {
              const bool in_a = c.exact(g.PositionOf(a)) > 0;
              const bool in_n = c.exact(g.PositionOf(n)) > 0;
              if (in_a == in_n) continue;
              ++crossings;
              ASSERT_TRUE(init[a] && init[n]) << c.name << " h=" << h << " res=" << res;
            }
            const uint32_t b1 = g.Index(i + 1, j), b2 = g.Index(i, j + 1);
            if ((c.exact(g.PositionOf(b1)) > 0) != (c.exact(g.PositionOf(b2)) > 0)) {
              ASSERT_TRUE(init[b1] && init[b2]) << c.name << " h=" << h;
            }
          }
        }
        EXPECT_GT(crossings, 0);
      }
    }
  }
}

TEST(InitializationTest, ContainsThePapersFourCorners) {
  // Every corner of every cell that a boundary sample falls in is
  // initialized (the paper's set is a subset of ours).
  const Case c = Cases()[0];
  const Boundary b = Boundary::Build(c.pocket, 1e-3);
  const Grid g = GridFor(b.bounds(), 0.8);
  std::set<uint32_t> init;
  for (const InitialNode& n : InitializeNearBoundary(b, g, 1.0)) init.insert(n.node);
  for (const Feature& f : b.features()) {
    for (double t : SampleParameters(f, 0.8)) {
      const Vec2 p = PointAt(f, t);
      const auto i = static_cast<uint32_t>(std::floor((p.x - g.origin.x) / g.h));
      const auto j = static_cast<uint32_t>(std::floor((p.y - g.origin.y) / g.h));
      for (uint32_t n :
           {g.Index(i, j), g.Index(i + 1, j), g.Index(i, j + 1), g.Index(i + 1, j + 1)}) {
        EXPECT_TRUE(init.count(n)) << n;
      }
    }
  }
}

}  // namespace
}  // namespace pocketing
