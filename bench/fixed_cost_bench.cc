// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fixed_cost_bench: the fixed cost of a tiny job in process, itemised
// (issue 27). The job is a 10 x 10 square, R = S = 3 (one level), exact
// scheme, server-chosen h (0.75: 19 x 19 nodes). It runs --repeats times in
// one process after --warmup jobs, and prints one JSON object with the
// minimum and median of each item, in seconds:
//
//   first_job  the first job of the process (`job` below, cold: its heap,
//              code and data touched for the first time);
//   job        Boundary::Build + PlanGrid + GenerateToolpath (what a caller
//              of core pays), and its parts: boundary, plan, initialize,
//              march, contour (of which certify), and rest (the job's own
//              set-up and tear-down: the marcher's arrays, the builder,
//              the summary);
//   run_job    the same job through server::RunJob from a proto request to
//              the last proto event (what pocketd's worker and `pocket
//              generate` run): adds validation, conversion and events;
//   parts      the set-up paths a small job may or may not take, alone:
//              marcher (a FastMarcher of the job's grid made and freed),
//              mappings (its three per-node arrays as mappings of their
//              own, made, touched and unmapped: what they cost before
//              small arrays came from the heap), thread (a thread started
//              and joined:
//              what a level thread costs), job_memory (a huge-page arena's
//              first allocation and release).
//
// Usage: fixed_cost_bench [--repeats N] [--warmup N] [--side S]
//   --side  the square's side (default 10).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/fast_marcher.h"
#include "core/internal/job_memory.h"
#include "core/internal/node_array.h"
#include "core/toolpath.h"
#include "server/job_runner.h"
#include "tests/testing/fixtures.h"

