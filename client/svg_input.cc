// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/svg_input.h"

#include <libxml/parser.h>
#include <libxml/tree.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <svgpp/parser/grammar/path_data.hpp>
#include <svgpp/parser/grammar/transform.hpp>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/internal/curves.h"
#include "client/internal/loop_assembly.h"
#include "client/json_input.h"

namespace pocketing::client {
namespace {

namespace qi = boost::spirit::qi;
using internal::Affine;
using internal::EllipticalArc;
using internal::Piece;

constexpr double kPi = std::numbers::pi;
constexpr double kMmPerPx = 25.4 / 96.0;
constexpr double kPxPerMm = 96.0 / 25.4;
constexpr const char* kSvgNamespace = "http://www.w3.org/2000/svg";

// UserCurve is one curve of a subpath in the element's user coordinates.
struct UserCurve {
  enum Kind { kLine, kCubic, kArc } kind = kLine;
  Vec2 p[4];          // kLine: p[0], p[1]; kCubic: p[0..3]
  EllipticalArc arc;  // kArc
};

// Subpath is a run of curves from one moveto.
struct Subpath {
  std::vector<UserCurve> curves;
  bool closed = false;
};

Vec2 Reflect(Vec2 control, Vec2 about) { return 2.0 * about - control; }

// PathBuilder receives svgpp's path events and the shapes' outlines, and
// builds subpaths in user coordinates (SVG 1.1 path semantics: relative
// coordinates from the current point, S/T reflect the previous control point
// only after C/S or Q/T, a drawing command after Z starts a new subpath at
// the closed one's start).
class PathBuilder {
 public:
  using Abs = svgpp::tag::coordinate::absolute;
  using Rel = svgpp::tag::coordinate::relative;

  void path_move_to(double x, double y, Abs) { MoveTo({x, y}); }
  void path_move_to(double x, double y, Rel) { MoveTo(current_ + Vec2{x, y}); }
  void path_line_to(double x, double y, Abs) { LineTo({x, y}); }
  void path_line_to(double x, double y, Rel) { LineTo(current_ + Vec2{x, y}); }
  void path_line_to_ortho(double c, bool horizontal, Abs) {
    LineTo(horizontal ? Vec2{c, current_.y} : Vec2{current_.x, c});
  }
  void path_line_to_ortho(double c, bool horizontal, Rel) {
    LineTo(current_ + (horizontal ? Vec2{c, 0.0} : Vec2{0.0, c}));
  }
  void path_cubic_bezier_to(double x1, double y1, double x2, double y2, double x, double y, Abs) {
    CubicTo({x1, y1}, {x2, y2}, {x, y});
  }
  void path_cubic_bezier_to(double x1, double y1, double x2, double y2, double x, double y, Rel) {
    CubicTo(current_ + Vec2{x1, y1}, current_ + Vec2{x2, y2}, current_ + Vec2{x, y});
  }
  void path_cubic_bezier_to(double x2, double y2, double x, double y, Abs) {
    CubicTo(SmoothCubicControl(), {x2, y2}, {x, y});
  }
  void path_cubic_bezier_to(double x2, double y2, double x, double y, Rel) {
    CubicTo(SmoothCubicControl(), current_ + Vec2{x2, y2}, current_ + Vec2{x, y});
  }
  void path_quadratic_bezier_to(double x1, double y1, double x, double y, Abs) {
    QuadraticTo({x1, y1}, {x, y});
  }
  void path_quadratic_bezier_to(double x1, double y1, double x, double y, Rel) {
    QuadraticTo(current_ + Vec2{x1, y1}, current_ + Vec2{x, y});
  }
  void path_quadratic_bezier_to(double x, double y, Abs) {
    QuadraticTo(SmoothQuadraticControl(), {x, y});
  }
  void path_quadratic_bezier_to(double x, double y, Rel) {
    QuadraticTo(SmoothQuadraticControl(), current_ + Vec2{x, y});
  }
  void path_elliptical_arc_to(double rx, double ry, double rotation, bool large_arc, bool sweep,
                              double x, double y, Abs) {
    ArcTo(rx, ry, rotation, large_arc, sweep, {x, y});
  }
  void path_elliptical_arc_to(double rx, double ry, double rotation, bool large_arc, bool sweep,
                              double x, double y, Rel) {
    ArcTo(rx, ry, rotation, large_arc, sweep, current_ + Vec2{x, y});
  }
  void path_close_subpath() {
    if (in_subpath_) {
      if (current_ != start_) Add({UserCurve::kLine, {current_, start_}, {}});
      Finish(true);
    }
    current_ = start_;
    last_ = Last::kOther;
  }
  void path_exit() { Finish(false); }

