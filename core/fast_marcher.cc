// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/fast_marcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <system_error>
#include <thread>
#include <utility>

namespace pocketing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The march prefetches the neighbours of the queue entry this many places
// ahead of the one it expands (on a large grid the rows above and below a
// node are rarely in cache, and the march waits on them otherwise).
constexpr size_t kPrefetchAhead = 8;

// How many nodes are made Alive between two polls of StopRequested.
constexpr uint64_t kStopPollInterval = 4096;

// The queue's buckets are h/16 wide: a node becomes Alive at most h/16
// before one of smaller value (see internal/band_queue.h; on the point
// source the values still solve the discrete equations to rounding, see
// fast_marcher_test.cc). The ring covers 4h, more than the band's sqrt(2)·h.
constexpr double kBucketsPerCell = 16.0;
constexpr uint32_t kRingBuckets = 64;

// SolveTwoSided solves the first-order upwind update of one stencil with
// neighbour values a = min over one axis, b = min over the other and spacing
// hh: the largest root of (T - a)^2 + (T - b)^2 = hh^2 when it is upwind of
// both (|a - b| < hh), else the one-sided T = min(a, b) + hh.
inline double SolveTwoSided(double a, double b, double hh) {
  if (a > b) std::swap(a, b);
  if (!(a < kInf)) return kInf;
  const double d = b - a;
  if (d >= hh) return a + hh;
  return 0.5 * (a + b + std::sqrt(2.0 * hh * hh - d * d));
}

// From this many nodes up, two threads set the arrays up (a thread costs
// about as much to start as faulting in a few hundred kilobytes).
constexpr uint64_t kNodesForTwoThreads = uint64_t{1} << 20;

// BucketReserve is how many entries each queue bucket reserves up front: a
// front crossing the whole grid holds about width + height nodes, spread
// over the kBucketsPerCell buckets of a cell with a few pushed twice.
size_t BucketReserve(const Grid& grid) {
  return std::min<size_t>((size_t{grid.width} + grid.height) / 4, size_t{1} << 16);
}

// The eight neighbours in a fixed order: W, E, S, N, then SW, SE, NW, NE.
constexpr int kDi[8] = {-1, 1, 0, 0, -1, 1, -1, 1};
constexpr int kDj[8] = {0, 0, -1, 1, -1, -1, 1, 1};

}  // namespace

FastMarcher::FastMarcher(const Grid& grid, Scheme scheme, std::span<const Feature> features)
    : grid_(grid),
      scheme_(scheme),
      boundary_features_(features),
      inv_width_(grid.width > 0 ? 1.0 / grid.width : 0.0),
      bucket_width_(grid.h > 0.0 && std::isfinite(grid.h) ? grid.h / kBucketsPerCell : 1.0),
      queue_(bucket_width_, kRingBuckets, BucketReserve(grid)) {
  const uint64_t n = grid_.node_count();
  value_ = internal::NodeArray<double>(n);
  state_ = internal::NodeArray<uint8_t>(n);  // zero: kFar
  if (scheme_ == Scheme::kExact) {
    // Not filled: a Far node's feature is never read (the state says Far),
    // and finalization writes kNoFeature where the march never came.
    feature_ = internal::NodeArray<uint32_t>(n);
    keep_params_ = std::any_of(features.begin(), features.end(),
                               [](const Feature& f) { return f.kind == FeatureKind::kBezier; });
    if (keep_params_) feature_t_ = internal::NodeArray<float>(n);  // zero: 0.0f
  }
  // Setting up is mostly the kernel zeroing the arrays' fresh pages on first
  // touch (on a virtual machine, backing them too: measured 0.5-1 GB/s), so
  // every page is touched here, by two threads on a large grid, rather than
  // by the seeding and the march one page at a time. The bytes written are
  // the values' +inf and zeros the kernel already put in the other arrays.
  auto prepare = [this](uint64_t begin, uint64_t end) {
    std::fill(value_.data() + begin, value_.data() + end, kInf);
    constexpr uint64_t kPage = 4096;
    for (uint64_t k = begin; k < end; k += kPage) state_[k] = kFar;
    if (!feature_.empty()) {
      for (uint64_t k = begin; k < end; k += kPage / sizeof(uint32_t)) feature_[k] = 0;
    }
    if (!feature_t_.empty()) {
      for (uint64_t k = begin; k < end; k += kPage / sizeof(float)) feature_t_[k] = 0.0f;
    }
  };
  if (n < kNodesForTwoThreads) {
    prepare(0, n);
    return;
  }
  const uint64_t half = n / 2 / 4096 * 4096;  // page-aligned for every array
  try {
    std::thread helper(prepare, half, n);
    prepare(0, half);
    helper.join();
  } catch (const std::system_error&) {
    // No thread to be had (only its construction throws): all of it here.
    prepare(0, n);
  }
}

