// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// region.h: the region a drawing encloses, as pockets that never overlap.
//
// A drawing is a set of closed loops that may nest, touch, overlap or cross
// (a shadow outline, two overlapping rectangles, the same circle drawn
// twice). ResolveRegion computes the region they enclose under a stated fill
// rule by an exact boolean of the curves and returns it as pockets (one outer
// boundary, any number of islands) with disjoint interiors, each of which
// passes CheckPocket:
//
//  - Loops are grouped (LoopGroup). A group encloses the points its loops
//    enclose by the group's FillRule: kEvenOdd (a point is inside when a ray
//    from it crosses the group's loops an odd number of times; DXF, HATCH)
//    or kNonZero (the loops' winding numbers add up to a non-zero value; SVG's
//    default `fill-rule`). The groups' regions are then combined by a second
//    rule, `across_groups`: kNonZero is their union (a point is inside when
//    at least one group encloses it), kEvenOdd their symmetric difference (a
//    point is inside when an odd number of groups enclose it: an element
//    drawn inside another is a hole, as CAM programs read outline drawings).
//  - A loop drawn twice in one group (the same closed curve within
//    `tolerance`, in either direction, from any start: every sample of each,
//    at most max(tolerance, length / 512) apart, lies within `tolerance` of
//    the other) counts once, with a note; the first copy is kept. Copies in
//    different groups are not dropped (each group's rule needs its own
//    loops); their shared curve is classified once, as below.
//  - Crossings are found in closed form for line/line, line/arc and arc/arc
//    pairs and at `tolerance` for spline spans (subdivision to boxes below
//    tolerance / 4, then Newton on the exact curves); curves closer than
//    `tolerance` meet: an end point of one within `tolerance` of another
//    curve is a contact (T-junctions, shared corners), as are tangencies and
//    two crossings closer than `tolerance` (one contact). Curves are split
//    there, so every segment of the result is a piece of an input segment
//    (lines stay lines, arcs stay arcs with a sub-sweep, polyline pieces
//    become lines and arcs, spline spans are cut exactly by de Casteljau on
//    the homogeneous points and emitted as CubicBezier when the input was a
//    non-rational cubic, else as one-span Nurbs). A stretch that covers a
//    whole input segment is that segment (reversed when run backwards).
//  - Split points closer than `tolerance` are one vertex, so the result's
//    pieces are at least `tolerance` long; the joints of arcs and splines are
//    where their own curves are (within `tolerance` of the vertex), line ends
//    are moved onto the vertex.
//  - Stretches of different loops that join the same vertices and stay within
//    `tolerance` of each other (partly coincident edges, a loop touching
//    another along a curve) are merged and classified once: every loop's
//    winding number on each side comes from one ray cast off the stretch,
//    with the stretch's own loops counted exactly instead of sampled.
//  - Where the region pinches to a point, the outlines are chained so that
//    they do not cross there: separate pieces (the two L-shapes of two
//    crossing rectangles under even-odd, two squares touching at a corner)
//    become separate pockets touching at the point. A pinch inside one
//    pocket (a hole touching the outline or another hole at a point, which
//    even-odd gives often where loops cross) cannot be a pocket and is an
//    error naming the point and the loops.
//  - A loop that touches and crosses no other loop (and not itself) is
//    passed through unchanged (the same segments, bit for bit, in the same
//    direction, even when it ends up an island).
//  - Every pocket of the result passes CheckPocket(pocket, tolerance); when
//    one would not (a spike sharper than 1°, curves within `tolerance` that
//    do not meet), ResolveRegion fails with the defect, the point and the
//    loops instead.
//  - Not supported (an error or, for curves that almost coincide without
//    meeting, a CheckPocket failure): two spline spans that run together
//    within `tolerance` over a stretch (beyond 4096 close leaf pairs), a
//    single cubic or NURBS span that crosses itself.
//
// Units: lengths in the caller's unit; `tolerance` > 0 is the distance below
// which two curves are taken to meet.
//
// Example:
//   LoopGroup group;  // kEvenOdd
//   group.loops.push_back({RectangleLoop(0, 0, 10, 10), 0});
//   group.loops.push_back({RectangleLoop(5, 5, 15, 15), 1});
//   absl::StatusOr<Region> region = ResolveRegion({group}, 1e-3);
//   // Even-odd: two L-shaped pockets (the overlap is not inside) touching
//   // at (10, 5) and (5, 10); a note says where the outlines cross.

