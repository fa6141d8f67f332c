// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fast_marcher.h: the fast marching method (Sethian; paper section 3.2) for
// |grad phi| = 1 on a grid, seeded by initialization.h.
//
// Nodes are Alive (final), Trial (in the narrow band, a tentative value in the
// queue) or Far. Seeds are Alive from the start. The march repeatedly makes
// the next Trial node Alive and updates its not-yet-Alive neighbours, so
// nodes become Alive in increasing order of phi (up to the queue's
// untidiness, below). Only nodes with phi > 0 (the machining region) are
// ever marched: a seed with phi <= 0 is Alive but never updates a neighbour,
// and initialization guarantees (see there) that no region node is adjacent
// to an outside node except through seeds, so the march never leaves the
// region. The outside is therefore not marked up front: its nodes stay Far
// (phi +inf) until the march ends and makes every Far node kUnreached, or
// until MarkOutside() marks them on request.
//
// The update of a Trial node n with spacing h, from its neighbours' values
// (kAxis and kMultiStencil: see "Inputs" below for which values):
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
//
// Inputs. kAxis and kMultiStencil read a neighbour's value when it is Alive
// (final) or Trial (tentative); Far and outside neighbours read +inf.
// Sethian reads Alive neighbours only. Reading Trial ones too is sound
// because T is nondecreasing in a and b and a two-sided T is >= max(a, b): a
// Trial value enters a stencil only when it is below T, it is never below
// its node's final value, so T is still never below the discrete solution,
// and it is never above what the same stencil gives from its Alive
// neighbours alone. What it saves is the second solve and push of most
// nodes: a node's first solve already sees the Trial neighbour that would
// otherwise lower it a moment later (kAxis: 2.0 pushes per marched node
// -> 1.0 on the point source, 1.14 -> 1.00 on Fig. 10). The values still
// solve the discrete equations to rounding (fast_marcher_test.cc,
// ValuesSolveTheDiscreteEquations).
//
// Order. The band is an untidy bucket queue (internal/band_queue.h): buckets
// of width h/16 in increasing order, first in first out within a bucket, so a
// node may become Alive up to h/16 before a Trial node of smaller value. That
// is the only departure from Sethian's exact order. On the point source it
// costs nothing measurable: the values still solve the discrete equations
// to rounding (ValuesSolveTheDiscreteEquations); kExact's values are
// distances to actual boundary points whatever the order. In exchange every
// queue operation is O(1). A bucket's order is not spatial, though: it is
// filled while the 16-23 buckets before it are swept, so it holds that many
// interleaved passes over the front (docs/performance.md, on what that costs a
// large grid).
//
// Work. When node m becomes Alive, a neighbour n re-solves only the stencil m
// belongs to (n's first update solves both, so that seeds, which never
// expand, are seen): the other stencil's Alive set has not changed since n
// last solved it, and n's tentative value already holds that solution (its
// Trial values may have dropped since; they are re-read when those nodes
// become Alive, which re-solves that stencil).
// kExact measures the distance to f(m) only when n does not carry f(m)
// already. Memory: 9 bytes per node (a double and a state byte), 13 for
// kExact (plus a feature index), 17 when the boundary has Bézier spans (plus
// a float parameter, their Newton seed), and the band; per node of the grid
// rounded up to whole groups of 8 rows (see Layout).
//
// Layout. The per-node arrays are stored in groups of eight rows
// (NodeLayout::Grouped, grid.h), not row-major. The queue's order is not
// spatial: consecutive pops are mostly far apart (on a 4001^2 point source,
// 87.5% of them more than 512 cells), so each pop reads lines of its own.
// Row-major, the neighbours above and below are a row away, three lines per
// pop that on a large grid have left the cache since the front last passed.
// Grouped, they are mostly in the node's own line of values (one column of
// 8 rows) and state (8 columns of 8 rows), so a pop reads fewer, and the
// march's time per node grows far less with the grid (docs/performance.md). The
// arithmetic and its order are the same as row-major, so the values are too.
// Callers see only node indices and NodeViews; slots stay inside.

