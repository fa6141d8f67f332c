// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketing.h: the library's front door. One call, Solve(), turns a pocket
// (an outer loop and any number of islands, made of lines, arcs, cubic
// Béziers, NURBS curves and bulge polylines) into contour-parallel toolpath
// levels at offsets R, R + S, R + 2S, ... and, when asked, into a machining
// plan (every pass in cut order with its link and entry). The header is
// self-contained: it needs only the C++20 standard library and Abseil's
// Status; the solver's own headers are private to the library.
//
// Units: every length is in the pocket's unit (whatever the caller's
// coordinates are in); angles are in radians.
//
// Usage (CMake: find_package(pocketing) and link pocketing::pocketing):
//
//   pocketing::api::Pocket pocket;
//   pocket.boundary.segments = {
//       pocketing::api::Line{{0, 0}, {100, 0}}, pocketing::api::Line{{100, 0}, {100, 100}},
//       pocketing::api::Line{{100, 100}, {0, 100}}, pocketing::api::Line{{0, 100}, {0, 0}}};
//   pocketing::api::JobOptions options;
//   options.tool_radius = 10;
//   options.stepover = 10;
//   pocketing::api::Sink sink;
//   sink.level = [](pocketing::api::Level&& level) {
//     // level.offset: 10, 20, 30, 40; level.contours: exact lines and arcs.
//     return true;  // false stops the job (Solve returns Cancelled)
//   };
//   absl::StatusOr<pocketing::api::Summary> summary = pocketing::api::Solve(pocket, options, sink);
//
// docs/api.md is the reference with a complete program.

#ifndef POCKETING_POCKETING_H_
#define POCKETING_POCKETING_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "absl/status/statusor.h"

namespace pocketing::api {

// Point is a point or a vector of the plane.
struct Point {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point&, const Point&) = default;
};

// Line is the straight segment from `start` to `end`.
struct Line {
  Point start;
  Point end;
};

// Arc is the circular arc of `radius` about `center` from `start_angle`
// through `sweep_angle` (> 0 counter-clockwise; |sweep_angle| = 2·pi is a
// full circle).
struct Arc {
  Point center;
  double radius = 0.0;
  double start_angle = 0.0;
  double sweep_angle = 0.0;
};

// CubicBezier is the cubic Bézier curve with control points p0..p3.
struct CubicBezier {
  Point p0, p1, p2, p3;
};

// Nurbs is a rational B-spline of `degree` (1..10) with n control points
// and n + degree + 1 non-decreasing knots; empty `weights` means every
// weight is 1, otherwise one positive weight per control point.
struct Nurbs {
  int degree = 3;
  std::vector<double> knots;
  std::vector<Point> control_points;
  std::vector<double> weights;
};

// Polyline is the open chain points[0] -> ... -> points.back(); bulges[i]
// (DXF's tan(sweep / 4), > 0 counter-clockwise) bends piece i into an arc,
// a missing bulge is 0 (straight).
struct Polyline {
  std::vector<Point> points;
  std::vector<double> bulges;
};

// Segment is one curve of a loop.
using Segment = std::variant<Line, Arc, CubicBezier, Nurbs, Polyline>;

// Loop is a closed chain of segments: each starts where the previous one
// ends, the last ends where the first starts (within JobOptions::tolerance).
// Its orientation does not matter.
struct Loop {
  std::vector<Segment> segments;
};

// Pocket is the area to clear: inside `boundary`, outside every island.
// Islands must lie strictly inside the boundary and apart from each other.
struct Pocket {
  Loop boundary;
  std::vector<Loop> islands;
};

// Scheme is how the distance field is solved.
enum class Scheme : uint8_t {
  // kAxis: Sethian's four-neighbour first-order fast marching update.
  kAxis,
  // kMultiStencil: the axis and diagonal stencils, the smaller value kept.
  kMultiStencil,
  // kExact: the grid decides only the topology; every output point lies on
  // the exact offset of the input curves and loops are lines and arcs.
  kExact,
};

// Order is the order in which a plan cuts the levels.
enum class Order : uint8_t {
  // kInsideOut: every region after all of the regions inside it.
  kInsideOut,
  // kOutsideIn: every region before the regions inside it.
  kOutsideIn,
};

