// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fast_marcher.h: the fast marching method (Sethian; paper section 3.2) for
// |grad phi| = 1 on a grid, seeded by initialization.h.
//
// Nodes are Alive (final), Trial (in the narrow band, a tentative value in the
// heap) or Far. Seeds are Alive from the start. The march repeatedly makes the
// smallest Trial node Alive and updates its not-yet-Alive neighbours, so
// nodes become Alive in increasing order of phi. Only nodes with phi > 0 (the
// machining region) are ever marched: a seed with phi <= 0 is Alive but never
// updates a neighbour, and initialization guarantees (see there) that no
// region node is adjacent to an outside node except through seeds. Before
// the march starts, every node connected to a negative seed through non-seed
// nodes is marked kUnreached, so that a level contoured mid-march sees the
// outside as outside.
//
// The update of a Trial node n with spacing h, from its Alive neighbours:
//   kAxis (Eq. 4):      a = min(W, E), b = min(S, N);
//                       (T - a)^2 + (T - b)^2 = h^2 with T >= max(a, b), or
//                       T = min(a, b) + h when |a - b| >= h (one-sided).
//   kMultiStencil:      the same on the diagonals (Eq. 5) with spacing
//                       sqrt(2)·h, a = min(SW, NE), b = min(SE, NW); T is the
//                       smaller of the two stencils' solutions.
//   kExact:             every Alive neighbour m carries the boundary feature
//                       f(m) nearest to it (and its parameter); T is the exact
//                       Euclidean distance from n to the closest point of f(m),
//                       minimised over m (closest-point propagation, Tsai 2002).
//                       T is then the distance to an actual boundary point,
//                       never below the true distance.

#ifndef POCKETING_CORE_FAST_MARCHER_H_
#define POCKETING_CORE_FAST_MARCHER_H_

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/geometry.h"
#include "core/grid.h"
#include "core/toolpath.h"

namespace pocketing {

// kNoFeature marks a node that carries no boundary feature.
inline constexpr uint32_t kNoFeature = std::numeric_limits<uint32_t>::max();

// kUnreached is the value of a node the march never reaches (outside the
// region and not a seed).
inline constexpr double kUnreached = -std::numeric_limits<double>::infinity();

// FastMarcher solves phi on a grid. Usage: Seed() every initialized node,
// then MarchUntil() with increasing limits; values() is final for every node
// with value <= the last limit (and for every node once done()).
class FastMarcher {
 public:
  // FastMarcher prepares a march on `grid`. For Scheme::kExact, `features`
  // are the boundary features seeds refer to; they must outlive the marcher.
  FastMarcher(const Grid& grid, Scheme scheme, std::span<const Feature> features);

  FastMarcher(const FastMarcher&) = delete;
  FastMarcher& operator=(const FastMarcher&) = delete;

  // Seed makes `node` Alive with phi = value. For kExact, `feature` and `t`
  // are the closest boundary point's feature and parameter. Seeding the same
  // node twice keeps the smaller |value|. Call before the first MarchUntil.
  void Seed(uint32_t node, double value, uint32_t feature = kNoFeature, double t = 0.0);

  // MarchUntil makes Alive every node whose phi is <= limit (or all nodes
  // when limit is +inf). `stop` is polled every few thousand nodes; returns
  // false when it asked to stop, true otherwise.
  bool MarchUntil(double limit, const StopRequested& stop = nullptr);

  // front returns the smallest tentative value in the narrow band, +inf when
  // the band is empty. Every node not yet Alive will end with phi >= front().
  double front() const;

  // done reports whether every reachable node is Alive.
  bool done() const { return started_ && heap_.empty(); }

  // max_value returns the largest phi of any Alive node so far.
  double max_value() const { return max_value_; }

  // alive_count returns the number of nodes made Alive by marching (seeds
  // excluded).
  uint64_t marched_count() const { return marched_; }

  const Grid& grid() const { return grid_; }
  Scheme scheme() const { return scheme_; }

  // values returns phi per node (kUnreached where never reached, +inf for a
  // Trial/Far node not yet final).
  std::span<const double> values() const { return value_; }

  // features and feature_params return, per node, the boundary feature that
  // gave its value and that feature's parameter of the closest point (kExact
  // only; empty spans otherwise). Parameters are stored as float: they seed
  // Newton-Raphson, they are not the result (values are computed in double).
  std::span<const uint32_t> features() const { return feature_; }
  std::span<const float> feature_params() const { return feature_t_; }

  // MemoryBytes returns the bytes the marcher holds (arrays and heap).
  uint64_t MemoryBytes() const;

 private:
  enum State : uint8_t { kFar = 0, kTrial = 1, kAlive = 2, kOutside = 3 };

  void Start();
  void MarkOutside();
  void AliveNeighbourUpdate(uint32_t node);
  double EikonalUpdate(uint32_t node) const;
  void ExactUpdate(uint32_t from, uint32_t to);
  void PushOrDecrease(uint32_t node, double value);
  uint32_t PopMin();
  void SiftUp(uint32_t pos);
  void SiftDown(uint32_t pos);

  Grid grid_;
  Scheme scheme_;
  std::span<const Feature> boundary_features_;
  std::vector<double> value_;
  std::vector<uint8_t> state_;
  std::vector<uint32_t> feature_;
  std::vector<float> feature_t_;
  std::vector<uint32_t> heap_pos_;  // position in heap_, per node
  std::vector<uint32_t> heap_;      // node indices, a binary min-heap on value_
  std::vector<uint32_t> seeds_;
  bool started_ = false;
  bool finalized_ = false;
  double max_value_ = 0.0;
  uint64_t marched_ = 0;
};

}  // namespace pocketing

#endif  // POCKETING_CORE_FAST_MARCHER_H_
