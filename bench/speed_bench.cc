// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// speed_bench: one measured configuration of our solver per process, so that
// the peak resident memory it reports belongs to that configuration alone.
// bench/run.sh runs it repeatedly and takes medians. Prints one JSON object:
//
//   {"program":"speed_bench","case":"fig10","scheme":"exact","h":0.25,
//    "nodes":4020025,"init_seconds":..,"march_seconds":..,"contour_seconds":..,
//    "total_seconds":..,"total_cpu_seconds":..,"first_level_seconds":..,
//    "levels":5,"contours":..,"vertices":..,"max_error":..,"mean_error":..,
//    "peak_rss_bytes":..,"baseline_rss_bytes":..,"bytes_per_node":..,
//    "certified_levels":..,"certify_squares":..,"certify_distances":..,
//    "certify_seconds":..}
//
// Cases:
//  - point_source: the paper's section 3.4.2 problem (a point at the centre
//    of the box [0, 50]^2, --side nodes per side) through FastMarcher, then
//    marching squares at r = 2, 4, ..., 24. Errors are over every node,
//    |phi - exact| (Eq. 8-9).
//  - fig10 (R = 11, S = 22), three_islands (R = 4, S = 7), many_islands
//    (R = 3, S = 4) and wavy (bench/wavy_pocket.h, R = 1, S = 2): a whole job,
//    GenerateToolpath at grid spacing --h (0: the default). Errors are over
//    every output vertex, |phi_exact(v) - offset|, in the pocket's unit.
//
// Times (seconds, wall clock unless named cpu):
//   init      boundary preparation + initialization + the marcher's arrays;
//   march     the fast march;
//   contour   marching squares (and, for exact, projection and topology);
//   total     the whole job as a caller sees it, excluding the time this
//             program's level sink spends measuring errors;
//   first_level  from the job's start to the first level reaching the sink.
// Memory: peak_rss_bytes is VmHWM (the peak resident set) at the end,
// baseline_rss_bytes VmRSS before the job started (the program and its
// libraries); bytes_per_node is (peak - baseline) over the grid's nodes.
//
// Usage: speed_bench --case point_source --scheme S --side N
//        speed_bench --case fig10|three_islands|many_islands|wavy --scheme S [--h H] [--one-thread]
// --one-thread builds every level on the marching thread
// (ToolpathOptions::level_thread_nodes = UINT64_MAX): the job on one core.

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bench/wavy_pocket.h"
#include "core/contour.h"
#include "core/fast_marcher.h"
#include "core/toolpath.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// StatusKilobytes returns the value of a "Name:  N kB" line of
// /proc/self/status, or 0 when it cannot be read.
uint64_t StatusKilobytes(const char* name) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const size_t len = std::strlen(name);
  while (std::getline(in, line)) {
    if (line.compare(0, len, name) == 0 && line.size() > len && line[len] == ':') {
      return std::strtoull(line.c_str() + len + 1, nullptr, 10);
    }
  }
  return 0;
}

struct Measure {
  std::string case_name;
  Scheme scheme = Scheme::kExact;
  double h = 0.0;
  uint64_t nodes = 0;
  double init = 0.0, march = 0.0, contour = 0.0, total = 0.0, cpu = 0.0, first_level = -1.0;
  uint32_t levels = 0;
  uint64_t contours = 0, vertices = 0;
  double max_error = 0.0, mean_error = 0.0;
  uint64_t marched = 0;
  int warnings = 0;
  // The exact topology certificate (kExact): levels decided, squares,
  // feature distances and seconds (within contour).
  uint32_t certified_levels = 0;
  uint64_t certify_squares = 0, certify_distances = 0;
  double certify = 0.0;
};

