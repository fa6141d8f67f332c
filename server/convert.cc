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
}

}  // namespace pocketing::server
