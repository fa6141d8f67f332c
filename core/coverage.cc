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

// QuadCell is a square of the certification quadtree: its centre and side.
struct QuadCell {
  Vec2 centre;
  double size = 0.0;
};

// MaxDistanceToNearest returns max over the square `q` of min over `x` of
// |p - x|: an upper bound of d_P on the square when every x is a point of
// P (docs/design/certified_topology.md, "Sharper bound"). On each Voronoi
// cell of `x` clipped to the square, |p - x_i| is convex, so the maximum is
// at a vertex of a clipped cell: a corner of the square, a bisector's
// crossing of an edge, or a circumcentre inside the square. Exact up to
// rounding (~1e-15 relative).
double MaxDistanceToNearest(const QuadCell& q, std::span<const Vec2> x) {
  const double a = 0.5 * q.size;
  const double x0 = q.centre.x - a, x1 = q.centre.x + a, y0 = q.centre.y - a, y1 = q.centre.y + a;
  auto inside = [&](Vec2 p) {
    const double slack = 1e-12 * q.size;
    return p.x >= x0 - slack && p.x <= x1 + slack && p.y >= y0 - slack && p.y <= y1 + slack;
  };
  auto value = [&](Vec2 p) {
    double m = std::numeric_limits<double>::infinity();
    for (Vec2 xi : x) m = std::min(m, SquaredNorm(p - xi));
    return m;
  };
  double best = std::max({value({x0, y0}), value({x1, y0}), value({x0, y1}), value({x1, y1})});
  const size_t n = x.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      // Bisector: points p with (p - m)·u = 0, m the midpoint, u = x_j - x_i.
      const Vec2 u = x[j] - x[i], m = 0.5 * (x[i] + x[j]);
      if (u.x == 0.0 && u.y == 0.0) continue;
      // Crossings with the vertical edges x = x0, x1 and horizontal y = y0, y1.
      for (double ex : {x0, x1}) {
        if (u.y != 0.0) {
          const Vec2 p{ex, m.y - (ex - m.x) * u.x / u.y};
          if (inside(p)) best = std::max(best, value(p));
        }
      }
      for (double ey : {y0, y1}) {
        if (u.x != 0.0) {
          const Vec2 p{m.x - (ey - m.y) * u.y / u.x, ey};
          if (inside(p)) best = std::max(best, value(p));
        }
      }
      for (size_t k = j + 1; k < n; ++k) {
        // Circumcentre of x_i, x_j, x_k.
        const Vec2 b = x[j] - x[i], c = x[k] - x[i];
        const double det = 2.0 * Cross(b, c);
        if (det == 0.0) continue;
        const double b2 = SquaredNorm(b), c2 = SquaredNorm(c);
        const Vec2 p = x[i] + Vec2{(c.y * b2 - b.y * c2) / det, (b.x * c2 - c.x * b2) / det};
        if (inside(p)) best = std::max(best, value(p));
      }
    }
  }
  return std::sqrt(best);
}

// RefinedFind is a residual point found by the quadtree in a grid cell none
// of whose corners is residual: the point, its exact distance to the
// toolpath, the side of the quadtree square centred on it, and the cell.
struct RefinedFind {
  Vec2 point;
  double distance = 0.0;
  double size = 0.0;
  int64_t ci = 0, cj = 0;
};

// kLocalGridNodes caps the side of the local grid a refined region is
// outlined on (nodes per side).
constexpr int kLocalGridSide = 64;

}  // namespace

