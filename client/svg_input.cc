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
#include <string>
#include <svgpp/parser/grammar/path_data.hpp>
#include <svgpp/parser/grammar/transform.hpp>
#include <tuple>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/internal/curves.h"
#include "client/internal/loop_assembly.h"
#include "client/json_input.h"

namespace pocketing::client {
namespace {

namespace qi = boost::spirit::qi;
using internal::Affine;
using internal::EllipticalArc;
using internal::Piece;
using internal::SvgPieces;

constexpr double kPi = std::numbers::pi;
constexpr double kMmPerPx = 25.4 / 96.0;
constexpr double kPxPerMm = 96.0 / 25.4;
constexpr const char* kSvgNamespace = "http://www.w3.org/2000/svg";
constexpr const char* kXlinkNamespace = "http://www.w3.org/1999/xlink";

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

// Href returns a <use>'s reference: SVG 2's `href` wins over SVG 1.1's
// `xlink:href` (in the XLink namespace, however the prefix is spelled).
std::optional<std::string> Href(const xmlNode* node) {
  if (std::optional<std::string> plain = Attr(node, "href")) return plain;
  xmlChar* v = xmlGetNsProp(node, reinterpret_cast<const xmlChar*>("href"),
                            reinterpret_cast<const xmlChar*>(kXlinkNamespace));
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

// StyleProperty returns the last declaration of `property` in the element's
// `style` attribute (CSS: the last one wins), without "!important".
std::optional<std::string> StyleProperty(const xmlNode* node, absl::string_view property) {
  const std::optional<std::string> style = Attr(node, "style");
  if (!style) return std::nullopt;
  std::optional<std::string> found;
  for (absl::string_view declaration : absl::StrSplit(*style, ';')) {
    const size_t colon = declaration.find(':');
    if (colon == absl::string_view::npos) continue;
    if (!absl::EqualsIgnoreCase(absl::StripAsciiWhitespace(declaration.substr(0, colon)),
                                property)) {
      continue;
    }
    absl::string_view value = absl::StripAsciiWhitespace(declaration.substr(colon + 1));
    if (absl::EndsWithIgnoreCase(value, "!important")) {
      value = absl::StripAsciiWhitespace(value.substr(0, value.size() - 10));
    }
    found = absl::AsciiStrToLower(value);
  }
  return found;
}

// Property returns a presentation property: the `style` declaration wins
// over the attribute of the same name (CSS specificity; no <style> sheets).
std::optional<std::string> Property(const xmlNode* node, const char* name) {
  if (std::optional<std::string> s = StyleProperty(node, name)) return s;
  if (std::optional<std::string> a = Attr(node, name)) {
    return absl::AsciiStrToLower(absl::StripAsciiWhitespace(*a));
  }
  return std::nullopt;
}

// Mm formats a point of the result (millimetres) for messages.
std::string Mm(Vec2 p) { return absl::StrFormat("(%.6g, %.6g) mm", p.x, p.y); }

Affine Translation(double x, double y) { return Affine{1.0, 0.0, 0.0, 1.0, x, y}; }

// AspectRatio is a parsed preserveAspectRatio: align factors (0 min, 0.5
// mid, 1 max) per axis, or none; meet or slice.
struct AspectRatio {
  bool none = false;
  double ax = 0.5, ay = 0.5;
  bool slice = false;
};

// ParseAspectRatio reads "[defer] <align> [meet|slice]" (case-insensitive);
// nullopt when malformed.
std::optional<AspectRatio> ParseAspectRatio(absl::string_view text) {
  std::vector<std::string> tokens =
      absl::StrSplit(absl::AsciiStrToLower(text), absl::ByAnyChar(" \t\r\n"), absl::SkipEmpty());
  AspectRatio r;
  size_t i = 0;
  if (i < tokens.size() && tokens[i] == "defer") ++i;  // only for <image>
  if (i == tokens.size()) return tokens.empty() ? std::optional<AspectRatio>(r) : std::nullopt;
  const std::string& align = tokens[i++];
  if (align == "none") {
    r.none = true;
  } else {
    if (align.size() != 8 || align[0] != 'x' || align[4] != 'y') return std::nullopt;
    auto factor = [](absl::string_view s) -> std::optional<double> {
      if (s == "min") return 0.0;
      if (s == "mid") return 0.5;
      if (s == "max") return 1.0;
      return std::nullopt;
    };
    const std::optional<double> ax = factor(absl::string_view(align).substr(1, 3));
    const std::optional<double> ay = factor(absl::string_view(align).substr(5, 3));
    if (!ax || !ay) return std::nullopt;
    r.ax = *ax;
    r.ay = *ay;
  }
  if (i < tokens.size()) {
    if (tokens[i] == "slice") {
      r.slice = true;
    } else if (tokens[i] != "meet") {
      return std::nullopt;
    }
    ++i;
  }
  if (i != tokens.size()) return std::nullopt;
  return r;
}

// ViewBoxTransform is SVG's viewBox-to-viewport transform: the map from the
// viewBox (bx, by, bw, bh) to the viewport at (x, y) of size (w, h), both in
// y-down coordinates (SVG 2, "Equivalent transform of an SVG viewport").
Affine ViewBoxTransform(const std::vector<double>& box, double x, double y, double w, double h,
                        const AspectRatio& par) {
  const double bx = box[0], by = box[1], bw = box[2], bh = box[3];
  double sx = w / bw, sy = h / bh;
  double tx = x - bx * sx, ty = y - by * sy;
  if (!par.none) {
    sx = sy = par.slice ? std::max(sx, sy) : std::min(sx, sy);
    tx = x - bx * sx + par.ax * (w - bw * sx);
    ty = y - by * sy + par.ay * (h - bh * sy);
  }
  return Affine{sx, 0.0, 0.0, sy, tx, ty};
}

// Context is what an element inherits from where it is drawn.
struct Context {
  // ctm maps the element's parent's user units to the result's millimetres.
  Affine ctm;
  // fill_rule is the inherited `fill-rule` (CSS: inherited; initial nonzero).
  FillRule fill_rule = FillRule::kNonZero;
  // viewport is the size (user units) of the nearest viewport, which
  // percentages refer to; unknown when the root gives neither a viewBox nor a
  // width and height.
  std::optional<Vec2> viewport;
  // clone_suffix names the <use> chain of a clone (innermost first):
  // ", cloned by <use> at line 30".
  std::string clone_suffix;
  // use_depth is the number of <use> elements the element is cloned through.
  int use_depth = 0;
};

// Limits that keep a hostile or broken drawing from exhausting memory: <use>
// chains nest at most kMaxUseDepth deep, and a drawing (with every clone
// expanded) holds at most kMaxElements drawn elements and kMaxSegments
// segments.
constexpr int kMaxUseDepth = 32;
constexpr size_t kMaxElements = size_t{1} << 17;
constexpr size_t kMaxSegments = size_t{1} << 22;

// Elements that draw nothing themselves (or that this reader does not draw);
// <symbol> is drawn only through a <use>.
constexpr const char* kSilent[] = {
    "defs",           "symbol",         "clipPath", "mask",  "marker",        "pattern",
    "linearGradient", "radialGradient", "filter",   "title", "desc",          "metadata",
    "style",          "script",         "text",     "image", "foreignObject", "view"};

bool IsSilent(absl::string_view name) {
  for (const char* s : kSilent) {
    if (name == s) return true;
  }
  return false;
}

// SvgReader walks the element tree and collects pieces in millimetres.
class SvgReader {
 public:
  SvgReader(absl::string_view text, absl::string_view source, const DrawingOptions& options)
      : text_(text), source_(source), options_(options) {
    line_starts_.push_back(0);
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') line_starts_.push_back(i + 1);
    }
  }

  absl::Status ReadRoot(const xmlNode* root, ImportedDrawing* drawing) {
    IndexIds(root);
    Context context;
    absl::Status status = RootViewport(root, drawing, &context);
    if (!status.ok()) return status;
    context.fill_rule = FillRuleOf(root, context);
    return ReadChildren(root, context);
  }

  std::vector<Piece>& pieces() { return pieces_; }
  std::vector<FillRule>& group_rules() { return group_rules_; }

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
  // Line returns the line where the element's start tag begins. libxml2
  // gives the line where it ends, which for an Inkscape-style tag (one
  // attribute a line) is several lines further down. No '<' can occur inside
  // a tag, so when the end line does not hold "<name", the nearest line above
  // it that holds a '<' is where the tag begins (it must hold "<name").
  long Line(const xmlNode* node) const {
    const long end = xmlGetLineNo(node);
    if (end < 1 || static_cast<size_t>(end) > line_starts_.size()) return end;
    if (const auto it = lines_.find(node); it != lines_.end()) return it->second;
    std::string tag = "<";
    if (node->ns && node->ns->prefix) {
      absl::StrAppend(&tag, reinterpret_cast<const char*>(node->ns->prefix), ":");
    }
    absl::StrAppend(&tag, Name(node));
    auto text_of = [this](long line) {
      const size_t from = line_starts_[line - 1];
      const size_t to =
          static_cast<size_t>(line) < line_starts_.size() ? line_starts_[line] : text_.size();
      return text_.substr(from, to - from);
    };
    auto holds_tag = [&tag](absl::string_view line) {
      for (size_t at = line.find(tag); at != absl::string_view::npos; at = line.find(tag, at + 1)) {
        const size_t next = at + tag.size();
        if (next == line.size() || absl::ascii_isspace(static_cast<unsigned char>(line[next])) ||
            line[next] == '/' || line[next] == '>') {
          return true;
        }
      }
      return false;
    };
    long start = end;
    if (!holds_tag(text_of(end))) {
      for (long l = end - 1; l >= 1; --l) {
        const absl::string_view line = text_of(l);
        if (line.find('<') == absl::string_view::npos) continue;
        if (holds_tag(line)) start = l;
        break;
      }
    }
    lines_.emplace(node, start);
    return start;
  }

  // Describe names an element for messages: `<circle id="hole"> at line 12`.
  std::string Describe(const xmlNode* node) const {
    std::string s = absl::StrCat("<", Name(node));
    if (const std::optional<std::string> id = Attr(node, "id")) {
      absl::StrAppend(&s, " id=\"", absl::Utf8SafeCHexEscape(*id), "\"");
    }
    absl::StrAppend(&s, "> at line ", Line(node));
    return s;
  }

  absl::Status Error(const xmlNode* node, absl::string_view message,
                     const Context* context = nullptr) const {
    std::string where = absl::StrCat("<", Name(node));
    if (const std::optional<std::string> id = Attr(node, "id")) {
      absl::StrAppend(&where, " id=\"", absl::Utf8SafeCHexEscape(*id), "\"");
    }
    absl::StrAppend(&where, ">");
    if (context && !context->clone_suffix.empty()) {
      absl::StrAppend(&where, " (", absl::string_view(context->clone_suffix).substr(2), ")");
    }
    return absl::InvalidArgumentError(
        absl::StrCat(source_, ": line ", Line(node), ": ", where, " ", message));
  }

  // Degenerate reports a shape that encloses nothing: skipped with a warning,
  // or refused when strict. `at` is a point of it in the result (mm).
  absl::Status Degenerate(const xmlNode* node, const Context& context, Vec2 at,
                          absl::string_view why) {
    const std::string what =
        absl::StrCat(Describe(node), context.clone_suffix, ", at ", Mm(at), ": ", why);
    if (options_.strict) {
      return absl::InvalidArgumentError(absl::StrCat(source_, ": ", what, " (refused: strict)"));
    }
    notes_.push_back(absl::StrCat("skipped ", what));
    return absl::OkStatus();
  }

  // Refuse reports something skipped that changes what is drawn: a warning,
  // or an error when strict.
  absl::Status Refuse(const xmlNode* node, const Context& context, absl::string_view why) {
    const std::string what = absl::StrCat(Describe(node), context.clone_suffix, ": ", why);
    if (options_.strict) {
      return absl::InvalidArgumentError(absl::StrCat(source_, ": ", what, " (refused: strict)"));
    }
    notes_.push_back(absl::StrCat("skipped ", what));
    return absl::OkStatus();
  }

  // IndexIds maps every SVG element's id to the first element that has it
  // (as getElementById does), walking the tree without recursion.
  void IndexIds(const xmlNode* root) {
    std::vector<const xmlNode*> stack = {root};
    while (!stack.empty()) {
      const xmlNode* node = stack.back();
      stack.pop_back();
      if (IsSvgElement(node)) {
        if (const std::optional<std::string> id = Attr(node, "id")) {
          auto [it, inserted] = ids_.emplace(*id, node);
          if (!inserted) duplicate_ids_.emplace(*id, node);
        }
      }
      // Children pushed in reverse so that they pop in document order (the
      // first element of a duplicated id wins).
      std::vector<const xmlNode*> children;
      for (const xmlNode* c = node->children; c; c = c->next) {
        if (c->type == XML_ELEMENT_NODE) children.push_back(c);
      }
      stack.insert(stack.end(), children.rbegin(), children.rend());
    }
  }

  // FillRuleOf returns the element's fill-rule given the inherited one.
  FillRule FillRuleOf(const xmlNode* node, const Context& context) {
    const std::optional<std::string> v = Property(node, "fill-rule");
    if (!v || *v == "inherit" || *v == "unset") return context.fill_rule;
    if (*v == "nonzero" || *v == "initial") return FillRule::kNonZero;
    if (*v == "evenodd") return FillRule::kEvenOdd;
    notes_.push_back(
        absl::StrCat(Describe(node), context.clone_suffix, ": fill-rule \"",
                     absl::Utf8SafeCHexEscape(*v), "\" is not nonzero or evenodd; inherited ",
                     context.fill_rule == FillRule::kNonZero ? "nonzero" : "evenodd", " is used"));
    return context.fill_rule;
  }

  // RootViewport sets the map from root user units to millimetres with y up,
  // from width, height, viewBox and preserveAspectRatio.
  absl::Status RootViewport(const xmlNode* root, ImportedDrawing* drawing, Context* context) {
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
      absl::StatusOr<AspectRatio> par = AspectRatioOf(root, *context);
      if (!par.ok()) return par.status();
      const Affine view = ViewBoxTransform(*box, 0.0, 0.0, *width_mm, *height_mm, *par);
      // y up: y_cad = height - y_viewport.
      context->ctm = internal::Compose(Affine{1.0, 0.0, 0.0, -1.0, 0.0, *height_mm}, view);
      context->viewport = Vec2{bw, bh};
      drawing->source_unit = absl::StrFormat(
          "viewBox %g %g %g %g on %gmm x %gmm: 1 user unit = %g mm%s", bx, by, bw, bh, *width_mm,
          *height_mm, view.a, view.a == view.d ? "" : absl::StrFormat(" (x), %g mm (y)", view.d));
      drawing->scale = view.a;
    } else {
      context->ctm = Affine{kMmPerPx, 0.0, 0.0, -kMmPerPx, 0.0, height_mm.value_or(0.0)};
      if (width_mm && height_mm) context->viewport = kPxPerMm * Vec2{*width_mm, *height_mm};
      drawing->source_unit = "no viewBox: 1 user unit = 1 px = 25.4/96 mm";
      drawing->scale = kMmPerPx;
      if (!height_mm) notes_.push_back("no height: y is flipped about y = 0");
    }
    drawing->unit = LengthUnit::kMillimetre;
    return absl::OkStatus();
  }

