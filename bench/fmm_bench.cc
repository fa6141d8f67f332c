// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fmm_bench: the march's speed per scheme. Reproduces the paper's Table 2
// rows (the point source in a 50 x 50 box at h = 1, 0.5, 0.25) and goes on to
// grids of 16 million nodes. One JSON object per line on stdout:
//   {"bench":"point_source","scheme":"multi_stencil","h":0.25,"nodes":40401,
//    "seconds":0.0021,"nodes_per_second":1.9e7,"mean_error":0.09,"max_error":0.18}
// Each row is the median of --repeats runs (default 3).
//
// Usage: fmm_bench [--max-nodes N] [--repeats R]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/fast_marcher.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

struct Row {
  double seconds = 0.0;
  testing::FieldError error;
  uint64_t bytes = 0;
};

Row RunPointSource(Scheme scheme, double h) {
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  const auto start = std::chrono::steady_clock::now();
  FastMarcher marcher(testing::PointSourceGrid(50.0, h), scheme,
                      std::span<const Feature>(&point, 1));
  testing::SeedPointSource(marcher, source);
  marcher.MarchUntil(std::numeric_limits<double>::infinity());
  Row row;
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.error = testing::PointSourceError(marcher, source);
  row.bytes = marcher.MemoryBytes();
  return row;
}

int Main(int argc, char** argv) {
  double max_nodes = 1.7e7;
  int repeats = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--max-nodes") && i + 1 < argc) {
      max_nodes = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--json")) {
      // JSON lines are the only output format.
    } else {
      std::fprintf(stderr, "usage: fmm_bench [--max-nodes N] [--repeats R] [--json]\n");
      return 2;
    }
  }
  // Table 2's rows, then finer grids up to ~16M nodes (4001^2 at h = 0.0125).
  const double hs[] = {1.0, 0.5, 0.25, 0.1, 0.05, 0.025, 0.0125};
  for (double h : hs) {
    const double nodes = std::pow(std::round(50.0 / h) + 1.0, 2.0);
    if (nodes > max_nodes) break;
    for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
      std::vector<Row> rows;
      for (int r = 0; r < repeats; ++r) rows.push_back(RunPointSource(scheme, h));
      std::sort(rows.begin(), rows.end(),
                [](const Row& a, const Row& b) { return a.seconds < b.seconds; });
      const Row& med = rows[rows.size() / 2];
      std::printf(
          "{\"bench\":\"point_source\",\"scheme\":\"%s\",\"h\":%g,\"nodes\":%.0f,"
          "\"seconds\":%.6g,\"nodes_per_second\":%.4g,\"bytes_per_node\":%.3g,"
          "\"mean_error\":%.4g,\"max_error\":%.4g}\n",
          SchemeName(scheme), h, nodes, med.seconds, nodes / med.seconds,
          static_cast<double>(med.bytes) / nodes, med.error.mean, med.error.max);
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