  // AddEllipse adds the closed ellipse with center c and radii rx, ry as one
  // subpath of one full-turn arc.
  void AddEllipse(Vec2 c, double rx, double ry) {
    Finish(false);
    UserCurve curve;
    curve.kind = UserCurve::kArc;
    curve.arc = EllipticalArc{c, {rx, 0.0}, {0.0, ry}, 0.0, 2.0 * kPi};
    Subpath ellipse;
    ellipse.curves.push_back(curve);
    ellipse.closed = true;
    subpaths_.push_back(std::move(ellipse));
  }

  std::vector<Subpath>& subpaths() { return subpaths_; }

 private:
  enum class Last { kOther, kCubic, kQuadratic };

  void MoveTo(Vec2 p) {
    Finish(false);
    current_ = start_ = p;
    in_subpath_ = true;
    last_ = Last::kOther;
  }

  // Begin starts a subpath at the current point when a drawing command
  // follows Z (or comes first).
  void Begin() {
    if (in_subpath_) return;
    start_ = current_;
    in_subpath_ = true;
  }

  void Add(UserCurve curve) {
    Begin();
    subpath_.curves.push_back(curve);
  }

  void Finish(bool closed) {
    if (in_subpath_ && !subpath_.curves.empty()) {
      subpath_.closed = closed;
      subpaths_.push_back(std::move(subpath_));
    }
    subpath_ = {};
    in_subpath_ = false;
  }

  void LineTo(Vec2 p) {
    Begin();
    if (p != current_) Add({UserCurve::kLine, {current_, p}, {}});
    current_ = p;
    last_ = Last::kOther;
  }

  Vec2 SmoothCubicControl() const {
    return last_ == Last::kCubic ? Reflect(last_control_, current_) : current_;
  }
  Vec2 SmoothQuadraticControl() const {
    return last_ == Last::kQuadratic ? Reflect(last_control_, current_) : current_;
  }

  void CubicTo(Vec2 c1, Vec2 c2, Vec2 p) {
    Begin();
    Add({UserCurve::kCubic, {current_, c1, c2, p}, {}});
    current_ = p;
    last_control_ = c2;
    last_ = Last::kCubic;
  }

  void QuadraticTo(Vec2 q, Vec2 p) {
    Begin();
    // The cubic with these control points is the same curve (degree
    // elevation).
    const Vec2 c1 = current_ + (2.0 / 3.0) * (q - current_);
    const Vec2 c2 = p + (2.0 / 3.0) * (q - p);
    Add({UserCurve::kCubic, {current_, c1, c2, p}, {}});
    current_ = p;
    last_control_ = q;
    last_ = Last::kQuadratic;
  }

  // ArcTo converts SVG's endpoint parameterization to center form (SVG 1.1
  // implementation notes F.6.5, with the radius correction of F.6.6).
  void ArcTo(double rx, double ry, double rotation_degrees, bool large_arc, bool sweep, Vec2 p) {
    Begin();
    const Vec2 p1 = current_;
    last_ = Last::kOther;
    if (p == p1) return;  // F.6.2: omitted
    rx = std::abs(rx);
    ry = std::abs(ry);
    if (rx == 0.0 || ry == 0.0) return LineTo(p);
    const double phi = rotation_degrees * kPi / 180.0;
    const double cs = std::cos(phi), sn = std::sin(phi);
    const Vec2 h = 0.5 * (p1 - p);
    const Vec2 q{cs * h.x + sn * h.y, -sn * h.x + cs * h.y};
    const double lambda = (q.x * q.x) / (rx * rx) + (q.y * q.y) / (ry * ry);
    if (lambda > 1.0) {
      rx *= std::sqrt(lambda);
      ry *= std::sqrt(lambda);
    }
    const double num = rx * rx * ry * ry - rx * rx * q.y * q.y - ry * ry * q.x * q.x;
    const double den = rx * rx * q.y * q.y + ry * ry * q.x * q.x;
    double factor = std::sqrt(std::max(0.0, num / den));
    if (large_arc == sweep) factor = -factor;
    const Vec2 cq{factor * rx * q.y / ry, -factor * ry * q.x / rx};
    const Vec2 center = Vec2{cs * cq.x - sn * cq.y, sn * cq.x + cs * cq.y} + 0.5 * (p1 + p);
    const Vec2 a{(q.x - cq.x) / rx, (q.y - cq.y) / ry};
    const Vec2 b{(-q.x - cq.x) / rx, (-q.y - cq.y) / ry};
    const double theta1 = std::atan2(a.y, a.x);
    double delta = std::atan2(Cross(a, b), Dot(a, b));
    if (!sweep && delta > 0.0) delta -= 2.0 * kPi;
    if (sweep && delta < 0.0) delta += 2.0 * kPi;
    UserCurve curve;
    curve.kind = UserCurve::kArc;
    curve.arc = EllipticalArc{center, rx * Vec2{cs, sn}, ry * Vec2{-sn, cs}, theta1, delta};
    Add(curve);
    current_ = p;
  }

