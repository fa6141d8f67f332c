// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/loop_assembly.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <unordered_map>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/internal/curves.h"
#include "core/geometry.h"
#include "server/convert.h"

namespace pocketing::client::internal {
namespace {

constexpr size_t kNone = std::numeric_limits<size_t>::max();
// A gap up to kHintFactor times the tolerance gets a `--tolerance` hint:
// wider gaps are most likely meant (a stroke that really ends there).
constexpr int kHintFactor = 10;
// Warnings of one kind beyond this many are summed up in one line, so that a
// drawing with thousands of hatch lines stays readable.
constexpr size_t kMaxWarningsPerKind = 50;
// An error lists at most this many strays.
constexpr size_t kMaxListedInError = 10;
// Pieces listed by name in one open-chain or branch message.
constexpr size_t kMaxNamedPieces = 6;
// At most this many rotations are tried when pairing the ends of one cluster
// (each costs O(ends)); a cluster with more ends uses the first ones.
constexpr size_t kMaxPairingRotations = 64;
// A closed piece is compared with at most this many others as a possible
// duplicate (those whose boxes start within 2 tolerances in x).
constexpr size_t kMaxDuplicateCandidates = 64;

std::string FormatPoint(Vec2 p) { return absl::StrFormat("(%.6g, %.6g)", p.x, p.y); }

// SuggestedTolerance returns a round value (two significant digits, rounded
// up) that is safely above `gap`, so that ends `gap` apart meet with it.
double SuggestedTolerance(double gap) {
  const double unit = std::pow(10.0, std::floor(std::log10(gap)) - 1.0);
  double suggested = std::ceil(gap / unit) * unit;
  // The gap is recomputed when joining: keep a margin above rounding.
  if (suggested < gap * (1.0 + 1e-6)) suggested += unit;
  return suggested;
}

// DisjointSets is union-find.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  size_t Find(size_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Union(size_t a, size_t b) { parent_[Find(a)] = Find(b); }

 private:
  std::vector<size_t> parent_;
};

struct CellKey {
  int64_t x, y;
  bool operator==(const CellKey&) const = default;
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    // Unsigned arithmetic: wraps instead of overflowing for far cells.
    return static_cast<size_t>(static_cast<uint64_t>(k.x) * 73856093u ^
                               static_cast<uint64_t>(k.y) * 19349663u);
  }
};

// PointGrid is a hash grid of points with square cells `cell` wide: points
// within `reach`·cell of p lie in the (2·reach + 1)^2 cells around p's.
class PointGrid {
 public:
  explicit PointGrid(double cell) : cell_(cell) {}
  void Add(size_t id, Vec2 p) { cells_[CellOf(p)].push_back(id); }
  template <typename F>
  void ForEachNear(Vec2 p, int64_t reach, F&& f) const {
    const CellKey c = CellOf(p);
    for (int64_t dx = -reach; dx <= reach; ++dx) {
      for (int64_t dy = -reach; dy <= reach; ++dy) {
        auto it = cells_.find({c.x + dx, c.y + dy});
        if (it == cells_.end()) continue;
        for (size_t id : it->second) f(id);
      }
    }
  }

 private:
  CellKey CellOf(Vec2 p) const {
    // Clamped so that huge coordinates (or a tiny tolerance) cannot overflow;
    // far points then share cells, which costs time, never correctness.
    auto index = [this](double v) {
      return static_cast<int64_t>(std::clamp(std::floor(v / cell_), -1e15, 1e15));
    };
    return {index(p.x), index(p.y)};
  }
  double cell_;
  std::unordered_map<CellKey, std::vector<size_t>, CellHash> cells_;
};

double PointSegmentDistance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double len2 = SquaredNorm(d);
  const double t = len2 > 0.0 ? std::clamp(Dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  return Distance(p, a + d * t);
}

// WithinOf reports whether every point of `points` lies within `distance` of
// the polyline (closed: also its last-to-first edge).
bool WithinOf(const std::vector<Vec2>& points, const std::vector<Vec2>& polyline, bool closed,
              double distance) {
  for (Vec2 p : points) {
    bool near = polyline.size() == 1 && Distance(p, polyline[0]) <= distance;
    for (size_t i = 0; !near && i + 1 < polyline.size(); ++i) {
      near = PointSegmentDistance(p, polyline[i], polyline[i + 1]) <= distance;
    }
    if (!near && closed && polyline.size() > 2) {
      near = PointSegmentDistance(p, polyline.back(), polyline.front()) <= distance;
    }
    if (!near) return false;
  }
  return true;
}

