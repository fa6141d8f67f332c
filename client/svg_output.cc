// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/svg_output.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/internal/curves.h"

namespace pocketing::client {
namespace {

using internal::ToVec2;

constexpr double kPi = std::numbers::pi;
constexpr double kMarginPx = 24.0;
constexpr double kLegendWidthPx = 300.0;

// View maps drawing coordinates to picture pixels (y down).
struct View {
  Box box;
  double scale = 1.0;
  Vec2 Map(Vec2 p) const {
    return {kMarginPx + (p.x - box.min.x) * scale, kMarginPx + (box.max.y - p.y) * scale};
  }
};

std::string Escape(absl::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // XML 1.0 forbids most control characters.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n') out += c;
    }
  }
  return out;
}

// RampColour returns the colour at t in [0, 1] of a ramp through five
// equally spaced RGB stops, interpolated linearly.
std::string RampColour(const double (&stops)[5][3], double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
  const int i = std::min(static_cast<int>(t), 3);
  const double f = t - i;
  int rgb[3];
  for (int k = 0; k < 3; ++k) {
    rgb[k] = static_cast<int>(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
  }
  return absl::StrFormat("#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
}

// Viridis returns the viridis colour at t in [0, 1], between five of its
// samples.
std::string Viridis(double t) {
  static constexpr double kStops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  return RampColour(kStops, t);
}

// EngagementColour returns the colour of an engagement angle in [0, pi]
// radians: blue (air) through yellow (90 degrees) to red (a slot), five
// stops 45 degrees apart.
std::string EngagementColour(double radians) {
  static constexpr double kStops[5][3] = {
      {44, 123, 182}, {171, 217, 233}, {255, 255, 191}, {253, 174, 97}, {215, 25, 28}};
  return RampColour(kStops, radians / kPi);
}

void AppendPoint(absl::string_view command, Vec2 p, std::string* d) {
  absl::StrAppendFormat(d, "%s%.3f %.3f ", command, p.x, p.y);
}

// AppendArc draws a circular arc (drawing coordinates) as SVG arcs of less
// than a half turn each. A counter-clockwise arc in the drawing (y up) is
// counter-clockwise on screen too, which is SVG's sweep-flag 0 (y down).
void AppendArc(Vec2 center, double radius, double start, double sweep, const View& view,
               std::string* d) {
  const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / (0.9 * kPi))));
  const double r = radius * view.scale;
  for (int i = 1; i <= pieces; ++i) {
    const double a = start + sweep * i / pieces;
    const Vec2 p = view.Map(center + radius * Vec2{std::cos(a), std::sin(a)});
    absl::StrAppendFormat(d, "A%.3f %.3f 0 0 %d %.3f %.3f ", r, r, sweep > 0 ? 0 : 1, p.x, p.y);
  }
}

void AppendLoop(const v1::Loop& loop, const View& view, std::string* d) {
  if (loop.segments_size() == 0) return;
  AppendPoint("M", view.Map(internal::StartPoint(loop.segments(0))), d);
  for (const v1::Segment& s : loop.segments()) {
    switch (s.curve_case()) {
      case v1::Segment::kLine:
        AppendPoint("L", view.Map(ToVec2(s.line().end())), d);
        break;
      case v1::Segment::kArc:
        AppendArc(ToVec2(s.arc().center()), s.arc().radius(), s.arc().start_angle(),
                  s.arc().sweep_angle(), view, d);
        break;
      case v1::Segment::kCubic: {
        const v1::CubicBezier& c = s.cubic();
        const Vec2 p1 = view.Map(ToVec2(c.p1())), p2 = view.Map(ToVec2(c.p2()));
        const Vec2 p3 = view.Map(ToVec2(c.p3()));
        absl::StrAppendFormat(d, "C%.3f %.3f %.3f %.3f %.3f %.3f ", p1.x, p1.y, p2.x, p2.y, p3.x,
                              p3.y);
        break;
      }
      case v1::Segment::kPolyline: {
        const v1::Polyline& p = s.polyline();
        for (int i = 0; i + 1 < p.points_size(); ++i) {
          const Vec2 a = ToVec2(p.points(i)), b = ToVec2(p.points(i + 1));
          const double bulge = i < p.bulges_size() ? p.bulges(i) : 0.0;
          if (bulge == 0.0 || a == b) {
            AppendPoint("L", view.Map(b), d);
          } else {
            const internal::BulgeArc arc = internal::ArcFromBulge(a, b, bulge);
            AppendArc(arc.center, arc.radius, arc.start_angle, arc.sweep_angle, view, d);
          }
        }
        break;
      }
      case v1::Segment::kNurbs: {
        std::vector<Vec2> points;
        internal::AppendFlattened(s, 0.1 / view.scale, &points);
        for (Vec2 p : points) AppendPoint("L", view.Map(p), d);
        break;
      }
      case v1::Segment::CURVE_NOT_SET:
        break;
    }
  }
  *d += "Z ";
}