  // AspectRatioOf reads the element's preserveAspectRatio (default xMidYMid
  // meet); a malformed one is an error.
  absl::StatusOr<AspectRatio> AspectRatioOf(const xmlNode* node, const Context& context) const {
    const std::optional<std::string> v = Attr(node, "preserveAspectRatio");
    if (!v) return AspectRatio{};
    const std::optional<AspectRatio> par = ParseAspectRatio(*v);
    if (!par) {
      return Error(
          node,
          absl::StrCat("has a malformed preserveAspectRatio \"", absl::Utf8SafeCHexEscape(*v),
                       "\" (want [defer] none|xMinYMin..xMaxYMax [meet|slice])"),
          &context);
    }
    return *par;
  }

  absl::Status ReadChildren(const xmlNode* parent, const Context& context) {
    for (const xmlNode* child = parent->children; child; child = child->next) {
      if (!IsSvgElement(child)) continue;
      absl::Status status = ReadElement(child, context);
      if (!status.ok()) return status;
    }
    return absl::OkStatus();
  }

  // Hidden reports display="none" (attribute or style): the element and its
  // subtree draw nothing.
  static bool Hidden(const xmlNode* node) { return Property(node, "display") == "none"; }

  absl::StatusOr<Affine> TransformOf(const xmlNode* node, const Context& context) const {
    const std::optional<std::string> t = Attr(node, "transform");
    if (!t) return Affine{};
    TransformBuilder builder;
    const char* it = t->data();
    const char* end = t->data() + t->size();
    using Grammar = svgpp::transform_grammar<const char*, TransformBuilder, double>;
    static const Grammar grammar;
    const bool ok = qi::phrase_parse(it, end, grammar(boost::phoenix::ref(builder)),
                                     typename Grammar::skipper_type());
    if (!ok || it != end) {
      return Error(node,
                   absl::StrCat("has a malformed transform at character ", it - t->data(), ": \"",
                                Snippet(*t, it - t->data()), "\""),
                   &context);
    }
    return builder.map;
  }

