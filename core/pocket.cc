// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocket.cc: CheckPocket and Boundary.
//
// CheckPocket flattens every loop into chords that stay within tolerance/64
// of the curves (at most 2^14 chords per feature), finds close chord pairs
// with a sparse uniform grid (cells about one chord long, each chord
// registered in every cell within tolerance/2 of it), and decides on exact
// chord-chord distances. Flattening makes the distance thresholds exact to
// about tolerance/32.
//
// Boundary::Nearest is exact: the index only decides which features are
// measured, never the answer.

#include "core/pocket.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/geometry.h"
#include "core/internal/geometry_internal.h"

namespace pocketing {
namespace {

constexpr double kPi = 3.14159265358979323846264338327950288;
constexpr double kInf = std::numeric_limits<double>::infinity();

// kFlattenFraction: chord deviation of the flattening, as a fraction of the
// tolerance.
constexpr double kFlattenFraction = 1.0 / 64.0;
constexpr int kMaxChordsPerFeature = 1 << 14;
// kChordBudget: the flattening is coarsened to keep about this many chords.
constexpr double kChordBudget = 1 << 21;

// Adjacent pieces "overlap beyond their joint" when they fold back onto each
// other: two chords meet at an angle below kFoldAngle (1 degree), or two
// points closer than tolerance/2 are joined along the loop by a path longer
// than their distance / kFoldRatio (the same 1-degree wedge, sin(0.5 deg)).
constexpr double kFoldAngle = kPi / 180.0;
const double kFoldRatio = std::sin(0.5 * kPi / 180.0);

// kMaxHits caps the close pairs recorded: once reached, the search stops (a
// badly broken input could have billions; the report is capped anyway).
// kMaxSelfDefectsPerLoop caps the defects reported per loop.
constexpr size_t kMaxHits = size_t{1} << 16;

// kMaxPairTests bounds the chord pairs measured (a few seconds of work).
// Pockets checked so far need about one per chord; only geometry piled up in
// one place (thousands of chords per grid cell) gets near it, and is then
// refused rather than checked for minutes.
constexpr uint64_t kMaxPairTests = uint64_t{1} << 27;
constexpr size_t kMaxSelfDefectsPerLoop = 8;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string LoopName(uint32_t loop) {
  return loop == 0 ? std::string("the boundary") : "island " + std::to_string(loop - 1);
}

// FlatLoops is every checked loop as a closed chain of chords. Chord i runs
// from v[i] to v[Next(i)].
struct FlatLoops {
  std::vector<Vec2> v;
  std::vector<uint32_t> loop;    // per chord
  std::vector<int> segment;      // per chord: the segment it approximates
  std::vector<uint32_t> piece;   // per chord: the piece (see PieceCount)
  std::vector<double> s;         // per chord: loop arc length at its start
  std::vector<uint32_t> begin;   // per loop: first chord (loops + 1 entries)
  std::vector<double> length;    // per loop: total chord length
  std::vector<uint32_t> pieces;  // per loop: number of pieces

