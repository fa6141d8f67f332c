// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// toolpath.h: the one call that turns a pocket into contour-parallel toolpath
// levels (Dhanik & Xirouchakis 2010, section 3.4).
//
//   phi   = signed distance to the pocket's boundary (positive in the region),
//           solved once on a grid by fast marching (fast_marcher.h);
//   level k is the contour phi = R + k·S (Eq. 6-7), for k = 0, 1, ... while
//           some node of the grid has phi > R + k·S.
//
// Levels are handed to a callback as soon as the march has passed them, so a
// caller can stream them while the march goes on.

#ifndef POCKETING_CORE_TOOLPATH_H_
#define POCKETING_CORE_TOOLPATH_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry.h"
#include "core/grid.h"
#include "core/pocket.h"
#include "core/vec2.h"

namespace pocketing {

// Scheme is how the distance field is marched.
enum class Scheme : uint8_t {
  // kAxis: Sethian's four-neighbour first-order update (paper Eq. 4).
  kAxis,
  // kMultiStencil: Eq. 4 and the diagonal stencil of Eq. 5, each solved on its
  // own, the smaller value kept (Hassouna & Farag).
  kMultiStencil,
  // kExact: closest-feature propagation; values are exact distances to the
  // nearest boundary feature found, and contours are projected onto the exact
  // offsets of the input curves.
  kExact,
};

// SchemeName returns "axis", "multi_stencil" or "exact".
const char* SchemeName(Scheme scheme);

// kDefaultScheme is the most accurate scheme built.
inline constexpr Scheme kDefaultScheme = Scheme::kExact;

// kDefaultTolerance is the closure and chord tolerance used when a request
// gives none, in the request's unit (1 µm when the unit is mm).
inline constexpr double kDefaultTolerance = 1e-3;

// ToolpathOptions are the parameters of one job. Lengths are in the pocket's
// unit.
struct ToolpathOptions {
  double tool_radius = 0.0;  // R > 0
  double stepover = 0.0;     // S, 0 < S <= 2R
  // grid_resolution is h > 0; see ChooseGridResolution for h = 0.
  double grid_resolution = 0.0;
  Scheme scheme = kDefaultScheme;
  // boundary_sample_ratio is the paper's res in (0, 1]: the boundary is
  // sampled every res·h of arc length during initialization.
  double boundary_sample_ratio = 1.0;
  // tolerance is the loop closure and chord tolerance (> 0).
  double tolerance = kDefaultTolerance;
  // max_levels caps the number of levels (0: no cap).
  uint32_t max_levels = 0;
  // level_thread_nodes: from this many grid nodes up, levels are contoured
  // and projected on a second thread while the march goes on (0: always;
  // UINT64_MAX: never). The levels and the summary's counts are the same
  // either way; the sink is always called on the calling thread.
  uint64_t level_thread_nodes = uint64_t{1} << 18;
  // certify_topology: for kExact, a level the grid leaves in doubt
  // (OffsetLevel::topology_unresolved) is rebuilt from exact evaluations of
  // the distance (docs/design/certified_topology.md, "Level topology"); off,
  // it keeps the grid's loops and the flag. Levels not in doubt are the
  // same either way, bit for bit; the grid schemes ignore it.
  bool certify_topology = true;
  // certify_max_squares bounds the quadtree squares one level's exact
  // rebuild may visit (each costs one exact distance); past it the level
  // keeps the grid's loops and is flagged, saying so. pocketd sets it to
  // its max_grid_nodes.
  uint64_t certify_max_squares = uint64_t{1} << 21;
};

// Contour is one closed toolpath loop of a level.
struct Contour {
  // points is the closed loop, last != first, no two consecutive points equal.
  // The part of the region still to be cut at this level (phi > offset) lies
  // to the left: outer contours run counter-clockwise, holes clockwise.
  std::vector<Vec2> points;
  // segments is the same loop as input-style curves (lines and arcs where the
  // offset is exactly a line or an arc), when the scheme produces them
  // (kExact); empty otherwise.
  std::vector<Segment> segments;
  // parent is the index, in the previous level, of the outer contour of the
  // region component that contains this contour; -1 on the first level.
  int parent = -1;
  // is_hole is true when the contour bounds a hole of its component (it runs
  // around an island).
  bool is_hole = false;
};

// OffsetLevel is every contour at one offset.
struct OffsetLevel {
  uint32_t index = 0;   // 0 for the first level (offset R)
  double offset = 0.0;  // R + index·S
  std::vector<Contour> contours;
  // topology_unresolved is set when the loops of this level may not be
  // those of the exact offset; `topology_note` then says where and why.
  // The grid schemes set it where the grid may be too coarse to decide (a
  // feature of the level narrower than about 2h: a pinch within a cell, a
  // loop smaller than 2h, loops within 2h, an acute corner cut off). kExact
  // with ToolpathOptions::certify_topology decides every level from exact
  // evaluations of the distance (docs/design/certified_topology.md): a
  // level the grid doubts is rebuilt, and one it does not doubt is checked
  // (kept bit for bit when the certified loops are the grid's and its
  // projection joined no pieces by chords, replaced otherwise; a loop above
  // every grid node gets its own last level). A certified level has exactly
  // the exact offset's loops, every vertex on it to ~1e-12 relative, and no
  // chord joins. The flag stays (the note then says "not certified: ...")
  // only where a feature of the level is below the request's tolerance (the
  // level within about `tolerance` of a critical value of the distance: a
  // pinch or a peak) or the rebuild would exceed its work bound
  // (certify_max_squares squares, or 2^26 feature distances, per level).
  bool topology_unresolved = false;
  std::string topology_note;
  // contour_offset is the offset the contours lie on: `offset`, except for
  // a kExact level within the tolerance of a critical value of the
  // distance (a pinch or a peak, where no loops can be certified at
  // `offset` itself), whose contours are the certified loops of
  // offset - delta, 0 < delta <= tolerance/2 (the side that cuts more; the
  // summary's warnings say which levels). 0 before the level is built.
  double contour_offset = 0.0;
};

// ToolpathSummary is what a finished job reports.
struct ToolpathSummary {
  Grid grid;
  uint32_t level_count = 0;
  uint64_t initialized_nodes = 0;  // nodes set by initialization (section 3.1)
  uint64_t marched_nodes = 0;      // nodes made Alive by the march
  double max_distance = 0.0;       // the largest phi on the grid
  double initialize_seconds = 0.0;
  // march_seconds is the time spent marching (the sink's time left out).
  double march_seconds = 0.0;
  // contour_seconds is the time spent building levels (contouring,
  // projection, topology). Built on the second thread (level_thread_nodes),
  // it overlaps march_seconds.
  double contour_seconds = 0.0;
  // kExact with certify_topology: the levels rebuilt or checked from exact
  // distances (every level: docs/design/certified_topology.md), the
  // quadtree squares and feature distances that took, and its time (part of
  // contour_seconds).
  uint32_t certified_levels = 0;
  uint64_t certify_squares = 0;
  uint64_t certify_distances = 0;
  double certify_seconds = 0.0;
  std::vector<std::string> warnings;
};

// LevelSink receives each level as soon as it is final, on the thread that
// called GenerateToolpath. Returning false stops the job (GenerateToolpath
// then returns a Cancelled status).
using LevelSink = std::function<bool(OffsetLevel&& level)>;

// StopRequested is polled while marching (every few thousand nodes) and
// between levels; returning true stops the job with a Cancelled status.
using StopRequested = std::function<bool()>;

// ChooseGridResolution returns the h used when options.grid_resolution is 0:
// min(R, S)/4 for kExact (the grid only decides topology there) and
// min(R, S)/16 otherwise, raised as needed so the grid has at most
// `max_nodes` nodes.
double ChooseGridResolution(const Box& bounds, const ToolpathOptions& options, uint64_t max_nodes);

// DescribeGridChoice says, for a job summary, which h PlanGrid gives and
// why: requested, or min(R, S)/4 (kExact) or min(R, S)/16 (grid schemes),
// coarsened to fit `max_nodes` when it had to be; and what decides the
// levels' loops (kExact with certify_topology: exact distances; otherwise
// the grid, its doubts flagged).
std::string DescribeGridChoice(const Box& bounds, const ToolpathOptions& options,
                               uint64_t max_nodes);

// PlanGrid returns the grid a job would use (resolution chosen as above when
// options.grid_resolution is 0). Allocates nothing.
Grid PlanGrid(const Box& bounds, const ToolpathOptions& options, uint64_t max_nodes);

// GenerateToolpath solves the field on `grid` (from PlanGrid) and emits every
// level through `sink`, in increasing offset. Returns the summary, or
// InvalidArgument for options out of range, or Cancelled when the sink or
// `stop` asked to stop. Never aborts the process.
absl::StatusOr<ToolpathSummary> GenerateToolpath(const Boundary& boundary,
                                                 const ToolpathOptions& options, const Grid& grid,
                                                 const LevelSink& sink,
                                                 const StopRequested& stop = nullptr);

}  // namespace pocketing

#endif  // POCKETING_CORE_TOOLPATH_H_