  absl::Status ReadElement(const xmlNode* node, const Context& parent) {
    const absl::string_view name = Name(node);
    if (Hidden(node)) return absl::OkStatus();
    if (IsSilent(name)) return absl::OkStatus();
    if (++elements_ > kMaxElements) {
      return Error(node,
                   absl::StrCat("is beyond the limit of ", kMaxElements,
                                " drawn elements (with every <use> clone expanded)"),
                   &parent);
    }
    Context context = parent;
    context.fill_rule = FillRuleOf(node, parent);
    absl::StatusOr<Affine> transform = TransformOf(node, parent);
    if (!transform.ok()) return transform.status();
    context.ctm = internal::Compose(parent.ctm, *transform);
    if (name == "g" || name == "a" || name == "switch") return ReadChildren(node, context);
    if (name == "use") return ReadUse(node, context);
    if (name == "svg") return ReadViewport(node, context, std::nullopt, std::nullopt);
    PathBuilder path;
    absl::Status status = absl::OkStatus();
    if (name == "path") {
      status = ReadPathData(node, context, &path);
    } else if (name == "rect") {
      status = ReadRect(node, context, &path);
    } else if (name == "circle" || name == "ellipse") {
      status = ReadEllipse(node, context, name == "circle", &path);
    } else if (name == "polygon" || name == "polyline") {
      status = ReadPoints(node, context, name == "polygon", &path);
    } else if (name == "line") {
      status = ReadLineElement(node, context, &path);
    } else {
      ++skipped_[std::string(name)];
      return absl::OkStatus();
    }
    if (!status.ok()) return status;
    return AddPieces(node, context, path.subpaths(), name == "path");
  }