  uint32_t Next(uint32_t i) const {
    const uint32_t l = loop[i];
    return i + 1 == begin[l + 1] ? begin[l] : i + 1;
  }
  uint32_t Previous(uint32_t i) const {
    const uint32_t l = loop[i];
    return i == begin[l] ? begin[l + 1] - 1 : i - 1;
  }
  Vec2 A(uint32_t i) const { return v[i]; }
  Vec2 B(uint32_t i) const { return v[Next(i)]; }
};

// AppendLoop flattens a loop (all segments usable, decomposed into
// `features`) into fl as loop `id`, with chords within `deviation`.
// Pieces: each line, arc and polyline piece is one; a cubic or NURBS segment
// is one piece however many spans it has (spans may be arbitrarily short).
void AppendLoop(const Loop& loop, const std::vector<Feature>& features, uint32_t id,
                double deviation, FlatLoops* fl) {
  const uint32_t first = static_cast<uint32_t>(fl->v.size());
  uint32_t piece = 0;
  std::vector<Vec2> pts;
  size_t next_feature = 0;
  for (size_t j = 0; j < loop.segments.size(); ++j) {
    const Segment& seg = loop.segments[j];
    const bool piece_per_feature = std::holds_alternative<Polyline>(seg);
    for (; next_feature < features.size() && features[next_feature].segment_index == j;
         ++next_feature) {
      const Feature& f = features[next_feature];
      pts.clear();
      geometry_internal::FlattenFeature(f, deviation, kMaxChordsPerFeature, &pts);
      for (size_t k = 0; k + 1 < pts.size(); ++k) {
        if (fl->v.size() > first && fl->v.back() == pts[k]) continue;
        fl->v.push_back(pts[k]);
        fl->loop.push_back(id);
        fl->segment.push_back(static_cast<int>(j));
        fl->piece.push_back(piece);
      }
      if (piece_per_feature) ++piece;
    }
    if (!piece_per_feature) ++piece;
  }
  while (fl->v.size() > first + 1 && fl->v.back() == fl->v[first]) {
    fl->v.pop_back();
    fl->loop.pop_back();
    fl->segment.pop_back();
    fl->piece.pop_back();
  }
  fl->begin.push_back(static_cast<uint32_t>(fl->v.size()));
  fl->pieces.push_back(piece);
  double s = 0.0;
  fl->s.resize(fl->v.size());
  for (uint32_t i = first; i < fl->v.size(); ++i) {
    fl->s[i] = s;
    s += Distance(fl->A(i), fl->B(i));
  }
  fl->length.push_back(s);
}

// SegmentClosest returns the distance between segments [a0, a1] and [b0, b1]
// and a closest pair (x on the first, y on the second).
double SegmentClosest(Vec2 a0, Vec2 a1, Vec2 b0, Vec2 b1, Vec2* x, Vec2* y) {
  const Vec2 da = a1 - a0, db = b1 - b0;
  const double o1 = Cross(da, b0 - a0), o2 = Cross(da, b1 - a0);
  const double o3 = Cross(db, a0 - b0), o4 = Cross(db, a1 - b0);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    const double t = o3 / (o3 - o4);
    *x = *y = a0 + da * t;
    return 0.0;
  }
  double best = kInf;
  auto consider = [&](Vec2 p, Vec2 s0, Vec2 s1, bool p_on_first) {
    const CurvePoint c = ClosestPointOnLine(s0, s1, p);
    if (c.distance < best) {
      best = c.distance;
      *x = p_on_first ? p : c.point;
      *y = p_on_first ? c.point : p;
    }
  };
  consider(a0, b0, b1, true);
  consider(a1, b0, b1, true);
  consider(b0, a0, a1, false);
  consider(b1, a0, a1, false);
  return best;
}

// ChordGrid is a sparse uniform grid over the chords: (cell key, chord)
// entries sorted by key; key = row·width + column.
struct ChordGrid {
  Vec2 origin;
  double cell = 1.0;
  int64_t width = 1, height = 1;
  std::vector<std::pair<uint64_t, uint32_t>> entries;

  int64_t Column(double x) const {
    const double c = std::floor((x - origin.x) / cell);
    return static_cast<int64_t>(std::clamp(c, 0.0, static_cast<double>(width - 1)));
  }
  int64_t Row(double y) const {
    const double c = std::floor((y - origin.y) / cell);
    return static_cast<int64_t>(std::clamp(c, 0.0, static_cast<double>(height - 1)));
  }
  uint64_t Key(Vec2 p) const { return static_cast<uint64_t>(Row(p.y) * width + Column(p.x)); }
};

// BuildChordGrid registers every chord in every cell that comes within
// `radius` of it (a superset: column strips of the chord grown by radius).
ChordGrid BuildChordGrid(const FlatLoops& fl, double tolerance, double radius) {
  ChordGrid g;
  const uint32_t n = static_cast<uint32_t>(fl.v.size());
  Box all;
  for (const Vec2& p : fl.v) all.Extend(p);
  all = all.Inflated(tolerance);
  const double extent = std::max(all.width(), all.height());
  std::vector<double> lengths(n);
  double sum = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    lengths[i] = Distance(fl.A(i), fl.B(i));
    sum += lengths[i];
  }
  double median = 0.0;
  if (n > 0) {
    std::nth_element(lengths.begin(), lengths.begin() + n / 2, lengths.end());
    median = lengths[n / 2];
  }
  const double mean = n > 0 ? sum / n : 0.0;
  g.cell = std::max({median, mean / 6.0, tolerance, extent / 1048576.0});
  g.origin = all.min;
  g.width = static_cast<int64_t>(all.width() / g.cell) + 1;
  g.height = static_cast<int64_t>(all.height() / g.cell) + 1;
  const double r = radius * (1.0 + 1e-9) + 1e-12 * extent;
  const double slack = 1e-9 * g.cell;
  g.entries.reserve(static_cast<size_t>(n) * 4);
  for (uint32_t i = 0; i < n; ++i) {
    const Vec2 a = fl.A(i), b = fl.B(i);
    const double xmin = std::min(a.x, b.x), xmax = std::max(a.x, b.x);
    const int64_t c0 = g.Column(xmin - r - slack), c1 = g.Column(xmax + r + slack);
    for (int64_t cx = c0; cx <= c1; ++cx) {
      double ylo = std::min(a.y, b.y), yhi = std::max(a.y, b.y);
      if (xmax - xmin > g.cell) {
        const double x0 = std::max(g.origin.x + cx * g.cell - r - slack, xmin);
        const double x1 = std::min(g.origin.x + (cx + 1) * g.cell + r + slack, xmax);
        const double t0 = std::clamp((x0 - a.x) / (b.x - a.x), 0.0, 1.0);
        const double t1 = std::clamp((x1 - a.x) / (b.x - a.x), 0.0, 1.0);
        const double y0 = a.y + t0 * (b.y - a.y), y1 = a.y + t1 * (b.y - a.y);
        ylo = std::min(y0, y1);
        yhi = std::max(y0, y1);
      }
      const int64_t r0 = g.Row(ylo - r - slack), r1 = g.Row(yhi + r + slack);
      for (int64_t cy = r0; cy <= r1; ++cy) {
        g.entries.push_back({static_cast<uint64_t>(cy * g.width + cx), i});
      }
    }
  }
  std::sort(g.entries.begin(), g.entries.end());
  return g;
}

