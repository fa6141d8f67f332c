// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/machining.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/contour.h"
#include "core/exact_offset.h"
#include "core/internal/engagement_plan.h"
#include "core/internal/feature_index.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// kMaxClearingRounds bounds clear_residuals' add-and-verify loop.
constexpr int kMaxClearingRounds = 3;
// kBisectionSteps is the number of halvings of adapt_stepover's interval
// [L + S/8, L + S]: the step is found to S·(7/8)/64, about 1.4% of S.
constexpr int kBisectionSteps = 6;
// kStartCandidates is how many points spread along a closed pass are tried as
// its start; kLinkCandidates how many of the nearest contours are tried for a
// link that stays down before settling for a retract.
constexpr size_t kStartCandidates = 16;
constexpr int kLinkCandidates = 8;
// kMaxLineSteps bounds a link or wall check; beyond it the check fails (the
// link retracts), which is always safe.
constexpr int kMaxLineSteps = 100000;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Where(Vec2 p) { return absl::StrCat("(", p.x, ", ", p.y, ")"); }

// ---------------------------------------------------------------------------
// Paths made of lines and arcs.

Segment FeatureSegment(const Feature& f) {
  if (f.kind == FeatureKind::kArc) return Arc{f.center, f.radius, f.start_angle, f.sweep_angle};
  return Line{StartPoint(f), EndPoint(f)};
}

// LinesAndArcs returns a contour as lines and arcs: its segments decomposed
// (a spline offset's polyline into its lines; a Bézier feature, which
// contours never hold, into 64 chords), or the lines between its points.
std::vector<Segment> LinesAndArcs(const Contour& contour) {
  std::vector<Segment> out;
  if (contour.segments.empty()) {
    const size_t n = contour.points.size();
    for (size_t k = 0; k < n; ++k)
      out.push_back(Line{contour.points[k], contour.points[(k + 1) % n]});
    return out;
  }
  for (const Segment& s : contour.segments) {
    for (const Feature& f : Decompose(s, 0)) {
      if (f.kind != FeatureKind::kBezier) {
        out.push_back(FeatureSegment(f));
        continue;
      }
      constexpr int kPieces = 64;
      for (int k = 0; k < kPieces; ++k) {
        out.push_back(Line{PointAt(f, static_cast<double>(k) / kPieces),
                           PointAt(f, static_cast<double>(k + 1) / kPieces)});
      }
    }
  }
  return out;
}

CurvePoint ClosestOnSegment(const Segment& s, Vec2 q) {
  if (const Arc* a = std::get_if<Arc>(&s)) {
    return ClosestPointOnArc(a->center, a->radius, a->start_angle, a->sweep_angle, q);
  }
  const Line& l = std::get<Line>(s);
  return ClosestPointOnLine(l.start, l.end, q);
}

// SplitSegment splits a line or an arc at parameter t in (0, 1).
std::pair<Segment, Segment> SplitSegment(const Segment& s, double t) {
  if (const Arc* a = std::get_if<Arc>(&s)) {
    const double first = a->sweep_angle * t;
    return {Arc{a->center, a->radius, a->start_angle, first},
            Arc{a->center, a->radius, a->start_angle + first, a->sweep_angle - first}};
  }
  const Line& l = std::get<Line>(s);
  const Vec2 x = Lerp(l.start, l.end, t);
  return {Line{l.start, x}, Line{x, l.end}};
}

// RotateClosedPath makes the closed path start at its point nearest q,
// splitting the segment there unless the point is within `tiny` of a joint.
void RotateClosedPath(std::vector<Segment>& path, Vec2 q, double tiny) {
  if (path.empty()) return;
  size_t best = 0;
  CurvePoint best_point;
  best_point.distance = kInf;
  for (size_t k = 0; k < path.size(); ++k) {
    const CurvePoint cp = ClosestOnSegment(path[k], q);
    if (cp.distance < best_point.distance) {
      best = k;
      best_point = cp;
    }
  }
  const double length = Length(path[best]);
  if (best_point.parameter * length <= tiny) {
    std::rotate(path.begin(), path.begin() + best, path.end());
    return;
  }
  if ((1.0 - best_point.parameter) * length <= tiny) {
    std::rotate(path.begin(), path.begin() + (best + 1) % path.size(), path.end());
    return;
  }
  auto [first, second] = SplitSegment(path[best], best_point.parameter);
  path[best] = std::move(second);
  path.insert(path.begin() + best, std::move(first));
  // Now path[best] is the first half, path[best + 1] the second: start there.
  std::rotate(path.begin(), path.begin() + best + 1, path.end());
}

std::vector<Segment> ReversedPath(const std::vector<Segment>& path) {
  std::vector<Segment> out;
  out.reserve(path.size());
  for (auto it = path.rbegin(); it != path.rend(); ++it) out.push_back(Reversed(*it));
  return out;
}

// FlattenPath returns the path's points: each segment's start and, for arcs,
// the points between at chord error <= tol; an open path also gets its end.
std::vector<Vec2> FlattenPath(const std::vector<Segment>& path, bool closed, double tol) {
  std::vector<Vec2> points;
  for (const Segment& s : path) {
    if (const Arc* a = std::get_if<Arc>(&s)) {
      const double ratio = tol / a->radius;
      const double step = ratio >= 1.0 ? std::numbers::pi / 2 : 2.0 * std::acos(1.0 - ratio);
      const int n =
          std::max(1, static_cast<int>(std::ceil(std::abs(a->sweep_angle) / step - 1e-9)));
      for (int k = 0; k < n; ++k) {
        const double angle = a->start_angle + a->sweep_angle * k / n;
        points.push_back(
            {a->center.x + a->radius * std::cos(angle), a->center.y + a->radius * std::sin(angle)});
      }
    } else {
      points.push_back(std::get<Line>(s).start);
    }
  }
  if (!closed && !path.empty()) points.push_back(EndPoint(path.back()));
  return points;
}