#ifndef POCKETING_CORE_REGION_H_
#define POCKETING_CORE_REGION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/pocket.h"
#include "core/vec2.h"

namespace pocketing {

// FillRule says which points a group of loops encloses (see the file comment).
enum class FillRule { kEvenOdd, kNonZero };

// RegionLoop is one closed loop of the input and the caller's id for it
// (`source`), which the result uses to say where each piece came from.
struct RegionLoop {
  Loop loop;
  uint32_t source = 0;
};

// LoopGroup is loops filled together by one rule.
struct LoopGroup {
  std::vector<RegionLoop> loops;
  FillRule rule = FillRule::kEvenOdd;
};

// SegmentOrigin says which input segment a result segment is (a piece of):
// the RegionLoop::source of its loop and the segment's index in that loop.
struct SegmentOrigin {
  uint32_t source = 0;
  uint32_t segment = 0;
  bool operator==(const SegmentOrigin&) const = default;
};

// RegionPocket is one pocket of the result. origins[0] holds one
// SegmentOrigin per segment of pocket.boundary, origins[1 + i] one per
// segment of pocket.islands[i].
struct RegionPocket {
  Pocket pocket;
  std::vector<std::vector<SegmentOrigin>> origins;
};

// RegionNote tells the caller of a change the resolution made to what was
// drawn: loops merged, cut or dropped. `where` is a point of the drawing
// where it happened (a crossing, a point of a duplicate loop), `sources` the
// input loops involved and `message` what was done, in words for a user.
struct RegionNote {
  Vec2 where;
  std::vector<uint32_t> sources;
  std::string message;
};

// Region is the resolved region: pockets ordered by the first input loop
// (groups in order, loops in order) that contributes to each boundary (ties:
// by the first segment, then parameter, it uses); each pocket's islands in
// the same order. Boundaries of pockets made by the resolution run
// counter-clockwise and their islands clockwise (the region on the left);
// loops passed through keep their own direction. Pockets have disjoint interiors: two
// may touch at isolated points (where outlines cross under even-odd, say),
// never along a curve, and no pocket contains a point of another's interior.
struct Region {
  std::vector<RegionPocket> pockets;
  std::vector<RegionNote> notes;
};

// ResolveRegion returns the region `groups` enclose (see the file comment).
// Every input loop must be closed (its joints within `tolerance`) and made of
// usable segments (FindDefect with min_length = tolerance). Sources need not
// be distinct; messages and notes name loops by them.
// Errors (INVALID_ARGUMENT, the message naming coordinates and sources): a
// tolerance that is not positive and finite; a loop with no segments, a
// defect or a gap; a pinch or another reason a valid pocket cannot be
// formed (above); work beyond the bounds: more than 2^20 features (smooth
// pieces, see Decompose), more than 2^20 contacts, more than 2^24 broad-phase
// grid entries or candidate pairs, more than 2^28 feature tests by the
// classification and nesting rays, more than 4096 pieces between one pair of
// vertices.
// Notes: a loop drawn twice; each pair of loops that cross or touch (the
// first point and how many, how it was resolved); loops that run together; a
// loop dropped because the region is on both or neither of its sides; a
// drawing that encloses nothing (every loop cancelled by its fill rule),
// which is not an error: the result has no pocket.
// Cost: the broad phase is a uniform grid over the features (near-linear for
// drawings whose features are spread out); each contact is O(1) for lines and
// arcs, a bounded subdivision for spline spans. Classification casts one ray
// per merged stretch and one per loop that meets nothing, each tested
// against every loop's box and the features of the loops it may cross, so it
// is O(m · (L + F_hit)) for m rays, L loops and F_hit features in the boxes
// the ray meets: quadratic in the number of loops in the worst case. A
// plate with 10^4 holes that meet nothing takes 10^8 box tests: 2.2 s of CPU
// in all, about 0.8 s of it the rays and 0.7 s the CheckPocket gate
// (RelWithDebInfo, the shared build machine; tests/core/region_test).
// Every result pocket is then checked with CheckPocket (near-linear).
// `across_groups` combines the groups' regions (see the file comment); with
// one group it has no effect.
absl::StatusOr<Region> ResolveRegion(const std::vector<LoopGroup>& groups, double tolerance,
                                     FillRule across_groups = FillRule::kNonZero);

}  // namespace pocketing

#endif  // POCKETING_CORE_REGION_H_