// Flattened returns the piece's points (its start, then every segment's
// flattening): a polyline within `chord_tolerance` of the curves, with every
// point on them.
std::vector<Vec2> Flattened(const Piece& piece, double chord_tolerance) {
  std::vector<Vec2> points = {StartPoint(piece.segments.front())};
  for (const v1::Segment& s : piece.segments) AppendFlattened(s, chord_tolerance, &points);
  return points;
}

// Stray is a description of what was skipped, keyed by its first piece so
// that messages come in file order.
struct Stray {
  size_t first_piece = 0;
  std::string text;
};

// BuiltLoop is a closed loop: its segments, the piece each came from, a name
// for messages and its fill group.
struct BuiltLoop {
  v1::Loop loop;
  std::vector<size_t> piece_of_segment;
  std::string name;
  uint32_t group = 0;
};

// Assembler holds the state of one AssemblePockets call. End 2i is piece
// i's start, 2i + 1 its end; clusters are sets of ends that meet.
class Assembler {
 public:
  Assembler(const std::vector<Piece>& pieces, const AssemblyOptions& options)
      : pieces_(pieces),
        options_(options),
        tol_(options.tolerance),
        ends_(2 * pieces.size()),
        alive_(pieces.size(), true),
        reason_(pieces.size(), Reason::kAlive) {}

  absl::StatusOr<AssembledDrawing> Run();

 private:
  enum class Reason { kAlive, kInvalid, kDuplicate, kOpen, kBranch };

  void Remove(size_t piece, Reason reason) {
    alive_[piece] = false;
    reason_[piece] = reason;
  }
  std::string EndName(size_t e) const {
    return absl::StrCat(e % 2 == 0 ? "the start " : "the end ", FormatPoint(ends_[e]), " of ",
                        pieces_[e / 2].source);
  }

  void CheckPieces();
  void BuildClusters();
  void RemoveDuplicates();
  bool SameCurve(size_t a, size_t b, bool closed);
  const std::vector<Vec2>& FinePoints(size_t piece);
  void PruneAndSplitBranches();
  void Prune();
  void DescribeOpenChains();
  Vec2 LeavingDirection(size_t e) const;
  size_t ChainReturn(size_t e, size_t cluster) const;
  void PairEnds();
  void BuildLoops();
  void CheckLoops();
  absl::StatusOr<AssembledDrawing> Resolve();
  void EmitWarnings(const std::vector<Stray>& strays, const std::string& prefix,
                    const std::string& summary_kind);

  const std::vector<Piece>& pieces_;
  const AssemblyOptions& options_;
  const double tol_;
  std::vector<Vec2> ends_;
  std::vector<bool> alive_;
  std::vector<Reason> reason_;
  // cluster_[e] is end e's cluster (kNone for removed pieces); members_[c]
  // the ends of cluster c when the clusters were built, live_[c] how many of
  // them still belong to alive pieces.
  std::vector<size_t> cluster_;
  std::vector<std::vector<size_t>> members_;
  std::vector<size_t> live_;
  std::optional<PointGrid> grid_;
  std::vector<std::optional<std::vector<Vec2>>> fine_points_;
  std::vector<size_t> partner_;
  std::vector<BuiltLoop> loops_;
  std::vector<bool> loop_alive_;
  // What was skipped: pieces found invalid or ambiguous (branches), open
  // chains, unusable loops.
  std::vector<Stray> strays_;
  std::vector<Stray> duplicates_;  // keyed by the copy
  std::vector<std::string> warnings_;
};

void Assembler::CheckPieces() {
  for (size_t i = 0; i < pieces_.size(); ++i) {
    const Piece& p = pieces_[i];
    if (p.segments.empty()) {
      Remove(i, Reason::kInvalid);
      strays_.push_back({i, absl::StrCat(p.source, ": no curve")});
      continue;
    }
    ends_[2 * i] = StartPoint(p.segments.front());
    ends_[2 * i + 1] = EndPoint(p.segments.back());
    if (!IsFinite(ends_[2 * i]) || !IsFinite(ends_[2 * i + 1])) {
      Remove(i, Reason::kInvalid);
      strays_.push_back({i, absl::StrCat(p.source, ": an end is not a finite point")});
    }
  }
}

