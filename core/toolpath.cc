// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/toolpath.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/contour.h"
#include "core/fast_marcher.h"
#include "core/initialization.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

absl::Status CheckOptions(const ToolpathOptions& o, const Grid& grid) {
  if (!(o.tool_radius > 0.0) || !std::isfinite(o.tool_radius)) {
    return absl::InvalidArgumentError("tool_radius must be positive and finite");
  }
  if (!(o.stepover > 0.0) || !std::isfinite(o.stepover) || o.stepover > 2.0 * o.tool_radius) {
    return absl::InvalidArgumentError("stepover must be in (0, 2 * tool_radius]");
  }
  if (!(o.boundary_sample_ratio > 0.0) || o.boundary_sample_ratio > 1.0) {
    return absl::InvalidArgumentError("boundary_sample_ratio must be in (0, 1]");
  }
  if (!(o.tolerance > 0.0) || !std::isfinite(o.tolerance)) {
    return absl::InvalidArgumentError("tolerance must be positive and finite");
  }
  if (grid.width < 2 || grid.height < 2 || !(grid.h > 0.0) || !std::isfinite(grid.h)) {
    return absl::InvalidArgumentError("grid must have at least 2x2 nodes and a positive spacing");
  }
  if (o.scheme != Scheme::kAxis && o.scheme != Scheme::kMultiStencil &&
      o.scheme != Scheme::kExact) {
    return absl::InvalidArgumentError("unknown scheme");
  }
  return absl::OkStatus();
}

// OuterContours indexes a level's outer contours for the parent search.
struct OuterIndex {
  std::vector<int> contour;  // index in the level
  std::vector<Box> box;
  std::vector<double> area;
};

OuterIndex IndexOuters(const std::vector<Contour>& contours) {
  OuterIndex index;
  for (size_t c = 0; c < contours.size(); ++c) {
    if (contours[c].is_hole) continue;
    Box box;
    for (Vec2 p : contours[c].points) box.Extend(p);
    index.contour.push_back(static_cast<int>(c));
    index.box.push_back(box);
    index.area.push_back(std::abs(SignedArea(contours[c].points)));
  }
  return index;
}

// FindParent returns the smallest outer contour of the previous level that
// contains p, or -1. Every point of a level-k contour has phi = offset_k >
// offset_(k-1), so it lies in the previous level's region and in no hole of
// the component containing it: the smallest enclosing outer contour is that
// component's.
int FindParent(const OuterIndex& index, const std::vector<Contour>& previous, Vec2 p) {
  int best = -1;
  double best_area = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < index.contour.size(); ++k) {
    if (!index.box[k].Contains(p) || index.area[k] >= best_area) continue;
    if (ContainsPoint(previous[index.contour[k]].points, p)) {
      best = index.contour[k];
      best_area = index.area[k];
    }
  }
  return best;
}

}  // namespace

const char* SchemeName(Scheme scheme) {
  switch (scheme) {
    case Scheme::kAxis:
      return "axis";
    case Scheme::kMultiStencil:
      return "multi_stencil";
    case Scheme::kExact:
      return "exact";
  }
  return "unknown";
}

double ChooseGridResolution(const Box& bounds, const ToolpathOptions& options, uint64_t max_nodes) {
  const double m = std::min(options.tool_radius, options.stepover);
  if (!(m > 0.0) || !std::isfinite(m) || bounds.empty()) return 0.0;
  double h = options.scheme == Scheme::kExact ? m / 4.0 : m / 16.0;
  // Coarsen until the grid fits; each step grows h by 5%, so the loop ends
  // after O(log(nodes / max_nodes)) steps. The cap only guards max_nodes < 25.
  for (int step = 0; step < 2000 && GridNodeCount(bounds, h) > static_cast<double>(max_nodes);
       ++step) {
    h *= 1.05;
  }
  return h;
}

Grid PlanGrid(const Box& bounds, const ToolpathOptions& options, uint64_t max_nodes) {
  const double h = options.grid_resolution > 0.0 ? options.grid_resolution
                                                 : ChooseGridResolution(bounds, options, max_nodes);
  return GridFor(bounds, h);
}

absl::StatusOr<ToolpathSummary> GenerateToolpath(const Boundary& boundary,
                                                 const ToolpathOptions& options, const Grid& grid,
                                                 const LevelSink& sink, const StopRequested& stop) {
  if (absl::Status s = CheckOptions(options, grid); !s.ok()) return s;
  ToolpathSummary summary;
  summary.grid = grid;

  const Clock::time_point init_start = Clock::now();
  const std::vector<InitialNode> initial =
      InitializeNearBoundary(boundary, grid, options.boundary_sample_ratio);
  FastMarcher marcher(grid, options.scheme, boundary.features());
  for (const InitialNode& n : initial) marcher.Seed(n.node, n.value, n.feature, n.t);
  summary.initialized_nodes = initial.size();
  summary.initialize_seconds = SecondsSince(init_start);

  // Level L is final once every node within one diagonal of a node <= L is
  // Alive: marching to L + sqrt(2)·h (with 5% to spare) guarantees it, since
  // neighbouring values differ by at most sqrt(2)·h.
  const double margin = 1.05 * std::sqrt(2.0) * grid.h;
  std::vector<Contour> previous;
  OuterIndex previous_outers;
  for (uint32_t k = 0; options.max_levels == 0 || k < options.max_levels; ++k) {
    const double offset = options.tool_radius + k * options.stepover;
    const Clock::time_point march_start = Clock::now();
    const bool marched = marcher.MarchUntil(offset + margin, stop);
    summary.march_seconds += SecondsSince(march_start);
    if (!marched || (stop && stop())) return absl::CancelledError("stopped while marching");
    if (marcher.done() && !(marcher.max_value() > offset)) break;  // no node beyond the level

    const Clock::time_point contour_start = Clock::now();
    OffsetLevel level;
    level.index = k;
    level.offset = offset;
    for (ContourLoop& loop : TraceContours(grid, marcher.values(), offset)) {
      Contour contour;
      contour.is_hole = loop.signed_area < 0.0;
      contour.points.reserve(loop.vertices.size());
      for (const ContourVertex& v : loop.vertices) contour.points.push_back(v.point);
      if (k > 0) contour.parent = FindParent(previous_outers, previous, contour.points[0]);
      level.contours.push_back(std::move(contour));
    }
    summary.contour_seconds += SecondsSince(contour_start);

    previous = level.contours;
    previous_outers = IndexOuters(previous);
    ++summary.level_count;
    if (!sink(std::move(level))) return absl::CancelledError("stopped by the level sink");
  }
  summary.marched_nodes = marcher.marched_count();
  summary.max_distance = marcher.max_value();
  if (summary.level_count == 0) {
    summary.warnings.push_back(absl::StrCat(
        "the tool (radius ", options.tool_radius,
        ") does not fit anywhere in the pocket: the largest distance from the boundary is ",
        marcher.max_value()));
  }
  return summary;
}

}  // namespace pocketing
