// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "core/internal/feature_index.h"
#include "core/machining.h"
#include "core/toolpath.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using testing::CircleLoop;
using testing::RectangleLoop;

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-3;

Feature ArcFeature(Vec2 c, double r) {
  Feature f;
  f.kind = FeatureKind::kArc;
  f.center = c;
  f.radius = r;
  f.start_angle = 0.0;
  f.sweep_angle = 2.0 * kPi;
  return f;
}

Feature LineFeature(Vec2 a, Vec2 b) {
  Feature f;
  f.kind = FeatureKind::kLine;
  f.a = a;
  f.b = b;
  return f;
}

// Square returns the four sides of the axis-aligned square of half-side s
// about the origin.
void AppendSquare(double s, std::vector<Feature>* out) {
  const Vec2 p[4] = {{-s, -s}, {s, -s}, {s, s}, {-s, s}};
  for (int k = 0; k < 4; ++k) out->push_back(LineFeature(p[k], p[(k + 1) % 4]));
}

struct Field {
  Boundary boundary;
  std::unique_ptr<PocketField> field;
};

Field SolveField(const Pocket& pocket, double h) {
  Field f;
  EXPECT_TRUE(CheckPocket(pocket, kTol).empty());
  f.boundary = Boundary::Build(pocket, kTol);
  f.field = std::make_unique<PocketField>(f.boundary, GridFor(f.boundary.bounds(), h));
  EXPECT_TRUE(f.field->Solve());
  return f;
}

CoverageOptions Options(double r, double w) {
  CoverageOptions o;
  o.tool_radius = r;
  o.reach_offset = w;
  o.tolerance = kTol;
  return o;
}

// The features of the levels GenerateToolpath produces.
std::vector<Feature> SolverToolpath(const Boundary& boundary, double r, double s) {
  ToolpathOptions o;
  o.tool_radius = r;
  o.stepover = s;
  o.tolerance = kTol;
  std::vector<Feature> features;
  const Grid grid = PlanGrid(boundary.bounds(), o, uint64_t{1} << 24);
  auto result = GenerateToolpath(boundary, o, grid, [&features](OffsetLevel&& level) {
    for (const Contour& c : level.contours) {
      AppendPathFeatures(c.points, c.segments, true, &features);
    }
    return true;
  });
  EXPECT_TRUE(result.ok()) << result.status();
  return features;
}

// The exact area of one corner residual between two square levels S apart
// (local frame at the outer level's corner, axes along its sides): the square
// [R', S]^2 less the disc of radius R' about the inner level's corner (S, S),
// R' = R + tol. Valid for R'/sqrt(2) < S - R' < R'.
double CornerResidualArea(double r_prime, double s) {
  const double a = s - r_prime;
  const double b = std::sqrt(r_prime * r_prime - a * a);
  auto primitive = [r_prime](double u) {
    return 0.5 *
           (u * std::sqrt(r_prime * r_prime - u * u) + r_prime * r_prime * std::asin(u / r_prime));
  };
  const double disc_part = a * b + primitive(a) - primitive(b);
  return a * a - disc_part;
}

// ---------------------------------------------------------------------------
// The exact index.

TEST(FeatureIndexTest, NearestIsTheBruteForceMinimum) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  std::vector<Feature> features;
  for (int k = 0; k < 300; ++k) {
    const Vec2 a{u(rng), u(rng)};
    if (k % 3 == 0) {
      Feature f = ArcFeature(a, 1.0 + u(rng) / 20.0);
      f.start_angle = u(rng);
      f.sweep_angle = u(rng) / 30.0;
      features.push_back(f);
    } else {
      features.push_back(LineFeature(a, a + Vec2{u(rng) / 10.0 - 5.0, u(rng) / 10.0 - 5.0}));
    }
  }
  internal::FeatureIndex index(Box{{0.0, 0.0}, {100.0, 100.0}}, 3.0);
  for (const Feature& f : features) index.Add(f);
  for (int q = 0; q < 2000; ++q) {
    const Vec2 p{u(rng) * 1.2 - 10.0, u(rng) * 1.2 - 10.0};
    double best = std::numeric_limits<double>::infinity();
    for (const Feature& f : features) best = std::min(best, ClosestPoint(f, p).distance);
    const internal::NearestFeature nf = index.Nearest(p);
    ASSERT_NE(nf.feature, internal::kNoIndexedFeature);
    EXPECT_NEAR(nf.point.distance, best, 1e-12) << p.x << " " << p.y;
    // A capped query finds the same feature when it is within the cap, and
    // nothing otherwise.
    const internal::NearestFeature capped = index.Nearest(p, 2.0);
    if (best <= 2.0) {
      EXPECT_NEAR(capped.point.distance, best, 1e-12);
    } else {
      EXPECT_EQ(capped.feature, internal::kNoIndexedFeature);
    }
  }
}

