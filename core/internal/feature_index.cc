// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/internal/feature_index.h"

#include <algorithm>
#include <cmath>

namespace pocketing::internal {

FeatureIndex::FeatureIndex(const Box& bounds, double bucket) {
  const Box b = bounds.empty() ? Box{{0.0, 0.0}, {1.0, 1.0}} : bounds;
  const double extent = std::max({b.width(), b.height(), 1e-300});
  bucket_ = std::isfinite(bucket) && bucket > 0.0 ? bucket : extent;
  bucket_ = std::max(bucket_, extent / 1024.0);
  origin_ = b.min;
  nx_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.width() / bucket_)) + 1);
  ny_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.height() / bucket_)) + 1);
  buckets_.resize(static_cast<size_t>(nx_ * ny_));
}

// CellX and CellY return a coordinate's bucket, -1 when it is outside the box
// (or not finite).
int64_t FeatureIndex::CellX(double x) const {
  const double c = std::floor((x - origin_.x) / bucket_);
  return c >= 0.0 && c < static_cast<double>(nx_) ? static_cast<int64_t>(c) : -1;
}

int64_t FeatureIndex::CellY(double y) const {
  const double c = std::floor((y - origin_.y) / bucket_);
  return c >= 0.0 && c < static_cast<double>(ny_) ? static_cast<int64_t>(c) : -1;
}

void FeatureIndex::Measure(uint32_t id, Vec2 q, double* best_distance, NearestFeature* best) const {
  const Feature& f = features_[id];
  const CurvePoint cp =
      f.kind == FeatureKind::kBezier ? ClosestPoint(f, q) : ClosestPointNear(f, q, 0.0);
  if (cp.distance <= *best_distance &&
      (best->feature == kNoIndexedFeature || cp.distance < best->point.distance)) {
    best->feature = id;
    best->point = cp;
    *best_distance = cp.distance;
  }
}

uint32_t FeatureIndex::Add(const Feature& feature) {
  const uint32_t id = static_cast<uint32_t>(features_.size());
  features_.push_back(feature);
  std::vector<int64_t> cells;
  for (double t : SampleParameters(feature, 0.5 * bucket_)) {
    const Vec2 p = PointAt(feature, t);
    const int64_t ci = CellX(p.x), cj = CellY(p.y);
    // Points between samples are within a quarter bucket of one.
    const double q = 0.25 * bucket_;
    if (ci < 0 || cj < 0 || CellX(p.x - q) < 0 || CellX(p.x + q) < 0 || CellY(p.y - q) < 0 ||
        CellY(p.y + q) < 0) {
      outside_.push_back(id);
      return id;
    }
    for (int64_t dj = -1; dj <= 1; ++dj) {
      for (int64_t di = -1; di <= 1; ++di) {
        const int64_t i = ci + di, j = cj + dj;
        if (i < 0 || j < 0 || i >= nx_ || j >= ny_) continue;
        cells.push_back(j * nx_ + i);
      }
    }
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  for (int64_t c : cells) {
    buckets_[static_cast<size_t>(c)].push_back(id);
    const int64_t i = c % nx_, j = c / nx_;
    if (used_max_x_ < used_min_x_) {
      used_min_x_ = used_max_x_ = i;
      used_min_y_ = used_max_y_ = j;
    } else {
      used_min_x_ = std::min(used_min_x_, i);
      used_max_x_ = std::max(used_max_x_, i);
      used_min_y_ = std::min(used_min_y_, j);
      used_max_y_ = std::max(used_max_y_, j);
    }
  }
  return id;
}

NearestFeature FeatureIndex::Nearest(Vec2 q, double max_distance) const {
  NearestFeature best;
  double best_distance = max_distance;
  for (uint32_t id : outside_) Measure(id, q, &best_distance, &best);
  if (used_max_x_ < used_min_x_) return best;
  // The query's bucket, unclamped: a query outside the box still measures
  // ring distances correctly against the (clamped) border buckets.
  const auto qi = static_cast<int64_t>(std::floor((q.x - origin_.x) / bucket_));
  const auto qj = static_cast<int64_t>(std::floor((q.y - origin_.y) / bucket_));
  const int64_t reach = std::max({std::abs(qi - used_min_x_), std::abs(qi - used_max_x_),
                                  std::abs(qj - used_min_y_), std::abs(qj - used_max_y_)});
  auto visit = [&](int64_t i, int64_t j) {
    if (i < used_min_x_ || i > used_max_x_ || j < used_min_y_ || j > used_max_y_) return;
    for (uint32_t id : buckets_[static_cast<size_t>(j * nx_ + i)]) {
      const Feature& f = features_[id];
      const CurvePoint cp =
          f.kind == FeatureKind::kBezier ? ClosestPoint(f, q) : ClosestPointNear(f, q, 0.0);
      if (cp.distance <= best_distance &&
          (best.feature == kNoIndexedFeature || cp.distance < best.point.distance)) {
        best.feature = id;
        best.point = cp;
        best_distance = cp.distance;
      }
    }
  };
  for (int64_t r = 0; r <= reach; ++r) {
    // A feature point lies in a bucket where the feature is listed, so one
    // not yet found is in a bucket of ring >= r, at least (r - 1) buckets
    // from q.
    if (r >= 1 && static_cast<double>(r - 1) * bucket_ > best_distance) break;
    if (r == 0) {
      visit(qi, qj);
      continue;
    }
    for (int64_t i = qi - r; i <= qi + r; ++i) {
      visit(i, qj - r);
      visit(i, qj + r);
    }
    for (int64_t j = qj - r + 1; j <= qj + r - 1; ++j) {
      visit(qi - r, j);
      visit(qi + r, j);
    }
  }
  return best;
}

}  // namespace pocketing::internal
