// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "core/internal/engagement_plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

double Degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

// kStepsPerRadius: engagement is sampled every R / kStepsPerRadius of path
// (and at every vertex, in the new direction).
constexpr double kStepsPerRadius = 20.0;

// kMoveLength: measured passes have no move longer than kMoveLength·R (their
// points are densified), so that each move's engagement is local.
constexpr double kMoveLength = 0.25;

}  // namespace

Tool::Tool(MaterialModel& model, double tool_radius)
    : model_(model), lag_(kRecentLag * std::sqrt(tool_radius * model.cell())) {}

void Tool::Move(Vec2 a, Vec2 b) {
  recent_.push_back({a, b});
  recent_length_ += std::sqrt(SquaredNorm(b - a));
  size_t drop = 0;
  while (drop + 1 < recent_.size()) {
    const double len = std::sqrt(SquaredNorm(recent_[drop].b - recent_[drop].a));
    if (recent_length_ - len < lag_) break;
    model_.RemoveSegment(recent_[drop].a, recent_[drop].b);
    recent_length_ -= len;
    ++drop;
  }
  if (drop > 0) recent_.erase(recent_.begin(), recent_.begin() + static_cast<ptrdiff_t>(drop));
}

void Tool::Flush() {
  for (const SweptSegment& s : recent_) model_.RemoveSegment(s.a, s.b);
  recent_.clear();
  recent_length_ = 0.0;
}

void Tool::Cut(const std::vector<Vec2>& points, bool closed, double step,
               const std::function<void(size_t, double, double)>& on_sample) {
  const size_t n = points.size();
  if (n == 0) return;
  const size_t moves = closed ? n : n - 1;
  for (size_t i = 0; i < moves; ++i) {
    const Vec2 a = points[i], b = points[(i + 1) % n];
    const Vec2 d = b - a;
    const double len = std::sqrt(SquaredNorm(d));
    if (!(len > 0.0)) continue;
    const Vec2 t{d.x / len, d.y / len};
    if (on_sample) on_sample(i, Engagement(a, t), 0.0);
    const int k = std::max(1, static_cast<int>(std::ceil(len / step)));
    Vec2 prev = a;
    for (int j = 1; j <= k; ++j) {
      const double f = static_cast<double>(j) / k;
      const Vec2 q{a.x + f * d.x, a.y + f * d.y};
      if (on_sample) on_sample(i, Engagement(q, t), len / k);
      Move(prev, q);
      prev = q;
    }
  }
}

// Densify splits every move of `points` (closed: with the closing move)
// longer than `longest` into equal pieces no longer than it: the same path,
// with more vertices, so that per-move engagement says where along a long
// line the load is.
void Densify(std::vector<Vec2>* points, bool closed, double longest) {
  const size_t n = points->size();
  if (n < 2) return;
  std::vector<Vec2> out;
  out.reserve(n);
  const size_t moves = closed ? n : n - 1;
  for (size_t i = 0; i < moves; ++i) {
    const Vec2 a = (*points)[i], b = (*points)[(i + 1) % n];
    out.push_back(a);
    const int k = static_cast<int>(std::ceil(std::sqrt(SquaredNorm(b - a)) / longest));
    for (int j = 1; j < k; ++j) out.push_back(a + (b - a) * (static_cast<double>(j) / k));
  }
  if (!closed) out.push_back(points->back());
  *points = std::move(out);
}

// RemoveAlong removes the tool's sweep along the first `length` of the path
// (a ramp entry's material; exempt from measurement).
void RemoveAlong(Tool& tool, const std::vector<Vec2>& points, bool closed, double length) {
  const size_t n = points.size();
  if (n == 0) return;
  const size_t moves = closed ? n : n - 1;
  double left = length;
  for (size_t i = 0; i < moves && left > 0.0; ++i) {
    const Vec2 a = points[i], b = points[(i + 1) % n];
    const double len = std::sqrt(SquaredNorm(b - a));
    if (len <= left) {
      tool.Move(a, b);
      left -= len;
    } else {
      tool.Move(a, a + (b - a) * (left / len));
      left = 0.0;
    }
  }
  tool.Flush();
}

EngagementStats Stats(std::vector<std::pair<double, double>>& samples, double limit) {
  EngagementStats s;
  double total = 0.0;
  for (const auto& [v, w] : samples) {
    s.max = std::max(s.max, v);
    total += w;
    if (v > kSlotEngagement) s.slot_fraction += w;
    if (limit > 0.0 && v < 0.5 * limit) s.light_fraction += w;
    if (limit > 0.0 && v >= 0.6 * limit) s.loaded_fraction += w;
  }
  s.cutting_length = total;
  if (!(total > 0.0)) return s;
  s.slot_fraction /= total;
  s.light_fraction /= total;
  s.loaded_fraction /= total;
  std::sort(samples.begin(), samples.end());
  // The q-quantile is the smallest value whose cumulative length reaches q.
  const double qs[3] = {0.05, 0.5, 0.95};
  double* out[3] = {&s.p5, &s.p50, &s.p95};
  double cum = 0.0;
  int next = 0;
  for (const auto& [v, w] : samples) {
    cum += w;
    while (next < 3 && cum >= qs[next] * total) *out[next++] = v;
    if (next == 3) break;
  }
  while (next < 3) *out[next++] = samples.back().first;
  return s;
}