// CutDirection is climb or conventional milling with a clockwise spindle.
enum class CutDirection : uint8_t { kClimb, kConventional };

// EntryKind is how the tool goes down into material.
enum class EntryKind : uint8_t {
  // kNone: no entry into material (a stay-down link, or straight down onto
  // material already cut).
  kNone,
  kPlunge,
  kRamp,
  kHelix,
};

// LinkKind is how the tool gets from one pass to the next.
enum class LinkKind : uint8_t { kStayDown, kRetract };

// PassKind says what a pass is for.
enum class PassKind : uint8_t { kRoughing, kResidual, kFinish };

// PlanOptions are the machining plan's parameters (docs/usage.md, machining
// options, says what each one does).
struct PlanOptions {
  // order is the order the levels' regions are cut in.
  Order order = Order::kInsideOut;
  // cut_direction decides each pass's direction (with the order).
  CutDirection cut_direction = CutDirection::kClimb;
  // stock_to_leave >= 0: the roughing levels start at R + stock_to_leave.
  double stock_to_leave = 0.0;
  // finish_pass: one more pass at offset R after the roughing.
  bool finish_pass = false;
  // clear_residuals: add passes that remove what the levels leave.
  bool clear_residuals = false;
  // adapt_stepover: shrink each step where the full S would leave material.
  bool adapt_stepover = false;
  // entry is the preferred entry: kHelix, kRamp or kPlunge.
  EntryKind entry = EntryKind::kHelix;
  // entry_angle in (0, pi/2): the slope of the helix and the ramp.
  double entry_angle = 0.05;
  // helix_radius in [0, R]: the preferred helix radius (0: R/2).
  double helix_radius = 0.0;
  // entry_depth >= 0: the depth one entry goes down, for the ramp's length
  // (0: not checked).
  double entry_depth = 0.0;
  // lead_in in [0, 2R]: the longest stretch of a stay-down link that may run
  // through uncut material; negative: R.
  double lead_in = -1.0;
  // coverage_resolution >= 0: the coverage grid's spacing (0: min(R, S)/16).
  double coverage_resolution = 0.0;
};

// JobOptions are the parameters of one job: what is cut. Execution settings
// (threads, caps, memory, stopping) are apart, in ExecutionOptions.
struct JobOptions {
  // tool_radius is R > 0.
  double tool_radius = 0.0;
  // stepover is S, 0 < S <= 2R.
  double stepover = 0.0;
  // grid_resolution is the grid spacing h >= 0; 0 lets the library choose
  // (min(R, S)/4 for kExact, min(R, S)/16 otherwise, coarsened to fit
  // ExecutionOptions::max_grid_nodes).
  double grid_resolution = 0.0;
  Scheme scheme = Scheme::kExact;
  // tolerance > 0 is the loop closure and chord tolerance (1 µm in mm).
  double tolerance = 1e-3;
  // boundary_sample_ratio in (0, 1]: the boundary is sampled every
  // ratio·h of arc length to start the march.
  double boundary_sample_ratio = 1.0;
  // max_levels caps the number of levels (0: no cap).
  uint32_t max_levels = 0;
  // certify_topology: with kExact, every level's loops are decided from
  // exact distances (the grid schemes ignore it).
  bool certify_topology = true;
  // plan: when set, Solve also plans the machining passes and hands them to
  // Sink::passes.
  std::optional<PlanOptions> plan;
};

// ExecutionOptions are how a job runs, not what it cuts: a server's or a
// frontend's resource settings. level_thread_nodes, retain_march_memory and
// stop never change a level or a pass. The caps decide whether a job is
// refused, and bound the work where the job leaves it open: the grid a
// grid_resolution of 0 chooses, the exact rebuild of a level, the coverage
// grid.
struct ExecutionOptions {
  // level_thread_nodes: from this many grid nodes up, levels are built on
  // a second thread while the march goes on (0: always; UINT64_MAX: never).
  // The sinks are always called on the thread that called Solve.
  uint64_t level_thread_nodes = uint64_t{1} << 18;
  // max_grid_nodes (> 0) caps the job's grid: a requested grid_resolution
  // whose grid is larger is refused (ResourceExhausted); grid_resolution 0
  // is coarsened to fit.
  uint64_t max_grid_nodes = uint64_t{1} << 26;
  // max_certify_squares bounds the exact rebuild of one level
  // (certify_topology); past it the level keeps the grid's loops, flagged.
  uint64_t max_certify_squares = uint64_t{1} << 21;
  // max_coverage_nodes (>= 16) caps a plan's coverage grid (its spacing
  // grows to fit).
  uint64_t max_coverage_nodes = uint64_t{1} << 24;
  // retain_march_memory: when set, the process-wide limit on the march
  // arrays kept for reuse by later jobs, in bytes, is set to it before the
  // job (0 keeps nothing); unset leaves the limit as it is (initially 0).
  // The setting outlives the call and is shared by every job of the process.
  std::optional<size_t> retain_march_memory;
  // stop is polled while the job runs (every few thousand grid nodes and
  // between levels); returning true stops it with a Cancelled status. It is
  // called on the thread that called Solve.
  std::function<bool()> stop;
};