// ---------------------------------------------------------------------------
// Analytic residuals.

// A disc pocket of radius 50 with concentric circle passes at 45, 36, ...,
// 9 (R = 5, S = 9): between rings every point is within S/2 < R of one, and
// the centre disc of radius 9 - R - tol is left. Its area and cusp are known.
TEST(CoverageTest, ConcentricCirclesLeaveTheCentreDisc) {
  const double r = 5.0, s = 9.0;
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 50.0);
  Field f = SolveField(pocket, r / 16.0);
  std::vector<Feature> rings;
  for (double radius = 45.0; radius > 0.0; radius -= s) rings.push_back(ArcFeature({0, 0}, radius));
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, rings, Options(r, r));
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->regions.size(), 1u);
  const ResidualRegion& region = report->regions[0];
  const double rho = 9.0 - r - kTol;
  const double h = f.field->grid().h;
  // The area's quadrature error is O((h/6)^2) per unit of outline.
  const double sub = h / 6.0;
  EXPECT_NEAR(region.area, kPi * rho * rho, 2.0 * kPi * rho * sub * sub) << region.area;
  EXPECT_NEAR(region.cusp_height, 9.0 - r, h / 32.0);
  EXPECT_LT(Norm(region.deepest_point), h / 16.0);
  EXPECT_NEAR(region.bounds.max.x, rho, h);
  EXPECT_NEAR(region.bounds.min.y, -rho, h);
  EXPECT_EQ(region.outline.size(), 1u);
  EXPECT_DOUBLE_EQ(report->max_cusp_height, region.cusp_height);
  EXPECT_DOUBLE_EQ(report->residual_area, region.area);
  // Every sample is a real residual point: exactly as far as measured.
  for (const ResidualSample& sample : region.samples) {
    EXPECT_NEAR(sample.distance, 9.0 - Norm(sample.point), 1e-9);
    EXPECT_GT(sample.distance, r + kTol);
  }
  // The samples are all nodes of the disc: count them directly.
  const Grid& g = f.field->grid();
  uint64_t inside = 0;
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) inside += 9.0 - Norm(g.Position(i, j)) > r + kTol;
  }
  EXPECT_EQ(region.samples.size(), inside);
}

// The same pocket machined by the solver's own levels (exact arcs), of
// radius 49.99: levels 5, 14, ..., 41 (the last ring of radius 8.99) and
// none at 50 (at radius 50 that level is the centre itself, where the tool
// goes and leaves nothing).
TEST(CoverageTest, SolverLevelsOfADiscLeaveTheCentreDisc) {
  const double r = 5.0, s = 9.0, last = 8.99;
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 41.0 + last);
  Field f = SolveField(pocket, r / 16.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->regions.size(), 1u);
  const double rho = last - r - kTol, sub = f.field->grid().h / 6.0;
  EXPECT_NEAR(report->residual_area, kPi * rho * rho, 2.0 * kPi * rho * sub * sub);
  EXPECT_NEAR(report->max_cusp_height, last - r, 1e-3);
}

