// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/gcode_output.h"

#include <cmath>
#include <numbers>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/internal/curves.h"

namespace pocketing::client {
namespace {

using internal::ToVec2;

constexpr double kPi = std::numbers::pi;

// ProgramWriter emits moves and remembers the position as written (rounded
// to the output precision), so arcs' I J are exact relative to what the
// controller sees.
class ProgramWriter {
 public:
  explicit ProgramWriter(const GcodeOptions& options)
      : options_(options), quantum_(std::pow(10.0, -options.decimals)) {}

  std::string Number(double v) const {
    std::string s = absl::StrFormat("%.*f", options_.decimals, v);
    if (s.find('.') != std::string::npos) {
      while (s.back() == '0') s.pop_back();
      if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
  }

  double Round(double v) const { return std::round(v / quantum_) * quantum_; }
  Vec2 Round(Vec2 p) const { return {Round(p.x), Round(p.y)}; }

  void Line(absl::string_view text) { absl::StrAppend(&out_, text, "\n"); }

  void Rapid(Vec2 p) {
    pos_ = Round(p);
    Line(absl::StrCat("G0 X", Number(pos_.x), " Y", Number(pos_.y)));
  }
  void RapidZ(double z) { Line(absl::StrCat("G0 Z", Number(z))); }
  void Plunge(double z) {
    Line(absl::StrCat("G1 Z", Number(z), " F", Number(options_.plunge_rate)));
    feed_pending_ = true;
  }

  // Feed returns " F<feed>" on the first cutting move after a plunge.
  std::string Feed() {
    if (!feed_pending_) return "";
    feed_pending_ = false;
    return absl::StrCat(" F", Number(options_.feed_rate));
  }

  void CutTo(Vec2 p) {
    const Vec2 q = Round(p);
    if (q == pos_) return;
    pos_ = q;
    Line(absl::StrCat("G1 X", Number(q.x), " Y", Number(q.y), Feed()));
  }

  // ArcTo cuts the circular arc about `center` from the current position
  // through `sweep` (> 0 counter-clockwise), ending at the arc's own end
  // point, in pieces of at most a half turn.
  void ArcTo(Vec2 center, double radius, double start_angle, double sweep) {
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / kPi - 1e-9)));
    const double step = sweep / pieces;
    // A piece so flat that it is straight at the output precision is a line.
    const double sagitta = radius * (1.0 - std::cos(0.5 * step));
    for (int i = 1; i <= pieces; ++i) {
      const double a = start_angle + step * i;
      const Vec2 end = center + radius * Vec2{std::cos(a), std::sin(a)};
      const Vec2 q = Round(end);
      if (!options_.use_arcs || sagitta < 0.5 * quantum_ || Distance(q, pos_) < 2.0 * quantum_) {
        if (!options_.use_arcs) {
          std::vector<Vec2> points;
          const double a0 = start_angle + step * (i - 1);
          internal::AppendFlattened(internal::MakeArc(center, radius, a0, step),
                                    options_.arc_tolerance, &points);
          for (Vec2 p : points) CutTo(p);
        } else {
          CutTo(end);
        }
        continue;
      }
      const Vec2 ij = center - pos_;
      pos_ = q;
      Line(absl::StrCat(step > 0 ? "G3" : "G2", " X", Number(q.x), " Y", Number(q.y), " I",
                        Number(ij.x), " J", Number(ij.y), Feed()));
    }
  }

  void CutSegment(const v1::Segment& s) {
    switch (s.curve_case()) {
      case v1::Segment::kLine:
        CutTo(ToVec2(s.line().end()));
        return;
      case v1::Segment::kArc: {
        const v1::Arc& a = s.arc();
        ArcTo(ToVec2(a.center()), a.radius(), a.start_angle(), a.sweep_angle());
        return;
      }
      case v1::Segment::kPolyline: {
        const v1::Polyline& p = s.polyline();
        for (int i = 0; i + 1 < p.points_size(); ++i) {
          const Vec2 a = ToVec2(p.points(i)), b = ToVec2(p.points(i + 1));
          const double bulge = i < p.bulges_size() ? p.bulges(i) : 0.0;
          if (bulge == 0.0 || a == b) {
            CutTo(b);
            continue;
          }
          if (Distance(Round(a), pos_) > quantum_) CutTo(a);
          const internal::BulgeArc arc = internal::ArcFromBulge(a, b, bulge);
          ArcTo(arc.center, arc.radius, arc.start_angle, arc.sweep_angle);
        }
        return;
      }
      case v1::Segment::kCubic:
      case v1::Segment::kNurbs: {
        std::vector<Vec2> points;
        internal::AppendFlattened(s, options_.arc_tolerance, &points);
        for (Vec2 p : points) CutTo(p);
        return;
      }
      case v1::Segment::CURVE_NOT_SET:
        return;
    }
  }

  void Contour(const v1::Contour& c, double z) {
    Vec2 start;
    if (c.segments_size() > 0) {
      start = internal::StartPoint(c.segments(0));
    } else if (c.points_size() > 0) {
      start = ToVec2(c.points(0));
    } else {
      return;
    }
    Rapid(start);
    Plunge(-z);
    if (c.segments_size() > 0) {
      for (const v1::Segment& s : c.segments()) {
        const Vec2 from = internal::StartPoint(s);
        if (Distance(Round(from), pos_) > quantum_) CutTo(from);
        CutSegment(s);
      }
    } else {
      for (int i = 1; i < c.points_size(); ++i) CutTo(ToVec2(c.points(i)));
    }
    CutTo(start);
    RapidZ(options_.safe_z);
  }

