// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// order_probe: how much of the point-source exact march's growth with N is
// the order its queue hands it the nodes in (issue 7, docs/performance.md). It
// marches the point source with FastMarcher (kExact, or kAxis), logs the
// order nodes became Alive (LogAliveFrom), and replays that order over fresh
// per-node arrays of the marcher's layout (NodeLayout::Grouped: values, states,
// features), doing at each node only the memory work of a pop: read its
// value and feature, read its eight neighbours' states (summed, so no branch
// depends on them), write its state. No closest points, no queue, no
// branches on the data: what is left is the cost of the lines, in order.
//
// Orders replayed:
//   march          as the queue gave them (buckets h/16 wide, FIFO within);
//   bucket_sorted  the same buckets, each sorted by slot (memory order);
//   sorted         every node by slot (one sweep through memory, the floor);
//   shuffled       a fixed pseudo-random permutation (the ceiling).
// The bucket a node came out of is its value's bucket, or the bucket being
// taken when that is later (a key below the current bucket joins it).
//
// Usage: order_probe --side N [--axis | --check]
//   Prints one JSON line per order: ns per node of the replay (best of 3)
//   and the fraction of consecutive nodes whose values share a 64-byte line.
//   --axis logs the order of a kAxis march instead (timing only: its log
//   starts with a few nodes next to the source, reached late because a
//   seed of value 0 is never expanded, that break the check below).
//   --check exits 1 unless the exact march's log holds every marched node
//   once and no node became Alive more than one bucket width (h/16) below a
//   node before it: the untidy queue's one guarantee (internal/band_queue.h).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include "core/fast_marcher.h"
#include "core/grid.h"
#include "core/internal/node_array.h"
#include "tests/testing/fixtures.h"