// An annulus pocket (outer radius 50, island radius 10), R = 3, S = 5.9:
// levels at 3, 8.9, 14.8 give rings at 47, 41.1, 35.2 and 13, 18.9, 24.8;
// the last two rings are 10.4 apart, so the annulus 27.8 + tol < rho <
// 32.2 - tol is left (one region with one hole), cusp 5.2 - R = 2.2.
TEST(CoverageTest, AnnulusLeavesARingBetweenTheLastLevels) {
  const double r = 3.0, s = 5.9;
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 50.0);
  pocket.islands.push_back(CircleLoop({0.0, 0.0}, 10.0));
  Field f = SolveField(pocket, r / 16.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->regions.size(), 1u);
  const ResidualRegion& region = report->regions[0];
  EXPECT_EQ(region.outline.size(), 2u);  // outer loop and one hole
  const double outer = 35.2 - r - kTol, inner = 24.8 + r + kTol, h = f.field->grid().h;
  const double sub = h / 6.0;
  EXPECT_NEAR(region.area, kPi * (outer * outer - inner * inner),
              2.0 * kPi * (outer + inner) * sub * sub);
  EXPECT_NEAR(region.cusp_height, 5.2 - r, h / 32.0);
  EXPECT_NEAR(Norm(region.deepest_point), 30.0, h);
}

// A square pocket [-50, 50]^2 with R = 5 and S = 9.5 (just below 2R): square
// levels of half-side 45, 35.5, 26, 16.5, 7. Each of the 4 gaps leaves a
// corner residual at each of the 4 corners (cusp S(2 - sqrt 2) - R), and the
// last level leaves the central square of half-side 7 - R - tol (cusp 2).
// The pocket's own corners, sharper than the tool, are not residual.
TEST(CoverageTest, SquareWithStepoverNearTwoRLeavesCornersAndCentre) {
  const double r = 5.0, s = 9.5;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-50, -50, 50, 50);
  Field f = SolveField(pocket, r / 16.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->regions.size(), 17u);
  const double h = f.field->grid().h;
  const double corner_area = CornerResidualArea(r + kTol, s);
  const double corner_cusp = s * (2.0 - std::sqrt(2.0)) - r;
  const double centre_half = 7.0 - r - kTol;
  int corners = 0, centres = 0;
  for (const ResidualRegion& region : report->regions) {
    if (region.bounds.Contains({0.0, 0.0})) {
      ++centres;
      EXPECT_NEAR(region.area, 4.0 * centre_half * centre_half, 8.0 * centre_half * h * h / 36.0);
      EXPECT_NEAR(region.cusp_height, 2.0, h / 32.0);
      continue;
    }
    ++corners;
    // Each corner region sits on a diagonal.
    const Vec2 c = region.deepest_point;
    EXPECT_NEAR(std::abs(c.x), std::abs(c.y), h / 16.0);
    // Measured: within 0.35% at h = R/16.
    EXPECT_NEAR(region.area, corner_area, 0.01 * corner_area) << c.x << " " << c.y;
    EXPECT_NEAR(region.cusp_height, corner_cusp, h / 32.0);
  }
  EXPECT_EQ(corners, 16);
  EXPECT_EQ(centres, 1);
  EXPECT_NEAR(report->max_cusp_height, 2.0, h / 32.0);
}

// A square and a finer grid: the corner areas converge to the closed form.
TEST(CoverageTest, CornerAreaConvergesWithTheGrid) {
  const double r = 5.0;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-30, -30, 30, 30);
  // Two synthetic square levels 9.5 apart and the one beyond leave 4 corner
  // residuals between half-sides 25 and 15.5 (and none elsewhere that matters:
  // we only compare corner regions).
  std::vector<Feature> toolpath;
  AppendSquare(25.0, &toolpath);
  AppendSquare(15.5, &toolpath);
  AppendSquare(6.0, &toolpath);
  const double exact = CornerResidualArea(r + kTol, 9.5);
  double previous_error = std::numeric_limits<double>::infinity();
  for (double h : {r / 8.0, r / 16.0, r / 32.0}) {
    Field f = SolveField(pocket, h);
    absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
    ASSERT_TRUE(report.ok());
    double worst = 0.0;
    int corners = 0;
    for (const ResidualRegion& region : report->regions) {
      const Vec2 c = region.deepest_point;
      if (std::abs(std::abs(c.x) - 19.36) > 1.0) continue;  // only the 15.5..25 gap
      ++corners;
      worst = std::max(worst, std::abs(region.area - exact));
    }
    EXPECT_EQ(corners, 4) << h;
    EXPECT_LT(worst, previous_error) << h;
    previous_error = worst;
  }
  // Measured: 1.2%, 0.33%, 0.1% of the area at h = R/8, R/16, R/32.
  EXPECT_LT(previous_error, 0.002 * exact);
}