  // ReadUse draws the clone of the element a <use> refers to. `context`
  // already holds the <use>'s transform and fill-rule, which the clone
  // inherits (SVG 2: the clone is a child of the <use>; x, y translate it).
  absl::Status ReadUse(const xmlNode* use, const Context& context) {
    const std::optional<std::string> href = Href(use);
    if (!href || absl::StripAsciiWhitespace(*href).empty()) {
      return Refuse(use, context, "no href (nothing to clone)");
    }
    const absl::string_view ref = absl::StripAsciiWhitespace(*href);
    if (!absl::StartsWith(ref, "#")) {
      return Refuse(use, context,
                    absl::StrCat("href \"", absl::Utf8SafeCHexEscape(ref),
                                 "\" refers to another file; only references into this drawing "
                                 "(\"#id\") are read"));
    }
    const std::string id(ref.substr(1));
    const auto found = ids_.find(id);
    absl::StatusOr<double> x = LengthAttr(use, context, "x", 0.0, Axis::kX);
    absl::StatusOr<double> y = LengthAttr(use, context, "y", 0.0, Axis::kY);
    if (!x.ok()) return x.status();
    if (!y.ok()) return y.status();
    const Vec2 origin_mm = context.ctm.Apply({*x, *y});
    if (found == ids_.end()) {
      return Error(use,
                   absl::StrCat("at ", Mm(origin_mm), " refers to #", absl::Utf8SafeCHexEscape(id),
                                ", which no element of the drawing has"),
                   &context);
    }
    const xmlNode* target = found->second;
    if (const auto dup = duplicate_ids_.find(id); dup != duplicate_ids_.end()) {
      notes_.push_back(absl::StrCat(Describe(use), context.clone_suffix, ": id \"",
                                    absl::Utf8SafeCHexEscape(id), "\" is on ", Describe(target),
                                    " and ", Describe(dup->second), "; the first is cloned"));
    }
    // A cycle: the target is the <use> itself or contains it, or is being
    // cloned already further out.
    bool cycle = false;
    for (const xmlNode* a = use; a && !cycle; a = a->parent) cycle = a == target;
    for (const xmlNode* e : expanding_) cycle = cycle || e == target;
    if (cycle) {
      return Error(use,
                   absl::StrCat("refers to #", absl::Utf8SafeCHexEscape(id), " (", Describe(target),
                                "), which contains this <use>: a <use> cycle"),
                   &context);
    }
    if (context.use_depth >= kMaxUseDepth) {
      return Error(use,
                   absl::StrCat("refers to #", absl::Utf8SafeCHexEscape(id), " through more than ",
                                kMaxUseDepth, " nested <use> elements"),
                   &context);
    }
    if (!IsSvgElement(target) || (IsSilent(Name(target)) && Name(target) != "symbol")) {
      notes_.push_back(absl::StrCat(Describe(use), context.clone_suffix, ": refers to ",
                                    Describe(target), ", which draws nothing"));
      return absl::OkStatus();
    }
    Context clone = context;
    clone.ctm = internal::Compose(context.ctm, Translation(*x, *y));
    clone.use_depth = context.use_depth + 1;
    clone.clone_suffix = absl::StrCat(", cloned by ", Describe(use), context.clone_suffix);
    expanding_.push_back(target);
    absl::Status status;
    if (Name(target) == "symbol" || Name(target) == "svg") {
      // The <use>'s width and height (when given) size the viewport
      // instead of the element's own.
      std::optional<double> width, height;
      for (auto [attr, axis, out] :
           {std::tuple{"width", Axis::kX, &width}, std::tuple{"height", Axis::kY, &height}}) {
        if (!Attr(use, attr)) continue;
        absl::StatusOr<double> v = LengthAttr(use, context, attr, std::nullopt, axis);
        if (!v.ok()) {
          status = v.status();
          break;
        }
        *out = *v;
      }
      if (status.ok() && !Hidden(target)) {
        // A <symbol>'s own transform is not part of SVG; a nested <svg>'s
        // is (SVG 2).
        Context inner = clone;
        inner.fill_rule = FillRuleOf(target, clone);
        if (Name(target) == "svg") {
          absl::StatusOr<Affine> t = TransformOf(target, clone);
          if (t.ok()) {
            inner.ctm = internal::Compose(clone.ctm, *t);
          } else {
            status = t.status();
          }
        }
        if (status.ok()) status = ReadViewport(target, inner, width, height);
      }
    } else {
      status = ReadElement(target, clone);
    }
    expanding_.pop_back();
    return status;
  }

