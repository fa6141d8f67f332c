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
// ahead of the one it expands (on a large grid the lines around a node are
// rarely in cache, and the march waits on them otherwise).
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

void RetainMarchMemory(size_t bytes) { internal::RetainNodeMemory(bytes); }

size_t RetainedMarchMemory() { return internal::RetainedNodeMemory(); }

FastMarcher::FastMarcher(const Grid& grid, Scheme scheme, std::span<const Feature> features)
    : grid_(grid),
      layout_(NodeLayout::Grouped(grid)),
      group_step_(NodeLayout::kGroupRows * grid.width - (NodeLayout::kGroupRows - 1)),
      scheme_(scheme),
      boundary_features_(features),
      inv_width_(grid.width > 0 ? 1.0 / grid.width : 0.0),
      bucket_width_(grid.h > 0.0 && std::isfinite(grid.h) ? grid.h / kBucketsPerCell : 1.0),
      queue_(bucket_width_, kRingBuckets, BucketReserve(grid)) {
  const uint64_t n = layout_.slot_count();
  // Retained mappings are reused when the process keeps them
  // (RetainNodeMemory); such an array starts with its last march's contents.
  constexpr internal::NodeMemory kReuse = internal::NodeMemory::kMayReuse;
  value_ = internal::NodeArray<double>(n, kReuse);
  state_ = internal::NodeArray<uint8_t>(n, kReuse);  // zero: kFar
  if (scheme_ == Scheme::kExact) {
    // Never cleared: a Far node's feature is never read (the state says
    // Far), and finalization writes kNoFeature where the march never came.
    feature_ = internal::NodeArray<uint32_t>(n, kReuse);
    keep_params_ = std::any_of(features.begin(), features.end(),
                               [](const Feature& f) { return f.kind == FeatureKind::kBezier; });
    if (keep_params_) feature_t_ = internal::NodeArray<float>(n, kReuse);  // zero: 0.0f
  }
  // Setting up is mostly the kernel zeroing the arrays' fresh pages on first
  // touch (on a virtual machine, backing them too: measured 0.5-1 GB/s), so
  // every page is touched here, by two threads on a large grid, rather than
  // by the seeding and the march one page at a time. The bytes written are
  // the values' +inf and, in fresh arrays, zeros the kernel already put
  // there; a retained array's states and parameters are cleared instead.
  // (Empty arrays, the features and parameters of other schemes, are
  // no-ops: ZeroRange and TouchPages clamp to the array's size.)
  auto prepare = [this](uint64_t begin, uint64_t end) {
    std::fill(value_.data() + begin, value_.data() + end, kInf);
    static_assert(kFar == 0);
    state_.ZeroRange(begin, end);
    if (feature_.zeroed()) feature_.TouchPages(begin, end);
    feature_t_.ZeroRange(begin, end);  // zero: 0.0f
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
  const uint32_t slot = static_cast<uint32_t>(layout_.SlotOf(node));
  if (state_[slot] == kAlive && std::abs(value_[slot]) <= std::abs(value)) return;
  if (state_[slot] != kAlive) seeds_.push_back(slot);
  if (value < 0.0) negative_seeds_.push_back(slot);
  state_[slot] = kAlive;
  value_[slot] = value;
  if (scheme_ == Scheme::kExact) {
    feature_[slot] = feature;
    if (keep_params_) feature_t_[slot] = static_cast<float>(t);
  }
}

FastMarcher::BandWriter FastMarcher::band_writer() {
  BandWriter writer;
  writer.layout_ = layout_;
  writer.value_ = value_.data();
  writer.state_ = state_.data();
  writer.feature_ = feature_.data();
  writer.param_ = keep_params_ ? feature_t_.data() : nullptr;
  return writer;
}

void FastMarcher::AddBandSeeds(std::vector<uint32_t> expand, std::vector<uint32_t> negative,
                               double largest) {
  for (uint32_t& node : expand) node = static_cast<uint32_t>(layout_.SlotOf(node));
  for (uint32_t& node : negative) node = static_cast<uint32_t>(layout_.SlotOf(node));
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
  for (uint32_t slot : seeds_) {
    if (value_[slot] > 0.0) {
      max_value_ = std::max(max_value_, value_[slot]);
      uint32_t i, j;
      Split(slot, &i, &j);
      Expand(slot, i, j);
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
  auto visit = [&](uint32_t slot) {
    uint32_t i, j;
    Split(slot, &i, &j);
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if ((di == 0 && dj == 0) || (di < 0 && i == 0) || (dj < 0 && j == 0) ||
            (di > 0 && i + 1 == w) || (dj > 0 && j + 1 == hgt)) {
          continue;
        }
        const uint32_t n = SlotAt(i + di, j + dj);
        if (state_[n] != kFar) continue;
        state_[n] = kOutside;
        value_[n] = kUnreached;
        if (scheme_ == Scheme::kExact) feature_[n] = kNoFeature;
        stack.push_back(n);
      }
    }
  };
  for (uint32_t slot : negative_seeds_) visit(slot);
  while (!stack.empty()) {
    const uint32_t slot = stack.back();
    stack.pop_back();
    visit(slot);
  }
}

double FastMarcher::front() const { return front_; }

inline void FastMarcher::Prefetch(uint32_t slot) const {
  // The lines the expansion of `slot` reads: the values of its column and
  // of the columns either side (slot - 8, slot, slot + 8: a line each), its
  // states (8 columns in a line), the features of those columns (two in a
  // line), and at a group's first or last row the next group's lines too.
  // Prefetches never fault, so a slot off the grid is harmless; it is
  // clamped only to stay within the arrays' mappings.
  constexpr uint32_t kColumn = NodeLayout::kGroupRows;
  const uint64_t last = value_.size() - 1;
  const uint32_t r = slot & (NodeLayout::kGroupRows - 1);
  const uint64_t west = slot >= kColumn ? slot - kColumn : slot;
  const uint64_t east = std::min<uint64_t>(slot + kColumn, last);
  __builtin_prefetch(&state_[slot]);
  __builtin_prefetch(&value_[west]);
  __builtin_prefetch(&value_[slot]);
  __builtin_prefetch(&value_[east]);
  if (!feature_.empty()) {
    __builtin_prefetch(&feature_[west]);
    __builtin_prefetch(&feature_[east]);
  }
  if (r == 0 || r == NodeLayout::kGroupRows - 1) {
    const uint64_t other = r == 0 ? (slot >= group_step_ ? slot - group_step_ : slot)
                                  : std::min<uint64_t>(slot + group_step_, last);
    __builtin_prefetch(&state_[other]);
    __builtin_prefetch(&value_[other]);
    if (!feature_.empty()) __builtin_prefetch(&feature_[other]);
  }
}

bool FastMarcher::MarchUntil(double limit, const StopRequested& stop) {
  if (!started_) Start();
  uint64_t since_poll = 0;
  bool stopped = false;
  uint32_t slot;
  while (queue_.Next(limit, value_.data(), &slot)) {
    if (const uint32_t* ahead = queue_.Ahead(kPrefetchAhead)) Prefetch(*ahead);
    // The second entry of a node pushed twice comes out after it is Alive.
    if (state_[slot] != kTrial) continue;
    const double value = value_[slot];
    state_[slot] = kAlive;
    ++marched_;
    max_value_ = std::max(max_value_, value);
    uint32_t i, j;
    Split(slot, &i, &j);
    if (alive_log_ != nullptr && value >= alive_log_from_) {
      alive_log_->push_back(grid_.Index(i, j));
    }
    Expand(slot, i, j);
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
    const uint64_t n = layout_.slot_count();  // padding slots too: harmless
    for (uint64_t i = 0; i < n; ++i) {
      if (state_[i] != kFar) continue;
      value_[i] = kUnreached;
      if (scheme_ == Scheme::kExact) feature_[i] = kNoFeature;
    }
  }
  return true;
}

double FastMarcher::AxisSolution(uint32_t i, uint32_t j) const {
  const uint32_t w = grid_.width;
  const double we = std::min(i > 0 ? StencilValue(SlotAt(i - 1, j)) : kInf,
                             i + 1 < w ? StencilValue(SlotAt(i + 1, j)) : kInf);
  const double sn = std::min(j > 0 ? StencilValue(SlotAt(i, j - 1)) : kInf,
                             j + 1 < grid_.height ? StencilValue(SlotAt(i, j + 1)) : kInf);
  return SolveTwoSided(we, sn, grid_.h);
}

double FastMarcher::DiagonalSolution(uint32_t i, uint32_t j) const {
  const uint32_t w = grid_.width;
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  const double sw_ne = std::min(has_w && has_s ? StencilValue(SlotAt(i - 1, j - 1)) : kInf,
                                has_e && has_n ? StencilValue(SlotAt(i + 1, j + 1)) : kInf);
  const double se_nw = std::min(has_e && has_s ? StencilValue(SlotAt(i + 1, j - 1)) : kInf,
                                has_w && has_n ? StencilValue(SlotAt(i - 1, j + 1)) : kInf);
  return SolveTwoSided(sw_ne, se_nw, std::sqrt(2.0) * grid_.h);
}

void FastMarcher::Expand(uint32_t slot, uint32_t i, uint32_t j) {
  const uint32_t w = grid_.width;
  // Two nodes from the border, every neighbour's own stencil is on the grid.
  if (i - 2u < w - 4u && j - 2u < grid_.height - 4u) {
    ExpandInterior(slot, i, j);
    return;
  }
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  // Neighbours in a fixed order: W, E, S, N, then SW, SE, NW, NE.
  struct Neighbour {
    uint32_t i, j;
  };
  Neighbour nb[8];
  int axis = 0;
  if (has_w) nb[axis++] = {i - 1, j};
  if (has_e) nb[axis++] = {i + 1, j};
  if (has_s) nb[axis++] = {i, j - 1};
  if (has_n) nb[axis++] = {i, j + 1};
  int count = axis;
  if (scheme_ != Scheme::kAxis) {
    if (has_w && has_s) nb[count++] = {i - 1, j - 1};
    if (has_e && has_s) nb[count++] = {i + 1, j - 1};
    if (has_w && has_n) nb[count++] = {i - 1, j + 1};
    if (has_e && has_n) nb[count++] = {i + 1, j + 1};
  }
  if (scheme_ == Scheme::kExact) {
    const uint32_t f = feature_[slot];
    if (f == kNoFeature) return;
    for (int k = 0; k < count; ++k) {
      const Neighbour& n = nb[k];
      const uint32_t to = SlotAt(n.i, n.j);
      // A neighbour that carries f already has its distance to f.
      const uint8_t state = state_[to];
      if (state >= kAlive || (state == kTrial && feature_[to] == f)) continue;
      ExactUpdate(slot, to, n.i, n.j, state);
    }
    return;
  }
  const bool multi = scheme_ == Scheme::kMultiStencil;
  for (int k = 0; k < count; ++k) {
    const Neighbour& n = nb[k];
    const uint32_t to = SlotAt(n.i, n.j);
    const uint8_t state = state_[to];
    if (state >= kAlive) continue;  // Alive or outside
    // Only the stencil `slot` belongs to has changed, unless n has never
    // been solved (its first solution must see every Alive neighbour,
    // seeds that never expand included).
    const bool first = state == kFar;
    double t;
    if (k < axis) {
      t = AxisSolution(n.i, n.j);
      if (multi && first) t = std::min(t, DiagonalSolution(n.i, n.j));
    } else {
      const double diagonal = DiagonalSolution(n.i, n.j);
      t = first ? std::min(AxisSolution(n.i, n.j), diagonal) : diagonal;
    }
    Offer(to, state, t);
  }
}

void FastMarcher::ExactUpdate(uint32_t from, uint32_t to, uint32_t i, uint32_t j, uint8_t state) {
  const uint32_t f = feature_[from];
  const CurvePoint cp = ClosestPointNear(boundary_features_[f], grid_.Position(i, j),
                                         keep_params_ ? feature_t_[from] : 0.0f);
  OfferExact(to, state, f, cp);
}

void FastMarcher::ExpandInterior(uint32_t slot, uint32_t i, uint32_t j) {
  // The same updates as Expand's, in the same order, without bounds checks.
  // Slot arithmetic of the grouped layout: W and E are 8 slots away (one
  // column), S and N one slot, or a group away (Down, Up) at a group's
  // edge rows; a neighbour's own S and N depend on its row r.
  constexpr uint32_t kRows = NodeLayout::kGroupRows;
  constexpr uint32_t kColumn = kRows;
  const uint32_t r = slot & (kRows - 1);
  const uint32_t r_below = (r - 1) & (kRows - 1), r_above = (r + 1) & (kRows - 1);
  const int64_t down = Down(r), up = Up(r);
  const int64_t column = kColumn;
  const int64_t offset[8] = {-column,        column,         -down,       up,
                             -down - column, -down + column, up - column, up + column};
  const uint32_t row[8] = {r, r, r_below, r_above, r_below, r_below, r_above, r_above};
  if (scheme_ == Scheme::kExact) {
    const uint32_t f = feature_[slot];
    if (f == kNoFeature) return;
    const Feature& feature = boundary_features_[f];
    const float seed = keep_params_ ? feature_t_[slot] : 0.0f;
    for (int k = 0; k < 8; ++k) {
      const uint32_t n = static_cast<uint32_t>(slot + offset[k]);
      // A neighbour that carries f already has its distance to f.
      const uint8_t state = state_[n];
      if (state >= kAlive || (state == kTrial && feature_[n] == f)) continue;
      const CurvePoint cp = ClosestPointNear(feature, grid_.Position(i + kDi[k], j + kDj[k]), seed);
      OfferExact(n, state, f, cp);
    }
    return;
  }
  if (scheme_ == Scheme::kMultiStencil) {
    ExpandStencils<true>(slot, offset, row);
  } else {
    ExpandStencils<false>(slot, offset, row);
  }
}

template <bool kMulti>
void FastMarcher::ExpandStencils(uint32_t slot, const int64_t* offset, const uint32_t* row) {
  // A template on the scheme, so that the neighbour loop's count is a
  // constant and the loop unrolls.
  constexpr uint32_t kColumn = NodeLayout::kGroupRows;
  const double h = grid_.h;
  const double diagonal_h = std::sqrt(2.0) * h;
  // axis and diagonal solve the stencils of slot n in row rn of its group.
  auto axis = [&](uint32_t n, uint32_t rn) {
    const uint32_t below = n - Down(rn), above = n + Up(rn);
    return SolveTwoSided(std::min(StencilValue(n - kColumn), StencilValue(n + kColumn)),
                         std::min(StencilValue(below), StencilValue(above)), h);
  };
  auto diagonal = [&](uint32_t n, uint32_t rn) {
    const uint32_t below = n - Down(rn), above = n + Up(rn);
    return SolveTwoSided(std::min(StencilValue(below - kColumn), StencilValue(above + kColumn)),
                         std::min(StencilValue(below + kColumn), StencilValue(above - kColumn)),
                         diagonal_h);
  };
  constexpr int kCount = kMulti ? 8 : 4;
#pragma GCC unroll 8
  for (int k = 0; k < kCount; ++k) {
    const uint32_t n = static_cast<uint32_t>(slot + offset[k]);
    const uint8_t state = state_[n];
    if (state >= kAlive) continue;  // Alive or outside
    // As in Expand: only the stencil `slot` belongs to has changed, unless n
    // has never been solved.
    const bool first = state == kFar;
    double t;
    if (k < 4) {
      t = axis(n, row[k]);
      if (kMulti && first) t = std::min(t, diagonal(n, row[k]));
    } else {
      const double d = diagonal(n, row[k]);
      t = first ? std::min(axis(n, row[k]), d) : d;
    }
    Offer(n, state, t);
  }
}

uint64_t FastMarcher::MemoryBytes() const {
  return value_.bytes() + state_.bytes() + feature_.bytes() + feature_t_.bytes() +
         queue_.MemoryBytes() + (seeds_.capacity() + negative_seeds_.capacity()) * sizeof(uint32_t);
}

}  // namespace pocketing