EngagementMeter::EngagementMeter(const Boundary& boundary, const MachiningOptions& options,
                                 double tool_radius)
    : model_(
          boundary, tool_radius,
          options.engagement_resolution > 0.0 ? options.engagement_resolution : tool_radius / 40.0,
          options.max_engagement_cells),
      tool_(model_, tool_radius),
      tool_radius_(tool_radius),
      limit_(options.engagement_limit),
      step_(tool_radius / kStepsPerRadius) {}

std::vector<double> EngagementMeter::Walk(const std::vector<Vec2>& points, bool closed,
                                          std::vector<std::pair<double, double>>* samples) {
  const size_t moves = points.empty() ? 0 : (closed ? points.size() : points.size() - 1);
  std::vector<double> per_move(moves, 0.0);
  tool_.Cut(points, closed, step_, [&](size_t move, double e, double len) {
    per_move[move] = std::max(per_move[move], e);
    samples->emplace_back(e, len);
  });
  return per_move;
}

void EngagementMeter::Measure(std::vector<MachiningPass>& passes) {
  const Clock::time_point t0 = Clock::now();
  const double bound = model_.ErrorBound(limit_ > 0.0 ? limit_ : 0.5 * std::numbers::pi);
  for (MachiningPass& pass : passes) {
    pass.link_engagement = 0.0;
    if (pass.link.kind == LinkKind::kRetract) tool_.Flush();
    if (pass.link.kind == LinkKind::kStayDown && SquaredNorm(pass.link.to - pass.link.from) > 0.0) {
      std::vector<std::pair<double, double>> link_samples;
      Walk({pass.link.from, pass.link.to}, false, &link_samples);
      for (const auto& [e, w] : link_samples)
        pass.link_engagement = std::max(pass.link_engagement, e);
      link_max_ = std::max(link_max_, pass.link_engagement);
    }
    switch (pass.entry.kind) {
      case EntryKind::kHelix:
        tool_.Flush();
        model_.RemoveDisk(pass.entry.center, tool_radius_ + pass.entry.radius);
        break;
      case EntryKind::kPlunge:
        tool_.Flush();
        model_.RemoveDisk(pass.start(), tool_radius_);
        break;
      case EntryKind::kRamp:
        // A ramp of no fixed length is the writer's choice: only its plunge
        // point is known, so only that is removed (the measurement is then
        // conservative).
        tool_.Flush();
        model_.RemoveDisk(pass.start(), tool_radius_);
        RemoveAlong(tool_, pass.points, pass.closed, pass.entry.ramp_length);
        break;
      case EntryKind::kNone:
        break;
    }
    Densify(&pass.points, pass.closed, kMoveLength * tool_radius_);
    std::vector<std::pair<double, double>> samples;
    pass.engagement = Walk(pass.points, pass.closed, &samples);
    // Where the worst move is, for a warning.
    size_t worst_move = 0;
    for (size_t i = 0; i < pass.engagement.size(); ++i) {
      if (pass.engagement[i] > pass.engagement[worst_move]) worst_move = i;
    }
    samples_.insert(samples_.end(), samples.begin(), samples.end());
    pass.engagement_stats = Stats(samples, limit_);
    const double worst = std::max(pass.engagement_stats.max, pass.link_engagement);
    if (limit_ > 0.0 && worst > limit_ + bound) {
      ++passes_over_limit_;
      if (over_notes_.size() < 8) {
        const bool on_link = pass.link_engagement > pass.engagement_stats.max;
        const Vec2 at = on_link
                            ? pass.link.from
                            : (pass.engagement.empty() ? pass.start() : pass.points[worst_move]);
        over_notes_.push_back(absl::StrFormat(
            "engagement_limit: a %s pass at offset %g meets %.1f degrees %s near (%g, %g), above "
            "the limit of %.1f degrees",
            pass.kind == PassKind::kRoughing   ? "roughing"
            : pass.kind == PassKind::kResidual ? "residual"
                                               : "finish",
            pass.offset, Degrees(worst), on_link ? "on its stay-down link" : "", at.x, at.y,
            Degrees(limit_)));
      }
    }
  }
  seconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void EngagementMeter::Finish(EngagementReport* report, std::vector<std::string>* warnings) const {
  std::vector<std::pair<double, double>> samples = samples_;
  report->measured = true;
  report->limit = limit_;
  report->job = Stats(samples, limit_);
  report->link_max = link_max_;
  report->passes_over_limit = passes_over_limit_;
  report->resolution = model_.cell();
  report->error_bound = model_.ErrorBound(limit_ > 0.0 ? limit_ : 0.5 * std::numbers::pi);
  report->model_seconds = seconds_;
  for (const std::string& note : over_notes_) warnings->push_back(note);
  if (passes_over_limit_ > over_notes_.size()) {
    warnings->push_back(absl::StrCat("engagement_limit: ", passes_over_limit_ - over_notes_.size(),
                                     " more pass(es) above the limit"));
  }
}

}  // namespace pocketing