// BuildClusters groups the alive pieces' ends that meet: union-find over the
// pairs within the tolerance, found through a grid of cell size `tol_`.
void Assembler::BuildClusters() {
  const size_t end_count = ends_.size();
  grid_.emplace(tol_);
  for (size_t e = 0; e < end_count; ++e) {
    if (alive_[e / 2]) grid_->Add(e, ends_[e]);
  }
  DisjointSets sets(end_count);
  for (size_t e = 0; e < end_count; ++e) {
    if (!alive_[e / 2]) continue;
    grid_->ForEachNear(ends_[e], 1, [&](size_t other) {
      if (other > e && Distance(ends_[e], ends_[other]) <= tol_) sets.Union(e, other);
    });
  }
  cluster_.assign(end_count, kNone);
  members_.clear();
  std::unordered_map<size_t, size_t> id_of_root;
  for (size_t e = 0; e < end_count; ++e) {
    if (!alive_[e / 2]) continue;
    auto [it, inserted] = id_of_root.emplace(sets.Find(e), members_.size());
    if (inserted) members_.emplace_back();
    cluster_[e] = it->second;
    members_[it->second].push_back(e);
  }
  live_.resize(members_.size());
  for (size_t c = 0; c < members_.size(); ++c) live_[c] = members_[c].size();
}

const std::vector<Vec2>& Assembler::FinePoints(size_t piece) {
  if (fine_points_.empty()) fine_points_.resize(pieces_.size());
  if (!fine_points_[piece]) fine_points_[piece] = Flattened(pieces_[piece], 0.25 * tol_);
  return *fine_points_[piece];
}

// SameCurve reports whether pieces a and b are the same curve within the
// tolerance: every point of one's coarse flattening (points on the curve)
// lies within the tolerance (plus the fine flattening's tol/4) of the other's
// fine flattening, both ways, and their boxes agree.
bool Assembler::SameCurve(size_t a, size_t b, bool closed) {
  const std::vector<Vec2>& fine_a = FinePoints(a);
  const std::vector<Vec2>& fine_b = FinePoints(b);
  const Box box_a = PolygonBox(fine_a), box_b = PolygonBox(fine_b);
  if (!(box_a.Inflated(2 * tol_).Contains(box_b.min) &&
        box_a.Inflated(2 * tol_).Contains(box_b.max) &&
        box_b.Inflated(2 * tol_).Contains(box_a.min) &&
        box_b.Inflated(2 * tol_).Contains(box_a.max))) {
    return false;
  }
  const double size = Distance(box_a.min, box_a.max);
  const double coarse = std::max(tol_, 0.02 * size);
  return WithinOf(Flattened(pieces_[a], coarse), fine_b, closed, 1.25 * tol_) &&
         WithinOf(Flattened(pieces_[b], coarse), fine_a, closed, 1.25 * tol_);
}

// RemoveDuplicates keeps the first of pieces that are the same curve. Open
// candidates join the same two clusters; closed ones (both ends in one
// cluster, from any start) have boxes starting within 2 tolerances.
void Assembler::RemoveDuplicates() {
  std::map<std::pair<size_t, size_t>, std::vector<size_t>> open_by_clusters;
  std::vector<std::pair<double, size_t>> closed;  // (box min x, piece)
  for (size_t i = 0; i < pieces_.size(); ++i) {
    if (!alive_[i]) continue;
    const size_t a = cluster_[2 * i], b = cluster_[2 * i + 1];
    if (a == b) {
      closed.emplace_back(PolygonBox(FinePoints(i)).min.x, i);
    } else {
      open_by_clusters[{std::min(a, b), std::max(a, b)}].push_back(i);
    }
  }
  auto record = [this](size_t kept, size_t copy) {
    Remove(copy, Reason::kDuplicate);
    duplicates_.push_back({copy, absl::StrCat(pieces_[copy].source, " is ", pieces_[kept].source,
                                              " drawn again (the same curve within the tolerance ",
                                              absl::StrFormat("%g", tol_), "): used once")});
  };
  for (auto& [key, candidates] : open_by_clusters) {
    for (size_t x = 0; x < candidates.size(); ++x) {
      if (!alive_[candidates[x]]) continue;
      for (size_t y = x + 1; y < candidates.size() && y <= x + kMaxDuplicateCandidates; ++y) {
        if (alive_[candidates[y]] && SameCurve(candidates[x], candidates[y], false)) {
          record(candidates[x], candidates[y]);
        }
      }
    }
  }
  std::sort(closed.begin(), closed.end());
  for (size_t x = 0; x < closed.size(); ++x) {
    if (!alive_[closed[x].second]) continue;
    for (size_t y = x + 1; y < closed.size() && y <= x + kMaxDuplicateCandidates &&
                           closed[y].first - closed[x].first <= 2 * tol_;
         ++y) {
      const size_t kept = std::min(closed[x].second, closed[y].second);
      const size_t copy = std::max(closed[x].second, closed[y].second);
      if (alive_[closed[y].second] && SameCurve(kept, copy, true)) {
        record(kept, copy);
        if (copy == closed[x].second) break;
      }
    }
  }
  fine_points_.clear();
}

