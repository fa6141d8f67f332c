// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// api.cc: include/pocketing/pocketing.h over core's calls, chained the way
// the server's job runner chains them: CheckPocket, Boundary::Build,
// PlanGrid, then GenerateToolpath or GenerateMachiningPlan.

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/fast_marcher.h"
#include "core/geometry.h"
#include "core/grid.h"
#include "core/machining.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "core/vec2.h"
#include "pocketing/pocketing.h"

namespace pocketing::api {
namespace {

namespace core = ::pocketing;

// kMaxDefectsListed is how many pocket defects one error message lists.
constexpr size_t kMaxDefectsListed = 8;

core::Vec2 ToCore(Point p) { return {p.x, p.y}; }
Point FromCore(core::Vec2 p) { return {p.x, p.y}; }

std::vector<core::Vec2> ToCore(const std::vector<Point>& points) {
  std::vector<core::Vec2> out;
  out.reserve(points.size());
  for (Point p : points) out.push_back(ToCore(p));
  return out;
}

std::vector<Point> FromCore(const std::vector<core::Vec2>& points) {
  std::vector<Point> out;
  out.reserve(points.size());
  for (core::Vec2 p : points) out.push_back(FromCore(p));
  return out;
}

core::Segment ToCore(const Segment& segment) {
  return std::visit(
      [](const auto& s) -> core::Segment {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Line>) {
          return core::Line{ToCore(s.start), ToCore(s.end)};
        } else if constexpr (std::is_same_v<T, Arc>) {
          return core::Arc{ToCore(s.center), s.radius, s.start_angle, s.sweep_angle};
        } else if constexpr (std::is_same_v<T, CubicBezier>) {
          return core::CubicBezier{ToCore(s.p0), ToCore(s.p1), ToCore(s.p2), ToCore(s.p3)};
        } else if constexpr (std::is_same_v<T, Nurbs>) {
          return core::Nurbs{s.degree, s.knots, ToCore(s.control_points), s.weights};
        } else {
          return core::Polyline{ToCore(s.points), s.bulges};
        }
      },
      segment);
}

Segment FromCore(const core::Segment& segment) {
  return std::visit(
      [](const auto& s) -> Segment {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, core::Line>) {
          return Line{FromCore(s.start), FromCore(s.end)};
        } else if constexpr (std::is_same_v<T, core::Arc>) {
          return Arc{FromCore(s.center), s.radius, s.start_angle, s.sweep_angle};
        } else if constexpr (std::is_same_v<T, core::CubicBezier>) {
          return CubicBezier{FromCore(s.p0), FromCore(s.p1), FromCore(s.p2), FromCore(s.p3)};
        } else if constexpr (std::is_same_v<T, core::Nurbs>) {
          return Nurbs{s.degree, s.knots, FromCore(s.control_points), s.weights};
        } else {
          return Polyline{FromCore(s.points), s.bulges};
        }
      },
      segment);
}

std::vector<Segment> FromCore(const std::vector<core::Segment>& segments) {
  std::vector<Segment> out;
  out.reserve(segments.size());
  for (const core::Segment& s : segments) out.push_back(FromCore(s));
  return out;
}

core::Loop ToCore(const Loop& loop) {
  core::Loop out;
  out.segments.reserve(loop.segments.size());
  for (const Segment& s : loop.segments) out.segments.push_back(ToCore(s));
  return out;
}

core::Pocket ToCore(const Pocket& pocket) {
  core::Pocket out;
  out.boundary = ToCore(pocket.boundary);
  out.islands.reserve(pocket.islands.size());
  for (const Loop& island : pocket.islands) out.islands.push_back(ToCore(island));
  return out;
}

Level FromCore(core::OffsetLevel&& level) {
  Level out;
  out.index = level.index;
  out.offset = level.offset;
  out.contour_offset = level.contour_offset;
  out.topology_unresolved = level.topology_unresolved;
  out.topology_note = std::move(level.topology_note);
  out.contours.reserve(level.contours.size());
  for (const core::Contour& c : level.contours) {
    out.contours.push_back({FromCore(c.points), FromCore(c.segments), c.parent, c.is_hole});
  }
  return out;
}

Pass FromCore(const core::MachiningPass& pass) {
  Pass out;
  out.kind = static_cast<PassKind>(pass.kind);
  out.level = pass.level;
  out.contour = pass.contour;
  out.offset = pass.offset;
  out.closed = pass.closed;
  out.is_hole = pass.is_hole;
  out.reversed = pass.reversed;
  out.segments = FromCore(pass.segments);
  out.points = FromCore(pass.points);
  out.link = {static_cast<LinkKind>(pass.link.kind), FromCore(pass.link.from),
              FromCore(pass.link.to)};
  out.entry = {static_cast<EntryKind>(pass.entry.kind),
               pass.entry.angle,
               FromCore(pass.entry.center),
               pass.entry.radius,
               pass.entry.counter_clockwise,
               pass.entry.ramp_length};
  return out;
}