#ifndef POCKETING_CORE_FAST_MARCHER_H_
#define POCKETING_CORE_FAST_MARCHER_H_

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/geometry.h"
#include "core/grid.h"
#include "core/internal/band_queue.h"
#include "core/internal/node_array.h"
#include "core/toolpath.h"

namespace pocketing {

// kNoFeature marks a node that carries no boundary feature.
inline constexpr uint32_t kNoFeature = std::numeric_limits<uint32_t>::max();

// kUnreached is the value of a node the march never reaches (outside the
// region and not a seed).
inline constexpr double kUnreached = -std::numeric_limits<double>::infinity();

// RetainMarchMemory sets how many bytes of per-node arrays (values, states,
// features: 13 bytes per node for kExact, 9 otherwise) the process may hold
// for marches, in use and kept from finished marches together, and returns
// what it kept beyond that to the kernel. A finished march's arrays are kept
// while they fit beside the arrays in use, and a later march reuses one that
// is at least its need and at most 1/8 more; a march that finds none to
// reuse first returns kept ones, oldest first, until its own fit. So
// retention never takes a process past the larger of the limit and what its
// running marches hold. Reusing mapped memory spares the kernel's zeroing
// and backing of fresh pages (internal/node_array.h). The default, 0, keeps
// nothing: a one-shot caller's arrays go back when its march ends. Arrays
// under 2 MiB are never kept. Thread-safe; results never depend on it.
void RetainMarchMemory(size_t bytes);

// RetainedMarchMemory returns the bytes kept from finished marches now.
size_t RetainedMarchMemory();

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

  // FastMarcher needs NodeLayout::Grouped(grid).slot_count() < 2^32 (slots
  // and node indices are 32-bit); GenerateToolpath refuses larger grids.

  // Seed makes `node` Alive with phi = value. For kExact, `feature` and `t`
  // are the closest boundary point's feature and parameter. Seeding the same
  // node twice keeps the smaller |value|. Call before the first MarchUntil.
  void Seed(uint32_t node, double value, uint32_t feature = kNoFeature, double t = 0.0);

  // BandWriter seeds nodes in place, for initialization's wide exact band
  // (SeedExactBand, initialization.h), which is filled row by row from
  // several threads at once: writers on different threads must write
  // different nodes. A node written is Alive with phi = value and carries
  // `feature` (and `t`, kept as float where feature_params() are kept). The
  // marcher only learns which written nodes to expand from AddBandSeeds.
  class BandWriter {
   public:
    // Put writes node (i, j).
    void Put(uint32_t i, uint32_t j, double value, uint32_t feature, double t) const {
      const uint64_t slot = layout_.Slot(i, j);
      value_[slot] = value;
      state_[slot] = kAlive;
      feature_[slot] = feature;
      if (param_ != nullptr) param_[slot] = static_cast<float>(t);
    }

   private:
    friend class FastMarcher;
    NodeLayout layout_;
    double* value_ = nullptr;
    uint8_t* state_ = nullptr;
    uint32_t* feature_ = nullptr;
    float* param_ = nullptr;
  };

  // band_writer returns a BandWriter for this marcher. kExact only; use it
  // before the first MarchUntil.
  BandWriter band_writer();

  // AddBandSeeds finishes seeding through BandWriter: `expand` are the
  // positive written nodes that may have a neighbour outside the band (they
  // are expanded when the march starts, in this order), `negative` the
  // written nodes with phi < 0 (MarkOutside floods from them) and `largest`
  // the largest value written.
  void AddBandSeeds(std::vector<uint32_t> expand, std::vector<uint32_t> negative, double largest);

  // MarchUntil makes Alive every node whose phi is <= limit (or all nodes
  // when limit is +inf). `stop` is polled every few thousand nodes; returns
  // false when it asked to stop, true otherwise.
  bool MarchUntil(double limit, const StopRequested& stop = nullptr);