// SelfHit: two pieces of one loop too close (or folding back).
struct SelfHit {
  uint32_t loop;
  int seg_a, seg_b;  // seg_a <= seg_b
  double distance;
  bool fold;
};

// ContactHit: two loops closer than the tolerance.
struct ContactHit {
  uint32_t loop_lo, loop_hi;
  int seg_lo, seg_hi;
  double distance;
};

SelfHit MakeSelfHit(uint32_t loop, int a, int b, double d, bool fold) {
  return {loop, std::min(a, b), std::max(a, b), d, fold};
}

}  // namespace

std::vector<PocketDefect> CheckPocket(const Pocket& pocket, double tolerance) {
  std::vector<PocketDefect> defects;
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    defects.push_back(
        {-1, -1, "tolerance", "tolerance must be positive and finite, got " + Num(tolerance)});
    return defects;
  }
  std::vector<const Loop*> loops;
  loops.push_back(&pocket.boundary);
  for (const Loop& l : pocket.islands) loops.push_back(&l);
  const uint32_t loop_count = static_cast<uint32_t>(loops.size());

  // Per loop: segments, then closure.
  std::vector<uint8_t> flattenable(loop_count, 0);
  std::vector<std::vector<PocketDefect>> own(loop_count);
  for (uint32_t l = 0; l < loop_count; ++l) {
    const Loop& loop = *loops[l];
    std::vector<PocketDefect>& out = own[l];
    const int li = static_cast<int>(l);
    if (loop.segments.empty()) {
      out.push_back({li, -1, "", LoopName(l) + " has no segments"});
      continue;
    }
    for (size_t j = 0; j < loop.segments.size(); ++j) {
      if (auto d = FindDefect(loop.segments[j], tolerance)) {
        out.push_back({li, static_cast<int>(j), d->field, d->message});
      }
    }
    if (!out.empty()) continue;
    const size_t n = loop.segments.size();
    for (size_t j = 0; j < n; ++j) {
      const size_t k = (j + 1) % n;
      const Vec2 end = EndPoint(loop.segments[j]);
      const Vec2 start = StartPoint(loop.segments[k]);
      const double gap = Distance(end, start);
      if (!(gap <= tolerance)) {
        out.push_back({li, static_cast<int>(k), "",
                       "segment " + std::to_string(k) + " starts " + Num(gap) +
                           " away from where segment " + std::to_string(j) +
                           " ends (more than the tolerance " + Num(tolerance) +
                           "): the loop is not closed"});
      }
    }
    if (out.empty()) flattenable[l] = 1;
  }

  // Coordinates must be resolvable to the tolerance: |x|, |y| <= 1e12·tol
  // (a double then still has 1e-4·tol to spare), and <= 1e100 so that no
  // squared length overflows.
  {
    double reach = 0.0;
    for (uint32_t l = 0; l < loop_count; ++l) {
      if (!flattenable[l]) continue;
      for (const Segment& seg : loops[l]->segments) {
        const Box box = BoundingBox(seg);
        reach = std::max({reach, std::abs(box.min.x), std::abs(box.min.y), std::abs(box.max.x),
                          std::abs(box.max.y)});
      }
    }
    if (!(reach <= 1e12 * tolerance) || !(reach <= 1e100)) {
      for (uint32_t l = 0; l < loop_count; ++l) {
        for (PocketDefect& d : own[l]) defects.push_back(std::move(d));
      }
      defects.push_back({-1, -1, "tolerance",
                         "coordinates up to " + Num(reach) +
                             " cannot be resolved to the tolerance " + Num(tolerance) +
                             " (at most 1e12 times the tolerance, and 1e100)"});
      return defects;
    }
  }

  // Flatten the closed loops (loops left out get no chords), within
  // tolerance/64, or coarser when that would take more than kChordBudget
  // chords (chord counts go as deviation^-1/2).
  std::vector<std::vector<Feature>> features(loop_count);
  double deviation = tolerance * kFlattenFraction;
  {
    // Uncapped estimates at `deviation`; at deviation·s each count scales by
    // s^-1/2 (then capped). Find the smallest s >= 1 within the budget.
    std::vector<double> counts;
    for (uint32_t l = 0; l < loop_count; ++l) {
      if (!flattenable[l]) continue;
      for (size_t j = 0; j < loops[l]->segments.size(); ++j) {
        for (Feature& f : Decompose(loops[l]->segments[j], static_cast<uint32_t>(j))) {
          counts.push_back(geometry_internal::EstimateChords(f, deviation, 1 << 30));
          features[l].push_back(std::move(f));
        }
      }
    }
    auto total = [&counts](double scale) {
      double sum = 0.0;
      for (double c : counts) {
        sum += std::max(1.0, std::min<double>(kMaxChordsPerFeature, c / std::sqrt(scale)));
      }
      return sum;
    };
    if (total(1.0) > kChordBudget) {
      double lo = 1.0, hi = 2.0;
      for (int i = 0; i < 200 && total(hi) > kChordBudget; ++i) hi *= 4.0;
      for (int i = 0; i < 60; ++i) {
        const double mid = std::sqrt(lo * hi);
        (total(mid) > kChordBudget ? lo : hi) = mid;
      }
      deviation *= hi;
    }
  }
  FlatLoops fl;
  fl.begin.push_back(0);
  {
    size_t expected = 0;
    for (uint32_t l = 0; l < loop_count; ++l) {
      for (const Feature& f : features[l]) {
        expected += geometry_internal::EstimateChords(f, deviation, kMaxChordsPerFeature);
      }
    }
    fl.v.reserve(expected);
    fl.loop.reserve(expected);
    fl.segment.reserve(expected);
    fl.piece.reserve(expected);
  }
  for (uint32_t l = 0; l < loop_count; ++l) {
    if (flattenable[l]) {
      AppendLoop(*loops[l], features[l], l, deviation, &fl);
    } else {
      fl.begin.push_back(static_cast<uint32_t>(fl.v.size()));
      fl.pieces.push_back(0);
      fl.length.push_back(0.0);
    }
  }
  std::vector<SelfHit> self_hits;
  for (uint32_t l = 0; l < loop_count; ++l) {
    if (!flattenable[l]) continue;
    const uint32_t b = fl.begin[l], e = fl.begin[l + 1];
    if (e - b < 3) {
      own[l].push_back({static_cast<int>(l), -1, "", LoopName(l) + " encloses no area"});
      flattenable[l] = 0;
      continue;
    }
    // Fold-back at chord joints.
    for (uint32_t i = b; i < e; ++i) {
      const uint32_t prev = fl.Previous(i);
      const Vec2 u = fl.A(prev) - fl.A(i), w = fl.B(i) - fl.A(i);
      const double angle = std::atan2(std::abs(Cross(u, w)), Dot(u, w));
      if (angle < kFoldAngle && self_hits.size() < kMaxHits) {
        self_hits.push_back(MakeSelfHit(l, fl.segment[prev], fl.segment[i], 0.0, true));
      }
    }
  }

  // Close chord pairs.
  std::vector<ContactHit> contacts;
  const ChordGrid grid = BuildChordGrid(fl, tolerance, 0.5 * tolerance);
  const double self_limit = 0.5 * tolerance;
  uint64_t pair_tests = 0;
  for (size_t g0 = 0; g0 < grid.entries.size() && self_hits.size() + contacts.size() < kMaxHits &&
                      pair_tests < kMaxPairTests;) {
    size_t g1 = g0;
    const uint64_t key = grid.entries[g0].first;
    while (g1 < grid.entries.size() && grid.entries[g1].first == key) ++g1;
    for (size_t p = g0; p < g1 && self_hits.size() + contacts.size() < kMaxHits; ++p) {
      const uint32_t i = grid.entries[p].second;
      if (!flattenable[fl.loop[i]]) continue;
      const Vec2 a0 = fl.A(i), a1 = fl.B(i);
      for (size_t q = p + 1; q < g1; ++q) {
        const uint32_t j = grid.entries[q].second;
        const uint32_t li = fl.loop[i], lj = fl.loop[j];
        if (!flattenable[lj]) continue;
        const bool same = li == lj;
        const double limit = same ? self_limit : tolerance;
        const Vec2 b0 = fl.A(j), b1 = fl.B(j);
        ++pair_tests;
        // Box gap test first.
        const double gx = std::max(std::min(b0.x, b1.x) - std::max(a0.x, a1.x),
                                   std::min(a0.x, a1.x) - std::max(b0.x, b1.x));
        const double gy = std::max(std::min(b0.y, b1.y) - std::max(a0.y, a1.y),
                                   std::min(a0.y, a1.y) - std::max(b0.y, b1.y));
        if (gx >= limit || gy >= limit) continue;
        if (same && (fl.Next(i) == j || fl.Next(j) == i)) continue;
        Vec2 x, y;
        const double d = SegmentClosest(a0, a1, b0, b1, &x, &y);
        if (!(d < limit)) continue;
        if (grid.Key((x + y) * 0.5) != key) continue;  // counted in another cell
        if (same) {
          const uint32_t np = fl.pieces[li];
          uint32_t dp =
              fl.piece[i] > fl.piece[j] ? fl.piece[i] - fl.piece[j] : fl.piece[j] - fl.piece[i];
          dp = std::min(dp, np - dp);
          bool hit = dp >= 2;
          if (!hit) {
            const double sx = fl.s[i] + Distance(x, a0), sy = fl.s[j] + Distance(y, b0);
            double path = std::abs(sx - sy);
            path = std::min(path, fl.length[li] - path);
            hit = d < kFoldRatio * path;
          }
          if (hit) {
            self_hits.push_back(MakeSelfHit(li, fl.segment[i], fl.segment[j], d, false));
          }
        } else {
          ContactHit c;
          const bool i_low = li < lj;
          c.loop_lo = i_low ? li : lj;
          c.loop_hi = i_low ? lj : li;
          c.seg_lo = i_low ? fl.segment[i] : fl.segment[j];
          c.seg_hi = i_low ? fl.segment[j] : fl.segment[i];
          c.distance = d;
          contacts.push_back(c);
        }
      }
    }
    g0 = g1;
  }

  if (pair_tests >= kMaxPairTests) {
    for (uint32_t l = 0; l < loop_count; ++l) {
      for (PocketDefect& d : own[l]) defects.push_back(std::move(d));
    }
    defects.push_back({-1, -1, "",
                       "the pocket is too dense to check: more than " +
                           std::to_string(kMaxPairTests) +
                           " pairs of pieces lie within the tolerance of each other"});
    return defects;
  }

  // Self-intersection defects, per loop, by segment pair.
  std::sort(self_hits.begin(), self_hits.end(), [](const SelfHit& a, const SelfHit& b) {
    if (a.loop != b.loop) return a.loop < b.loop;
    if (a.seg_a != b.seg_a) return a.seg_a < b.seg_a;
    if (a.seg_b != b.seg_b) return a.seg_b < b.seg_b;
    if (a.fold != b.fold) return a.fold > b.fold;
    return a.distance < b.distance;
  });
  std::vector<uint8_t> self_ok = flattenable;
  std::vector<size_t> self_reported(loop_count, 0);
  for (size_t h = 0; h < self_hits.size();) {
    const SelfHit& hit = self_hits[h];
    size_t e = h;
    while (e < self_hits.size() && self_hits[e].loop == hit.loop &&
           self_hits[e].seg_a == hit.seg_a && self_hits[e].seg_b == hit.seg_b) {
      ++e;
    }
    self_ok[hit.loop] = 0;
    if (self_reported[hit.loop]++ < kMaxSelfDefectsPerLoop) {
      std::string where =
          hit.seg_a == hit.seg_b
              ? "segment " + std::to_string(hit.seg_a) + " with itself"
              : "segments " + std::to_string(hit.seg_a) + " and " + std::to_string(hit.seg_b);
      std::string msg;
      if (hit.fold) {
        msg = "the loop folds back on itself (" + where + " overlap beyond their joint)";
      } else if (hit.distance == 0.0) {
        msg = "the loop intersects itself (" + where + " cross)";
      } else {
        msg = "the loop comes within " + Num(hit.distance) + " of itself (" + where +
              "; less than tolerance/2 = " + Num(self_limit) + ")";
      }
      own[hit.loop].push_back({static_cast<int>(hit.loop), hit.seg_a, "", msg});
    }
    h = e;
  }
  for (uint32_t l = 0; l < loop_count; ++l) {
    for (PocketDefect& d : own[l]) defects.push_back(std::move(d));
  }

  // Island placement (only between loops without defects of their own).
  if (loop_count < 2 || !self_ok[0]) return defects;
  std::map<std::pair<uint32_t, uint32_t>, ContactHit> closest;
  for (const ContactHit& c : contacts) {
    if (!self_ok[c.loop_lo] || !self_ok[c.loop_hi]) continue;
    auto [it, inserted] = closest.try_emplace({c.loop_lo, c.loop_hi}, c);
    if (!inserted) {
      const ContactHit& o = it->second;
      if (c.distance < o.distance ||
          (c.distance == o.distance &&
           std::make_pair(c.seg_hi, c.seg_lo) < std::make_pair(o.seg_hi, o.seg_lo))) {
        it->second = c;
      }
    }
  }
  std::vector<uint32_t> stamp(fl.v.size(), 0);
  std::vector<uint8_t> parity(loop_count, 0);
  std::vector<uint32_t> touched;
  for (uint32_t l = 1; l < loop_count; ++l) {
    if (!self_ok[l]) continue;
    const int li = static_cast<int>(l);
    // Parity of the crossings of the ray from the island's first vertex
    // towards +x with every other loop (via the grid row of the vertex).
    for (uint32_t t : touched) parity[t] = 0;
    touched.clear();
    const Vec2 p = fl.v[fl.begin[l]];
    const uint64_t row = static_cast<uint64_t>(grid.Row(p.y));
    const uint64_t key0 = row * grid.width + grid.Column(p.x);
    const uint64_t key_end = (row + 1) * grid.width;
    auto it = std::lower_bound(grid.entries.begin(), grid.entries.end(),
                               std::make_pair(key0, uint32_t{0}));
    for (; it != grid.entries.end() && it->first < key_end; ++it) {
      const uint32_t c = it->second;
      const uint32_t lc = fl.loop[c];
      if (lc == l || !self_ok[lc] || stamp[c] == l) continue;
      stamp[c] = l;
      const Vec2 a = fl.A(c), b = fl.B(c);
      if ((a.y > p.y) != (b.y > p.y)) {
        const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
        if (x > p.x) {
          parity[lc] ^= 1;
          touched.push_back(lc);
        }
      }
    }
    auto contact = [&](uint32_t other) -> const ContactHit* {
      auto f = closest.find({std::min(l, other), std::max(l, other)});
      return f == closest.end() ? nullptr : &f->second;
    };
    auto contact_message = [&](const ContactHit& c, uint32_t other) {
      const int mine = c.loop_lo == l ? c.seg_lo : c.seg_hi;
      const int theirs = c.loop_lo == l ? c.seg_hi : c.seg_lo;
      const std::string who = LoopName(l) + " (segment " + std::to_string(mine) + ")";
      const std::string whom = LoopName(other) + " (segment " + std::to_string(theirs) + ")";
      if (c.distance == 0.0) return who + " crosses " + whom;
      return who + " comes within " + Num(c.distance) + " of " + whom +
             " (less than the tolerance " + Num(tolerance) + ")";
    };
    if (const ContactHit* c = contact(0)) {
      defects.push_back({li, c->loop_lo == l ? c->seg_lo : c->seg_hi, "", contact_message(*c, 0)});
    } else if (!parity[0]) {
      defects.push_back({li, -1, "", LoopName(l) + " is not inside the boundary"});
    }
    for (uint32_t k = 1; k < loop_count; ++k) {
      if (k == l || !self_ok[k]) continue;
      if (const ContactHit* c = contact(k)) {
        if (k < l) {
          defects.push_back(
              {li, c->loop_lo == l ? c->seg_lo : c->seg_hi, "", contact_message(*c, k)});
        }
      } else if (parity[k]) {
        defects.push_back({li, -1, "", LoopName(l) + " lies inside " + LoopName(k)});
      }
    }
  }
  return defects;
}