// Prune removes pieces with a free end (an end alone in its cluster) until
// none is left. Each removal lowers the count of at most two clusters, so
// this ends after at most pieces_.size() removals.
void Assembler::Prune() {
  std::vector<size_t> queue;
  for (size_t c = 0; c < members_.size(); ++c) {
    if (live_[c] == 1) queue.push_back(c);
  }
  while (!queue.empty()) {
    const size_t c = queue.back();
    queue.pop_back();
    if (live_[c] != 1) continue;
    size_t free_end = kNone;
    for (size_t e : members_[c]) {
      if (alive_[e / 2]) free_end = e;
    }
    if (free_end == kNone) continue;
    Remove(free_end / 2, Reason::kOpen);
    --live_[c];
    const size_t other = cluster_[free_end ^ 1];
    --live_[other];
    if (live_[other] == 1) queue.push_back(other);
  }
}

// PruneAndSplitBranches prunes, then removes every piece ending at one
// cluster with an odd count of ends (3, 5, ...: which of them join is
// ambiguous), and repeats until every cluster holds an even count. One
// cluster per round, because pruning after it can make another even. Each
// round removes a piece, so there are at most pieces_.size() rounds.
void Assembler::PruneAndSplitBranches() {
  for (size_t round = 0; round <= pieces_.size(); ++round) {
    Prune();
    size_t c = 0;
    // Every cluster with one end left was pruned: odd means 3 or more.
    while (c < members_.size() && live_[c] % 2 == 0) ++c;
    if (c == members_.size()) return;
    std::vector<size_t> involved;
    for (size_t e : members_[c]) {
      // members_ is in end order, so a closed piece's two ends are adjacent.
      if (alive_[e / 2] && (involved.empty() || involved.back() != e / 2)) {
        involved.push_back(e / 2);
      }
    }
    std::vector<std::string> names;
    for (size_t k = 0; k < involved.size() && k < kMaxNamedPieces; ++k) {
      names.push_back(pieces_[involved[k]].source);
    }
    if (involved.size() > kMaxNamedPieces) {
      names.push_back(absl::StrCat(involved.size() - kMaxNamedPieces, " more"));
    }
    strays_.push_back({involved.front(), absl::StrCat("branch: ", live_[c], " ends meet at ",
                                                      FormatPoint(ends_[members_[c].front()]),
                                                      ", so which of them join is ambiguous: ",
                                                      absl::StrJoin(names, "; "))});
    for (size_t piece : involved) {
      Remove(piece, Reason::kBranch);
      --live_[cluster_[2 * piece]];
      --live_[cluster_[2 * piece + 1]];
    }
  }
}

