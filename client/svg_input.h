// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// svg_input.h: pockets from an SVG drawing.
//
// Read: <path> (M L H V C S Q T A Z, absolute and relative; path data parsed
// by svgpp's grammar), <rect> (with rounded corners), <circle>, <ellipse>,
// <polygon>, and as open pieces <polyline> and <line>, inside <svg>, <g>, <a>
// and <switch> (every child drawn), with every `transform` applied.
//
// <use> (SVG 2 `href`, which wins, or SVG 1.1 `xlink:href`) draws a clone of
// the element "#id" refers to, wherever in the file that element is (inside
// <defs> too): a shape, <g>, <symbol>, nested <svg> or another <use>. The
// clone is drawn in the <use>'s coordinates: its `transform`, then
// translate(x, y) (x, y default 0). A <symbol> or nested <svg> is a
// viewport at its own x, y (SVG 2) of the <use>'s width and height when
// given, else its own, else 100% of the enclosing viewport (the root's
// viewBox, or its size in px); its viewBox is fitted into it by
// preserveAspectRatio (default xMidYMid meet; `none`, meet, slice) as the
// SVG spec's viewBox-to-viewport transform says. Viewports do not clip.
// Transforms compose exactly: lines, cubics and arcs are mapped through
// their points and semi-diameters (see Exactness).
//
// Not drawn: <defs> and <symbol> themselves (a <symbol> only through a
// <use>), <clipPath>, <mask>, <marker>, <pattern>, gradients, filters, text,
// images, elements with display="none" (attribute or `style`) and their
// subtrees, elements of other namespaces (sodipodi:, inkscape: ...); shapes
// of other element names are listed in the warnings. <style> sheets are not
// applied (only `style` attributes and presentation attributes).
//
// Fill rules: every drawn element (every clone counts as one) is its own
// fill group (internal::Piece::group, a running index from 0 in document
// order of drawing) filled by its `fill-rule`: the `style` declaration,
// else the attribute, else inherited from the parent (through <g>, <svg>,
// <symbol> and from a <use> to its clone, as CSS inheritance says);
// `nonzero` when no element says. The groups' regions are combined
// even-odd (AssemblyOptions::across_groups; core/region.h ResolveRegion):
// an element drawn inside another is a hole, so a hole drawn as a <circle>
// of its own, or cloned by <use>, is an island. An open subpath is joined, within the tolerance,
// with open pieces of any element; the loop a chain of pieces of several elements makes takes the
// group (fill rule) of its first piece.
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
// the bottom-left corner of the viewport is the origin. Lengths of shapes
// may not be percentages; x, y, width and height of <use>, <symbol> and
// <svg> may.
//
// Places: every piece's source names its element by the line its start tag
// begins on ("<path id=\"a\"> at line 7, subpath 2"; subpaths are counted
// from 1 on <path> only, the other shapes have one) and, for a clone, the
// <use> chain from the innermost out ("<circle id=\"hole\"> at line 12,
// cloned by <use> at line 30"). Warnings and errors name the element the
// same way and give points in millimetres of the result.
//
// Subpaths are loops when closed (Z, or ending within the tolerance of their
// start); open subpaths, polylines and lines are chained with each other, and
// the loops are resolved into pockets as client/internal/loop_assembly.h
// (AssemblePockets) describes.

#ifndef POCKETING_CLIENT_SVG_INPUT_H_
#define POCKETING_CLIENT_SVG_INPUT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/drawing.h"
#include "client/internal/loop_assembly.h"
#include "core/region.h"

namespace pocketing::client {

// ParseSvg reads an SVG drawing from its text. `source` names it in messages.
//
// Skipped with a warning (refused with an error when options.strict): a
// zero-radius <circle>/<ellipse>, a <rect> or viewport of zero width or
// height, a subpath shorter than the tolerance, a <use> without href or
// whose href refers to another file ("other.svg#id"). Warned: ignored
// elements, an unknown fill-rule value (the inherited one is used), an id
// on several elements (the first is cloned).
//
// Errors are INVALID_ARGUMENT and name the place (line, element, id, <use>
// chain, points in mm): malformed XML, a root that is not <svg>, a malformed
// viewBox, preserveAspectRatio, length, transform or path data (with the
// character where parsing stopped), a percentage where the viewport has no
// size, a <use> referring to an id no element has, a <use> cycle (a <use>
// cloning an element that contains it, directly or through other <use>s),
// <use>s nested more than 32 deep, more than 2^17 drawn elements or 2^22
// segments with every clone expanded, and what AssemblePockets refuses (an
// open chain, a branch) or no closed path. An error's message ends with a
// summary of the warnings gathered until then ("[while reading, 2 warnings:
// ...]").
absl::StatusOr<ImportedDrawing> ParseSvg(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source = "SVG");

// ReadSvgFile reads the file and parses it with ParseSvg.
absl::StatusOr<ImportedDrawing> ReadSvgFile(const std::string& path, const DrawingOptions& options);

namespace internal {

// SvgPieces is what ParseSvg hands to AssemblePockets; exposed for tests.
struct SvgPieces {
  // pieces in document order of drawing (clones where their <use> is).
  std::vector<Piece> pieces;
  // group_rules[g] is the fill rule of the pieces with Piece::group g.
  std::vector<FillRule> group_rules;
  // drawing has unit, source_unit, scale and the reader's warnings; no
  // pockets.
  ImportedDrawing drawing;
};

// ReadSvgPieces is ParseSvg up to (not including) AssemblePockets: the same
// errors except those of the assembly and "no closed path".
absl::StatusOr<SvgPieces> ReadSvgPieces(absl::string_view text, const DrawingOptions& options,
                                        absl::string_view source = "SVG");

}  // namespace internal
}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_SVG_INPUT_H_