  std::vector<Subpath> subpaths_;
  Subpath subpath_;
  bool in_subpath_ = false;
  Vec2 current_, start_;
  Vec2 last_control_;
  Last last_ = Last::kOther;
};

// TransformBuilder composes svgpp's transform events into one map, in list
// order (each later transform applies first to the element's coordinates).
struct TransformBuilder {
  Affine map;
  void Then(const Affine& t) { map = internal::Compose(map, t); }
  void transform_matrix(const boost::array<double, 6>& m) {
    Then(Affine{m[0], m[1], m[2], m[3], m[4], m[5]});
  }
  void transform_translate(double tx, double ty) { Then(Affine{1, 0, 0, 1, tx, ty}); }
  void transform_translate(double tx) { Then(Affine{1, 0, 0, 1, tx, 0}); }
  void transform_scale(double sx, double sy) { Then(Affine{sx, 0, 0, sy, 0, 0}); }
  void transform_scale(double s) { Then(Affine{s, 0, 0, s, 0, 0}); }
  void transform_rotate(double degrees) {
    const double a = degrees * kPi / 180.0;
    Then(Affine{std::cos(a), std::sin(a), -std::sin(a), std::cos(a), 0, 0});
  }
  void transform_rotate(double degrees, double cx, double cy) {
    transform_translate(cx, cy);
    transform_rotate(degrees);
    transform_translate(-cx, -cy);
  }
  void transform_skew_x(double degrees) {
    Then(Affine{1, 0, std::tan(degrees * kPi / 180.0), 1, 0, 0});
  }
  void transform_skew_y(double degrees) {
    Then(Affine{1, std::tan(degrees * kPi / 180.0), 0, 1, 0, 0});
  }
};

// Snippet returns up to 24 characters from `offset` for error messages.
std::string Snippet(absl::string_view s, size_t offset) {
  return absl::CHexEscape(s.substr(offset, 24));
}

// ParseNumbers reads a list of SVG numbers separated by blanks and/or one
// comma; nullopt on a malformed list.
std::optional<std::vector<double>> ParseNumbers(absl::string_view s) {
  std::vector<double> out;
  const char* it = s.data();
  const char* end = s.data() + s.size();
  const qi::real_parser<double, svgpp::detail::svg_real_policies<double>> number;
  const bool ok =
      qi::phrase_parse(it, end, -(number % -qi::lit(',')), boost::spirit::ascii::space, out);
  if (!ok || it != end) return std::nullopt;
  return out;
}

// Length is an SVG length: a number and a unit.
struct Length {
  double value = 0.0;
  std::string unit;
};

std::optional<Length> ParseLength(absl::string_view s) {
  s = absl::StripAsciiWhitespace(s);
  if (absl::StartsWith(s, "+")) s.remove_prefix(1);
  Length length;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), length.value);
  if (ec != std::errc() || !std::isfinite(length.value)) return std::nullopt;
  length.unit = absl::AsciiStrToLower(absl::string_view(ptr, s.data() + s.size() - ptr));
  return length;
}