// The enums mirror core's one for one (static_cast between them above).
static_assert(static_cast<int>(Scheme::kExact) == static_cast<int>(core::Scheme::kExact));
static_assert(static_cast<int>(Scheme::kMultiStencil) ==
              static_cast<int>(core::Scheme::kMultiStencil));
static_assert(static_cast<int>(Order::kOutsideIn) ==
              static_cast<int>(core::MachiningOrder::kOutsideIn));
static_assert(static_cast<int>(CutDirection::kConventional) ==
              static_cast<int>(core::CutDirection::kConventional));
static_assert(static_cast<int>(PassKind::kFinish) == static_cast<int>(core::PassKind::kFinish));
static_assert(static_cast<int>(LinkKind::kRetract) == static_cast<int>(core::LinkKind::kRetract));
static_assert(static_cast<int>(EntryKind::kHelix) == static_cast<int>(core::EntryKind::kHelix));
static_assert(static_cast<int>(EntryKind::kRamp) == static_cast<int>(core::EntryKind::kRamp));
static_assert(static_cast<int>(EntryKind::kPlunge) == static_cast<int>(core::EntryKind::kPlunge));

absl::Status Invalid(const std::string& field, const std::string& rule, double value) {
  return absl::InvalidArgumentError(absl::StrFormat("%s %s (got %.17g)", field, rule, value));
}

bool Finite(double v) { return std::isfinite(v); }

// CheckJob returns InvalidArgument naming the first option out of range.
absl::Status CheckJob(const JobOptions& o, const ExecutionOptions& e) {
  if (!(o.tool_radius > 0.0) || !Finite(o.tool_radius)) {
    return Invalid("options.tool_radius", "must be positive and finite", o.tool_radius);
  }
  if (!(o.stepover > 0.0) || !Finite(o.stepover) || o.stepover > 2.0 * o.tool_radius) {
    return Invalid("options.stepover", "must be in (0, 2 * tool_radius]", o.stepover);
  }
  if (!(o.grid_resolution >= 0.0) || !Finite(o.grid_resolution)) {
    return Invalid("options.grid_resolution", "must be >= 0 and finite (0: chosen)",
                   o.grid_resolution);
  }
  if (o.scheme != Scheme::kAxis && o.scheme != Scheme::kMultiStencil &&
      o.scheme != Scheme::kExact) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.scheme must be kAxis, kMultiStencil or kExact (got ",
                     static_cast<int>(o.scheme), ")"));
  }
  if (!(o.tolerance > 0.0) || !Finite(o.tolerance)) {
    return Invalid("options.tolerance", "must be positive and finite", o.tolerance);
  }
  if (!(o.boundary_sample_ratio > 0.0) || o.boundary_sample_ratio > 1.0) {
    return Invalid("options.boundary_sample_ratio", "must be in (0, 1]", o.boundary_sample_ratio);
  }
  if (e.max_grid_nodes == 0) {
    return absl::InvalidArgumentError("execution.max_grid_nodes must be positive (got 0)");
  }
  if (o.plan && e.max_coverage_nodes < 16) {
    return absl::InvalidArgumentError(absl::StrCat(
        "execution.max_coverage_nodes must be at least 16 (got ", e.max_coverage_nodes, ")"));
  }
  return absl::OkStatus();
}

// LoopPath names loop `loop` of a pocket (0: the boundary).
std::string LoopPath(int loop) {
  return loop == 0 ? std::string("pocket.boundary")
                   : absl::StrCat("pocket.islands[", loop - 1, "]");
}

// DefectStatus is InvalidArgument listing the pocket's defects, each at its
// path ("pocket.islands[0].segments[2].arc.radius: ...").
absl::Status DefectStatus(const std::vector<core::PocketDefect>& defects) {
  std::string message = defects.size() == 1 ? std::string("the pocket cannot be machined: ")
                                            : absl::StrCat("the pocket cannot be machined (",
                                                           defects.size(), " defects): ");
  for (size_t i = 0; i < defects.size() && i < kMaxDefectsListed; ++i) {
    const core::PocketDefect& d = defects[i];
    std::string path;
    if (d.loop < 0) {
      path = d.field == "tolerance" ? std::string("options.tolerance") : std::string("pocket");
    } else {
      path = LoopPath(d.loop);
      if (d.segment >= 0) absl::StrAppend(&path, ".segments[", d.segment, "]");
      if (!d.field.empty()) absl::StrAppend(&path, ".", d.field);
    }
    absl::StrAppend(&message, i == 0 ? "" : "; ", path, ": ", d.message);
  }
  if (defects.size() > kMaxDefectsListed) {
    absl::StrAppend(&message, "; and ", defects.size() - kMaxDefectsListed, " more");
  }
  return absl::InvalidArgumentError(message);
}

