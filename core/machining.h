// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// machining.h: from levels to a machining plan. The plan is every tool-centre
// path at depth, in the order it is cut, each with the link that reaches it
// and the entry that takes the tool down: the whole 2D toolpath a G-code
// writer needs. Lengths in the pocket's unit, angles in radians.
//
// Levels (what is cut). Roughing levels are at W, W + S, W + 2S, ... with
// W = R + stock_to_leave (GenerateToolpath with its first level at W). With
// finish_pass, one more level at exactly R is cut after everything else.
// With adapt_stepover each next offset is the largest c in
// [L + S/8, L + S] (bisection, 6 steps) for which no coverage-grid node with
// L <= phi <= c (phi >= L when c is past the deepest point) is farther than
// R + tol - h·sqrt(2)/2 from the contours at L and c (exact distances,
// FindUncoveredNodes): every point of the band is then within R + tol, not
// only every node (d is 1-Lipschitz). The stepovers used are reported.
//
// Order (the contour tree). The component of a level is one outer contour
// and the holes it surrounds; its parent is the component of the previous
// level containing it (Contour.parent). ORDER_INSIDE_OUT cuts every component
// after all of its descendants (a depth-first post-order); ORDER_OUTSIDE_IN
// cuts it before them (pre-order). Among siblings the component nearest the
// tool's position goes first (and among a component's contours, see Starts). Outside-in
// order is final as soon as a component's children are known, so its passes
// are emitted level by level; inside-out order needs every level.
//
// Direction. A contour's native orientation has the still-to-cut region
// (phi > offset) on its left: outer contours counter-clockwise, holes
// clockwise. With a clockwise (M3) spindle, climb milling keeps the uncut
// material on the tool's right, conventional on its left. Inside-out, a
// contour's inner side is already cut and the uncut material is at lower phi,
// on the right of the native orientation; outside-in it is at higher phi, on
// the left. So a roughing contour is reversed exactly when
//   (order == outside-in) XOR (direction == conventional):
//                     inside-out              outside-in
//   climb             native (outer CCW,      reversed (outer CW,
//                     hole CW)                hole CCW)
//   conventional      reversed                native
// Holes obey the same rule because their native orientation already puts the
// region on their left. The finish pass removes the stock at lower phi (right
// of native) in either order: reversed exactly when conventional. A helix
// turns counter-clockwise for climb (the uncut wall of the bore outside it is
// then on the right) and clockwise for conventional.
//
// Starts. Each closed pass starts near the end of the previous pass: among
// its point nearest that end and 16 points spread along it, the nearest from
// which the link stays down (see Links); when none does (a retract), the
// nearest where the preferred helix fits; else the nearest. Among the 8
// contours nearest the tool (of a component, or of the finish level), one
// reachable by a stay-down link goes before a nearer one that needs a
// retract. The segment at the start is split (lines and arcs split exactly,
// so the segments stay the same curve; points are regenerated from them).
//
// Links. From the end of one pass to the start of the next the tool stays down
// (LinkKind::kStayDown) when every point x of the straight line satisfies
//  - phi(x) >= W_link - tol (W_link = W for roughing and residual passes, R
//    for the finish pass): the tool does not touch a wall or the stock; and
//  - d_cut(x) <= R + tol (within R of the passes already cut: the centre is in
//    material already cleared), except on the final stretch of at most
//    `lead_in` before the next start, where the tool enters the material the
//    next pass begins in (with S > R the next contour starts S > R from the
//    last one cut: lead_in = 0 would force a retract between every two levels);
// otherwise it retracts (LinkKind::kRetract). The check steps along the line by
// max(margin, tol), margin being the smaller slack of the two conditions
// measured exactly (Boundary::SignedDistance and the nearest cut feature), so
// every point between samples satisfies both within tol.
//
// Entries. After a retract (and for the first pass) the tool goes down at the
// pass's start. Onto material already cut (d_cut(start) <= tol): straight down,
// EntryKind::kNone. Otherwise the preferred entry is tried, then the next:
//  - helix of radius r about c = start + r·n, n the unit direction of
//    increasing phi at the start (away from its nearest wall point), through
//    the start: fits when phi(c) >= W_link + r - tol/2 (the bore, radius
//    R + r, stays clear of walls and stock); radii r0, r0/2, r0/4 are tried
//    (r0 = helix_radius, default R/2). After a retract the start itself is
//    chosen where the preferred helix fits when some candidate allows it
//    (see Starts);
//  - ramp: down along the pass from its start for ramp_length with half the
//    depth, back to the start with the other half, both at entry_angle: fits
//    when the pass is at least ramp_length = entry_depth / (2·tan(angle)) long
//    (entry_depth 0: always);
//  - plunge: straight down (always fits), with a warning unless it was asked
//    for.
// Each fallback adds a warning naming the place.
//
// Residuals (clear_residuals). After roughing, coverage (coverage.h) is
// computed for every pass and helix; for each residual region the farthest
// node from the toolpath is taken, nodes within R + tol of it count as cut,
// and so on until every node of the region is within R + tol of a chosen
// point (farthest-point covering: points at least R + tol apart, at most the
// region's node count). The points are chained nearest-first into short
// paths, each starting at the nearest point of the passes already cut (so it
// needs no entry) and split where a straight piece would come closer than W
// to a wall. Coverage is computed again with them, up to 3 rounds; the plan
// reports the final coverage. Residual passes come after the roughing and
// before the finish pass.
//
// Engagement. The radial engagement angle at a tool position is the angle of
// the tool's circle, on its leading half, that touches material not yet
// removed: arccos(1 - ae/R) for a straight cut at radial depth ae. It is
// measured on one material model (core/internal/material_model.h, cell
// engagement_resolution, its error bound in the summary) by cutting the plan
// in order: stay-down links cut, retracts do not, entries remove their bore
// (helix: the disc of radius R + r; plunge: R; ramp: along the pass) and are
// not counted. Per move it is the largest value sampled every R/20 of path
// and at every vertex (in the new direction); the statistics weight the
// samples by the length they stand for.

