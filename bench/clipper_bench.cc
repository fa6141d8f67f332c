// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// clipper_bench: the peer for polygon pockets. Clipper 6.4 (Angus Johnson,
// Boost Software License; Debian libpolyclipping-dev) generates the same
// levels as GenerateToolpath by offsetting polygons with round joins at the
// same chord tolerance (ArcTolerance). Linked into this benchmark only;
// nothing that ships depends on it. One JSON object per run:
//
//   {"program":"clipper_bench","case":"many_islands","mode":"repeated",
//    "levels":6,"contours":..,"vertices":..,"seconds":..,"cpu_seconds":..,
//    "max_error":..,"mean_error":..,"peak_rss_bytes":..,"baseline_rss_bytes":..}
//
// Modes:
//   repeated  level 0 is the pocket offset inwards by R, level k level k-1
//             offset inwards by S (the classic repeated offsetting);
//   direct    level k is the pocket offset inwards by R + k·S.
// Both stop at the first empty level. `seconds` covers the offsetting of
// every level, from integer paths in to integer paths out (Clipper's best
// case: no conversion, no nesting); errors are |phi_exact(v) - offset| over
// every output vertex, in the pocket's unit. Coordinates are scaled by 1e6
// (1e-6 resolution, 1000 times finer than the default 1e-3 tolerance; the
// pockets' 1000-unit extent stays within Clipper's fast 1.07e9 range).
//
// Cases: fig10 (R = 11, S = 22), three_islands (a circle of radius 100 with
// three circular islands, R = 4, S = 7; its arcs as polygons within the
// tolerance, see ToPath), many_islands (R = 3, S = 4) and wavy
// (bench/wavy_pocket.h: 8000 vertices, R = 1, S = 2, 49 levels).
//
// Usage: clipper_bench --case fig10|three_islands|many_islands|wavy [--mode repeated|direct]
//                      [--tolerance T]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <variant>

#include "bench/wavy_pocket.h"
#include "core/pocket.h"
#include "polyclipping/clipper.hpp"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

constexpr double kScale = 1e6;

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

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

// ToPath returns the polygon of a loop of lines and arcs, with the
// orientation Clipper expects: outer loops positive, holes negative. A line
// gives its start; an arc the vertices of the inscribed polygon whose chords
// stray at most `tolerance` from it (the same chord tolerance Clipper's
// round joins get), its end excluded.
ClipperLib::Path ToPath(const Loop& loop, bool outer, double tolerance) {
  ClipperLib::Path path;
  auto add = [&path](Vec2 p) {
    path.push_back({static_cast<ClipperLib::cInt>(std::llround(p.x * kScale)),
                    static_cast<ClipperLib::cInt>(std::llround(p.y * kScale))});
  };
  for (const Segment& s : loop.segments) {
    if (const Arc* arc = std::get_if<Arc>(&s)) {
      // A chord of angle a strays r·(1 - cos(a/2)) from the arc.
      const double step = 2.0 * std::acos(std::max(-1.0, 1.0 - tolerance / arc->radius));
      const int n =
          std::clamp(static_cast<int>(std::ceil(std::abs(arc->sweep_angle) / step)), 1, 1 << 20);
      for (int k = 0; k < n; ++k) {
        const double a = arc->start_angle + arc->sweep_angle * k / n;
        add({arc->center.x + arc->radius * std::cos(a), arc->center.y + arc->radius * std::sin(a)});
      }
    } else {
      add(std::get<Line>(s).start);
    }
  }
  if (ClipperLib::Orientation(path) != outer) ClipperLib::ReversePath(path);
  return path;
}

