// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/status/status.h"
#include "core/contour.h"
#include "core/initialization.h"
#include "core/internal/feature_index.h"

namespace pocketing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Feature LineFeature(Vec2 a, Vec2 b) {
  Feature f;
  f.kind = FeatureKind::kLine;
  f.a = a;
  f.b = b;
  return f;
}

CurvePoint ExactClosest(const Feature& f, Vec2 q, double seed) {
  return f.kind == FeatureKind::kBezier ? ClosestPoint(f, q) : ClosestPointNear(f, q, seed);
}

Box GridBox(const Grid& grid) {
  Box b;
  b.Extend(grid.origin);
  b.Extend(grid.Position(grid.width - 1, grid.height - 1));
  return b;
}

// The bucket of the exact index: queries reach about R + tol (links,
// clearing) or 2R (cusps), a few buckets.
double IndexBucket(double tool_radius, const Grid& grid) {
  return std::max(tool_radius, 2.0 * grid.h);
}

internal::FeatureIndex BuildIndex(const Grid& grid, std::span<const Feature> features,
                                  double bucket) {
  internal::FeatureIndex index(GridBox(grid), bucket);
  for (const Feature& f : features) index.Add(f);
  return index;
}

// ResidualLoops are the outer loops and holes of the residual, grouped.
struct RegionLoops {
  std::vector<Vec2> outer;
  Box box;
  double outer_area = 0.0;
  std::vector<std::vector<Vec2>> holes;
};

std::vector<Vec2> LoopPoints(const ContourLoop& loop) {
  std::vector<Vec2> points;
  points.reserve(loop.vertices.size());
  for (const ContourVertex& v : loop.vertices) points.push_back(v.point);
  return points;
}

// SmallestOuterContaining returns the index of the smallest-area outer loop
// that contains p, or -1.
int SmallestOuterContaining(const std::vector<RegionLoops>& regions, Vec2 p) {
  int best = -1;
  double best_area = kInf;
  for (size_t r = 0; r < regions.size(); ++r) {
    const double a = regions[r].outer_area;
    if (!regions[r].box.Contains(p) || a >= best_area) continue;
    if (ContainsPoint(regions[r].outer, p)) {
      best = static_cast<int>(r);
      best_area = a;
    }
  }
  return best;
}

// PositiveTriangleArea returns the area of the part of triangle abc where the
// linear interpolant of (va, vb, vc) is > 0.
double PositiveTriangleArea(Vec2 a, Vec2 b, Vec2 c, double va, double vb, double vc) {
  const double full = 0.5 * std::abs(Cross(b - a, c - a));
  const int positive = (va > 0.0) + (vb > 0.0) + (vc > 0.0);
  if (positive == 0) return 0.0;
  if (positive == 3) return full;
  // Put the vertex alone on its side first.
  if ((positive == 1) == (vb > 0.0))
    std::swap(va, vb);
  else if ((positive == 1) == (vc > 0.0))
    std::swap(va, vc);
  const double t1 = va / (va - vb), t2 = va / (va - vc);
  return positive == 1 ? full * t1 * t2 : full * (1.0 - t1 * t2);
}

// kCellRefinement is the sub-grid a cell crossed by a residual outline is
// integrated on.
constexpr int kCellRefinement = 6;

}  // namespace

PocketField::PocketField(const Boundary& boundary, const Grid& grid)
    : boundary_(&boundary), marcher_(grid, Scheme::kExact, boundary.features()) {}

bool PocketField::Solve(const StopRequested& stop) {
  for (const InitialNode& n : InitializeNearBoundary(*boundary_, marcher_.grid(), 1.0)) {
    marcher_.Seed(n.node, n.value, n.feature, n.t);
  }
  return marcher_.MarchUntil(kInf, stop);
}

Grid CoverageGrid(const Box& bounds, double tool_radius, double stepover, double resolution,
                  uint64_t max_nodes) {
  double h = resolution;
  if (!(h > 0.0)) {
    const double m = std::min(tool_radius, stepover);
    if (!(m > 0.0) || !std::isfinite(m)) return Grid{};
    h = m / 16.0;
    // Each step grows h by 5%: O(log(nodes / max_nodes)) steps; the cap only
    // guards absurd inputs.
    for (int step = 0; step < 2000 && GridNodeCount(bounds, h) > static_cast<double>(max_nodes);
         ++step) {
      h *= 1.05;
    }
  }
  return GridFor(bounds, h);
}