namespace {

using pocketing::FastMarcher;
using pocketing::Feature;
using pocketing::Grid;
using pocketing::NodeLayout;
using pocketing::Scheme;
using pocketing::Vec2;
using pocketing::internal::NodeArray;

// The march's bucket width in cells (FastMarcher's kBucketsPerCell).
constexpr double kBucketsPerCell = 16.0;

struct Log {
  Grid grid;                     // the point source's, as marched
  std::vector<uint32_t> slots;   // in the order they became Alive
  std::vector<int64_t> buckets;  // the bucket each came out of
  uint64_t marched = 0;          // FastMarcher::marched_count()
  double worst_inversion = 0.0;  // max over k of (max value before k) - value[k]
  double bucket_width = 0.0;
};

Log MarchAndLog(uint32_t side, Scheme scheme) {
  const double box = 50.0, h = box / (side - 1);
  const Vec2 source{25.0, 25.0};
  const Feature point = pocketing::testing::PointSourceFeature(source);
  const Grid grid = pocketing::testing::PointSourceGrid(box, h);
  FastMarcher marcher(grid, scheme, std::span<const Feature>(&point, 1));
  pocketing::testing::SeedPointSource(marcher, source);
  std::vector<uint32_t> order;
  marcher.LogAliveFrom(&order, -std::numeric_limits<double>::infinity());
  marcher.MarchUntil(std::numeric_limits<double>::infinity());
  Log log;
  log.grid = grid;
  log.marched = marcher.marched_count();
  log.bucket_width = h / kBucketsPerCell;
  const NodeLayout layout = NodeLayout::Grouped(grid);
  int64_t current = std::numeric_limits<int64_t>::min();
  double highest = -std::numeric_limits<double>::infinity();
  for (uint32_t node : order) {
    const double v = marcher.values()[node];
    current = std::max(current, static_cast<int64_t>(std::floor(v / log.bucket_width)));
    log.slots.push_back(static_cast<uint32_t>(layout.SlotOf(node)));
    log.buckets.push_back(current);
    log.worst_inversion = std::max(log.worst_inversion, highest - v);
    highest = std::max(highest, v);
  }
  return log;
}

// Replay does a pop's memory work at every slot of `order`, three times on
// fresh arrays, and returns the best time per node in ns.
double Replay(const std::vector<uint32_t>& order, const Grid& grid) {
  const NodeLayout layout = NodeLayout::Grouped(grid);
  const uint64_t n = layout.slot_count();
  const int64_t step = int64_t{NodeLayout::kGroupRows} * grid.width - (NodeLayout::kGroupRows - 1);
  const int64_t column = NodeLayout::kGroupRows;
  double best = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 3; ++round) {
    NodeArray<double> value(n);
    NodeArray<uint8_t> state(n);
    NodeArray<uint32_t> feature(n);
    // Every page faulted in before the clock starts (on this VM a fault
    // costs microseconds: a 1e5-node grid's 4 KiB pages would dominate).
    std::fill(value.data(), value.data() + n, 1.0);
    state.TouchPages(0, n);
    feature.TouchPages(0, n);
    uint64_t sum = 0;
    const auto start = std::chrono::steady_clock::now();
    for (uint32_t slot : order) {
      const uint32_t r = slot & (NodeLayout::kGroupRows - 1);
      const int64_t down = r == 0 ? step : 1, up = r == NodeLayout::kGroupRows - 1 ? step : 1;
      const int64_t offset[8] = {-column,        column,         -down,       up,
                                 -down - column, -down + column, up - column, up + column};
      sum += static_cast<uint64_t>(value[slot]) + feature[slot];
      for (int k = 0; k < 8; ++k) {
        const int64_t m = static_cast<int64_t>(slot) + offset[k];
        // Grid edges: the point source's band never reaches past them, but
        // the replay clamps rather than trusting it.
        sum += state[static_cast<uint64_t>(std::clamp<int64_t>(m, 0, n - 1))];
      }
      state[slot] = 2;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (sum == 1) std::puts("");  // keeps the loads
    best = std::min(best, seconds);
  }
  return best / static_cast<double>(order.size()) * 1e9;
}

// SameLineFraction is the fraction of consecutive slots whose values share
// a 64-byte line (8 doubles).
double SameLineFraction(const std::vector<uint32_t>& order) {
  uint64_t same = 0;
  for (size_t k = 1; k < order.size(); ++k) same += (order[k] >> 3) == (order[k - 1] >> 3);
  return order.size() > 1 ? static_cast<double>(same) / static_cast<double>(order.size() - 1) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  long long side = 0;
  bool check = false;
  Scheme scheme = Scheme::kExact;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--side") == 0 && k + 1 < argc) {
      side = std::atoll(argv[++k]);
    } else if (std::strcmp(argv[k], "--axis") == 0) {
      scheme = Scheme::kAxis;
    } else if (std::strcmp(argv[k], "--check") == 0) {
      check = true;
    } else {
      side = 0;
      break;
    }
  }
  if (side < 8 || side > 20000 || (check && scheme != Scheme::kExact)) {
    std::fprintf(stderr, "usage: order_probe --side N (8..20000) [--axis | --check]\n");
    return 2;
  }
  const Log log = MarchAndLog(static_cast<uint32_t>(side), scheme);

  if (check) {
    std::vector<uint32_t> seen = log.slots;
    std::sort(seen.begin(), seen.end());
    const bool once =
        std::adjacent_find(seen.begin(), seen.end()) == seen.end() && seen.size() == log.marched;
    // The guarantee, with a rounding allowance far below a bucket width.
    const bool untidy_ok = log.worst_inversion <= log.bucket_width * (1.0 + 1e-9);
    std::printf(
        "{\"program\":\"order_probe\",\"side\":%lld,\"marched\":%llu,\"logged_once\":%s,"
        "\"worst_inversion\":%.3g,\"bucket_width\":%.3g,\"within_one_bucket\":%s}\n",
        side, static_cast<unsigned long long>(log.marched), once ? "true" : "false",
        log.worst_inversion, log.bucket_width, untidy_ok ? "true" : "false");
    return once && untidy_ok ? 0 : 1;
  }

  std::vector<uint32_t> bucket_sorted = log.slots;
  for (size_t begin = 0; begin < bucket_sorted.size();) {
    size_t end = begin;
    while (end < bucket_sorted.size() && log.buckets[end] == log.buckets[begin]) ++end;
    std::sort(bucket_sorted.begin() + begin, bucket_sorted.begin() + end);
    begin = end;
  }
  std::vector<uint32_t> sorted = log.slots;
  std::sort(sorted.begin(), sorted.end());
  std::vector<uint32_t> shuffled = log.slots;
  uint64_t state = 0x9E3779B97F4A7C15ull;  // xorshift64: the same permutation every run
  for (size_t k = shuffled.size(); k > 1; --k) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    std::swap(shuffled[k - 1], shuffled[state % k]);
  }
  const struct {
    const char* name;
    const std::vector<uint32_t>* order;
  } orders[] = {{"march", &log.slots},
                {"bucket_sorted", &bucket_sorted},
                {"sorted", &sorted},
                {"shuffled", &shuffled}};
  for (const auto& o : orders) {
    std::printf(
        "{\"program\":\"order_probe\",\"side\":%lld,\"nodes\":%llu,\"order\":\"%s\","
        "\"replay_ns_per_node\":%.2f,\"same_line_fraction\":%.4f}\n",
        side, static_cast<unsigned long long>(o.order->size()), o.name, Replay(*o.order, log.grid),
        SameLineFraction(*o.order));
  }
  return 0;
}