// kWarningColumns is how many characters of a warning fit on one legend line
// (11 px DejaVu Sans averages under 6.6 px a character; the panel is 300 px).
constexpr size_t kWarningColumns = 44;

// WrapText breaks text at spaces into lines of at most `columns` characters
// (a longer word gets a line of its own).
std::vector<std::string> WrapText(absl::string_view text, size_t columns) {
  std::vector<std::string> lines;
  std::string current;
  for (absl::string_view word : absl::StrSplit(text, ' ', absl::SkipEmpty())) {
    if (!current.empty() && current.size() + 1 + word.size() > columns) {
      lines.push_back(std::move(current));
      current.clear();
    }
    if (!current.empty()) current += ' ';
    current.append(word.data(), word.size());
  }
  if (!current.empty()) lines.push_back(std::move(current));
  return lines;
}

std::string SchemeLabel(v1::Scheme scheme) {
  std::string name = v1::Scheme_Name(scheme);
  if (absl::StartsWith(name, "SCHEME_")) name = name.substr(7);
  return absl::AsciiStrToLower(name);
}

}  // namespace

absl::StatusOr<std::string> RenderToolpathSvg(
    const v1::GenerateToolpathRequest& request,
    const std::vector<v1::GenerateToolpathResponse>& responses, const SvgPictureOptions& options) {
  return RenderToolpathsSvg({ToolpathJobView{&request, &responses}}, options);
}