TEST(CoverageTest, SmallStepoverLeavesNothing) {
  const double r = 5.0, s = 4.0;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-48, -48, 48, 48);
  Field f = SolveField(pocket, r / 16.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok());
  EXPECT_TRUE(report->regions.empty());
  EXPECT_EQ(report->residual_area, 0.0);
  EXPECT_EQ(report->max_cusp_height, 0.0);
  EXPECT_GT(report->checked_nodes, 0u);
}

// Stock: a square pocket [-20, 20]^2, R = 2, stock 3, so W = 5: square
// levels of half-side 15, 13, ..., 1 (S = 2 leaves no cusp). Measured with
// W = 5, nothing is residual. Measured as if there were no stock (W = R),
// the stock band 2 <= phi < 3 - tol is residual, and so are the corners of
// the level-R square beyond R + tol from the first level's corner: a ring of
// known area.
TEST(CoverageTest, ReachOffsetExcludesTheStock) {
  const double r = 2.0, stock = 3.0;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-20, -20, 20, 20);
  Field f = SolveField(pocket, r / 16.0);
  std::vector<Feature> squares;
  for (double half = 15.0; half > 0.0; half -= 2.0) AppendSquare(half, &squares);
  absl::StatusOr<CoverageReport> with_stock =
      ComputeCoverage(*f.field, squares, Options(r, r + stock));
  ASSERT_TRUE(with_stock.ok());
  EXPECT_TRUE(with_stock->regions.empty());
  absl::StatusOr<CoverageReport> without = ComputeCoverage(*f.field, squares, Options(r, r));
  ASSERT_TRUE(without.ok());
  ASSERT_EQ(without->regions.size(), 1u);
  EXPECT_EQ(without->regions[0].outline.size(), 2u);
  const double rp = r + kTol, band = 18.0 - (15.0 + rp);
  const double exact = 4.0 * (band * 30.0 + 9.0 - kPi * rp * rp / 4.0);
  const double h = f.field->grid().h;
  EXPECT_NEAR(without->residual_area, exact, 8.0 * 36.0 * h * h / 36.0) << without->residual_area;
  // The cusp is at the level-R square's corners: 3·sqrt(2) from the first
  // level's corner.
  EXPECT_NEAR(without->max_cusp_height, 3.0 * std::sqrt(2.0) - r, h / 32.0);
}

// The direct band query finds exactly the march's residual nodes.
TEST(CoverageTest, BandQueryAgreesWithTheMarch) {
  const double r = 5.0, s = 9.5;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-50, -50, 50, 50);
  pocket.islands.push_back(CircleLoop({10.0, -5.0}, 6.0));
  Field f = SolveField(pocket, r / 12.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok());
  ASSERT_FALSE(report->regions.empty());
  std::vector<Vec2> marched;
  for (const ResidualRegion& region : report->regions) {
    if (region.refined) continue;  // off-grid samples: see the next test
    for (const ResidualSample& sample : region.samples) marched.push_back(sample.point);
  }
  const std::vector<uint32_t> nodes = NodesByPhi(*f.field);
  const std::vector<UncoveredNode> direct = FindUncoveredNodes(
      *f.field, nodes, toolpath, r, std::numeric_limits<double>::infinity(), r + kTol);
  ASSERT_EQ(direct.size(), marched.size());
  auto less = [](Vec2 a, Vec2 b) { return a.y < b.y || (a.y == b.y && a.x < b.x); };
  std::vector<Vec2> from_direct;
  for (const UncoveredNode& u : direct) from_direct.push_back(f.field->grid().PositionOf(u.node));
  std::sort(marched.begin(), marched.end(), less);
  std::sort(from_direct.begin(), from_direct.end(), less);
  EXPECT_EQ(marched, from_direct);
  // The march re-measured far fewer nodes than it checked.
  EXPECT_LT(report->remeasured_nodes, report->checked_nodes / 4);
}

