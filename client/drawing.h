// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// drawing.h: what the drawing readers (DXF, SVG) return, and how a drawing
// becomes requests.
//
// Units. The service never converts units (every length of a request is in
// the request's unit), so the client decides them when it reads a drawing:
// every reader returns millimetres unless DrawingOptions::keep_inches is set
// and the drawing is in inches (DXF $INSUNITS = 1), in which case the
// coordinates stay in inches and the result says kInch, so that the G-code
// writer emits G20. Every other unit (feet, metres, micrometres, SVG px, pt,
// ...) is converted to millimetres (an exact scale: arcs stay arcs, NURBS
// weights are unchanged).

#ifndef POCKETING_CLIENT_DRAWING_H_
#define POCKETING_CLIENT_DRAWING_H_

#include <string>
#include <vector>

#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// LengthUnit is the unit a drawing's (and so a request's) lengths are in.
enum class LengthUnit { kMillimetre, kInch };

// LengthUnitName returns "mm" or "in".
const char* LengthUnitName(LengthUnit unit);

// DrawingOptions controls how a drawing is read.
struct DrawingOptions {
  // tolerance is how far apart (in the result's unit) two curve ends may be
  // and still be joined into a loop; > 0. Use the request's tolerance.
  double tolerance = 0.001;
  // keep_inches keeps an inch drawing in inches instead of converting it to
  // millimetres (see the file comment).
  bool keep_inches = false;
  // layers, when not empty, restricts a DXF to entities on these layers
  // (exact, case-sensitive names). SVG ignores it.
  std::vector<std::string> layers;
  // strict refuses a drawing with any stray piece (an open stroke, a
  // branch, a degenerate curve) instead of skipping it with a warning.
  bool strict = false;
};

// ImportedDrawing is a drawing read into pockets.
struct ImportedDrawing {
  // pockets: one per outer loop (see client/internal/loop_assembly.h for the
  // nesting rule), in the order their boundaries appear in the file.
  std::vector<v1::Pocket> pockets;
  // unit is the unit of every coordinate in `pockets`.
  LengthUnit unit = LengthUnit::kMillimetre;
  // source_unit says what the file declared and how it was read, for people
  // ("$INSUNITS 1 (inches), converted to mm").
  std::string source_unit;
  // scale is the factor the file's coordinates were multiplied by.
  double scale = 1.0;
  // warnings lists what was read but not used (unsupported entities or
  // elements, zero-length curves), one line each.
  std::vector<std::string> warnings;
  // segment_sources[k][j][s] names the place in the file that segment s of
  // loop j of pockets[k] was read from (j = 0 the boundary, 1 + i island
  // i), so that a server error's field path can be shown as a place in the
  // drawing.
  std::vector<std::vector<std::vector<std::string>>> segment_sources;
};

// RequestsForDrawing returns one request per pocket of `drawing`: a copy of
// `settings` with the pocket set; when `settings.tolerance()` is 0 it is set to
// `tolerance` (the value the loops were joined with, so the server accepts
// their joints); with several pockets each label gets the suffix "#<k>"
// (k from 1).
std::vector<v1::GenerateToolpathRequest> RequestsForDrawing(
    const ImportedDrawing& drawing, const v1::GenerateToolpathRequest& settings, double tolerance);

// ToolpathJobView is one job of a drawing for the writers: its request and
// its stream in order (both owned by the caller and alive during the call).
// A drawing with several pockets is several jobs, written into one picture
// or one program.
struct ToolpathJobView {
  const v1::GenerateToolpathRequest* request = nullptr;
  const std::vector<v1::GenerateToolpathResponse>* responses = nullptr;
};

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_DRAWING_H_