// PxPerUnit returns how many px (user units at the root) one `unit` is, or
// nullopt for units that depend on fonts or the viewport.
std::optional<double> PxPerUnit(absl::string_view unit) {
  if (unit.empty() || unit == "px") return 1.0;
  if (unit == "mm") return kPxPerMm;
  if (unit == "cm") return 10.0 * kPxPerMm;
  if (unit == "in") return 96.0;
  if (unit == "pt") return 96.0 / 72.0;
  if (unit == "pc") return 16.0;
  return std::nullopt;
}

struct XmlDocFree {
  void operator()(xmlDoc* d) const { xmlFreeDoc(d); }
};
struct XmlCtxtFree {
  void operator()(xmlParserCtxt* c) const { xmlFreeParserCtxt(c); }
};

// XmlFirstError holds the first error libxml2 reports while parsing.
struct XmlFirstError {
  bool seen = false;
  int line = 0;
  std::string message;
};

// RecordFirstXmlError is libxml2's structured error handler; `user` is the
// parser context, whose _private points to the XmlFirstError.
void RecordFirstXmlError(void* user, xmlErrorPtr error) {
  auto* ctxt = static_cast<xmlParserCtxtPtr>(user);
  if (!ctxt || !error || error->level < XML_ERR_ERROR) return;
  auto* first = static_cast<XmlFirstError*>(ctxt->_private);
  if (!first || first->seen) return;
  first->seen = true;
  first->line = error->line;
  first->message = error->message ? error->message : "unknown XML error";
}

std::optional<std::string> Attr(const xmlNode* node, const char* name) {
  xmlChar* v = xmlGetNoNsProp(node, reinterpret_cast<const xmlChar*>(name));
  if (!v) return std::nullopt;
  std::string s(reinterpret_cast<const char*>(v));
  xmlFree(v);
  return s;
}

absl::string_view Name(const xmlNode* node) { return reinterpret_cast<const char*>(node->name); }

bool IsSvgElement(const xmlNode* node) {
  if (node->type != XML_ELEMENT_NODE) return false;
  return node->ns == nullptr || node->ns->href == nullptr ||
         absl::string_view(reinterpret_cast<const char*>(node->ns->href)) == kSvgNamespace;
}

// SvgReader walks the element tree and collects pieces in millimetres.
class SvgReader {
 public:
  SvgReader(absl::string_view source, const DrawingOptions& options)
      : source_(source), options_(options) {}

  absl::Status ReadRoot(const xmlNode* root, ImportedDrawing* drawing) {
    absl::StatusOr<Affine> viewport = RootViewport(root, drawing);
    if (!viewport.ok()) return viewport.status();
    return ReadChildren(root, *viewport);
  }

  std::vector<Piece>& pieces() { return pieces_; }

  void AppendWarnings(std::vector<std::string>* warnings) const {
    if (!skipped_.empty()) {
      std::vector<std::string> parts;
      for (const auto& [name, count] : skipped_)
        parts.push_back(absl::StrCat(count, " <", name, ">"));
      warnings->push_back(absl::StrCat("ignored elements: ", absl::StrJoin(parts, ", ")));
    }
    for (const std::string& w : notes_) warnings->push_back(w);
  }

 private:
  absl::Status Error(const xmlNode* node, absl::string_view message) const {
    return absl::InvalidArgumentError(
        absl::StrCat(source_, ": line ", xmlGetLineNo(node), ": <", Name(node), "> ", message));
  }