absl::Status GridTooLarge(double nodes, uint64_t limit, double h) {
  return absl::ResourceExhaustedError(absl::StrFormat(
      "the grid of %.0f nodes at options.grid_resolution %.10g exceeds "
      "execution.max_grid_nodes (%d); use a coarser grid_resolution, or 0 to let the library "
      "choose",
      nodes, h, limit));
}

// LevelBound is an upper bound on the level count (a cap the solver never
// reaches, so that every job ends): the distance is at most half the outer
// box's smaller side, a first-order march overestimates it by less than a
// factor 1.5 plus 2h, and adapt_stepover steps by at least S/8.
double LevelBound(const JobOptions& o, const core::Box& outer, double h) {
  const double step = o.plan && o.plan->adapt_stepover ? o.stepover / 8.0 : o.stepover;
  const double reach = 0.75 * std::min(outer.width(), outer.height()) + 2.0 * h - o.tool_radius;
  if (!(reach > 0.0)) return 1.0;
  return std::floor(reach / step) + 2.0;
}

core::ToolpathOptions ToCore(const JobOptions& o, const ExecutionOptions& e) {
  core::ToolpathOptions out;
  out.tool_radius = o.tool_radius;
  out.stepover = o.stepover;
  out.grid_resolution = o.grid_resolution;
  out.scheme = static_cast<core::Scheme>(o.scheme);
  out.boundary_sample_ratio = o.boundary_sample_ratio;
  out.tolerance = o.tolerance;
  out.max_levels = o.max_levels;
  out.level_thread_nodes = e.level_thread_nodes;
  out.certify_topology = o.certify_topology;
  out.certify_max_squares = e.max_certify_squares;
  return out;
}

core::MachiningOptions ToCore(const PlanOptions& p, const ExecutionOptions& e) {
  core::MachiningOptions out;
  out.order = static_cast<core::MachiningOrder>(p.order);
  out.cut_direction = static_cast<core::CutDirection>(p.cut_direction);
  out.stock_to_leave = p.stock_to_leave;
  out.finish_pass = p.finish_pass;
  out.clear_residuals = p.clear_residuals;
  out.adapt_stepover = p.adapt_stepover;
  out.entry = static_cast<core::EntryKind>(p.entry);
  out.entry_angle = p.entry_angle;
  out.helix_radius = p.helix_radius;
  out.entry_depth = p.entry_depth;
  out.lead_in = p.lead_in;
  out.coverage_resolution = p.coverage_resolution;
  out.max_coverage_nodes = e.max_coverage_nodes;
  return out;
}

Summary FromCore(core::ToolpathSummary&& s, std::string grid_choice) {
  Summary out;
  out.grid = {FromCore(s.grid.origin), s.grid.h, s.grid.width, s.grid.height};
  out.grid_choice = std::move(grid_choice);
  out.level_count = s.level_count;
  out.initialized_nodes = s.initialized_nodes;
  out.marched_nodes = s.marched_nodes;
  out.max_distance = s.max_distance;
  out.initialize_seconds = s.initialize_seconds;
  out.march_seconds = s.march_seconds;
  out.contour_seconds = s.contour_seconds;
  out.certified_levels = s.certified_levels;
  out.warnings = std::move(s.warnings);
  return out;
}

PlanSummary FromCore(const core::MachiningSummary& s) {
  PlanSummary out;
  out.offsets = s.offsets;
  out.stepovers = s.stepovers;
  out.roughing_passes = s.roughing_passes;
  out.residual_passes = s.residual_passes;
  out.finish_passes = s.finish_passes;
  out.stay_down_links = s.stay_down_links;
  out.retracts = s.retracts;
  out.helix_entries = s.helix_entries;
  out.ramp_entries = s.ramp_entries;
  out.plunge_entries = s.plunge_entries;
  out.clearing_rounds = s.clearing_rounds;
  out.residual_area = s.coverage.residual_area;
  out.max_cusp_height = s.coverage.max_cusp_height;
  out.residual_regions = static_cast<uint32_t>(s.coverage.regions.size());
  out.coverage_seconds = s.coverage_seconds;
  out.plan_seconds = s.plan_seconds;
  return out;
}