void AppendPathFeatures(std::span<const Vec2> points, std::span<const Segment> segments,
                        bool closed, std::vector<Feature>* out) {
  if (!segments.empty()) {
    for (size_t i = 0; i < segments.size(); ++i) {
      for (Feature& f : Decompose(segments[i], static_cast<uint32_t>(i))) {
        out->push_back(std::move(f));
      }
    }
    return;
  }
  if (points.empty()) return;
  if (points.size() == 1) {
    out->push_back(LineFeature(points[0], points[0]));
    return;
  }
  for (size_t k = 0; k + 1 < points.size(); ++k)
    out->push_back(LineFeature(points[k], points[k + 1]));
  if (closed && points.size() > 2) out->push_back(LineFeature(points.back(), points.front()));
}

absl::StatusOr<CoverageReport> ComputeCoverage(const PocketField& field,
                                               std::span<const Feature> toolpath,
                                               const CoverageOptions& options,
                                               const StopRequested& stop) {
  const double r = options.tool_radius;
  const double w = options.reach_offset;
  const double tol = options.tolerance;
  if (!(r > 0.0) || !std::isfinite(r)) {
    return absl::InvalidArgumentError("coverage: tool_radius must be positive and finite");
  }
  if (!(w >= r) || !std::isfinite(w)) {
    return absl::InvalidArgumentError("coverage: reach_offset must be finite and >= tool_radius");
  }
  if (!(tol >= 0.0) || !std::isfinite(tol)) {
    return absl::InvalidArgumentError("coverage: tolerance must be >= 0 and finite");
  }
  const Grid& grid = field.grid();
  if (grid.width < 2 || grid.height < 2 || !(grid.h > 0.0)) {
    return absl::InvalidArgumentError("coverage: the field has no grid");
  }
  const NodeView<double> phi = field.values();
  const uint64_t n = grid.node_count();
  for (uint64_t i = 0; i < n; ++i) {
    if (phi[i] == kInf) return absl::InvalidArgumentError("coverage: the field is not solved");
  }

  CoverageReport report;
  report.grid = grid;
  const double reach = r + tol;
  const double h = grid.h;

  // d_P by marching from exact seeds next to the toolpath.
  FastMarcher march(grid, Scheme::kExact, toolpath);
  const int64_t gw = grid.width, gh = grid.height;
  for (uint32_t id = 0; id < toolpath.size(); ++id) {
    const Feature& f = toolpath[id];
    for (double t : SampleParameters(f, h)) {
      const Vec2 p = PointAt(f, t);
      const auto ci = static_cast<int64_t>(std::llround((p.x - grid.origin.x) / h));
      const auto cj = static_cast<int64_t>(std::llround((p.y - grid.origin.y) / h));
      for (int64_t dj = -1; dj <= 1; ++dj) {
        for (int64_t di = -1; di <= 1; ++di) {
          const int64_t i = ci + di, j = cj + dj;
          if (i < 0 || j < 0 || i >= gw || j >= gh) continue;
          const auto node = static_cast<uint32_t>(j * gw + i);
          const CurvePoint cp = ExactClosest(f, grid.PositionOf(node), t);
          march.Seed(node, cp.distance, id, cp.parameter);
        }
      }
    }
    if (stop && (id & 1023) == 1023 && stop()) return absl::CancelledError("coverage stopped");
  }
  if (!march.MarchUntil(reach + 2.0 * h, stop)) return absl::CancelledError("coverage stopped");
  const NodeView<double> marched = march.values();

  const internal::FeatureIndex index = BuildIndex(grid, toolpath, IndexBucket(r, grid));
  auto exact_distance = [&index](Vec2 q) { return index.Nearest(q).point.distance; };

  std::vector<double> f(n);
  std::vector<uint8_t> exact(n, 0);
  std::vector<UncoveredNode> residual;
  for (uint64_t i = 0; i < n; ++i) {
    const double p = phi[i];
    if (!(p >= w)) {
      f[i] = p - w;  // -inf outside the region
      continue;
    }
    ++report.checked_nodes;
    double d = marched[i];
    if (!(d <= reach)) {
      d = exact_distance(grid.PositionOf(static_cast<uint32_t>(i)));
      exact[i] = 1;
      ++report.remeasured_nodes;
      if (d > reach) residual.push_back({static_cast<uint32_t>(i), d});
    }
    f[i] = std::min(p - w, d - reach);
    if (stop && (i & 0xffff) == 0xffff && stop()) return absl::CancelledError("coverage stopped");
  }
  // The outline interpolates between residual nodes and their neighbours:
  // measure those neighbours exactly too.
  for (const UncoveredNode& u : residual) {
    const int64_t i0 = u.node % gw, j0 = u.node / gw;
    for (int64_t dj = -1; dj <= 1; ++dj) {
      for (int64_t di = -1; di <= 1; ++di) {
        const int64_t i = i0 + di, j = j0 + dj;
        if (i < 0 || j < 0 || i >= gw || j >= gh) continue;
        const auto node = static_cast<size_t>(j * gw + i);
        if (exact[node] || !(phi[node] >= w)) continue;
        exact[node] = 1;
        f[node] = std::min(phi[node] - w, exact_distance(grid.PositionOf(node)) - reach);
      }
    }
  }
  if (residual.empty()) return report;

  // Regions: loops of f just above 0 (a node is residual iff f > 0).
  std::vector<RegionLoops> regions;
  std::vector<std::vector<Vec2>> holes;
  for (const ContourLoop& loop :
       TraceContours(grid, f, std::numeric_limits<double>::min(), nullptr)) {
    std::vector<Vec2> points = LoopPoints(loop);
    if (loop.signed_area > 0.0) {
      RegionLoops region;
      for (Vec2 p : points) region.box.Extend(p);
      region.outer_area = loop.signed_area;
      region.outer = std::move(points);
      regions.push_back(std::move(region));
    } else {
      holes.push_back(std::move(points));
    }
  }
  for (std::vector<Vec2>& hole : holes) {
    const int owner = SmallestOuterContaining(regions, hole.front());
    if (owner < 0) continue;
    regions[owner].holes.push_back(std::move(hole));
  }
  std::vector<std::vector<ResidualSample>> samples(regions.size());
  std::vector<std::vector<uint32_t>> sample_nodes(regions.size());
  for (const UncoveredNode& u : residual) {
    const Vec2 p = grid.PositionOf(u.node);
    const int owner = SmallestOuterContaining(regions, p);
    if (owner < 0) continue;
    samples[owner].push_back({p, u.distance});
    sample_nodes[owner].push_back(u.node);
  }

  const Boundary& boundary = field.boundary();
  // Exact f at any point; phi is measured only where the cell comes near W.
  auto exact_f = [&](Vec2 q, bool near_wall) {
    double v = exact_distance(q) - reach;
    if (near_wall) v = std::min(v, boundary.SignedDistance(q) - w);
    return v;
  };
  std::vector<uint8_t> cell_done(static_cast<size_t>((gw - 1) * (gh - 1)), 0);
  // Area: cells with four residual corners count whole; every other cell
  // within 3 cells of a residual node that may hold a residual point (f is
  // 1-Lipschitz, so a cell whose corners all have f <= -h·sqrt(2)/2 holds
  // none; marched values only overestimate f) is integrated on a sub-grid of
  // exact values, linear on triangles. The 3 cells reach the tips of acute
  // outline corners that run past the last residual node.
  auto region_area = [&](const std::vector<uint32_t>& nodes) {
    double area = 0.0;
    constexpr int m = kCellRefinement;
    double sub[m + 1][m + 1];
    const double empty_below = -h * std::sqrt(0.5);
    for (uint32_t node : nodes) {
      const int64_t i0 = node % gw, j0 = node / gw;
      for (int64_t cj = j0 - 3; cj <= j0 + 2; ++cj) {
        for (int64_t ci = i0 - 3; ci <= i0 + 2; ++ci) {
          if (ci < 0 || cj < 0 || ci + 1 >= gw || cj + 1 >= gh) continue;
          uint8_t& done = cell_done[static_cast<size_t>(cj * (gw - 1) + ci)];
          if (done) continue;
          done = 1;
          const size_t c00 = cj * gw + ci, c10 = c00 + 1, c01 = c00 + gw, c11 = c01 + 1;
          const double lowest = std::min({f[c00], f[c10], f[c01], f[c11]});
          const double highest = std::max({f[c00], f[c10], f[c01], f[c11]});
          if (lowest > 0.0) {
            area += h * h;
            continue;
          }
          if (!(highest > empty_below)) continue;
          const bool near_wall = std::min({phi[c00], phi[c10], phi[c01], phi[c11]}) < w + 2.0 * h;
          const Vec2 o = grid.Position(static_cast<uint32_t>(ci), static_cast<uint32_t>(cj));
          const double step = h / m;
          for (int b = 0; b <= m; ++b) {
            for (int a = 0; a <= m; ++a) {
              sub[b][a] = exact_f({o.x + a * step, o.y + b * step}, near_wall);
            }
          }
          for (int b = 0; b < m; ++b) {
            for (int a = 0; a < m; ++a) {
              const Vec2 p00{o.x + a * step, o.y + b * step}, p10{p00.x + step, p00.y},
                  p01{p00.x, p00.y + step}, p11{p00.x + step, p00.y + step};
              area +=
                  PositiveTriangleArea(p00, p10, p11, sub[b][a], sub[b][a + 1], sub[b + 1][a + 1]);
              area +=
                  PositiveTriangleArea(p00, p11, p01, sub[b][a], sub[b + 1][a + 1], sub[b + 1][a]);
            }
          }
        }
      }
    }
    return area;
  };
  for (size_t k = 0; k < regions.size(); ++k) {
    if (samples[k].empty()) continue;
    ResidualRegion region;
    region.area = region_area(sample_nodes[k]);
    region.bounds = regions[k].box;
    region.outline.push_back(std::move(regions[k].outer));
    for (auto& hole : regions[k].holes) region.outline.push_back(std::move(hole));
    const ResidualSample* best = &samples[k].front();
    for (const ResidualSample& s : samples[k]) {
      if (s.distance > best->distance) best = &s;
    }
    // Refine the deepest point: three 9x9 patterns of exact evaluations.
    Vec2 x = best->point;
    double dx = best->distance;
    for (double spacing = h / 4.0; spacing > h / 100.0; spacing /= 4.0) {
      const Vec2 centre = x;
      for (int j = -4; j <= 4; ++j) {
        for (int i = -4; i <= 4; ++i) {
          if (i == 0 && j == 0) continue;
          const Vec2 q{centre.x + i * spacing, centre.y + j * spacing};
          const double d = exact_distance(q);
          if (d > dx && boundary.SignedDistance(q) >= w) {
            x = q;
            dx = d;
          }
        }
      }
    }
    region.deepest_point = x;
    region.cusp_height = dx - r;
    region.samples = std::move(samples[k]);
    report.residual_area += region.area;
    report.max_cusp_height = std::max(report.max_cusp_height, region.cusp_height);
    report.regions.push_back(std::move(region));
  }
  return report;
}