// DescribeOpenChains describes the pruned pieces as chains: pruned pieces
// meeting at a cluster no alive piece ends at are one chain.
void Assembler::DescribeOpenChains() {
  const size_t n = pieces_.size();
  DisjointSets chains(n);
  for (size_t c = 0; c < members_.size(); ++c) {
    if (live_[c] != 0) continue;
    size_t first = kNone;
    for (size_t e : members_[c]) {
      if (reason_[e / 2] != Reason::kOpen) continue;
      if (first == kNone) first = e / 2;
      chains.Union(e / 2, first);
    }
  }
  std::map<size_t, std::vector<size_t>> pieces_of;  // root -> pieces, in file order
  for (size_t i = 0; i < n; ++i) {
    if (reason_[i] == Reason::kOpen) pieces_of[chains.Find(i)].push_back(i);
  }
  std::set<std::pair<size_t, size_t>> hinted;  // (end, end) pairs already hinted
  for (const auto& [root, members] : pieces_of) {
    const size_t root_id = root;
    // Open ends: no other end of the chain and no alive end in the cluster.
    std::vector<size_t> open_ends;
    std::vector<size_t> touches;  // clusters where alive pieces end
    for (size_t piece : members) {
      for (size_t e : {2 * piece, 2 * piece + 1}) {
        const size_t c = cluster_[e];
        if (live_[c] > 0) {
          if (std::find(touches.begin(), touches.end(), c) == touches.end()) touches.push_back(c);
          continue;
        }
        bool alone = true;
        for (size_t other : members_[c]) {
          alone = alone && (other == e || reason_[other / 2] != Reason::kOpen ||
                            chains.Find(other / 2) != root_id);
        }
        if (alone) open_ends.push_back(e);
      }
    }
    std::string text;
    if (members.size() == 1) {
      text = absl::StrCat("open chain: ", pieces_[members[0]].source, " from ",
                          FormatPoint(ends_[2 * members[0]]), " to ",
                          FormatPoint(ends_[2 * members[0] + 1]));
    } else {
      std::vector<std::string> names;
      for (size_t k = 0; k < members.size() && k < kMaxNamedPieces; ++k) {
        names.push_back(pieces_[members[k]].source);
      }
      if (members.size() > kMaxNamedPieces) {
        names.push_back(absl::StrCat(members.size() - kMaxNamedPieces, " more"));
      }
      std::vector<std::string> points;
      for (size_t e : open_ends) points.push_back(FormatPoint(ends_[e]));
      text = absl::StrCat("open chain of ", members.size(), " pieces (", absl::StrJoin(names, ", "),
                          ")");
      if (!points.empty())
        absl::StrAppend(&text, " with open ends at ", absl::StrJoin(points, " and "));
    }
    if (!touches.empty()) {
      std::vector<std::string> points;
      for (size_t c : touches) points.push_back(FormatPoint(ends_[members_[c].front()]));
      absl::StrAppend(&text, "; it touches other pieces at ", absl::StrJoin(points, ", "));
    }
    // Gap hints: the nearest end in another cluster within kHintFactor
    // tolerances (every end within one tolerance is in the same cluster).
    bool hint_given = false;
    for (size_t e : open_ends) {
      size_t nearest = kNone;
      double best = kHintFactor * tol_;
      grid_->ForEachNear(ends_[e], kHintFactor, [&](size_t other) {
        if (cluster_[other] == cluster_[e]) return;
        const double d = Distance(ends_[e], ends_[other]);
        if (d <= best) best = d, nearest = other;
      });
      if (nearest == kNone) continue;
      const std::pair<size_t, size_t> pair{std::min(e, nearest), std::max(e, nearest)};
      if (!hinted.insert(pair).second) continue;
      absl::StrAppend(&text, "; ", EndName(e), " and ", EndName(nearest), " are ",
                      absl::StrFormat("%.3g", best), " apart, more than the tolerance ",
                      absl::StrFormat("%g", tol_), ": --tolerance ",
                      absl::StrFormat("%g", SuggestedTolerance(best)), " would join them");
      hint_given = true;
    }
    // A chain with two open ends and no hint is a loop broken by a wider gap
    // (or a stroke): say how wide, which locates the break. Not for a lone
    // single-segment piece, whose ends are just its length apart.
    const bool several_segments =
        members.size() > 1 || pieces_[members.front()].segments.size() > 1;
    if (!hint_given && open_ends.size() == 2 && several_segments) {
      absl::StrAppend(&text, "; ", EndName(open_ends[0]), " is ",
                      absl::StrFormat("%.3g", Distance(ends_[open_ends[0]], ends_[open_ends[1]])),
                      " away from ", EndName(open_ends[1]));
    }
    strays_.push_back({members.front(), std::move(text)});
  }
}

// LeavingDirection returns the direction in which end e's piece leaves the
// end point: the first chord of its flattening (within tol/4), which also
// orders curves leaving along the same tangent by their curvature.
Vec2 Assembler::LeavingDirection(size_t e) const {
  const Piece& piece = pieces_[e / 2];
  const Vec2 origin = ends_[e];
  const size_t count = piece.segments.size();
  for (size_t k = 0; k < count; ++k) {
    const v1::Segment s = e % 2 == 0 ? piece.segments[k] : Reversed(piece.segments[count - 1 - k]);
    std::vector<Vec2> points;
    AppendFlattened(s, 0.25 * tol_, &points);
    for (Vec2 p : points) {
      if (Distance(p, origin) > 0.0) return p - origin;
    }
  }
  return {1.0, 0.0};
}