absl::StatusOr<std::string> RenderToolpathsSvg(const std::vector<ToolpathJobView>& jobs,
                                               const SvgPictureOptions& options) {
  if (jobs.empty()) return absl::InvalidArgumentError("no job to draw");
  for (const ToolpathJobView& job : jobs) {
    if (job.request == nullptr || job.responses == nullptr) {
      return absl::InvalidArgumentError("a job without request or responses");
    }
    if (job.request->pocket().boundary().segments_size() == 0) {
      return absl::InvalidArgumentError("the request's pocket has no boundary to draw");
    }
  }
  if (options.drawing_size_px < 16 || options.drawing_size_px > 20000) {
    return absl::InvalidArgumentError("drawing_size_px must be in [16, 20000]");
  }
  const bool several = jobs.size() > 1;
  const v1::GenerateToolpathRequest& request = *jobs[0].request;
  // Per job: its levels, accepted and summary events.
  struct JobEvents {
    std::vector<const v1::OffsetLevel*> levels;
    std::vector<const v1::MachiningPass*> passes;
    const v1::JobAccepted* accepted = nullptr;
    const v1::JobSummary* summary = nullptr;
  };
  std::vector<JobEvents> events(jobs.size());
  size_t level_count = 0;
  int warning_count = 0, island_count = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    for (const v1::GenerateToolpathResponse& r : *jobs[j].responses) {
      if (r.has_level()) events[j].levels.push_back(&r.level());
      if (r.has_passes()) {
        for (const v1::MachiningPass& p : r.passes().passes()) events[j].passes.push_back(&p);
      }
      if (r.has_accepted()) events[j].accepted = &r.accepted();
      if (r.has_summary()) events[j].summary = &r.summary();
    }
    level_count += events[j].levels.size();
    if (events[j].summary) {
      for (const std::string& w : events[j].summary->warnings()) {
        warning_count += static_cast<int>(WrapText(w, kWarningColumns).size());
      }
    }
    island_count += jobs[j].request->pocket().islands_size();
  }

  // The box: a coarse pass sizes the tolerance of a fine one.
  View view;
  Box coarse;
  for (const ToolpathJobView& job : jobs) {
    coarse.Extend(
        internal::PolygonBox(internal::FlattenLoop(job.request->pocket().boundary(), 1e300)));
  }
  const double extent = std::max(coarse.width(), coarse.height());
  const double fine = extent > 0.0 ? 1e-4 * extent : 1e-6;
  for (const ToolpathJobView& job : jobs) {
    view.box.Extend(
        internal::PolygonBox(internal::FlattenLoop(job.request->pocket().boundary(), fine)));
  }
  for (const JobEvents& e : events) {
    for (const v1::OffsetLevel* level : e.levels) {
      for (const v1::Contour& c : level->contours()) {
        for (const v1::Point& p : c.points()) view.box.Extend(ToVec2(p));
      }
    }
  }
  const double size = std::max(view.box.width(), view.box.height());
  view.scale = size > 0.0 ? options.drawing_size_px / size : 1.0;
  const double draw_w = view.box.width() * view.scale + 2 * kMarginPx;
  const double draw_h = view.box.height() * view.scale + 2 * kMarginPx;
  const int grid_lines = several ? static_cast<int>(std::min<size_t>(jobs.size(), 4)) : 0;
  const double legend_w = options.legend ? kLegendWidthPx : 0.0;
  bool any_plan = false;
  for (const JobEvents& e : events) {
    any_plan |= !e.passes.empty() || (e.summary != nullptr && e.summary->has_machining());
  }
  const double legend_h = 330.0 + 18.0 * warning_count + (several ? 20.0 * (grid_lines + 1) : 0.0) +
                          (any_plan ? 100.0 : 0.0) + (options.color_by_engagement ? 110.0 : 0.0);
  const double width = draw_w + legend_w;
  const double height = std::max(draw_h, options.legend ? legend_h : 0.0);

  double min_offset = 0.0, max_offset = 0.0;
  bool first_level = true;
  for (const JobEvents& e : events) {
    for (const v1::OffsetLevel* level : e.levels) {
      const double o = level->offset();
      min_offset = first_level ? o : std::min(min_offset, o);
      max_offset = first_level ? o : std::max(max_offset, o);
      first_level = false;
    }
  }
  auto ramp = [&](double offset) {
    return Viridis(max_offset > min_offset ? (offset - min_offset) / (max_offset - min_offset)
                                           : 0.0);
  };

  std::string svg;
  absl::StrAppendFormat(&svg,
                        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" "
                        "width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\">\n",
                        std::ceil(width), std::ceil(height), std::ceil(width), std::ceil(height));
  const std::string title = !options.title.empty()
                                ? options.title
                                : (!request.label().empty() ? request.label() : "pocketing");
  absl::StrAppend(&svg, "<title>", Escape(title), "</title>\n");
  svg += "<defs><linearGradient id=\"ramp\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\">";
  for (int i = 0; i <= 4; ++i) {
    absl::StrAppendFormat(&svg, "<stop offset=\"%.2f\" stop-color=\"%s\"/>", i / 4.0,
                          Viridis(i / 4.0));
  }
  svg += "</linearGradient>";
  svg += "<linearGradient id=\"engagement-ramp\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\">";
  for (int i = 0; i <= 4; ++i) {
    absl::StrAppendFormat(&svg, "<stop offset=\"%.2f\" stop-color=\"%s\"/>", i / 4.0,
                          EngagementColour(kPi * i / 4.0));
  }
  svg += "</linearGradient></defs>\n";
  absl::StrAppendFormat(&svg, "<rect width=\"%.0f\" height=\"%.0f\" fill=\"#ffffff\"/>\n",
                        std::ceil(width), std::ceil(height));

  // The pockets: the region is filled, islands cut out (even-odd, which is
  // also right for a pocket inside another's island), outlines dark.
  std::string d;
  for (const ToolpathJobView& job : jobs) {
    const v1::Pocket& pocket = job.request->pocket();
    AppendLoop(pocket.boundary(), view, &d);
    for (const v1::Loop& island : pocket.islands()) AppendLoop(island, view, &d);
  }
  absl::StrAppend(&svg,
                  "<path id=\"pocket\" fill=\"#dde6f0\" fill-rule=\"evenodd\" stroke=\"#1f2d3d\" "
                  "stroke-width=\"1.5\" d=\"",
                  d, "\"/>\n");

  // The levels, one path each.
  const double stroke = std::clamp(1.6 * options.drawing_size_px / 800.0, 0.5, 4.0);
  // By engagement: the passes carry it (report_engagement) and are drawn in
  // its colours; the levels stay, thin and grey, beneath them.
  bool by_engagement = false;
  if (options.color_by_engagement) {
    for (const JobEvents& e : events) {
      for (const v1::MachiningPass* p : e.passes) by_engagement |= p->engagement_size() > 0;
    }
  }
  svg += "<g id=\"levels\" fill=\"none\" stroke-linejoin=\"round\">\n";
  for (size_t j = 0; j < jobs.size(); ++j) {
    for (const v1::OffsetLevel* level : events[j].levels) {
      std::string path;
      for (const v1::Contour& c : level->contours()) {
        for (int i = 0; i < c.points_size(); ++i) {
          AppendPoint(i == 0 ? "M" : "L", view.Map(ToVec2(c.points(i))), &path);
        }
        if (c.points_size() > 0) path += "Z ";
      }
      const std::string pocket_attribute =
          several ? absl::StrFormat(" data-pocket=\"%d\"", j + 1) : std::string();
      absl::StrAppendFormat(&svg,
                            "<path class=\"level\"%s data-index=\"%d\" data-offset=\"%.9g\" "
                            "stroke=\"%s\" stroke-width=\"%.2f\" d=\"%s\"/>\n",
                            pocket_attribute, level->index(), level->offset(),
                            by_engagement ? std::string("#c8c8c8") : ramp(level->offset()),
                            by_engagement ? 0.4 * stroke : stroke, path);
    }
  }
  svg += "</g>\n";
  if (by_engagement) {
    // Each pass as runs of moves in one 5-degree band, one path per run.
    svg +=
        "<g id=\"engagement\" fill=\"none\" stroke-linecap=\"round\" "
        "stroke-linejoin=\"round\">\n";
    for (const JobEvents& e : events) {
      for (const v1::MachiningPass* p : e.passes) {
        const int n = p->points_size();
        const int moves = p->closed() ? n : n - 1;
        if (n < 2 || p->engagement_size() != moves) continue;
        auto band = [&](int move) {
          return static_cast<int>(std::floor(p->engagement(move) * 180.0 / kPi / 5.0));
        };
        for (int i = 0; i < moves;) {
          const int b = band(i);
          std::string path;
          AppendPoint("M", view.Map(ToVec2(p->points(i))), &path);
          int j = i;
          while (j < moves && band(j) == b) {
            AppendPoint("L", view.Map(ToVec2(p->points((j + 1) % n))), &path);
            ++j;
          }
          absl::StrAppendFormat(&svg,
                                "<path class=\"engaged\" data-index=\"%d\" "
                                "data-engagement-deg=\"%d\" stroke=\"%s\" "
                                "stroke-width=\"%.2f\" d=\"%s\"/>\n",
                                p->index(), 5 * b, EngagementColour((b + 0.5) * 5.0 * kPi / 180.0),
                                stroke, path);
          i = j;
        }
      }
    }
    svg += "</g>\n";
  }

  // A machining plan: the passes that are not levels (residual clearing and
  // the finish pass), the links (stay-down solid and thin, retracts dashed)
  // and the residual material the summary reports.
  if (any_plan) {
    svg += "<g id=\"passes\" fill=\"none\" stroke-linejoin=\"round\">\n";
    for (const JobEvents& e : events) {
      for (const v1::MachiningPass* p : e.passes) {
        if (p->kind() == v1::PASS_KIND_ROUGHING || p->points_size() == 0) continue;
        std::string path;
        for (int i = 0; i < p->points_size(); ++i) {
          AppendPoint(i == 0 ? "M" : "L", view.Map(ToVec2(p->points(i))), &path);
        }
        if (p->closed()) path += "Z";
        const bool residual = p->kind() == v1::PASS_KIND_RESIDUAL;
        absl::StrAppendFormat(&svg,
                              "<path class=\"%s\" data-index=\"%d\" stroke=\"%s\" "
                              "stroke-width=\"%.2f\" d=\"%s\"/>\n",
                              residual ? "residual-pass" : "finish-pass", p->index(),
                              residual ? "#e66100" : "#1f2d3d", stroke, path);
      }
    }
    svg += "</g>\n<g id=\"links\" fill=\"none\">\n";
    for (const JobEvents& e : events) {
      for (size_t i = 1; i < e.passes.size(); ++i) {
        const v1::MachiningPass::Link& link = e.passes[i]->link();
        const Vec2 a = view.Map(ToVec2(link.from())), b = view.Map(ToVec2(link.to()));
        const bool down = link.kind() == v1::LINK_KIND_STAY_DOWN;
        absl::StrAppendFormat(
            &svg,
            "<line class=\"%s\" x1=\"%.3f\" y1=\"%.3f\" x2=\"%.3f\" y2=\"%.3f\" "
            "stroke=\"%s\" stroke-width=\"%.2f\"%s/>\n",
            down ? "stay-down" : "retract", a.x, a.y, b.x, b.y, down ? "#1f2d3d" : "#b00020",
            down ? 0.5 * stroke : 0.75 * stroke,
            down ? "" : absl::StrFormat(" stroke-dasharray=\"%.1f %.1f\"", 3 * stroke, 2 * stroke));
      }
    }
    svg +=
        "</g>\n<g id=\"residuals\" fill=\"#b00020\" fill-opacity=\"0.6\" "
        "fill-rule=\"evenodd\" stroke=\"#b00020\" stroke-width=\"0.5\">\n";
    for (const JobEvents& e : events) {
      if (e.summary == nullptr) continue;
      for (const v1::ResidualRegion& region : e.summary->machining().coverage().regions()) {
        std::string path;
        for (const v1::Ring& ring : region.outline()) {
          for (int i = 0; i < ring.points_size(); ++i) {
            AppendPoint(i == 0 ? "M" : "L", view.Map(ToVec2(ring.points(i))), &path);
          }
          if (ring.points_size() > 0) path += "Z ";
        }
        absl::StrAppendFormat(&svg, "<path class=\"residual\" data-area=\"%.9g\" d=\"%s\"/>\n",
                              region.area(), path);
      }
    }
    svg += "</g>\n";
  }

  if (options.legend) {
    const char* unit = LengthUnitName(options.unit);
    const double x = draw_w + 8.0;
    double y = kMarginPx + 4.0;
    auto line = [&](absl::string_view text, absl::string_view style = "") {
      y += 20.0;
      absl::StrAppendFormat(&svg, "<text x=\"%.0f\" y=\"%.0f\"%s>%s</text>\n", x, y, style,
                            Escape(text));
    };
    absl::StrAppendFormat(&svg,
                          "<g id=\"legend\" font-family=\"DejaVu Sans, Helvetica, Arial, "
                          "sans-serif\" font-size=\"13\" fill=\"#1f2d3d\">\n");
    line(title, " font-size=\"16\" font-weight=\"bold\"");
    y += 6.0;
    line(absl::StrFormat("tool radius R = %g %s", request.tool_radius(), unit));
    line(absl::StrFormat("stepover S = %g %s", request.stepover(), unit));
    if (several) line(absl::StrFormat("pockets: %d", jobs.size()));
    if (level_count == 0) {
      line("levels: none");
    } else {
      line(absl::StrFormat("levels: %d (offsets %g to %g %s)", level_count, min_offset, max_offset,
                           unit));
    }
    const v1::JobAccepted* accepted = events[0].accepted;
    if (accepted) {
      line(absl::StrCat("scheme: ", SchemeLabel(accepted->scheme())));
      if (!several) {
        line(absl::StrFormat("grid: %u x %u nodes, h = %g %s", accepted->grid_width(),
                             accepted->grid_height(), accepted->grid_resolution(), unit));
      } else {
        line("grids:");
        for (int j = 0; j < grid_lines; ++j) {
          const v1::JobAccepted* a = events[j].accepted;
          if (j == 3 && jobs.size() > 4) {
            line(absl::StrFormat("  ... and %d more", jobs.size() - 3));
          } else if (a) {
            line(absl::StrFormat("  #%d: %u x %u nodes, h = %g %s", j + 1, a->grid_width(),
                                 a->grid_height(), a->grid_resolution(), unit));
          } else {
            line(absl::StrFormat("  #%d: not run", j + 1));
          }
        }
      }
    } else {
      line(absl::StrCat("scheme: ",
                        request.scheme() == v1::SCHEME_UNSPECIFIED ? std::string("server default")
                                                                   : SchemeLabel(request.scheme()),
                        " (requested)"));
      line(request.grid_resolution() > 0
               ? absl::StrFormat("grid: h = %g %s (requested)", request.grid_resolution(), unit)
               : std::string("grid: server's choice"));
    }
    line(absl::StrFormat("islands: %d", island_count));
    double total_seconds = 0.0, march_seconds = 0.0, max_distance = 0.0;
    bool any_summary = false;
    for (const JobEvents& e : events) {
      if (!e.summary) continue;
      any_summary = true;
      total_seconds += e.summary->total_seconds();
      march_seconds += e.summary->march_seconds();
      max_distance = std::max(max_distance, e.summary->max_distance());
    }
    if (any_plan) {
      size_t passes = 0, stay_down = 0, retracts = 0;
      double residual = 0.0;
      for (const JobEvents& e : events) {
        passes += e.passes.size();
        for (size_t i = 0; i < e.passes.size(); ++i) {
          if (e.passes[i]->link().kind() == v1::LINK_KIND_STAY_DOWN) {
            ++stay_down;
          } else {
            ++retracts;
          }
        }
        if (e.summary) residual += e.summary->machining().coverage().residual_area();
      }
      line(absl::StrFormat("passes: %d", passes));
      line(absl::StrFormat("links: %d stay-down, %d retract (dashed)", stay_down, retracts));
      line(absl::StrFormat("residual area: %g %s^2 (red)", residual, unit),
           residual > 0.0 ? " fill=\"#b00020\"" : "");
    }
    if (any_summary) {
      line(absl::StrFormat("time: %.3f s (march %.3f s)", total_seconds, march_seconds));
      if (max_distance > 0.0) {
        line(absl::StrFormat("max distance: %g %s", max_distance, unit));
      }
    }
    for (const JobEvents& e : events) {
      if (!e.summary || !e.summary->machining().has_engagement()) continue;
      const v1::EngagementReport& g = e.summary->machining().engagement();
      line(absl::StrFormat("engagement: max %.0f, p95 %.0f, median %.0f deg",
                           g.job().max() * 180.0 / kPi, g.job().p95() * 180.0 / kPi,
                           g.job().p50() * 180.0 / kPi));
      if (g.limit() > 0.0) {
        line(absl::StrFormat("%d pass(es) over %.0f deg", g.passes_over_limit(),
                             g.limit() * 180.0 / kPi),
             g.passes_over_limit() > 0 ? " fill=\"#b00020\"" : "");
      }
      break;
    }
    if (by_engagement) {
      y += 16.0;
      absl::StrAppendFormat(&svg,
                            "<rect x=\"%.0f\" y=\"%.0f\" width=\"200\" height=\"14\" "
                            "fill=\"url(#engagement-ramp)\" stroke=\"#1f2d3d\" "
                            "stroke-width=\"0.5\"/>\n",
                            x, y);
      y += 14.0;
      absl::StrAppendFormat(&svg, "<text x=\"%.0f\" y=\"%.0f\">0</text>\n", x, y + 16.0);
      absl::StrAppendFormat(&svg,
                            "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"end\">180 deg</text>\n",
                            x + 200.0, y + 16.0);
      y += 16.0;
      line("engagement of the passes", " font-size=\"11\"");
    }
    // The colour bar.
    y += 16.0;
    absl::StrAppendFormat(&svg,
                          "<rect x=\"%.0f\" y=\"%.0f\" width=\"200\" height=\"14\" "
                          "fill=\"url(#ramp)\" stroke=\"#1f2d3d\" stroke-width=\"0.5\"/>\n",
                          x, y);
    y += 14.0;
    absl::StrAppendFormat(&svg, "<text x=\"%.0f\" y=\"%.0f\">%g</text>\n", x, y + 16.0, min_offset);
    absl::StrAppendFormat(&svg, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"end\">%g %s</text>\n",
                          x + 200.0, y + 16.0, max_offset, unit);
    y += 16.0;
    line("offset from the boundary", " font-size=\"11\"");
    // The pocket swatch.
    y += 10.0;
    absl::StrAppendFormat(&svg,
                          "<rect x=\"%.0f\" y=\"%.0f\" width=\"20\" height=\"12\" fill=\"#dde6f0\" "
                          "stroke=\"#1f2d3d\" stroke-width=\"1\"/>\n",
                          x, y + 6.0);
    absl::StrAppendFormat(&svg, "<text x=\"%.0f\" y=\"%.0f\">pocket (islands cut out)</text>\n",
                          x + 28.0, y + 16.0);
    y += 14.0;
    int unresolved = 0;
    for (const JobEvents& e : events) {
      for (const v1::OffsetLevel* level : e.levels)
        unresolved += level->topology_unresolved() ? 1 : 0;
    }
    if (unresolved > 0) {
      line(absl::StrFormat("%d level(s) with unresolved topology", unresolved),
           " fill=\"#b00020\"");
    }
    for (const JobEvents& e : events) {
      if (!e.summary) continue;
      for (const std::string& w : e.summary->warnings()) {
        const std::vector<std::string> lines = WrapText(w, kWarningColumns);
        for (size_t i = 0; i < lines.size(); ++i) {
          if (i > 0) y -= 5.0;  // continuation lines sit closer
          line(lines[i], " fill=\"#b00020\" font-size=\"11\"");
        }
      }
    }
    svg += "</g>\n";
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace pocketing::client