Measure RunPointSource(Scheme scheme, uint32_t side) {
  Measure m;
  m.case_name = "point_source";
  m.scheme = scheme;
  const double box = 50.0;
  m.h = box / (side - 1);
  const Vec2 source{25.0, 25.0};
  const Feature point = testing::PointSourceFeature(source);
  const double cpu0 = CpuSeconds();
  const Clock::time_point start = Clock::now();
  Grid grid = testing::PointSourceGrid(box, m.h);
  FastMarcher marcher(grid, scheme, std::span<const Feature>(&point, 1));
  testing::SeedPointSource(marcher, source);
  m.init = Since(start);
  const Clock::time_point march_start = Clock::now();
  marcher.MarchUntil(std::numeric_limits<double>::infinity());
  m.march = Since(march_start);
  const Clock::time_point contour_start = Clock::now();
  for (int r = 2; r <= 24; r += 2) {
    const std::vector<ContourLoop> loops = TraceContours(grid, marcher.values(), r);
    if (r == 2) m.first_level = Since(start);
    ++m.levels;
    m.contours += loops.size();
    for (const ContourLoop& l : loops) m.vertices += l.vertices.size();
  }
  m.contour = Since(contour_start);
  m.total = Since(start);
  m.cpu = CpuSeconds() - cpu0;
  m.nodes = grid.node_count();
  m.marched = marcher.marched_count();
  const testing::FieldError e = testing::PointSourceError(marcher, source);
  m.max_error = e.max;
  m.mean_error = e.mean;
  return m;
}

Measure RunPocket(const std::string& name, Scheme scheme, double h, bool one_thread) {
  Measure m;
  m.case_name = name;
  m.scheme = scheme;
  Pocket pocket;
  std::function<double(Vec2)> exact;
  ToolpathOptions o;
  if (one_thread) o.level_thread_nodes = std::numeric_limits<uint64_t>::max();
  o.scheme = scheme;
  o.grid_resolution = h;
  if (name == "fig10") {
    pocket = testing::Fig10Pocket();
    exact = testing::Fig10Distance;
    o.tool_radius = 11.0;
    o.stepover = 22.0;
  } else if (name == "wavy") {
    pocket = bench::WavyPocket();
    o.tool_radius = bench::kWavyToolRadius;
    o.stepover = bench::kWavyStepover;
  } else if (name == "three_islands") {
    pocket = testing::ThreeIslandsPocket();
    exact = testing::ThreeIslandsDistance;
    o.tool_radius = 4.0;
    o.stepover = 7.0;
  } else {
    pocket = testing::ManyIslandsPocket();
    exact = testing::ManyIslandsDistance;
    o.tool_radius = 3.0;
    o.stepover = 4.0;
  }
  double sink_seconds = 0.0, sink_cpu = 0.0, error_sum = 0.0;
  Clock::time_point start;
  auto sink = [&](OffsetLevel&& level) {
    const Clock::time_point in = Clock::now();
    const double cpu_in = CpuSeconds();
    if (m.first_level < 0.0) m.first_level = std::chrono::duration<double>(in - start).count();
    ++m.levels;
    for (const Contour& c : level.contours) {
      ++m.contours;
      for (Vec2 p : c.points) {
        const double e = std::abs(exact(p) - level.offset);
        m.max_error = std::max(m.max_error, e);
        error_sum += e;
        ++m.vertices;
      }
    }
    sink_seconds += Since(in);
    sink_cpu += CpuSeconds() - cpu_in;
    return true;
  };
  const double cpu0 = CpuSeconds();
  start = Clock::now();
  const Boundary boundary = Boundary::Build(pocket, o.tolerance);
  const Grid grid = PlanGrid(boundary.bounds(), o, uint64_t{1} << 28);
  const double build = Since(start);
  // The wavy polygon's exact distance is its own (measured after the job).
  if (!exact) exact = [&boundary](Vec2 p) { return boundary.Nearest(p).distance; };
  const auto summary = GenerateToolpath(boundary, o, grid, sink);
  m.total = Since(start) - sink_seconds;
  m.cpu = CpuSeconds() - cpu0 - sink_cpu;
  if (!summary.ok()) {
    std::fprintf(stderr, "speed_bench: %s\n", summary.status().ToString().c_str());
    std::exit(1);
  }
  m.h = grid.h;
  m.nodes = grid.node_count();
  m.init = build + summary->initialize_seconds;
  m.march = summary->march_seconds;
  m.contour = summary->contour_seconds;
  m.marched = summary->marched_nodes;
  m.warnings = static_cast<int>(summary->warnings.size());
  m.certified_levels = summary->certified_levels;
  m.certify_squares = summary->certify_squares;
  m.certify_distances = summary->certify_distances;
  m.certify = summary->certify_seconds;
  m.mean_error = m.vertices ? error_sum / static_cast<double>(m.vertices) : 0.0;
  return m;
}

