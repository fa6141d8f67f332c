// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/server/server_test_util.h"

#include <gtest/gtest.h>

#include <numbers>
#include <thread>
#include <utility>
#include <variant>

namespace pocketing::server::testing {
namespace {

using Clock = std::chrono::steady_clock;

void SetPoint(v1::Point* p, double x, double y) {
  p->set_x(x);
  p->set_y(y);
}

}  // namespace

v1::Loop RectangleProto(double x0, double y0, double x1, double y1) {
  v1::Loop loop;
  const double p[4][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int k = 0; k < 4; ++k) {
    v1::Line* line = loop.add_segments()->mutable_line();
    SetPoint(line->mutable_start(), p[k][0], p[k][1]);
    SetPoint(line->mutable_end(), p[(k + 1) % 4][0], p[(k + 1) % 4][1]);
  }
  return loop;
}

v1::Loop CircleProto(double cx, double cy, double radius) {
  v1::Loop loop;
  v1::Arc* arc = loop.add_segments()->mutable_arc();
  SetPoint(arc->mutable_center(), cx, cy);
  arc->set_radius(radius);
  arc->set_start_angle(0.0);
  arc->set_sweep_angle(2.0 * std::numbers::pi);
  return loop;
}

v1::GenerateToolpathRequest RectangleRequest(double w, double ht, double r, double s, double h,
                                             v1::Scheme scheme) {
  v1::GenerateToolpathRequest request;
  *request.mutable_pocket()->mutable_boundary() = RectangleProto(0, 0, w, ht);
  request.set_tool_radius(r);
  request.set_stepover(s);
  request.set_grid_resolution(h);
  request.set_scheme(scheme);
  return request;
}

CoreRun RunCore(const Pocket& pocket, const ToolpathOptions& options, uint64_t max_grid_nodes) {
  CoreRun run;
  const std::vector<PocketDefect> defects = CheckPocket(pocket, options.tolerance);
  EXPECT_TRUE(defects.empty()) << (defects.empty() ? "" : defects.front().message);
  const Boundary boundary = Boundary::Build(pocket, options.tolerance);
  run.grid = PlanGrid(boundary.bounds(), options, max_grid_nodes);
  absl::StatusOr<ToolpathSummary> summary =
      GenerateToolpath(boundary, options, run.grid, [&run](OffsetLevel&& level) {
        run.levels.push_back(std::move(level));
        return true;
      });
  EXPECT_TRUE(summary.ok()) << summary.status();
  if (summary.ok()) run.summary = *summary;
  return run;
}

void ExpectLevelEqual(const v1::OffsetLevel& got, const OffsetLevel& want) {
  EXPECT_EQ(got.index(), want.index);
  EXPECT_EQ(got.offset(), want.offset);
  EXPECT_EQ(got.topology_unresolved(), want.topology_unresolved);
  EXPECT_EQ(got.topology_note(), want.topology_note);
  ASSERT_EQ(got.contours_size(), static_cast<int>(want.contours.size()));
  for (int c = 0; c < got.contours_size(); ++c) {
    const v1::Contour& gc = got.contours(c);
    const Contour& wc = want.contours[c];
    EXPECT_EQ(gc.parent(), wc.parent) << "contour " << c;
    EXPECT_EQ(gc.is_hole(), wc.is_hole) << "contour " << c;
    EXPECT_EQ(gc.segments_size(), static_cast<int>(wc.segments.size())) << "contour " << c;
    ASSERT_EQ(gc.points_size(), static_cast<int>(wc.points.size())) << "contour " << c;
    int mismatches = 0;
    for (int i = 0; i < gc.points_size(); ++i) {
      if (gc.points(i).x() != wc.points[i].x || gc.points(i).y() != wc.points[i].y) ++mismatches;
    }
    EXPECT_EQ(mismatches, 0) << "contour " << c << " of level " << want.index;
  }
}

ServerOptions TestServerOptions(uint32_t workers, uint32_t queue) {
  ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = workers;
  options.queue_capacity = queue;
  options.limits.max_grid_nodes = uint64_t{1} << 22;
  options.stall_timeout = std::chrono::milliseconds(20000);
  return options;
}

std::unique_ptr<PocketingServer> StartTestServer(const ServerOptions& options) {
  absl::StatusOr<std::unique_ptr<PocketingServer>> server = PocketingServer::Start(options);
  EXPECT_TRUE(server.ok()) << server.status();
  if (!server.ok()) return nullptr;
  EXPECT_GT((*server)->port(), 0);
  return *std::move(server);
}

std::shared_ptr<grpc::Channel> SlowReaderChannel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 16 * 1024);
  args.SetMaxReceiveMessageSize(-1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

std::shared_ptr<grpc::Channel> Channel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

StreamResult RunStream(v1::PocketingService::Stub& stub, const v1::GenerateToolpathRequest& request,
                       std::chrono::milliseconds deadline_after) {
  StreamResult result;
  grpc::ClientContext context;
  if (deadline_after.count() > 0) {
    context.set_deadline(std::chrono::system_clock::now() + deadline_after);
  }
  const Clock::time_point start = Clock::now();
  std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader =
      stub.GenerateToolpath(&context, request);
  v1::GenerateToolpathResponse event;
  while (reader->Read(&event)) {
    if (event.has_level() && result.first_level_seconds < 0) {
      result.first_level_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    }
    result.events.push_back(std::move(event));
    event.Clear();
  }
  result.status = reader->Finish();
  result.total_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

OpenStream::OpenStream(v1::PocketingService::Stub& stub, const v1::GenerateToolpathRequest& request,
                       std::chrono::milliseconds deadline_after) {
  if (deadline_after.count() > 0) {
    context_.set_deadline(std::chrono::system_clock::now() + deadline_after);
  }
  reader_ = stub.GenerateToolpath(&context_, request);
}

StreamResult OpenStream::ReadAll() {
  StreamResult result;
  const Clock::time_point start = Clock::now();
  v1::GenerateToolpathResponse event;
  while (reader_->Read(&event)) {
    result.events.push_back(std::move(event));
    event.Clear();
  }
  result.status = reader_->Finish();
  result.total_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

bool WaitUntil(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const Clock::time_point give_up = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void ExpectStreamMatchesCore(const StreamResult& stream, const CoreRun& core,
                             const std::string& label) {
  ASSERT_TRUE(stream.status.ok()) << stream.status.error_message();
  ASSERT_EQ(stream.events.size(), core.levels.size() + 2);
  const v1::GenerateToolpathResponse& first = stream.events.front();
  ASSERT_TRUE(first.has_accepted());
  EXPECT_FALSE(first.accepted().job_id().empty());
  EXPECT_EQ(first.accepted().grid_width(), core.grid.width);
  EXPECT_EQ(first.accepted().grid_height(), core.grid.height);
  EXPECT_EQ(first.accepted().grid_resolution(), core.grid.h);
  EXPECT_EQ(first.accepted().grid_origin().x(), core.grid.origin.x);
  EXPECT_EQ(first.accepted().grid_origin().y(), core.grid.origin.y);
  for (size_t k = 0; k < core.levels.size(); ++k) {
    const v1::GenerateToolpathResponse& e = stream.events[k + 1];
    ASSERT_TRUE(e.has_level()) << "event " << k + 1;
    ExpectLevelEqual(e.level(), core.levels[k]);
  }
  const v1::GenerateToolpathResponse& last = stream.events.back();
  ASSERT_TRUE(last.has_summary());
  EXPECT_EQ(last.summary().level_count(), core.levels.size());
  EXPECT_EQ(last.summary().grid_nodes(), core.grid.node_count());
  EXPECT_EQ(last.summary().marched_nodes(), core.summary.marched_nodes);
  EXPECT_EQ(last.summary().initialized_nodes(), core.summary.initialized_nodes);
  EXPECT_EQ(last.summary().max_distance(), core.summary.max_distance);
  EXPECT_EQ(last.summary().label(), label);
  EXPECT_EQ(last.summary().job_id(), first.accepted().job_id());
}

}  // namespace pocketing::server::testing