// Contour is one closed toolpath loop of a level.
struct Contour {
  // points is the closed loop (last != first). The material still to cut
  // at this level lies to its left: outer contours run counter-clockwise,
  // holes clockwise.
  std::vector<Point> points;
  // segments is the same loop as lines and arcs (kExact); empty for the
  // grid schemes.
  std::vector<Segment> segments;
  // parent is the index, in the previous level, of the outer contour of the
  // region containing this contour; -1 on the first level.
  int parent = -1;
  // is_hole: the contour runs around an island.
  bool is_hole = false;
};

// Level is every contour at one offset.
struct Level {
  // index is 0 for the first level (offset R, or R + stock_to_leave in a
  // plan).
  uint32_t index = 0;
  // offset is the level's distance from the walls: R + index·S (a plan's
  // roughing: R + stock_to_leave + the steps taken).
  double offset = 0.0;
  // contour_offset is the offset the contours lie on: `offset`, except for
  // a kExact level within the tolerance of a pinch or a peak of the
  // distance, whose contours are those of an offset at most tolerance/2
  // below (the summary's warnings say which).
  double contour_offset = 0.0;
  std::vector<Contour> contours;
  // topology_unresolved is set when the loops may not be those of the exact
  // offset; topology_note then says where and why.
  bool topology_unresolved = false;
  std::string topology_note;
};

// Link is the move from the previous pass's end (`from`) to this pass's
// start (`to`).
struct Link {
  LinkKind kind = LinkKind::kRetract;
  Point from;
  Point to;
};

// Entry is how the tool goes down at a pass's start.
struct Entry {
  EntryKind kind = EntryKind::kNone;
  // angle is the descent slope (kHelix, kRamp).
  double angle = 0.0;
  // kHelix: the circle of `radius` about `center` through the start,
  // turning counter-clockwise when `counter_clockwise`.
  Point center;
  double radius = 0.0;
  bool counter_clockwise = true;
  // kRamp: the length along the pass that the ramp goes out and back.
  double ramp_length = 0.0;
};

// Pass is one path the tool cuts at depth, in cut order.
struct Pass {
  PassKind kind = PassKind::kRoughing;
  // level: the roughing level's index (kRoughing), the clearing round
  // (kResidual) or 0 (kFinish); contour: its index in that level (-1 for a
  // residual pass); offset: the level's offset (0 for a residual pass).
  uint32_t level = 0;
  int32_t contour = -1;
  double offset = 0.0;
  // closed: the pass returns to its start; an open pass ends at
  // points.back().
  bool closed = true;
  bool is_hole = false;
  // reversed: cut against the contour's native orientation.
  bool reversed = false;
  // segments: the path as lines and arcs from its start; points: the same
  // path flattened within the tolerance, points[0] the start.
  std::vector<Segment> segments;
  std::vector<Point> points;
  Link link;
  Entry entry;
};

// Grid is the node lattice the job solved on: node (i, j) at
// origin + h·(i, j), 0 <= i < width, 0 <= j < height.
struct Grid {
  Point origin;
  // h is the node spacing.
  double h = 0.0;
  uint32_t width = 0;
  uint32_t height = 0;
};