absl::StatusOr<Summary> SolveChecked(const Pocket& pocket, const JobOptions& options,
                                     const Sink& sink, const ExecutionOptions& execution) {
  if (absl::Status st = CheckJob(options, execution); !st.ok()) return st;
  core::ToolpathOptions toolpath = ToCore(options, execution);
  std::optional<core::MachiningOptions> machining;
  if (options.plan) {
    machining = ToCore(*options.plan, execution);
    if (absl::Status st = core::CheckMachiningOptions(*machining, options.tool_radius); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("options.plan.", st.message()));
    }
  }
  const core::Pocket core_pocket = ToCore(pocket);
  if (const std::vector<core::PocketDefect> defects =
          core::CheckPocket(core_pocket, toolpath.tolerance);
      !defects.empty()) {
    return DefectStatus(defects);
  }
  core::Box outer;
  for (const core::Segment& s : core_pocket.boundary.segments) outer.Extend(core::BoundingBox(s));
  // Refuse an explicit resolution whose grid is too large before anything
  // is built (arithmetic on the outer loop's box).
  if (toolpath.grid_resolution > 0.0) {
    const double nodes = core::GridNodeCount(outer, toolpath.grid_resolution);
    if (nodes > static_cast<double>(execution.max_grid_nodes)) {
      return GridTooLarge(nodes, execution.max_grid_nodes, toolpath.grid_resolution);
    }
  }
  const core::Boundary boundary = core::Boundary::Build(core_pocket, toolpath.tolerance);
  const core::Grid grid = core::PlanGrid(boundary.bounds(), toolpath, execution.max_grid_nodes);
  if (grid.node_count() > execution.max_grid_nodes || grid.width == 0 || grid.height == 0) {
    return GridTooLarge(static_cast<double>(grid.node_count()), execution.max_grid_nodes, grid.h);
  }
  const double bound = LevelBound(options, outer, grid.h);
  if (bound < static_cast<double>(std::numeric_limits<uint32_t>::max()) &&
      (toolpath.max_levels == 0 || toolpath.max_levels > bound)) {
    toolpath.max_levels = static_cast<uint32_t>(bound);
  }
  std::string grid_choice =
      core::DescribeGridChoice(boundary.bounds(), toolpath, execution.max_grid_nodes);

  if (execution.retain_march_memory) core::RetainMarchMemory(*execution.retain_march_memory);
  const core::StopRequested stop = execution.stop;
  if (stop && stop()) return absl::CancelledError("execution.stop asked to stop before the job");

  const core::LevelSink level_sink = [&sink](core::OffsetLevel&& level) {
    return !sink.level || sink.level(FromCore(std::move(level)));
  };
  if (!machining) {
    absl::StatusOr<core::ToolpathSummary> result =
        core::GenerateToolpath(boundary, toolpath, grid, level_sink, stop);
    if (!result.ok()) return result.status();
    return FromCore(*std::move(result), std::move(grid_choice));
  }
  const core::PassSink pass_sink = [&sink](std::vector<core::MachiningPass>&& passes) {
    if (!sink.passes) return true;
    std::vector<Pass> out;
    out.reserve(passes.size());
    for (const core::MachiningPass& pass : passes) out.push_back(FromCore(pass));
    return sink.passes(std::move(out));
  };
  absl::StatusOr<core::MachiningSummary> plan = core::GenerateMachiningPlan(
      boundary, toolpath, *machining, grid, level_sink, pass_sink, stop);
  if (!plan.ok()) return plan.status();
  // The plan's warnings include the solver's (GenerateMachiningPlan appends
  // them), so they replace the solver summary's.
  plan->toolpath.warnings = std::move(plan->warnings);
  Summary out = FromCore(std::move(plan->toolpath), std::move(grid_choice));
  out.plan = FromCore(*plan);
  return out;
}

}  // namespace

absl::StatusOr<Summary> Solve(const Pocket& pocket, const JobOptions& options, const Sink& sink,
                              const ExecutionOptions& execution) {
  try {
    return SolveChecked(pocket, options, sink, execution);
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while solving the pocket");
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("the solver failed: ", e.what()));
  } catch (...) {
    return absl::InternalError("the solver failed: an exception that is not a std::exception");
  }
}

const char* SchemeName(Scheme scheme) {
  return core::SchemeName(static_cast<core::Scheme>(scheme));
}

}  // namespace pocketing::api