std::vector<uint32_t> NodesByPhi(const PocketField& field) {
  const NodeView<double> phi = field.values();
  std::vector<uint32_t> nodes;
  for (size_t i = 0; i < phi.size(); ++i) {
    if (phi[i] > 0.0 && std::isfinite(phi[i])) nodes.push_back(static_cast<uint32_t>(i));
  }
  std::sort(nodes.begin(), nodes.end(), [&phi](uint32_t a, uint32_t b) {
    return phi[a] < phi[b] || (phi[a] == phi[b] && a < b);
  });
  return nodes;
}

std::vector<UncoveredNode> FindUncoveredNodes(const PocketField& field,
                                              std::span<const uint32_t> nodes_by_phi,
                                              std::span<const Feature> toolpath, double lo,
                                              double hi, double reach) {
  const NodeView<double> phi = field.values();
  const Grid& grid = field.grid();
  const auto first = std::lower_bound(nodes_by_phi.begin(), nodes_by_phi.end(), lo,
                                      [&phi](uint32_t node, double v) { return phi[node] < v; });
  std::vector<UncoveredNode> out;
  if (first == nodes_by_phi.end() || !(phi[*first] <= hi)) return out;
  const internal::FeatureIndex index = BuildIndex(grid, toolpath, std::max(reach, 2.0 * grid.h));
  for (auto it = first; it != nodes_by_phi.end() && phi[*it] <= hi; ++it) {
    const Vec2 q = grid.PositionOf(*it);
    if (index.Nearest(q, reach).feature != internal::kNoIndexedFeature) continue;
    out.push_back({*it, index.Nearest(q).point.distance});
  }
  std::sort(out.begin(), out.end(),
            [](const UncoveredNode& a, const UncoveredNode& b) { return a.node < b.node; });
  return out;
}

}  // namespace pocketing