bool ParseScheme(const char* s, Scheme* out) {
  for (Scheme scheme : {Scheme::kAxis, Scheme::kMultiStencil, Scheme::kExact}) {
    if (!std::strcmp(s, SchemeName(scheme))) {
      *out = scheme;
      return true;
    }
  }
  return false;
}

int Usage() {
  std::fprintf(stderr,
               "usage: speed_bench --case point_source --scheme S --side N\n"
               "       speed_bench --case fig10|three_islands|many_islands|wavy --scheme S [--h H] "
               "[--one-thread]\n");
  return 2;
}

int Main(int argc, char** argv) {
  std::string case_name;
  Scheme scheme = Scheme::kExact;
  double h = 0.0;
  long side = 0;
  bool one_thread = false;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--case") && has_value) {
      case_name = argv[++i];
    } else if (!std::strcmp(argv[i], "--scheme") && has_value) {
      if (!ParseScheme(argv[++i], &scheme)) return Usage();
    } else if (!std::strcmp(argv[i], "--h") && has_value) {
      h = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--side") && has_value) {
      side = std::atol(argv[++i]);
    } else if (!std::strcmp(argv[i], "--one-thread")) {
      one_thread = true;
    } else {
      return Usage();
    }
  }
  const uint64_t baseline_kb = StatusKilobytes("VmRSS");
  Measure m;
  if (case_name == "point_source") {
    if (side < 3 || side > 40000) return Usage();
    m = RunPointSource(scheme, static_cast<uint32_t>(side));
  } else if (case_name == "fig10" || case_name == "three_islands" || case_name == "many_islands" ||
             case_name == "wavy") {
    if (!(h >= 0.0)) return Usage();
    m = RunPocket(case_name, scheme, h, one_thread);
  } else {
    return Usage();
  }
  const uint64_t peak_kb = StatusKilobytes("VmHWM");
  const double extra =
      1024.0 * static_cast<double>(peak_kb > baseline_kb ? peak_kb - baseline_kb : 0);
  std::printf(
      "{\"program\":\"speed_bench\",\"case\":\"%s\",\"scheme\":\"%s\",\"h\":%.9g,"
      "\"nodes\":%llu,\"marched_nodes\":%llu,\"init_seconds\":%.6g,\"march_seconds\":%.6g,"
      "\"contour_seconds\":%.6g,\"total_seconds\":%.6g,\"total_cpu_seconds\":%.6g,"
      "\"first_level_seconds\":%.6g,\"levels\":%u,\"contours\":%llu,\"vertices\":%llu,"
      "\"max_error\":%.4g,\"mean_error\":%.4g,\"warnings\":%d,\"peak_rss_bytes\":%.0f,"
      "\"baseline_rss_bytes\":%.0f,\"bytes_per_node\":%.4g,\"certified_levels\":%u,"
      "\"certify_squares\":%llu,\"certify_distances\":%llu,\"certify_seconds\":%.6g}\n",
      m.case_name.c_str(), SchemeName(m.scheme), m.h, static_cast<unsigned long long>(m.nodes),
      static_cast<unsigned long long>(m.marched), m.init, m.march, m.contour, m.total, m.cpu,
      m.first_level, m.levels, static_cast<unsigned long long>(m.contours),
      static_cast<unsigned long long>(m.vertices), m.max_error, m.mean_error, m.warnings,
      1024.0 * static_cast<double>(peak_kb), 1024.0 * static_cast<double>(baseline_kb),
      extra / static_cast<double>(std::max<uint64_t>(1, m.nodes)), m.certified_levels,
      static_cast<unsigned long long>(m.certify_squares),
      static_cast<unsigned long long>(m.certify_distances), m.certify);
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
