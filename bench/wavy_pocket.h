// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// wavy_pocket.h: the benchmarks' long wavy boundary (issue 27): a closed
// polygon of kWavyVertices vertices at radius 100 + 2 sin(40 theta) about
// the origin, no islands. With R = 1, S = 2 it has 49 levels. Its exact
// distance is the polygon's own (Boundary::Nearest), so errors are measured
// against the polygon, the same input Clipper and GEOS offset.

#ifndef POCKETING_BENCH_WAVY_POCKET_H_
#define POCKETING_BENCH_WAVY_POCKET_H_

#include <cmath>
#include <numbers>
#include <vector>

#include "core/pocket.h"

namespace pocketing::bench {

// kWavyVertices is the number of vertices (and lines) of WavyPocket().
inline constexpr int kWavyVertices = 8000;
// kWavyToolRadius and kWavyStepover are the wavy case's R and S.
inline constexpr double kWavyToolRadius = 1.0;
inline constexpr double kWavyStepover = 2.0;

// WavyVertex returns vertex k of the wavy boundary (counter-clockwise).
inline Vec2 WavyVertex(int k) {
  const double t = 2.0 * std::numbers::pi * (k % kWavyVertices) / kWavyVertices;
  const double r = 100.0 + 2.0 * std::sin(40.0 * t);
  return {r * std::cos(t), r * std::sin(t)};
}

// WavyPocket returns the wavy pocket: kWavyVertices lines.
inline Pocket WavyPocket() {
  Pocket pocket;
  for (int k = 0; k < kWavyVertices; ++k) {
    pocket.boundary.segments.push_back(Line{WavyVertex(k), WavyVertex(k + 1)});
  }
  return pocket;
}

}  // namespace pocketing::bench

#endif  // POCKETING_BENCH_WAVY_POCKET_H_
