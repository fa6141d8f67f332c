// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/dxf_input.h"

#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <span>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/internal/curves.h"
#include "client/internal/loop_assembly.h"
#include "client/json_input.h"

namespace pocketing::client {
namespace {

using internal::Affine;
using internal::Piece;

constexpr double kPi = std::numbers::pi;

// Group is one DXF group: a code line and its value line. `line` is the
// 1-based line number of the code.
struct Group {
  int code = 0;
  absl::string_view value;
  int line = 0;
};

absl::Status LineError(absl::string_view source, int line, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat(source, ": line ", line, ": ", message));
}

// ReadGroups splits the text into groups: pairs of lines, the first an
// integer group code, the second its value (surrounding blanks and a CR
// trimmed).
absl::StatusOr<std::vector<Group>> ReadGroups(absl::string_view text, absl::string_view source) {
  if (absl::StartsWith(text, "AutoCAD Binary DXF")) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": a binary DXF; only ASCII DXF is read (save as ASCII DXF)"));
  }
  if (absl::StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
  std::vector<absl::string_view> lines;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == absl::string_view::npos) end = text.size();
    lines.push_back(absl::StripAsciiWhitespace(text.substr(begin, end - begin)));
    begin = end + 1;
  }
  // A final blank line is the file's last newline doubled, not a group.
  while (!lines.empty() && lines.back().empty() && lines.size() % 2 == 1) lines.pop_back();
  std::vector<Group> groups;
  groups.reserve(lines.size() / 2);
  for (size_t i = 0; i < lines.size(); i += 2) {
    const int line = static_cast<int>(i) + 1;
    int code = 0;
    const absl::string_view c = lines[i];
    const auto [ptr, ec] = std::from_chars(c.data(), c.data() + c.size(), code);
    if (ec != std::errc() || ptr != c.data() + c.size() || code < 0 || code > 1071) {
      return LineError(source, line,
                       absl::StrCat("expected a group code (an integer 0..1071), got \"",
                                    absl::CHexEscape(c.substr(0, 40)), "\""));
    }
    if (i + 1 >= lines.size()) {
      return LineError(source, line,
                       absl::StrCat("the file ends after group code ", code,
                                    " without its value: the DXF is truncated"));
    }
    groups.push_back({code, lines[i + 1], line});
  }
  return groups;
}

// Parser reads numbers out of groups, keeping the first error so that entity
// code can read several values and check once.
class Parser {
 public:
  explicit Parser(absl::string_view source) : source_(source) {}

  double Real(const Group& g) {
    absl::string_view v = g.value;
    if (absl::StartsWith(v, "+")) v.remove_prefix(1);
    double x = 0.0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || ptr != v.data() + v.size() || !std::isfinite(x)) {
      Fail(g.line + 1, absl::StrCat("group code ", g.code, " expects a number, got \"",
                                    absl::CHexEscape(g.value.substr(0, 40)), "\""));
      return 0.0;
    }
    return x;
  }

  long long Integer(const Group& g) {
    absl::string_view v = g.value;
    if (absl::StartsWith(v, "+")) v.remove_prefix(1);
    long long x = 0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || ptr != v.data() + v.size()) {
      Fail(g.line + 1, absl::StrCat("group code ", g.code, " expects an integer, got \"",
                                    absl::CHexEscape(g.value.substr(0, 40)), "\""));
      return 0;
    }
    return x;
  }

  void Fail(int line, absl::string_view message) {
    if (status_.ok()) status_ = LineError(source_, line, message);
  }
  const absl::Status& status() const { return status_; }
  absl::string_view source() const { return source_; }

 private:
  absl::string_view source_;
  absl::Status status_;
};

// Entity is one entity's groups after its "0 <TYPE>" group.
struct Entity {
  absl::string_view type;
  int line = 0;
  std::span<const Group> groups;

  const Group* Find(int code) const {
    for (const Group& g : groups) {
      if (g.code == code) return &g;
    }
    return nullptr;
  }
  std::string Name() const { return absl::StrCat(type, " at line ", line); }
};

double RealOr(Parser& p, const Entity& e, int code, double fallback) {
  const Group* g = e.Find(code);
  return g ? p.Real(*g) : fallback;
}

double RequiredReal(Parser& p, const Entity& e, int code, absl::string_view what) {
  const Group* g = e.Find(code);
  if (!g) {
    p.Fail(e.line, absl::StrCat(e.Name(), " has no group ", code, " (", what, ")"));
    return 0.0;
  }
  return p.Real(*g);
}

