// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/testing/fixtures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace pocketing::testing {

Grid PointSourceGrid(double side, double h) {
  Grid grid;
  grid.origin = {0.0, 0.0};
  grid.h = h;
  grid.width = static_cast<uint32_t>(std::llround(side / h)) + 1;
  grid.height = grid.width;
  return grid;
}

Feature PointSourceFeature(Vec2 source) {
  Feature f;
  f.kind = FeatureKind::kLine;
  f.a = source;
  f.b = source;
  return f;
}

std::vector<uint32_t> PointSourceSeedNodes(const Grid& g, Vec2 source) {
  const auto ci = static_cast<uint32_t>(std::floor((source.x - g.origin.x) / g.h + 1e-9));
  const auto cj = static_cast<uint32_t>(std::floor((source.y - g.origin.y) / g.h + 1e-9));
  std::vector<uint32_t> nodes;
  for (uint32_t dj = 0; dj <= 1; ++dj) {
    for (uint32_t di = 0; di <= 1; ++di) {
      nodes.push_back(g.Index(std::min(ci + di, g.width - 1), std::min(cj + dj, g.height - 1)));
    }
  }
  return nodes;
}

void SeedPointSource(FastMarcher& marcher, Vec2 source) {
  const Grid& g = marcher.grid();
  for (uint32_t n : PointSourceSeedNodes(g, source)) {
    marcher.Seed(n, Distance(g.PositionOf(n), source), 0, 0.0);
  }
}

FieldError PointSourceError(const FastMarcher& marcher, Vec2 source) {
  const Grid& g = marcher.grid();
  FieldError e;
  double sum = 0.0;
  for (uint32_t j = 0; j < g.height; ++j) {
    for (uint32_t i = 0; i < g.width; ++i) {
      const double err =
          std::abs(marcher.values()[g.Index(i, j)] - Distance(g.Position(i, j), source));
      sum += err;
      e.max = std::max(e.max, err);
      ++e.nodes;
    }
  }
  e.mean = sum / static_cast<double>(e.nodes);
  return e;
}

Loop RectangleLoop(double x0, double y0, double x1, double y1) {
  Loop loop;
  const Vec2 p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int k = 0; k < 4; ++k) loop.segments.push_back(Line{p[k], p[(k + 1) % 4]});
  return loop;
}

Loop CircleLoop(Vec2 center, double radius) {
  Loop loop;
  loop.segments.push_back(Arc{center, radius, 0.0, 2.0 * std::numbers::pi});
  return loop;
}

Pocket Fig10Pocket() {
  Pocket pocket;
  pocket.boundary = RectangleLoop(0, 0, 500, 500);
  pocket.islands.push_back(RectangleLoop(125, 200, 225, 300));
  pocket.islands.push_back(RectangleLoop(300, 200, 400, 300));
  return pocket;
}

std::vector<Vec2> ThreeIslandsCentres() {
  return {{-50, 0}, {25, 43.30127018922193}, {25, -43.30127018922193}};
}

Pocket ThreeIslandsPocket() {
  Pocket p;
  p.boundary = CircleLoop({0, 0}, 100);
  for (Vec2 c : ThreeIslandsCentres()) p.islands.push_back(CircleLoop(c, 10));
  return p;
}

double ThreeIslandsDistance(Vec2 q) {
  double d = 100.0 - Norm(q);
  for (Vec2 c : ThreeIslandsCentres()) d = std::min(d, Distance(q, c) - 10);
  return d;
}

Nurbs BlobCurve() {
  Nurbs n;
  n.degree = 3;
  n.control_points = {{0, -50},  {60, -50},  {95, 0},    {60, 60}, {0, 75},
                      {-70, 45}, {-85, -20}, {-60, -50}, {0, -50}};
  n.weights = {1, 1, 2, 1, 1, 0.7, 1, 1, 1};
  n.knots = {0, 0, 0, 0, 1.0 / 6, 2.0 / 6, 3.0 / 6, 4.0 / 6, 5.0 / 6, 1, 1, 1, 1};
  return n;
}

Pocket BlobPocket() {
  Pocket p;
  p.boundary.segments.push_back(BlobCurve());
  return p;
}

double RectangleDistance(Vec2 p, double x0, double y0, double x1, double y1) {
  const double dx = std::max({x0 - p.x, 0.0, p.x - x1});
  const double dy = std::max({y0 - p.y, 0.0, p.y - y1});
  return std::hypot(dx, dy);
}