// The same pocket leaves a sliver about 0.01 thick and 2.5 long near
// (10.8, -30.5), between the nodes of the coverage grid (h = R/12): no node
// is residual there, so only the certification finds it. Dense exact
// sampling of f = min(phi - W, d_P - R - tol) (spacing 1.5e-3, exact
// distances, independent of the grid and the quadtree) confirms it: its largest f, its area, and
// that it lies in the reported region's box.
TEST(CoverageTest, CertificationFindsTheSliverBetweenNodes) {
  const double r = 5.0, s = 9.5;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-50, -50, 50, 50);
  pocket.islands.push_back(CircleLoop({10.0, -5.0}, 6.0));
  Field f = SolveField(pocket, r / 12.0);
  const std::vector<Feature> toolpath = SolverToolpath(f.boundary, r, s);
  absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
  ASSERT_TRUE(report.ok());
  const double h = f.field->grid().h;
  EXPECT_DOUBLE_EQ(report->certified_thickness, kTol);
  const ResidualRegion* sliver = nullptr;
  for (const ResidualRegion& region : report->regions) {
    if (region.refined) {
      EXPECT_EQ(sliver, nullptr) << "one refined region only";
      sliver = &region;
    }
  }
  ASSERT_NE(sliver, nullptr);
  EXPECT_NEAR(sliver->deepest_point.x, 10.0, 1.5);
  EXPECT_NEAR(sliver->deepest_point.y, -30.5, 0.2);
  // No node lies in it: the node-based check misses it.
  for (const ResidualRegion& region : report->regions) {
    if (&region == sliver) continue;
    EXPECT_FALSE(region.bounds.Contains(sliver->deepest_point));
  }
  // f on a dense lattice over the region's box and h around:
  // every point with f > t/2 is near a reported region (this one, or the
  // grid region of a node the sliver passes through), and inside the box
  // the lattice's largest f and area are the region's.
  // The index is checked against brute force above (FeatureIndexTest).
  internal::FeatureIndex index(Box{{-60.0, -60.0}, {60.0, 60.0}}, 2.0 * r);
  for (const Feature& feature : toolpath) index.Add(feature);
  auto exact_f = [&](Vec2 q) {
    return std::min(index.Nearest(q).point.distance - r - kTol, f.boundary.SignedDistance(q) - r);
  };
  auto near_a_region = [&](Vec2 q) {
    for (const ResidualRegion& region : report->regions) {
      Box grown = region.bounds;
      grown.Extend(region.bounds.min - Vec2{4.0 * h, 4.0 * h});
      grown.Extend(region.bounds.max + Vec2{4.0 * h, 4.0 * h});
      if (grown.Contains(q)) return true;
    }
    return false;
  };
  const double step = 1.5e-3;
  const Box& b = sliver->bounds;
  double largest = -std::numeric_limits<double>::infinity(), area = 0.0;
  int missed = 0;
  for (double y = b.min.y - h; y <= b.max.y + h; y += step) {
    for (double x = b.min.x - h; x <= b.max.x + h; x += step) {
      const double v = exact_f({x, y});
      if (v <= 0.0) continue;
      if (v > report->certified_thickness / 2.0 && !near_a_region({x, y})) ++missed;
      if (!b.Contains({x, y})) continue;
      largest = std::max(largest, v);
      area += step * step;
    }
  }
  EXPECT_EQ(missed, 0);
  // The cusp is an exact value attained in the sliver, above t/2 and at
  // least every sample's (the search may stop below the lattice's largest
  // f on a ridge thinner than the local grid, coverage.h).
  EXPECT_NEAR(exact_f(sliver->deepest_point), sliver->cusp_height - kTol, 1e-9);
  EXPECT_GT(sliver->cusp_height - kTol, report->certified_thickness / 2.0);
  for (const ResidualSample& sample : sliver->samples) {
    EXPECT_GE(sliver->cusp_height + r, sample.distance);
  }
  EXPECT_GT(largest, report->certified_thickness / 2.0);
  // The lattice's area error is about step times the outline's length (5).
  EXPECT_NEAR(sliver->area, area, 5.0 * step + 0.1 * area) << area;
  for (const ResidualSample& sample : sliver->samples) EXPECT_GT(exact_f(sample.point), 0.0);
}