// PlanSummary is what a plan reports beside the levels' summary.
struct PlanSummary {
  // offsets of the roughing levels; stepovers[k] = offsets[k+1] - offsets[k].
  std::vector<double> offsets;
  std::vector<double> stepovers;
  // roughing_passes, residual_passes and finish_passes count the passes
  // by kind.
  uint32_t roughing_passes = 0;
  uint32_t residual_passes = 0;
  uint32_t finish_passes = 0;
  // stay_down_links counts the links that stay at depth; retracts the
  // retract links, the first pass's approach included.
  uint32_t stay_down_links = 0;
  uint32_t retracts = 0;
  // helix_entries, ramp_entries and plunge_entries count the entries by
  // kind.
  uint32_t helix_entries = 0;
  uint32_t ramp_entries = 0;
  uint32_t plunge_entries = 0;
  // clearing_rounds counts the rounds that added residual passes.
  uint32_t clearing_rounds = 0;
  // residual_area: the area the whole plan leaves uncut (on the coverage
  // grid), and max_cusp_height the tallest residual's height.
  double residual_area = 0.0;
  double max_cusp_height = 0.0;
  // residual_regions counts the uncut regions.
  uint32_t residual_regions = 0;
  // coverage_seconds and plan_seconds: the time spent on coverage and on
  // planning passes.
  double coverage_seconds = 0.0;
  double plan_seconds = 0.0;
};

// Summary is what a finished job reports.
struct Summary {
  // grid is the lattice solved on.
  Grid grid;
  // grid_choice says which h was used and why, and what decides the loops.
  std::string grid_choice;
  // level_count is the number of levels handed to the sink.
  uint32_t level_count = 0;
  // initialized_nodes were set from the boundary; marched_nodes by the
  // march.
  uint64_t initialized_nodes = 0;
  uint64_t marched_nodes = 0;
  // max_distance is the largest distance to the boundary on the grid.
  double max_distance = 0.0;
  // initialize_seconds, march_seconds and contour_seconds: the time spent
  // per phase (building levels on the second thread overlaps the march).
  double initialize_seconds = 0.0;
  double march_seconds = 0.0;
  double contour_seconds = 0.0;
  // certified_levels: the levels decided from exact distances (kExact with
  // certify_topology).
  uint32_t certified_levels = 0;
  // warnings say what the caller should know: levels moved off a pinch or
  // a peak, fallbacks of a plan's entries.
  std::vector<std::string> warnings;
  // plan is set when JobOptions::plan was.
  std::optional<PlanSummary> plan;
};

// Sink receives a job's output on the thread that called Solve. Either
// member may be empty (that output is dropped). A member returning false
// stops the job: Solve then returns Cancelled.
struct Sink {
  // level receives each level as soon as it is final, in increasing offset.
  std::function<bool(Level&& level)> level;
  // passes receives a plan's passes in cut order, a batch at a time (with
  // Order::kOutsideIn after each level, otherwise all after the last level).
  std::function<bool(std::vector<Pass>&& passes)> passes;
};

// Solve checks the pocket and the options, solves the distance field once
// and hands every level (and, with options.plan, every pass) to `sink`, then
// returns the summary. Errors, each naming the offending field:
//  - InvalidArgument: an option out of range ("options.stepover ...",
//    "options.plan.entry_angle ...", "execution.max_grid_nodes ..."), or a
//    pocket that cannot be machined ("pocket.islands[0].segments[2].arc.radius:
//    ...", up to 8 defects listed; a loop that does not close, intersects
//    itself, or an island outside the boundary or touching another);
//  - ResourceExhausted: the grid would exceed execution.max_grid_nodes, or
//    memory ran out;
//  - Cancelled: a sink returned false or execution.stop returned true;
//  - Internal: a solver failure (please report it).
// Never throws and never aborts the process. Cost: checking is near-linear
// in the pocket's size; the solve grows with the grid's node count (the
// march) plus the exact projection of each level's points; a plan adds the
// coverage grid's nodes. The march's per-node arrays take 13 bytes a node
// for kExact, 9 for the grid schemes.
// Thread-safe: concurrent calls share nothing but the retained memory.
absl::StatusOr<Summary> Solve(const Pocket& pocket, const JobOptions& options, const Sink& sink,
                              const ExecutionOptions& execution = {});

// SchemeName returns "axis", "multi_stencil" or "exact".
const char* SchemeName(Scheme scheme);

}  // namespace pocketing::api

#endif  // POCKETING_POCKETING_H_