#ifndef POCKETING_CORE_MACHINING_H_
#define POCKETING_CORE_MACHINING_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/coverage.h"
#include "core/geometry.h"
#include "core/grid.h"
#include "core/pocket.h"
#include "core/toolpath.h"
#include "core/vec2.h"

namespace pocketing {

// MachiningOrder is the order of the levels (see the file comment).
enum class MachiningOrder : uint8_t { kInsideOut, kOutsideIn };

// CutDirection is climb or conventional milling with a clockwise spindle.
enum class CutDirection : uint8_t { kClimb, kConventional };

// EntryKind is how the tool goes down into the material.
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

// MachiningOptions are the plan's parameters, beside the job's
// ToolpathOptions.
struct MachiningOptions {
  MachiningOrder order = MachiningOrder::kInsideOut;
  CutDirection cut_direction = CutDirection::kClimb;
  // stock_to_leave >= 0: the roughing levels start at R + stock_to_leave.
  double stock_to_leave = 0.0;
  // finish_pass: a last pass at offset R after the roughing.
  bool finish_pass = false;
  // clear_residuals: add the passes that remove what the levels leave.
  bool clear_residuals = false;
  // adapt_stepover: shrink each step where the full S would leave residual.
  bool adapt_stepover = false;
  // entry is the preferred entry: kHelix, kRamp or kPlunge.
  EntryKind entry = EntryKind::kHelix;
  // entry_angle in (0, pi/2): the slope of the helix and the ramp, radians.
  double entry_angle = 0.05;
  // helix_radius in [0, R]: the preferred helix radius (0: R/2). At most R,
  // so the bore has no central core.
  double helix_radius = 0.0;
  // entry_depth >= 0: the depth one entry goes down (the step-down), for the
  // ramp length; 0: the ramp length is not checked.
  double entry_depth = 0.0;
  // lead_in in [0, 2R]: the longest final stretch of a stay-down link that may
  // run through uncut material (see Links above); negative: R.
  double lead_in = -1.0;
  // report_engagement: measure the engagement along every pass and link
  // (see Engagement above) into the passes and the summary.
  bool report_engagement = false;
  // engagement_limit in [0, pi] radians (0: none; > 0 implies
  // report_engagement): the report counts the passes above it and names
  // where, and its light and loaded fractions are relative to it. The plan
  // does not adapt to it.
  double engagement_limit = 0.0;
  // engagement_resolution >= 0: the material model's cell; 0: R/40.
  double engagement_resolution = 0.0;
  // max_engagement_cells caps the material model (its cell grows to fit).
  uint64_t max_engagement_cells = uint64_t{1} << 24;
  // coverage_resolution: the coverage grid's spacing; 0: min(R, S)/16.
  double coverage_resolution = 0.0;
  // max_coverage_nodes caps the coverage grid (its spacing grows to fit).
  uint64_t max_coverage_nodes = uint64_t{1} << 24;
};

// CheckMachiningOptions returns InvalidArgument naming the first option out
// of range for tool radius `tool_radius`, or OK.
absl::Status CheckMachiningOptions(const MachiningOptions& options, double tool_radius);

// Link is the move from the previous pass's end to this pass's start.
struct Link {
  LinkKind kind = LinkKind::kRetract;
  // from is where the previous pass ended (the first pass: its own start);
  // to is this pass's start.
  Vec2 from;
  Vec2 to;
};

// Entry is how the tool goes down at a pass's start after a retract.
struct Entry {
  EntryKind kind = EntryKind::kNone;
  // angle is the descent slope (kHelix, kRamp), radians.
  double angle = 0.0;
  // kHelix: the circle of `radius` about `center` through the pass's start,
  // turning counter-clockwise when `counter_clockwise`.
  Vec2 center;
  double radius = 0.0;
  bool counter_clockwise = true;
  // kRamp: the length along the pass that the ramp goes out (and back).
  double ramp_length = 0.0;
};

// EngagementStats summarises the engagement along cutting moves, weighted
// by length: its maximum, its 5th, 50th and 95th percentiles (radians), the
// fractions of the length above kSlotEngagement (a slot), below half the
// limit (light cuts, air) and at or above 0.6 x the limit (0 without a
// limit), and the length they were measured over.
struct EngagementStats {
  double max = 0.0;
  double p5 = 0.0;
  double p50 = 0.0;
  double p95 = 0.0;
  double slot_fraction = 0.0;
  double light_fraction = 0.0;
  double loaded_fraction = 0.0;
  double cutting_length = 0.0;
};

// kSlotEngagement (170 degrees, radians): above it a cut counts as a slot.
inline constexpr double kSlotEngagement = 170.0 * std::numbers::pi / 180.0;

// MachiningPass is one path the tool cuts at depth.
struct MachiningPass {
  PassKind kind = PassKind::kRoughing;
  // level is the roughing level's index (kRoughing), the clearing round
  // (kResidual, from 0) or 0 (kFinish); contour its index in that level (-1
  // for residual passes); offset the level's offset (0 for residual passes).
  uint32_t level = 0;
  int32_t contour = -1;
  double offset = 0.0;
  // closed: the pass returns to its start; open passes end at points.back().
  bool closed = true;
  // is_hole: the contour runs around an island.
  bool is_hole = false;
  // reversed: cut against the contour's native orientation.
  bool reversed = false;
  // segments are the path as lines and arcs in cut order, from the start.
  std::vector<Segment> segments;
  // points are the same path flattened (chords within the tolerance),
  // points[0] the start; last != first for closed passes.
  std::vector<Vec2> points;
  Link link;
  Entry entry;
  // engagement[i] (with report_engagement) is the largest
  // engagement, radians, measured on the move from points[i] to the next
  // point (closed passes: points.back() to points[0] last): one value per
  // move, the feed a G-code writer can set for it. Empty when not measured.
  // A measured pass's points have no move longer than R/4 (long lines get
  // collinear points), so that the value is local.
  std::vector<double> engagement;
  // engagement_stats over this pass's moves (its entry excluded).
  EngagementStats engagement_stats;
  // link_engagement is the largest engagement on the stay-down link into
  // this pass (0 for a retract).
  double link_engagement = 0.0;