  std::string& out() { return out_; }

 private:
  const GcodeOptions& options_;
  double quantum_;
  std::string out_;
  Vec2 pos_;
  bool feed_pending_ = false;
};

// Comment returns a G-code comment; parentheses inside would end it early.
std::string Comment(absl::string_view text) {
  std::string s(text.substr(0, 70));
  for (char& c : s) {
    if (c == '(') c = '[';
    if (c == ')') c = ']';
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  return absl::StrCat("(", s, ")");
}

}  // namespace

bool ParseGcodeDialect(absl::string_view name, GcodeDialect* dialect) {
  if (name == "grbl") {
    *dialect = GcodeDialect::kGrbl;
    return true;
  }
  if (name == "linuxcnc") {
    *dialect = GcodeDialect::kLinuxCnc;
    return true;
  }
  return false;
}

absl::StatusOr<std::string> WriteGcode(const v1::GenerateToolpathRequest& request,
                                       const std::vector<v1::GenerateToolpathResponse>& responses,
                                       const GcodeOptions& options) {
  return WriteGcodeJobs({ToolpathJobView{&request, &responses}}, options);
}

absl::StatusOr<std::string> WriteGcodeJobs(const std::vector<ToolpathJobView>& jobs,
                                           const GcodeOptions& options) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (jobs.empty()) return absl::InvalidArgumentError("no job to write");
  if (!positive(options.feed_rate)) return absl::InvalidArgumentError("feed rate must be > 0");
  if (!positive(options.plunge_rate)) return absl::InvalidArgumentError("plunge rate must be > 0");
  if (!positive(options.depth)) return absl::InvalidArgumentError("depth must be > 0");
  if (!positive(options.safe_z)) return absl::InvalidArgumentError("safe Z must be > 0");
  if (!positive(options.arc_tolerance))
    return absl::InvalidArgumentError("arc tolerance must be > 0");
  if (!std::isfinite(options.step_down) || options.step_down < 0.0) {
    return absl::InvalidArgumentError("step-down must be >= 0");
  }
  if (!std::isfinite(options.spindle_rpm) || options.spindle_rpm < 0.0) {
    return absl::InvalidArgumentError("spindle speed must be >= 0");
  }
  if (options.decimals < 1 || options.decimals > 8) {
    return absl::InvalidArgumentError("decimals must be in 1..8");
  }
  // Each job's levels in stream order.
  std::vector<std::vector<const v1::OffsetLevel*>> levels(jobs.size());
  size_t level_count = 0, contours = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (jobs[j].request == nullptr || jobs[j].responses == nullptr) {
      return absl::InvalidArgumentError("a job without request or responses");
    }
    for (const v1::GenerateToolpathResponse& r : *jobs[j].responses) {
      if (!r.has_level()) continue;
      levels[j].push_back(&r.level());
      contours += r.level().contours_size();
    }
    level_count += levels[j].size();
  }
  int passes = 1;
  if (options.step_down > 0.0 && options.step_down < options.depth) {
    passes = static_cast<int>(std::ceil(options.depth / options.step_down - 1e-9));
  }

  ProgramWriter w(options);
  const bool linuxcnc = options.dialect == GcodeDialect::kLinuxCnc;
  const char* unit = LengthUnitName(options.unit);
  const v1::GenerateToolpathRequest& first = *jobs[0].request;
  auto label_of = [](const v1::GenerateToolpathRequest& r) {
    return r.label().empty() ? std::string("toolpath") : r.label();
  };
  if (linuxcnc) w.Line("%");
  if (jobs.size() == 1) {
    w.Line(Comment(absl::StrCat("pocketing: ", label_of(first))));
  } else {
    w.Line(Comment(absl::StrFormat("pocketing: %d pockets", jobs.size())));
  }
  w.Line(Comment(absl::StrFormat("tool radius %s %s, stepover %s %s", w.Number(first.tool_radius()),
                                 unit, w.Number(first.stepover()), unit)));
  w.Line(
      Comment(absl::StrFormat("%d levels, %d contours, %d pass%s to depth %s", level_count,
                              contours, passes, passes == 1 ? "" : "es", w.Number(options.depth))));
  w.Line(options.unit == LengthUnit::kInch ? "G20" : "G21");
  w.Line(linuxcnc ? "G90 G17 G94 G40 G49 G91.1" : "G90 G17 G94");
  if (linuxcnc) w.Line(absl::StrCat("G64 P", w.Number(options.arc_tolerance)));
  w.RapidZ(options.safe_z);
  if (options.spindle_rpm > 0.0) w.Line(absl::StrCat("M3 S", w.Number(options.spindle_rpm)));
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (jobs.size() > 1) {
      w.Line(Comment(
          absl::StrFormat("pocket %d of %d: %s", j + 1, jobs.size(), label_of(*jobs[j].request))));
    }
    for (int pass = 1; pass <= passes; ++pass) {
      const double z = options.depth * pass / passes;
      if (passes > 1)
        w.Line(Comment(absl::StrFormat("pass %d of %d, Z -%s", pass, passes, w.Number(z))));
      for (const v1::OffsetLevel* level : levels[j]) {
        w.Line(Comment(
            absl::StrFormat("level %u, offset %s", level->index(), w.Number(level->offset()))));
        for (const v1::Contour& c : level->contours()) w.Contour(c, z);
      }
    }
  }
  if (options.spindle_rpm > 0.0) w.Line("M5");
  w.Line("M2");
  if (linuxcnc) w.Line("%");
  return std::move(w.out());
}

}  // namespace pocketing::client
