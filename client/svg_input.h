// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// svg_input.h: pockets from an SVG drawing.
//
// Read: <path> (M L H V C S Q T A Z, absolute and relative; path data parsed
// by svgpp's grammar), <rect> (with rounded corners), <circle>, <ellipse>,
// <polygon>, and as open pieces <polyline> and <line>, inside <svg>, <g>, <a>
// and <switch>, with every `transform` applied. Skipped: <defs>, <symbol>,
// <clipPath>, <mask>, <marker>, <pattern>, text, images, elements with
// display="none", elements of other namespaces; <use> and nested <svg> are
// listed in the warnings.
//
// Exactness: lines stay lines, cubic Béziers stay cubics, quadratic Béziers
// become the identical cubics (control points P0 + 2/3·(Q - P0), P2 +
// 2/3·(Q - P2)), elliptical arcs become Arcs when they are circular after
// every transform and otherwise degree-2 rational NURBS that are the ellipse
// exactly.
//
// Units: the result is always in millimetres. The root's width/height (mm,
// cm, in, pt, pc, px; px and unitless at 96 px per inch) and viewBox (with
// preserveAspectRatio) map user units to millimetres; without a viewBox a
// user unit is one px. The y axis is flipped so that the result has y up:
// the bottom-left corner of the viewport is the origin.
//
// Subpaths are loops when closed (Z, or ending within the tolerance of their
// start); open subpaths, polylines and lines are chained with each other, and
// everything is nested into pockets as client/internal/loop_assembly.h
// describes.

#ifndef POCKETING_CLIENT_SVG_INPUT_H_
#define POCKETING_CLIENT_SVG_INPUT_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/drawing.h"

namespace pocketing::client {

// ParseSvg reads an SVG drawing from its text. `source` names it in messages.
// Errors are INVALID_ARGUMENT with the line number where one is known:
// malformed XML, a root that is not <svg>, a malformed viewBox, length,
// transform or path data (with the character where parsing stopped), an open
// chain, a branch, or no closed path.
absl::StatusOr<ImportedDrawing> ParseSvg(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source = "SVG");

// ReadSvgFile reads the file and parses it with ParseSvg.
absl::StatusOr<ImportedDrawing> ReadSvgFile(const std::string& path, const DrawingOptions& options);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_SVG_INPUT_H_