void FastMarcher::Seed(uint32_t node, double value, uint32_t feature, double t) {
  if (state_[node] == kAlive && std::abs(value_[node]) <= std::abs(value)) return;
  if (state_[node] != kAlive) seeds_.push_back(node);
  if (value < 0.0) negative_seeds_.push_back(node);
  state_[node] = kAlive;
  value_[node] = value;
  if (scheme_ == Scheme::kExact) {
    feature_[node] = feature;
    if (keep_params_) feature_t_[node] = static_cast<float>(t);
  }
}

FastMarcher::BandWriter FastMarcher::band_writer() {
  BandWriter writer;
  writer.value_ = value_.data();
  writer.state_ = state_.data();
  writer.feature_ = feature_.data();
  writer.param_ = keep_params_ ? feature_t_.data() : nullptr;
  return writer;
}

void FastMarcher::AddBandSeeds(std::vector<uint32_t> expand, std::vector<uint32_t> negative,
                               double largest) {
  if (seeds_.empty()) {
    seeds_ = std::move(expand);
  } else {
    seeds_.insert(seeds_.end(), expand.begin(), expand.end());
  }
  if (negative_seeds_.empty()) {
    negative_seeds_ = std::move(negative);
  } else {
    negative_seeds_.insert(negative_seeds_.end(), negative.begin(), negative.end());
  }
  max_value_ = std::max(max_value_, largest);
}

void FastMarcher::Start() {
  started_ = true;
  for (uint32_t node : seeds_) {
    if (value_[node] > 0.0) {
      max_value_ = std::max(max_value_, value_[node]);
      Expand(node);
    }
  }
  seeds_.clear();
  seeds_.shrink_to_fit();
}

void FastMarcher::MarkOutside() {
  // Flood fill through Far nodes from every negative seed, over the same
  // eight-neighbourhood the march uses. Initialization's band separates the
  // region from the outside, so this never enters the region; it costs time
  // in proportion to the outside only.
  if (outside_marked_ || finalized_) return;
  outside_marked_ = true;
  const uint32_t w = grid_.width;
  const uint32_t hgt = grid_.height;
  std::vector<uint32_t> stack;
  auto visit = [&](uint32_t node) {
    const uint32_t i = node % w;
    const uint32_t j = node / w;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if ((di == 0 && dj == 0) || (di < 0 && i == 0) || (dj < 0 && j == 0) ||
            (di > 0 && i + 1 == w) || (dj > 0 && j + 1 == hgt)) {
          continue;
        }
        const uint32_t n = node + dj * static_cast<int64_t>(w) + di;
        if (state_[n] != kFar) continue;
        state_[n] = kOutside;
        value_[n] = kUnreached;
        if (scheme_ == Scheme::kExact) feature_[n] = kNoFeature;
        stack.push_back(n);
      }
    }
  };
  for (uint32_t node : negative_seeds_) visit(node);
  while (!stack.empty()) {
    const uint32_t node = stack.back();
    stack.pop_back();
    visit(node);
  }
}

double FastMarcher::front() const { return front_; }

bool FastMarcher::MarchUntil(double limit, const StopRequested& stop) {
  if (!started_) Start();
  uint64_t since_poll = 0;
  bool stopped = false;
  uint32_t node;
  while (queue_.Next(limit, value_.data(), &node)) {
    if (const uint32_t* ahead = queue_.Ahead(kPrefetchAhead)) Prefetch(*ahead);
    // The second entry of a node pushed twice comes out after it is Alive.
    if (state_[node] != kTrial) continue;
    const double value = value_[node];
    state_[node] = kAlive;
    ++marched_;
    max_value_ = std::max(max_value_, value);
    if (alive_log_ != nullptr && value >= alive_log_from_) alive_log_->push_back(node);
    Expand(node);
    if (++since_poll == kStopPollInterval) {
      since_poll = 0;
      if (stop && stop()) {
        stopped = true;
        break;
      }
    }
  }
  front_ = queue_.MinKey(value_.data(), [this](uint32_t n) { return state_[n] == kTrial; });
  if (stopped) return false;
  if (!(front_ < kInf) && !finalized_) {
    // The band is empty: whatever is still Far was never reached, it is
    // outside the region.
    finalized_ = true;
    queue_ = internal::BandQueue(bucket_width_, kRingBuckets);
    negative_seeds_ = {};
    const uint64_t n = grid_.node_count();
    for (uint64_t i = 0; i < n; ++i) {
      if (state_[i] != kFar) continue;
      value_[i] = kUnreached;
      if (scheme_ == Scheme::kExact) feature_[i] = kNoFeature;
    }
  }
  return true;
}

