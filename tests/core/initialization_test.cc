// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/initialization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <vector>

#include "core/fast_marcher.h"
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

// SeedExactBand: every region node within the width, and every outside node
// within 1.5h, is seeded with its exact signed distance (the fixtures'
// closed forms) and the feature whose closest point gives it; nothing else
// is seeded; `near` is exactly the positive seeds at or above keep_from, in
// increasing node order.
TEST(ExactBandTest, SeedsExactlyTheNodesWithinTheWidth) {
  constexpr double kTol = 1e-9;  // pocket unit; the fixtures are closed forms
  for (const Case& c : Cases()) {
    for (double h : {1.0, 0.37}) {
      for (double width : {2.0 * h, 7.3}) {
        const Boundary b = Boundary::Build(c.pocket, 1e-3);
        const Grid g = GridFor(b.bounds(), h);
        FastMarcher marcher(g, Scheme::kExact, b.features());
        const double keep_from = width - 2.0 * h;
        const ExactBand band = SeedExactBand(b, width, keep_from, marcher);
        ASSERT_TRUE(band.seeded) << c.name;
        const auto values = marcher.values();
        std::vector<uint32_t> near;
        uint64_t seeded = 0;
        double largest = 0.0;
        int inside_checked = 0;
        for (uint32_t n = 0; n < g.node_count(); ++n) {
          const Vec2 q = g.PositionOf(n);
          const double exact = c.exact(q);
          const bool must =
              (exact > 0.0 && exact <= width - kTol) || (exact < 0.0 && -exact <= 1.5 * h - kTol);
          const bool must_not = exact > width + kTol || -exact > 1.5 * h + kTol;
          if (must) {
            ASSERT_TRUE(marcher.reached(n)) << c.name << " h=" << h << " at " << q.x << "," << q.y;
            if (exact > 0.0) ++inside_checked;
          }
          if (must_not) {
            ASSERT_FALSE(marcher.reached(n)) << c.name << " h=" << h << " at " << q.x << "," << q.y;
          }
          if (!marcher.reached(n)) continue;
          ++seeded;
          ASSERT_NEAR(values[n], exact, kTol) << c.name << " at " << q.x << "," << q.y;
          const Feature& f = b.features()[marcher.features()[n]];
          ASSERT_NEAR(ClosestPoint(f, q).distance, std::abs(exact), kTol) << c.name;
          if (values[n] > 0.0) largest = std::max(largest, values[n]);
          if (values[n] > 0.0 && values[n] >= keep_from) near.push_back(n);
        }
        EXPECT_GT(inside_checked, 0) << c.name;
        EXPECT_EQ(band.nodes, seeded) << c.name;
        EXPECT_EQ(band.largest, largest) << c.name;
        EXPECT_EQ(band.near, near) << c.name << " h=" << h;
      }
    }
  }
}

// A march that starts from the band ends no farther from the exact distance
// anywhere than one that starts from the paper's narrow band.
TEST(ExactBandTest, MarchFromTheBandIsNoWorseThanFromTheNarrowBand) {
  for (const Case& c : Cases()) {
    const Boundary b = Boundary::Build(c.pocket, 1e-3);
    const Grid g = GridFor(b.bounds(), 0.5);
    FastMarcher wide(g, Scheme::kExact, b.features());
    ASSERT_TRUE(SeedExactBand(b, 6.0, 4.0, wide).seeded);
    FastMarcher narrow(g, Scheme::kExact, b.features());
    for (const InitialNode& n : InitializeNearBoundary(b, g, 1.0)) {
      narrow.Seed(n.node, n.value, n.feature, n.t);
    }
    ASSERT_TRUE(wide.MarchUntil(std::numeric_limits<double>::infinity()));
    ASSERT_TRUE(narrow.MarchUntil(std::numeric_limits<double>::infinity()));
    double wide_error = 0.0, narrow_error = 0.0;
    int region = 0;
    for (uint32_t n = 0; n < g.node_count(); ++n) {
      const double exact = c.exact(g.PositionOf(n));
      if (exact <= 0.0) continue;
      ++region;
      ASSERT_GT(wide.values()[n], 0.0) << c.name << ": a region node the march did not reach";
      wide_error = std::max(wide_error, std::abs(wide.values()[n] - exact));
      narrow_error = std::max(narrow_error, std::abs(narrow.values()[n] - exact));
    }
    EXPECT_GT(region, 100);
    EXPECT_LE(wide_error, narrow_error + 1e-9) << c.name;
    EXPECT_EQ(wide.max_value(), narrow.max_value()) << c.name;
  }
}

// Where the band cannot promise exact distances cheaply it writes nothing,
// and the caller seeds the narrow band instead.
TEST(ExactBandTest, FallsBackWithoutWritingAnything) {
  struct Refusal {
    const char* name;
    Pocket pocket;
    double width;
  };
  std::vector<Refusal> refusals;
  {
    // A Bézier span: its closest point is iterative.
    Pocket p;
    p.boundary.segments = {Line{{0, 0}, {20, 0}}, Line{{20, 0}, {20, 20}},
                           CubicBezier{{20, 20}, {14, 26}, {6, 14}, {0, 20}},
                           Line{{0, 20}, {0, 0}}};
    refusals.push_back({"bezier", p, 4.0});
  }
  {
    // 4000 short walls, each reaching 40 units: the reaches overlap so much
    // that measuring them would cost more than a pass over the grid.
    Pocket p;
    constexpr int kSides = 4000;
    constexpr double kTwoPi = 6.283185307179586;
    for (int k = 0; k < kSides; ++k) {
      const double a0 = kTwoPi * k / kSides, a1 = kTwoPi * (k + 1) / kSides;
      p.boundary.segments.push_back(
          Line{{30 * std::cos(a0), 30 * std::sin(a0)}, {30 * std::cos(a1), 30 * std::sin(a1)}});
    }
    refusals.push_back({"overlap", p, 40.0});
  }
  {
    Pocket p;
    p.boundary = RectangleLoop(0, 0, 10, 10);
    refusals.push_back({"narrower_than_2h", p, 1.5});
  }
  for (const Refusal& r : refusals) {
    const Boundary b = Boundary::Build(r.pocket, 1e-3);
    const Grid g = GridFor(b.bounds(), 1.0);
    FastMarcher marcher(g, Scheme::kExact, b.features());
    const ExactBand band = SeedExactBand(b, r.width, 0.0, marcher);
    EXPECT_FALSE(band.seeded) << r.name;
    EXPECT_EQ(band.nodes, 0u) << r.name;
    for (uint32_t n = 0; n < g.node_count(); ++n) {
      ASSERT_FALSE(marcher.reached(n)) << r.name;
    }
  }
  {
    // Grid schemes keep the paper's initialization.
    const Boundary b = Boundary::Build(Cases()[0].pocket, 1e-3);
    const Grid g = GridFor(b.bounds(), 1.0);
    FastMarcher marcher(g, Scheme::kMultiStencil, b.features());
    EXPECT_FALSE(SeedExactBand(b, 5.0, 0.0, marcher).seeded);
  }
}

}  // namespace
}  // namespace pocketing
