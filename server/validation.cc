// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/validation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/toolpath.h"
#include "server/convert.h"

namespace pocketing::server {
namespace {

// Number formats a value so that the user sees what was sent.
std::string Number(double value) { return absl::StrFormat("%.10g", value); }

// PocketChecker walks the pocket message and collects the rules that need no
// geometry: a curve in every segment, finite numbers, bulge counts.
class PocketChecker {
 public:
  explicit PocketChecker(std::vector<FieldViolation>* violations) : violations_(violations) {}

  void CheckLoop(const v1::Loop& loop, const std::string& path) {
    for (int s = 0; s < loop.segments_size(); ++s) {
      CheckSegment(loop.segments(s), absl::StrCat(path, ".segments[", s, "]"));
    }
  }

  bool found() const { return found_; }

 private:
  void Add(std::string field, std::string description) {
    found_ = true;
    violations_->push_back({std::move(field), std::move(description)});
  }

  void Finite(double value, const std::string& path) {
    if (!std::isfinite(value)) Add(path, absl::StrCat("must be a finite number, got ", value));
  }

  void FinitePoint(const v1::Point& p, const std::string& path) {
    Finite(p.x(), path + ".x");
    Finite(p.y(), path + ".y");
  }

  void CheckSegment(const v1::Segment& segment, const std::string& path) {
    switch (segment.curve_case()) {
      case v1::Segment::kLine:
        FinitePoint(segment.line().start(), path + ".line.start");
        FinitePoint(segment.line().end(), path + ".line.end");
        return;
      case v1::Segment::kArc: {
        const v1::Arc& a = segment.arc();
        FinitePoint(a.center(), path + ".arc.center");
        Finite(a.radius(), path + ".arc.radius");
        Finite(a.start_angle(), path + ".arc.start_angle");
        Finite(a.sweep_angle(), path + ".arc.sweep_angle");
        return;
      }
      case v1::Segment::kCubic: {
        const v1::CubicBezier& c = segment.cubic();
        FinitePoint(c.p0(), path + ".cubic.p0");
        FinitePoint(c.p1(), path + ".cubic.p1");
        FinitePoint(c.p2(), path + ".cubic.p2");
        FinitePoint(c.p3(), path + ".cubic.p3");
        return;
      }
      case v1::Segment::kNurbs: {
        const v1::Nurbs& n = segment.nurbs();
        for (int i = 0; i < n.knots_size(); ++i) {
          Finite(n.knots(i), absl::StrCat(path, ".nurbs.knots[", i, "]"));
        }
        for (int i = 0; i < n.control_points_size(); ++i) {
          FinitePoint(n.control_points(i), absl::StrCat(path, ".nurbs.control_points[", i, "]"));
        }
        for (int i = 0; i < n.weights_size(); ++i) {
          Finite(n.weights(i), absl::StrCat(path, ".nurbs.weights[", i, "]"));
        }
        return;
      }
      case v1::Segment::kPolyline: {
        const v1::Polyline& p = segment.polyline();
        for (int i = 0; i < p.points_size(); ++i) {
          FinitePoint(p.points(i), absl::StrCat(path, ".polyline.points[", i, "]"));
        }
        for (int i = 0; i < p.bulges_size(); ++i) {
          Finite(p.bulges(i), absl::StrCat(path, ".polyline.bulges[", i, "]"));
        }
        const int pieces = p.points_size() > 0 ? p.points_size() - 1 : 0;
        if (p.bulges_size() > pieces) {
          Add(path + ".polyline.bulges",
              absl::StrCat("has ", p.bulges_size(), " bulges but the polyline has ", pieces,
                           " pieces (at most one bulge per piece)"));
        }
        return;
      }
      case v1::Segment::CURVE_NOT_SET:
        Add(path, "has no curve: set one of line, arc, cubic, nurbs, polyline");
        return;
    }
  }

