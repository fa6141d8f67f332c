// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/loop_assembly.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/internal/curves.h"

namespace pocketing::client::internal {
namespace {

std::string FormatPoint(Vec2 p) { return absl::StrFormat("(%.6g, %.6g)", p.x, p.y); }

// DisjointSets is union-find over end point ids.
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
    return std::hash<int64_t>()(k.x * 73856093LL) ^ std::hash<int64_t>()(k.y * 19349663LL);
  }
};

}  // namespace

absl::StatusOr<std::vector<AssembledLoop>> ChainPieces(const std::vector<Piece>& pieces,
                                                       double tolerance) {
  if (!(tolerance > 0.0)) return absl::InvalidArgumentError("the joining tolerance must be > 0");
  // End point 2i is piece i's start, 2i + 1 its end.
  const size_t end_count = 2 * pieces.size();
  std::vector<Vec2> ends(end_count);
  for (size_t i = 0; i < pieces.size(); ++i) {
    if (pieces[i].segments.empty()) {
      return absl::InternalError(absl::StrCat(pieces[i].source, " holds no curve"));
    }
    ends[2 * i] = StartPoint(pieces[i].segments.front());
    ends[2 * i + 1] = EndPoint(pieces[i].segments.back());
  }

  // Ends within `tolerance` of each other are found through a hash grid of
  // cell size `tolerance`: only the 3x3 cells around an end can hold them.
  auto cell_of = [tolerance](Vec2 p) {
    return CellKey{static_cast<int64_t>(std::floor(p.x / tolerance)),
                   static_cast<int64_t>(std::floor(p.y / tolerance))};
  };
  std::unordered_map<CellKey, std::vector<size_t>, CellHash> cells;
  for (size_t e = 0; e < end_count; ++e) cells[cell_of(ends[e])].push_back(e);
  DisjointSets sets(end_count);
  for (size_t e = 0; e < end_count; ++e) {
    const CellKey c = cell_of(ends[e]);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells.find({c.x + dx, c.y + dy});
        if (it == cells.end()) continue;
        for (size_t other : it->second) {
          if (other > e && Distance(ends[e], ends[other]) <= tolerance) sets.Union(e, other);
        }
      }
    }
  }
  std::unordered_map<size_t, std::vector<size_t>> clusters;
  for (size_t e = 0; e < end_count; ++e) clusters[sets.Find(e)].push_back(e);

  auto end_name = [&](size_t e) {
    return absl::StrCat(e % 2 == 0 ? "the start " : "the end ", FormatPoint(ends[e]), " of ",
                        pieces[e / 2].source);
  };
  // Report a branch first (it usually causes the open ends), then the first
  // open end, in file order.
  for (size_t e = 0; e < end_count; ++e) {
    const std::vector<size_t>& members = clusters[sets.Find(e)];
    if (members.size() > 2) {
      std::string message = absl::StrCat(members.size(), " ends meet at ", FormatPoint(ends[e]),
                                         " (a branch: each end must meet exactly one other):");
      for (size_t m : members) absl::StrAppend(&message, " ", pieces[m / 2].source, ";");
      message.pop_back();
      return absl::InvalidArgumentError(message);
    }
  }
  for (size_t e = 0; e < end_count; ++e) {
    const std::vector<size_t>& members = clusters[sets.Find(e)];
    if (members.size() == 1) {
      size_t nearest = end_count;
      double best = std::numeric_limits<double>::infinity();
      for (size_t other = 0; other < end_count; ++other) {
        if (other == e) continue;
        const double d = Distance(ends[e], ends[other]);
        if (d < best) best = d, nearest = other;
      }
      size_t open_ends = 0;
      for (const auto& [root, m] : clusters) open_ends += m.size() == 1 ? 1 : 0;
      std::string message =
          absl::StrCat("open chain: ", end_name(e), " meets no other end within the tolerance ",
                       absl::StrFormat("%g", tolerance));
      if (nearest < end_count) {
        absl::StrAppend(&message, "; the nearest other end is ", end_name(nearest), ", ",
                        absl::StrFormat("%.6g", best), " away");
      }
      if (open_ends > 1) absl::StrAppend(&message, " (", open_ends - 1, " more open ends)");
      return absl::InvalidArgumentError(message);
    }
  }

  auto partner_of = [&](size_t e) {
    const std::vector<size_t>& members = clusters[sets.Find(e)];
    return members[0] == e ? members[1] : members[0];
  };
  std::vector<AssembledLoop> loops;
  std::vector<bool> used(pieces.size(), false);
  for (size_t first = 0; first < pieces.size(); ++first) {
    if (used[first]) continue;
    AssembledLoop loop;
    size_t count = 0;
    size_t piece = first;
    bool forward = true;
    // Every end meets exactly one other, so the walk returns to `first`'s
    // start after at most pieces.size() steps.
    for (size_t step = 0; step < pieces.size(); ++step) {
      used[piece] = true;
      ++count;
      const std::vector<v1::Segment>& segs = pieces[piece].segments;
      if (forward) {
        for (const v1::Segment& s : segs) *loop.loop.add_segments() = s;
      } else {
        for (auto it = segs.rbegin(); it != segs.rend(); ++it)
          *loop.loop.add_segments() = Reversed(*it);
      }
      const size_t out_end = forward ? 2 * piece + 1 : 2 * piece;
      const size_t partner = partner_of(out_end);
      if (partner == 2 * first) break;
      piece = partner / 2;
      forward = partner % 2 == 0;
      if (used[piece]) return absl::InternalError("chaining revisited a piece");
    }
    loop.source = pieces[first].source;
    if (count > 1) absl::StrAppend(&loop.source, " and ", count - 1, " more");
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::vector<v1::Pocket> NestLoops(const std::vector<AssembledLoop>& loops, double tolerance) {
  const size_t n = loops.size();
  std::vector<std::vector<Vec2>> polygons(n);
  std::vector<Box> boxes(n);
  std::vector<double> areas(n);
  for (size_t i = 0; i < n; ++i) {
    polygons[i] = FlattenLoop(loops[i].loop, 0.25 * tolerance);
    boxes[i] = PolygonBox(polygons[i]);
    areas[i] = std::abs(SignedArea(polygons[i]));
  }
  auto box_inside = [tolerance](const Box& inner, const Box& outer) {
    const Box o = outer.Inflated(tolerance);
    return o.Contains(inner.min) && o.Contains(inner.max);
  };
  std::vector<int> depth(n, 0);
  std::vector<int> parent(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const std::vector<Vec2>& poly = polygons[i];
    if (poly.empty()) continue;
    const Vec2 samples[3] = {poly[0], poly[poly.size() / 3], poly[2 * poly.size() / 3]};
    for (size_t j = 0; j < n; ++j) {
      if (j == i || !(areas[j] > areas[i]) || !box_inside(boxes[i], boxes[j])) continue;
      int votes = 0;
      for (Vec2 s : samples) votes += PointInPolygon(polygons[j], s) ? 1 : 0;
      if (votes < 2) continue;
      ++depth[i];
      if (parent[i] < 0 || areas[j] < areas[parent[i]]) parent[i] = static_cast<int>(j);
    }
  }
  std::vector<v1::Pocket> pockets;
  std::vector<int> pocket_of(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (depth[i] % 2 != 0) continue;
    pocket_of[i] = static_cast<int>(pockets.size());
    v1::Pocket pocket;
    *pocket.mutable_boundary() = loops[i].loop;
    pockets.push_back(std::move(pocket));
  }
  for (size_t i = 0; i < n; ++i) {
    if (depth[i] % 2 == 0 || parent[i] < 0 || pocket_of[parent[i]] < 0) continue;
    *pockets[pocket_of[parent[i]]].add_islands() = loops[i].loop;
  }
  return pockets;
}

}  // namespace pocketing::client::internal
