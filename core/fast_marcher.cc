// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/fast_marcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace pocketing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr uint32_t kNotInHeap = std::numeric_limits<uint32_t>::max();

// How many nodes are made Alive between two polls of StopRequested.
constexpr uint64_t kStopPollInterval = 4096;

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

}  // namespace

FastMarcher::FastMarcher(const Grid& grid, Scheme scheme, std::span<const Feature> features)
    : grid_(grid), scheme_(scheme), boundary_features_(features) {
  const uint64_t n = grid_.node_count();
  value_.assign(n, kInf);
  state_.assign(n, kFar);
  heap_pos_.assign(n, kNotInHeap);
  if (scheme_ == Scheme::kExact) {
    feature_.assign(n, kNoFeature);
    feature_t_.assign(n, 0.0f);
  }
}

void FastMarcher::Seed(uint32_t node, double value, uint32_t feature, double t) {
  if (state_[node] == kAlive && std::abs(value_[node]) <= std::abs(value)) return;
  if (state_[node] != kAlive) seeds_.push_back(node);
  state_[node] = kAlive;
  value_[node] = value;
  if (scheme_ == Scheme::kExact) {
    feature_[node] = feature;
    feature_t_[node] = static_cast<float>(t);
  }
}

void FastMarcher::Start() {
  started_ = true;
  MarkOutside();
  for (uint32_t node : seeds_) {
    if (value_[node] > 0.0) {
      max_value_ = std::max(max_value_, value_[node]);
      AliveNeighbourUpdate(node);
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
        stack.push_back(n);
      }
    }
  };
  for (uint32_t node : seeds_) {
    if (value_[node] < 0.0) visit(node);
  }
  while (!stack.empty()) {
    const uint32_t node = stack.back();
    stack.pop_back();
    visit(node);
  }
}

double FastMarcher::front() const { return heap_.empty() ? kInf : value_[heap_[0]]; }

bool FastMarcher::MarchUntil(double limit, const StopRequested& stop) {
  if (!started_) Start();
  uint64_t since_poll = 0;
  while (!heap_.empty() && value_[heap_[0]] <= limit) {
    const uint32_t node = PopMin();
    state_[node] = kAlive;
    ++marched_;
    max_value_ = std::max(max_value_, value_[node]);
    AliveNeighbourUpdate(node);
    if (++since_poll == kStopPollInterval) {
      since_poll = 0;
      if (stop && stop()) return false;
    }
  }
  if (heap_.empty() && !finalized_) {
    // Whatever is still Far was never reached: outside the region.
    finalized_ = true;
    for (size_t i = 0; i < value_.size(); ++i) {
      if (state_[i] == kFar) value_[i] = kUnreached;
    }
  }
  return true;
}

void FastMarcher::AliveNeighbourUpdate(uint32_t node) {
  const uint32_t w = grid_.width;
  const uint32_t i = node % w;
  const uint32_t j = node / w;
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  uint32_t neighbours[8];
  int count = 0;
  if (has_w) neighbours[count++] = node - 1;
  if (has_e) neighbours[count++] = node + 1;
  if (has_s) neighbours[count++] = node - w;
  if (has_n) neighbours[count++] = node + w;
  if (scheme_ != Scheme::kAxis) {
    if (has_w && has_s) neighbours[count++] = node - w - 1;
    if (has_e && has_s) neighbours[count++] = node - w + 1;
    if (has_w && has_n) neighbours[count++] = node + w - 1;
    if (has_e && has_n) neighbours[count++] = node + w + 1;
  }
  for (int k = 0; k < count; ++k) {
    const uint32_t n = neighbours[k];
    if (state_[n] >= kAlive) continue;  // Alive or outside
    if (scheme_ == Scheme::kExact) {
      ExactUpdate(node, n);
    } else {
      const double t = EikonalUpdate(n);
      if (t < value_[n]) PushOrDecrease(n, t);
    }
  }
}

