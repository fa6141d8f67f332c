// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// levels_demo: runs the solver on the paper's Fig. 10 pocket (500 x 500, two
// 100 x 100 islands, R = 11, S = 22) and prints each level as it is streamed:
// offset, loop count and points. Usage: levels_demo [scheme] [h] [out.txt]

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/toolpath.h"
#include "tests/testing/fixtures.h"

int main(int argc, char** argv) {
  using namespace pocketing;
  ToolpathOptions options;
  options.tool_radius = 11.0;
  options.stepover = 22.0;
  options.grid_resolution = argc > 2 ? std::atof(argv[2]) : 0.5;
  options.scheme = kDefaultScheme;
  if (argc > 1) {
    if (!std::strcmp(argv[1], "axis")) options.scheme = Scheme::kAxis;
    if (!std::strcmp(argv[1], "multi_stencil")) options.scheme = Scheme::kMultiStencil;
    if (!std::strcmp(argv[1], "exact")) options.scheme = Scheme::kExact;
  }
  const char* out_path = argc > 3 ? argv[3] : "levels.txt";
  std::FILE* out = std::fopen(out_path, "w");
  if (!out) {
    std::fprintf(stderr, "levels_demo: cannot write %s\n", out_path);
    return 1;
  }
  const Pocket pocket = testing::Fig10Pocket();
  if (!CheckPocket(pocket, options.tolerance).empty()) return 1;
  const Boundary boundary = Boundary::Build(pocket, options.tolerance);
  const Grid grid = PlanGrid(boundary.bounds(), options, uint64_t{1} << 26);
  std::printf("Fig. 10 pocket, scheme %s, grid %ux%u at h = %g\n", SchemeName(options.scheme),
              grid.width, grid.height, grid.h);
  auto result = GenerateToolpath(boundary, options, grid, [out](OffsetLevel&& level) {
    size_t points = 0;
    for (const Contour& c : level.contours) points += c.points.size();
    std::printf("level %u  offset %7.3f  loops %zu  points %zu\n", level.index, level.offset,
                level.contours.size(), points);
    for (size_t c = 0; c < level.contours.size(); ++c) {
      const Contour& contour = level.contours[c];
      std::fprintf(out, "# level %u offset %.6f contour %zu %s parent %d\n", level.index,
                   level.offset, c, contour.is_hole ? "hole" : "outer", contour.parent);
      for (Vec2 p : contour.points) std::fprintf(out, "%.9f %.9f\n", p.x, p.y);
    }
    return true;
  });
  std::fclose(out);
  if (!result.ok()) {
    std::fprintf(stderr, "levels_demo: %s\n", std::string(result.status().message()).c_str());
    return 1;
  }
  std::printf("%u levels; initialize %.3f s, march %.3f s, contour %.3f s\n", result->level_count,
              result->initialize_seconds, result->march_seconds, result->contour_seconds);
  std::printf("points written to %s\n", out_path);
  return 0;
}