double PathLength(const std::vector<Segment>& path) {
  double length = 0.0;
  for (const Segment& s : path) length += Length(s);
  return length;
}

double DistanceToPoints(const std::vector<Vec2>& points, Vec2 q) {
  double best = kInf;
  for (Vec2 p : points) best = std::min(best, Distance(p, q));
  return best;
}

// StartChoice is where a closed pass starts and whether its link stays down.
struct StartChoice {
  Vec2 start;
  bool stay_down = false;
  double distance = 0.0;
};

// ---------------------------------------------------------------------------
// The contour tree.

// Component is one outer contour of a level and the holes it surrounds.
struct Component {
  uint32_t level = 0;         // position in the planner's levels
  std::vector<int> contours;  // the outer first (when there is one), then holes
  int parent = -1;            // component id
  std::vector<int> children;  // component ids
  bool cut = false;
};

// FindParentOuter returns the smallest outer contour of `previous` containing
// p, or -1 (the rule of toolpath.h's Contour.parent).
int FindParentOuter(const std::vector<Contour>& previous, Vec2 p) {
  int best = -1;
  double best_area = kInf;
  for (size_t c = 0; c < previous.size(); ++c) {
    if (previous[c].is_hole) continue;
    const double area = std::abs(SignedArea(previous[c].points));
    if (area >= best_area) continue;
    if (ContainsPoint(previous[c].points, p)) {
      best = static_cast<int>(c);
      best_area = area;
    }
  }
  return best;
}

}  // namespace

// ---------------------------------------------------------------------------
// Options.