  // RootViewport returns the map from root user units to millimetres with y
  // up, from width, height, viewBox and preserveAspectRatio.
  absl::StatusOr<Affine> RootViewport(const xmlNode* root, ImportedDrawing* drawing) {
    std::optional<double> width_mm, height_mm;
    for (const char* name : {"width", "height"}) {
      const std::optional<std::string> v = Attr(root, name);
      if (!v) continue;
      const std::optional<Length> length = ParseLength(*v);
      if (!length) return Error(root, absl::StrCat("has a malformed ", name, " \"", *v, "\""));
      if (length->unit == "%") continue;  // relative to a window: no size
      const std::optional<double> px = PxPerUnit(length->unit);
      if (!px)
        return Error(root, absl::StrCat(name, " \"", *v, "\" has a unit this reader cannot size"));
      if (!(length->value > 0.0)) return Error(root, absl::StrCat(name, " must be > 0"));
      (absl::string_view(name) == "width" ? width_mm : height_mm) = length->value * *px * kMmPerPx;
    }
    std::optional<std::vector<double>> box;
    if (const std::optional<std::string> v = Attr(root, "viewBox")) {
      box = ParseNumbers(*v);
      if (!box || box->size() != 4 || !((*box)[2] > 0.0) || !((*box)[3] > 0.0)) {
        return Error(root, absl::StrCat("has a malformed viewBox \"", *v,
                                        "\" (want min-x min-y width height, sizes > 0)"));
      }
    }
    Affine map;
    if (box) {
      const double bx = (*box)[0], by = (*box)[1], bw = (*box)[2], bh = (*box)[3];
      if (!width_mm && !height_mm) {
        width_mm = bw * kMmPerPx;
        height_mm = bh * kMmPerPx;
      } else if (!width_mm) {
        width_mm = *height_mm * bw / bh;
      } else if (!height_mm) {
        height_mm = *width_mm * bh / bw;
      }
      double sx = *width_mm / bw, sy = *height_mm / bh, tx = 0.0, ty = 0.0;
      const std::string par = absl::AsciiStrToLower(
          absl::StripAsciiWhitespace(Attr(root, "preserveAspectRatio").value_or("")));
      if (par != "none") {
        const bool slice = absl::StrContains(par, "slice");
        const double s = slice ? std::max(sx, sy) : std::min(sx, sy);
        auto align = [&par](const char* min, const char* max) {
          return absl::StrContains(par, min) ? 0.0 : absl::StrContains(par, max) ? 1.0 : 0.5;
        };
        tx = align("xmin", "xmax") * (*width_mm - bw * s);
        ty = align("ymin", "ymax") * (*height_mm - bh * s);
        sx = sy = s;
      }
      // x_mm = (x - bx)·sx + tx; y up: y_cad = height - ((y - by)·sy + ty).
      map = Affine{sx, 0.0, 0.0, -sy, tx - bx * sx, *height_mm - ty + by * sy};
      drawing->source_unit = absl::StrFormat(
          "viewBox %g %g %g %g on %gmm x %gmm: 1 user unit = %g mm%s", bx, by, bw, bh, *width_mm,
          *height_mm, sx, sx == sy ? "" : absl::StrFormat(" (x), %g mm (y)", sy));
      drawing->scale = sx;
    } else {
      map = Affine{kMmPerPx, 0.0, 0.0, -kMmPerPx, 0.0, height_mm.value_or(0.0)};
      drawing->source_unit = "no viewBox: 1 user unit = 1 px = 25.4/96 mm";
      drawing->scale = kMmPerPx;
      if (!height_mm) notes_.push_back("no height: y is flipped about y = 0");
    }
    drawing->unit = LengthUnit::kMillimetre;
    return map;
  }

  absl::Status ReadChildren(const xmlNode* parent, const Affine& ctm) {
    for (const xmlNode* child = parent->children; child; child = child->next) {
      if (!IsSvgElement(child)) continue;
      absl::Status status = ReadElement(child, ctm);
      if (!status.ok()) return status;
    }
    return absl::OkStatus();
  }

  absl::Status ReadElement(const xmlNode* node, const Affine& parent_ctm) {
    const absl::string_view name = Name(node);
    if (Attr(node, "display").value_or("") == "none" ||
        absl::StrContains(absl::StrReplaceAll(Attr(node, "style").value_or(""), {{" ", ""}}),
                          "display:none")) {
      return absl::OkStatus();
    }
    static const char* const kSilent[] = {
        "defs",           "symbol",         "clipPath", "mask",  "marker",        "pattern",
        "linearGradient", "radialGradient", "filter",   "title", "desc",          "metadata",
        "style",          "script",         "text",     "image", "foreignObject", "view"};
    for (const char* s : kSilent) {
      if (name == s) return absl::OkStatus();
    }
    Affine ctm = parent_ctm;
    if (const std::optional<std::string> t = Attr(node, "transform")) {
      TransformBuilder builder;
      const char* it = t->data();
      const char* end = t->data() + t->size();
      using Grammar = svgpp::transform_grammar<const char*, TransformBuilder, double>;
      static const Grammar grammar;
      const bool ok = qi::phrase_parse(it, end, grammar(boost::phoenix::ref(builder)),
                                       typename Grammar::skipper_type());
      if (!ok || it != end) {
        return Error(node, absl::StrCat("has a malformed transform at character ", it - t->data(),
                                        ": \"", Snippet(*t, it - t->data()), "\""));
      }
      ctm = internal::Compose(parent_ctm, builder.map);
    }
    if (name == "g" || name == "a" || name == "switch") return ReadChildren(node, ctm);
    if (name == "svg" || name == "use") {
      ++skipped_[std::string(name)];
      return absl::OkStatus();
    }
    PathBuilder path;
    absl::Status status = absl::OkStatus();
    if (name == "path") {
      status = ReadPathData(node, &path);
    } else if (name == "rect") {
      status = ReadRect(node, &path);
    } else if (name == "circle" || name == "ellipse") {
      status = ReadEllipse(node, name == "circle", &path);
    } else if (name == "polygon" || name == "polyline") {
      status = ReadPoints(node, name == "polygon", &path);
    } else if (name == "line") {
      status = ReadLineElement(node, &path);
    } else {
      ++skipped_[std::string(name)];
      return absl::OkStatus();
    }
    if (!status.ok()) return status;
    AddPieces(node, path.subpaths(), ctm);
    return absl::OkStatus();
  }