// UnitScale returns the factor from $INSUNITS `code` to millimetres and the
// unit's name, or nullopt for units no drawing of a part is in.
std::optional<std::pair<double, const char*>> UnitScale(long long code) {
  switch (code) {
    case 0:
      return {{1.0, "unitless"}};
    case 1:
      return {{25.4, "inches"}};
    case 2:
      return {{304.8, "feet"}};
    case 3:
      return {{1609344.0, "miles"}};
    case 4:
      return {{1.0, "millimetres"}};
    case 5:
      return {{10.0, "centimetres"}};
    case 6:
      return {{1000.0, "metres"}};
    case 7:
      return {{1e6, "kilometres"}};
    case 8:
      return {{25.4e-6, "microinches"}};
    case 9:
      return {{25.4e-3, "mils"}};
    case 10:
      return {{914.4, "yards"}};
    case 11:
      return {{1e-7, "angstroms"}};
    case 12:
      return {{1e-6, "nanometres"}};
    case 13:
      return {{1e-3, "micrometres"}};
    case 14:
      return {{100.0, "decimetres"}};
    case 15:
      return {{1e4, "decametres"}};
    case 16:
      return {{1e5, "hectometres"}};
    case 21:
      return {{1200.0 / 3937.0 * 1000.0, "US survey feet"}};
    case 22:
      return {{1000.0 / 39.37, "US survey inches"}};
    case 23:
      return {{3600.0 / 3937.0 * 1000.0, "US survey yards"}};
    case 24:
      return {{6336000.0 / 3937.0 * 1000.0, "US survey miles"}};
    default:
      return std::nullopt;
  }
}

// EntityReader turns entities into pieces, in output units.
class EntityReader {
 public:
  EntityReader(Parser& parser, const DrawingOptions& options, double scale)
      : p_(parser), options_(options), scale_(scale) {}

  // Read handles one entity (for POLYLINE, with its VERTEX entities).
  void Read(const Entity& e, std::span<const Entity> vertices) {
    if (!options_.layers.empty()) {
      const Group* layer = e.Find(8);
      const absl::string_view name = layer ? layer->value : absl::string_view("0");
      bool wanted = false;
      for (const std::string& l : options_.layers) wanted = wanted || l == name;
      if (!wanted) return;
    }
    if (const Group* space = e.Find(67); space && p_.Integer(*space) == 1) {
      ++paper_space_;
      return;
    }
    if (e.type == "LINE") return ReadLine(e);
    if (e.type == "ARC") return ReadArc(e, false);
    if (e.type == "CIRCLE") return ReadArc(e, true);
    if (e.type == "LWPOLYLINE") return ReadLwPolyline(e);
    if (e.type == "POLYLINE") return ReadPolyline(e, vertices);
    if (e.type == "SPLINE") return ReadSpline(e);
    if (e.type == "ELLIPSE") return ReadEllipse(e);
    ++ignored_[std::string(e.type)];
  }

  std::vector<Piece>& pieces() { return pieces_; }

  void AppendWarnings(std::vector<std::string>* warnings) const {
    if (!ignored_.empty()) {
      std::vector<std::string> parts;
      for (const auto& [type, count] : ignored_) parts.push_back(absl::StrCat(count, " ", type));
      warnings->push_back(
          absl::StrCat("ignored entities (not pocket curves; blocks are not expanded): ",
                       absl::StrJoin(parts, ", ")));
    }
    if (paper_space_ > 0) {
      warnings->push_back(absl::StrCat("ignored ", paper_space_, " paper-space entities"));
    }
    for (const std::string& w : degenerate_) warnings->push_back(w);
  }

 private:
  // OcsToWorld returns the map from the entity's object coordinates (in file
  // units) to world coordinates in output units, or nullopt (with the error
  // recorded) when the entity is not in the XY plane.
  std::optional<Affine> OcsToWorld(const Entity& e) {
    const std::optional<int> sign = ExtrusionSign(e);
    if (!sign) return std::nullopt;
    Affine map = internal::Scaling(scale_);
    // The arbitrary axis algorithm for extrusion (0, 0, -1) gives the object
    // x axis (-1, 0, 0) and y axis (0, 1, 0).
    if (*sign < 0) map.a = -scale_;
    return map;
  }

