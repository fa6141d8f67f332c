// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// feature_index.h: exact nearest-point queries against a growing set of
// features (a toolpath's lines and arcs), for coverage checks and links.
// Internal: callers outside core must not use it.
//
// The index is a dense grid of square buckets over a fixed box. A feature is
// listed in every bucket within one bucket of a sample of it (samples at most
// half a bucket apart, so every bucket the curve passes through is listed).
// Nearest() visits rings of buckets around the query's bucket, nearest first,
// and stops when the next ring is farther than the best distance found: ring
// r is at least (r - 1)·bucket away, so the answer is the exact global
// minimum (to the closest-point solver's tolerance, ~1e-12 relative) whatever
// the features' layout. Cost grows with the number of features within the
// answer's distance of q.

#ifndef POCKETING_CORE_INTERNAL_FEATURE_INDEX_H_
#define POCKETING_CORE_INTERNAL_FEATURE_INDEX_H_

#include <cstdint>
#include <limits>
#include <vector>

#include "core/geometry.h"
#include "core/vec2.h"

namespace pocketing::internal {

// NearestFeature is the answer of a query: the feature, its closest point and
// the distance; feature is kNoIndexedFeature (and distance +inf) when no
// feature is within the query's reach.
inline constexpr uint32_t kNoIndexedFeature = std::numeric_limits<uint32_t>::max();
struct NearestFeature {
  uint32_t feature = kNoIndexedFeature;
  CurvePoint point{0.0, {}, std::numeric_limits<double>::infinity()};
};

// FeatureIndex answers nearest-feature queries over features added one by
// one. Not thread-safe for concurrent Add; queries are const.
class FeatureIndex {
 public:
  // FeatureIndex covers `bounds` with buckets of side `bucket`, coarsened so
  // that neither axis has more than 1024 buckets. A feature that leaves the
  // box is kept on a list that every query measures, so answers are exact for
  // any feature and any query (only slower when many features are outside).
  FeatureIndex(const Box& bounds, double bucket);

  // Add appends a feature and returns its id (0, 1, ... in order).
  uint32_t Add(const Feature& feature);

  // Nearest returns the nearest point of any feature to q, or nothing when no
  // feature is within max_distance (+inf: no limit).
  NearestFeature Nearest(Vec2 q,
                         double max_distance = std::numeric_limits<double>::infinity()) const;

  // size returns the number of features added.
  uint32_t size() const { return static_cast<uint32_t>(features_.size()); }

  // feature returns feature `id`.
  const Feature& feature(uint32_t id) const { return features_[id]; }

 private:
  int64_t CellX(double x) const;
  int64_t CellY(double y) const;
  void Measure(uint32_t id, Vec2 q, double* best_distance, NearestFeature* best) const;

  Vec2 origin_;
  double bucket_ = 1.0;
  int64_t nx_ = 1;
  int64_t ny_ = 1;
  std::vector<Feature> features_;
  std::vector<std::vector<uint32_t>> buckets_;
  std::vector<uint32_t> outside_;  // features not within the box
  // The range of buckets that hold anything, so a query far from every
  // feature still ends.
  int64_t used_min_x_ = 0, used_max_x_ = -1, used_min_y_ = 0, used_max_y_ = -1;
};

}  // namespace pocketing::internal

#endif  // POCKETING_CORE_INTERNAL_FEATURE_INDEX_H_