// A crafted toolpath: parallel lines 2·(R + tol) - 0.05 apart across a
// square pocket, except one gap that leaves a straight strip of uncut
// material of thickness t (f = t/2 on its centre line) at an angle to the
// grid, its centre line half a cell from the nearest row of nodes so that no
// node is in it. Thicker than the certified thickness (tol): reported, with
// the right cusp. Thinner than it: the report may say nothing, and whatever
// it reports is real (no sample outside the strip).
TEST(CoverageTest, StripThickerThanTheToleranceIsNeverMissed) {
  const double r = 2.0;
  Pocket pocket;
  pocket.boundary = RectangleLoop(-20, -20, 20, 20);
  Field f = SolveField(pocket, r / 16.0);
  const Grid& g = f.field->grid();
  const double reach = r + kTol;
  // The strip's centre line passes through the middle of a cell.
  const Vec2 centre = g.Position(g.width / 2, g.height / 2) + Vec2{g.h / 2.0, g.h / 2.0};
  for (const double angle : {0.0, 0.3}) {
    const Vec2 along{std::cos(angle), std::sin(angle)}, across{-along.y, along.x};
    for (const double t : {1.2 * kTol, 2.0 * kTol, 10.0 * kTol, 0.5 * kTol, 0.9 * kTol}) {
      SCOPED_TRACE(::testing::Message() << "angle " << angle << " t " << t);
      std::vector<Feature> toolpath;
      AppendSquare(18.0, &toolpath);  // the first level: phi = R
      const double gap = reach + t / 2.0, pitch = 2.0 * reach - 0.05;
      for (int side : {-1, 1}) {
        for (double o = gap; o < 40.0; o += pitch) {
          const Vec2 c = centre + across * (side * o);
          toolpath.push_back(LineFeature(c - along * 60.0, c + along * 60.0));
        }
      }
      absl::StatusOr<CoverageReport> report = ComputeCoverage(*f.field, toolpath, Options(r, r));
      ASSERT_TRUE(report.ok());
      for (const ResidualRegion& region : report->regions) {
        // Only the strip: every sample within t/2 of its centre line.
        for (const ResidualSample& sample : region.samples) {
          EXPECT_LE(std::abs(Dot(sample.point - centre, across)), t / 2.0 + 1e-9);
        }
        // Parallel to the rows, the strip holds no node: only the
        // certification sees it.
        if (angle == 0.0) {
          EXPECT_TRUE(region.refined);
        }
      }
      if (t > report->certified_thickness) {
        ASSERT_FALSE(report->regions.empty());
        EXPECT_NEAR(report->max_cusp_height, kTol + t / 2.0, 1e-9 + t / 100.0);
      }
    }
  }
}