  std::optional<int> ExtrusionSign(const Entity& e) {
    const double nx = RealOr(p_, e, 210, 0.0);
    const double ny = RealOr(p_, e, 220, 0.0);
    const double nz = RealOr(p_, e, 230, 1.0);
    const double n = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (!(n > 0.0) || std::abs(nx) > 1e-9 * n || std::abs(ny) > 1e-9 * n) {
      p_.Fail(e.line,
              absl::StrFormat("%s is not in the XY plane (extrusion direction (%g, %g, %g)): "
                              "only planar drawings in XY can be pocketed",
                              e.Name(), nx, ny, nz));
      return std::nullopt;
    }
    return nz > 0.0 ? 1 : -1;
  }

  void Add(const Entity& e, std::vector<v1::Segment> segments) {
    pieces_.push_back(Piece{std::move(segments), e.Name()});
  }

  void Degenerate(const Entity& e, absl::string_view why) {
    degenerate_.push_back(absl::StrCat("skipped ", e.Name(), ": ", why));
  }

  void ReadLine(const Entity& e) {
    const Vec2 a{RequiredReal(p_, e, 10, "start x"), RequiredReal(p_, e, 20, "start y")};
    const Vec2 b{RequiredReal(p_, e, 11, "end x"), RequiredReal(p_, e, 21, "end y")};
    if (!p_.status().ok()) return;
    const Vec2 wa = a * scale_, wb = b * scale_;
    if (Distance(wa, wb) < options_.tolerance) return Degenerate(e, "shorter than the tolerance");
    Add(e, {internal::MakeLine(wa, wb)});
  }

  void ReadArc(const Entity& e, bool full_circle) {
    const Vec2 c{RequiredReal(p_, e, 10, "center x"), RequiredReal(p_, e, 20, "center y")};
    const double r = RequiredReal(p_, e, 40, "radius");
    double start = 0.0, sweep = 2.0 * kPi;
    if (!full_circle) {
      const double a0 = RequiredReal(p_, e, 50, "start angle");
      const double a1 = RequiredReal(p_, e, 51, "end angle");
      // Counter-clockwise from a0 to a1, in degrees; equal angles: a full turn.
      double d = std::fmod(a1 - a0, 360.0);
      if (d <= 0.0) d += 360.0;
      start = a0 * kPi / 180.0;
      sweep = d * kPi / 180.0;
    }
    const std::optional<Affine> map = OcsToWorld(e);
    if (!p_.status().ok() || !map) return;
    if (!(r > 0.0)) {
      p_.Fail(e.line, absl::StrFormat("%s has radius %g; it must be > 0", e.Name(), r));
      return;
    }
    if (r * scale_ * sweep < options_.tolerance) return Degenerate(e, "shorter than the tolerance");
    Add(e, internal::Transformed(internal::MakeArc(c, r, start, sweep), *map));
  }

