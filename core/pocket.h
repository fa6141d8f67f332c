// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocket.h: a pocket (one outer loop, any number of island loops), the checks
// that decide whether it can be machined, and Boundary, the prepared form the
// solver queries: every loop's smooth features, an index for nearest-point
// queries, and the region test.
//
// The machining region is the open set inside the outer loop and outside every
// island. Signed distances are positive in the region and negative outside it.
// Loop orientation does not matter on input; Boundary records each loop's.

#ifndef POCKETING_CORE_POCKET_H_
#define POCKETING_CORE_POCKET_H_

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/vec2.h"

namespace pocketing {

// Loop is a closed chain of segments: each starts where the previous one ends
// and the last ends where the first starts (within the pocket's tolerance).
struct Loop {
  std::vector<Segment> segments;
};

// Pocket is the area to clear: inside `boundary`, outside every island.
struct Pocket {
  Loop boundary;
  std::vector<Loop> islands;
};

// LoopId numbers the loops of a pocket: 0 is the boundary, 1 + i island i.
using LoopId = uint32_t;

// PocketDefect is a reason a pocket cannot be machined. `loop` and `segment`
// locate it (segment -1: the loop as a whole; loop -1: the pocket as a whole),
// `field` is the path below the segment in the API's naming (see
// SegmentDefect; empty when the segment or loop as a whole is meant) and
// `message` says what is wrong.
struct PocketDefect {
  int loop = -1;
  int segment = -1;
  std::string field;
  std::string message;
};

// CheckPocket returns every defect found, in a stable order (per loop: its
// segments, then closure, then self-intersection; then island placement):
//  - a loop with no segments, or a segment with a defect (FindDefect with
//    min_length = tolerance);
//  - a loop whose consecutive segments (or last and first) are more than
//    `tolerance` apart at the joint;
//  - a loop that intersects itself (two non-adjacent pieces closer than
//    tolerance / 2, or adjacent ones that overlap beyond their joint);
//  - an island not strictly inside the boundary, one that crosses or touches
//    (comes within tolerance of) the boundary or another island, or one
//    inside another island.
// An empty result means Boundary::Build() may be called. Cost: near-linear in
// the number of features (a uniform-grid broad phase), so 10^5 segments check
// in well under a second.
//
// Precisely (the implementation works on chords within tolerance/64 of the
// curves, so every distance threshold is exact to about tolerance/32):
//  - "pieces" are lines, arcs, polyline pieces, and whole cubic or NURBS
//    segments (however many spans they have); each is at least `tolerance`
//    long (FindDefect);
//  - two pieces of a loop that are not adjacent (not consecutive, cyclically)
//    and come closer than tolerance / 2 intersect the loop;
//  - a piece with itself or with an adjacent piece "overlaps beyond the
//    joint" when two of its points closer than tolerance / 2 are joined
//    along the loop by a path longer than their distance / sin(0.5°), i.e.
//    the loop folds back onto itself at an angle below 1° (this also catches
//    a cubic that crosses itself, and a cusp);
//  - checks that need a closed loop (self-intersection, placement) are
//    skipped for a loop with segment or closure defects; placement checks
//    are skipped for loops with any defect of their own; at most 8
//    self-intersection defects (distinct segment pairs) are reported per
//    loop, each located at the lower segment index of its pair;
//  - closure defects are located at the segment that starts at the gap;
//    contacts between loops are reported once per pair of loops, on the
//    island with the higher loop number, at its segment nearest the contact;
//    "inside another island" is reported on the inner island;
//  - a tolerance that is not positive and finite is one defect with loop -1,
//    segment -1, field "tolerance"; so are coordinates beyond 1e12·tolerance
//    or 1e100 (a double cannot resolve them to the tolerance), after which
//    nothing else is checked;
//  - work is bounded: the flattening is coarsened (so thresholds get less
//    exact) when it would take more than 2^21 chords, or more than 2^14 for
//    one feature (an arc of radius above ~1e6·tolerance); the search stops
//    after 2^16 close pairs (the report is capped anyway); and a pocket that
//    needs more than 2^27 chord-pair measurements (pieces piled up in one
//    place, or ~10^5 long walls closer than a grid cell) is refused with one
//    defect (loop -1, segment -1) instead of being checked for minutes.
std::vector<PocketDefect> CheckPocket(const Pocket& pocket, double tolerance);

// BoundaryPoint is a point of the pocket's boundary: the feature it lies on,
// the feature parameter, the position and the distance to the query point.
struct BoundaryPoint {
  uint32_t feature = 0;
  double t = 0.0;
  Vec2 point;
  double distance = 0.0;
};

// Boundary is a checked pocket prepared for distance queries. It is an
// immutable value, safe to share between threads.
class Boundary {
 public:
  // Build prepares a pocket for which CheckPocket returned no defect.
  // `tolerance` is the one CheckPocket used (joints closer than it are joined:
  // a line or Bézier end moves onto the neighbouring arc's end, or both move
  // to their midpoint). Loop orientation comes from the exact signed area
  // (Green's theorem on the features). Never fails: segments with defects are
  // skipped, so an unchecked pocket gives a Boundary that is safe to query
  // but may be meaningless.
  static Boundary Build(const Pocket& pocket, double tolerance);

  Boundary() = default;

  // features returns every loop's features, loop by loop, each loop's in
  // curve order.
  std::span<const Feature> features() const { return features_; }

  // loop_of returns the loop a feature belongs to.
  LoopId loop_of(uint32_t feature) const { return feature_loop_[feature]; }