  // LengthAttr reads a length attribute in user units; `fallback` when absent.
  absl::StatusOr<double> LengthAttr(const xmlNode* node, const char* name,
                                    std::optional<double> fallback) {
    const std::optional<std::string> v = Attr(node, name);
    if (!v || absl::StripAsciiWhitespace(*v).empty() || *v == "auto") {
      if (fallback) return *fallback;
      return Error(node, absl::StrCat("has no ", name));
    }
    const std::optional<Length> length = ParseLength(*v);
    if (!length) return Error(node, absl::StrCat("has a malformed ", name, " \"", *v, "\""));
    const std::optional<double> px = PxPerUnit(length->unit);
    if (!px) {
      return Error(node,
                   absl::StrCat(name, " \"", *v,
                                "\" is relative (%, em, ex); give it in px, mm, cm, in, pt or pc"));
    }
    return length->value * *px;
  }

  absl::Status ReadPathData(const xmlNode* node, PathBuilder* path) {
    const std::string d = Attr(node, "d").value_or("");
    const char* it = d.data();
    const char* end = d.data() + d.size();
    using Grammar = svgpp::path_data_grammar<const char*, PathBuilder, double>;
    static const Grammar grammar;
    const bool ok = qi::phrase_parse(it, end, grammar(boost::phoenix::ref(*path)),
                                     typename Grammar::skipper_type());
    if (!ok || it != end) {
      return Error(node, absl::StrCat("has malformed path data at character ", it - d.data(),
                                      ": \"", Snippet(d, it - d.data()), "\""));
    }
    return absl::OkStatus();
  }

  absl::Status ReadRect(const xmlNode* node, PathBuilder* path) {
    absl::StatusOr<double> x = LengthAttr(node, "x", 0.0), y = LengthAttr(node, "y", 0.0);
    absl::StatusOr<double> w = LengthAttr(node, "width", std::nullopt);
    absl::StatusOr<double> h = LengthAttr(node, "height", std::nullopt);
    for (const auto* v : {&x, &y, &w, &h}) {
      if (!v->ok()) return v->status();
    }
    if (!(*w > 0.0) || !(*h > 0.0)) {
      notes_.push_back(absl::StrCat("skipped <rect> at line ", xmlGetLineNo(node),
                                    ": width and height must be > 0"));
      return absl::OkStatus();
    }
    absl::StatusOr<double> rx = LengthAttr(node, "rx", -1.0), ry = LengthAttr(node, "ry", -1.0);
    if (!rx.ok()) return rx.status();
    if (!ry.ok()) return ry.status();
    double a = *rx, b = *ry;
    if (a < 0.0 && b < 0.0) a = b = 0.0;
    if (a < 0.0) a = b;
    if (b < 0.0) b = a;
    a = std::min(a, 0.5 * *w);
    b = std::min(b, 0.5 * *h);
    using Abs = PathBuilder::Abs;
    const double x0 = *x, y0 = *y, x1 = *x + *w, y1 = *y + *h;
    path->path_move_to(x0 + a, y0, Abs());
    path->path_line_to(x1 - a, y0, Abs());
    if (a > 0.0 && b > 0.0) path->path_elliptical_arc_to(a, b, 0, false, true, x1, y0 + b, Abs());
    path->path_line_to(x1, y1 - b, Abs());
    if (a > 0.0 && b > 0.0) path->path_elliptical_arc_to(a, b, 0, false, true, x1 - a, y1, Abs());
    path->path_line_to(x0 + a, y1, Abs());
    if (a > 0.0 && b > 0.0) path->path_elliptical_arc_to(a, b, 0, false, true, x0, y1 - b, Abs());
    path->path_line_to(x0, y0 + b, Abs());
    if (a > 0.0 && b > 0.0) path->path_elliptical_arc_to(a, b, 0, false, true, x0 + a, y0, Abs());
    path->path_close_subpath();
    path->path_exit();
    return absl::OkStatus();
  }