  // ReadViewport draws the children of a <symbol> (cloned) or a nested
  // <svg>: a viewport at (x, y) of size width x height (default 100% of the
  // enclosing viewport, or `width`/`height` from the <use>), into which the
  // element's viewBox is fitted by its preserveAspectRatio. The viewport
  // does not clip (pockets are not clipped).
  absl::Status ReadViewport(const xmlNode* node, const Context& context,
                            std::optional<double> width, std::optional<double> height) {
    absl::StatusOr<double> x = LengthAttr(node, context, "x", 0.0, Axis::kX);
    absl::StatusOr<double> y = LengthAttr(node, context, "y", 0.0, Axis::kY);
    if (!x.ok()) return x.status();
    if (!y.ok()) return y.status();
    std::optional<double> size[2] = {width, height};
    const char* const names[2] = {"width", "height"};
    for (int i = 0; i < 2; ++i) {
      if (size[i] || !Attr(node, names[i])) continue;
      absl::StatusOr<double> v =
          LengthAttr(node, context, names[i], std::nullopt, i == 0 ? Axis::kX : Axis::kY);
      if (!v.ok()) return v.status();
      size[i] = *v;
    }
    // Absent: 100% of the enclosing viewport.
    for (int i = 0; i < 2; ++i) {
      if (!size[i] && context.viewport)
        size[i] = i == 0 ? context.viewport->x : context.viewport->y;
    }
    const Vec2 origin_mm = context.ctm.Apply({*x, *y});
    if ((size[0] && !(*size[0] > 0.0)) || (size[1] && !(*size[1] > 0.0))) {
      return Degenerate(node, context, origin_mm,
                        "a viewport of zero width or height draws nothing");
    }
    Context inner = context;
    inner.ctm = internal::Compose(context.ctm, Translation(*x, *y));
    inner.viewport =
        size[0] && size[1] ? std::optional<Vec2>(Vec2{*size[0], *size[1]}) : std::nullopt;
    if (const std::optional<std::string> v = Attr(node, "viewBox")) {
      const std::optional<std::vector<double>> box = ParseNumbers(*v);
      if (!box || box->size() != 4 || !((*box)[2] > 0.0) || !((*box)[3] > 0.0)) {
        return Error(node,
                     absl::StrCat("has a malformed viewBox \"", absl::Utf8SafeCHexEscape(*v),
                                  "\" (want min-x min-y width height, sizes > 0)"),
                     &context);
      }
      if (!size[0] || !size[1]) {
        return Error(node,
                     "has a viewBox but no width and height, and the drawing's viewport has no "
                     "size to take 100% of",
                     &context);
      }
      absl::StatusOr<AspectRatio> par = AspectRatioOf(node, context);
      if (!par.ok()) return par.status();
      inner.ctm =
          internal::Compose(context.ctm, ViewBoxTransform(*box, *x, *y, *size[0], *size[1], *par));
      inner.viewport = Vec2{(*box)[2], (*box)[3]};
    }
    return ReadChildren(node, inner);
  }

