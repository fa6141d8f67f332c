// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// dxf_input.h: pockets from a DXF drawing (ASCII or binary, R12 and later).
//
// What is read. The ENTITIES section (model space; entities with group 67 = 1
// are paper space and skipped) and the blocks it places, each entity as exact
// curves:
//   LINE -> Line; ARC, CIRCLE -> Arc; LWPOLYLINE, POLYLINE (2D, with bulges;
//   3D polylines are projected) -> Polyline; SPLINE -> Nurbs (with weights);
//   ELLIPSE -> Arc when circular, otherwise a degree-2 rational Nurbs that is
//   the ellipse exactly.
// INSERT places a block of the BLOCKS section: block entities are mapped by
// (block base point -> insertion point, x/y scale, negative = mirrored, which
// reverses arcs; rotation in degrees; the INSERT's extrusion (0, 0, -1)), and
// a MINSERT grid (groups 70/71 column/row counts, 44/45 spacings, rotated
// with the block, not scaled; a zero spacing places one copy) places one copy
// per cell. Blocks nest (maps compose) up to 32 deep. A similarity keeps arcs
// arcs; a non-uniform scale makes circles and arcs exact elliptical NURBS
// (internal::Transformed). Block names are case-insensitive. ATTRIB/ATTDEF
// (and the SEQEND after attributes) are text and ignored silently. Layers: a
// block entity on layer "0" takes the layer of the INSERT that placed it
// (DXF's convention); DrawingOptions::layers filters every curve by that
// effective layer, and an INSERT's own layer does not hide curves of other
// layers in its block.
// Entities in an object coordinate system with extrusion (0, 0, -1) (mirrored
// arcs and polylines) are mapped to world coordinates; any other extrusion is
// an error (not in the XY plane). Z is ignored. Other entity types (TEXT,
// HATCH, DIMENSION, ...) are counted in the warnings.
//
// Places. Every piece's source (internal::Piece::source, and so
// ImportedDrawing::segment_sources and every message) names the entity, its
// line (binary DXF: byte offset), handle (group 5) and layer (group 8), and
// for block entities the block and the INSERT chain, e.g.
//   CIRCLE at line 120 (handle 2A, layer 0) of block "HOLE", placed by
//   INSERT at line 400 (handle 3F, layer HOLES) [column 2, row 1]
// Coordinates in messages are in the result's unit (after the unit
// conversion), which they name ("mm" or "in").
//
// Tolerated damage and variants: a stray "0 ENDSEC" inside HEADER (the groups
// after it up to the next section are read as HEADER, with a warning); no
// HEADER, no BLOCKS, no "0 EOF" after the last complete section; CRLF or
// lone-CR line ends, blanks around codes and values, a UTF-8 byte order
// mark; ELLIPSE with axis ratio > 1 (the same ellipse, axes swapped); names
// in the $DWGCODEPAGE code page (ANSI_1252 decoded, \U+XXXX escapes
// decoded, other undecodable bytes shown as \xNN; R2007+ files are UTF-8);
// the same block defined twice (the first is used, with a warning).
// Degenerate curves (zero radius, zero length, shorter than the tolerance,
// an ellipse without area, an INSERT with scale 0) are skipped with a
// warning naming them and where they are; with DrawingOptions::strict they
// refuse the drawing.
//
// Curves are chained and resolved into pockets by internal::AssemblePockets
// (client/internal/loop_assembly.h), even-odd over all closed loops (every
// piece in group 0). $INSUNITS sets the unit (see client/drawing.h; missing or
// 0: millimetres).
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

// ParseDxf reads a DXF drawing from its text (ASCII, or binary after the
// sentinel "AutoCAD Binary DXF\r\n\x1a\0"). `source` names it in messages.
// Errors are INVALID_ARGUMENT and give the place: a malformed group code or
// number, a truncated file (ends inside a section, block or group, or a code
// without a value), groups outside any section (other than after HEADER),
// a BLOCK without ENDBLK, an unsupported $INSUNITS, a malformed entity
// (negative radius, SPLINE knot count, ...), an INSERT of a block that is not
// defined or is an external reference, a block that inserts itself or nests
// deeper than 32 (naming the INSERT chain and the block chain), a drawing
// that expands to more than 500 000 entities, a degenerate curve when
// strict, an open chain (where the gap is), a branch, or no curves / no
// closed loop at all. Errors after the entities were read end with a summary
// of what was expanded and skipped ("(3 INSERT placements of 1 blocks
// expanded; 2 TEXT ignored; ...)"), since warnings are not returned with an
// error.
absl::StatusOr<ImportedDrawing> ParseDxf(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source = "DXF");

// ReadDxfFile reads the file and parses it with ParseDxf.
absl::StatusOr<ImportedDrawing> ReadDxfFile(const std::string& path, const DrawingOptions& options);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_DXF_INPUT_H_