  absl::Status ReadEllipse(const xmlNode* node, bool circle, PathBuilder* path) {
    absl::StatusOr<double> cx = LengthAttr(node, "cx", 0.0), cy = LengthAttr(node, "cy", 0.0);
    if (!cx.ok()) return cx.status();
    if (!cy.ok()) return cy.status();
    double rx = 0.0, ry = 0.0;
    if (circle) {
      absl::StatusOr<double> r = LengthAttr(node, "r", std::nullopt);
      if (!r.ok()) return r.status();
      rx = ry = *r;
    } else {
      absl::StatusOr<double> a = LengthAttr(node, "rx", -1.0), b = LengthAttr(node, "ry", -1.0);
      if (!a.ok()) return a.status();
      if (!b.ok()) return b.status();
      rx = *a < 0.0 ? *b : *a;
      ry = *b < 0.0 ? *a : *b;
    }
    if (!(rx > 0.0) || !(ry > 0.0)) {
      notes_.push_back(absl::StrCat("skipped <", Name(node), "> at line ", xmlGetLineNo(node),
                                    ": radius must be > 0"));
      return absl::OkStatus();
    }
    path->AddEllipse({*cx, *cy}, rx, ry);
    return absl::OkStatus();
  }

  absl::Status ReadPoints(const xmlNode* node, bool closed, PathBuilder* path) {
    const std::string text = Attr(node, "points").value_or("");
    const std::optional<std::vector<double>> numbers = ParseNumbers(text);
    if (!numbers)
      return Error(node, absl::StrCat("has malformed points \"", Snippet(text, 0), "\""));
    if (numbers->size() % 2 != 0) {
      return Error(node, absl::StrCat("has an odd number of coordinates (", numbers->size(), ")"));
    }
    using Abs = PathBuilder::Abs;
    for (size_t i = 0; i + 1 < numbers->size(); i += 2) {
      if (i == 0) {
        path->path_move_to((*numbers)[i], (*numbers)[i + 1], Abs());
      } else {
        path->path_line_to((*numbers)[i], (*numbers)[i + 1], Abs());
      }
    }
    if (closed) path->path_close_subpath();
    path->path_exit();
    return absl::OkStatus();
  }

  absl::Status ReadLineElement(const xmlNode* node, PathBuilder* path) {
    absl::StatusOr<double> x1 = LengthAttr(node, "x1", 0.0), y1 = LengthAttr(node, "y1", 0.0);
    absl::StatusOr<double> x2 = LengthAttr(node, "x2", 0.0), y2 = LengthAttr(node, "y2", 0.0);
    for (const auto* v : {&x1, &y1, &x2, &y2}) {
      if (!v->ok()) return v->status();
    }
    using Abs = PathBuilder::Abs;
    path->path_move_to(*x1, *y1, Abs());
    path->path_line_to(*x2, *y2, Abs());
    path->path_exit();
    return absl::OkStatus();
  }