  std::vector<FieldViolation>* violations_;
  bool found_ = false;
};

uint64_t LoopPieces(const v1::Loop& loop) {
  uint64_t pieces = 0;
  for (const v1::Segment& s : loop.segments()) {
    if (s.has_polyline()) {
      const int points = s.polyline().points_size();
      pieces += points > 1 ? static_cast<uint64_t>(points - 1) : 1;
    } else if (s.has_nurbs()) {
      const uint64_t n = static_cast<uint64_t>(s.nurbs().control_points_size());
      const uint64_t degree = s.nurbs().degree();
      pieces += n > degree + 1 ? n - degree : 1;
    } else {
      pieces += 1;
    }
  }
  return pieces;
}

}  // namespace

void CheckMachining(const v1::MachiningOptions& m, double tool_radius,
                    std::vector<FieldViolation>* violations) {
  auto add = [violations](std::string field, std::string description) {
    violations->push_back({absl::StrCat("machining.", field), std::move(description)});
  };
  // A number that must be finite and >= 0.
  auto non_negative = [&add](const char* field, double v, absl::string_view meaning) {
    if (!std::isfinite(v)) {
      add(field, absl::StrCat("must be a finite number, got ", v));
    } else if (v < 0.0) {
      add(field, absl::StrCat("must be >= 0 (", meaning, "), got ", Number(v)));
    }
  };
  if (!v1::MachiningOptions::Order_IsValid(m.order())) {
    add("order", absl::StrCat("unknown order ", static_cast<int>(m.order()),
                              "; use ORDER_INSIDE_OUT (1), ORDER_OUTSIDE_IN (2), or "
                              "ORDER_UNSPECIFIED (0) for inside-out"));
  }
  if (!v1::CutDirection_IsValid(m.cut_direction())) {
    add("cut_direction",
        absl::StrCat("unknown cut direction ", static_cast<int>(m.cut_direction()),
                     "; use CUT_DIRECTION_CLIMB (1), CUT_DIRECTION_CONVENTIONAL (2), or "
                     "CUT_DIRECTION_UNSPECIFIED (0) for climb"));
  }
  non_negative("stock_to_leave", m.stock_to_leave(), "the material left on the walls");
  if (m.entry() != v1::ENTRY_KIND_UNSPECIFIED && m.entry() != v1::ENTRY_KIND_HELIX &&
      m.entry() != v1::ENTRY_KIND_RAMP && m.entry() != v1::ENTRY_KIND_PLUNGE) {
    add("entry", absl::StrCat("must be ENTRY_KIND_HELIX (4), ENTRY_KIND_RAMP (3), "
                              "ENTRY_KIND_PLUNGE (2), or ENTRY_KIND_UNSPECIFIED (0) for helix, "
                              "got ",
                              static_cast<int>(m.entry())));
  }
  const double angle = m.entry_angle();
  if (!std::isfinite(angle)) {
    add("entry_angle", absl::StrCat("must be a finite number, got ", angle));
  } else if (angle != 0.0 && !(angle > 0.0 && angle < std::numbers::pi / 2)) {
    add("entry_angle", absl::StrCat("must be in (0, pi/2) radians (0: the default ",
                                    Number(kDefaultEntryAngle), "), got ", Number(angle)));
  }
  const double helix = m.helix_radius();
  if (!std::isfinite(helix)) {
    add("helix_radius", absl::StrCat("must be a finite number, got ", helix));
  } else if (helix < 0.0 || (tool_radius > 0.0 && helix > tool_radius)) {
    add("helix_radius",
        absl::StrCat("must be in [0, tool_radius]", tool_radius > 0.0 ? " = [0, " : "",
                     tool_radius > 0.0 ? absl::StrCat(Number(tool_radius), "]") : "",
                     " (0: tool_radius / 2; at most the tool's radius so the bore has no "
                     "core), got ",
                     Number(helix)));
  }
  non_negative("entry_depth", m.entry_depth(), "the depth of one entry; 0: ramps not checked");
  if (m.has_lead_in()) {
    const double lead_in = m.lead_in();
    if (!std::isfinite(lead_in)) {
      add("lead_in", absl::StrCat("must be a finite number, got ", lead_in));
    } else if (lead_in < 0.0 || (tool_radius > 0.0 && lead_in > 2.0 * tool_radius)) {
      add("lead_in",
          absl::StrCat(
              "must be in [0, 2 * tool_radius]",
              tool_radius > 0.0 ? absl::StrCat(" = [0, ", Number(2.0 * tool_radius), "]") : "",
              " (absent: tool_radius), got ", Number(lead_in)));
    }
  }
  non_negative("coverage_resolution", m.coverage_resolution(),
               "the coverage grid's spacing; 0: min(tool_radius, stepover) / 16");
  const double limit = m.engagement_limit();
  if (!std::isfinite(limit) || limit < 0.0 || limit > std::numbers::pi) {
    add("engagement_limit",
        absl::StrCat("must be in [0, pi] radians (0: none), got ", Number(limit)));
  }
  non_negative("engagement_resolution", m.engagement_resolution(),
               "the material model's cell; 0: tool_radius / 40");
}

double LevelCountBound(double max_distance, double tool_radius, double stepover, double h) {
  const double reach = 1.5 * max_distance + 2.0 * h - tool_radius;
  if (!(reach > 0.0)) return 1.0;
  return std::floor(reach / stepover) + 2.0;
}

double RequestLevelBound(const v1::GenerateToolpathRequest& request, const Box& outer, double h) {
  const double step = request.has_machining() && request.machining().adapt_stepover()
                          ? request.stepover() / 8.0
                          : request.stepover();
  return LevelCountBound(0.5 * std::min(outer.width(), outer.height()), request.tool_radius(), step,
                         h);
}

Box OuterBox(const Pocket& pocket) {
  Box box;
  for (const Segment& s : pocket.boundary.segments) box.Extend(BoundingBox(s));
  return box;
}

uint64_t CountSegmentPieces(const v1::Pocket& pocket) {
  uint64_t pieces = LoopPieces(pocket.boundary());
  for (const v1::Loop& island : pocket.islands()) pieces += LoopPieces(island);
  return pieces;
}

std::string PocketDefectPath(const PocketDefect& defect) {
  // A defect of the pocket as a whole that names a field names a field of
  // the request ("tolerance": coordinates too large for it), not of the
  // pocket.
  if (defect.loop < 0 && !defect.field.empty()) return defect.field;
  std::string path = "pocket";
  if (defect.loop == 0) {
    path += ".boundary";
  } else if (defect.loop > 0) {
    absl::StrAppend(&path, ".islands[", defect.loop - 1, "]");
  }
  if (defect.loop >= 0 && defect.segment >= 0) {
    absl::StrAppend(&path, ".segments[", defect.segment, "]");
  }
  if (!defect.field.empty()) absl::StrAppend(&path, ".", defect.field);
  return path;
}

std::vector<FieldViolation> ValidateRequest(const v1::GenerateToolpathRequest& request,
                                            const RequestLimits& limits, Pocket* pocket) {
  std::vector<FieldViolation> violations;
  auto add = [&violations](std::string field, std::string description) {
    violations.push_back({std::move(field), std::move(description)});
  };

  // Scalars first, so that the pocket's geometry check knows its tolerance.
  std::vector<FieldViolation> scalars;
  const double radius = request.tool_radius();
  const bool radius_ok = std::isfinite(radius) && radius > 0.0;
  if (!std::isfinite(radius)) {
    scalars.push_back({"tool_radius", absl::StrCat("must be a finite number, got ", radius)});
  } else if (!(radius > 0.0)) {
    scalars.push_back(
        {"tool_radius", absl::StrCat("must be > 0 (the tool's radius), got ", Number(radius))});
  }
  const double stepover = request.stepover();
  if (!std::isfinite(stepover)) {
    scalars.push_back({"stepover", absl::StrCat("must be a finite number, got ", stepover)});
  } else if (!(stepover > 0.0)) {
    scalars.push_back({"stepover", absl::StrCat("must be > 0 (the distance between levels), got ",
                                                Number(stepover))});
  } else if (radius_ok && stepover > 2.0 * radius) {
    scalars.push_back(
        {"stepover",
         absl::StrCat("must be at most the tool diameter 2 * tool_radius = ", Number(2.0 * radius),
                      " (else material is left between "
                      "levels), got ",
                      Number(stepover))});
  }
  const double h = request.grid_resolution();
  if (!std::isfinite(h)) {
    scalars.push_back({"grid_resolution", absl::StrCat("must be a finite number, got ", h)});
  } else if (h < 0.0) {
    scalars.push_back(
        {"grid_resolution", absl::StrCat("must be >= 0 (0: the server chooses), got ", Number(h))});
  }
  if (!v1::Scheme_IsValid(request.scheme())) {
    scalars.push_back(
        {"scheme", absl::StrCat("unknown scheme ", static_cast<int>(request.scheme()),
                                "; this server runs SCHEME_AXIS (1), SCHEME_MULTI_STENCIL (2), "
                                "SCHEME_EXACT (3), or SCHEME_UNSPECIFIED (0) for the default")});
  }
  const double ratio = request.boundary_sample_ratio();
  if (!std::isfinite(ratio)) {
    scalars.push_back(
        {"boundary_sample_ratio", absl::StrCat("must be a finite number, got ", ratio)});
  } else if (ratio != 0.0 && !(ratio >= kMinBoundarySampleRatio && ratio <= 1.0)) {
    scalars.push_back(
        {"boundary_sample_ratio",
         absl::StrCat("must be in [", Number(kMinBoundarySampleRatio),
                      ", 1] (0: the default 1; a finer sampling marks no more grid nodes), got ",
                      Number(ratio))});
  }
  const double tolerance = request.tolerance();
  bool tolerance_ok = false;
  if (!std::isfinite(tolerance)) {
    scalars.push_back({"tolerance", absl::StrCat("must be a finite number, got ", tolerance)});
  } else if (tolerance < 0.0) {
    scalars.push_back(
        {"tolerance", absl::StrCat("must be >= 0 (0: the default ", Number(kDefaultTolerance),
                                   "), got ", Number(tolerance))});
  } else {
    const double effective = tolerance == 0.0 ? kDefaultTolerance : tolerance;
    if (radius_ok && !(effective < radius)) {
      scalars.push_back({"tolerance", absl::StrCat("must be smaller than tool_radius ",
                                                   Number(radius), ", got ", Number(effective))});
    } else {
      tolerance_ok = true;
      if (std::isfinite(stepover) && stepover > 0.0 && stepover < effective) {
        scalars.push_back(
            {"stepover", absl::StrCat("must be at least the tolerance ", Number(effective),
                                      " (levels closer than it cannot be told apart), got ",
                                      Number(stepover))});
      }
    }
  }
  if (request.has_machining()) {
    CheckMachining(request.machining(), radius_ok ? radius : -1.0, &scalars);
  }
  if (request.label().size() > limits.max_label_bytes) {
    scalars.push_back(
        {"label", absl::StrCat("is ", request.label().size(), " bytes; this server's limit is ",
                               limits.max_label_bytes, " bytes")});
  }

  // The pocket.
  if (!request.has_pocket()) {
    add("pocket", "is required: the boundary loop and any islands");
  } else if (const uint64_t pieces = CountSegmentPieces(request.pocket());
             pieces > limits.max_segments) {
    add("pocket", absl::StrCat("has ", pieces, " segment pieces; this server accepts at most ",
                               limits.max_segments, " (GetServerInfo.max_segments)"));
  } else {
    PocketChecker checker(&violations);
    checker.CheckLoop(request.pocket().boundary(), "pocket.boundary");
    for (int i = 0; i < request.pocket().islands_size(); ++i) {
      checker.CheckLoop(request.pocket().islands(i), absl::StrCat("pocket.islands[", i, "]"));
    }
    if (!checker.found() && tolerance_ok) {
      Pocket converted = ToCorePocket(request.pocket());
      const double effective = tolerance == 0.0 ? kDefaultTolerance : tolerance;
      for (const PocketDefect& defect : CheckPocket(converted, effective)) {
        add(PocketDefectPath(defect), defect.message);
      }
      if (violations.empty() && scalars.empty()) {
        // The level count, now that the pocket is known to be sound
        // (without the grid term: a coarse grid_resolution should not make
        // a sound stepover look absurd; PrepareJob adds it for its cap).
        const Box outer = OuterBox(converted);
        const double levels = RequestLevelBound(request, outer, 0.0);
        const uint32_t cap = request.max_levels();
        // A spacing beyond the pocket's larger side puts the whole pocket
        // within one cell (no level can be resolved), and one near the
        // largest double would overflow the grid's own coordinates.
        const double side = std::max(outer.width(), outer.height());
        const double coverage_h =
            request.has_machining() ? request.machining().coverage_resolution() : 0.0;
        if (h > side) {
          add("grid_resolution",
              absl::StrCat("must be at most the pocket's larger side ", Number(side),
                           " (0: the server chooses), got ", Number(h)));
        } else if (coverage_h > side) {
          add("machining.coverage_resolution",
              absl::StrCat("must be at most the pocket's larger side ", Number(side),
                           " (0: min(tool_radius, stepover) / 16), got ", Number(coverage_h)));
        } else if (levels > limits.max_levels && (cap == 0 || cap > limits.max_levels)) {
          add("stepover",
              absl::StrFormat("gives up to %.0f levels in this pocket; this server runs at most "
                              "%d levels per job: use a larger stepover or set max_levels",
                              levels, limits.max_levels));
        } else if (pocket != nullptr) {
          *pocket = std::move(converted);
        }
      }
    }
  }
  for (FieldViolation& v : scalars) violations.push_back(std::move(v));
  return violations;
}

}  // namespace pocketing::server