namespace pocketing {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Series collects one item's times.
struct Series {
  explicit Series(std::string n) : name(std::move(n)) {}
  std::string name;
  std::vector<double> v;
  double Min() const { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }
  double Median() const {
    if (v.empty()) return 0.0;
    std::vector<double> s = v;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    return s[s.size() / 2];
  }
};

v1::GenerateToolpathRequest SquareRequest(double side) {
  v1::GenerateToolpathRequest r;
  r.set_label("square");
  r.set_tool_radius(3.0);
  r.set_stepover(3.0);
  r.set_grid_resolution(0.0);
  r.set_scheme(v1::SCHEME_EXACT);
  r.set_tolerance(1e-3);
  const double x[4] = {0, side, side, 0}, y[4] = {0, 0, side, side};
  for (int k = 0; k < 4; ++k) {
    v1::Line* line = r.mutable_pocket()->mutable_boundary()->add_segments()->mutable_line();
    line->mutable_start()->set_x(x[k]);
    line->mutable_start()->set_y(y[k]);
    line->mutable_end()->set_x(x[(k + 1) % 4]);
    line->mutable_end()->set_y(y[(k + 1) % 4]);
  }
  return r;
}

int Usage() {
  std::fprintf(stderr, "usage: fixed_cost_bench [--repeats N] [--warmup N] [--side S]\n");
  return 2;
}

int Main(int argc, char** argv) {
  long repeats = 200, warmup = 20;
  double side = 10.0;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--repeats") && has_value) {
      repeats = std::atol(argv[++i]);
    } else if (!std::strcmp(argv[i], "--warmup") && has_value) {
      warmup = std::atol(argv[++i]);
    } else if (!std::strcmp(argv[i], "--side") && has_value) {
      side = std::atof(argv[++i]);
    } else {
      return Usage();
    }
  }
  if (repeats < 1 || repeats > 1000000 || warmup < 0 || warmup > 1000000 || !(side >= 7.0) ||
      !(side <= 1000.0)) {
    return Usage();
  }
  Pocket pocket;
  pocket.boundary = testing::RectangleLoop(0, 0, side, side);
  ToolpathOptions o;
  o.tool_radius = 3.0;
  o.stepover = 3.0;
  o.scheme = Scheme::kExact;
  const v1::GenerateToolpathRequest request = SquareRequest(side);
  const server::JobLimits limits;

  Series job{"job"}, boundary{"boundary"}, plan{"plan"}, init{"initialize"}, march{"march"},
      contour{"contour"}, certify{"certify"}, rest{"rest"}, run_job{"run_job"},
      marcher_part{"marcher"}, fresh{"mappings"}, thread{"thread"}, arena{"job_memory"};
  uint64_t nodes = 0;
  uint32_t levels = 0;
  uint64_t vertices = 0;
  double first_job = 0.0;
  for (long r = 0; r < warmup + repeats; ++r) {
    const bool keep = r >= warmup;
    uint64_t job_vertices = 0;
    const Clock::time_point t0 = Clock::now();
    const Boundary b = Boundary::Build(pocket, o.tolerance);
    const double t_boundary = Since(t0);
    const Clock::time_point t1 = Clock::now();
    const Grid grid = PlanGrid(b.bounds(), o, uint64_t{1} << 24);
    const double t_plan = Since(t1);
    const Clock::time_point t2 = Clock::now();
    const auto summary = GenerateToolpath(b, o, grid, [&](OffsetLevel&& level) {
      for (const Contour& c : level.contours) job_vertices += c.points.size();
      return true;
    });
    const double t_generate = Since(t2);
    const double t_job = Since(t0);
    if (!summary.ok()) {
      std::fprintf(stderr, "fixed_cost_bench: %s\n", summary.status().ToString().c_str());
      return 1;
    }

    const Clock::time_point t3 = Clock::now();
    uint64_t events = 0;
    const grpc::Status s = server::RunJob(request, limits, "bench", [&](auto&&) {
      ++events;
      return true;
    });
    const double t_run_job = Since(t3);
    if (!s.ok()) {
      std::fprintf(stderr, "fixed_cost_bench: RunJob: %s\n", s.error_message().c_str());
      return 1;
    }

    const Clock::time_point t4 = Clock::now();
    { FastMarcher m(grid, Scheme::kExact, b.features()); }
    const double t_marcher = Since(t4);
    const Clock::time_point t5 = Clock::now();
    {
      // What the job's three arrays cost as mappings of their own (what
      // NodeArray does from kHeapArrayBytes up): map, touch, unmap.
      const size_t n = NodeLayout::Grouped(grid).slot_count();
      for (size_t bytes : {n * sizeof(double), n, n * sizeof(uint32_t)}) {
        char* p = static_cast<char*>(internal::MapZeroed(bytes));
        for (size_t k = 0; k < bytes; k += 4096) p[k] = 1;
        internal::Unmap(p, bytes);
      }
    }
    const double t_fresh = Since(t5);
    const Clock::time_point t6 = Clock::now();
    {
      std::thread th([] {});
      th.join();
    }
    const double t_thread = Since(t6);
    const Clock::time_point t7 = Clock::now();
    {
      internal::JobMemory memory;
      void* p = memory.resource()->allocate(4096);
      static_cast<char*>(p)[0] = 1;
    }
    const double t_arena = Since(t7);

    if (r == 0) first_job = t_job;
    if (!keep) continue;
    nodes = grid.node_count();
    levels = summary->level_count;
    vertices = job_vertices;
    job.v.push_back(t_job);
    boundary.v.push_back(t_boundary);
    plan.v.push_back(t_plan);
    init.v.push_back(summary->initialize_seconds);
    march.v.push_back(summary->march_seconds);
    contour.v.push_back(summary->contour_seconds);
    certify.v.push_back(summary->certify_seconds);
    rest.v.push_back(t_generate - summary->initialize_seconds - summary->march_seconds -
                     summary->contour_seconds);
    run_job.v.push_back(t_run_job);
    marcher_part.v.push_back(t_marcher);
    fresh.v.push_back(t_fresh);
    thread.v.push_back(t_thread);
    arena.v.push_back(t_arena);
    if (events < 3) {
      std::fprintf(stderr, "fixed_cost_bench: RunJob sent %llu events\n",
                   static_cast<unsigned long long>(events));
      return 1;
    }
  }
  std::printf(
      "{\"program\":\"fixed_cost_bench\",\"side\":%g,\"nodes\":%llu,\"levels\":%u,"
      "\"vertices\":%llu,\"repeats\":%ld,\"warmup\":%ld,\"first_job_seconds\":%.4g",
      side, static_cast<unsigned long long>(nodes), levels,
      static_cast<unsigned long long>(vertices), repeats, warmup, first_job);
  for (const Series* s : {&job, &boundary, &plan, &init, &march, &contour, &certify, &rest,
                          &run_job, &marcher_part, &fresh, &thread, &arena}) {
    std::printf(",\"%s_seconds\":%.4g,\"%s_median_seconds\":%.4g", s->name.c_str(), s->Min(),
                s->name.c_str(), s->Median());
  }
  std::printf("}\n");
  return 0;
}

}  // namespace
}  // namespace pocketing

int main(int argc, char** argv) { return pocketing::Main(argc, argv); }
