// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/internal/material_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/geometry.h"

namespace pocketing {
namespace {

// Edge is one chord of a flattened loop, for the even-odd row fill.
struct Edge {
  Vec2 a;
  Vec2 b;
};

// Cover extends [lo, hi] by the x where the row y meets the segment p -> q.
void Cover(Vec2 p, Vec2 q, double y, double* lo, double* hi) {
  if ((p.y <= y && y <= q.y) || (q.y <= y && y <= p.y)) {
    const double dy = q.y - p.y;
    const double x = dy == 0.0 ? p.x : p.x + (y - p.y) / dy * (q.x - p.x);
    *lo = std::min({*lo, x, dy == 0.0 ? std::min(p.x, q.x) : x});
    *hi = std::max({*hi, x, dy == 0.0 ? std::max(p.x, q.x) : x});
  }
}

// CoverDisk extends [lo, hi] by the chord the row y cuts from the disk.
void CoverDisk(Vec2 c, double r, double y, double* lo, double* hi) {
  const double dy = y - c.y;
  if (dy * dy > r * r) return;
  const double half = std::sqrt(r * r - dy * dy);
  *lo = std::min(*lo, c.x - half);
  *hi = std::max(*hi, c.x + half);
}

}  // namespace

MaterialModel::MaterialModel(const Boundary& boundary, double tool_radius, double cell,
                             uint64_t max_cells)
    : tool_radius_(tool_radius) {
  const Box& box = boundary.bounds();
  const double w = std::max(box.width(), 1e-12), h = std::max(box.height(), 1e-12);
  cell_ = std::max(cell, std::sqrt(w * h / static_cast<double>(std::max<uint64_t>(max_cells, 4))));
  // Cells of side c with one spare on every side, so that lookups near the
  // walls never leave the raster for a point inside the box.
  width_ = static_cast<int>(std::ceil(w / cell_)) + 2;
  height_ = static_cast<int>(std::ceil(h / cell_)) + 2;
  while (static_cast<uint64_t>(width_) * static_cast<uint64_t>(height_) > max_cells &&
         max_cells >= 4) {
    cell_ *= 1.05;
    width_ = static_cast<int>(std::ceil(w / cell_)) + 2;
    height_ = static_cast<int>(std::ceil(h / cell_)) + 2;
  }
  inv_cell_ = 1.0 / cell_;
  origin_ = Vec2{box.min.x - cell_, box.min.y - cell_};
  cells_.assign(static_cast<size_t>(width_) * static_cast<size_t>(height_), 0);

  // Even-odd fill of the loops flattened within c/8 of their curves (chords
  // of length at most c: a sagitta c²/(8ρ) <= c/8 where the radius of
  // curvature ρ >= c).
  std::vector<Edge> edges;
  for (const Feature& f : boundary.features()) {
    const std::vector<double> ts = SampleParameters(f, cell_);
    Vec2 prev = PointAt(f, ts.front());
    for (size_t i = 1; i < ts.size(); ++i) {
      const Vec2 next = PointAt(f, ts[i]);
      edges.push_back({prev, next});
      prev = next;
    }
  }
  // Rows: crossings of the row's centre line, sorted; cells whose centres lie
  // between an odd and an even crossing are material.
  std::vector<std::vector<double>> crossings(static_cast<size_t>(height_));
  for (const Edge& e : edges) {
    const double ylo = std::min(e.a.y, e.b.y), yhi = std::max(e.a.y, e.b.y);
    const int j0 = std::max(0, static_cast<int>(std::ceil((ylo - origin_.y) * inv_cell_ - 0.5)));
    const int j1 =
        std::min(height_ - 1, static_cast<int>(std::floor((yhi - origin_.y) * inv_cell_ - 0.5)));
    for (int j = j0; j <= j1; ++j) {
      const double y = origin_.y + (j + 0.5) * cell_;
      // Half-open in y so that a vertex on the row counts once.
      if (!((e.a.y <= y && y < e.b.y) || (e.b.y <= y && y < e.a.y))) continue;
      crossings[j].push_back(e.a.x + (y - e.a.y) / (e.b.y - e.a.y) * (e.b.x - e.a.x));
    }
  }
  for (int j = 0; j < height_; ++j) {
    std::vector<double>& xs = crossings[j];
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int i0 =
          std::max(0, static_cast<int>(std::ceil((xs[k] - origin_.x) * inv_cell_ - 0.5)));
      const int i1 = std::min(
          width_ - 1, static_cast<int>(std::floor((xs[k + 1] - origin_.x) * inv_cell_ - 0.5)));
      if (i1 >= i0) {
        std::memset(&cells_[static_cast<size_t>(j) * width_ + i0], 1,
                    static_cast<size_t>(i1 - i0 + 1));
      }
    }
  }

  cos_.resize(kEngagementSamples);
  sin_.resize(kEngagementSamples);
  for (int k = 0; k < kEngagementSamples; ++k) {
    const double phi = -0.5 * std::numbers::pi + (k + 0.5) * std::numbers::pi / kEngagementSamples;
    cos_[k] = std::cos(phi);
    sin_[k] = std::sin(phi);
  }
}