  // AddPieces maps the element's subpaths to millimetres and keeps them as
  // pieces, dropping lines shorter than the tolerance (their neighbours then
  // meet within it).
  void AddPieces(const xmlNode* node, const std::vector<Subpath>& subpaths, const Affine& ctm) {
    std::string base = absl::StrCat("<", Name(node));
    if (const std::optional<std::string> id = Attr(node, "id"))
      absl::StrAppend(&base, " id=\"", *id, "\"");
    absl::StrAppend(&base, "> at line ", xmlGetLineNo(node));
    for (size_t k = 0; k < subpaths.size(); ++k) {
      Piece piece;
      piece.source = subpaths.size() > 1 ? absl::StrCat(base, ", subpath ", k + 1) : base;
      for (const UserCurve& c : subpaths[k].curves) {
        switch (c.kind) {
          case UserCurve::kLine: {
            const Vec2 a = ctm.Apply(c.p[0]), b = ctm.Apply(c.p[1]);
            if (Distance(a, b) >= options_.tolerance)
              piece.segments.push_back(internal::MakeLine(a, b));
            break;
          }
          case UserCurve::kCubic:
            piece.segments.push_back(internal::MakeCubic(ctm.Apply(c.p[0]), ctm.Apply(c.p[1]),
                                                         ctm.Apply(c.p[2]), ctm.Apply(c.p[3])));
            break;
          case UserCurve::kArc: {
            const EllipticalArc e{ctm.Apply(c.arc.center), ctm.ApplyLinear(c.arc.u),
                                  ctm.ApplyLinear(c.arc.v), c.arc.start, c.arc.sweep};
            piece.segments.push_back(internal::ToSegment(e));
            break;
          }
        }
      }
      if (piece.segments.empty()) {
        notes_.push_back(absl::StrCat("skipped ", piece.source, ": shorter than the tolerance"));
        continue;
      }
      pieces_.push_back(std::move(piece));
    }
  }

  absl::string_view source_;
  const DrawingOptions& options_;
  std::vector<Piece> pieces_;
  std::map<std::string, int> skipped_;
  std::vector<std::string> notes_;
};

}  // namespace

absl::StatusOr<ImportedDrawing> ParseSvg(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source) {
  if (!(options.tolerance > 0.0)) {
    return absl::InvalidArgumentError("the joining tolerance must be > 0");
  }
  if (text.size() > static_cast<size_t>(std::numeric_limits<int>::max())) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": too large"));
  }
  static const bool initialized = [] {
    xmlInitParser();
    return true;
  }();
  (void)initialized;
  std::unique_ptr<xmlParserCtxt, XmlCtxtFree> ctxt(xmlNewParserCtxt());
  if (!ctxt) return absl::ResourceExhaustedError("cannot allocate an XML parser");
  // The first error is the one to report (later ones follow from it); the
  // handler keeps it, and XML_PARSE_NOERROR keeps libxml2 off stderr.
  XmlFirstError first;
  ctxt->_private = &first;
  ctxt->sax->serror = RecordFirstXmlError;
  const std::string url(source);
  // No network, no external entities or DTDs (not asked for).
  std::unique_ptr<xmlDoc, XmlDocFree> doc(
      xmlCtxtReadMemory(ctxt.get(), text.data(), static_cast<int>(text.size()), url.c_str(),
                        nullptr, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING));
  if (!doc || first.seen) {
    std::string message = first.seen ? first.message : "not well-formed XML";
    while (!message.empty() && absl::ascii_isspace(static_cast<unsigned char>(message.back()))) {
      message.pop_back();
    }
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": line ", first.line, ": not well-formed XML: ", message));
  }
  const xmlNode* root = xmlDocGetRootElement(doc.get());
  if (!root || !IsSvgElement(root) || Name(root) != "svg") {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": the root element is <", root ? Name(root) : "", ">, not <svg>"));
  }
  ImportedDrawing drawing;
  SvgReader reader(source, options);
  if (absl::Status status = reader.ReadRoot(root, &drawing); !status.ok()) return status;
  reader.AppendWarnings(&drawing.warnings);
  if (reader.pieces().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        source,
        ": no closed path: no <path>, <rect>, <circle>, <ellipse> or <polygon> with an "
        "outline"));
  }
  bool any_closed = false;
  for (const Piece& p : reader.pieces()) {
    any_closed = any_closed || Distance(internal::StartPoint(p.segments.front()),
                                        internal::EndPoint(p.segments.back())) <= options.tolerance;
  }
  absl::StatusOr<std::vector<internal::AssembledLoop>> loops =
      internal::ChainPieces(reader.pieces(), options.tolerance);
  if (!loops.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", any_closed ? "" : "no closed path: ", loops.status().message()));
  }
  drawing.pockets = internal::NestLoops(*loops, options.tolerance);
  if (drawing.pockets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no closed path"));
  }
  return drawing;
}

absl::StatusOr<ImportedDrawing> ReadSvgFile(const std::string& path,
                                            const DrawingOptions& options) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseSvg(*text, options, path);
}

}  // namespace pocketing::client