  Vec2 start() const { return points.front(); }
  Vec2 end() const { return closed ? points.front() : points.back(); }
};

// EngagementReport is the engagement of a whole plan, measured on the
// material model in cut order (docs/design/engagement.md).
struct EngagementReport {
  bool measured = false;
  // limit: engagement_limit (0: none).
  double limit = 0.0;
  // job: over every pass's moves; entries (helix, ramp, plunge) excluded.
  EngagementStats job;
  // link_max: the largest engagement on a stay-down link.
  double link_max = 0.0;
  // passes_over_limit: passes with a move above limit + error_bound.
  uint32_t passes_over_limit = 0;
  // resolution: the model's cell; error_bound: its bound at the limit (or at
  // pi/2 without one), radians, per front crossing.
  double resolution = 0.0;
  double error_bound = 0.0;
  double model_seconds = 0.0;
};

// MachiningSummary is what a finished plan reports.
struct MachiningSummary {
  // toolpath: the roughing levels' solver summary (summed over the solver
  // calls when there were several).
  ToolpathSummary toolpath;
  // coverage: the residual of the whole plan.
  CoverageReport coverage;
  // offsets of the roughing levels; stepovers[k] = offsets[k + 1] - offsets[k].
  std::vector<double> offsets;
  std::vector<double> stepovers;
  uint32_t roughing_passes = 0;
  uint32_t residual_passes = 0;
  uint32_t finish_passes = 0;
  uint32_t stay_down_links = 0;
  uint32_t retracts = 0;  // retract links, the first pass's approach included
  uint32_t helix_entries = 0;
  uint32_t ramp_entries = 0;
  uint32_t plunge_entries = 0;
  // clearing_rounds: how many times residual passes were added.
  uint32_t clearing_rounds = 0;
  double coverage_seconds = 0.0;
  double plan_seconds = 0.0;
  EngagementReport engagement;
  std::vector<std::string> warnings;
};

// PassSink receives passes in cut order, a batch at a time. Returning false
// stops the job (Cancelled).
using PassSink = std::function<bool(std::vector<MachiningPass>&& passes)>;

// MachiningPlanner orders, orients, starts, links and enters passes, one
// level at a time. GenerateMachiningPlan drives it; tests use it directly.
class MachiningPlanner {
 public:
  // MachiningPlanner plans passes in `boundary` (which must outlive it) for a
  // tool of `tool_radius` whose roughing levels start at `wall_offset` (W),
  // with chord and check tolerance `tolerance`. `options` must be valid
  // (CheckMachiningOptions).
  MachiningPlanner(const Boundary& boundary, const MachiningOptions& options, double tool_radius,
                   double wall_offset, double tolerance);
  ~MachiningPlanner();