// ---------------------------------------------------------------------------
// Boundary.

namespace {

bool MovableStart(const Feature& f) { return f.kind != FeatureKind::kArc; }

void SetStart(Feature& f, Vec2 p) {
  if (f.kind == FeatureKind::kLine) f.a = p;
  if (f.kind == FeatureKind::kBezier && !f.points.empty()) f.points.front() = p;
}

void SetEnd(Feature& f, Vec2 p) {
  if (f.kind == FeatureKind::kLine) f.b = p;
  if (f.kind == FeatureKind::kBezier && !f.points.empty()) f.points.back() = p;
}

// JoinLoop makes consecutive features of a loop share their joint exactly
// where the gap is at most `tolerance`: a line or Bézier end moves onto an
// arc end (arcs stay), two movable ends meet at their midpoint.
void JoinLoop(std::vector<Feature>& fs, size_t begin, size_t end, double tolerance) {
  for (size_t i = begin; i < end; ++i) {
    Feature& f = fs[i];
    Feature& g = fs[i + 1 == end ? begin : i + 1];
    const Vec2 pe = EndPoint(f), ps = StartPoint(g);
    if (pe == ps || !(Distance(pe, ps) <= tolerance)) continue;
    const bool mf = MovableStart(f), mg = MovableStart(g);
    if (mf && mg) {
      const Vec2 j = (pe + ps) * 0.5;
      SetEnd(f, j);
      SetStart(g, j);
    } else if (mf) {
      SetEnd(f, ps);
    } else if (mg) {
      SetStart(g, pe);
    }
  }
}

// kMaxIndexDepth bounds the index tree's depth (median splits give
// log2(items / kLeafItems) + 1, far below it); Nearest's stack is sized by it.
constexpr int kMaxIndexDepth = 48;
constexpr uint32_t kLeafItems = 4;

// BuildIndexNode appends the node for items [begin, end) and its subtree to
// `nodes` (depth-first: the left child right after its parent) and returns
// its index. Inner nodes split their items at the median of the box centres
// along the wider axis of the centres' box.
template <class Item, class Node>
uint32_t BuildIndexNode(std::vector<Item>& items, uint32_t begin, uint32_t end, int depth,
                        std::vector<Node>* nodes) {
  const uint32_t id = static_cast<uint32_t>(nodes->size());
  nodes->push_back(Node{});
  auto centre = [](const Item& it) { return (it.box.min + it.box.max) * 0.5; };
  Box box, centres;
  for (uint32_t k = begin; k < end; ++k) {
    box.Extend(items[k].box);
    centres.Extend(centre(items[k]));
  }
  (*nodes)[id].box = box;
  if (end - begin <= kLeafItems || depth + 1 >= kMaxIndexDepth) {
    (*nodes)[id].begin = begin;
    (*nodes)[id].end = end;
    return id;
  }
  const bool by_x = centres.width() >= centres.height();
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                   [&](const Item& a, const Item& b) {
                     return by_x ? centre(a).x < centre(b).x : centre(a).y < centre(b).y;
                   });
  BuildIndexNode(items, begin, mid, depth + 1, nodes);
  const uint32_t right = BuildIndexNode(items, mid, end, depth + 1, nodes);
  (*nodes)[id].right = right;
  return id;
}

}  // namespace