absl::Status CheckMachiningOptions(const MachiningOptions& o, double tool_radius) {
  if (o.order != MachiningOrder::kInsideOut && o.order != MachiningOrder::kOutsideIn) {
    return absl::InvalidArgumentError("order: unknown machining order");
  }
  if (o.cut_direction != CutDirection::kClimb && o.cut_direction != CutDirection::kConventional) {
    return absl::InvalidArgumentError("cut_direction: unknown cut direction");
  }
  if (!(o.stock_to_leave >= 0.0) || !std::isfinite(o.stock_to_leave)) {
    return absl::InvalidArgumentError("stock_to_leave must be >= 0 and finite");
  }
  if (o.entry != EntryKind::kHelix && o.entry != EntryKind::kRamp &&
      o.entry != EntryKind::kPlunge) {
    return absl::InvalidArgumentError("entry must be helix, ramp or plunge");
  }
  if (!(o.entry_angle > 0.0) || !(o.entry_angle < std::numbers::pi / 2)) {
    return absl::InvalidArgumentError("entry_angle must be in (0, pi/2) radians");
  }
  if (!(o.helix_radius >= 0.0) || !(o.helix_radius <= tool_radius)) {
    return absl::InvalidArgumentError("helix_radius must be in [0, tool_radius]");
  }
  if (!(o.entry_depth >= 0.0) || !std::isfinite(o.entry_depth)) {
    return absl::InvalidArgumentError("entry_depth must be >= 0 and finite");
  }
  if (std::isnan(o.lead_in) || o.lead_in > 2.0 * tool_radius) {
    return absl::InvalidArgumentError("lead_in must be at most 2 * tool_radius");
  }
  if (!(o.coverage_resolution >= 0.0) || !std::isfinite(o.coverage_resolution)) {
    return absl::InvalidArgumentError("coverage_resolution must be >= 0 and finite");
  }
  if (o.max_coverage_nodes < 16) {
    return absl::InvalidArgumentError("max_coverage_nodes must be at least 16");
  }
  if (!(o.engagement_limit >= 0.0) || !(o.engagement_limit <= std::numbers::pi)) {
    return absl::InvalidArgumentError("engagement_limit must be in [0, pi] radians");
  }
  if (!(o.engagement_resolution >= 0.0) || !std::isfinite(o.engagement_resolution)) {
    return absl::InvalidArgumentError("engagement_resolution must be >= 0 and finite");
  }
  if (o.max_engagement_cells < 16) {
    return absl::InvalidArgumentError("max_engagement_cells must be at least 16");
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// The planner.

struct MachiningPlanner::State {
  State(const Boundary& b, const MachiningOptions& o, double r, double w, double t)
      : boundary(b),
        options(o),
        radius(r),
        wall(w),
        tol(t),
        lead_in(o.lead_in < 0.0 ? r : o.lead_in),
        cut_index(b.bounds().Inflated(2.0 * r + t), r) {}

  const Boundary& boundary;
  MachiningOptions options;
  double radius;
  double wall;
  double tol;
  double lead_in;

  internal::FeatureIndex cut_index;
  std::vector<Feature> cut;
  bool has_position = false;
  Vec2 position;
  uint32_t planned = 0;

  std::vector<OffsetLevel> levels;
  std::vector<Component> components;
  std::vector<int> roots;
  std::vector<int> stack;  // outside-in pre-order
  bool ended = false;

  uint32_t roughing = 0, residual = 0, finish = 0;
  uint32_t stay_down = 0, retracts = 0;
  uint32_t helices = 0, ramps = 0, plunges = 0;
  std::vector<std::string> warnings;

  double DistanceFromPosition(const Component& c) const {
    if (!has_position) return 0.0;
    double best = kInf;
    for (int k : c.contours)
      best = std::min(best, DistanceToPoints(levels[c.level].contours[k].points, position));
    return best;
  }

  // Nearest returns the not-yet-cut component of `ids` nearest the position
  // (the first when there is none yet), or -1.
  int Nearest(const std::vector<int>& ids) const {
    int best = -1;
    double best_distance = kInf;
    for (int id : ids) {
      if (components[id].cut) continue;
      const double d = DistanceFromPosition(components[id]);
      if (best < 0 || d < best_distance) {
        best = id;
        best_distance = d;
      }
    }
    return best;
  }

  // LineCheck walks a -> b (see the file comment, Links): phi >= wall - tol
  // everywhere and, when `cleared` is set, d_cut <= R + tol except within
  // lead_in of b.
  bool LineCheck(Vec2 a, Vec2 b, double wall_offset, bool cleared) const {
    const double length = Distance(a, b);
    const Vec2 dir = length > 0.0 ? (b - a) / length : Vec2{};
    double s = 0.0;
    for (int step = 0; step < kMaxLineSteps; ++step) {
      const Vec2 x = s >= length ? b : a + dir * s;
      double margin = boundary.SignedDistance(x) - (wall_offset - 0.5 * tol);
      if (margin < 0.0) return false;
      if (cleared && length - s > lead_in) {
        const double limit = radius + 0.5 * tol;
        const internal::NearestFeature nf = cut_index.Nearest(x, limit);
        if (nf.feature == internal::kNoIndexedFeature) return false;
        margin = std::min(margin, limit - nf.point.distance);
      }
      if (s >= length) return true;
      s = std::min(length, s + std::max(margin, tol));
    }
    return false;
  }

  double CutDistance(Vec2 q, double limit) const {
    const internal::NearestFeature nf = cut_index.Nearest(q, limit);
    return nf.point.distance;
  }

  void AddCut(const Feature& f) {
    cut.push_back(f);
    cut_index.Add(f);
  }

  Entry PlanEntry(const MachiningPass& pass, double wall_offset) {
    Entry entry;
    const Vec2 start = pass.start();
    if (CutDistance(start, tol) <= tol) return entry;  // onto material already cut
    const double angle = options.entry_angle;
    const bool climb = options.cut_direction == CutDirection::kClimb;
    EntryKind kind = options.entry;
    if (kind == EntryKind::kHelix) {
      const BoundaryPoint wall_point = boundary.Nearest(start);
      const Vec2 n = Normalized(start - wall_point.point);
      const double r0 = options.helix_radius > 0.0 ? options.helix_radius : 0.5 * radius;
      for (int attempt = 0; attempt < 3 && Norm(n) > 0.0; ++attempt) {
        const double r = r0 / static_cast<double>(1 << attempt);
        const Vec2 c = start + n * r;
        if (boundary.SignedDistance(c) >= wall_offset + r - 0.5 * tol) {
          entry.kind = EntryKind::kHelix;
          entry.angle = angle;
          entry.center = c;
          entry.radius = r;
          entry.counter_clockwise = climb;
          if (attempt > 0) {
            warnings.push_back(absl::StrCat("helix entry at ", Where(start), ": radius ", r0,
                                            " does not fit, used ", r));
          }
          return entry;
        }
      }
      warnings.push_back(absl::StrCat("helix entry at ", Where(start), ": no helix of radius >= ",
                                      r0 / 4.0, " fits; trying a ramp"));
      kind = EntryKind::kRamp;
    }
    if (kind == EntryKind::kRamp) {
      const double ramp_length = options.entry_depth / (2.0 * std::tan(angle));
      if (PathLength(pass.segments) >= ramp_length && !pass.segments.empty()) {
        entry.kind = EntryKind::kRamp;
        entry.angle = angle;
        entry.ramp_length = ramp_length;
        return entry;
      }
      warnings.push_back(absl::StrCat("ramp entry at ", Where(start), ": the pass is shorter than ",
                                      ramp_length, "; plunging"));
    }
    entry.kind = EntryKind::kPlunge;
    return entry;
  }

  // Plan finishes `pass` (kind, source, closed, reversed set; segments in cut
  // orientation): start, points, link, entry; records it as cut.
  //
  // A closed pass starts at `choice.start` (its nearest point to it) and
  // links as `choice` decided; an open pass starts where it starts and its
  // link is checked here.
  MachiningPass Plan(MachiningPass pass, double wall_offset, const StartChoice* choice = nullptr) {
    if (pass.closed && choice != nullptr) {
      RotateClosedPath(pass.segments, choice->start, 1e-9 * (1.0 + radius));
    }
    if (!pass.segments.empty()) pass.points = FlattenPath(pass.segments, pass.closed, tol);
    const Vec2 start = pass.start();
    pass.link.to = start;
    if (planned == 0) {
      pass.link.kind = LinkKind::kRetract;
      pass.link.from = start;
    } else {
      pass.link.from = position;
      const bool stay =
          choice != nullptr ? choice->stay_down : LineCheck(position, start, wall_offset, true);
      pass.link.kind = stay ? LinkKind::kStayDown : LinkKind::kRetract;
    }
    if (pass.link.kind == LinkKind::kRetract) {
      ++retracts;
      pass.entry = PlanEntry(pass, wall_offset);
      switch (pass.entry.kind) {
        case EntryKind::kHelix: {
          ++helices;
          Feature circle;
          circle.kind = FeatureKind::kArc;
          circle.center = pass.entry.center;
          circle.radius = pass.entry.radius;
          circle.start_angle = std::atan2(start.y - circle.center.y, start.x - circle.center.x);
          circle.sweep_angle = pass.entry.counter_clockwise ? kTwoPi : -kTwoPi;
          AddCut(circle);
          break;
        }
        case EntryKind::kRamp:
          ++ramps;
          break;
        case EntryKind::kPlunge:
          ++plunges;
          if (options.entry != EntryKind::kPlunge) {
            warnings.push_back(absl::StrCat("plunge entry at ", Where(start)));
          }
          break;
        case EntryKind::kNone:
          break;
      }
    } else {
      ++stay_down;
    }
    std::vector<Feature> features;
    AppendPathFeatures(pass.points, pass.segments, pass.closed, &features);
    for (const Feature& f : features) AddCut(f);
    position = pass.end();
    has_position = true;
    ++planned;
    return pass;
  }

  // Oriented returns the contour as a pass with its segments in cut
  // orientation (not yet started, linked or entered).
  MachiningPass Oriented(const OffsetLevel& level, int contour, PassKind kind) const {
    const Contour& src = level.contours[contour];
    MachiningPass pass;
    pass.kind = kind;
    pass.level = kind == PassKind::kFinish ? 0 : level.index;
    pass.contour = contour;
    pass.offset = level.offset;
    pass.closed = true;
    pass.is_hole = src.is_hole;
    const bool conventional = options.cut_direction == CutDirection::kConventional;
    const bool outside_in = options.order == MachiningOrder::kOutsideIn;
    pass.reversed = kind == PassKind::kFinish ? conventional : (outside_in != conventional);
    pass.segments = LinesAndArcs(src);
    if (pass.reversed) pass.segments = ReversedPath(pass.segments);
    return pass;
  }

  // HelixFits reports whether the preferred helix fits at `start` (see
  // Entries); true when the preferred entry is not a helix.
  bool HelixFits(Vec2 start, double wall_offset) const {
    if (options.entry != EntryKind::kHelix) return true;
    const double r = options.helix_radius > 0.0 ? options.helix_radius : 0.5 * radius;
    const Vec2 n = Normalized(start - boundary.Nearest(start).point);
    return Norm(n) > 0.0 && boundary.SignedDistance(start + n * r) >= wall_offset + r - 0.5 * tol;
  }

  // ChooseStart picks a closed pass's start: the candidate nearest the
  // position from which the link stays down, else (a retract) the candidate
  // nearest the position where the preferred helix fits, else the nearest
  // point. Candidates: the path's nearest point to the position and
  // kStartCandidates points spread along it.
  StartChoice ChooseStart(const MachiningPass& pass, double wall_offset) const {
    std::vector<Vec2> candidates;
    if (has_position) {
      CurvePoint best;
      best.distance = kInf;
      for (const Segment& seg : pass.segments) {
        const CurvePoint cp = ClosestOnSegment(seg, position);
        if (cp.distance < best.distance) best = cp;
      }
      if (best.distance < kInf) candidates.push_back(best.point);
    }
    // Spread by arc length, half a spacing off the path's start (often a
    // corner, where no helix fits).
    const double total = PathLength(pass.segments);
    size_t seg = 0;
    double seg_begin = 0.0;
    for (size_t k = 0; k < kStartCandidates && total > 0.0; ++k) {
      const double at = (static_cast<double>(k) + 0.5) * total / kStartCandidates;
      while (seg + 1 < pass.segments.size() && seg_begin + Length(pass.segments[seg]) < at) {
        seg_begin += Length(pass.segments[seg]);
        ++seg;
      }
      const double length = Length(pass.segments[seg]);
      const double t = length > 0.0 ? std::clamp((at - seg_begin) / length, 0.0, 1.0) : 0.0;
      candidates.push_back(PointAt(pass.segments[seg], t));
    }
    if (candidates.empty()) return {Vec2{}, false, kInf};
    if (has_position) {
      std::stable_sort(candidates.begin(), candidates.end(), [this](Vec2 a, Vec2 b) {
        return Distance(a, position) < Distance(b, position);
      });
      for (Vec2 c : candidates) {
        if (LineCheck(position, c, wall_offset, true)) return {c, true, Distance(c, position)};
      }
    }
    const double nearest = has_position ? Distance(candidates.front(), position) : 0.0;
    for (Vec2 c : candidates) {
      if (HelixFits(c, wall_offset)) return {c, false, nearest};
    }
    return {candidates.front(), false, nearest};
  }

  // CutContours plans `contours` of `level`: each time, among the nearest
  // kLinkCandidates left, the nearest one reachable without a retract, else
  // the nearest.
  void CutContours(const OffsetLevel& level, std::vector<int> left, PassKind kind,
                   std::vector<MachiningPass>* out) {
    const double wall_offset = kind == PassKind::kFinish ? radius : wall;
    std::vector<MachiningPass> oriented;
    for (int c : left) oriented.push_back(Oriented(level, c, kind));
    std::vector<uint8_t> done(left.size(), 0);
    for (size_t count = 0; count < left.size(); ++count) {
      std::vector<std::pair<double, size_t>> order;
      for (size_t k = 0; k < left.size(); ++k) {
        if (done[k]) continue;
        const double d =
            has_position ? DistanceToPoints(level.contours[left[k]].points, position) : 0.0;
        order.push_back({d, k});
      }
      std::stable_sort(order.begin(), order.end());
      size_t pick = order.front().second;
      StartChoice choice = ChooseStart(oriented[pick], wall_offset);
      for (size_t o = 1; !choice.stay_down && has_position && o < order.size() &&
                         o < static_cast<size_t>(kLinkCandidates);
           ++o) {
        const StartChoice other = ChooseStart(oriented[order[o].second], wall_offset);
        if (other.stay_down) {
          pick = order[o].second;
          choice = other;
        }
      }
      done[pick] = 1;
      out->push_back(Plan(std::move(oriented[pick]), wall_offset, &choice));
      ++(kind == PassKind::kFinish ? finish : roughing);
    }
  }

  // CutComponent plans the contours of a component.
  void CutComponent(int id, std::vector<MachiningPass>* out) {
    Component& c = components[id];
    c.cut = true;
    CutContours(levels[c.level], c.contours, PassKind::kRoughing, out);
  }

  // AdvanceOutsideIn extends the pre-order as far as the known levels allow.
  void AdvanceOutsideIn(std::vector<MachiningPass>* out) {
    const size_t bound = 2 * components.size() + 2;
    for (size_t iteration = 0; iteration < bound; ++iteration) {
      if (stack.empty()) {
        const int root = Nearest(roots);
        if (root < 0) return;
        CutComponent(root, out);
        stack.push_back(root);
        continue;
      }
      const int top = stack.back();
      if (!ended && components[top].level + 1 >= levels.size()) return;  // children unknown
      const int child = Nearest(components[top].children);
      if (child < 0) {
        stack.pop_back();
        continue;
      }
      CutComponent(child, out);
      stack.push_back(child);
    }
  }

  // CutInsideOut plans every component after its descendants.
  void CutInsideOut(std::vector<MachiningPass>* out) {
    for (size_t guard = 0; guard <= components.size(); ++guard) {
      const int root = Nearest(roots);
      if (root < 0) return;
      std::vector<int> path = {root};
      // Each iteration either descends into an uncut child or cuts the top:
      // at most two per component.
      for (size_t step = 0; step < 2 * components.size() + 2 && !path.empty(); ++step) {
        const int top = path.back();
        const int child = Nearest(components[top].children);
        if (child >= 0) {
          path.push_back(child);
          continue;
        }
        CutComponent(top, out);
        path.pop_back();
      }
    }
  }

  void AddLevelComponents(const OffsetLevel& level) {
    const uint32_t k = static_cast<uint32_t>(levels.size());
    levels.push_back(level);
    const std::vector<Contour>& contours = levels.back().contours;
    std::vector<int> outer_component(contours.size(), -1);
    std::vector<double> area(contours.size(), 0.0);
    std::vector<Box> box(contours.size());
    for (size_t c = 0; c < contours.size(); ++c) {
      area[c] = std::abs(SignedArea(contours[c].points));
      for (Vec2 p : contours[c].points) box[c].Extend(p);
      if (contours[c].is_hole) continue;
      Component comp;
      comp.level = k;
      comp.contours.push_back(static_cast<int>(c));
      outer_component[c] = static_cast<int>(components.size());
      components.push_back(std::move(comp));
    }
    std::vector<int> owner_contour(contours.size(), -1);
    for (size_t h = 0; h < contours.size(); ++h) {
      if (!contours[h].is_hole || contours[h].points.empty()) continue;
      const Vec2 p = contours[h].points.front();
      int best = -1;
      for (size_t c = 0; c < contours.size(); ++c) {
        if (contours[c].is_hole || !box[c].Contains(p)) continue;
        if (best >= 0 && area[c] >= area[best]) continue;
        if (ContainsPoint(contours[c].points, p)) best = static_cast<int>(c);
      }
      if (best >= 0) {
        components[outer_component[best]].contours.push_back(static_cast<int>(h));
        owner_contour[h] = best;
      } else {
        Component comp;  // a hole no outer contour surrounds: its own component
        comp.level = k;
        comp.contours.push_back(static_cast<int>(h));
        outer_component[h] = static_cast<int>(components.size());
        components.push_back(std::move(comp));
      }
    }
    // Parents: the component of the previous level whose outer contour is
    // the first contour's parent.
    for (size_t c = 0; c < contours.size(); ++c) {
      const int id = outer_component[c];
      if (id < 0) continue;
      const int parent_contour = contours[c].parent;
      int parent = -1;
      if (k > 0 && parent_contour >= 0) {
        for (size_t q = 0; q < components.size(); ++q) {
          const Component& pc = components[q];
          if (pc.level == k - 1 && !pc.contours.empty() && pc.contours.front() == parent_contour) {
            parent = static_cast<int>(q);
            break;
          }
        }
      }
      components[id].parent = parent;
      if (parent >= 0) {
        components[parent].children.push_back(id);
      } else {
        roots.push_back(id);
      }
    }
  }
};

MachiningPlanner::MachiningPlanner(const Boundary& boundary, const MachiningOptions& options,
                                   double tool_radius, double wall_offset, double tolerance)
    : state_(std::make_unique<State>(boundary, options, tool_radius, wall_offset, tolerance)) {}

MachiningPlanner::~MachiningPlanner() = default;

std::vector<MachiningPass> MachiningPlanner::AddLevel(const OffsetLevel& level) {
  std::vector<MachiningPass> out;
  state_->AddLevelComponents(level);
  if (state_->options.order == MachiningOrder::kOutsideIn) state_->AdvanceOutsideIn(&out);
  return out;
}

std::vector<MachiningPass> MachiningPlanner::EndRoughing() {
  std::vector<MachiningPass> out;
  if (state_->ended) return out;
  state_->ended = true;
  if (state_->options.order == MachiningOrder::kOutsideIn) {
    state_->AdvanceOutsideIn(&out);
  } else {
    state_->CutInsideOut(&out);
  }
  return out;
}

std::vector<MachiningPass> MachiningPlanner::AddResidualPaths(
    const std::vector<std::vector<Vec2>>& paths, uint32_t round) {
  std::vector<MachiningPass> out;
  std::vector<uint8_t> done(paths.size(), 0);
  for (size_t count = 0; count < paths.size(); ++count) {
    size_t pick = paths.size();
    double best = kInf;
    for (size_t k = 0; k < paths.size(); ++k) {
      if (done[k] || paths[k].empty()) continue;
      const double d = state_->has_position ? Distance(paths[k].front(), state_->position) : 0.0;
      if (pick == paths.size() || d < best) {
        pick = k;
        best = d;
      }
    }
    if (pick == paths.size()) break;
    done[pick] = 1;
    MachiningPass pass;
    pass.kind = PassKind::kResidual;
    pass.level = round;
    pass.contour = -1;
    pass.closed = false;
    const std::vector<Vec2>& p = paths[pick];
    pass.points = p;
    for (size_t k = 0; k + 1 < p.size(); ++k) pass.segments.push_back(Line{p[k], p[k + 1]});
    out.push_back(state_->Plan(std::move(pass), state_->wall));
    ++state_->residual;
  }
  return out;
}

std::vector<MachiningPass> MachiningPlanner::AddFinish(const OffsetLevel& level) {
  std::vector<MachiningPass> out;
  std::vector<int> contours;
  for (size_t c = 0; c < level.contours.size(); ++c) {
    if (level.contours[c].points.size() >= 3) contours.push_back(static_cast<int>(c));
  }
  if (!contours.empty()) state_->CutContours(level, contours, PassKind::kFinish, &out);
  return out;
}

std::span<const Feature> MachiningPlanner::cut_features() const { return state_->cut; }

Vec2 MachiningPlanner::NearestCutPoint(Vec2 q) const {
  const internal::NearestFeature nf = state_->cut_index.Nearest(q);
  return nf.feature == internal::kNoIndexedFeature ? q : nf.point.point;
}

bool MachiningPlanner::StaysClearOfWalls(Vec2 a, Vec2 b, double wall) const {
  return state_->LineCheck(a, b, wall, false);
}

void MachiningPlanner::Summarize(MachiningSummary* summary) const {
  const State& s = *state_;
  summary->roughing_passes = s.roughing;
  summary->residual_passes = s.residual;
  summary->finish_passes = s.finish;
  summary->stay_down_links = s.stay_down;
  summary->retracts = s.retracts;
  summary->helix_entries = s.helices;
  summary->ramp_entries = s.ramps;
  summary->plunge_entries = s.plunges;
  summary->warnings.insert(summary->warnings.end(), s.warnings.begin(), s.warnings.end());
}

// ---------------------------------------------------------------------------
// The job.

namespace {

// ResidualPaths covers each residual region by farthest-point selection and
// chains the points into open paths that start on the passes already cut.
std::vector<std::vector<Vec2>> ResidualPaths(const CoverageReport& coverage,
                                             const MachiningPlanner& planner, double reach,
                                             double wall) {
  std::vector<std::vector<Vec2>> paths;
  for (const ResidualRegion& region : coverage.regions) {
    std::vector<double> d;
    d.reserve(region.samples.size());
    for (const ResidualSample& s : region.samples) d.push_back(s.distance);
    std::vector<Vec2> chosen;
    // Each pick leaves its own node within reach: at most one per node.
    for (size_t guard = 0; guard < region.samples.size(); ++guard) {
      size_t far = 0;
      for (size_t k = 1; k < d.size(); ++k) {
        if (d[k] > d[far]) far = k;
      }
      if (!(d[far] > reach)) break;
      const Vec2 a = region.samples[far].point;
      chosen.push_back(a);
      for (size_t k = 0; k < d.size(); ++k)
        d[k] = std::min(d[k], Distance(region.samples[k].point, a));
    }
    // Chain nearest-first from the deepest point.
    std::vector<Vec2> chain;
    std::vector<uint8_t> used(chosen.size(), 0);
    for (size_t count = 0; count < chosen.size(); ++count) {
      size_t pick = chosen.size();
      double best = kInf;
      for (size_t k = 0; k < chosen.size(); ++k) {
        if (used[k]) continue;
        const double dist = chain.empty() ? 0.0 : Distance(chain.back(), chosen[k]);
        if (pick == chosen.size() || dist < best) {
          pick = k;
          best = dist;
        }
      }
      used[pick] = 1;
      chain.push_back(chosen[pick]);
    }
    std::vector<Vec2> path;
    for (Vec2 a : chain) {
      if (!path.empty() && planner.StaysClearOfWalls(path.back(), a, wall)) {
        path.push_back(a);
        continue;
      }
      if (!path.empty()) paths.push_back(std::move(path));
      path.clear();
      const Vec2 q = planner.NearestCutPoint(a);
      if (Distance(q, a) > 0.0 && planner.StaysClearOfWalls(q, a, wall)) path.push_back(q);
      path.push_back(a);
    }
    if (!path.empty()) paths.push_back(std::move(path));
  }
  return paths;
}

void AccumulateSolver(const ToolpathSummary& part, ToolpathSummary* total) {
  total->grid = part.grid;
  total->initialized_nodes += part.initialized_nodes;
  total->marched_nodes += part.marched_nodes;
  total->max_distance = std::max(total->max_distance, part.max_distance);
  total->initialize_seconds += part.initialize_seconds;
  total->march_seconds += part.march_seconds;
  total->contour_seconds += part.contour_seconds;
  for (const std::string& w : part.warnings) {
    if (std::find(total->warnings.begin(), total->warnings.end(), w) == total->warnings.end()) {
      total->warnings.push_back(w);
    }
  }
}

// SingleLevel solves one level at `offset` (GenerateToolpath with its first
// level there and max_levels = 1). The level has no contours when the offset
// is beyond the pocket's deepest point.
absl::StatusOr<OffsetLevel> SingleLevel(const Boundary& boundary, const ToolpathOptions& base,
                                        double offset, const Grid& grid, const StopRequested& stop,
                                        ToolpathSummary* total) {
  ToolpathOptions o = base;
  o.tool_radius = offset;
  o.max_levels = 1;
  OffsetLevel level;
  level.offset = offset;
  level.contour_offset = offset;
  absl::StatusOr<ToolpathSummary> part = GenerateToolpath(
      boundary, o, grid,
      [&level](OffsetLevel&& l) {
        level = std::move(l);
        return true;
      },
      stop);
  if (!part.ok()) return part.status();
  part->warnings.erase(std::remove_if(part->warnings.begin(), part->warnings.end(),
                                      [](const std::string& w) {
                                        return w.find("does not fit anywhere") != std::string::npos;
                                      }),
                       part->warnings.end());
  AccumulateSolver(*part, total);
  return level;
}

// AdaptiveLevels emits the roughing levels with adapted steps (see the file
// comment of machining.h) through `on_level`.
absl::Status AdaptiveLevels(const Boundary& boundary, const ToolpathOptions& base, double wall,
                            const Grid& grid, const PocketField& field,
                            const std::function<bool(OffsetLevel&&)>& on_level,
                            const StopRequested& stop, MachiningSummary* summary) {
  const double r = base.tool_radius, s = base.stepover, tol = base.tolerance;
  // Nodes must be within R + tol - h·sqrt(2)/2 of the contours: every point
  // of the band is within h·sqrt(2)/2 of a node and d is 1-Lipschitz, so no
  // point of the band is left, not only no node.
  const double reach = std::max(0.5 * r, r + tol - field.grid().h * std::sqrt(0.5));
  const std::vector<uint32_t> nodes = NodesByPhi(field);
  OffsetProjector projector(boundary, field.grid().h, tol);
  const double deepest = field.max_value();

  auto features_of = [](const std::vector<Contour>& contours) {
    std::vector<Feature> out;
    for (const Contour& c : contours) AppendPathFeatures(c.points, c.segments, true, &out);
    return out;
  };
  // Covered reports whether the band above `low` up to `c` is within reach of
  // the contours at `low` (previous) and at c (traced on the coverage field).
  auto covered = [&](const std::vector<Feature>& previous, double low, double c) {
    std::vector<Feature> features = previous;
    ProjectionStats stats;
    // Past the deepest point there is no level at c: only `low` covers.
    if (c >= deepest) return FindUncoveredNodes(field, nodes, features, low, kInf, reach).empty();
    for (const ContourLoop& loop : TraceContours(field.grid(), field.values(), c)) {
      Contour contour =
          projector.Project(loop, c, field.features(), field.feature_params(), &stats);
      if (contour.points.size() < 3) {
        contour = Contour{};
        for (const ContourVertex& v : loop.vertices) contour.points.push_back(v.point);
      }
      AppendPathFeatures(contour.points, contour.segments, true, &features);
    }
    return FindUncoveredNodes(field, nodes, features, low, c, reach).empty();
  };

  absl::StatusOr<OffsetLevel> first =
      SingleLevel(boundary, base, wall, grid, stop, &summary->toolpath);
  if (!first.ok()) return first.status();
  if (first->contours.empty()) return absl::OkStatus();
  OffsetLevel previous = *first;
  previous.index = 0;
  std::vector<Feature> previous_features = features_of(previous.contours);
  {
    OffsetLevel copy = previous;
    if (!on_level(std::move(copy))) return absl::CancelledError("stopped by the level sink");
  }
  // Each level advances by at least S/8, so the loop ends within
  // 8·(deepest - W)/S + 2 levels.
  const uint32_t bound = static_cast<uint32_t>(std::ceil(8.0 * (deepest - wall) / s)) + 2;
  for (uint32_t k = 1; k < bound && (base.max_levels == 0 || k < base.max_levels); ++k) {
    if (stop && stop()) return absl::CancelledError("stopped");
    const double low = previous.offset;
    double c = low + s;
    // Past the deepest point the contour at c has no loop; a contour at
    // c_top = deepest - (reach - tol) leaves nothing above it (a point of
    // phi > c is within phi - c of the contour; tol keeps the deepest node
    // clear of the reach), so the last step need not go higher.
    const double top = std::clamp(deepest - (reach - tol), low + s / 8.0, low + s);
    bool full_step_covered = covered(previous_features, low, c);
    if (c >= deepest && !full_step_covered) {
      c = top;
      full_step_covered = covered(previous_features, low, c);
    }
    if (!full_step_covered) {
      double lo = low + s / 8.0, hi = c;
      if (!covered(previous_features, low, lo)) {
        summary->warnings.push_back(absl::StrCat("adapt_stepover: even a step of S/8 from offset ",
                                                 low, " leaves material; using it"));
        c = lo;
      } else {
        for (int step = 0; step < kBisectionSteps; ++step) {
          const double mid = 0.5 * (lo + hi);
          (covered(previous_features, low, mid) ? lo : hi) = mid;
        }
        c = lo;
      }
    }
    if (c >= deepest) break;  // the band above `low` is covered by its contours
    absl::StatusOr<OffsetLevel> level =
        SingleLevel(boundary, base, c, grid, stop, &summary->toolpath);
    if (!level.ok()) return level.status();
    if (level->contours.empty()) break;
    level->index = k;
    for (Contour& contour : level->contours) {
      contour.parent = FindParentOuter(previous.contours, contour.points.front());
    }
    previous = *level;
    previous_features = features_of(previous.contours);
    if (!on_level(std::move(*level))) return absl::CancelledError("stopped by the level sink");
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<MachiningSummary> GenerateMachiningPlan(
    const Boundary& boundary, const ToolpathOptions& toolpath_options,
    const MachiningOptions& options, const Grid& grid, const LevelSink& level_sink,
    const PassSink& pass_sink, const StopRequested& stop) {
  const double r = toolpath_options.tool_radius;
  const double s = toolpath_options.stepover;
  const double tol = toolpath_options.tolerance;
  if (!(r > 0.0) || !std::isfinite(r)) {
    return absl::InvalidArgumentError("tool_radius must be positive and finite");
  }
  if (!(s > 0.0) || !std::isfinite(s) || s > 2.0 * r) {
    return absl::InvalidArgumentError("stepover must be in (0, 2 * tool_radius]");
  }
  if (!(tol > 0.0) || !std::isfinite(tol)) {
    return absl::InvalidArgumentError("tolerance must be positive and finite");
  }
  if (absl::Status st = CheckMachiningOptions(options, r); !st.ok()) return st;
  const double wall = r + options.stock_to_leave;

  MachiningSummary summary;
  MachiningPlanner planner(boundary, options, r, wall, tol);
  std::unique_ptr<EngagementMeter> meter;
  if (options.report_engagement || options.engagement_limit > 0.0) {
    meter = std::make_unique<EngagementMeter>(boundary, options, r);
  }
  bool pass_sink_stopped = false;
  auto emit = [&](std::vector<MachiningPass>&& batch) {
    if (meter) meter->Measure(batch);
    if (batch.empty() || !pass_sink) return true;
    if (!pass_sink(std::move(batch))) {
      pass_sink_stopped = true;
      return false;
    }
    return true;
  };
  double plan_seconds = 0.0;
  auto on_level = [&](OffsetLevel&& level) {
    summary.offsets.push_back(level.offset);
    OffsetLevel copy = level;
    if (level_sink && !level_sink(std::move(level))) return false;
    const Clock::time_point t0 = Clock::now();
    std::vector<MachiningPass> batch = planner.AddLevel(copy);
    plan_seconds += SecondsSince(t0);
    return emit(std::move(batch));
  };

  const Grid coverage_grid = CoverageGrid(boundary.bounds(), r, s, options.coverage_resolution,
                                          options.max_coverage_nodes);
  if (coverage_grid.width < 2 || coverage_grid.height < 2) {
    return absl::InvalidArgumentError("no coverage grid can be made for this pocket");
  }
  PocketField field(boundary, coverage_grid);
  bool field_solved = false;
  double coverage_seconds = 0.0;
  auto solve_field = [&]() -> absl::Status {
    if (field_solved) return absl::OkStatus();
    const Clock::time_point t0 = Clock::now();
    if (!field.Solve(stop)) return absl::CancelledError("stopped while solving the coverage field");
    coverage_seconds += SecondsSince(t0);
    field_solved = true;
    return absl::OkStatus();
  };

  if (options.adapt_stepover) {
    if (absl::Status st = solve_field(); !st.ok()) return st;
    absl::Status st =
        AdaptiveLevels(boundary, toolpath_options, wall, grid, field, on_level, stop, &summary);
    if (!st.ok()) {
      if (pass_sink_stopped) return absl::CancelledError("stopped by the pass sink");
      return st;
    }
    summary.toolpath.level_count = static_cast<uint32_t>(summary.offsets.size());
  } else {
    ToolpathOptions rough = toolpath_options;
    rough.tool_radius = wall;
    absl::StatusOr<ToolpathSummary> result =
        GenerateToolpath(boundary, rough, grid, on_level, stop);
    if (!result.ok()) {
      if (pass_sink_stopped) return absl::CancelledError("stopped by the pass sink");
      return result.status();
    }
    summary.toolpath = std::move(*result);
  }
  if (summary.offsets.empty() && options.adapt_stepover) {
    summary.warnings.push_back(absl::StrCat("no roughing level: the tool with its stock (", wall,
                                            ") does not fit in the pocket"));
  }
  for (size_t k = 1; k < summary.offsets.size(); ++k) {
    summary.stepovers.push_back(summary.offsets[k] - summary.offsets[k - 1]);
  }

  Clock::time_point t0 = Clock::now();
  std::vector<MachiningPass> tail = planner.EndRoughing();
  plan_seconds += SecondsSince(t0);

  OffsetLevel finish_level;
  if (options.finish_pass) {
    absl::StatusOr<OffsetLevel> level =
        SingleLevel(boundary, toolpath_options, r, grid, stop, &summary.toolpath);
    if (!level.ok()) return level.status();
    finish_level = std::move(*level);
    if (finish_level.contours.empty()) {
      summary.warnings.push_back("finish_pass: the tool does not fit in the pocket");
    }
  }
  std::vector<Feature> finish_features;
  for (const Contour& c : finish_level.contours) {
    AppendPathFeatures(c.points, c.segments, true, &finish_features);
  }
  auto all_features = [&]() {
    std::vector<Feature> f(planner.cut_features().begin(), planner.cut_features().end());
    f.insert(f.end(), finish_features.begin(), finish_features.end());
    return f;
  };

  if (absl::Status st = solve_field(); !st.ok()) return st;
  CoverageOptions coverage_options;
  coverage_options.tool_radius = r;
  coverage_options.reach_offset = options.finish_pass && !finish_level.contours.empty() ? r : wall;
  coverage_options.tolerance = tol;
  t0 = Clock::now();
  absl::StatusOr<CoverageReport> coverage =
      ComputeCoverage(field, all_features(), coverage_options, stop);
  coverage_seconds += SecondsSince(t0);
  if (!coverage.ok()) return coverage.status();

  if (options.clear_residuals) {
    for (int round = 0; round < kMaxClearingRounds && !coverage->regions.empty(); ++round) {
      t0 = Clock::now();
      const std::vector<std::vector<Vec2>> paths = ResidualPaths(*coverage, planner, r + tol, wall);
      std::vector<MachiningPass> passes = planner.AddResidualPaths(paths, round);
      plan_seconds += SecondsSince(t0);
      for (MachiningPass& p : passes) tail.push_back(std::move(p));
      ++summary.clearing_rounds;
      t0 = Clock::now();
      coverage = ComputeCoverage(field, all_features(), coverage_options, stop);
      coverage_seconds += SecondsSince(t0);
      if (!coverage.ok()) return coverage.status();
    }
    if (!coverage->regions.empty()) {
      summary.warnings.push_back(absl::StrCat(
          "clear_residuals: ", coverage->regions.size(), " residual region(s) of total area ",
          coverage->residual_area, " remain after ", kMaxClearingRounds, " rounds"));
    }
  }
  if (options.finish_pass) {
    t0 = Clock::now();
    std::vector<MachiningPass> passes = planner.AddFinish(finish_level);
    plan_seconds += SecondsSince(t0);
    for (MachiningPass& p : passes) tail.push_back(std::move(p));
  }
  if (!emit(std::move(tail))) return absl::CancelledError("stopped by the pass sink");

  summary.coverage = std::move(*coverage);
  summary.coverage_seconds = coverage_seconds;
  summary.plan_seconds = plan_seconds;
  planner.Summarize(&summary);
  if (meter) meter->Finish(&summary.engagement, &summary.warnings);
  for (const std::string& w : summary.toolpath.warnings) summary.warnings.push_back(w);
  return summary;
}

}  // namespace pocketing
