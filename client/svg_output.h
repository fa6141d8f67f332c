// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// svg_output.h: a picture of a job: the pocket filled (islands cut out by the
// even-odd rule), every level's contours stroked in a colour ramp by offset
// (viridis: dark purple for the first level at R, yellow for the deepest),
// and a legend (tool radius, stepover, levels, scheme, grid, timings,
// warnings, wrapped to the panel). A machining plan (passes in the stream)
// adds its residual and finish passes, its links (stay-down solid and thin,
// retracts dashed red), the summary's residual regions filled red, and its
// pass, link and residual-area lines in the legend. The picture is in pixels with y up as in
// the drawing; it is plain SVG 1.1 (no scripts, no external references), so
// browsers and rsvg-convert show it the same.

#ifndef POCKETING_CLIENT_SVG_OUTPUT_H_
#define POCKETING_CLIENT_SVG_OUTPUT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/drawing.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// SvgPictureOptions controls the picture.
struct SvgPictureOptions {
  // drawing_size_px is the length in pixels of the pocket's longer side.
  int drawing_size_px = 800;
  // unit labels lengths in the legend.
  LengthUnit unit = LengthUnit::kMillimetre;
  // legend: draw the legend panel right of the drawing.
  bool legend = true;
  // title heads the legend; empty: the request's label, or "pocketing".
  std::string title;
  // color_by_engagement: draw the passes coloured by their engagement (the
  // stream's passes must carry it: report_engagement), 0 blue to 180
  // degrees red, over the levels in grey, with the engagement colour bar.
  bool color_by_engagement = false;
};

// RenderToolpathSvg returns the picture of `request`'s pocket and the levels
// in `responses` (a job's stream in order; JobAccepted and JobSummary feed
// the legend when present, missing ones are left out of it). Contours are
// drawn from their points. Curves of the pocket are drawn exactly (lines,
// arcs, cubics, bulges) except NURBS, which are flattened within 0.1 px.
// INVALID_ARGUMENT when the pocket's boundary is empty or drawing_size_px is
// not in [16, 20000].
absl::StatusOr<std::string> RenderToolpathSvg(
    const v1::GenerateToolpathRequest& request,
    const std::vector<v1::GenerateToolpathResponse>& responses, const SvgPictureOptions& options);

// RenderToolpathsSvg returns one picture of several jobs (the pockets of one
// drawing): every pocket filled, every job's levels in one colour ramp over
// all offsets; the legend gives the first job's tool radius and stepover,
// the pocket count, the levels of all jobs, each job's grid (up to four
// lines) and the summed time. With one job it is RenderToolpathSvg's
// picture. INVALID_ARGUMENT when `jobs` is empty, a job's pocket has no
// boundary, or drawing_size_px is not in [16, 20000].
absl::StatusOr<std::string> RenderToolpathsSvg(const std::vector<ToolpathJobView>& jobs,
                                               const SvgPictureOptions& options);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_SVG_OUTPUT_H_
