// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/convert.h"

#include <climits>
#include <type_traits>
#include <utility>
#include <variant>

namespace pocketing::server {

Vec2 ToCorePoint(const v1::Point& point) { return {point.x(), point.y()}; }

std::optional<Segment> ToCoreSegment(const v1::Segment& segment) {
  switch (segment.curve_case()) {
    case v1::Segment::kLine:
      return Line{ToCorePoint(segment.line().start()), ToCorePoint(segment.line().end())};
    case v1::Segment::kArc: {
      const v1::Arc& a = segment.arc();
      return Arc{ToCorePoint(a.center()), a.radius(), a.start_angle(), a.sweep_angle()};
    }
    case v1::Segment::kCubic: {
      const v1::CubicBezier& c = segment.cubic();
      return CubicBezier{ToCorePoint(c.p0()), ToCorePoint(c.p1()), ToCorePoint(c.p2()),
                         ToCorePoint(c.p3())};
    }
    case v1::Segment::kNurbs: {
      const v1::Nurbs& n = segment.nurbs();
      Nurbs out;
      out.degree =
          n.degree() > static_cast<uint32_t>(INT_MAX) ? INT_MAX : static_cast<int>(n.degree());
      out.knots.assign(n.knots().begin(), n.knots().end());
      out.control_points.reserve(n.control_points_size());
      for (const v1::Point& p : n.control_points()) out.control_points.push_back(ToCorePoint(p));
      out.weights.assign(n.weights().begin(), n.weights().end());
      return out;
    }
    case v1::Segment::kPolyline: {
      const v1::Polyline& p = segment.polyline();
      Polyline out;
      out.points.reserve(p.points_size());
      for (const v1::Point& q : p.points()) out.points.push_back(ToCorePoint(q));
      out.bulges.assign(p.bulges().begin(), p.bulges().end());
      return out;
    }
    case v1::Segment::CURVE_NOT_SET:
      break;
  }
  return std::nullopt;
}

Loop ToCoreLoop(const v1::Loop& loop) {
  Loop out;
  out.segments.reserve(loop.segments_size());
  for (const v1::Segment& s : loop.segments()) {
    if (std::optional<Segment> segment = ToCoreSegment(s)) {
      out.segments.push_back(*std::move(segment));
    }
  }
  return out;
}

Pocket ToCorePocket(const v1::Pocket& pocket) {
  Pocket out;
  out.boundary = ToCoreLoop(pocket.boundary());
  out.islands.reserve(pocket.islands_size());
  for (const v1::Loop& island : pocket.islands()) out.islands.push_back(ToCoreLoop(island));
  return out;
}

std::optional<Scheme> ToCoreScheme(v1::Scheme scheme) {
  switch (scheme) {
    case v1::SCHEME_AXIS:
      return Scheme::kAxis;
    case v1::SCHEME_MULTI_STENCIL:
      return Scheme::kMultiStencil;
    case v1::SCHEME_EXACT:
      return Scheme::kExact;
    default:
      return std::nullopt;
  }
}

v1::Scheme ToProtoScheme(Scheme scheme) {
  switch (scheme) {
    case Scheme::kAxis:
      return v1::SCHEME_AXIS;
    case Scheme::kMultiStencil:
      return v1::SCHEME_MULTI_STENCIL;
    case Scheme::kExact:
      return v1::SCHEME_EXACT;
  }
  return v1::SCHEME_UNSPECIFIED;
}

ToolpathOptions ToCoreOptions(const v1::GenerateToolpathRequest& request) {
  ToolpathOptions options;
  options.tool_radius = request.tool_radius();
  options.stepover = request.stepover();
  options.grid_resolution = request.grid_resolution();
  options.scheme = ToCoreScheme(request.scheme()).value_or(kDefaultScheme);
  options.boundary_sample_ratio =
      request.boundary_sample_ratio() == 0.0 ? 1.0 : request.boundary_sample_ratio();
  options.tolerance = request.tolerance() == 0.0 ? kDefaultTolerance : request.tolerance();
  options.max_levels = request.max_levels();
  return options;
}

void ToProtoPoint(Vec2 p, v1::Point* out) {
  out->set_x(p.x);
  out->set_y(p.y);
}

void ToProtoSegment(const Segment& segment, v1::Segment* out) {
  std::visit(
      [out](const auto& curve) {
        using T = std::decay_t<decltype(curve)>;
        if constexpr (std::is_same_v<T, Line>) {
          v1::Line* line = out->mutable_line();
          ToProtoPoint(curve.start, line->mutable_start());
          ToProtoPoint(curve.end, line->mutable_end());
        } else if constexpr (std::is_same_v<T, Arc>) {
          v1::Arc* arc = out->mutable_arc();
          ToProtoPoint(curve.center, arc->mutable_center());
          arc->set_radius(curve.radius);
          arc->set_start_angle(curve.start_angle);
          arc->set_sweep_angle(curve.sweep_angle);
        } else if constexpr (std::is_same_v<T, CubicBezier>) {
          v1::CubicBezier* cubic = out->mutable_cubic();
          ToProtoPoint(curve.p0, cubic->mutable_p0());
          ToProtoPoint(curve.p1, cubic->mutable_p1());
          ToProtoPoint(curve.p2, cubic->mutable_p2());
          ToProtoPoint(curve.p3, cubic->mutable_p3());
        } else if constexpr (std::is_same_v<T, Nurbs>) {
          v1::Nurbs* nurbs = out->mutable_nurbs();
          nurbs->set_degree(curve.degree < 0 ? 0u : static_cast<uint32_t>(curve.degree));
          nurbs->mutable_knots()->Assign(curve.knots.begin(), curve.knots.end());
          nurbs->mutable_control_points()->Reserve(static_cast<int>(curve.control_points.size()));
          for (Vec2 p : curve.control_points) ToProtoPoint(p, nurbs->add_control_points());
          nurbs->mutable_weights()->Assign(curve.weights.begin(), curve.weights.end());
        } else {
          static_assert(std::is_same_v<T, Polyline>);
          v1::Polyline* polyline = out->mutable_polyline();
          polyline->mutable_points()->Reserve(static_cast<int>(curve.points.size()));
          for (Vec2 p : curve.points) ToProtoPoint(p, polyline->add_points());
          polyline->mutable_bulges()->Assign(curve.bulges.begin(), curve.bulges.end());
        }
      },
      segment);
}

void ToProtoContour(const Contour& contour, v1::Contour* out) {
  out->mutable_points()->Reserve(static_cast<int>(contour.points.size()));
  for (Vec2 p : contour.points) ToProtoPoint(p, out->add_points());
  out->mutable_segments()->Reserve(static_cast<int>(contour.segments.size()));
  for (const Segment& s : contour.segments) ToProtoSegment(s, out->add_segments());
  out->set_parent(contour.parent);
  out->set_is_hole(contour.is_hole);
}

void ToProtoLevel(OffsetLevel&& level, v1::OffsetLevel* out) {
  out->set_index(level.index);
  out->set_offset(level.offset);
  out->mutable_contours()->Reserve(static_cast<int>(level.contours.size()));
  for (Contour& contour : level.contours) {
    ToProtoContour(contour, out->add_contours());
    // Release each contour's memory as soon as it is copied: a level of a fine
    // grid can hold millions of points.
    contour = Contour{};
  }
  out->set_topology_unresolved(level.topology_unresolved);
  out->set_topology_note(std::move(level.topology_note));
  out->set_contour_offset(level.contour_offset);
}

MachiningOptions ToCoreMachiningOptions(const v1::MachiningOptions& options,
                                        uint64_t max_coverage_nodes) {
  MachiningOptions out;
  out.order = options.order() == v1::MachiningOptions::ORDER_OUTSIDE_IN
                  ? MachiningOrder::kOutsideIn
                  : MachiningOrder::kInsideOut;
  out.cut_direction = options.cut_direction() == v1::CUT_DIRECTION_CONVENTIONAL
                          ? CutDirection::kConventional
                          : CutDirection::kClimb;
  out.stock_to_leave = options.stock_to_leave();
  out.finish_pass = options.finish_pass();
  out.clear_residuals = options.clear_residuals();
  out.adapt_stepover = options.adapt_stepover();
  switch (options.entry()) {
    case v1::ENTRY_KIND_RAMP:
      out.entry = EntryKind::kRamp;
      break;
    case v1::ENTRY_KIND_PLUNGE:
      out.entry = EntryKind::kPlunge;
      break;
    default:
      out.entry = EntryKind::kHelix;
      break;
  }
  out.entry_angle = options.entry_angle() == 0.0 ? kDefaultEntryAngle : options.entry_angle();
  out.helix_radius = options.helix_radius();
  out.entry_depth = options.entry_depth();
  out.lead_in = options.has_lead_in() ? options.lead_in() : -1.0;
  out.coverage_resolution = options.coverage_resolution();
  out.max_coverage_nodes = max_coverage_nodes;
  out.report_engagement = options.report_engagement();
  out.engagement_limit = options.engagement_limit();
  out.engagement_resolution = options.engagement_resolution();
  out.max_engagement_cells = max_coverage_nodes;
  return out;
}

v1::EntryKind ToProtoEntryKind(EntryKind kind) {
  switch (kind) {
    case EntryKind::kNone:
      return v1::ENTRY_KIND_NONE;
    case EntryKind::kPlunge:
      return v1::ENTRY_KIND_PLUNGE;
    case EntryKind::kRamp:
      return v1::ENTRY_KIND_RAMP;
    case EntryKind::kHelix:
      return v1::ENTRY_KIND_HELIX;
  }
  return v1::ENTRY_KIND_UNSPECIFIED;
}

v1::LinkKind ToProtoLinkKind(LinkKind kind) {
  switch (kind) {
    case LinkKind::kStayDown:
      return v1::LINK_KIND_STAY_DOWN;
    case LinkKind::kRetract:
      return v1::LINK_KIND_RETRACT;
  }
  return v1::LINK_KIND_UNSPECIFIED;
}

v1::PassKind ToProtoPassKind(PassKind kind) {
  switch (kind) {
    case PassKind::kRoughing:
      return v1::PASS_KIND_ROUGHING;
    case PassKind::kResidual:
      return v1::PASS_KIND_RESIDUAL;
    case PassKind::kFinish:
      return v1::PASS_KIND_FINISH;
  }
  return v1::PASS_KIND_UNSPECIFIED;
}

namespace {

void ToProtoEngagementStats(const EngagementStats& stats, v1::EngagementStats* out) {
  out->set_max(stats.max);
  out->set_p5(stats.p5);
  out->set_p50(stats.p50);
  out->set_p95(stats.p95);
  out->set_slot_fraction(stats.slot_fraction);
  out->set_light_fraction(stats.light_fraction);
  out->set_loaded_fraction(stats.loaded_fraction);
  out->set_cutting_length(stats.cutting_length);
}

}  // namespace

void ToProtoPass(MachiningPass&& pass, uint32_t index, v1::MachiningPass* out) {
  out->set_index(index);
  out->set_kind(ToProtoPassKind(pass.kind));
  out->set_level(pass.level);
  out->set_contour(pass.contour);
  out->set_offset(pass.offset);
  out->set_closed(pass.closed);
  out->set_is_hole(pass.is_hole);
  out->set_reversed(pass.reversed);
  out->mutable_segments()->Reserve(static_cast<int>(pass.segments.size()));
  for (const Segment& s : pass.segments) ToProtoSegment(s, out->add_segments());
  pass.segments = {};
  out->mutable_points()->Reserve(static_cast<int>(pass.points.size()));
  for (Vec2 p : pass.points) ToProtoPoint(p, out->add_points());
  pass.points = {};
  v1::MachiningPass::Link* link = out->mutable_link();
  link->set_kind(ToProtoLinkKind(pass.link.kind));
  ToProtoPoint(pass.link.from, link->mutable_from());
  ToProtoPoint(pass.link.to, link->mutable_to());
  v1::MachiningPass::Entry* entry = out->mutable_entry();
  entry->set_kind(ToProtoEntryKind(pass.entry.kind));
  entry->set_angle(pass.entry.angle);
  if (pass.entry.kind == EntryKind::kHelix) {
    ToProtoPoint(pass.entry.center, entry->mutable_center());
    entry->set_radius(pass.entry.radius);
    entry->set_counter_clockwise(pass.entry.counter_clockwise);
  }
  if (pass.entry.kind == EntryKind::kRamp) entry->set_ramp_length(pass.entry.ramp_length);
  if (!pass.engagement.empty()) {
    out->mutable_engagement()->Assign(pass.engagement.begin(), pass.engagement.end());
    ToProtoEngagementStats(pass.engagement_stats, out->mutable_engagement_stats());
    out->set_link_engagement(pass.link_engagement);
  }
}

void ToProtoCoverage(const CoverageReport& coverage, v1::Coverage* out) {
  out->set_residual_area(coverage.residual_area);
  out->set_max_cusp_height(coverage.max_cusp_height);
  for (const ResidualRegion& region : coverage.regions) {
    v1::ResidualRegion* r = out->add_regions();
    r->set_area(region.area);
    ToProtoPoint(region.bounds.min, r->mutable_bounds_min());
    ToProtoPoint(region.bounds.max, r->mutable_bounds_max());
    for (const std::vector<Vec2>& ring : region.outline) {
      v1::Ring* o = r->add_outline();
      o->mutable_points()->Reserve(static_cast<int>(ring.size()));
      for (Vec2 p : ring) ToProtoPoint(p, o->add_points());
    }
    r->set_cusp_height(region.cusp_height);
    ToProtoPoint(region.deepest_point, r->mutable_deepest_point());
    r->set_sample_count(static_cast<uint32_t>(region.samples.size()));
  }
  out->set_grid_width(coverage.grid.width);
  out->set_grid_height(coverage.grid.height);
  out->set_grid_resolution(coverage.grid.h);
  out->set_checked_nodes(coverage.checked_nodes);
  out->set_remeasured_nodes(coverage.remeasured_nodes);
}

void ToProtoMachiningSummary(const MachiningSummary& summary, v1::MachiningSummary* out) {
  ToProtoCoverage(summary.coverage, out->mutable_coverage());
  out->mutable_offsets()->Assign(summary.offsets.begin(), summary.offsets.end());
  out->mutable_stepovers()->Assign(summary.stepovers.begin(), summary.stepovers.end());
  out->set_roughing_passes(summary.roughing_passes);
  out->set_residual_passes(summary.residual_passes);
  out->set_finish_passes(summary.finish_passes);
  out->set_stay_down_links(summary.stay_down_links);
  out->set_retracts(summary.retracts);
  out->set_helix_entries(summary.helix_entries);
  out->set_ramp_entries(summary.ramp_entries);
  out->set_plunge_entries(summary.plunge_entries);
  out->set_clearing_rounds(summary.clearing_rounds);
  out->set_coverage_seconds(summary.coverage_seconds);
  out->set_plan_seconds(summary.plan_seconds);
  if (summary.engagement.measured) {
    const EngagementReport& e = summary.engagement;
    v1::EngagementReport* o = out->mutable_engagement();
    o->set_limit(e.limit);
    ToProtoEngagementStats(e.job, o->mutable_job());
    o->set_link_max(e.link_max);
    o->set_passes_over_limit(e.passes_over_limit);
    o->set_resolution(e.resolution);
    o->set_error_bound(e.error_bound);
    o->set_model_seconds(e.model_seconds);
  }
}

}  // namespace pocketing::server
