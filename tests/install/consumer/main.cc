// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketing_consumer: the levels of a 100 x 100 square pocket, R = S = 10,
// through the installed package. Each level's contour is the square of side
// 100 - 2·offset; the last, at the peak (offset 50), is that of 50 minus half
// the tolerance (side 0.001). Areas are printed to 6 decimals.

#include <cstdio>
#include <string>

#include "pocketing/pocketing.h"

int main() {
  namespace api = pocketing::api;
  api::Pocket pocket;
  pocket.boundary.segments = {api::Line{{0, 0}, {100, 0}}, api::Line{{100, 0}, {100, 100}},
                              api::Line{{100, 100}, {0, 100}}, api::Line{{0, 100}, {0, 0}}};
  api::JobOptions options;
  options.tool_radius = 10;
  options.stepover = 10;
  api::Sink sink;
  std::printf("pocketing %s (find_package)\n", POCKETING_FOUND_VERSION);
  sink.level = [](api::Level&& level) {
    double area = 0.0;
    for (const api::Contour& c : level.contours) {
      for (size_t i = 0; i < c.points.size(); ++i) {
        const api::Point a = c.points[i];
        const api::Point b = c.points[(i + 1) % c.points.size()];
        area += 0.5 * (a.x * b.y - a.y * b.x);
      }
    }
    std::printf("level %u offset %g loops %zu area %.6f\n", level.index, level.offset,
                level.contours.size(), area);
    return true;
  };
  const absl::StatusOr<api::Summary> summary = api::Solve(pocket, options, sink);
  if (!summary.ok()) {
    std::fprintf(stderr, "pocketing_consumer: %s\n",
                 std::string(summary.status().message()).c_str());
    return 1;
  }
  std::printf("%u levels, grid %ux%u\n", summary->level_count, summary->grid.width,
              summary->grid.height);
  return 0;
}
