// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// accuracy_bench: vertex error and cost per scheme on pockets whose offsets
// are known exactly. One JSON object per line:
//   {"bench":"accuracy","pocket":"fig10","scheme":"exact","h":2,"levels":5,
//    "vertices":5214,"max_error":3.9e-12,"mean_error":4e-13,"nodes":65025,
//    "march_seconds":0.01,"seconds_per_node":1.5e-7,"total_seconds":0.05}
// Errors are |phi_exact(vertex) - offset| over every output vertex, in the
// pocket's unit. Times are the median of --repeats runs (default 3).
//
// Usage: accuracy_bench [--repeats R] [--h H] [--json]
// (--h: only that grid spacing instead of 2, 1, 0.5 and 0.25.)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "core/toolpath.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

struct Case {
  const char* name;
  Pocket pocket;
  std::function<double(Vec2)> phi;
  double r, s;
};

struct Result {
  uint32_t levels = 0;
  uint64_t vertices = 0;
  double max_error = 0.0, mean_error = 0.0;
  uint64_t nodes = 0;
  double march = 0.0, total = 0.0;
};

Result Run(const Case& c, Scheme scheme, double h) {
  ToolpathOptions o;
  o.scheme = scheme;
  o.tool_radius = c.r;
  o.stepover = c.s;
  o.grid_resolution = h;
  const auto start = std::chrono::steady_clock::now();
  const Boundary b = Boundary::Build(c.pocket, o.tolerance);
  Result r;
  double sum = 0.0;
  std::vector<OffsetLevel> levels;
  auto summary = GenerateToolpath(b, o, PlanGrid(b.bounds(), o, uint64_t{1} << 28),
                                  [&levels](OffsetLevel&& l) {
                                    levels.push_back(std::move(l));
                                    return true;
                                  });
  r.total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!summary.ok()) return r;
  r.levels = summary->level_count;
  r.nodes = summary->grid.node_count();
  r.march = summary->march_seconds;
  for (const OffsetLevel& l : levels) {
    for (const Contour& contour : l.contours) {
      for (Vec2 p : contour.points) {
        const double e = std::abs(c.phi(p) - l.offset);
        r.max_error = std::max(r.max_error, e);
        sum += e;
        ++r.vertices;
      }
    }
  }
  r.mean_error = r.vertices ? sum / static_cast<double>(r.vertices) : 0.0;
  return r;
}

int Main(int argc, char** argv) {
  int repeats = 3;
  std::vector<double> hs = {2.0, 1.0, 0.5, 0.25};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--h") && i + 1 < argc) {
      hs = {std::atof(argv[++i])};
      if (!(hs[0] > 0.0)) {
        std::fprintf(stderr, "accuracy_bench: --h must be positive\n");
        return 2;
      }
    } else if (std::strcmp(argv[i], "--json") != 0) {
      std::fprintf(stderr, "usage: accuracy_bench [--repeats R] [--h H] [--json]\n");
      return 2;
    }
  }
  // The NURBS pocket's reference is the library's own exact distance
  // (Boundary::SignedDistance); tests/core/exact_offset_test.cc checks the
  // same pocket against an independent dense evaluation.
  const Boundary blob = Boundary::Build(testing::BlobPocket(), kDefaultTolerance);
  const Case cases[] = {
      {"fig10", testing::Fig10Pocket(), testing::Fig10Distance, 11, 22},
      {"three_islands", testing::ThreeIslandsPocket(), testing::ThreeIslandsDistance, 4, 7},
      {"nurbs", testing::BlobPocket(), [&blob](Vec2 p) { return blob.SignedDistance(p); }, 3, 5.5},
  };
  for (const Case& c : cases) {
    for (double h : hs) {
      for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
        std::vector<Result> runs;
        for (int k = 0; k < repeats; ++k) runs.push_back(Run(c, scheme, h));
        std::sort(runs.begin(), runs.end(),
                  [](const Result& a, const Result& b) { return a.total < b.total; });
        const Result& m = runs[runs.size() / 2];
        std::printf(
            "{\"bench\":\"accuracy\",\"pocket\":\"%s\",\"scheme\":\"%s\",\"h\":%g,\"levels\":%u,"
            "\"vertices\":%llu,\"max_error\":%.3g,\"mean_error\":%.3g,\"nodes\":%llu,"
            "\"march_seconds\":%.4g,\"seconds_per_node\":%.4g,\"total_seconds\":%.4g}\n",
            c.name, SchemeName(scheme), h, m.levels, static_cast<unsigned long long>(m.vertices),
            m.max_error, m.mean_error, static_cast<unsigned long long>(m.nodes), m.march,
            m.march / static_cast<double>(std::max<uint64_t>(1, m.nodes)), m.total);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