  // AddPolyline adds a polyline from vertices (object coordinates, file
  // units) with per-vertex bulges (bulges[i]: the piece from vertex i to
  // i + 1), closing it when `closed`.
  void AddPolyline(const Entity& e, std::vector<Vec2> points, std::vector<double> bulges,
                   bool closed, const Affine& map) {
    // Map first so that lengths compare with the tolerance in output units.
    for (Vec2& q : points) q = map.Apply(q);
    if (map.Determinant() < 0.0) {
      for (double& b : bulges) b = -b;
    }
    if (closed && !points.empty()) {
      points.push_back(points.front());
      bulges.push_back(0.0);
    }
    // Drop pieces shorter than the tolerance (repeated vertices): the piece
    // after a dropped vertex starts at the kept one, with its own bulge.
    std::vector<Vec2> kept;
    std::vector<double> kept_bulges;
    int dropped = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!kept.empty() && Distance(kept.back(), points[i]) < options_.tolerance) {
        if (i + 1 < points.size()) kept_bulges.back() = bulges[i];
        // The closing vertex is the first one again: keep it exact.
        if (i + 1 == points.size()) kept.back() = points[i];
        ++dropped;
        continue;
      }
      kept.push_back(points[i]);
      kept_bulges.push_back(i < bulges.size() ? bulges[i] : 0.0);
    }
    if (dropped > 0 && !(closed && dropped == 1 && kept.size() >= 3)) {
      degenerate_.push_back(
          absl::StrCat(e.Name(), ": dropped ", dropped, " piece(s) shorter than the tolerance"));
    }
    if (kept.size() < 2) return Degenerate(e, "fewer than two distinct vertices");
    v1::Segment segment;
    v1::Polyline* polyline = segment.mutable_polyline();
    bool any_bulge = false;
    for (size_t i = 0; i < kept.size(); ++i) {
      internal::SetPoint(kept[i], polyline->add_points());
      if (i + 1 < kept.size()) any_bulge = any_bulge || kept_bulges[i] != 0.0;
    }
    if (any_bulge) {
      for (size_t i = 0; i + 1 < kept.size(); ++i) polyline->add_bulges(kept_bulges[i]);
    }
    Add(e, {std::move(segment)});
  }

  void ReadLwPolyline(const Entity& e) {
    std::vector<Vec2> points;
    std::vector<double> bulges;
    long long flags = 0;
    // Vertex groups come in order: 10 starts a vertex, 20 and 42 belong to
    // the latest one.
    for (const Group& g : e.groups) {
      if (g.code == 70) flags = p_.Integer(g);
      if (g.code == 10) {
        points.push_back({p_.Real(g), 0.0});
        bulges.push_back(0.0);
      } else if ((g.code == 20 || g.code == 42) && points.empty()) {
        p_.Fail(g.line,
                absl::StrCat(e.Name(), ": group ", g.code, " before the first vertex (10)"));
      } else if (g.code == 20) {
        points.back().y = p_.Real(g);
      } else if (g.code == 42) {
        bulges.back() = p_.Real(g);
      }
    }
    if (const Group* count = e.Find(90); count && p_.status().ok()) {
      const long long n = p_.Integer(*count);
      if (n != static_cast<long long>(points.size())) {
        p_.Fail(e.line, absl::StrCat(e.Name(), " declares ", n, " vertices (group 90) but has ",
                                     points.size(), ": truncated or malformed"));
      }
    }
    const std::optional<Affine> map = OcsToWorld(e);
    if (!p_.status().ok() || !map) return;
    AddPolyline(e, std::move(points), std::move(bulges), (flags & 1) != 0, *map);
  }

  void ReadPolyline(const Entity& e, std::span<const Entity> vertices) {
    const Group* f = e.Find(70);
    const long long flags = f ? p_.Integer(*f) : 0;
    if ((flags & (16 | 64)) != 0) {
      ++ignored_[flags & 64 ? "POLYLINE (polyface mesh)" : "POLYLINE (3D mesh)"];
      return;
    }
    const bool three_d = (flags & 8) != 0;
    std::vector<Vec2> points;
    std::vector<double> bulges;
    for (const Entity& v : vertices) {
      const Group* vf = v.Find(70);
      const long long vflags = vf ? p_.Integer(*vf) : 0;
      // Spline frame control points are not on the curve; the fitted
      // vertices (flag 8) are.
      if ((vflags & 16) != 0) continue;
      points.push_back({RequiredReal(p_, v, 10, "x"), RequiredReal(p_, v, 20, "y")});
      bulges.push_back(three_d ? 0.0 : RealOr(p_, v, 42, 0.0));
    }
    std::optional<Affine> map = internal::Scaling(scale_);
    if (!three_d) map = OcsToWorld(e);
    if (!p_.status().ok() || !map) return;
    AddPolyline(e, std::move(points), std::move(bulges), (flags & 1) != 0, *map);
  }

  void ReadSpline(const Entity& e) {
    const Group* dg = e.Find(71);
    const long long degree = dg ? p_.Integer(*dg) : 3;
    std::vector<double> knots, weights;
    std::vector<Vec2> control;
    int fit_points = 0;
    for (const Group& g : e.groups) {
      if (g.code == 40) knots.push_back(p_.Real(g));
      if (g.code == 41) weights.push_back(p_.Real(g));
      if (g.code == 10) control.push_back({p_.Real(g), 0.0});
      if (g.code == 20 && !control.empty()) control.back().y = p_.Real(g);
      if (g.code == 11) ++fit_points;
    }
    if (!p_.status().ok()) return;
    const long long n = static_cast<long long>(control.size());
    if (n == 0) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " has ", fit_points,
                                   " fit points but no control points; only splines with control "
                                   "points are read (re-save the spline with its control points)"));
      return;
    }
    if (const Group* g = e.Find(73); g && p_.Integer(*g) != n) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " declares ", p_.Integer(*g),
                                   " control points (group 73) but has ", n));
      return;
    }
    if (const Group* g = e.Find(72); g && p_.Integer(*g) != static_cast<long long>(knots.size())) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " declares ", p_.Integer(*g),
                                   " knots (group 72) but has ", knots.size()));
      return;
    }
    if (degree < 1 || degree > 10) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " has degree ", degree, "; 1..10 are read"));
      return;
    }
    if (n < degree + 1 || static_cast<long long>(knots.size()) != n + degree + 1) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " has ", n, " control points and ", knots.size(),
                                   " knots; degree ", degree, " needs at least ", degree + 1,
                                   " control points and control points + ", degree + 1, " knots"));
      return;
    }
    if (!weights.empty() && static_cast<long long>(weights.size()) != n) {
      p_.Fail(e.line, absl::StrCat(e.Name(), " has ", weights.size(), " weights for ", n,
                                   " control points"));
      return;
    }
    bool all_one = true;
    for (double w : weights) all_one = all_one && w == 1.0;
    v1::Segment segment;
    v1::Nurbs* nurbs = segment.mutable_nurbs();
    nurbs->set_degree(static_cast<uint32_t>(degree));
    for (double k : knots) nurbs->add_knots(k);
    for (Vec2 q : control) internal::SetPoint(q * scale_, nurbs->add_control_points());
    if (!all_one) {
      for (double w : weights) nurbs->add_weights(w);
    }
    if (!internal::IsWellFormed(*nurbs)) {
      p_.Fail(e.line, absl::StrCat(e.Name(),
                                   ": knots must not decrease and must span a non-empty domain, "
                                   "weights must be > 0"));
      return;
    }
    Add(e, {std::move(segment)});
  }

  void ReadEllipse(const Entity& e) {
    const Vec2 c{RequiredReal(p_, e, 10, "center x"), RequiredReal(p_, e, 20, "center y")};
    const Vec2 major{RequiredReal(p_, e, 11, "major axis x"),
                     RequiredReal(p_, e, 21, "major axis y")};
    const double ratio = RequiredReal(p_, e, 40, "minor/major ratio");
    const double t0 = RealOr(p_, e, 41, 0.0);
    const double t1 = RealOr(p_, e, 42, 2.0 * kPi);
    const std::optional<int> sign = ExtrusionSign(e);
    if (!p_.status().ok() || !sign) return;
    if (!(ratio > 0.0 && ratio <= 1.0 + 1e-9) || !(Norm(major) > 0.0)) {
      p_.Fail(e.line, absl::StrFormat("%s needs a nonzero major axis and 0 < ratio <= 1 (ratio %g)",
                                      e.Name(), ratio));
      return;
    }
    // Parameter t runs counter-clockwise about the extrusion direction: the
    // minor axis is ratio · (N × major).
    const Vec2 minor = ratio * (*sign > 0 ? LeftNormal(major) : -LeftNormal(major));
    double sweep = std::fmod(t1 - t0, 2.0 * kPi);
    if (sweep <= 1e-12) sweep += 2.0 * kPi;
    internal::EllipticalArc arc{c * scale_, major * scale_, minor * scale_, t0, sweep};
    Add(e, {internal::ToSegment(arc)});
  }

  Parser& p_;
  const DrawingOptions& options_;
  double scale_;
  std::vector<Piece> pieces_;
  std::map<std::string, int> ignored_;
  int paper_space_ = 0;
  std::vector<std::string> degenerate_;
};