Boundary Boundary::Build(const Pocket& pocket, double tolerance) {
  Boundary b;
  b.loop_begin_.assign(1, 0);
  std::vector<const Loop*> loops;
  loops.push_back(&pocket.boundary);
  for (const Loop& l : pocket.islands) loops.push_back(&l);
  for (uint32_t l = 0; l < loops.size(); ++l) {
    const size_t first = b.features_.size();
    for (size_t j = 0; j < loops[l]->segments.size(); ++j) {
      const Segment& seg = loops[l]->segments[j];
      if (FindDefect(seg, 0.0)) continue;  // unusable: only reachable without CheckPocket
      for (Feature& f : Decompose(seg, static_cast<uint32_t>(j))) {
        b.features_.push_back(std::move(f));
      }
    }
    const size_t last = b.features_.size();
    if (last > first) JoinLoop(b.features_, first, last, tolerance);
    // Orientation from the exact signed area (Green's theorem), relative to
    // the loop's first point for precision, closing any joint gaps.
    double area = 0.0;
    if (last > first) {
      const Vec2 origin = StartPoint(b.features_[first]);
      for (size_t i = first; i < last; ++i) {
        area += geometry_internal::AreaIntegral(b.features_[i], origin);
        const Vec2 e = EndPoint(b.features_[i]);
        const Vec2 s = StartPoint(b.features_[i + 1 == last ? first : i + 1]);
        area += 0.5 * Cross(e - origin, s - origin);
      }
    }
    const bool ccw = area > 0.0;
    b.region_on_left_.push_back(l == 0 ? ccw : !ccw);
    b.feature_loop_.resize(last, l);
    b.loop_begin_.push_back(static_cast<uint32_t>(last));
  }
  const uint32_t n = static_cast<uint32_t>(b.features_.size());
  Box all;
  std::vector<Box> boxes(n);
  for (uint32_t i = 0; i < n; ++i) {
    boxes[i] = BoundingBox(b.features_[i]);
    all.Extend(boxes[i]);
    if (b.feature_loop_[i] == 0) b.bounds_.Extend(boxes[i]);
  }
  if (n == 0) return b;

  // Index items: pieces of at most extent/64, boxes inflated by 1e-9·extent
  // so that rounding in the pieces never leaves a point of a feature outside.
  const double extent = std::max(all.width(), all.height());
  const double pad = 1e-9 * extent + 1e-300;
  std::vector<Box> pieces;
  for (uint32_t i = 0; i < n; ++i) {
    pieces.clear();
    const bool small = std::max(boxes[i].width(), boxes[i].height()) <= extent / 64.0;
    if (small) {
      pieces.push_back(boxes[i]);
    } else {
      geometry_internal::CoverBoxes(b.features_[i], extent / 64.0, &pieces);
    }
    for (const Box& box : pieces) {
      if (!box.empty()) b.index_items_.push_back({box.Inflated(pad), i});
    }
  }
  b.index_nodes_.reserve(2 * (b.index_items_.size() / kLeafItems + 1));
  BuildIndexNode(b.index_items_, 0, static_cast<uint32_t>(b.index_items_.size()), 0,
                 &b.index_nodes_);
  return b;
}

