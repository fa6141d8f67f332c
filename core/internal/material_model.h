// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// material_model.h: the material of a pocket on a raster, removed by the tool
// as it moves, and the radial engagement angle the tool meets. The one model
// the engagement-bounded plan chooses its levels with and the plan's
// engagement report is measured on (docs/design/engagement.md).
//
// Model. Square cells of side c over the pocket's box; a cell is material
// while its centre is inside the pocket (the outer loop's interior minus the
// islands', by the even-odd rule on the loops flattened within c/8) and no
// tool sweep has covered its centre. A move of the tool centre from a to b
// removes every cell whose centre is within R of the segment (the capsule,
// filled row by row in closed form).
//
// The recent path. The tool's circle is the edge of its own sweep: the
// points of its leading half are exactly R from the segment just cut, so
// the cells they fall in would be removed or not by the rounding of their
// centres (up to 20 degrees of arc next to the direction of travel at
// c = R/40). So the caller removes a move's capsule only once the tool is
// kRecentLag·sqrt(R·c) past it (then the leading half is more than c from
// it), and Engagement decides the points near the moves not yet removed
// exactly: a point is swept when it is strictly within R of one of them.
//
// Engagement at a tool centre x moving in unit direction t is the angle of the
// circle |y - x| = R, on its leading half (directions u with u·t >= 0), whose
// points lie in material: K = kEngagementSamples directions at the midpoints
// of equal angular steps, each looked up in its cell, the count times pi/K.
// For a straight cut at radial depth ae along a straight wall of material it
// is arccos(1 - ae/R).
//
// Error bound (radians; derived in docs/design/engagement.md). A cell's
// centre is at most c·sqrt(2)/2 from its points and the flattened loops are
// within c/8 of the curves (radii of curvature >= c), so the material the
// model sees is the true material's edge moved by at most
// e = c·(sqrt(2)/2 + 1/8), except along the recent path (exact). Where the
// circle crosses a straight front at engagement theta (the front at
// R·cos(theta) from the centre), moving the front by e moves the crossing by
// at most eps / sqrt(1 - (|cos theta| + eps)²) radians, eps = e/R (the mean
// value theorem on arccos), and never more than pi·sqrt(eps); the direction
// sampling adds at most pi/K. ErrorBound evaluates this per crossing. Where
// the circle is tangent to a wall (a pass at offset R) the arc next to the
// tangency is uncertain by up to pi·sqrt(eps) as well.
//
// Cost: memory one byte per cell; Engagement K lookups; RemoveSegment one
// closed-form interval and a memset per row the capsule spans (2R/c + |b - a|/c
// rows).

#ifndef POCKETING_CORE_INTERNAL_MATERIAL_MODEL_H_
#define POCKETING_CORE_INTERNAL_MATERIAL_MODEL_H_

#include <cstdint>
#include <span>
#include <vector>

#include "core/pocket.h"
#include "core/vec2.h"

namespace pocketing {

// kEngagementSamples is K, the directions on the leading half circle.
inline constexpr int kEngagementSamples = 360;

// kRecentLag: moves stay recent (not removed from the raster) until the
// tool is kRecentLag·sqrt(R·c) past them.
inline constexpr double kRecentLag = 2.0;

// SweptSegment is a move of the tool centre from a to b.
struct SweptSegment {
  Vec2 a;
  Vec2 b;
};

// MaterialModel is the material still to cut, on a raster (see above).
class MaterialModel {
 public:
  // MaterialModel rasterizes `boundary` for a tool of `tool_radius` with cells
  // of side `cell` (> 0), grown so that the raster has at most `max_cells`.
  MaterialModel(const Boundary& boundary, double tool_radius, double cell, uint64_t max_cells);

  // cell is the side c of a cell actually used.
  double cell() const { return cell_; }
  int width() const { return width_; }
  int height() const { return height_; }

  // Engagement returns the engagement angle, radians in [0, pi], of the tool
  // at `center` moving in unit direction `direction`, the moves in `recent`
  // (cut but not yet removed) decided exactly.
  double Engagement(Vec2 center, Vec2 direction, std::span<const SweptSegment> recent = {}) const;

  // RemoveSegment removes the material the tool sweeps moving from a to b.
  void RemoveSegment(Vec2 a, Vec2 b);

  // RemoveDisk removes the material within `radius` of `center` (a helix
  // entry's bore: the tool's sweep radius R - c plus the helix radius).
  void RemoveDisk(Vec2 center, double radius);

  // material_area is the area of the cells still material.
  double material_area() const;

  // ErrorBound returns the bound on |Engagement - true engagement| at one
  // front crossing, for a true engagement `theta` (radians), as above.
  double ErrorBound(double theta) const;

  // IsMaterial reports whether the cell holding p is material.
  bool IsMaterial(Vec2 p) const {
    const double fx = (p.x - origin_.x) * inv_cell_, fy = (p.y - origin_.y) * inv_cell_;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < width_ && fy < height_)) return false;
    return cells_[static_cast<size_t>(static_cast<int>(fy)) * width_ + static_cast<int>(fx)] != 0;
  }

 private:
  void FillRow(int row, double x0, double x1);

  double tool_radius_ = 0.0;
  double cell_ = 0.0;
  double inv_cell_ = 0.0;
  Vec2 origin_;
  int width_ = 0;
  int height_ = 0;
  std::vector<uint8_t> cells_;
  // cos_ and sin_ of the K sample angles, -pi/2 + (k + 1/2)·pi/K.
  std::vector<double> cos_;
  std::vector<double> sin_;
};

}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_MATERIAL_MODEL_H_