// ChainReturn follows the chain leaving through end e (a piece, then through
// clusters of two ends) and returns the end by which it comes back to
// `cluster`, or kNone when it reaches another cluster of 4 or more ends.
size_t Assembler::ChainReturn(size_t e, size_t cluster) const {
  size_t out = e ^ 1;
  for (size_t step = 0; step <= pieces_.size(); ++step) {
    const size_t c = cluster_[out];
    if (c == cluster) return out;
    if (live_[c] != 2) return kNone;
    size_t next = kNone;
    for (size_t other : members_[c]) {
      if (other != out && alive_[other / 2]) next = other;
    }
    if (next == kNone) return kNone;
    out = next ^ 1;
  }
  return kNone;
}

// PairEnds sets partner_[e] for every alive end. A cluster of two pairs
// them; at a cluster of 2m ends the ends are ordered by the angle of their
// leaving directions and paired without crossing (a pair never separates
// another pair's ends in that cyclic order): stack matching, pairing an end
// with the one its chain comes back by where possible, the rest with their
// neighbours; of the rotations tried, the one with the most returning pairs.
void Assembler::PairEnds() {
  partner_.assign(ends_.size(), kNone);
  for (size_t c = 0; c < members_.size(); ++c) {
    std::vector<size_t> ends;
    for (size_t e : members_[c]) {
      if (alive_[e / 2]) ends.push_back(e);
    }
    if (ends.empty()) continue;
    if (ends.size() == 2) {
      partner_[ends[0]] = ends[1];
      partner_[ends[1]] = ends[0];
      continue;
    }
    std::vector<std::pair<double, size_t>> by_angle;  // (angle, end)
    for (size_t e : ends) {
      const Vec2 d = LeavingDirection(e);
      by_angle.emplace_back(std::atan2(d.y, d.x), e);
    }
    std::stable_sort(by_angle.begin(), by_angle.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t k = 0; k < ends.size(); ++k) ends[k] = by_angle[k].second;
    const size_t m = ends.size();
    std::vector<size_t> returns(m, kNone);  // index in `ends`
    for (size_t i = 0; i < m; ++i) {
      const size_t back = ChainReturn(ends[i], c);
      for (size_t j = 0; j < m; ++j) {
        if (ends[j] == back && j != i) returns[i] = j;
      }
    }
    std::vector<std::pair<size_t, size_t>> best;
    size_t best_matched = 0;
    for (size_t rotation = 0; rotation < m && rotation < kMaxPairingRotations; ++rotation) {
      std::vector<size_t> stack;
      std::vector<std::pair<size_t, size_t>> pairs;
      size_t matched = 0;
      for (size_t k = 0; k < m; ++k) {
        const size_t i = (rotation + k) % m;
        if (!stack.empty() && returns[stack.back()] == i) {
          pairs.emplace_back(stack.back(), i);
          stack.pop_back();
          ++matched;
        } else {
          stack.push_back(i);
        }
      }
      for (size_t k = 0; k + 1 < stack.size(); k += 2) pairs.emplace_back(stack[k], stack[k + 1]);
      if (best.empty() || matched > best_matched) {
        best = std::move(pairs);
        best_matched = matched;
      }
    }
    for (const auto& [i, j] : best) {
      partner_[ends[i]] = ends[j];
      partner_[ends[j]] = ends[i];
    }
  }
}

// BuildLoops walks the pairs: out of a piece's end, into its partner's piece,
// until the walk is back at the first piece's start. Pieces and pairs are
// both perfect matchings of the ends, so every walk closes.
void Assembler::BuildLoops() {
  std::vector<bool> used(pieces_.size(), false);
  for (size_t first = 0; first < pieces_.size(); ++first) {
    if (!alive_[first] || used[first]) continue;
    BuiltLoop loop;
    loop.group = pieces_[first].group;
    size_t piece = first;
    bool forward = true;
    size_t count = 0;
    bool closed = false;
    for (size_t step = 0; step < pieces_.size() && !used[piece]; ++step) {
      used[piece] = true;
      ++count;
      const std::vector<v1::Segment>& segs = pieces_[piece].segments;
      if (forward) {
        for (const v1::Segment& s : segs) *loop.loop.add_segments() = s;
      } else {
        for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
          *loop.loop.add_segments() = Reversed(*it);
        }
      }
      loop.piece_of_segment.insert(loop.piece_of_segment.end(), segs.size(), piece);
      const size_t next = partner_[forward ? 2 * piece + 1 : 2 * piece];
      if (next == kNone) break;
      if (next == 2 * first) {
        closed = true;
        break;
      }
      piece = next / 2;
      forward = next % 2 == 0;
    }
    loop.name = pieces_[first].source;
    if (count > 1) absl::StrAppend(&loop.name, " and ", count - 1, " more");
    if (!closed) {
      // Not reachable when the pairing is a perfect matching; reported rather
      // than trusted.
      strays_.push_back({first, absl::StrCat("internal: the loop of ", loop.name,
                                             " did not close when chained")});
      continue;
    }
    loops_.push_back(std::move(loop));
  }
  loop_alive_.assign(loops_.size(), true);
}