  // front returns the smallest tentative value in the narrow band, +inf when
  // the band is empty. Every node not yet Alive will end with phi >= front()
  // (for kExact, within one diagonal below it: a closest point can be nearer
  // to a node than to the neighbour that passed it on).
  double front() const;

  // MarkOutside sets every node connected to a negative seed through Far
  // nodes (over the eight-neighbourhood) to kUnreached now, so that a field
  // read mid-march sees the outside as outside. Idempotent; costs time in
  // proportion to the outside.
  void MarkOutside();

  // reached reports whether the march has come to `node` yet: a seed, a
  // Trial or an Alive node, or one marked outside.
  bool reached(uint32_t node) const { return state_[layout_.SlotOf(node)] != kFar; }

  // done reports whether every reachable node is Alive.
  bool done() const { return finalized_; }

  // max_value returns the largest phi of any Alive node so far.
  double max_value() const { return max_value_; }

  // alive_count returns the number of nodes made Alive by marching (seeds
  // excluded).
  uint64_t marched_count() const { return marched_; }

  const Grid& grid() const { return grid_; }
  Scheme scheme() const { return scheme_; }

  // values returns phi per node: final for Alive nodes, the tentative value
  // for Trial nodes, +inf for Far ones; once done(), kUnreached wherever the
  // march never came.
  NodeView<double> values() const { return {value_.data(), layout_}; }

  // features and feature_params return, per node, the boundary feature that
  // gave its value and that feature's parameter of the closest point (kExact
  // only; empty spans otherwise). Unspecified for a node not reached() until
  // done() (then kNoFeature). Parameters are stored as float: they seed
  // Newton-Raphson, they are not the result (values are computed in double).
  // They are kept only when some feature is a Bézier span: closest points on
  // lines and arcs are closed form and ignore the seed, so without Bézier
  // spans feature_params() is empty and the march saves 4 bytes per node.
  NodeView<uint32_t> features() const { return {feature_.data(), layout_}; }
  NodeView<float> feature_params() const { return {feature_t_.data(), layout_}; }

  // MemoryBytes returns the bytes the marcher holds (arrays and queue).
  uint64_t MemoryBytes() const;

  // LogAliveFrom makes every later MarchUntil append to `*log` each node it
  // makes Alive whose phi is >= `from`, in the order they become Alive;
  // nullptr stops logging. The toolpath uses it to find the grid cells near a
  // level without scanning the grid. `log` must outlive the logging.
  void LogAliveFrom(std::vector<uint32_t>* log, double from) {
    alive_log_ = log;
    alive_log_from_ = from;
  }

 private:
  enum State : uint8_t { kFar = 0, kTrial = 1, kAlive = 2, kOutside = 3 };

  // Inside the marcher a node is known by its slot (where NodeLayout::
  // Grouped stores it), not its index; these convert.
  uint32_t SlotAt(uint32_t i, uint32_t j) const {
    return static_cast<uint32_t>(layout_.Slot(i, j));
  }
  void Split(uint32_t slot, uint32_t* i, uint32_t* j) const {
    // slot = 8·(g·width + i) + r for node (i, 8g + r). q / width through the
    // reciprocal (exact after the correction: the product is within one of
    // the quotient), cheaper than a division.
    const uint32_t q = slot >> NodeLayout::kGroupShift;
    const uint32_t w = grid_.width;
    uint32_t g = static_cast<uint32_t>(static_cast<double>(q) * inv_width_);
    if (uint64_t{g} * w > q) {
      --g;
    } else if (uint64_t{g + 1} * w <= q) {
      ++g;
    }
    *i = q - g * w;
    *j = g * NodeLayout::kGroupRows + (slot & (NodeLayout::kGroupRows - 1));
  }
  // The offsets from a slot in row r of its group (r = slot mod 8) to the
  // node below and above: within the group the next slot, across groups
  // the next group's (8·width - 7 slots on).
  uint32_t Down(uint32_t r) const { return r == 0 ? group_step_ : 1; }
  uint32_t Up(uint32_t r) const { return r == NodeLayout::kGroupRows - 1 ? group_step_ : 1; }