  // loop_count returns 1 + the number of islands.
  uint32_t loop_count() const { return static_cast<uint32_t>(loop_begin_.size()) - 1; }

  // LoopFeatures returns the range [begin, end) of feature indices of a loop.
  std::pair<uint32_t, uint32_t> LoopFeatures(LoopId loop) const {
    return {loop_begin_[loop], loop_begin_[loop + 1]};
  }

  // NextFeature and PreviousFeature step along a loop, cyclically.
  uint32_t NextFeature(uint32_t feature) const;
  uint32_t PreviousFeature(uint32_t feature) const;

  // region_on_left reports, per loop, whether the machining region lies to the
  // left of the loop's direction of travel (true for a counter-clockwise
  // boundary and for a clockwise island).
  bool region_on_left(LoopId loop) const { return region_on_left_[loop] != 0; }

  // bounds returns the box of the outer loop (which contains every island).
  const Box& bounds() const { return bounds_; }

  // Nearest returns the closest boundary point to q over every feature of
  // every loop (the global minimum, exact to the closest-point solver's
  // tolerance). Uses the spatial index: cost grows with the number of features
  // near q, not with the total.
  BoundaryPoint Nearest(Vec2 q) const;

  // NearestWithin returns the closest boundary point to q when it is nearer
  // than `limit` (the point Nearest returns, to the closest-point solver's
  // tolerance: a spline's search stops by a path that depends on the bound),
  // and nothing otherwise. A q that
  // is not finite gets a point of NaN distance, as from Nearest: callers that
  // test "is anything nearer" treat it as an obstacle. Cheaper than Nearest
  // when the answer is nothing: the search prunes at `limit` from the start,
  // so it measures only the features within `limit` of q.
  std::optional<BoundaryPoint> NearestWithin(Vec2 q, double limit) const;

  // NearestWithin(q, limit, skip) is the same over every loop but `skip`
  // (the caller knows none of its features is nearer: a convex island seen
  // along a normal of its own). The index is walked the same way; the
  // skipped loop's features are not measured.
  std::optional<BoundaryPoint> NearestWithin(Vec2 q, double limit, LoopId skip) const;

  // Side returns +1 when q is on the region's side of the boundary near `at`
  // (the closest boundary point to q) and -1 otherwise. At a joint between two
  // features it uses the sum of the two unit normals (the pseudo-normal), which
  // is exact for the closest point of a corner. Meaningful when at.distance > 0.
  // Inline where the closest point is inside a line or an arc: the march's
  // initialization asks it of every node of its band.
  int Side(Vec2 q, const BoundaryPoint& at) const {
    if (at.feature < features_.size() && at.t > kJointT && at.t < 1.0 - kJointT &&
        features_[at.feature].kind != FeatureKind::kBezier) {
      // Away from joints, in closed form: q - at.point lies along the normal,
      // so for a line the side of its direction decides, and for an arc q is
      // left of the direction of travel when it is inside the circle and the
      // arc turns left (sweep > 0), or outside and it turns right.
      const Feature& f = features_[at.feature];
      const bool left =
          f.kind == FeatureKind::kLine
              ? Dot(q - at.point, LeftNormal(f.b - f.a)) > 0.0
              : (f.sweep_angle > 0.0) == (SquaredNorm(q - f.center) < f.radius * f.radius);
      return left == region_on_left(loop_of(at.feature)) ? 1 : -1;
    }
    return SideNearJoint(q, at);
  }

  // SignedDistance returns the signed distance from q to the boundary:
  // +distance in the region, -distance outside.
  double SignedDistance(Vec2 q) const;

  // InRegion reports whether q lies in the machining region (distance 0 counts
  // as outside).
  bool InRegion(Vec2 q) const { return SignedDistance(q) > 0.0; }

 private:
  std::vector<Feature> features_;
  std::vector<LoopId> feature_loop_;
  std::vector<uint32_t> loop_begin_ = {0};  // loop_count() + 1 entries
  // kJointT: Side treats a closest point this near a joint (in t) as the
  // joint, whose pseudo-normal decides.
  static constexpr double kJointT = 1e-9;
  template <bool kSkip>
  std::optional<BoundaryPoint> NearestWithinImpl(Vec2 q, double limit, LoopId skip) const;
  // SideNearJoint is Side where the closest point is a joint (or on a
  // Bézier span, or `at` names no feature).
  int SideNearJoint(Vec2 q, const BoundaryPoint& at) const;

  std::vector<uint8_t> region_on_left_;
  Box bounds_;

  // Spatial index: a bounding-volume hierarchy over pieces of the features
  // (lines and arcs cut into pieces at most 1/64 of the pocket's extent long,
  // Bézier spans subdivided until their control boxes fit, each piece's box
  // slightly inflated; small features are one piece). Nearest descends it
  // nearer child first and prunes every node whose box is farther than the
  // best distance found, so the answer is exact whatever the tree's shape and
  // the cost grows with the number of features near q. (A uniform bucket grid
  // was the first design; its cost grows with (distance to the boundary /
  // bucket size)^2, which is too slow for queries deep inside large pockets.)
  struct IndexItem {
    Box box;
    uint32_t feature = 0;
  };
  struct IndexNode {
    Box box;
    uint32_t begin = 0;  // leaf: items [begin, end)
    uint32_t end = 0;
    uint32_t right = 0;  // inner node: children at this + 1 and `right`; 0 for a leaf
  };
  std::vector<IndexItem> index_items_;
  std::vector<IndexNode> index_nodes_;
};

}  // namespace pocketing

#endif  // POCKETING_CORE_POCKET_H_
