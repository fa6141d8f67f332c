// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// levels_demo: the public API (include/pocketing/pocketing.h) on the paper's
// Fig. 10 pocket (500 x 500, two 100 x 100 islands, R = 11, S = 22): prints
// each level as it is streamed (offset, loop count and points) and writes
// the points to a file. Usage: levels_demo [scheme] [h] [out.txt]

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "pocketing/pocketing.h"

namespace {

namespace api = pocketing::api;

// Rectangle returns the loop of the axis-aligned rectangle [x0, x1] x [y0, y1].
api::Loop Rectangle(double x0, double y0, double x1, double y1) {
  return {{api::Line{{x0, y0}, {x1, y0}}, api::Line{{x1, y0}, {x1, y1}},
           api::Line{{x1, y1}, {x0, y1}}, api::Line{{x0, y1}, {x0, y0}}}};
}

}  // namespace

int main(int argc, char** argv) {
  api::JobOptions options;
  options.tool_radius = 11.0;
  options.stepover = 22.0;
  options.grid_resolution = argc > 2 ? std::atof(argv[2]) : 0.5;
  if (argc > 1) {
    if (!std::strcmp(argv[1], "axis")) options.scheme = api::Scheme::kAxis;
    if (!std::strcmp(argv[1], "multi_stencil")) options.scheme = api::Scheme::kMultiStencil;
    if (!std::strcmp(argv[1], "exact")) options.scheme = api::Scheme::kExact;
  }
  const char* out_path = argc > 3 ? argv[3] : "levels.txt";
  std::FILE* out = std::fopen(out_path, "w");
  if (!out) {
    std::fprintf(stderr, "levels_demo: cannot write %s\n", out_path);
    return 1;
  }
  const api::Pocket pocket{Rectangle(0, 0, 500, 500),
                           {Rectangle(125, 200, 225, 300), Rectangle(300, 200, 400, 300)}};
  std::printf("Fig. 10 pocket, scheme %s, h = %g\n", api::SchemeName(options.scheme),
              options.grid_resolution);
  api::Sink sink;
  sink.level = [out](api::Level&& level) {
    size_t points = 0;
    for (const api::Contour& c : level.contours) points += c.points.size();
    std::printf("level %u  offset %7.3f  loops %zu  points %zu\n", level.index, level.offset,
                level.contours.size(), points);
    for (size_t c = 0; c < level.contours.size(); ++c) {
      const api::Contour& contour = level.contours[c];
      std::fprintf(out, "# level %u offset %.6f contour %zu %s parent %d\n", level.index,
                   level.offset, c, contour.is_hole ? "hole" : "outer", contour.parent);
      for (api::Point p : contour.points) std::fprintf(out, "%.9f %.9f\n", p.x, p.y);
    }
    return true;
  };
  const absl::StatusOr<api::Summary> summary = api::Solve(pocket, options, sink);
  std::fclose(out);
  if (!summary.ok()) {
    std::fprintf(stderr, "levels_demo: %s\n", std::string(summary.status().message()).c_str());
    return 1;
  }
  std::printf("%u levels on a %ux%u grid; initialize %.3f s, march %.3f s, contour %.3f s\n",
              summary->level_count, summary->grid.width, summary->grid.height,
              summary->initialize_seconds, summary->march_seconds, summary->contour_seconds);
  std::printf("points written to %s\n", out_path);
  return 0;
}