// CheckLoops skips loops with a segment core cannot use (ResolveRegion's
// precondition), naming the piece the segment came from.
void Assembler::CheckLoops() {
  for (size_t l = 0; l < loops_.size(); ++l) {
    const BuiltLoop& loop = loops_[l];
    for (int s = 0; s < loop.loop.segments_size(); ++s) {
      const std::optional<Segment> segment = server::ToCoreSegment(loop.loop.segments(s));
      std::optional<SegmentDefect> defect;
      if (!segment) {
        defect = SegmentDefect{"", "no curve is set"};
      } else {
        defect = FindDefect(*segment, tol_);
      }
      if (!defect) continue;
      const Piece& piece = pieces_[loop.piece_of_segment[s]];
      strays_.push_back(
          {loop.piece_of_segment[0],
           absl::StrCat("unusable loop: ", loop.name, ": a curve of ", piece.source, " near ",
                        FormatPoint(StartPoint(loop.loop.segments(s))),
                        defect->field.empty() ? "" : absl::StrCat(" (", defect->field, ")"), ": ",
                        defect->message)});
      loop_alive_[l] = false;
      break;
    }
    // Ends meet transitively (a cluster of three ends 0.8 tolerances apart
    // in a row), so a joint of a cluster of 4 or more ends can exceed the
    // tolerance; core requires every joint within it.
    const int count = loop.loop.segments_size();
    for (int s = 0; loop_alive_[l] && s < count; ++s) {
      const Vec2 a = EndPoint(loop.loop.segments(s));
      const Vec2 b = StartPoint(loop.loop.segments((s + 1) % count));
      if (Distance(a, b) <= tol_) continue;
      strays_.push_back({loop.piece_of_segment[0],
                         absl::StrCat("unusable loop: ", loop.name, ": it joins ", FormatPoint(a),
                                      " of ", pieces_[loop.piece_of_segment[s]].source, " to ",
                                      FormatPoint(b), ", ", absl::StrFormat("%.3g", Distance(a, b)),
                                      " apart (more than the tolerance, through other ends)")});
      loop_alive_[l] = false;
    }
  }
}

void Assembler::EmitWarnings(const std::vector<Stray>& strays, const std::string& prefix,
                             const std::string& summary_kind) {
  for (size_t k = 0; k < strays.size() && k < kMaxWarningsPerKind; ++k) {
    warnings_.push_back(absl::StrCat(prefix, strays[k].text));
  }
  if (strays.size() > kMaxWarningsPerKind) {
    warnings_.push_back(
        absl::StrCat("... and ", strays.size() - kMaxWarningsPerKind, " more ", summary_kind));
  }
}

