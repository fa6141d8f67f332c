// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// dxf_input.h: pockets from an ASCII DXF drawing (R12 and later).
//
// Read from the ENTITIES section (model space; paper-space entities and block
// definitions are skipped), each as exact curves:
//   LINE -> Line; ARC, CIRCLE -> Arc; LWPOLYLINE, POLYLINE (2D, with bulges;
//   3D polylines are projected) -> Polyline; SPLINE -> Nurbs (with weights);
//   ELLIPSE -> Arc when circular, otherwise a degree-2 rational Nurbs that is
//   the ellipse exactly.
// Entities in an object coordinate system with extrusion (0, 0, -1) (mirrored
// arcs and polylines) are mapped to world coordinates; any other extrusion is
// an error (not in the XY plane). Z is ignored. Other entity types (TEXT,
// INSERT, HATCH, ...) are listed in the warnings.
//
// Curves are chained and nested into pockets as client/internal/
// loop_assembly.h describes; $INSUNITS sets the unit (see client/drawing.h;
// missing or 0: millimetres).
//
// This is a group-code reader of its own, not libdime: Debian's libdime
// stores every coordinate as a float (7 significant digits), too coarse for
// machining coordinates, and reports errors only on stderr.

#ifndef POCKETING_CLIENT_DXF_INPUT_H_
#define POCKETING_CLIENT_DXF_INPUT_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/drawing.h"

namespace pocketing::client {

// ParseDxf reads a DXF drawing from its text. `source` names it in messages.
// Errors are INVALID_ARGUMENT and give the line number: a binary DXF, a
// malformed group code or number, a truncated file (ends inside a section or
// entity, or a code without a value), an unsupported $INSUNITS, a malformed
// entity (negative radius, SPLINE knot count, ...), an open chain (where the
// gap is), a branch, or no closed loop at all.
absl::StatusOr<ImportedDrawing> ParseDxf(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source = "DXF");

// ReadDxfFile reads the file and parses it with ParseDxf.
absl::StatusOr<ImportedDrawing> ReadDxfFile(const std::string& path, const DrawingOptions& options);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_DXF_INPUT_H_