double CertifiedThickness(double tolerance, double h) {
  return std::min(std::max(tolerance, h / 1024.0), h * std::sqrt(2.0));
}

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

  // Certification between the nodes (docs/design/certified_topology.md, §1):
  // every cell that the corner bound cannot clear and that has no corner
  // next to a residual node is refined by a quadtree of exact evaluations.
  const double eps = 0.5 * CertifiedThickness(tol, h);
  report.certified_thickness = 2.0 * eps;
  std::vector<RefinedFind> finds;
  {
    // The cells the area of a grid region integrates (region_area below:
    // within 3 cells of one of its residual nodes) are that region's.
    std::vector<uint8_t> region_cell(static_cast<size_t>((gw - 1) * (gh - 1)), 0);
    for (const UncoveredNode& u : residual) {
      const int64_t i0 = u.node % gw, j0 = u.node / gw;
      for (int64_t cj = std::max<int64_t>(j0 - 3, 0); cj <= std::min(j0 + 2, gh - 2); ++cj) {
        for (int64_t ci = std::max<int64_t>(i0 - 3, 0); ci <= std::min(i0 + 2, gw - 2); ++ci) {
          region_cell[static_cast<size_t>(cj * (gw - 1) + ci)] = 1;
        }
      }
    }
    // upper returns an upper bound of the true f at a node: marched values
    // are distances to actual points, so they only overestimate inside the
    // region; outside it (phi <= 0) f <= -W.
    auto upper = [&](size_t node) { return phi[node] > 0.0 ? f[node] : -w; };
    const double corner_threshold = eps - h * std::sqrt(0.5);
    const Boundary& walls = field.boundary();
    std::vector<QuadCell> stack;
    for (int64_t cj = 0; cj + 1 < gh; ++cj) {
      for (int64_t ci = 0; ci + 1 < gw; ++ci) {
        const size_t c00 = static_cast<size_t>(cj * gw + ci), c10 = c00 + 1, c01 = c00 + gw,
                     c11 = c01 + 1;
        // Every point of the cell is within h/sqrt(2) of its nearest corner.
        const double highest = std::max({upper(c00), upper(c10), upper(c01), upper(c11)});
        if (!(highest > corner_threshold)) continue;
        if (region_cell[static_cast<size_t>(cj * (gw - 1) + ci)]) continue;
        ++report.refined_cells;
        const Vec2 o = grid.Position(static_cast<uint32_t>(ci), static_cast<uint32_t>(cj));
        stack.clear();
        stack.push_back({{o.x + 0.5 * h, o.y + 0.5 * h}, h});
        while (!stack.empty()) {
          const QuadCell q = stack.back();
          stack.pop_back();
          ++report.refinement_evaluations;
          const double half_diagonal = q.size * std::sqrt(0.5);
          const internal::NearestFeature nearest = index.Nearest(q.centre);
          const double d = nearest.point.distance;
          if (d - reach + half_diagonal <= eps) continue;  // f <= d - reach
          // The sharper bound from P's points nearest to the centre and the
          // corners (a gap between two passes that nearly leaves material
          // is cleared here at once, not at depth log2(h / tol)).
          if (nearest.feature != internal::kNoIndexedFeature) {
            Vec2 x[5];
            x[0] = nearest.point.point;
            bool all_found = true;
            const double a = 0.5 * q.size;
            for (int k = 0; k < 4; ++k) {
              const internal::NearestFeature at =
                  index.Nearest({q.centre.x + ((k & 1) ? a : -a), q.centre.y + ((k & 2) ? a : -a)});
              all_found = all_found && at.feature != internal::kNoIndexedFeature;
              x[k + 1] = at.point.point;
            }
            report.refinement_evaluations += 4;
            if (all_found && MaxDistanceToNearest(q, x) - reach <= eps) continue;
          }
          const double fv = std::min(d - reach, walls.SignedDistance(q.centre) - w);
          if (fv > 0.0) {
            finds.push_back({q.centre, d, q.size, ci, cj});
            break;
          }
          if (fv + half_diagonal <= eps) continue;
          const double quarter = 0.25 * q.size;
          for (int k = 0; k < 4; ++k) {
            stack.push_back({{q.centre.x + ((k & 1) ? quarter : -quarter),
                              q.centre.y + ((k & 2) ? quarter : -quarter)},
                             0.5 * q.size});
          }
        }
      }
      if (stop && (cj & 63) == 63 && stop()) return absl::CancelledError("coverage stopped");
    }
  }
  if (residual.empty() && finds.empty()) return report;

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
  // deepest_near refines a deepest point found at spacing `spacing`: 9x9
  // patterns of exact evaluations at spacing/4, /16, /64, each repeated
  // from its best point while it improves (at most 8 times), so that the
  // search can follow a thin region to its deepest part.
  auto deepest_near = [&](Vec2 x, double dx, double spacing) {
    for (double step = spacing / 4.0; step > spacing / 100.0; step /= 4.0) {
      for (int round = 0; round < 8; ++round) {
        const Vec2 centre = x;
        for (int j = -4; j <= 4; ++j) {
          for (int i = -4; i <= 4; ++i) {
            if (i == 0 && j == 0) continue;
            const Vec2 q{centre.x + i * step, centre.y + j * step};
            const double d = exact_distance(q);
            if (d > dx && boundary.SignedDistance(q) >= w) {
              x = q;
              dx = d;
            }
          }
        }
        if (x.x == centre.x && x.y == centre.y) break;
      }
    }
    return std::pair<Vec2, double>(x, dx);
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
    const auto [x, dx] = deepest_near(best->point, best->distance, h);
    region.deepest_point = x;
    region.cusp_height = dx - r;
    region.samples = std::move(samples[k]);
    report.residual_area += region.area;
    report.max_cusp_height = std::max(report.max_cusp_height, region.cusp_height);
    report.regions.push_back(std::move(region));
  }
  // Regions found between the nodes (certification above): finds in cells
  // that share a node are one region, outlined and integrated on a local
  // grid of exact values of f over its cells and one cell around, spacing
  // min(h/8, the smallest quadtree square / 2), at most kLocalGridSide
  // nodes a side.
  std::vector<uint32_t> group(finds.size());
  for (uint32_t k = 0; k < finds.size(); ++k) group[k] = k;
  auto root = [&group](uint32_t k) {
    while (group[k] != k) k = group[k] = group[group[k]];
    return k;
  };
  {
    std::vector<uint32_t> by_cell(finds.size());
    for (uint32_t k = 0; k < finds.size(); ++k) by_cell[k] = k;
    auto cell_less = [&finds](uint32_t a, uint32_t b) {
      return finds[a].cj < finds[b].cj || (finds[a].cj == finds[b].cj && finds[a].ci < finds[b].ci);
    };
    std::sort(by_cell.begin(), by_cell.end(), cell_less);
    for (uint32_t k = 0; k < finds.size(); ++k) {
      for (int64_t dj = -1; dj <= 1; ++dj) {
        for (int64_t di = -1; di <= 1; ++di) {
          RefinedFind probe;
          probe.ci = finds[k].ci + di;
          probe.cj = finds[k].cj + dj;
          const auto it = std::lower_bound(
              by_cell.begin(), by_cell.end(), probe, [&finds](uint32_t a, const RefinedFind& b) {
                return finds[a].cj < b.cj || (finds[a].cj == b.cj && finds[a].ci < b.ci);
              });
          if (it == by_cell.end() || finds[*it].ci != probe.ci || finds[*it].cj != probe.cj) {
            continue;
          }
          group[root(k)] = root(*it);
        }
      }
    }
  }
  std::vector<std::vector<uint32_t>> members(finds.size());
  for (uint32_t k = 0; k < finds.size(); ++k) members[root(k)].push_back(k);
  for (const std::vector<uint32_t>& member : members) {
    if (member.empty()) continue;
    ResidualRegion region;
    region.refined = true;
    int64_t i0 = gw, i1 = 0, j0 = gh, j1 = 0;
    double smallest = h;
    const RefinedFind* best = &finds[member.front()];
    for (uint32_t k : member) {
      const RefinedFind& fd = finds[k];
      i0 = std::min(i0, fd.ci);
      i1 = std::max(i1, fd.ci + 1);
      j0 = std::min(j0, fd.cj);
      j1 = std::max(j1, fd.cj + 1);
      smallest = std::min(smallest, fd.size);
      if (fd.distance > best->distance) best = &fd;
      region.samples.push_back({fd.point, fd.distance});
    }
    i0 = std::max<int64_t>(i0 - 1, 0);
    j0 = std::max<int64_t>(j0 - 1, 0);
    i1 = std::min(i1 + 1, gw - 1);
    j1 = std::min(j1 + 1, gh - 1);
    const Vec2 lo = grid.Position(static_cast<uint32_t>(i0), static_cast<uint32_t>(j0));
    const double extent = h * static_cast<double>(std::max(i1 - i0, j1 - j0));
    Grid local;
    local.origin = lo;
    local.h = std::max(std::min(h / 8.0, smallest / 2.0), extent / (kLocalGridSide - 1));
    local.width = static_cast<uint32_t>(std::ceil(h * (i1 - i0) / local.h)) + 1;
    local.height = static_cast<uint32_t>(std::ceil(h * (j1 - j0) / local.h)) + 1;
    std::vector<double> local_f(local.node_count());
    for (uint32_t j = 0; j < local.height; ++j) {
      for (uint32_t i = 0; i < local.width; ++i) {
        const Vec2 q = local.Position(i, j);
        const double d = exact_distance(q);
        double v = d - reach;
        if (v > 0.0) v = std::min(v, boundary.SignedDistance(q) - w);
        local_f[local.Index(i, j)] = v;
        if (v > 0.0) region.samples.push_back({q, d});
      }
    }
    for (uint32_t j = 0; j + 1 < local.height; ++j) {
      for (uint32_t i = 0; i + 1 < local.width; ++i) {
        const Vec2 p00 = local.Position(i, j), p10 = local.Position(i + 1, j),
                   p01 = local.Position(i, j + 1), p11 = local.Position(i + 1, j + 1);
        const double v00 = local_f[local.Index(i, j)], v10 = local_f[local.Index(i + 1, j)],
                     v01 = local_f[local.Index(i, j + 1)], v11 = local_f[local.Index(i + 1, j + 1)];
        region.area += PositiveTriangleArea(p00, p10, p11, v00, v10, v11);
        region.area += PositiveTriangleArea(p00, p11, p01, v00, v11, v01);
      }
    }
    std::vector<ContourLoop> loops =
        TraceContours(local, local_f, std::numeric_limits<double>::min(), nullptr);
    std::stable_sort(loops.begin(), loops.end(), [](const ContourLoop& a, const ContourLoop& b) {
      return a.signed_area > b.signed_area;
    });
    for (const ContourLoop& loop : loops) region.outline.push_back(LoopPoints(loop));
    if (region.outline.empty()) {
      // Thinner than the local grid: the quadtree square of the deepest find.
      const double a = 0.5 * best->size;
      const Vec2 c = best->point;
      region.outline.push_back(
          {{c.x - a, c.y - a}, {c.x + a, c.y - a}, {c.x + a, c.y + a}, {c.x - a, c.y + a}});
    }
    for (const std::vector<Vec2>& ring : region.outline) {
      for (Vec2 p : ring) region.bounds.Extend(p);
    }
    ResidualSample deepest = region.samples.front();
    for (const ResidualSample& sample : region.samples) {
      if (sample.distance > deepest.distance) deepest = sample;
    }
    const auto [x, dx] = deepest_near(deepest.point, deepest.distance, std::min(local.h, h));
    region.deepest_point = x;
    region.cusp_height = dx - r;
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