  enum class Axis { kNone, kX, kY };

  // LengthAttr reads a length attribute in user units; `fallback` when
  // absent. Percentages are read only for `axis` kX/kY (of the nearest
  // viewport's width or height); elsewhere they are refused.
  absl::StatusOr<double> LengthAttr(const xmlNode* node, const Context& context, const char* name,
                                    std::optional<double> fallback, Axis axis = Axis::kNone) {
    const std::optional<std::string> v = Attr(node, name);
    if (!v || absl::StripAsciiWhitespace(*v).empty() || *v == "auto") {
      if (fallback) return *fallback;
      return Error(node, absl::StrCat("has no ", name), &context);
    }
    const std::optional<Length> length = ParseLength(*v);
    if (!length) {
      return Error(node, absl::StrCat("has a malformed ", name, " \"", *v, "\""), &context);
    }
    if (length->unit == "%" && axis != Axis::kNone) {
      if (!context.viewport) {
        return Error(node,
                     absl::StrCat(name, " \"", *v,
                                  "\" is a percentage of a viewport of unknown size (give the "
                                  "root a viewBox, or width and height)"),
                     &context);
      }
      return length->value / 100.0 * (axis == Axis::kX ? context.viewport->x : context.viewport->y);
    }
    const std::optional<double> px = PxPerUnit(length->unit);
    if (!px) {
      return Error(node,
                   absl::StrCat(name, " \"", *v,
                                "\" is relative (%, em, ex); give it in px, mm, cm, in, pt or pc"),
                   &context);
    }
    return length->value * *px;
  }

  absl::Status ReadPathData(const xmlNode* node, const Context& context, PathBuilder* path) {
    const std::string d = Attr(node, "d").value_or("");
    const char* it = d.data();
    const char* end = d.data() + d.size();
    using Grammar = svgpp::path_data_grammar<const char*, PathBuilder, double>;
    static const Grammar grammar;
    const bool ok = qi::phrase_parse(it, end, grammar(boost::phoenix::ref(*path)),
                                     typename Grammar::skipper_type());
    if (!ok || it != end) {
      return Error(node,
                   absl::StrCat("has malformed path data at character ", it - d.data(), ": \"",
                                Snippet(d, it - d.data()), "\""),
                   &context);
    }
    return absl::OkStatus();
  }