int Main(int argc, char** argv) {
  std::string case_name, mode = "repeated";
  double tolerance = 1e-3;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--case") && has_value) {
      case_name = argv[++i];
    } else if (!std::strcmp(argv[i], "--mode") && has_value) {
      mode = argv[++i];
    } else if (!std::strcmp(argv[i], "--tolerance") && has_value) {
      tolerance = std::atof(argv[++i]);
    } else {
      case_name.clear();
      break;
    }
  }
  Pocket pocket;
  std::function<double(Vec2)> exact;
  double r = 0.0, s = 0.0;
  if (case_name == "fig10") {
    pocket = testing::Fig10Pocket();
    exact = testing::Fig10Distance;
    r = 11.0;
    s = 22.0;
  } else if (case_name == "wavy") {
    pocket = bench::WavyPocket();
    // The polygon's own distance (Boundary::Nearest), built once.
    static const Boundary wavy = Boundary::Build(pocket, 1e-3);
    exact = [](Vec2 p) { return wavy.Nearest(p).distance; };
    r = bench::kWavyToolRadius;
    s = bench::kWavyStepover;
  } else if (case_name == "three_islands") {
    pocket = testing::ThreeIslandsPocket();
    exact = testing::ThreeIslandsDistance;
    r = 4.0;
    s = 7.0;
  } else if (case_name == "many_islands") {
    pocket = testing::ManyIslandsPocket();
    exact = testing::ManyIslandsDistance;
    r = 3.0;
    s = 4.0;
  }
  if (exact == nullptr || (mode != "repeated" && mode != "direct") || !(tolerance > 0.0)) {
    std::fprintf(stderr,
                 "usage: clipper_bench --case fig10|three_islands|many_islands|wavy [--mode "
                 "repeated|direct] "
                 "[--tolerance T]\n");
    return 2;
  }
  const uint64_t baseline_kb = StatusKilobytes("VmRSS");
  ClipperLib::Paths input;
  input.push_back(ToPath(pocket.boundary, true, tolerance));
  for (const Loop& island : pocket.islands) input.push_back(ToPath(island, false, tolerance));

  std::vector<ClipperLib::Paths> levels;
  const double cpu0 = CpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  ClipperLib::ClipperOffset direct;
  direct.ArcTolerance = tolerance * kScale;
  direct.AddPaths(input, ClipperLib::jtRound, ClipperLib::etClosedPolygon);
  // Levels are bounded by the pocket's size: at most 1000 / S + 1 of them.
  for (int k = 0; k < 100000; ++k) {
    ClipperLib::Paths level;
    if (mode == "direct" || k == 0) {
      direct.Execute(level, -(r + k * s) * kScale);
    } else {
      ClipperLib::ClipperOffset offset;
      offset.ArcTolerance = tolerance * kScale;
      offset.AddPaths(levels.back(), ClipperLib::jtRound, ClipperLib::etClosedPolygon);
      offset.Execute(level, -s * kScale);
    }
    if (level.empty()) break;
    levels.push_back(std::move(level));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu = CpuSeconds() - cpu0;
  const uint64_t peak_kb = StatusKilobytes("VmHWM");

  uint64_t contours = 0, vertices = 0;
  double max_error = 0.0, sum = 0.0;
  for (size_t k = 0; k < levels.size(); ++k) {
    const double offset = r + static_cast<double>(k) * s;
    for (const ClipperLib::Path& path : levels[k]) {
      ++contours;
      for (const ClipperLib::IntPoint& p : path) {
        const double e = std::abs(
            exact({static_cast<double>(p.X) / kScale, static_cast<double>(p.Y) / kScale}) - offset);
        max_error = std::max(max_error, e);
        sum += e;
        ++vertices;
      }
    }
  }
  std::printf(
      "{\"program\":\"clipper_bench\",\"case\":\"%s\",\"mode\":\"%s\",\"tolerance\":%g,"
      "\"levels\":%zu,\"contours\":%llu,\"vertices\":%llu,\"seconds\":%.6g,\"cpu_seconds\":%.6g,"
      "\"max_error\":%.4g,\"mean_error\":%.4g,\"peak_rss_bytes\":%.0f,"
      "\"baseline_rss_bytes\":%.0f}\n",
      case_name.c_str(), mode.c_str(), tolerance, levels.size(),
      static_cast<unsigned long long>(contours), static_cast<unsigned long long>(vertices), seconds,
      cpu, max_error, vertices ? sum / static_cast<double>(vertices) : 0.0,
      1024.0 * static_cast<double>(peak_kb), 1024.0 * static_cast<double>(baseline_kb));
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