double FastMarcher::AxisSolution(uint32_t node, uint32_t i, uint32_t j) const {
  const uint32_t w = grid_.width;
  const double we =
      std::min(i > 0 ? StencilValue(node - 1) : kInf, i + 1 < w ? StencilValue(node + 1) : kInf);
  const double sn = std::min(j > 0 ? StencilValue(node - w) : kInf,
                             j + 1 < grid_.height ? StencilValue(node + w) : kInf);
  return SolveTwoSided(we, sn, grid_.h);
}

double FastMarcher::DiagonalSolution(uint32_t node, uint32_t i, uint32_t j) const {
  const uint32_t w = grid_.width;
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  const double sw_ne = std::min(has_w && has_s ? StencilValue(node - w - 1) : kInf,
                                has_e && has_n ? StencilValue(node + w + 1) : kInf);
  const double se_nw = std::min(has_e && has_s ? StencilValue(node - w + 1) : kInf,
                                has_w && has_n ? StencilValue(node + w - 1) : kInf);
  return SolveTwoSided(sw_ne, se_nw, std::sqrt(2.0) * grid_.h);
}

void FastMarcher::Prefetch(uint32_t node) const {
  // The rows above and below: each holds three of the eight neighbours (a
  // cache line holds 8 values, 64 states, 16 features), the node's own row
  // is usually warm from the entries before it. Prefetches never fault, so
  // an index off the grid is harmless; it is clamped only to stay within
  // the arrays' mappings.
  const uint64_t w = grid_.width;
  const uint64_t below = node >= w ? node - w : node;
  const uint64_t above = node + w < value_.size() ? node + w : node;
  __builtin_prefetch(&state_[below]);
  __builtin_prefetch(&state_[above]);
  __builtin_prefetch(&value_[below]);
  __builtin_prefetch(&value_[above]);
  if (!feature_.empty()) {
    __builtin_prefetch(&feature_[below]);
    __builtin_prefetch(&feature_[above]);
  }
}

void FastMarcher::Expand(uint32_t node) {
  const uint32_t w = grid_.width;
  // node / w through the reciprocal (exact after the correction: the
  // product is within one of the quotient), cheaper than a division.
  uint32_t j = static_cast<uint32_t>(static_cast<double>(node) * inv_width_);
  if (uint64_t{j} * w > node) {
    --j;
  } else if (uint64_t{j + 1} * w <= node) {
    ++j;
  }
  const uint32_t i = node - j * w;
  // Two nodes from the border, every neighbour's own stencil is on the grid.
  if (i - 2u < w - 4u && j - 2u < grid_.height - 4u) {
    ExpandInterior(node, i, j);
    return;
  }
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  // Neighbours in a fixed order: W, E, S, N, then SW, SE, NW, NE.
  struct Neighbour {
    uint32_t node, i, j;
  };
  Neighbour nb[8];
  int axis = 0;
  if (has_w) nb[axis++] = {node - 1, i - 1, j};
  if (has_e) nb[axis++] = {node + 1, i + 1, j};
  if (has_s) nb[axis++] = {node - w, i, j - 1};
  if (has_n) nb[axis++] = {node + w, i, j + 1};
  int count = axis;
  if (scheme_ != Scheme::kAxis) {
    if (has_w && has_s) nb[count++] = {node - w - 1, i - 1, j - 1};
    if (has_e && has_s) nb[count++] = {node - w + 1, i + 1, j - 1};
    if (has_w && has_n) nb[count++] = {node + w - 1, i - 1, j + 1};
    if (has_e && has_n) nb[count++] = {node + w + 1, i + 1, j + 1};
  }
  if (scheme_ == Scheme::kExact) {
    const uint32_t f = feature_[node];
    if (f == kNoFeature) return;
    for (int k = 0; k < count; ++k) {
      const Neighbour& n = nb[k];
      // A neighbour that carries f already has its distance to f.
      const uint8_t state = state_[n.node];
      if (state >= kAlive || (state == kTrial && feature_[n.node] == f)) continue;
      ExactUpdate(node, n.node, n.i, n.j, state);
    }
    return;
  }
  const bool multi = scheme_ == Scheme::kMultiStencil;
  for (int k = 0; k < count; ++k) {
    const Neighbour& n = nb[k];
    const uint8_t state = state_[n.node];
    if (state >= kAlive) continue;  // Alive or outside
    // Only the stencil `node` belongs to has changed, unless n has never
    // been solved (its first solution must see every Alive neighbour,
    // seeds that never expand included).
    const bool first = state == kFar;
    double t;
    if (k < axis) {
      t = AxisSolution(n.node, n.i, n.j);
      if (multi && first) t = std::min(t, DiagonalSolution(n.node, n.i, n.j));
    } else {
      const double diagonal = DiagonalSolution(n.node, n.i, n.j);
      t = first ? std::min(AxisSolution(n.node, n.i, n.j), diagonal) : diagonal;
    }
    Offer(n.node, t);
  }
}