uint32_t Boundary::NextFeature(uint32_t feature) const {
  const LoopId l = feature_loop_[feature];
  return feature + 1 == loop_begin_[l + 1] ? loop_begin_[l] : feature + 1;
}

uint32_t Boundary::PreviousFeature(uint32_t feature) const {
  const LoopId l = feature_loop_[feature];
  return feature == loop_begin_[l] ? loop_begin_[l + 1] - 1 : feature - 1;
}

namespace {

// SquaredDistanceToBox is DistanceToBox squared, without hypot (the index
// compares squared distances: hypot costs more than the rest of a visit).
inline double SquaredDistanceToBox(Vec2 p, const Box& b) {
  const double dx = std::max(std::max(b.min.x - p.x, p.x - b.max.x), 0.0);
  const double dy = std::max(std::max(b.min.y - p.y, p.y - b.max.y), 0.0);
  return dx * dx + dy * dy;
}

}  // namespace

BoundaryPoint Boundary::Nearest(Vec2 q) const {
  if (std::optional<BoundaryPoint> p = NearestWithin(q, kInf)) return *p;
  BoundaryPoint none;  // no features
  none.point = q;
  none.distance = kInf;
  return none;
}

std::optional<BoundaryPoint> Boundary::NearestWithin(Vec2 q, double limit) const {
  return NearestWithinImpl<false>(q, limit, 0);
}