  void Start();
  // Prefetch asks the memory system for the lines around `slot`.
  void Prefetch(uint32_t slot) const;
  // Expand updates the neighbours of `slot`, node (i, j), which has just
  // become Alive.
  void Expand(uint32_t slot, uint32_t i, uint32_t j);
  // StencilValue returns what a stencil reads at `slot` (see "Inputs"
  // above): its value when it is Trial or Alive, +inf when it is Far or
  // outside. The state is tested first so that the value of a Far node, a
  // line the front has not reached and likely not in cache, is not loaded.
  double StencilValue(uint32_t slot) const {
    return static_cast<uint8_t>(state_[slot] - kTrial) <= kAlive - kTrial
               ? value_[slot]
               : std::numeric_limits<double>::infinity();
  }
  // AxisSolution and DiagonalSolution solve one stencil at node (i, j).
  double AxisSolution(uint32_t i, uint32_t j) const;
  double DiagonalSolution(uint32_t i, uint32_t j) const;
  // Offer lowers the tentative value of a node in `state` (kFar or kTrial,
  // as the caller just read it) to t when t is smaller, queueing it, and
  // reports whether it did. A Far node's value is +inf, so it is not loaded:
  // on a large grid a Far node's line is often not in cache yet, and a load
  // that misses holds the march up where a store does not (pinned, 1.6e7-
  // node point source, exact: 6-7% less time per node; docs/performance.md).
  bool Offer(uint32_t slot, uint8_t state, double t) {
    if (state == kFar) {
      if (!(t < std::numeric_limits<double>::infinity())) return false;
      state_[slot] = kTrial;
    } else if (!(t < value_[slot])) {
      return false;
    }
    value_[slot] = t;
    queue_.Push(t, slot);
    return true;
  }
  // OfferExact is Offer for kExact: the node takes feature f, and the
  // closest point's parameter where parameters are kept, with the value.
  void OfferExact(uint32_t slot, uint8_t state, uint32_t f, const CurvePoint& cp) {
    if (!Offer(slot, state, cp.distance)) return;
    feature_[slot] = f;
    if (keep_params_) feature_t_[slot] = static_cast<float>(cp.parameter);
  }
  void ExactUpdate(uint32_t from, uint32_t to, uint32_t i, uint32_t j, uint8_t state);
  // ExpandInterior is Expand for a node none of whose eight neighbours is
  // off the grid (every node of a pocket's region: see kGridMargin).
  void ExpandInterior(uint32_t slot, uint32_t i, uint32_t j);
  // ExpandStencils is ExpandInterior's kAxis (kMulti false) and
  // kMultiStencil loop over the neighbours at `offset` (rows `row`).
  template <bool kMulti>
  void ExpandStencils(uint32_t slot, const int64_t* offset, const uint32_t* row);

  Grid grid_;
  NodeLayout layout_;
  uint32_t group_step_;  // 8·width - 7: see Down() and Up()
  Scheme scheme_;
  std::span<const Feature> boundary_features_;
  internal::NodeArray<double> value_;
  internal::NodeArray<uint8_t> state_;
  internal::NodeArray<uint32_t> feature_;
  internal::NodeArray<float> feature_t_;
  bool keep_params_ = false;  // kExact with a Bézier feature (see feature_params)
  double inv_width_;          // 1 / grid width, for Split
  double bucket_width_;
  internal::BandQueue queue_;
  std::vector<uint32_t> seeds_;           // slots
  std::vector<uint32_t> negative_seeds_;  // slots
  bool outside_marked_ = false;
  std::vector<uint32_t>* alive_log_ = nullptr;
  double alive_log_from_ = 0.0;
  double front_ = std::numeric_limits<double>::infinity();
  bool started_ = false;
  bool finalized_ = false;
  double max_value_ = 0.0;
  uint64_t marched_ = 0;
};

}  // namespace pocketing

#endif  // POCKETING_CORE_FAST_MARCHER_H_
