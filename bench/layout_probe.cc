// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// layout_probe: how much of the point-source march's growth with N is the
// node layout (issue 7, docs/performance.md). It re-implements FastMarcher's axis
// march (the same untidy queue, Trial-reading stencil, and prefetch eight
// entries ahead) over nodes stored in groups of R rows: node (i, j) is at
// (j / R)·R·W + R·i + j mod R, so a 64-byte line of values holds 8/R columns
// of R rows. R = 1 is the row-major layout FastMarcher used before; R = 8 is
// the one it uses now (NodeLayout::Grouped), chosen from this probe's
// numbers. It is an experiment, not a caller of the solver, so it uses
// core's internal queue directly.
//
// Usage: layout_probe --side N --rows R [--check]
//   Prints one JSON line: ns per node of the march (seeding excluded).
//   --check also marches row-major and exits 1 unless every interior node's
//   value is the same in both layouts (they do the same arithmetic in the
//   same order, so they agree exactly) and within 3h of the exact distance.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "core/internal/band_queue.h"
#include "core/internal/node_array.h"

namespace {

using pocketing::internal::BandQueue;
using pocketing::internal::NodeArray;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr uint8_t kTrial = 1, kAlive = 2;  // 0: Far

// Solve is FastMarcher's SolveTwoSided (Eq. 4).
double Solve(double a, double b, double hh) {
  if (a > b) std::swap(a, b);
  if (!(a < kInf)) return kInf;
  const double d = b - a;
  if (d >= hh) return a + hh;
  return 0.5 * (a + b + std::sqrt(2.0 * hh * hh - d * d));
}

// RowGroups is the layout: W columns, H rows (a multiple of R).
template <int64_t R>
struct RowGroups {
  int64_t w, h;
  int64_t Index(int64_t i, int64_t j) const { return (j / R) * R * w + R * i + j % R; }
  void Split(int64_t n, int64_t* i, int64_t* j) const {
    const int64_t group = n / (R * w), r = n % (R * w);
    *i = r / R;
    *j = R * group + r % R;
  }
  // Offsets to the node above and below row j.
  int64_t Up(int64_t j) const { return R == 1 ? w : (j % R == R - 1 ? R * w - (R - 1) : 1); }
  int64_t Down(int64_t j) const { return R == 1 ? w : (j % R == 0 ? R * w - (R - 1) : 1); }
};

struct Result {
  double ns_per_node = 0.0;
  std::vector<double> row_major;  // the field, row-major, when asked for
};

// March runs the point source in [0, 50]^2 on side x side nodes (h = 50 /
// (side - 1)), four seeds around (25, 25) as the fixtures seed them.
template <int64_t R>
Result March(int64_t side, bool keep) {
  const RowGroups<R> g{side, (side + R - 1) / R * R};
  const uint64_t n = static_cast<uint64_t>(g.w * g.h);
  NodeArray<double> value(n);
  NodeArray<uint8_t> state(n);
  std::fill(value.data(), value.data() + n, kInf);
  const double hh = 50.0 / static_cast<double>(side - 1);
  BandQueue queue(hh / 16, 64, static_cast<size_t>(side) / 2);
  auto in = [&](int64_t m) {
    return static_cast<uint8_t>(state[m] - kTrial) <= kAlive - kTrial ? value[m] : kInf;
  };
  auto expand = [&](int64_t node, int64_t i, int64_t j) {
    const int64_t at[4] = {node - R, node + R, node - g.Down(j), node + g.Up(j)};
    const int64_t ni[4] = {i - 1, i + 1, i, i}, nj[4] = {j, j, j - 1, j + 1};
    for (int k = 0; k < 4; ++k) {
      if (ni[k] < 1 || nj[k] < 1 || ni[k] >= side - 1 || nj[k] >= side - 1) continue;
      const int64_t m = at[k];
      if (state[m] >= kAlive) continue;
      const double t = Solve(std::min(in(m - R), in(m + R)),
                             std::min(in(m - g.Down(nj[k])), in(m + g.Up(nj[k]))), hh);
      if (!(t < value[m])) continue;
      state[m] = kTrial;
      value[m] = t;
      queue.Push(t, static_cast<uint32_t>(m));
    }
  };
  const int64_t ci = static_cast<int64_t>(25.0 / hh), cj = ci;
  for (int64_t j = cj; j <= cj + 1; ++j) {
    for (int64_t i = ci; i <= ci + 1; ++i) {
      value[g.Index(i, j)] =
          std::hypot(hh * static_cast<double>(i) - 25.0, hh * static_cast<double>(j) - 25.0);
      state[g.Index(i, j)] = kAlive;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  for (int64_t j = cj; j <= cj + 1; ++j) {
    for (int64_t i = ci; i <= ci + 1; ++i) expand(g.Index(i, j), i, j);
  }
  uint32_t node;
  while (queue.Next(kInf, value.data(), &node)) {
    if (const uint32_t* ahead = queue.Ahead(8)) {
      int64_t ai, aj;
      g.Split(*ahead, &ai, &aj);
      const int64_t below = aj > 0 ? *ahead - g.Down(aj) : *ahead;
      const int64_t above = aj + 1 < g.h ? *ahead + g.Up(aj) : *ahead;
      __builtin_prefetch(&state[below]);
      __builtin_prefetch(&state[above]);
      __builtin_prefetch(&value[below]);
      __builtin_prefetch(&value[above]);
    }
    if (state[node] != kTrial) continue;
    state[node] = kAlive;
    int64_t i, j;
    g.Split(node, &i, &j);
    expand(node, i, j);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Result result;
  result.ns_per_node = seconds / static_cast<double>(side * side) * 1e9;
  if (keep) {
    result.row_major.resize(static_cast<size_t>(side * side));
    for (int64_t j = 0; j < side; ++j) {
      for (int64_t i = 0; i < side; ++i) result.row_major[j * side + i] = value[g.Index(i, j)];
    }
  }
  return result;
}

Result MarchRows(int64_t rows, int64_t side, bool keep) {
  switch (rows) {
    case 1:
      return March<1>(side, keep);
    case 2:
      return March<2>(side, keep);
    case 4:
      return March<4>(side, keep);
    default:
      return March<8>(side, keep);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int64_t side = 0, rows = 0;
  bool check = false;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--side") == 0 && k + 1 < argc) {
      side = std::atoll(argv[++k]);
    } else if (std::strcmp(argv[k], "--rows") == 0 && k + 1 < argc) {
      rows = std::atoll(argv[++k]);
    } else if (std::strcmp(argv[k], "--check") == 0) {
      check = true;
    } else {
      side = 0;
      break;
    }
  }
  if (side < 8 || side > 20000 || (rows != 1 && rows != 2 && rows != 4 && rows != 8)) {
    std::fprintf(stderr, "usage: layout_probe --side N (8..20000) --rows 1|2|4|8 [--check]\n");
    return 2;
  }
  const Result r = MarchRows(rows, side, check);
  // differ: 0 when the layouts agree on every interior node, +inf otherwise;
  // worst: the interior's largest error against the exact distance, which
  // must stay below 3h (a real march: the axis scheme's max error is about
  // 1.8h at h = 0.16 and grows slowly as h shrinks) and be finite.
  double differ = 0.0, worst = 0.0;
  if (check) {
    const Result reference = MarchRows(1, side, true);
    const double hh = 50.0 / static_cast<double>(side - 1);
    for (int64_t j = 1; j + 1 < side; ++j) {
      for (int64_t i = 1; i + 1 < side; ++i) {
        const size_t k = static_cast<size_t>(j * side + i);
        const double a = r.row_major[k], b = reference.row_major[k];
        differ = std::max(differ, a == b ? 0.0 : kInf);
        const double exact =
            std::hypot(hh * static_cast<double>(i) - 25.0, hh * static_cast<double>(j) - 25.0);
        worst = std::max(worst, std::isfinite(a) ? std::abs(a - exact) : kInf);
      }
    }
    if (!(worst < 3.0 * hh)) differ = kInf;
  }
  std::printf(
      "{\"program\":\"layout_probe\",\"side\":%lld,\"nodes\":%lld,\"rows\":%lld,"
      "\"march_ns_per_node\":%.2f%s}\n",
      static_cast<long long>(side), static_cast<long long>(side * side),
      static_cast<long long>(rows), r.ns_per_node,
      check ? (differ == 0.0 ? ",\"same_as_row_major\":true" : ",\"same_as_row_major\":false")
            : "");
  return check && differ != 0.0 ? 1 : 0;
}