std::optional<BoundaryPoint> Boundary::NearestWithin(Vec2 q, double limit, LoopId skip) const {
  return NearestWithinImpl<true>(q, limit, skip);
}

// NearestWithinImpl is both NearestWithin: with kSkip, the features of loop
// `skip` are not measured (a separate instance, so that the plain query,
// the initialization's, pays nothing for it).
template <bool kSkip>
std::optional<BoundaryPoint> Boundary::NearestWithinImpl(Vec2 q, double limit, LoopId skip) const {
  if (!IsFinite(q)) {
    BoundaryPoint nan;
    nan.point = q;
    nan.distance = std::numeric_limits<double>::quiet_NaN();
    return nan;
  }
  if (index_nodes_.empty() || !(limit > 0.0)) return std::nullopt;
  // Branch and bound with the bound starting at `limit` rather than +inf:
  // the nearest point is the same whenever it is nearer than `limit`.
  BoundaryPoint best;
  best.point = q;
  best.distance = limit;
  bool found = false;
  // A small cache of measured features: a feature cut into several items is
  // measured once (usually).
  constexpr int kCache = 16;
  uint32_t cache[kCache];
  int cache_size = 0, cache_next = 0;
  struct Pending {
    uint32_t node;
    double bound;  // squared distance to the node's box
  };
  double best_sq = limit * limit;
  Pending stack[kMaxIndexDepth + 2];
  int top = 0;
  stack[top++] = {0, SquaredDistanceToBox(q, index_nodes_[0].box)};
  while (top > 0) {
    const Pending p = stack[--top];
    if (!(p.bound < best_sq)) continue;
    const IndexNode& node = index_nodes_[p.node];
    if (node.right == 0) {
      for (uint32_t k = node.begin; k < node.end; ++k) {
        const IndexItem& item = index_items_[k];
        if (!(SquaredDistanceToBox(q, item.box) < best_sq)) continue;
        if constexpr (kSkip) {
          if (feature_loop_[item.feature] == skip) continue;
        }
        bool seen = false;
        for (int c = 0; c < cache_size && !seen; ++c) seen = cache[c] == item.feature;
        if (seen) continue;
        cache[cache_next] = item.feature;
        cache_next = (cache_next + 1) % kCache;
        cache_size = std::min(cache_size + 1, kCache);
        const CurvePoint cp =
            geometry_internal::ClosestPointBelow(features_[item.feature], q, best.distance);
        if (cp.distance < best.distance) {
          best.feature = item.feature;
          best.t = cp.parameter;
          best.point = cp.point;
          best.distance = cp.distance;
          best_sq = cp.distance * cp.distance;
          found = true;
        }
      }
      continue;
    }
    const uint32_t a = p.node + 1, c = node.right;
    const double da = SquaredDistanceToBox(q, index_nodes_[a].box);
    const double dc = SquaredDistanceToBox(q, index_nodes_[c].box);
    // Push the farther child first so that the nearer one is searched first.
    if (da <= dc) {
      stack[top++] = {c, dc};
      stack[top++] = {a, da};
    } else {
      stack[top++] = {a, da};
      stack[top++] = {c, dc};
    }
  }
  if (!found) return std::nullopt;
  return best;
}

int Boundary::SideNearJoint(Vec2 q, const BoundaryPoint& at) const {
  if (features_.empty() || at.feature >= features_.size()) return -1;
  const Feature& f = features_[at.feature];
  const bool region_left = region_on_left(loop_of(at.feature));
  Vec2 n;
  if (at.t <= kJointT) {
    const Feature& prev = features_[PreviousFeature(at.feature)];
    n = LeftNormal(TangentAt(prev, 1.0)) + LeftNormal(TangentAt(f, 0.0));
  } else if (at.t >= 1.0 - kJointT) {
    const Feature& next = features_[NextFeature(at.feature)];
    n = LeftNormal(TangentAt(f, 1.0)) + LeftNormal(TangentAt(next, 0.0));
  }
  if (!(SquaredNorm(n) > 1e-24)) n = LeftNormal(TangentAt(f, at.t));
  const bool left = Dot(q - at.point, n) > 0.0;
  return left == region_left ? 1 : -1;
}

double Boundary::SignedDistance(Vec2 q) const {
  const BoundaryPoint at = Nearest(q);
  if (!(at.distance < kInf)) return -at.distance;
  return at.distance * Side(q, at);
}

}  // namespace pocketing