double Fig10Distance(Vec2 p) {
  const double inside = std::min({p.x, 500.0 - p.x, p.y, 500.0 - p.y});
  if (inside <= 0.0) return -RectangleDistance(p, 0, 0, 500, 500);
  const double d1 = RectangleDistance(p, 125, 200, 225, 300);
  const double d2 = RectangleDistance(p, 300, 200, 400, 300);
  if (d1 == 0.0 || d2 == 0.0) {
    // Inside an island: minus the distance to its boundary.
    const double x0 = d1 == 0.0 ? 125.0 : 300.0;
    return -std::min({p.x - x0, x0 + 100.0 - p.x, p.y - 200.0, 300.0 - p.y});
  }
  return std::min({inside, d1, d2});
}

namespace {

// The vertices of many-islands island (i, j), as ManyIslandsPocket builds
// them (ManyIslandsDistance uses the same points, bit for bit).
constexpr int kManyIslandsPerSide = 20;
constexpr int kManyIslandsChords = 64;
constexpr double kManyIslandsPitch = 50.0;

Vec2 ManyIslandsCentre(int i, int j) {
  return {0.5 * kManyIslandsPitch + kManyIslandsPitch * i,
          0.5 * kManyIslandsPitch + kManyIslandsPitch * j};
}

Vec2 ManyIslandsVertex(Vec2 centre, int k) {
  // The unit vectors, computed once: the benchmarks evaluate the distance
  // at every output vertex.
  static const std::array<Vec2, kManyIslandsChords> unit = [] {
    std::array<Vec2, kManyIslandsChords> u;
    for (int i = 0; i < kManyIslandsChords; ++i) {
      const double a = 2.0 * std::numbers::pi * i / kManyIslandsChords;
      u[i] = {std::cos(a), std::sin(a)};
    }
    return u;
  }();
  const Vec2 d = unit[k % kManyIslandsChords];
  return {centre.x + kManyIslandsRadius * d.x, centre.y + kManyIslandsRadius * d.y};
}

// Signed distance from p to the island about `centre` (negative inside).
double ManyIslandsIslandDistance(Vec2 centre, Vec2 p) {
  double d2 = std::numeric_limits<double>::infinity();
  bool inside = true;
  Vec2 a = ManyIslandsVertex(centre, 0);
  for (int k = 0; k < kManyIslandsChords; ++k) {
    const Vec2 b = ManyIslandsVertex(centre, k + 1);
    const CurvePoint cp = ClosestPointOnLine(a, b, p);
    d2 = std::min(d2, cp.distance * cp.distance);
    // Counter-clockwise convex polygon: inside is left of every edge.
    if (Cross(b - a, p - a) < 0.0) inside = false;
    a = b;
  }
  const double d = std::sqrt(d2);
  return inside ? -d : d;
}

}  // namespace

Pocket ManyIslandsPocket() {
  Pocket pocket;
  pocket.boundary = RectangleLoop(0, 0, 1000, 1000);
  for (int j = 0; j < kManyIslandsPerSide; ++j) {
    for (int i = 0; i < kManyIslandsPerSide; ++i) {
      const Vec2 c = ManyIslandsCentre(i, j);
      Loop island;
      for (int k = 0; k < kManyIslandsChords; ++k) {
        island.segments.push_back(Line{ManyIslandsVertex(c, k), ManyIslandsVertex(c, k + 1)});
      }
      pocket.islands.push_back(std::move(island));
    }
  }
  return pocket;
}

double ManyIslandsDistance(Vec2 p) {
  const double inside = std::min({p.x, 1000.0 - p.x, p.y, 1000.0 - p.y});
  if (inside <= 0.0) return -RectangleDistance(p, 0, 0, 1000, 1000);
  // The nearest island is among the 3 x 3 around the lattice cell of p: the
  // island of that cell is nearer than pitch/sqrt(2) (its centre is), every
  // island outside the block at least 1.5·pitch - r away.
  const int ci =
      std::clamp(static_cast<int>(std::floor(p.x / kManyIslandsPitch)), 0, kManyIslandsPerSide - 1);
  const int cj =
      std::clamp(static_cast<int>(std::floor(p.y / kManyIslandsPitch)), 0, kManyIslandsPerSide - 1);
  double best = inside;
  for (int j = std::max(0, cj - 1); j <= std::min(kManyIslandsPerSide - 1, cj + 1); ++j) {
    for (int i = std::max(0, ci - 1); i <= std::min(kManyIslandsPerSide - 1, ci + 1); ++i) {
      const Vec2 c = ManyIslandsCentre(i, j);
      // The polygon is no nearer than its circumcircle.
      if (Distance(p, c) - kManyIslandsRadius >= best) continue;
      best = std::min(best, ManyIslandsIslandDistance(c, p));
    }
  }
  return best;
}

}  // namespace pocketing::testing
