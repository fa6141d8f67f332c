// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/gcode_output.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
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

  // Feed returns " F<feed>" on the first cutting move after a plunge and
  // whenever the feed scale changed the feed.
  std::string Feed() {
    const double feed = options_.feed_rate * feed_scale_;
    if (!feed_pending_ && feed == emitted_feed_) return "";
    feed_pending_ = false;
    emitted_feed_ = feed;
    return absl::StrCat(" F", Number(feed));
  }

  // SetFeedScale scales the cutting feed of the moves that follow.
  void SetFeedScale(double scale) { feed_scale_ = scale; }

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

  // PlanPass cuts one machining pass at depth `z` (> 0, below the stock top)
  // whose layer starts at `z_top` (the previous layer's floor, 0 for the
  // first), with its link and entry: `retract` forces a retract link (the
  // first pass of a layer). Ends at the pass's end, at depth.
  void PlanPass(const v1::MachiningPass& p, double z_top, double z, bool retract) {
    if (p.points_size() == 0) return;
    const Vec2 start = ToVec2(p.points(0));
    if (retract || p.link().kind() != v1::LINK_KIND_STAY_DOWN) {
      RapidZ(options_.safe_z);
      Rapid(start);
      Plunge(-z_top);
      Entry(p, z_top, z);
    } else {
      // Stay down: a straight feed move at depth to the next start.
      if (by_engagement(p)) SetFeedScale(EngagementFeedScale(p.link_engagement()));
      CutTo(start);
    }
    if (by_engagement(p)) {
      // One G1 per move of the points, each at the feed its engagement gives.
      const int n = p.points_size();
      const int moves = p.closed() ? n : n - 1;
      for (int i = 0; i < moves; ++i) {
        SetFeedScale(EngagementFeedScale(p.engagement(i)));
        CutTo(ToVec2(p.points((i + 1) % n)));
      }
      SetFeedScale(1.0);
      return;
    }
    for (const v1::Segment& s : p.segments()) {
      const Vec2 from = internal::StartPoint(s);
      if (Distance(Round(from), pos_) > quantum_) CutTo(from);
      CutSegment(s);
    }
    if (p.segments_size() == 0) {
      for (int i = 1; i < p.points_size(); ++i) CutTo(ToVec2(p.points(i)));
    }
    if (p.closed()) {
      CutTo(start);
    } else {
      CutTo(ToVec2(p.points(p.points_size() - 1)));
    }
  }

  std::string& out() { return out_; }

 private:
  // by_engagement reports whether the pass's moves get feeds by engagement.
  bool by_engagement(const v1::MachiningPass& p) const {
    const int moves = p.closed() ? p.points_size() : p.points_size() - 1;
    return options_.feed_by_engagement && p.points_size() > 1 && p.engagement_size() == moves;
  }

  // EngagementFeedScale is the chip-thinning factor: the largest chip of a
  // cut at engagement theta < 90 degrees is sin(theta) of the feed per tooth,
  // so the feed is scaled by 1/sin(theta) (to max_feed_scale, in 5% steps)
  // for the chip of a full-width cut; 1 at 90 degrees and more.
  double EngagementFeedScale(double theta) const {
    if (theta >= 0.5 * kPi) return 1.0;
    const double s = std::sin(std::max(theta, 0.0));
    const double scale =
        s > 0.0 ? std::min(options_.max_feed_scale, 1.0 / s) : options_.max_feed_scale;
    return std::max(1.0, std::floor(scale * 20.0) / 20.0);
  }

  // Entry goes down from -z_top to -z at the pass's start (the current
  // position) as the pass's entry says: a helix (G2/G3 with Z, whole turns
  // at no more than the entry's slope, then one flat turn at depth), a ramp
  // (G1 with Z out along the pass and back, at no more than the slope), or
  // straight down (plunge, and ENTRY_KIND_NONE onto material already cut).
  void Entry(const v1::MachiningPass& p, double z_top, double z) {
    const v1::MachiningPass::Entry& e = p.entry();
    const double depth = z - z_top;
    const double slope = std::tan(e.angle());
    if (depth <= 0.0) return;
    if (e.kind() == v1::ENTRY_KIND_HELIX && e.radius() > 2.0 * quantum_ && slope > 0.0) {
      const Vec2 c = ToVec2(e.center());
      const double r = e.radius();
      const double a0 = std::atan2(pos_.y - c.y, pos_.x - c.x);
      const double turns = std::max(1.0, std::ceil(depth / slope / (2.0 * kPi * r) - 1e-9));
      const double sign = e.counter_clockwise() ? 1.0 : -1.0;
      // Half turns: each piece descends depth / (2 * turns).
      const int pieces = static_cast<int>(2.0 * turns);
      for (int i = 1; i <= pieces + 2; ++i) {
        const double a = a0 + sign * kPi * i;
        const double zi = i <= pieces ? z_top + depth * i / pieces : z;
        HelixPiece(c, c + r * Vec2{std::cos(a), std::sin(a)}, sign > 0, -zi);
      }
      return;
    }
    if (e.kind() == v1::ENTRY_KIND_RAMP && slope > 0.0) {
      std::vector<Vec2> path;
      for (const v1::Point& q : p.points()) path.push_back(ToVec2(q));
      if (p.closed()) path.push_back(path.front());
      double length = 0.0;
      for (size_t i = 1; i < path.size(); ++i) length += Distance(path[i - 1], path[i]);
      double leg = e.ramp_length() > 0.0 ? e.ramp_length() : 0.5 * depth / slope;
      leg = std::min(leg, length);
      if (leg > 2.0 * quantum_) {
        // Legs out and back, an even count so the ramp ends at the start,
        // each descending at most leg * slope.
        int legs = static_cast<int>(std::ceil(depth / (leg * slope) - 1e-9));
        legs = std::max(2, legs + (legs % 2));
        for (int k = 1; k <= legs; ++k) {
          RampLeg(path, leg, k % 2 == 1, -(z_top + depth * (k - 1) / legs),
                  -(z_top + depth * k / legs));
        }
        return;
      }
    }
    Plunge(-z);
  }

  // HelixPiece cuts the arc about `center` from the current position to
  // `end` (at most a half turn) going down to `z`.
  void HelixPiece(Vec2 center, Vec2 end, bool counter_clockwise, double z) {
    const Vec2 q = Round(end);
    const Vec2 ij = center - pos_;
    pos_ = q;
    Line(absl::StrCat(counter_clockwise ? "G3" : "G2", " X", Number(q.x), " Y", Number(q.y), " Z",
                      Number(z), " I", Number(ij.x), " J", Number(ij.y), Feed()));
  }

  // RampLeg walks the first `leg` of `path` (out from path[0] when `out`,
  // else back to it) with Z going linearly from z0 to z1.
  void RampLeg(const std::vector<Vec2>& path, double leg, bool out, double z0, double z1) {
    std::vector<std::pair<Vec2, double>> stops;  // point, distance along path
    double walked = 0.0;
    stops.push_back({path[0], 0.0});
    for (size_t i = 1; i < path.size() && walked < leg; ++i) {
      const double d = Distance(path[i - 1], path[i]);
      if (walked + d >= leg) {
        const double t = d > 0.0 ? (leg - walked) / d : 0.0;
        stops.push_back({path[i - 1] + t * (path[i] - path[i - 1]), leg});
        walked = leg;
        break;
      }
      walked += d;
      stops.push_back({path[i], walked});
    }
    if (!out) {
      std::reverse(stops.begin(), stops.end());
      for (auto& [point, along] : stops) along = leg - along;
    }
    for (size_t i = 1; i < stops.size(); ++i) {
      const double zi = z0 + (z1 - z0) * stops[i].second / leg;
      const Vec2 q = Round(stops[i].first);
      pos_ = q;
      Line(absl::StrCat("G1 X", Number(q.x), " Y", Number(q.y), " Z", Number(zi), Feed()));
    }
  }

  const GcodeOptions& options_;
  double quantum_;
  std::string out_;
  Vec2 pos_;
  bool feed_pending_ = false;
  double feed_scale_ = 1.0;
  double emitted_feed_ = options_.feed_rate;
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