  MachiningPlanner(const MachiningPlanner&) = delete;
  MachiningPlanner& operator=(const MachiningPlanner&) = delete;

  // AddLevel takes the next roughing level (increasing offsets, indices
  // 0, 1, ...) and returns the roughing passes whose place in the cut is now
  // final: outside-in, those reachable in pre-order; inside-out, none.
  std::vector<MachiningPass> AddLevel(const OffsetLevel& level);

  // EndRoughing says no level follows and returns the remaining roughing
  // passes in order.
  std::vector<MachiningPass> EndRoughing();

  // AddResidualPaths plans open paths (tool-centre polylines; each starts on a
  // pass already planned) after everything planned so far, nearest first.
  std::vector<MachiningPass> AddResidualPaths(const std::vector<std::vector<Vec2>>& paths,
                                              uint32_t round);

  // AddFinish plans the contours of the finish level (offset R) after
  // everything planned so far, nearest first.
  std::vector<MachiningPass> AddFinish(const OffsetLevel& level);

  // cut_features are the features of every pass planned so far and of their
  // helix circles: the toolpath for coverage.
  std::span<const Feature> cut_features() const;

  // NearestCutPoint returns the point of the passes planned so far nearest to
  // q (q itself when nothing is planned).
  Vec2 NearestCutPoint(Vec2 q) const;

  // StaysClearOfWalls reports whether every point of the segment a -> b has
  // phi >= wall - tol (checked as the links are).
  bool StaysClearOfWalls(Vec2 a, Vec2 b, double wall) const;

  // Fills the counts of `summary` (passes, links, entries) and appends the
  // planner's warnings.
  void Summarize(MachiningSummary* summary) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// GenerateMachiningPlan is the whole job with a plan: it solves the roughing
// levels (GenerateToolpath, first level at R + stock_to_leave, or one solver
// call per level with adapt_stepover), emits each through `level_sink` as soon
// as it is final, emits the passes through `pass_sink` (outside-in: after
// each level, the passes it made final; the rest, the residual passes and the
// finish pass in one batch before returning), and returns the summary with
// the coverage of the whole plan. `grid` is the job's grid (PlanGrid). Errors:
// InvalidArgument for options out of range, Cancelled when a sink or `stop`
// asked to stop. Never aborts the process.
absl::StatusOr<MachiningSummary> GenerateMachiningPlan(
    const Boundary& boundary, const ToolpathOptions& toolpath_options,
    const MachiningOptions& options, const Grid& grid, const LevelSink& level_sink,
    const PassSink& pass_sink, const StopRequested& stop = nullptr);

}  // namespace pocketing

#endif  // POCKETING_CORE_MACHINING_H_