// Section is the groups between "0 SECTION / 2 <name>" and "0 ENDSEC".
struct Section {
  absl::string_view name;
  int line = 0;
  std::span<const Group> groups;
};

}  // namespace

absl::StatusOr<ImportedDrawing> ParseDxf(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source) {
  if (!(options.tolerance > 0.0)) {
    return absl::InvalidArgumentError("the joining tolerance must be > 0");
  }
  absl::StatusOr<std::vector<Group>> read = ReadGroups(text, source);
  if (!read.ok()) return read.status();
  const std::vector<Group>& groups = *read;
  const int last_line = groups.empty() ? 0 : groups.back().line + 1;

  // The file: sections until "0 EOF".
  std::vector<Section> sections;
  bool saw_eof = false;
  for (size_t i = 0; i < groups.size();) {
    const Group& g = groups[i];
    if (g.code == 999) {  // comment
      ++i;
      continue;
    }
    if (g.code == 0 && g.value == "EOF") {
      saw_eof = true;
      break;
    }
    if (g.code != 0 || g.value != "SECTION") {
      return LineError(source, g.line,
                       absl::StrCat("expected \"0 SECTION\" or \"0 EOF\", got \"", g.code, " ",
                                    absl::CHexEscape(g.value.substr(0, 40)), "\""));
    }
    if (i + 1 >= groups.size() || groups[i + 1].code != 2) {
      return LineError(source, g.line, "SECTION without a name (group 2): the DXF is truncated?");
    }
    size_t end = i + 2;
    while (end < groups.size() && !(groups[end].code == 0 && groups[end].value == "ENDSEC")) ++end;
    if (end == groups.size()) {
      return LineError(source, last_line,
                       absl::StrCat("the file ends inside the ", groups[i + 1].value,
                                    " section that starts at line ", g.line,
                                    " (no ENDSEC): the DXF is truncated"));
    }
    sections.push_back({groups[i + 1].value, g.line,
                        std::span<const Group>(groups).subspan(i + 2, end - (i + 2))});
    i = end + 1;
  }

  Parser parser(source);
  ImportedDrawing drawing;
  if (!saw_eof) {
    drawing.warnings.push_back(
        absl::StrCat("no \"0 EOF\" at the end (line ", last_line, "): the file may be truncated"));
  }

  // Units, from the HEADER.
  long long insunits = -1;
  for (const Section& s : sections) {
    if (s.name != "HEADER") continue;
    for (size_t i = 0; i + 1 < s.groups.size(); ++i) {
      if (s.groups[i].code == 9 && s.groups[i].value == "$INSUNITS" && s.groups[i + 1].code == 70) {
        insunits = parser.Integer(s.groups[i + 1]);
      }
    }
  }
  if (!parser.status().ok()) return parser.status();
  double scale = 1.0;
  if (insunits < 0) {
    drawing.source_unit = "no $INSUNITS: taken as millimetres";
  } else {
    const auto unit = UnitScale(insunits);
    if (!unit) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, ": $INSUNITS ", insunits, " is not a unit this reader knows"));
    }
    scale = unit->first;
    if (insunits == 1 && options.keep_inches) {
      scale = 1.0;
      drawing.unit = LengthUnit::kInch;
      drawing.source_unit = "$INSUNITS 1 (inches), kept in inches";
    } else if (insunits == 0) {
      drawing.source_unit = "$INSUNITS 0 (unitless): taken as millimetres";
    } else if (insunits == 4) {
      drawing.source_unit = "$INSUNITS 4 (millimetres)";
    } else {
      drawing.source_unit = absl::StrCat("$INSUNITS ", insunits, " (", unit->second,
                                         "), converted to millimetres (x", scale, ")");
    }
  }
  drawing.scale = scale;

  // Entities.
  const Section* entities = nullptr;
  for (const Section& s : sections) {
    if (s.name == "ENTITIES") entities = &s;
  }
  if (!entities) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no ENTITIES section"));
  }
  std::vector<Entity> list;
  const std::span<const Group> eg = entities->groups;
  for (size_t i = 0; i < eg.size();) {
    if (eg[i].code != 0) {
      return LineError(
          source, eg[i].line,
          absl::StrCat("expected an entity (\"0 <TYPE>\") in ENTITIES, got group ", eg[i].code));
    }
    size_t end = i + 1;
    while (end < eg.size() && eg[end].code != 0) ++end;
    list.push_back({eg[i].value, eg[i].line, eg.subspan(i + 1, end - (i + 1))});
    i = end;
  }
  EntityReader reader(parser, options, scale);
  for (size_t i = 0; i < list.size(); ++i) {
    const Entity& e = list[i];
    if (e.type == "POLYLINE") {
      size_t end = i + 1;
      while (end < list.size() && list[end].type == "VERTEX") ++end;
      if (end == list.size() || list[end].type != "SEQEND") {
        return LineError(source, e.line,
                         absl::StrCat("POLYLINE has no SEQEND after its ", end - i - 1,
                                      " vertices: the DXF is truncated or malformed"));
      }
      reader.Read(e, std::span<const Entity>(list).subspan(i + 1, end - i - 1));
      i = end;
    } else {
      reader.Read(e, {});
    }
    if (!parser.status().ok()) return parser.status();
  }
  reader.AppendWarnings(&drawing.warnings);
  if (reader.pieces().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": no curves (LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE, SPLINE, ELLIPSE) in ",
        options.layers.empty() ? "the ENTITIES section"
                               : absl::StrCat("layers ", absl::StrJoin(options.layers, ", "))));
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
        absl::StrCat(source, ": ", any_closed ? "" : "no closed loop: ", loops.status().message()));
  }
  drawing.pockets = internal::NestLoops(*loops, options.tolerance);
  if (drawing.pockets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no closed loop"));
  }
  return drawing;
}

absl::StatusOr<ImportedDrawing> ReadDxfFile(const std::string& path,
                                            const DrawingOptions& options) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseDxf(*text, options, path);
}

}  // namespace pocketing::client