double FastMarcher::EikonalUpdate(uint32_t node) const {
  const uint32_t w = grid_.width;
  const uint32_t i = node % w;
  const uint32_t j = node / w;
  const bool has_w = i > 0, has_e = i + 1 < w, has_s = j > 0, has_n = j + 1 < grid_.height;
  auto alive = [&](bool exists, uint32_t n) {
    return exists && state_[n] == kAlive ? value_[n] : kInf;
  };
  const double h = grid_.h;
  double t = SolveTwoSided(std::min(alive(has_w, node - 1), alive(has_e, node + 1)),
                           std::min(alive(has_s, node - w), alive(has_n, node + w)), h);
  if (scheme_ == Scheme::kMultiStencil) {
    const double diag = SolveTwoSided(
        std::min(alive(has_w && has_s, node - w - 1), alive(has_e && has_n, node + w + 1)),
        std::min(alive(has_e && has_s, node - w + 1), alive(has_w && has_n, node + w - 1)),
        std::sqrt(2.0) * h);
    t = std::min(t, diag);
  }
  return t;
}

void FastMarcher::ExactUpdate(uint32_t from, uint32_t to) {
  const uint32_t f = feature_[from];
  if (f == kNoFeature || feature_[to] == f) return;
  const CurvePoint cp =
      ClosestPointNear(boundary_features_[f], grid_.PositionOf(to), feature_t_[from]);
  if (cp.distance < value_[to]) {
    feature_[to] = f;
    feature_t_[to] = static_cast<float>(cp.parameter);
    PushOrDecrease(to, cp.distance);
  }
}

void FastMarcher::PushOrDecrease(uint32_t node, double value) {
  value_[node] = value;
  if (state_[node] == kTrial) {
    SiftUp(heap_pos_[node]);
    return;
  }
  state_[node] = kTrial;
  heap_pos_[node] = static_cast<uint32_t>(heap_.size());
  heap_.push_back(node);
  SiftUp(heap_pos_[node]);
}

uint32_t FastMarcher::PopMin() {
  const uint32_t top = heap_[0];
  heap_pos_[top] = kNotInHeap;
  const uint32_t last = heap_.back();
  heap_.pop_back();
  if (!heap_.empty()) {
    heap_[0] = last;
    heap_pos_[last] = 0;
    SiftDown(0);
  }
  return top;
}

void FastMarcher::SiftUp(uint32_t pos) {
  const uint32_t node = heap_[pos];
  const double v = value_[node];
  while (pos > 0) {
    const uint32_t parent = (pos - 1) / 2;
    const uint32_t pn = heap_[parent];
    if (value_[pn] <= v) break;
    heap_[pos] = pn;
    heap_pos_[pn] = pos;
    pos = parent;
  }
  heap_[pos] = node;
  heap_pos_[node] = pos;
}

void FastMarcher::SiftDown(uint32_t pos) {
  const uint32_t size = static_cast<uint32_t>(heap_.size());
  const uint32_t node = heap_[pos];
  const double v = value_[node];
  while (true) {
    uint32_t child = 2 * pos + 1;
    if (child >= size) break;
    if (child + 1 < size && value_[heap_[child + 1]] < value_[heap_[child]]) ++child;
    const uint32_t cn = heap_[child];
    if (value_[cn] >= v) break;
    heap_[pos] = cn;
    heap_pos_[cn] = pos;
    pos = child;
  }
  heap_[pos] = node;
  heap_pos_[node] = pos;
}

uint64_t FastMarcher::MemoryBytes() const {
  return value_.capacity() * sizeof(double) + state_.capacity() +
         feature_.capacity() * sizeof(uint32_t) + feature_t_.capacity() * sizeof(float) +
         heap_pos_.capacity() * sizeof(uint32_t) + heap_.capacity() * sizeof(uint32_t) +
         seeds_.capacity() * sizeof(uint32_t);
}

}  // namespace pocketing
