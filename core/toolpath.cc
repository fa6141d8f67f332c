// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/toolpath.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <memory_resource>
#include <numbers>
#include <optional>
#include <span>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/contour.h"
#include "core/exact_offset.h"
#include "core/fast_marcher.h"
#include "core/initialization.h"
#include "core/internal/job_memory.h"
#include "core/internal/level_thread.h"
#include "core/internal/topology_refine.h"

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
  if (grid.width < 2 || grid.height < 2 || !(grid.h > 0.0) || !std::isfinite(grid.h) ||
      !grid.finite()) {
    return absl::InvalidArgumentError(
        "grid must have at least 2x2 nodes, a positive spacing and finite coordinates");
  }
  if (NodeLayout::Grouped(grid).slot_count() >= (uint64_t{1} << 32)) {
    // Node indices are 32-bit (FastMarcher).
    return absl::InvalidArgumentError("grid must have fewer than 2^32 nodes (width x height)");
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

// DropEnclosedDuplicates removes every outer contour of a level that lies
// inside another outer contour of the same level and inside none of its
// holes, and returns how many it removed. Such a contour cannot bound a real
// component: the region inside the other contour and outside its holes is
// all above the level. It arises with exact projection when the grid cuts
// the tip of an acute corner into a loop of its own while the projected main
// loop already reaches the true tip.
int DropEnclosedDuplicates(std::vector<Contour>& contours) {
  std::vector<Box> boxes(contours.size());
  for (size_t c = 0; c < contours.size(); ++c) {
    for (Vec2 p : contours[c].points) boxes[c].Extend(p);
  }
  std::vector<uint8_t> drop(contours.size(), 0);
  for (size_t c = 0; c < contours.size(); ++c) {
    if (contours[c].is_hole) continue;
    Vec2 probe;  // the centroid of its points: inside a small loop, off the other loop
    for (Vec2 p : contours[c].points) probe += p / static_cast<double>(contours[c].points.size());
    for (size_t o = 0; o < contours.size() && !drop[c]; ++o) {
      if (o == c || drop[o] || contours[o].is_hole) continue;
      if (!boxes[o].Contains(boxes[c].min) || !boxes[o].Contains(boxes[c].max)) continue;
      if (!ContainsPoint(contours[o].points, probe)) continue;
      bool in_hole = false;
      for (size_t hole = 0; hole < contours.size() && !in_hole; ++hole) {
        in_hole = contours[hole].is_hole && boxes[hole].Contains(probe) &&
                  ContainsPoint(contours[hole].points, probe);
      }
      if (!in_hole) drop[c] = 1;
    }
  }
  int dropped = 0;
  std::vector<Contour> kept;
  for (size_t c = 0; c < contours.size(); ++c) {
    if (drop[c]) {
      ++dropped;
    } else {
      kept.push_back(std::move(contours[c]));
    }
  }
  contours = std::move(kept);
  return dropped;
}

// CertifyStats counts a kExact job's exact rebuilds (LevelBuilder::Certify
// and Verify): the levels rebuilt because the grid was in doubt, the levels
// checked although it was not, how many of those were replaced (and the
// first of each kind), and the rebuilds' squares, feature distances and
// time.
struct CertifyStats {
  uint32_t rebuilt = 0;
  uint32_t verified = 0;
  uint32_t corrected = 0;  // the grid had other loops
  std::string corrected_example;
  uint32_t rejoined = 0;  // the same loops, but the projection joined pieces by chords
  std::string rejoined_example;
  uint32_t stray_levels = 0;  // kept, but a contour strays past 2·tolerance
  double stray = 0.0;         // the farthest
  uint32_t nudged = 0;        // loops from an offset within tolerance/2 below (Nudge)
  std::string nudged_example;
  uint64_t squares = 0;
  uint64_t measurements = 0;
  double seconds = 0.0;
};

// TopologyScratch is TopologyDoubt's memory, kept from one level to the
// next so that it is allocated (and its pages faulted in) once per job.
struct TopologyScratch {
  explicit TopologyScratch(std::pmr::memory_resource* memory)
      : entries(memory), buckets(memory), table(memory), perimeter(memory) {}
  struct Entry {
    uint32_t loop;
    uint32_t next;    // the next entry of the same bucket, or kEnd
    uint32_t bucket;  // index into buckets
    double s;         // arc length along the loop
    Vec2 p;
  };
  struct Bucket {
    int64_t i, j;            // the lattice cell
    uint32_t head;           // its first entry
    uint32_t neighbours[4];  // the buckets at kHalf offsets, or kEnd
  };
  std::pmr::vector<Entry> entries;
  std::pmr::vector<Bucket> buckets;
  std::pmr::vector<uint32_t> table;  // open addressing: bucket index, or kEnd
  std::pmr::vector<double> perimeter;
};

// TopologyDoubt returns a note when the grid may not have resolved the
// level's topology, or an empty string:
//  - a saddle cell: the level pinches within one cell;
//  - a loop whose raw vertices span less than 2h: it could vanish or split
//    on a finer grid;
//  - two loops, or two parts of one loop more than 4h apart along it, whose
//    raw vertices come within 2h of each other: a neck narrower than the
//    grid can resolve may join or part them.
std::string TopologyDoubt(const std::vector<ContourLoop>& loops, const ContourStats& stats,
                          double h, TopologyScratch& scratch) {
  if (stats.saddle_cells > 0) {
    return absl::StrCat("the level pinches within a grid cell near (", stats.first_saddle.x, ", ",
                        stats.first_saddle.y, "); ", stats.saddle_cells, " such cells");
  }
  // Every vertex goes into a bucket of a 2h lattice; pairs closer than 2h
  // are then in the same or in adjacent buckets. The buckets are linked
  // lists of entries (no allocation per bucket) found through an
  // open-addressed table; each bucket looks its neighbours up once, and each
  // pair of buckets is visited once.
  using Entry = TopologyScratch::Entry;
  using Bucket = TopologyScratch::Bucket;
  constexpr uint32_t kEnd = std::numeric_limits<uint32_t>::max();
  const double cell = 2.0 * h;
  const double near2 = cell * cell;
  std::pmr::vector<Entry>& entries = scratch.entries;
  entries.clear();
  std::pmr::vector<double>& perimeter = scratch.perimeter;
  perimeter.assign(loops.size(), 0.0);
  std::pmr::vector<Bucket>& buckets = scratch.buckets;
  buckets.clear();
  size_t vertex_count = 0;
  for (const ContourLoop& loop : loops) vertex_count += loop.vertices.size();
  size_t capacity = 16;
  while (capacity < 2 * vertex_count) capacity *= 2;
  std::pmr::vector<uint32_t>& table = scratch.table;
  table.assign(capacity, kEnd);
  // find returns the table position of lattice cell (i, j): its bucket, or
  // the empty position where it would go.
  auto find = [&](int64_t i, int64_t j) -> uint32_t& {
    uint64_t hash = static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                    static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full;
    size_t at = (hash ^ (hash >> 29)) & (capacity - 1);
    while (table[at] != kEnd && (buckets[table[at]].i != i || buckets[table[at]].j != j)) {
      at = (at + 1) & (capacity - 1);
    }
    return table[at];
  };
  for (uint32_t l = 0; l < loops.size(); ++l) {
    const auto& v = loops[l].vertices;
    Box box;
    double s = 0.0;
    for (size_t k = 0; k < v.size(); ++k) {
      box.Extend(v[k].point);
      const int64_t i = static_cast<int64_t>(std::floor(v[k].point.x / cell));
      const int64_t j = static_cast<int64_t>(std::floor(v[k].point.y / cell));
      uint32_t& at = find(i, j);
      if (at == kEnd) {
        at = static_cast<uint32_t>(buckets.size());
        buckets.push_back({i, j, kEnd, {kEnd, kEnd, kEnd, kEnd}});
      }
      const uint32_t e = static_cast<uint32_t>(entries.size());
      entries.push_back({l, buckets[at].head, at, s, v[k].point});
      buckets[at].head = e;
      s += std::sqrt(SquaredNorm(v[k].point - v[(k + 1) % v.size()].point));
    }
    perimeter[l] = s;
    if (std::max(box.width(), box.height()) < 2.0 * h) {
      return absl::StrCat("a loop smaller than 2h near (", box.min.x, ", ", box.min.y, ")");
    }
  }
  if (entries.empty()) return "";
  // Buckets (di, dj) with dj > 0, or dj == 0 and di > 0: each unordered pair
  // of adjacent buckets once; pairs within a bucket once by order in it.
  constexpr int kHalf[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (Bucket& bucket : buckets) {
    for (int d = 0; d < 4; ++d) {
      bucket.neighbours[d] = find(bucket.i + kHalf[d][0], bucket.j + kHalf[d][1]);
    }
  }
  // A pair is a doubt unless it is two vertices of one loop close along it.
  auto doubt = [&](const Entry& a, const Entry& b) {
    if (SquaredNorm(a.p - b.p) >= near2) return false;
    if (a.loop != b.loop) return true;
    const double along = std::abs(a.s - b.s);
    return std::min(along, perimeter[a.loop] - along) > 4.0 * h + 2.0 * h;
  };
  for (const Entry& a : entries) {
    for (uint32_t b = a.next; b != kEnd; b = entries[b].next) {
      if (doubt(a, entries[b])) {
        return absl::StrCat("the level's loops come within 2h of each other near (", a.p.x, ", ",
                            a.p.y, ")");
      }
    }
    for (const uint32_t other : buckets[a.bucket].neighbours) {
      if (other == kEnd) continue;
      for (uint32_t b = buckets[other].head; b != kEnd; b = entries[b].next) {
        if (doubt(a, entries[b])) {
          return absl::StrCat("the level's loops come within 2h of each other near (", a.p.x, ", ",
                              a.p.y, ")");
        }
      }
    }
  }
  return "";
}

// BorderReaches reports whether a node on the grid's border that the march
// has reached is at or above `level`.
bool BorderReaches(const FastMarcher& marcher, double level) {
  const Grid& grid = marcher.grid();
  const NodeView<double> values = marcher.values();
  const uint64_t w = grid.width, h = grid.height;
  auto reaches = [&](uint64_t n) {
    return marcher.reached(static_cast<uint32_t>(n)) && values[n] >= level;
  };
  for (uint64_t i = 0; i < w; ++i) {
    if (reaches(i) || reaches((h - 1) * w + i)) return true;
  }
  for (uint64_t j = 0; j < h; ++j) {
    if (reaches(j * w) || reaches(j * w + w - 1)) return true;
  }
  return false;
}

// NeighbourhoodMax returns the largest value among `nodes` and their eight
// neighbours on the grid (+inf when one is Far).
double NeighbourhoodMax(const Grid& grid, NodeView<double> values,
                        std::span<const uint32_t> nodes) {
  double largest = -std::numeric_limits<double>::infinity();
  const uint32_t w = grid.width, h = grid.height;
  for (uint32_t n : nodes) {
    const uint32_t i = n % w, j = n / w;
    for (uint32_t jj = j > 0 ? j - 1 : j; jj <= j + 1 && jj < h; ++jj) {
      for (uint32_t ii = i > 0 ? i - 1 : i; ii <= i + 1 && ii < w; ++ii) {
        largest = std::max(largest, values.at(ii, jj));
      }
    }
  }
  return largest;
}

// LevelTrace is one level as the march hands it on: where its loops are.
struct LevelTrace {
  uint32_t index = 0;
  double offset = 0.0;
  // whole_grid is set when a border node is at or above the level: the
  // whole grid is then traced, with the outside marked (the march leaves it
  // Far), on the marching thread while the march waits.
  bool whole_grid = false;
  // nodes are the nodes whose cells hold every crossing of the level (see
  // GenerateToolpath).
  std::pmr::vector<uint32_t> nodes;
  // ready is a march limit past which every node the tracer reads (`nodes`
  // and their eight neighbours) is Alive, and so never written again (see
  // GenerateToolpath; +inf when a seed's neighbour is still Far). A node
  // below a limit cannot stay Trial once MarchUntil(limit) returns.
  double ready = 0.0;
};

// LevelBuilder makes OffsetLevels from the march's field: it traces a level,
// projects its loops (kExact), checks its topology and finds each contour's
// parent in the level before. It keeps its working memory and the previous
// level from one level to the next, so levels go through it in order and one
// thread at a time.
class LevelBuilder {
 public:
  LevelBuilder(const Boundary& boundary, const ToolpathOptions& options, const FastMarcher& marcher,
               std::pmr::memory_resource* scratch)
      : grid_(marcher.grid()),
        marcher_(marcher),
        boundary_(boundary),
        tolerance_(options.tolerance),
        contour_scratch_(scratch),
        topology_scratch_(scratch) {
    if (options.scheme == Scheme::kExact) {
      projector_.emplace(boundary, grid_.h, options.tolerance, scratch);
      certify_ = options.certify_topology;
      max_squares_ = options.certify_max_squares;
    }
  }

  // Near traces `trace` from its nodes, or returns nullopt when a crossing
  // cell had no corner among them (the whole grid must then be traced).
  std::optional<OffsetLevel> Near(const LevelTrace& trace) {
    const Clock::time_point start = Clock::now();
    ContourStats stats;
    bool complete = true;
    std::vector<ContourLoop> loops = TraceContoursNear(
        grid_, marcher_.values(), trace.offset, trace.nodes, &stats, &complete, &contour_scratch_);
    std::optional<OffsetLevel> level;
    if (complete) level = Finish(trace.index, trace.offset, loops, stats);
    seconds_ += SecondsSince(start);
    return level;
  }

  // WholeGrid traces level `index` at `offset` over the whole grid. The
  // march must be paused and its outside marked (FastMarcher::MarkOutside).
  OffsetLevel WholeGrid(uint32_t index, double offset) {
    const Clock::time_point start = Clock::now();
    ContourStats stats;
    std::vector<ContourLoop> loops = TraceContours(grid_, marcher_.values(), offset, &stats);
    OffsetLevel level = Finish(index, offset, loops, stats);
    seconds_ += SecondsSince(start);
    return level;
  }

  // Beyond builds level `index` at `offset`, above every grid node (the
  // march is done), from the exact rebuild alone: phi can exceed the
  // largest node value by up to h/sqrt(2) between nodes, so a small loop
  // there is invisible to the grid. Returns the level when the rebuild
  // certifies loops, nullopt when it certifies that there are none, and
  // nullopt with `note` set when it cannot tell (kExact with
  // certify_topology only).
  std::optional<OffsetLevel> Beyond(uint32_t index, double offset, std::string* note) {
    const Clock::time_point start = Clock::now();
    OffsetLevel level = Finish(index, offset, {}, ContourStats{});
    seconds_ += SecondsSince(start);
    if (level.topology_unresolved) {
      *note = level.topology_note;
      return std::nullopt;
    }
    if (level.contours.empty()) return std::nullopt;
    return level;
  }

  // seconds is the time spent in Near, WholeGrid and Beyond.
  double seconds() const { return seconds_; }
  const ProjectionStats& projection_stats() const { return projection_stats_; }
  const CertifyStats& certify_stats() const { return certify_stats_; }

 private:
  OffsetLevel Finish(uint32_t index, double offset, const std::vector<ContourLoop>& loops,
                     const ContourStats& stats) {
    OffsetLevel level;
    level.index = index;
    level.offset = offset;
    level.contour_offset = offset;
    ProjectionStats level_stats;
    for (const ContourLoop& loop : loops) {
      Contour contour;
      if (projector_) {
        contour = projector_->Project(loop, offset, marcher_.features(), marcher_.feature_params(),
                                      &level_stats);
      }
      if (contour.points.size() < 3) {
        contour = Contour{};
        contour.points.reserve(loop.vertices.size());
        for (const ContourVertex& v : loop.vertices) contour.points.push_back(v.point);
      }
      contour.is_hole = loop.signed_area < 0.0;
      level.contours.push_back(std::move(contour));
    }
    level.topology_note = TopologyDoubt(loops, stats, grid_.h, topology_scratch_);
    if (projector_) {
      if (const int dropped = DropEnclosedDuplicates(level.contours); dropped > 0) {
        absl::StrAppend(&level.topology_note, level.topology_note.empty() ? "" : "; ", dropped,
                        " loop(s) the grid cut off an acute corner merged back");
      }
    }
    if (certify_) {
      if (!level.topology_note.empty()) {
        Certify(level, &level_stats);
      } else {
        Verify(level, &level_stats);
      }
    }
    projection_stats_.dropped_vertices += level_stats.dropped_vertices;
    projection_stats_.unresolved_breaks += level_stats.unresolved_breaks;
    for (Contour& contour : level.contours) {
      if (index > 0) contour.parent = FindParent(previous_outers_, previous_, contour.points[0]);
    }
    level.topology_unresolved = !level.topology_note.empty();
    previous_ = level.contours;
    previous_outers_ = IndexOuters(previous_);
    return level;
  }

  // Certify rebuilds a flagged kExact level's loops from exact evaluations
  // (internal/topology_refine.h; docs/design/certified_topology.md, "Level
  // topology") and clears its note, or appends why it could not. `stats`
  // are the level's projection counts, replaced by the certified loops' own.
  void Certify(OffsetLevel& level, ProjectionStats* stats) {
    internal::RefineResult refined = Refine(level.offset, grid_.h);
    ++certify_stats_.rebuilt;
    if (!refined.certified) {
      if (Nudge(level, refined.note, stats)) return;
      absl::StrAppend(&level.topology_note, "; not certified: ", refined.note);
      return;
    }
    Adopt(level, level.offset, std::move(refined), stats);
  }

  // Nudge handles a level the rebuild cannot certify because it lies
  // within the tolerance of a critical value of the distance (a pinch or a
  // peak: `note` says "below the tolerance"), which real parts often have
  // exactly (a gap of one tool diameter). Its loops are then taken from the
  // offset L - delta, delta = tolerance/2 (then tolerance/4), certified with
  // squares down to tolerance/8: every vertex within delta of the offset L,
  // as the tolerance allows, and on the side that cuts more ({phi >= L -
  // delta} holds {phi >= L}: a neck that closes at L is still passed
  // through, a peak just above L still gets its loop). The level's
  // contour_offset says which offset the contours lie on. False (nothing
  // changed) when the note is another reason or neither offset certifies.
  bool Nudge(OffsetLevel& level, const std::string& note, ProjectionStats* stats) {
    if (note.find("below the tolerance") == std::string::npos) return false;
    for (const double delta : {tolerance_ / 2.0, tolerance_ / 4.0}) {
      const double offset = level.offset - delta;
      if (!(offset > 0.0)) break;
      internal::RefineResult refined =
          Refine(offset, grid_.h, true, tolerance_ / 8.0, /*nudge=*/true);
      if (!refined.certified) {
        // Past the budget at tolerance/2, tolerance/4 (thinner necks) is
        // no cheaper.
        if (refined.note.find("below the tolerance") == std::string::npos) break;
        continue;
      }
      OffsetLevel nudged = level;
      nudged.topology_note.clear();
      Adopt(nudged, offset, std::move(refined), stats);
      if (!nudged.topology_note.empty()) continue;
      nudged.contour_offset = offset;
      ++certify_stats_.nudged;
      if (certify_stats_.nudged_example.empty()) {
        certify_stats_.nudged_example =
            absl::StrCat("offset ", level.offset, ", contours at ", offset, ": ", note);
      }
      level = std::move(nudged);
      return true;
    }
    return false;
  }

  // Verify checks a kExact level the grid found no doubt in against the
  // same exact rebuild (a loop can hide between grid nodes with no sign of
  // it on the grid: a peak of the distance just above the level). The
  // grid's contours are kept, bit for bit, when the certified loops are the
  // same loops (LoopsAgree) and the projection joined no pieces by chords;
  // otherwise the certified loops replace them. A level the rebuild cannot
  // certify is flagged, saying why.
  void Verify(OffsetLevel& level, ProjectionStats* stats) {
    // The crossings alone decide the loops; the level is traced between
    // them only when the certified loops replace the grid's.
    internal::RefineResult refined = Refine(level.offset, grid_.h, /*follow_level=*/false);
    ++certify_stats_.verified;
    if (!refined.certified) {
      if (Nudge(level, refined.note, stats)) return;
      level.topology_note =
          absl::StrCat("the grid saw no doubt, but not certified: ", refined.note);
      return;
    }
    // (Dropped vertices are not a defect: a grid vertex where two offsets
    // cross and neither reaches it is left out by design.)
    double stray = 0.0;
    const bool agree = LoopsAgree(level.contours, refined.loops, &stray);
    if (stats->unresolved_breaks == 0 && agree) {
      if (stray > 2.0 * tolerance_) {
        ++certify_stats_.stray_levels;
        certify_stats_.stray = std::max(certify_stats_.stray, stray);
      }
      return;
    }
    const bool other_loops = !agree;
    ++(other_loops ? certify_stats_.corrected : certify_stats_.rejoined);
    std::string& example =
        other_loops ? certify_stats_.corrected_example : certify_stats_.rejoined_example;
    if (example.empty()) {
      example = other_loops ? absl::StrCat("offset ", level.offset, ": ", level.contours.size(),
                                           " grid loop(s), ", refined.loops.size(), " certified")
                            : absl::StrCat("offset ", level.offset, ": ", stats->unresolved_breaks,
                                           " chord join(s)");
    }
    refined = Refine(level.offset, grid_.h);
    if (!refined.certified) {
      if (Nudge(level, refined.note, stats)) return;
      level.topology_note =
          absl::StrCat("the grid saw no doubt, but not certified: ", refined.note);
      return;
    }
    Adopt(level, level.offset, std::move(refined), stats);
  }

  // Refine runs the exact rebuild of level `offset` with leaves of side
  // `leaf`, tracing the level between crossings; without follow_level,
  // only the crossings, on leaves of any size the half-plane test allows
  // (the loops are the same; far fewer squares).
  internal::RefineResult Refine(double offset, double leaf, bool follow_level = true,
                                double min_cell = 0.0, bool nudge = false) {
    internal::RefineLimits limits;
    limits.min_cell = min_cell > 0.0 ? min_cell : tolerance_;
    limits.chord_tolerance = tolerance_;
    limits.follow_level = follow_level;
    if (!follow_level) limits.max_leaf = std::numeric_limits<double>::infinity();
    limits.max_cells = max_squares_;
    if (nudge) {
      // A nudged level has features about sqrt(tolerance·L) wide (the
      // necks a pinch opens): a smaller budget, so that a level that cannot
      // be certified either way costs a fraction of a second, not seconds.
      // Once a level has been certified, its cost sets the scale: a nudge
      // may take 64 times the most squares any level took (at least 2^15),
      // so that a ridge (a strip no budget certifies) in a small job fails
      // in milliseconds, not in the 1.6 s that 2^19 squares take.
      uint64_t cap = uint64_t{1} << 19;
      if (max_level_squares_ > 0) {
        cap = std::clamp<uint64_t>(64 * max_level_squares_, uint64_t{1} << 15, cap);
      }
      limits.max_cells = std::min<uint64_t>(limits.max_cells, cap);
      limits.max_measurements = uint64_t{1} << 24;
    }
    const Box box{grid_.origin, grid_.Position(grid_.width - 1, grid_.height - 1)};
    const Clock::time_point start = Clock::now();
    internal::RefineResult refined = internal::RefineLevel(boundary_, box, leaf, offset, limits);
    certify_stats_.seconds += SecondsSince(start);
    certify_stats_.squares += refined.cells;
    certify_stats_.measurements += refined.measurements;
    if (refined.certified) max_level_squares_ = std::max(max_level_squares_, refined.cells);
    return refined;
  }

  // LoopsAgree: the grid's contours and the certified loops are the same
  // loops: as many, and every point of certified loop i (a crossing, on the
  // level exactly) within `near` = max(2·tolerance, h/2) of contour m(i),
  // the same contour for all of i's points and a different one for each i.
  // A merged, split, missing or extra loop changes the count or breaks the
  // one-to-one pairing; two loops closer than 2·near make the test fail
  // (the certified loops are then used, which is always right). `stray`
  // gets the largest distance from a crossing to its contour: a contour the
  // projection left more than the tolerance off the offset (a piece
  // shorter than the grid spacing skipped) is reported, not rebuilt.
  bool LoopsAgree(const std::vector<Contour>& contours,
                  const std::vector<internal::RefinedLoop>& loops, double* stray = nullptr) const {
    if (contours.size() != loops.size()) return false;
    if (contours.empty()) return true;
    const Box& bounds = boundary_.bounds();
    const double scale = std::max({1.0, bounds.width(), bounds.height()});
    const double near = std::max(2.0 * tolerance_, 0.5 * grid_.h) + 1e-9 * scale;
    double farthest = 0.0;
    // Buckets of side `cell` > near: a segment within `near` of p has its
    // box in a bucket that the square [p - near, p + near] meets (one,
    // mostly; at most four).
    const double cell = std::max({grid_.h, 4.0 * near, scale / 4096.0});
    auto key = [&](int64_t x, int64_t y) {
      return static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(y);
    };
    auto bucket_of = [&](double v, double origin) {
      return static_cast<int64_t>(std::floor((v - origin) / cell));
    };
    const Vec2 origin = bounds.min;
    // Each contour's exact pieces (its lines and arcs; polylines piece by
    // piece), or its points' chords where it has no segments; `index`
    // lists (bucket, piece) for every bucket a piece's box meets, sorted.
    std::vector<Feature> pieces;
    std::vector<uint32_t> owner;
    for (uint32_t m = 0; m < contours.size(); ++m) {
      const size_t first = pieces.size();
      for (const Segment& segment : contours[m].segments) {
        if (const Line* line = std::get_if<Line>(&segment)) {
          Feature& f = pieces.emplace_back();
          f.kind = FeatureKind::kLine;
          f.a = line->start;
          f.b = line->end;
          continue;
        }
        std::vector<Feature> parts = Decompose(segment, 0);
        for (Feature& f : parts) pieces.push_back(std::move(f));
      }
      if (contours[m].segments.empty()) {
        const std::vector<Vec2>& pts = contours[m].points;
        for (size_t k = 0; k < pts.size(); ++k) {
          Feature line;
          line.kind = FeatureKind::kLine;
          line.a = pts[k];
          line.b = pts[(k + 1) % pts.size()];
          pieces.push_back(std::move(line));
        }
      }
      owner.resize(pieces.size(), m);
      for (size_t k = first; k < pieces.size(); ++k) {
        if (pieces[k].kind == FeatureKind::kBezier) return false;  // not produced for contours
      }
    }
    std::vector<std::pair<uint64_t, uint32_t>> index;
    for (uint32_t k = 0; k < pieces.size(); ++k) {
      const Feature& f = pieces[k];
      Box box;
      if (f.kind == FeatureKind::kLine) {
        box.Extend(f.a);
        box.Extend(f.b);
      } else {
        // The arc's own box: its ends and the circle's extreme points its
        // sweep passes.
        box.Extend(PointAt(f, 0.0));
        box.Extend(PointAt(f, 1.0));
        const double lo = std::min(f.start_angle, f.start_angle + f.sweep_angle);
        const double hi = std::max(f.start_angle, f.start_angle + f.sweep_angle);
        const double quarter = 0.5 * std::numbers::pi;
        for (double a = std::ceil(lo / quarter) * quarter; a <= hi && a - lo <= 8.0 * quarter;
             a += quarter) {
          box.Extend(f.center + Vec2{std::cos(a), std::sin(a)} * f.radius);
        }
      }
      const int64_t x0 = bucket_of(box.min.x, origin.x), x1 = bucket_of(box.max.x, origin.x);
      const int64_t y0 = bucket_of(box.min.y, origin.y), y1 = bucket_of(box.max.y, origin.y);
      // A piece's buckets: its box's (long lines are few on a level).
      if ((x1 - x0 + 1) * (y1 - y0 + 1) > (int64_t{1} << 22)) return false;
      for (int64_t y = y0; y <= y1; ++y) {
        for (int64_t x = x0; x <= x1; ++x) index.emplace_back(key(x, y), k);
      }
    }
    std::sort(index.begin(), index.end());
    std::vector<uint8_t> taken(contours.size(), 0);
    for (const internal::RefinedLoop& loop : loops) {
      int64_t match = -1;
      for (const Vec2 p : loop.points) {
        const int64_t bx0 = bucket_of(p.x - near, origin.x), bx1 = bucket_of(p.x + near, origin.x);
        const int64_t by0 = bucket_of(p.y - near, origin.y), by1 = bucket_of(p.y + near, origin.y);
        int64_t here = -1;
        double nearest = std::numeric_limits<double>::infinity();
        for (int64_t by = by0; by <= by1; ++by) {
          for (int64_t bx = bx0; bx <= bx1; ++bx) {
            const uint64_t b = key(bx, by);
            auto it = std::lower_bound(index.begin(), index.end(), std::make_pair(b, uint32_t{0}));
            for (; it != index.end() && it->first == b; ++it) {
              const double d = ClosestPoint(pieces[it->second], p).distance;
              if (d > near) continue;
              nearest = std::min(nearest, d);
              if (here >= 0 && here != owner[it->second]) return false;  // two loops that close
              here = owner[it->second];
            }
          }
        }
        if (here < 0 || (match >= 0 && here != match)) return false;
        match = here;
        farthest = std::max(farthest, nearest);
      }
      if (match < 0 || taken[match]) return false;
      taken[match] = 1;
    }
    if (stray != nullptr) *stray = farthest;
    return true;
  }

  // Adopt makes the certified loops of `offset` (the level's, or a nudged
  // one) the level's contours and clears its note: projected onto the exact
  // offset (lines and arcs) when that succeeds at leaf h or h/4; else the
  // refined polylines themselves.
  void Adopt(OffsetLevel& level, double offset, internal::RefineResult refined,
             ProjectionStats* stats) {
    const double refined_min_cell = offset == level.offset ? 0.0 : tolerance_ / 8.0;
    // Squares of side h give the projection points as dense as the grid's
    // at least. Where two consecutive points lie on pieces too far apart
    // for it to find the break between them (a chord join), or skip a piece
    // shorter than their spacing (a piece is then emitted off the offset,
    // which OnOffset catches), the rebuild is tried again with squares of
    // side h/4; failing that, the refined loops themselves are the contours
    // (polylines through exact points of the offset, chords within the
    // tolerance at their midpoints).
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (attempt == 1) {
        internal::RefineResult finer =
            Refine(offset, grid_.h / 4.0, true, refined_min_cell, refined_min_cell > 0.0);
        if (!finer.certified) break;  // keep the loops at h
        refined = std::move(finer);
      }
      std::vector<Contour> contours;
      ProjectionStats certified_stats;
      bool projected = true;
      for (const internal::RefinedLoop& loop : refined.loops) {
        Contour contour = projector_->ProjectPoints(loop.points, loop.features, loop.signed_area,
                                                    offset, &certified_stats);
        if (contour.points.size() < 3 || certified_stats.unresolved_breaks > 0 ||
            certified_stats.dropped_vertices > 0 || !OnOffset(contour, offset)) {
          projected = false;
          break;
        }
        contour.is_hole = loop.signed_area < 0.0;
        contours.push_back(std::move(contour));
      }
      if (projected) {
        level.contours = std::move(contours);
        level.topology_note.clear();
        *stats = certified_stats;
        return;
      }
    }
    std::vector<Contour> contours;
    for (internal::RefinedLoop& loop : refined.loops) {
      Contour contour;
      contour.is_hole = loop.signed_area < 0.0;
      contour.points = std::move(loop.points);
      Polyline polyline;
      polyline.points = contour.points;
      polyline.points.push_back(contour.points.front());
      contour.segments.push_back(std::move(polyline));
      if (contour.points.size() < 3 || !OnOffset(contour, offset)) {
        absl::StrAppend(&level.topology_note, level.topology_note.empty() ? "" : "; ",
                        "not certified: a certified loop has fewer than 3 points near (",
                        contour.points.empty() ? 0.0 : contour.points[0].x, ", ",
                        contour.points.empty() ? 0.0 : contour.points[0].y, ")");
        return;
      }
      contours.push_back(std::move(contour));
    }
    level.contours = std::move(contours);
    level.topology_note.clear();
    *stats = ProjectionStats{};
  }

  // OnOffset checks a projected contour against the exact distance: every
  // point within 1e-9·max(1, offset) of the offset, and every line and arc
  // on it at its midpoint and quarter points (they are pieces of the exact
  // offset, so to the same bound).
  bool OnOffset(const Contour& contour, double offset) const {
    const double bound = 1e-9 * std::max(1.0, offset);
    auto on = [&](Vec2 p) { return std::abs(boundary_.SignedDistance(p) - offset) <= bound; };
    for (Vec2 p : contour.points) {
      if (!on(p)) return false;
    }
    for (const Segment& segment : contour.segments) {
      if (std::holds_alternative<Polyline>(segment)) continue;
      for (double t : {0.25, 0.5, 0.75}) {
        const Interval domain = ParameterDomain(segment);
        if (!on(PointAt(segment, domain.begin + t * (domain.end - domain.begin)))) return false;
      }
    }
    return true;
  }

  const Grid grid_;
  const FastMarcher& marcher_;
  const Boundary& boundary_;
  double tolerance_;
  bool certify_ = false;
  uint64_t max_squares_ = 0;
  uint64_t max_level_squares_ = 0;  // the most squares a certified level took (Refine)
  std::optional<OffsetProjector> projector_;
  ProjectionStats projection_stats_;
  CertifyStats certify_stats_;
  ContourScratch contour_scratch_;
  TopologyScratch topology_scratch_;
  std::vector<Contour> previous_;
  OuterIndex previous_outers_;
  double seconds_ = 0.0;
};

using LevelThread = internal::LevelThread<LevelTrace, OffsetLevel>;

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

std::string DescribeGridChoice(const Box& bounds, const ToolpathOptions& options,
                               uint64_t max_nodes) {
  std::string out;
  if (options.grid_resolution > 0.0) {
    out = absl::StrCat("h = ", options.grid_resolution, " (requested)");
  } else {
    const double m = std::min(options.tool_radius, options.stepover);
    const double divisor = options.scheme == Scheme::kExact ? 4.0 : 16.0;
    const double h = ChooseGridResolution(bounds, options, max_nodes);
    out = absl::StrCat("h = ", h, " (chosen: min(R, S)/", divisor, " = ", m / divisor);
    if (h > m / divisor * (1.0 + 1e-12)) {
      absl::StrAppend(&out, ", coarsened to fit max_grid_nodes ", max_nodes);
    }
    absl::StrAppend(&out, ")");
  }
  if (options.scheme == Scheme::kExact && options.certify_topology) {
    absl::StrAppend(&out,
                    "; every level's loops decided from exact distances, squares down to the "
                    "tolerance ",
                    options.tolerance, " where in doubt, at most ", options.certify_max_squares,
                    " per level");
  } else {
    absl::StrAppend(&out, "; the grid decides the levels' loops, its doubts flagged");
  }
  return out;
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

  // Level L is final once every node within one diagonal of a node <= L is
  // Alive: marching to L + sqrt(2)·h (with 5% to spare) guarantees it, since
  // neighbouring values differ by at most sqrt(2)·h.
  const double margin = 1.05 * std::sqrt(2.0) * grid.h;
  // Cells near a level. A cell crossing level L has an edge from a node
  // a < L to a node b >= L, and unless one of them is a seed (which never
  // updates from a neighbour) b - a <= h·(1 + 1/16): if a became Alive
  // first it offered b at most h above its own value (the one-sided axis
  // update; for kExact the distance to a's own closest point), and b became
  // Alive first only if b < a + h/16 (the queue's bucket width, see
  // fast_marcher.cc). So both a and b are within `reach` = 1.125·h of L
  // (either alone would do): the Alive nodes with phi in [L - reach,
  // L + reach] and the positive seeds above L - window have a corner in
  // every crossing cell, and TraceContoursNear visits only their cells.
  // SeedExactBand's seeds hold exact distances, which differ by at most h
  // between neighbours, and a node marched from a band seed s gets at most
  // s + h (s is on the band's edge, which expands), or, marched from
  // elsewhere, at least its exact distance: the argument holds with them
  // too, so they are chosen within reach of L like the marched nodes. (When
  // it does not hold, TraceContoursNear says so and the whole grid is
  // traced.)
  // The grid border is the exception (the padding ring outside it is below
  // every level): when a border node is at or above L the whole grid is
  // traced. The nodes kept from one level to the next are those above
  // L - `window`, with room to spare below reach.
  const double reach = 1.125 * grid.h;
  const double window = 2.0 * grid.h;

  // A large job's per-level scratch (tracer, projector, topology check,
  // node lists) comes from huge pages, a smaller job's from the heap: see
  // internal/job_memory.h for why and where the line is. The marching
  // thread and the level builder each have their own (an arena is not
  // thread-safe).
  const bool large = grid.node_count() >= internal::kJobMemoryNodes;
  internal::JobMemory march_memory, builder_memory;
  std::pmr::memory_resource* const march_scratch =
      large ? march_memory.resource() : std::pmr::get_default_resource();
  std::pmr::memory_resource* const builder_scratch =
      large ? builder_memory.resource() : std::pmr::get_default_resource();

  const Clock::time_point init_start = Clock::now();
  FastMarcher marcher(grid, options.scheme, boundary.features());
  // The positive seeds that may be near a level (phi >= R - window), for
  // finding the cells of levels near the boundary.
  std::vector<uint32_t> positive_seeds;
  double largest_seed = 0.0;
  // kExact seeds a band as wide as the first level needs (SeedExactBand), so
  // that level is final before the march starts; the paper's narrow band
  // otherwise, and for the grid schemes, whose accuracy is the paper's.
  ExactBand band;
  if (options.scheme == Scheme::kExact) {
    band = SeedExactBand(boundary, options.tool_radius + margin + grid.h,
                         options.tool_radius - window, marcher);
  }
  if (band.seeded) {
    positive_seeds = std::move(band.near);
    largest_seed = band.largest;
    summary.initialized_nodes = band.nodes;
  } else {
    std::vector<InitialNode> initial =
        InitializeNearBoundary(boundary, grid, options.boundary_sample_ratio);
    for (const InitialNode& n : initial) {
      marcher.Seed(n.node, n.value, n.feature, n.t);
      if (n.value > 0.0) {
        positive_seeds.push_back(n.node);
        largest_seed = std::max(largest_seed, n.value);
      }
    }
    summary.initialized_nodes = initial.size();
  }
  summary.initialize_seconds = SecondsSince(init_start);

  LevelBuilder builder(boundary, options, marcher, builder_scratch);
  // From options.level_thread_nodes up, levels are built on a second thread
  // while this one marches on (LevelThread); without a thread to be had,
  // here. Either way the same levels come out: a level's nodes are chosen
  // here from final values, and the builder reads only final values.
  std::optional<LevelThread> level_thread;
  if (grid.node_count() >= options.level_thread_nodes) {
    try {
      level_thread.emplace([&builder](const LevelTrace& trace) { return builder.Near(trace); });
    } catch (const std::system_error&) {
      // Built here, level by level.
    }
  }

  const NodeView<double> values = marcher.values();
  std::vector<uint32_t> alive_log;
  std::pmr::vector<uint32_t> near_nodes(march_scratch);
  std::vector<std::pmr::vector<uint32_t>> spare_node_lists;  // back from the builder
  double sink_seconds = 0.0;
  bool sink_stopped = false;
  auto emit = [&](OffsetLevel&& level) {
    const Clock::time_point start = Clock::now();
    ++summary.level_count;
    const bool go_on = sink(std::move(level));
    sink_seconds += SecondsSince(start);
    if (!go_on) sink_stopped = true;
    return go_on;
  };
  // BuildHere builds `trace` on this thread (the builder must be idle).
  auto build_here = [&](LevelTrace& trace) {
    std::optional<OffsetLevel> level;
    if (!trace.whole_grid) level = builder.Near(trace);
    if (!level) {
      marcher.MarkOutside();
      level = builder.WholeGrid(trace.index, trace.offset);
    }
    spare_node_lists.push_back(std::move(trace.nodes));
    return emit(std::move(*level));
  };
  // The level the thread could not trace, until the march pauses.
  std::optional<LevelThread::Finished> stalled;
  // Deliver hands the levels the thread has finished to the sink, in order;
  // one it could not trace is traced whole here when the march is paused
  // (`paused`), else kept for the next call. False once the sink said stop.
  auto deliver = [&](bool paused) {
    if (!level_thread) return true;
    while (true) {
      if (stalled) {
        if (!paused) return true;
        const bool go_on = build_here(stalled->job);
        stalled.reset();
        level_thread->Resume();
        if (!go_on) return false;
      }
      std::vector<LevelThread::Finished> finished = level_thread->TakeFinished();
      if (finished.empty()) return true;
      for (LevelThread::Finished& f : finished) {
        if (!f.level) {
          stalled = std::move(f);  // the last: the thread waits after it
          break;
        }
        spare_node_lists.push_back(std::move(f.job.nodes));
        if (!emit(std::move(*f.level))) return false;
      }
      if (!stalled) return true;
    }
  };
  // DrainThread waits for every level handed to the thread, and delivers it.
  auto drain_thread = [&]() {
    while (level_thread) {
      if (!deliver(true)) return false;  // first: a stalled level holds the thread
      if (level_thread->outstanding() == 0) return true;
      level_thread->WaitForFinished();
    }
    return true;
  };
  // Polled while marching: levels finished meanwhile go out at once.
  const StopRequested poll = [&]() { return !deliver(false) || (stop && stop()); };
  const StopRequested& march_stop = level_thread ? poll : stop;
  // HandOn gives a collected level to the thread, or builds a whole-grid
  // one here once every earlier level is out. False once the sink said stop.
  auto hand_on = [&](LevelTrace&& trace) {
    if (!trace.whole_grid) {
      level_thread->Submit(std::move(trace));
      return true;
    }
    return drain_thread() && build_here(trace);
  };
  // Levels collected whose nodes the march has not yet passed (LevelTrace::
  // ready), in order.
  std::deque<LevelTrace> waiting;

  auto cancelled = [&]() -> absl::StatusOr<ToolpathSummary> {
    if (sink_stopped) return absl::CancelledError("stopped by the level sink");
    return absl::CancelledError("stopped while marching");
  };
  double collect_seconds = 0.0;  // choosing each level's nodes, here
  uint32_t k = 0;
  while (options.max_levels == 0 || k < options.max_levels) {
    const double offset = options.tool_radius + k * options.stepover;
    // March to the level, handing on the waiting levels the march passes on
    // the way.
    while (true) {
      const double target =
          waiting.empty() ? offset + margin : std::min(offset + margin, waiting.front().ready);
      const Clock::time_point march_start = Clock::now();
      const double sink_before = sink_seconds;
      marcher.LogAliveFrom(&alive_log, offset - window);
      const bool marched = marcher.MarchUntil(target, march_stop);
      marcher.LogAliveFrom(nullptr, 0.0);
      summary.march_seconds += SecondsSince(march_start) - (sink_seconds - sink_before);
      if (!marched || sink_stopped || (stop && stop()) || !deliver(true)) return cancelled();
      while (!waiting.empty() && (waiting.front().ready <= target || marcher.done())) {
        LevelTrace trace = std::move(waiting.front());
        waiting.pop_front();
        if (!hand_on(std::move(trace))) return cancelled();
      }
      if (!(target < offset + margin)) break;
    }
    if (marcher.done() && !(marcher.max_value() > offset)) break;  // no node beyond the level

    const Clock::time_point collect_start = Clock::now();
    LevelTrace trace;
    trace.index = k;
    trace.offset = offset;
    if (!spare_node_lists.empty()) {
      trace.nodes = std::move(spare_node_lists.back());
      spare_node_lists.pop_back();
    } else {
      trace.nodes = std::pmr::vector<uint32_t>(march_scratch);
    }
    trace.nodes.clear();
    std::erase_if(near_nodes, [&](uint32_t n) { return values[n] < offset - window; });
    near_nodes.insert(near_nodes.end(), alive_log.begin(), alive_log.end());
    alive_log.clear();
    trace.whole_grid = BorderReaches(marcher, offset);
    size_t seed_nodes = 0;  // trace.nodes begins with the seeds
    double largest_marched = -std::numeric_limits<double>::infinity();
    if (!trace.whole_grid) {
      if (offset - window <= largest_seed) {
        for (uint32_t n : positive_seeds) {
          const double v = values[n];
          if (band.seeded ? std::abs(v - offset) <= reach : v >= offset - window) {
            trace.nodes.push_back(n);
          }
        }
        seed_nodes = trace.nodes.size();
      }
      for (uint32_t n : near_nodes) {
        const double v = values[n];
        if (std::abs(v - offset) <= reach) {
          trace.nodes.push_back(n);
          largest_marched = std::max(largest_marched, v);
        }
      }
    }
    ++k;
    // The first level is built here, before the march goes on: it streams as
    // early as it can (for kExact it is final before the march starts).
    if (!level_thread || trace.index == 0) {
      collect_seconds += SecondsSince(collect_start);
      if (!build_here(trace)) return cancelled();
      continue;
    }
    // The limit past which the thread may read the level (LevelTrace::
    // ready). A node made Alive by the march at v has had every neighbour
    // offered a value <= v + 2h (kAxis reaches a diagonal neighbour through
    // an axis one, v + h each; the other schemes offer at most v + sqrt(2)·h),
    // so its neighbours are Alive once the march passes v + 2h. Seeds need
    // not have expanded: their neighbours are read.
    trace.ready =
        trace.whole_grid
            ? -std::numeric_limits<double>::infinity()
            : std::max(NeighbourhoodMax(grid, values, std::span(trace.nodes).first(seed_nodes)),
                       largest_marched + 2.125 * grid.h);
    collect_seconds += SecondsSince(collect_start);
    if (waiting.empty() && (trace.ready <= offset + margin || marcher.done())) {
      if (!hand_on(std::move(trace))) return cancelled();
    } else {
      waiting.push_back(std::move(trace));
    }
  }
  // No level left to collect: the thread's levels, then the waiting ones,
  // here (the march stops where the levels did).
  if (!drain_thread()) return cancelled();
  for (LevelTrace& trace : waiting) {
    if (!build_here(trace)) return cancelled();
  }
  level_thread.reset();
  summary.contour_seconds = builder.seconds() + collect_seconds;
  const ProjectionStats& projection_stats = builder.projection_stats();
  summary.marched_nodes = marcher.marched_count();
  summary.max_distance = marcher.max_value();
  if (projection_stats.dropped_vertices > 0 || projection_stats.unresolved_breaks > 0) {
    summary.warnings.push_back(
        absl::StrCat("exact projection: ", projection_stats.unresolved_breaks,
                     " transitions between offset pieces were joined by straight chords (",
                     projection_stats.dropped_vertices, " grid vertices had no exact projection)"));
  }
  if (marcher.done()) {
    // phi is 1-Lipschitz: between nodes it can exceed the largest node value
    // by at most h/sqrt(2), so a level in that band may hold a loop smaller
    // than a cell that the grid cannot see. kExact with certify_topology
    // decides it from exact distances (LevelBuilder::Beyond); otherwise, or
    // when that cannot tell, a warning says so.
    const double top = marcher.max_value() + grid.h / std::sqrt(2.0);
    const bool exact = options.scheme == Scheme::kExact && options.certify_topology;
    for (uint32_t extra = 0; extra < 64; ++extra) {
      const double next = options.tool_radius + summary.level_count * options.stepover;
      if (!(options.max_levels == 0 || summary.level_count < options.max_levels) || !(next < top)) {
        break;
      }
      std::string note;
      std::optional<OffsetLevel> level;
      if (exact) level = builder.Beyond(summary.level_count, next, &note);
      if (level) {
        if (!emit(std::move(*level))) return cancelled();
        continue;
      }
      if (!exact || !note.empty()) {
        summary.warnings.push_back(
            absl::StrCat("a level at offset ", next,
                         " may hold a loop smaller than the grid (largest node distance ",
                         marcher.max_value(), ", h = ", grid.h, ")", note.empty() ? "" : ": ", note,
                         exact ? "" : "; a finer grid_resolution would tell"));
      }
      break;
    }
  }
  const CertifyStats& certify = builder.certify_stats();
  if (certify.corrected > 0) {
    summary.warnings.push_back(absl::StrCat(
        "exact topology: the grid had other loops than the exact offset on ", certify.corrected,
        " of the ", certify.verified, " levels it saw no doubt in (first: ",
        certify.corrected_example, "); those levels are the certified loops"));
  }
  if (certify.stray_levels > 0) {
    summary.warnings.push_back(absl::StrCat(
        "exact projection: on ", certify.stray_levels,
        " levels (loops certified) a contour strays up to ", certify.stray,
        " from the exact offset, where it skipped a piece shorter than the grid spacing h = ",
        grid.h, "; a finer grid_resolution brings it within the tolerance"));
  }
  if (certify.nudged > 0) {
    summary.warnings.push_back(absl::StrCat(
        "exact topology: ", certify.nudged,
        " levels lie within the tolerance of a pinch or peak of the distance, where no loops can "
        "be certified; their contours are the certified loops of an offset at most half the "
        "tolerance below (OffsetLevel.contour_offset; first: ",
        certify.nudged_example, ")"));
  }
  if (certify.rejoined > 0) {
    summary.warnings.push_back(absl::StrCat(
        "exact topology: ", certify.rejoined,
        " levels had the right loops but their projection joined pieces by chords (first: ",
        certify.rejoined_example, "); those levels are the certified loops, without chords"));
  }
  summary.certified_levels = certify.rebuilt + certify.verified;
  summary.certify_squares = certify.squares;
  summary.certify_distances = certify.measurements;
  summary.certify_seconds = certify.seconds;
  if (summary.level_count == 0) {
    summary.warnings.push_back(absl::StrCat(
        "the tool (radius ", options.tool_radius,
        ") does not fit anywhere in the pocket: the largest distance from the boundary is ",
        marcher.max_value()));
  }
  return summary;
}

}  // namespace pocketing