// kCommentWidth is the most text per comment line (Comment's limit), and
// kMaxCommentLines the most lines of one wrapped comment: long server
// messages stay readable on a controller's screen and within senders' line
// limits.
constexpr size_t kCommentWidth = 70;
constexpr size_t kMaxCommentLines = 6;

// CommentLines returns `text` as comment lines of at most kCommentWidth
// characters each, broken at spaces where possible; the last line ends in
// "..." when the text needs more than kMaxCommentLines.
std::vector<std::string> CommentLines(absl::string_view text) {
  std::vector<std::string> lines;
  while (!text.empty() && lines.size() < kMaxCommentLines) {
    if (text.size() <= kCommentWidth) {
      lines.push_back(Comment(text));
      return lines;
    }
    if (lines.size() + 1 == kMaxCommentLines) {
      lines.push_back(Comment(absl::StrCat(text.substr(0, kCommentWidth - 3), "...")));
      return lines;
    }
    size_t cut = text.rfind(' ', kCommentWidth);
    if (cut == absl::string_view::npos || cut == 0) cut = kCommentWidth;
    lines.push_back(Comment(text.substr(0, cut)));
    text.remove_prefix(cut);
    while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  }
  return lines;
}

}  // namespace

std::optional<std::string> NothingToCutReason(
    const std::vector<v1::GenerateToolpathResponse>& responses) {
  const v1::JobSummary* summary = nullptr;
  bool any_level = false;
  for (const v1::GenerateToolpathResponse& r : responses) {
    if (r.has_summary()) summary = &r.summary();
    if (r.has_passes()) {
      for (const v1::MachiningPass& p : r.passes().passes()) {
        if (p.points_size() > 0) return std::nullopt;
      }
    }
    if (!r.has_level()) continue;
    any_level = true;
    for (const v1::Contour& c : r.level().contours()) {
      if (c.segments_size() > 0 || c.points_size() > 0) return std::nullopt;
    }
  }
  if (summary != nullptr) {
    // The summary's warning that says why (core/toolpath.cc: "the tool
    // (radius R) does not fit anywhere in the pocket: ..."; the machining
    // plan's "does not fit in the pocket").
    for (const std::string& w : summary->warnings()) {
      if (absl::StrContains(w, "does not fit")) return w;
    }
    if (summary->warnings_size() > 0) return absl::StrJoin(summary->warnings(), "; ");
  }
  return any_level ? std::string("no level has a contour") : std::string("no level");
}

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
  if (!(options.max_feed_scale >= 1.0 && options.max_feed_scale <= 10.0)) {
    return absl::InvalidArgumentError("max feed scale must be in [1, 10]");
  }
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
  // Each job's levels (and passes) in stream order.
  std::vector<std::vector<const v1::OffsetLevel*>> levels(jobs.size());
  std::vector<std::vector<const v1::MachiningPass*>> plans(jobs.size());
  size_t level_count = 0, contours = 0, pass_count = 0, stay_down = 0, retracts = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (jobs[j].request == nullptr || jobs[j].responses == nullptr) {
      return absl::InvalidArgumentError("a job without request or responses");
    }
    for (const v1::GenerateToolpathResponse& r : *jobs[j].responses) {
      if (r.has_passes()) {
        for (const v1::MachiningPass& p : r.passes().passes()) {
          plans[j].push_back(&p);
          ++pass_count;
          (p.link().kind() == v1::LINK_KIND_STAY_DOWN ? stay_down : retracts) += 1;
        }
      }
      if (!r.has_level()) continue;
      levels[j].push_back(&r.level());
      contours += r.level().contours_size();
    }
    level_count += levels[j].size();
  }
  // Each job's reason for having nothing to cut (nullopt: it cuts).
  std::vector<std::optional<std::string>> empty(jobs.size());
  bool any_cut = false;
  for (size_t j = 0; j < jobs.size(); ++j) {
    empty[j] = NothingToCutReason(*jobs[j].responses);
    any_cut = any_cut || !empty[j].has_value();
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
  if (pass_count > 0) {
    w.Line(Comment(absl::StrFormat("machining plan: %d passes, %d stay-down links, %d retracts",
                                   pass_count, stay_down, retracts)));
  }
  for (const std::string& note : options.notes) {
    for (const std::string& line : CommentLines(note)) w.Line(line);
  }
  w.Line(options.unit == LengthUnit::kInch ? "G20" : "G21");
  w.Line(linuxcnc ? "G90 G17 G94 G40 G49 G91.1" : "G90 G17 G94");
  if (linuxcnc) w.Line(absl::StrCat("G64 P", w.Number(options.arc_tolerance)));
  w.RapidZ(options.safe_z);
  // No spindle for a program that cuts nothing.
  const bool spindle = options.spindle_rpm > 0.0 && any_cut;
  if (spindle) w.Line(absl::StrCat("M3 S", w.Number(options.spindle_rpm)));
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (jobs.size() > 1) {
      w.Line(Comment(
          absl::StrFormat("pocket %d of %d: %s", j + 1, jobs.size(), label_of(*jobs[j].request))));
    }
    if (empty[j]) {
      // Said where the pocket's moves would be, so that a reader of the
      // program sees that the pocket was left uncut on purpose.
      for (const std::string& line : CommentLines(absl::StrCat("nothing to cut: ", *empty[j]))) {
        w.Line(line);
      }
      continue;
    }
    for (int pass = 1; pass <= passes; ++pass) {
      const double z = options.depth * pass / passes;
      if (passes > 1)
        w.Line(Comment(absl::StrFormat("pass %d of %d, Z -%s", pass, passes, w.Number(z))));
      if (!plans[j].empty()) {
        // A machining plan is the whole toolpath: its passes, links and
        // entries, the levels only as its source.
        const double z_top = options.depth * (pass - 1) / passes;
        for (size_t i = 0; i < plans[j].size(); ++i) {
          w.PlanPass(*plans[j][i], z_top, z, i == 0);
        }
        w.RapidZ(options.safe_z);
        continue;
      }
      for (const v1::OffsetLevel* level : levels[j]) {
        w.Line(Comment(
            absl::StrFormat("level %u, offset %s", level->index(), w.Number(level->offset()))));
        for (const v1::Contour& c : level->contours()) w.Contour(c, z);
      }
    }
  }
  if (spindle) w.Line("M5");
  w.Line("M2");
  if (linuxcnc) w.Line("%");
  return std::move(w.out());
}

}  // namespace pocketing::client