absl::StatusOr<AssembledDrawing> Assembler::Resolve() {
  std::map<uint32_t, std::vector<size_t>> loops_of_group;
  for (size_t l = 0; l < loops_.size(); ++l) {
    if (loop_alive_[l]) loops_of_group[loops_[l].group].push_back(l);
  }
  std::vector<LoopGroup> groups;
  for (const auto& [group, loops] : loops_of_group) {
    LoopGroup g;
    g.rule = group < options_.group_rules.size() ? options_.group_rules[group] : FillRule::kEvenOdd;
    for (size_t l : loops) {
      g.loops.push_back({server::ToCoreLoop(loops_[l].loop), static_cast<uint32_t>(l)});
    }
    groups.push_back(std::move(g));
  }
  absl::StatusOr<Region> region = ResolveRegion(groups, tol_, options_.across_groups);
  if (!region.ok()) {
    return absl::Status(region.status().code(),
                        absl::StrCat("resolving the loops' region: ", region.status().message()));
  }
  auto loop_names = [this](const std::vector<uint32_t>& ids) {
    std::vector<std::string> names;
    for (uint32_t id : ids) {
      names.push_back(id < loops_.size() ? absl::StrCat("the loop of ", loops_[id].name)
                                         : absl::StrCat("loop ", id));
    }
    return absl::StrJoin(names, "; ");
  };
  std::vector<std::string> notes;
  for (const RegionNote& note : region->notes) {
    std::string text = absl::StrCat("at ", FormatPoint(note.where), ": ", note.message);
    if (!note.sources.empty()) absl::StrAppend(&text, " (", loop_names(note.sources), ")");
    notes.push_back(std::move(text));
  }
  if (region->pockets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the loops enclose nothing", notes.empty() ? "" : ": ", absl::StrJoin(notes, "; ")));
  }
  AssembledDrawing out;
  for (RegionPocket& rp : region->pockets) {
    v1::Pocket pocket;
    std::vector<std::vector<std::string>> sources;
    const size_t loop_count = 1 + rp.pocket.islands.size();
    if (rp.origins.size() != loop_count) {
      return absl::InternalError("the region's origins do not match its loops");
    }
    for (size_t j = 0; j < loop_count; ++j) {
      const Loop& loop = j == 0 ? rp.pocket.boundary : rp.pocket.islands[j - 1];
      v1::Loop* target = j == 0 ? pocket.mutable_boundary() : pocket.add_islands();
      if (rp.origins[j].size() != loop.segments.size()) {
        return absl::InternalError("the region's origins do not match its segments");
      }
      std::vector<std::string> names;
      for (size_t s = 0; s < loop.segments.size(); ++s) {
        server::ToProtoSegment(loop.segments[s], target->add_segments());
        const SegmentOrigin o = rp.origins[j][s];
        if (o.source >= loops_.size() || o.segment >= loops_[o.source].piece_of_segment.size()) {
          return absl::InternalError("the region names a segment that was not given");
        }
        names.push_back(pieces_[loops_[o.source].piece_of_segment[o.segment]].source);
      }
      sources.push_back(std::move(names));
    }
    out.pockets.push_back(std::move(pocket));
    out.segment_sources.push_back(std::move(sources));
  }
  for (std::string& w : notes) warnings_.push_back(std::move(w));
  out.warnings = std::move(warnings_);
  return out;
}

absl::StatusOr<AssembledDrawing> Assembler::Run() {
  if (!(tol_ > 0.0) || !std::isfinite(tol_)) {
    return absl::InvalidArgumentError("the joining tolerance must be positive and finite");
  }
  CheckPieces();
  BuildClusters();
  RemoveDuplicates();
  BuildClusters();
  PruneAndSplitBranches();
  DescribeOpenChains();
  PairEnds();
  BuildLoops();
  CheckLoops();
  std::stable_sort(strays_.begin(), strays_.end(),
                   [](const Stray& a, const Stray& b) { return a.first_piece < b.first_piece; });
  if (options_.strict && !strays_.empty()) {
    std::string message = strays_.front().text;
    if (strays_.size() > 1)
      absl::StrAppend(&message, " (and ", strays_.size() - 1, " more strays)");
    return absl::InvalidArgumentError(message);
  }
  if (pieces_.empty()) return absl::InvalidArgumentError("no curves to join");
  if (std::find(loop_alive_.begin(), loop_alive_.end(), true) == loop_alive_.end()) {
    std::vector<std::string> texts;
    for (size_t k = 0; k < strays_.size() && k < kMaxListedInError; ++k) {
      texts.push_back(strays_[k].text);
    }
    if (strays_.size() > kMaxListedInError) {
      texts.push_back(absl::StrCat("and ", strays_.size() - kMaxListedInError, " more"));
    }
    // NOT_FOUND: no loop closes (the readers say "no closed loop").
    return absl::NotFoundError(
        absl::StrCat("every piece is a stray: ", absl::StrJoin(texts, "; ")));
  }
  std::stable_sort(duplicates_.begin(), duplicates_.end(),
                   [](const Stray& a, const Stray& b) { return a.first_piece < b.first_piece; });
  EmitWarnings(duplicates_, "", "pieces drawn again, used once");
  EmitWarnings(strays_, "skipped ", "stray pieces skipped");
  return Resolve();
}

}  // namespace

absl::StatusOr<AssembledDrawing> AssemblePockets(const std::vector<Piece>& pieces,
                                                 const AssemblyOptions& options) {
  Assembler assembler(pieces, options);
  return assembler.Run();
}

}  // namespace pocketing::client::internal