  absl::Status ReadRect(const xmlNode* node, const Context& context, PathBuilder* path) {
    absl::StatusOr<double> x = LengthAttr(node, context, "x", 0.0);
    absl::StatusOr<double> y = LengthAttr(node, context, "y", 0.0);
    absl::StatusOr<double> w = LengthAttr(node, context, "width", std::nullopt);
    absl::StatusOr<double> h = LengthAttr(node, context, "height", std::nullopt);
    for (const auto* v : {&x, &y, &w, &h}) {
      if (!v->ok()) return v->status();
    }
    if (!(*w > 0.0) || !(*h > 0.0)) {
      return Degenerate(node, context, context.ctm.Apply({*x, *y}), "width and height must be > 0");
    }
    absl::StatusOr<double> rx = LengthAttr(node, context, "rx", -1.0);
    absl::StatusOr<double> ry = LengthAttr(node, context, "ry", -1.0);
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

  absl::Status ReadEllipse(const xmlNode* node, const Context& context, bool circle,
                           PathBuilder* path) {
    absl::StatusOr<double> cx = LengthAttr(node, context, "cx", 0.0);
    absl::StatusOr<double> cy = LengthAttr(node, context, "cy", 0.0);
    if (!cx.ok()) return cx.status();
    if (!cy.ok()) return cy.status();
    double rx = 0.0, ry = 0.0;
    if (circle) {
      absl::StatusOr<double> r = LengthAttr(node, context, "r", std::nullopt);
      if (!r.ok()) return r.status();
      rx = ry = *r;
    } else {
      absl::StatusOr<double> a = LengthAttr(node, context, "rx", -1.0);
      absl::StatusOr<double> b = LengthAttr(node, context, "ry", -1.0);
      if (!a.ok()) return a.status();
      if (!b.ok()) return b.status();
      rx = *a < 0.0 ? *b : *a;
      ry = *b < 0.0 ? *a : *b;
    }
    if (!(rx > 0.0) || !(ry > 0.0)) {
      return Degenerate(node, context, context.ctm.Apply({*cx, *cy}), "radius must be > 0");
    }
    path->AddEllipse({*cx, *cy}, rx, ry);
    return absl::OkStatus();
  }

  absl::Status ReadPoints(const xmlNode* node, const Context& context, bool closed,
                          PathBuilder* path) {
    const std::string text = Attr(node, "points").value_or("");
    const std::optional<std::vector<double>> numbers = ParseNumbers(text);
    if (!numbers) {
      return Error(node, absl::StrCat("has malformed points \"", Snippet(text, 0), "\""), &context);
    }
    if (numbers->size() % 2 != 0) {
      return Error(node, absl::StrCat("has an odd number of coordinates (", numbers->size(), ")"),
                   &context);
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

  absl::Status ReadLineElement(const xmlNode* node, const Context& context, PathBuilder* path) {
    absl::StatusOr<double> x1 = LengthAttr(node, context, "x1", 0.0);
    absl::StatusOr<double> y1 = LengthAttr(node, context, "y1", 0.0);
    absl::StatusOr<double> x2 = LengthAttr(node, context, "x2", 0.0);
    absl::StatusOr<double> y2 = LengthAttr(node, context, "y2", 0.0);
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
  // pieces of one new fill group (the element's fill-rule), dropping lines
  // shorter than the tolerance (their neighbours then meet within it).
  // Sources name the subpath (from 1) of a <path>; other shapes have one.
  absl::Status AddPieces(const xmlNode* node, const Context& context,
                         const std::vector<Subpath>& subpaths, bool is_path) {
    const Affine& ctm = context.ctm;
    const uint32_t group = static_cast<uint32_t>(group_rules_.size());
    bool any = false;
    for (size_t k = 0; k < subpaths.size(); ++k) {
      Piece piece;
      piece.group = group;
      piece.source = absl::StrCat(Describe(node), is_path ? absl::StrCat(", subpath ", k + 1) : "",
                                  context.clone_suffix);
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
            // The affine image of an elliptical arc is the elliptical arc of
            // the mapped center and semi-diameters: exact under any
            // transform.
            const EllipticalArc e{ctm.Apply(c.arc.center), ctm.ApplyLinear(c.arc.u),
                                  ctm.ApplyLinear(c.arc.v), c.arc.start, c.arc.sweep};
            piece.segments.push_back(internal::ToSegment(e));
            break;
          }
        }
      }
      if (piece.segments.empty()) {
        // Only line-only subpaths end up empty (curves are always kept).
        const Vec2 at = subpaths[k].curves.empty() ? Vec2{} : ctm.Apply(subpaths[k].curves[0].p[0]);
        const std::string what =
            absl::StrCat(piece.source, ", at ", Mm(at), ": shorter than the tolerance");
        if (options_.strict) {
          return absl::InvalidArgumentError(
              absl::StrCat(source_, ": ", what, " (refused: strict)"));
        }
        notes_.push_back(absl::StrCat("skipped ", what));
        continue;
      }
      segments_ += piece.segments.size();
      if (segments_ > kMaxSegments) {
        return Error(node,
                     absl::StrCat("is beyond the limit of ", kMaxSegments,
                                  " segments (with every <use> clone expanded)"),
                     &context);
      }
      pieces_.push_back(std::move(piece));
      any = true;
    }
    if (any) group_rules_.push_back(context.fill_rule);
    return absl::OkStatus();
  }

  absl::string_view text_;
  absl::string_view source_;
  const DrawingOptions& options_;
  std::vector<size_t> line_starts_;               // offset of each line's first character
  mutable std::map<const xmlNode*, long> lines_;  // Line's answers (a memo)
  std::vector<Piece> pieces_;
  std::vector<FillRule> group_rules_;
  std::map<std::string, int> skipped_;
  std::vector<std::string> notes_;
  std::map<std::string, const xmlNode*> ids_;
  std::map<std::string, const xmlNode*> duplicate_ids_;
  std::vector<const xmlNode*> expanding_;
  size_t elements_ = 0;
  size_t segments_ = 0;
};

// WithWarnings appends a summary of the warnings to an error, so that what
// was skipped (often the cause) is not lost with the result.
absl::Status WithWarnings(const absl::Status& status, const std::vector<std::string>& warnings) {
  if (status.ok() || warnings.empty()) return status;
  constexpr size_t kShown = 5;
  std::vector<std::string> shown(warnings.begin(),
                                 warnings.begin() + std::min(kShown, warnings.size()));
  std::string summary = absl::StrJoin(shown, "; ");
  if (warnings.size() > kShown)
    absl::StrAppend(&summary, "; and ", warnings.size() - kShown, " more");
  return absl::Status(
      status.code(),
      absl::StrCat(status.message(), " [while reading, ", warnings.size(),
                   warnings.size() == 1 ? " warning: " : " warnings: ", summary, "]"));
}

}  // namespace

namespace internal {

absl::StatusOr<SvgPieces> ReadSvgPieces(absl::string_view text, const DrawingOptions& options,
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
  // No network, no external entities or DTDs (not asked for); line numbers
  // beyond 65535 kept.
  std::unique_ptr<xmlDoc, XmlDocFree> doc(xmlCtxtReadMemory(
      ctxt.get(), text.data(), static_cast<int>(text.size()), url.c_str(), nullptr,
      XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING | XML_PARSE_BIG_LINES));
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
  SvgPieces out;
  SvgReader reader(text, source, options);
  absl::Status status = reader.ReadRoot(root, &out.drawing);
  reader.AppendWarnings(&out.drawing.warnings);
  if (!status.ok()) return WithWarnings(status, out.drawing.warnings);
  out.pieces = std::move(reader.pieces());
  out.group_rules = std::move(reader.group_rules());
  return out;
}

}  // namespace internal

absl::StatusOr<ImportedDrawing> ParseSvg(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source) {
  absl::StatusOr<internal::SvgPieces> read = internal::ReadSvgPieces(text, options, source);
  if (!read.ok()) return read.status();
  ImportedDrawing& drawing = read->drawing;
  if (read->pieces.empty()) {
    return WithWarnings(
        absl::InvalidArgumentError(absl::StrCat(
            source,
            ": no closed path: no <path>, <rect>, <circle>, <ellipse> or <polygon> with an "
            "outline")),
        drawing.warnings);
  }
  internal::AssemblyOptions assembly;
  assembly.tolerance = options.tolerance;
  assembly.strict = options.strict;
  assembly.group_rules = read->group_rules;
  // Each element is filled by its own fill-rule; elements combine even-odd,
  // so that a hole drawn as an element of its own (a <circle> or its <use>
  // clone inside the plate) is an island, as CAM programs read outlines.
  assembly.across_groups = FillRule::kEvenOdd;
  absl::StatusOr<internal::AssembledDrawing> assembled =
      internal::AssemblePockets(read->pieces, assembly);
  if (!assembled.ok()) {
    return WithWarnings(
        absl::InvalidArgumentError(absl::StrCat(
            source, ": ", absl::IsNotFound(assembled.status()) ? "no closed path: " : "",
            assembled.status().message())),
        drawing.warnings);
  }
  drawing.pockets = std::move(assembled->pockets);
  drawing.segment_sources = std::move(assembled->segment_sources);
  for (std::string& w : assembled->warnings) drawing.warnings.push_back(std::move(w));
  if (drawing.pockets.empty()) {
    return WithWarnings(absl::InvalidArgumentError(absl::StrCat(source, ": no closed path")),
                        drawing.warnings);
  }
  return std::move(drawing);
}

absl::StatusOr<ImportedDrawing> ReadSvgFile(const std::string& path,
                                            const DrawingOptions& options) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseSvg(*text, options, path);
}

}  // namespace pocketing::client