double MaterialModel::Engagement(Vec2 center, Vec2 direction,
                                 std::span<const SweptSegment> recent) const {
  int count = 0;
  const double r = tool_radius_;
  // A point exactly R from the recent path (the leading half's points, from
  // the segment ending at the centre) is not removed: only points strictly
  // inside the sweep are, up to rounding.
  const double r2 = r * r * (1.0 - 1e-9);
  for (int k = 0; k < kEngagementSamples; ++k) {
    // u = direction rotated by phi_k.
    const Vec2 u{direction.x * cos_[k] - direction.y * sin_[k],
                 direction.x * sin_[k] + direction.y * cos_[k]};
    const Vec2 p{center.x + r * u.x, center.y + r * u.y};
    if (!IsMaterial(p)) continue;
    bool swept = false;
    for (const SweptSegment& s : recent) {
      const Vec2 d = s.b - s.a;
      const double len2 = SquaredNorm(d);
      const double t = len2 > 0.0 ? std::clamp(Dot(p - s.a, d) / len2, 0.0, 1.0) : 0.0;
      if (SquaredNorm(p - (s.a + d * t)) < r2) {
        swept = true;
        break;
      }
    }
    count += swept ? 0 : 1;
  }
  return count * std::numbers::pi / kEngagementSamples;
}

void MaterialModel::FillRow(int row, double x0, double x1) {
  const int i0 = std::max(0, static_cast<int>(std::ceil((x0 - origin_.x) * inv_cell_ - 0.5)));
  const int i1 =
      std::min(width_ - 1, static_cast<int>(std::floor((x1 - origin_.x) * inv_cell_ - 0.5)));
  if (i1 >= i0) {
    std::memset(&cells_[static_cast<size_t>(row) * width_ + i0], 0,
                static_cast<size_t>(i1 - i0 + 1));
  }
}

void MaterialModel::RemoveSegment(Vec2 a, Vec2 b) {
  const double r = tool_radius_;
  const Vec2 d = b - a;
  const double len = std::sqrt(SquaredNorm(d));
  // The capsule is convex: on each row it is one interval, the union of the
  // two end disks' chords and the rectangle's (the segment moved by ±R along
  // its normal).
  Vec2 n{0.0, 0.0};
  if (len > 0.0) n = Vec2{-d.y / len * r, d.x / len * r};
  const Vec2 p1 = a + n, p2 = b + n, p3 = b - n, p4 = a - n;
  const double ylo = std::min(a.y, b.y) - r, yhi = std::max(a.y, b.y) + r;
  const int j0 = std::max(0, static_cast<int>(std::ceil((ylo - origin_.y) * inv_cell_ - 0.5)));
  const int j1 =
      std::min(height_ - 1, static_cast<int>(std::floor((yhi - origin_.y) * inv_cell_ - 0.5)));
  for (int j = j0; j <= j1; ++j) {
    const double y = origin_.y + (j + 0.5) * cell_;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    CoverDisk(a, r, y, &lo, &hi);
    CoverDisk(b, r, y, &lo, &hi);
    if (len > 0.0) {
      Cover(p1, p2, y, &lo, &hi);
      Cover(p2, p3, y, &lo, &hi);
      Cover(p3, p4, y, &lo, &hi);
      Cover(p4, p1, y, &lo, &hi);
    }
    if (lo <= hi) FillRow(j, lo, hi);
  }
}

void MaterialModel::RemoveDisk(Vec2 center, double radius) {
  const int j0 =
      std::max(0, static_cast<int>(std::ceil((center.y - radius - origin_.y) * inv_cell_ - 0.5)));
  const int j1 = std::min(
      height_ - 1, static_cast<int>(std::floor((center.y + radius - origin_.y) * inv_cell_ - 0.5)));
  for (int j = j0; j <= j1; ++j) {
    const double y = origin_.y + (j + 0.5) * cell_;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    CoverDisk(center, radius, y, &lo, &hi);
    if (lo <= hi) FillRow(j, lo, hi);
  }
}

double MaterialModel::material_area() const {
  size_t count = 0;
  for (uint8_t c : cells_) count += c;
  return static_cast<double>(count) * cell_ * cell_;
}

double MaterialModel::ErrorBound(double theta) const {
  const double eps = cell_ * (std::numbers::sqrt2 / 2.0 + 1.0 / 8.0) / tool_radius_;
  const double a = std::abs(std::cos(theta)) + eps;
  // arccos moves by at most eps / sqrt(1 - a²) over [cos θ - eps, cos θ + eps]
  // while a < 1; near θ = 0 or pi, |arccos u - arccos v| <= pi·sqrt(|u - v|/2).
  const double crossing =
      a < 1.0 ? std::min(eps / std::sqrt(1.0 - a * a), std::numbers::pi * std::sqrt(eps))
              : std::numbers::pi * std::sqrt(eps);
  return crossing + std::numbers::pi / kEngagementSamples;
}

}  // namespace pocketing