// The whole plan (machining.h) of a 100 x 100 pocket with a round island,
// R = 5, S = 9.5: its roughing leaves slivers between the coverage grid's
// nodes, which only the certification reports. With clear_residuals the
// final report is empty, and dense exact sampling of the final toolpath
// around every sliver the plain plan left finds nothing thicker than the
// certified thickness there.
TEST(CoverageTest, ClearResidualsRemovesTheSliversBetweenNodes) {
  const double r = 5.0, s = 9.5;
  Pocket pocket;
  pocket.boundary = RectangleLoop(0, 0, 100, 100);
  pocket.islands.push_back(CircleLoop({60.0, 45.0}, 6.0));
  const Boundary boundary = Boundary::Build(pocket, kTol);
  ToolpathOptions o;
  o.tool_radius = r;
  o.stepover = s;
  o.tolerance = kTol;
  const Grid grid = PlanGrid(boundary.bounds(), o, uint64_t{1} << 24);
  auto plan = [&](bool clear, std::vector<Feature>* features) {
    MachiningOptions m;
    m.entry_depth = 2.0;
    m.clear_residuals = clear;
    absl::StatusOr<MachiningSummary> summary = GenerateMachiningPlan(
        boundary, o, m, grid, [](OffsetLevel&&) { return true; },
        [&](std::vector<MachiningPass>&& passes) {
          for (const MachiningPass& p : passes) {
            AppendPathFeatures(p.points, p.segments, p.closed, features);
            if (p.entry.kind == EntryKind::kHelix) {
              features->push_back(ArcFeature(p.entry.center, p.entry.radius));
            }
          }
          return true;
        });
    EXPECT_TRUE(summary.ok()) << summary.status();
    return summary.ok() ? summary->coverage : CoverageReport{};
  };
  std::vector<Feature> plain_features, cleared_features;
  const CoverageReport plain = plan(false, &plain_features);
  std::vector<Box> slivers;
  for (const ResidualRegion& region : plain.regions) {
    if (region.refined) slivers.push_back(region.bounds);
  }
  ASSERT_FALSE(slivers.empty());
  const CoverageReport cleared = plan(true, &cleared_features);
  EXPECT_TRUE(cleared.regions.empty());
  EXPECT_EQ(cleared.residual_area, 0.0);
  internal::FeatureIndex index(Box{{-10.0, -10.0}, {110.0, 110.0}}, 2.0 * r);
  for (const Feature& feature : cleared_features) index.Add(feature);
  const double h = cleared.grid.h, step = 2e-3;
  int thick = 0;
  for (const Box& b : slivers) {
    for (double y = b.min.y - h; y <= b.max.y + h; y += step) {
      for (double x = b.min.x - h; x <= b.max.x + h; x += step) {
        const Vec2 q{x, y};
        const double v =
            std::min(index.Nearest(q).point.distance - r - kTol, boundary.SignedDistance(q) - r);
        thick += v > cleared.certified_thickness / 2.0;
      }
    }
  }
  EXPECT_EQ(thick, 0);
}

TEST(CoverageTest, RejectsBadOptions) {
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 10.0);
  Field f = SolveField(pocket, 0.5);
  std::vector<Feature> none;
  EXPECT_EQ(ComputeCoverage(*f.field, none, Options(0.0, 1.0)).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeCoverage(*f.field, none, Options(2.0, 1.0)).status().code(),
            absl::StatusCode::kInvalidArgument);
  CoverageOptions o = Options(1.0, 1.0);
  o.tolerance = -1.0;
  EXPECT_EQ(ComputeCoverage(*f.field, none, o).status().code(), absl::StatusCode::kInvalidArgument);
  PocketField unsolved(f.boundary, f.field->grid());
  EXPECT_EQ(ComputeCoverage(unsolved, none, Options(1.0, 1.0)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(CoverageTest, StopsWhenAsked) {
  Pocket pocket;
  pocket.boundary = CircleLoop({0.0, 0.0}, 10.0);
  Field f = SolveField(pocket, 0.05);
  std::vector<Feature> rings = {ArcFeature({0, 0}, 9.0)};
  EXPECT_EQ(
      ComputeCoverage(*f.field, rings, Options(1.0, 1.0), [] { return true; }).status().code(),
      absl::StatusCode::kCancelled);
}

TEST(CoverageGridTest, DefaultSpacingAndCap) {
  const Box box{{0.0, 0.0}, {100.0, 50.0}};
  EXPECT_DOUBLE_EQ(CoverageGrid(box, 4.0, 2.0, 0.0, uint64_t{1} << 30).h, 2.0 / 16.0);
  EXPECT_DOUBLE_EQ(CoverageGrid(box, 4.0, 2.0, 0.5, uint64_t{1} << 30).h, 0.5);
  const Grid capped = CoverageGrid(box, 4.0, 2.0, 0.0, 10000);
  EXPECT_LE(capped.node_count(), 10000u);
  EXPECT_GT(capped.h, 2.0 / 16.0);
}

}  // namespace
}  // namespace pocketing
