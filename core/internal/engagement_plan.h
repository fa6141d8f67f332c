// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// engagement_plan.h: the engagement meter of a machining plan (machining.h,
// "Engagement"; the model and its bound in docs/design/engagement.md).
// Internal to core.

#ifndef POCKETING_CORE_INTERNAL_ENGAGEMENT_PLAN_H_
#define POCKETING_CORE_INTERNAL_ENGAGEMENT_PLAN_H_

#include <functional>
#include <string>
#include <vector>

#include "core/internal/material_model.h"
#include "core/machining.h"

namespace pocketing {

// Tool is the tool cutting into a model: the moves it makes stay recent
// (decided exactly by Engagement) until it is kRecentLag·sqrt(R·c) past
// them, and are then removed from the raster (material_model.h).
class Tool {
 public:
  Tool(MaterialModel& model, double tool_radius);

  // Engagement at `center` moving in unit direction `direction`.
  double Engagement(Vec2 center, Vec2 direction) const {
    return model_.Engagement(center, direction, recent_);
  }
  // Move cuts from a to b.
  void Move(Vec2 a, Vec2 b);
  // Flush removes every recent move from the raster (the tool lifts).
  void Flush();
  // Cut cuts along `points` (closed: back to points[0]), measuring every
  // `step` and at every vertex (in the new direction) before moving on:
  // on_sample(move, engagement, length it stands for; 0 at a vertex).
  void Cut(const std::vector<Vec2>& points, bool closed, double step,
           const std::function<void(size_t, double, double)>& on_sample);

 private:
  MaterialModel& model_;
  double lag_;
  std::vector<SweptSegment> recent_;
  double recent_length_ = 0.0;
};

// EngagementMeter cuts a plan's passes into a material model in cut order
// and measures the engagement along them (machining.h, "Engagement").
class EngagementMeter {
 public:
  // EngagementMeter models `boundary` for a tool of `tool_radius` at the
  // options' engagement resolution, against the options' engagement_limit.
  EngagementMeter(const Boundary& boundary, const MachiningOptions& options, double tool_radius);

  // Measure cuts `passes` (the next ones in cut order) and fills each pass's
  // engagement, engagement_stats and link_engagement.
  void Measure(std::vector<MachiningPass>& passes);

  // Finish fills `report` with the job's figures and appends a warning per
  // pass over the limit (at most 8, then a count).
  void Finish(EngagementReport* report, std::vector<std::string>* warnings) const;

 private:
  // Walk cuts the polyline `points` (closed: back to points[0]) and returns
  // the engagement per move; each sample's (engagement, length) goes to
  // `samples`.
  std::vector<double> Walk(const std::vector<Vec2>& points, bool closed,
                           std::vector<std::pair<double, double>>* samples);

  MaterialModel model_;
  Tool tool_;
  double tool_radius_;
  double limit_;
  double step_;
  // samples_: (engagement, length) over every pass's moves.
  std::vector<std::pair<double, double>> samples_;
  double link_max_ = 0.0;
  uint32_t passes_over_limit_ = 0;
  std::vector<std::string> over_notes_;
  double seconds_ = 0.0;
};

// Stats returns the length-weighted statistics of (value, length) samples
// against `limit` (0: none). Sorts `samples`.
EngagementStats Stats(std::vector<std::pair<double, double>>& samples, double limit);

}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_ENGAGEMENT_PLAN_H_