void FastMarcher::ExactUpdate(uint32_t from, uint32_t to, uint32_t i, uint32_t j, uint8_t state) {
  const uint32_t f = feature_[from];
  const CurvePoint cp = ClosestPointNear(boundary_features_[f], grid_.Position(i, j),
                                         keep_params_ ? feature_t_[from] : 0.0f);
  if (state == kFar || cp.distance < value_[to]) {
    feature_[to] = f;
    if (keep_params_) feature_t_[to] = static_cast<float>(cp.parameter);
    Offer(to, cp.distance);
  }
}

void FastMarcher::ExpandInterior(uint32_t node, uint32_t i, uint32_t j) {
  // The same updates as Expand's, in the same order, without bounds checks.
  const int64_t w = grid_.width;
  int64_t offset[8];
  for (int k = 0; k < 8; ++k) offset[k] = kDj[k] * w + kDi[k];
  if (scheme_ == Scheme::kExact) {
    const uint32_t f = feature_[node];
    if (f == kNoFeature) return;
    const Feature& feature = boundary_features_[f];
    const float seed = keep_params_ ? feature_t_[node] : 0.0f;
    for (int k = 0; k < 8; ++k) {
      const uint32_t n = static_cast<uint32_t>(node + offset[k]);
      // A neighbour that carries f already has its distance to f.
      const uint8_t state = state_[n];
      if (state >= kAlive || (state == kTrial && feature_[n] == f)) continue;
      const CurvePoint cp = ClosestPointNear(feature, grid_.Position(i + kDi[k], j + kDj[k]), seed);
      if (state == kFar || cp.distance < value_[n]) {
        feature_[n] = f;
        if (keep_params_) feature_t_[n] = static_cast<float>(cp.parameter);
        Offer(n, cp.distance);
      }
    }
    return;
  }
  const double h = grid_.h;
  const double diagonal_h = std::sqrt(2.0) * h;
  auto axis = [&](uint32_t n) {
    return SolveTwoSided(std::min(StencilValue(n - 1), StencilValue(n + 1)),
                         std::min(StencilValue(static_cast<uint32_t>(n - w)),
                                  StencilValue(static_cast<uint32_t>(n + w))),
                         h);
  };
  auto diagonal = [&](uint32_t n) {
    return SolveTwoSided(std::min(StencilValue(static_cast<uint32_t>(n - w - 1)),
                                  StencilValue(static_cast<uint32_t>(n + w + 1))),
                         std::min(StencilValue(static_cast<uint32_t>(n - w + 1)),
                                  StencilValue(static_cast<uint32_t>(n + w - 1))),
                         diagonal_h);
  };
  const bool multi = scheme_ == Scheme::kMultiStencil;
  const int count = multi ? 8 : 4;
  for (int k = 0; k < count; ++k) {
    const uint32_t n = static_cast<uint32_t>(node + offset[k]);
    const uint8_t state = state_[n];
    if (state >= kAlive) continue;  // Alive or outside
    // As in Expand: only the stencil `node` belongs to has changed, unless n
    // has never been solved.
    const bool first = state == kFar;
    double t;
    if (k < 4) {
      t = axis(n);
      if (multi && first) t = std::min(t, diagonal(n));
    } else {
      const double d = diagonal(n);
      t = first ? std::min(axis(n), d) : d;
    }
    Offer(n, t);
  }
}

uint64_t FastMarcher::MemoryBytes() const {
  return value_.bytes() + state_.bytes() + feature_.bytes() + feature_t_.bytes() +
         queue_.MemoryBytes() + (seeds_.capacity() + negative_seeds_.capacity()) * sizeof(uint32_t);
}

}  // namespace pocketing
