// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd in process on 127.0.0.1:0, driven through the generated stub.
//
// Several tests need a job that stays running until the test lets it go. They
// use a client that stops reading (SlowReaderChannel keeps its receive window
// small): the job's levels are large, so the worker soon has
// max_unsent_levels events waiting and blocks, which
// SlowClientBlocksTheWorker checks.

#include "server/pocketing_service.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/generic/generic_stub.h"
#include "server/internal/fault_injection.h"
#include "server/job_runner.h"
#include "server/rpc_status.h"
#include "tests/server/server_test_util.h"
#include "tests/testing/fixtures.h"

namespace pocketing::server {
namespace {

using std::chrono::milliseconds;
using testing::CircleProto;
using testing::OpenStream;
using testing::RectangleProto;
using testing::RectangleRequest;
using testing::StreamResult;
using testing::WaitUntil;

constexpr milliseconds kWait(15000);  // bound of every wait for the server

ToolpathOptions Options(Scheme scheme, double r, double s, double h) {
  ToolpathOptions o;
  o.scheme = scheme;
  o.tool_radius = r;
  o.stepover = s;
  o.grid_resolution = h;
  return o;
}

// BlockingRequest is a job with ~19 levels of ~5000 points each: far more
// than a non-reading client's window and the server's unsent-level bound.
v1::GenerateToolpathRequest BlockingRequest() { return RectangleRequest(100, 20, 0.5, 0.5, 0.05); }

class ServiceTest : public ::testing::Test {
 protected:
  void Start(const ServerOptions& options) {
    server_ = testing::StartTestServer(options);
    ASSERT_NE(server_, nullptr);
    stub_ = v1::PocketingService::NewStub(testing::Channel(server_->address()));
    slow_stub_ = v1::PocketingService::NewStub(testing::SlowReaderChannel(server_->address()));
  }

  const ServiceStats Stats() const { return server_->service().stats(); }

  // WaitIdle waits until no job runs or waits.
  bool WaitIdle() {
    return WaitUntil(
        [this] { return server_->pool().running() == 0 && server_->pool().waiting() == 0; }, kWait);
  }

  // StartBlockingJob opens a blocking job on the slow channel, reads its
  // accepted event and waits until it runs.
  std::unique_ptr<OpenStream> StartBlockingJob(uint32_t running_after) {
    auto stream = std::make_unique<OpenStream>(*slow_stub_, BlockingRequest());
    v1::GenerateToolpathResponse event;
    EXPECT_TRUE(stream->Read(&event));
    EXPECT_TRUE(event.has_accepted());
    EXPECT_TRUE(WaitUntil([&] { return server_->pool().running() == running_after; }, kWait));
    return stream;
  }

  grpc::health::v1::HealthCheckResponse::ServingStatus Health(const std::string& service) {
    auto health = grpc::health::v1::Health::NewStub(testing::Channel(server_->address()));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = health->Check(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.status();
  }

  std::unique_ptr<PocketingServer> server_;
  std::unique_ptr<v1::PocketingService::Stub> stub_;
  std::unique_ptr<v1::PocketingService::Stub> slow_stub_;
};

// --- The stream.

TEST_F(ServiceTest, StreamsAcceptedEveryLevelSummaryEqualToCore) {
  Start(testing::TestServerOptions(2, 4));
  v1::GenerateToolpathRequest request = RectangleRequest(60, 40, 1.5, 2.0, 0.2);
  *request.mutable_pocket()->add_islands() = CircleProto(20, 20, 5);
  *request.mutable_pocket()->add_islands() = RectangleProto(38, 12, 48, 28);
  request.set_label("two islands");
  const StreamResult stream = testing::RunStream(*stub_, request);

  Pocket pocket;
  pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 60, 40);
  pocket.islands.push_back(pocketing::testing::CircleLoop({20, 20}, 5));
  pocket.islands.push_back(pocketing::testing::RectangleLoop(38, 12, 48, 28));
  const testing::CoreRun core =
      testing::RunCore(pocket, Options(Scheme::kMultiStencil, 1.5, 2, 0.2), 1u << 22);
  ASSERT_GE(core.levels.size(), 5u);
  testing::ExpectStreamMatchesCore(stream, core, "two islands");
  for (size_t k = 2; k + 1 < stream.events.size(); ++k) {
    EXPECT_GT(stream.events[k].level().offset(), stream.events[k - 1].level().offset());
  }
  EXPECT_EQ(stream.events.front().accepted().scheme(), v1::SCHEME_MULTI_STENCIL);
  EXPECT_GE(stream.events.back().summary().queue_seconds(), 0.0);
  EXPECT_GE(stream.events.back().summary().total_seconds(),
            stream.events.back().summary().march_seconds());
  EXPECT_EQ(Stats().completed, 1u);
}

// ExpectEmbeddedEqualsRemote runs `request` through RunJob in this process,
// as the client's embedded mode does, and checks that it gives `remote`'s
// events exactly, summaries up to their timings.
void ExpectEmbeddedEqualsRemote(const v1::GenerateToolpathRequest& request,
                                const StreamResult& remote) {
  ASSERT_TRUE(remote.status.ok()) << remote.status.error_message();
  std::vector<v1::GenerateToolpathResponse> embedded;
  JobLimits limits;
  limits.max_grid_nodes = testing::TestServerOptions(1, 1).limits.max_grid_nodes;
  const grpc::Status status = RunJob(request, limits, remote.events.front().accepted().job_id(),
                                     [&embedded](v1::GenerateToolpathResponse&& e) {
                                       embedded.push_back(std::move(e));
                                       return true;
                                     });
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(embedded.size(), remote.events.size());
  for (size_t i = 0; i + 1 < embedded.size(); ++i) {
    EXPECT_EQ(embedded[i].SerializeAsString(), remote.events[i].SerializeAsString()) << i;
  }
  // Summaries differ only in timings.
  v1::JobSummary a = embedded.back().summary(), b = remote.events.back().summary();
  for (v1::JobSummary* s : {&a, &b}) {
    s->clear_queue_seconds();
    s->clear_initialize_seconds();
    s->clear_march_seconds();
    s->clear_contour_seconds();
    s->clear_total_seconds();
    s->clear_certify_seconds();
    if (s->has_machining()) {
      s->mutable_machining()->clear_coverage_seconds();
      s->mutable_machining()->clear_plan_seconds();
    }
  }
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
}

TEST_F(ServiceTest, EmbeddedRunJobGivesTheSameEventsAsTheServer) {
  Start(testing::TestServerOptions(1, 1));
  v1::GenerateToolpathRequest request = RectangleRequest(30, 20, 1.0, 1.0, 0.0, v1::SCHEME_EXACT);
  *request.mutable_pocket()->add_islands() = CircleProto(15, 10, 3);
  ExpectEmbeddedEqualsRemote(request, testing::RunStream(*stub_, request));
}

TEST_F(ServiceTest, GetServerInfoStatesTheLimits) {
  ServerOptions options = testing::TestServerOptions(3, 5);
  options.limits.max_grid_nodes = 123456;
  options.limits.request.max_segments = 777;
  options.max_request_bytes = 1 << 20;
  Start(options);
  grpc::ClientContext context;
  v1::GetServerInfoResponse info;
  ASSERT_TRUE(stub_->GetServerInfo(&context, v1::GetServerInfoRequest(), &info).ok());
  EXPECT_FALSE(info.version().empty());
  ASSERT_EQ(info.schemes_size(), 3);
  EXPECT_EQ(info.schemes(0), v1::SCHEME_AXIS);
  EXPECT_EQ(info.schemes(2), v1::SCHEME_EXACT);
  EXPECT_EQ(info.max_grid_nodes(), 123456u);
  EXPECT_EQ(info.workers(), 3u);
  EXPECT_EQ(info.queue_capacity(), 5u);
  EXPECT_EQ(info.max_request_bytes(), 1u << 20);
  EXPECT_EQ(info.max_segments(), 777u);
  EXPECT_EQ(info.max_label_bytes(), kDefaultMaxLabelBytes);
  EXPECT_EQ(info.default_tolerance(), kDefaultTolerance);
  EXPECT_EQ(info.default_scheme(), v1::SCHEME_EXACT);
  EXPECT_FALSE(info.draining());
  ASSERT_EQ(info.features_size(), 1);
  EXPECT_EQ(info.features(0), "machining");
}

TEST_F(ServiceTest, HealthIsServing) {
  Start(testing::TestServerOptions(1, 1));
  EXPECT_EQ(Health(""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health("pocketing.v1.PocketingService"),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServiceTest, ReflectionListsTheServices) {
  Start(testing::TestServerOptions(1, 1));
  // grpc.reflection.v1alpha.ServerReflectionRequest{list_services: ""} by
  // hand (field 7, length 0): the generated reflection messages live inside
  // libgrpc++_reflection, not in a header.
  grpc::GenericStub stub(testing::Channel(server_->address()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  auto step = [&cq](std::intptr_t expected) {
    void* tag = nullptr;
    bool ok = false;
    return cq.Next(&tag, &ok) && ok && reinterpret_cast<std::intptr_t>(tag) == expected;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(step(1));
  grpc::Slice request_bytes(std::string("\x3a\x00", 2));
  grpc::ByteBuffer request(&request_bytes, 1);
  call->Write(request, reinterpret_cast<void*>(2));
  ASSERT_TRUE(step(2));
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(3));
  ASSERT_TRUE(step(3));
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& slice : slices) bytes.append(slice.begin(), slice.end());
  EXPECT_NE(bytes.find("pocketing.v1.PocketingService"), std::string::npos);
  EXPECT_NE(bytes.find("grpc.health.v1.Health"), std::string::npos);
  context.TryCancel();
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(4));
  void* tag = nullptr;
  bool ok = false;
  ASSERT_TRUE(cq.Next(&tag, &ok));
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
}

// --- Validation: every rule, through gRPC, with its field path.

struct ValidationCase {
  const char* name;
  std::function<void(v1::GenerateToolpathRequest*)> mutate;
  const char* field;
};

constexpr uint32_t kTestMaxSegments = 1000;

// ValidBase is a valid request: a 40 x 30 rectangle with a circular island.
v1::GenerateToolpathRequest ValidBase() {
  v1::GenerateToolpathRequest request = RectangleRequest(40, 30, 1.0, 1.0, 0.5);
  *request.mutable_pocket()->add_islands() = CircleProto(20, 15, 3);
  return request;
}

v1::Nurbs* IslandNurbs(v1::GenerateToolpathRequest* r) {
  // A closed quadratic NURBS circle-ish island: 3 spans, first = last point.
  v1::Loop* island = r->mutable_pocket()->add_islands();
  v1::Nurbs* n = island->add_segments()->mutable_nurbs();
  n->set_degree(2);
  const double pts[7][2] = {{8, 5}, {10, 5}, {10, 7}, {8, 9}, {6, 7}, {6, 5}, {8, 5}};
  for (const auto& p : pts) {
    v1::Point* q = n->add_control_points();
    q->set_x(p[0]);
    q->set_y(p[1]);
  }
  for (double k : {0.0, 0.0, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 1.0}) n->add_knots(k);
  return n;
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

std::vector<ValidationCase> ValidationCases() {
  using R = v1::GenerateToolpathRequest;
  return {
      {"tool_radius_zero", [](R* r) { r->set_tool_radius(0); }, "tool_radius"},
      {"tool_radius_negative", [](R* r) { r->set_tool_radius(-1); }, "tool_radius"},
      {"tool_radius_nan", [](R* r) { r->set_tool_radius(kNaN); }, "tool_radius"},
      {"stepover_zero", [](R* r) { r->set_stepover(0); }, "stepover"},
      {"stepover_negative", [](R* r) { r->set_stepover(-0.5); }, "stepover"},
      {"stepover_beyond_diameter", [](R* r) { r->set_stepover(2.001); }, "stepover"},
      {"stepover_infinite", [](R* r) { r->set_stepover(kInf); }, "stepover"},
      {"grid_resolution_negative", [](R* r) { r->set_grid_resolution(-0.1); }, "grid_resolution"},
      {"grid_resolution_nan", [](R* r) { r->set_grid_resolution(kNaN); }, "grid_resolution"},
      {"scheme_unknown", [](R* r) { r->set_scheme(static_cast<v1::Scheme>(17)); }, "scheme"},
      {"sample_ratio_above_one", [](R* r) { r->set_boundary_sample_ratio(1.01); },
       "boundary_sample_ratio"},
      {"sample_ratio_negative", [](R* r) { r->set_boundary_sample_ratio(-0.5); },
       "boundary_sample_ratio"},
      {"sample_ratio_nan", [](R* r) { r->set_boundary_sample_ratio(kNaN); },
       "boundary_sample_ratio"},
      {"tolerance_negative", [](R* r) { r->set_tolerance(-1e-3); }, "tolerance"},
      {"tolerance_infinite", [](R* r) { r->set_tolerance(kInf); }, "tolerance"},
      {"tolerance_not_below_tool_radius", [](R* r) { r->set_tolerance(1.0); }, "tolerance"},
      {"machining_entry_angle_right_angle",
       [](R* r) { r->mutable_machining()->set_entry_angle(std::numbers::pi / 2); },
       "machining.entry_angle"},
      {"machining_helix_radius_beyond_tool",
       [](R* r) { r->mutable_machining()->set_helix_radius(1.01); }, "machining.helix_radius"},
      {"machining_stock_negative", [](R* r) { r->mutable_machining()->set_stock_to_leave(-1); },
       "machining.stock_to_leave"},
      {"machining_entry_none", [](R* r) { r->mutable_machining()->set_entry(v1::ENTRY_KIND_NONE); },
       "machining.entry"},
      {"label_too_long", [](R* r) { r->set_label(std::string(kDefaultMaxLabelBytes + 1, 'a')); },
       "label"},
      {"pocket_missing", [](R* r) { r->clear_pocket(); }, "pocket"},
      {"too_many_segments",
       [](R* r) {
         v1::Polyline* p = r->mutable_pocket()->add_islands()->add_segments()->mutable_polyline();
         for (uint32_t i = 0; i <= kTestMaxSegments + 1; ++i) {
           v1::Point* q = p->add_points();
           q->set_x(5 + 0.001 * i);
           q->set_y(5);
         }
       },
       "pocket"},
      {"segment_without_curve",
       [](R* r) { r->mutable_pocket()->mutable_boundary()->mutable_segments(2)->Clear(); },
       "pocket.boundary.segments[2]"},
      {"nan_coordinate",
       [](R* r) {
         r->mutable_pocket()
             ->mutable_boundary()
             ->mutable_segments(1)
             ->mutable_line()
             ->mutable_end()
             ->set_x(kNaN);
       },
       "pocket.boundary.segments[1].line.end.x"},
      {"infinite_arc_radius",
       [](R* r) {
         r->mutable_pocket()->mutable_islands(0)->mutable_segments(0)->mutable_arc()->set_radius(
             kInf);
       },
       "pocket.islands[0].segments[0].arc.radius"},
      {"nan_nurbs_knot", [](R* r) { IslandNurbs(r)->set_knots(4, kNaN); },
       "pocket.islands[1].segments[0].nurbs.knots[4]"},
      {"nan_nurbs_weight",
       [](R* r) {
         v1::Nurbs* n = IslandNurbs(r);
         for (int i = 0; i < n->control_points_size(); ++i) n->add_weights(i == 3 ? kNaN : 1.0);
       },
       "pocket.islands[1].segments[0].nurbs.weights[3]"},
      {"polyline_extra_bulges",
       [](R* r) {
         v1::Loop* island = r->mutable_pocket()->add_islands();
         v1::Polyline* p = island->add_segments()->mutable_polyline();
         const double pts[4][2] = {{5, 5}, {8, 5}, {8, 8}, {5, 5}};
         for (const auto& q : pts) {
           v1::Point* point = p->add_points();
           point->set_x(q[0]);
           point->set_y(q[1]);
         }
         for (int i = 0; i < 4; ++i) p->add_bulges(0);
       },
       "pocket.islands[1].segments[0].polyline.bulges"},
      // Geometry (core's CheckPocket).
      {"empty_boundary", [](R* r) { r->mutable_pocket()->mutable_boundary()->clear_segments(); },
       "pocket.boundary"},
      {"open_boundary",
       [](R* r) {
         r->mutable_pocket()
             ->mutable_boundary()
             ->mutable_segments(3)
             ->mutable_line()
             ->mutable_end()
             ->set_y(0.5);
       },
       "pocket.boundary.segments[0]"},
      {"zero_length_line",
       [](R* r) {
         v1::Line* line = r->mutable_pocket()->mutable_boundary()->add_segments()->mutable_line();
         line->mutable_start();
         line->mutable_end();
       },
       "pocket.boundary.segments[4].line.end"},
      {"zero_radius_arc",
       [](R* r) {
         *r->mutable_pocket()->add_islands() = CircleProto(5, 5, 1);
         *r->mutable_pocket()->add_islands() = CircleProto(35, 5, 0);
       },
       "pocket.islands[2].segments[0].arc.radius"},
      {"arc_zero_sweep",
       [](R* r) {
         r->mutable_pocket()
             ->mutable_islands(0)
             ->mutable_segments(0)
             ->mutable_arc()
             ->set_sweep_angle(0);
       },
       "pocket.islands[0].segments[0].arc.sweep_angle"},
      {"nurbs_decreasing_knots", [](R* r) { IslandNurbs(r)->set_knots(4, 0.1); },
       "pocket.islands[1].segments[0].nurbs.knots[4]"},
      {"nurbs_knot_count", [](R* r) { IslandNurbs(r)->add_knots(1.0); },
       "pocket.islands[1].segments[0].nurbs.knots"},
      {"nurbs_negative_weight",
       [](R* r) {
         v1::Nurbs* n = IslandNurbs(r);
         for (int i = 0; i < n->control_points_size(); ++i) n->add_weights(i == 2 ? -1.0 : 1.0);
       },
       "pocket.islands[1].segments[0].nurbs.weights[2]"},
      {"nurbs_weight_count", [](R* r) { IslandNurbs(r)->add_weights(1.0); },
       "pocket.islands[1].segments[0].nurbs.weights"},
      {"nurbs_degree_zero", [](R* r) { IslandNurbs(r)->set_degree(0); },
       "pocket.islands[1].segments[0].nurbs.degree"},
      {"self_intersecting_boundary",
       [](R* r) {
         // A bow tie: (0,0) -> (40,30) -> (40,0) -> (0,30) -> (0,0).
         *r->mutable_pocket()->mutable_boundary() = v1::Loop();
         const double p[4][2] = {{0, 0}, {40, 30}, {40, 0}, {0, 30}};
         for (int k = 0; k < 4; ++k) {
           v1::Line* line = r->mutable_pocket()->mutable_boundary()->add_segments()->mutable_line();
           line->mutable_start()->set_x(p[k][0]);
           line->mutable_start()->set_y(p[k][1]);
           line->mutable_end()->set_x(p[(k + 1) % 4][0]);
           line->mutable_end()->set_y(p[(k + 1) % 4][1]);
         }
         r->mutable_pocket()->clear_islands();
       },
       "pocket.boundary.segments[0]"},
      {"island_outside_boundary",
       [](R* r) { *r->mutable_pocket()->mutable_islands(0) = CircleProto(100, 100, 3); },
       "pocket.islands[0]"},
      {"island_crossing_boundary",
       [](R* r) { *r->mutable_pocket()->mutable_islands(0) = CircleProto(40, 15, 3); },
       "pocket.islands[0].segments[0]"},
      {"island_crossing_island",
       [](R* r) { *r->mutable_pocket()->add_islands() = CircleProto(24, 15, 3); },
       "pocket.islands[1].segments[0]"},
      {"island_inside_island",
       [](R* r) { *r->mutable_pocket()->add_islands() = CircleProto(20, 15, 1); },
       "pocket.islands[1]"},
  };
}

void PrintTo(const ValidationCase& c, std::ostream* os) { *os << c.name << " -> " << c.field; }

class ValidationTest : public ServiceTest, public ::testing::WithParamInterface<ValidationCase> {};

TEST_P(ValidationTest, IsInvalidArgumentNamingTheField) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.limits.request.max_segments = kTestMaxSegments;
  Start(options);
  // The base request is valid.
  const StreamResult ok = testing::RunStream(*stub_, ValidBase());
  ASSERT_TRUE(ok.status.ok()) << ok.status.error_message();

  v1::GenerateToolpathRequest request = ValidBase();
  GetParam().mutate(&request);
  const StreamResult stream = testing::RunStream(*stub_, request);
  EXPECT_EQ(stream.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << stream.status.error_message();
  EXPECT_TRUE(stream.events.empty());
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(stream.status);
  ASSERT_TRUE(bad.has_value()) << "no google.rpc.BadRequest in the status details";
  std::string fields;
  bool found = false;
  for (const auto& v : bad->field_violations()) {
    fields += v.field() + " (" + v.description() + "); ";
    found |= v.field() == GetParam().field;
    EXPECT_FALSE(v.description().empty());
  }
  EXPECT_TRUE(found) << "want " << GetParam().field << ", got " << fields;
  EXPECT_EQ(Stats().rejected_invalid, 1u);
  EXPECT_EQ(Stats().accepted, 1u);  // only the valid base
}

INSTANTIATE_TEST_SUITE_P(EveryRule, ValidationTest, ::testing::ValuesIn(ValidationCases()),
                         [](const auto& info) { return std::string(info.param.name); });

// --- Admission.

TEST_F(ServiceTest, GridBeyondLimitIsResourceExhaustedWithCounts) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.limits.max_grid_nodes = 100000;
  Start(options);
  const StreamResult stream = testing::RunStream(*stub_, RectangleRequest(100, 100, 1, 1, 0.1));
  EXPECT_EQ(stream.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(stream.events.empty());
  // (1000 + 1 + 4)^2 nodes asked for.
  EXPECT_NE(stream.status.error_message().find("1010025"), std::string::npos)
      << stream.status.error_message();
  EXPECT_NE(stream.status.error_message().find("100000"), std::string::npos);
  const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(stream.status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "GRID_TOO_LARGE");
  EXPECT_EQ(info->metadata().at("requested_nodes"), "1010025");
  EXPECT_EQ(Stats().rejected_too_large, 1u);
  EXPECT_EQ(Stats().accepted, 0u);
}

TEST_F(ServiceTest, RequestBeyondMessageLimitIsRefused) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.max_request_bytes = 64 * 1024;
  Start(options);
  v1::GenerateToolpathRequest request = ValidBase();
  v1::Polyline* p = request.mutable_pocket()->add_islands()->add_segments()->mutable_polyline();
  for (int i = 0; i < 10000; ++i) {
    v1::Point* q = p->add_points();
    q->set_x(5 + 1e-4 * i);
    q->set_y(5);
  }
  ASSERT_GT(request.ByteSizeLong(), 64u * 1024);
  const StreamResult stream = testing::RunStream(*stub_, request);
  EXPECT_EQ(stream.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << stream.status.error_message();
  EXPECT_EQ(Stats().accepted, 0u);
}

TEST_F(ServiceTest, SlowClientBlocksTheWorker) {
  Start(testing::TestServerOptions(1, 1));
  std::unique_ptr<OpenStream> blocked = StartBlockingJob(1);
  // The job cannot finish while its client reads nothing: the worker waits.
  std::this_thread::sleep_for(milliseconds(500));
  EXPECT_EQ(server_->pool().running(), 1u);
  EXPECT_EQ(Stats().completed, 0u);
  // Reading resumes the job, which then delivers every level.
  const StreamResult rest = blocked->ReadAll();
  ASSERT_TRUE(rest.status.ok()) << rest.status.error_message();
  Pocket pocket;
  pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 100, 20);
  const testing::CoreRun core =
      testing::RunCore(pocket, Options(Scheme::kMultiStencil, 0.5, 0.5, 0.05), 1u << 22);
  ASSERT_EQ(rest.events.size(), core.levels.size() + 1);
  for (size_t k = 0; k < core.levels.size(); ++k) {
    testing::ExpectLevelEqual(rest.events[k].level(), core.levels[k]);
  }
  EXPECT_EQ(Stats().completed, 1u);
}

TEST_F(ServiceTest, FullQueueIsResourceExhaustedAndInfoStillAnswers) {
  Start(testing::TestServerOptions(1, 1));
  std::unique_ptr<OpenStream> running = StartBlockingJob(1);
  OpenStream queued(*slow_stub_, BlockingRequest());
  v1::GenerateToolpathResponse accepted;
  ASSERT_TRUE(queued.Read(&accepted));
  ASSERT_TRUE(accepted.has_accepted());
  EXPECT_EQ(server_->pool().waiting(), 1u);

  const StreamResult refused = testing::RunStream(*stub_, ValidBase());
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << refused.status.error_message();
  EXPECT_TRUE(refused.events.empty());
  const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(refused.status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "QUEUE_FULL");
  EXPECT_EQ(Stats().rejected_queue_full, 1u);

  // No gRPC thread is held by the solver: the unary call answers at once.
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  v1::GetServerInfoResponse server_info;
  EXPECT_TRUE(stub_->GetServerInfo(&context, v1::GetServerInfoRequest(), &server_info).ok());

  running->Cancel();
  queued.Cancel();
  EXPECT_EQ(running->ReadAll().status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(queued.ReadAll().status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(WaitIdle());
  EXPECT_TRUE(WaitUntil([this] { return Stats().client_cancelled == 2; }, kWait));
  EXPECT_EQ(Stats().completed, 0u);
}

// --- Cancellation and deadlines.

TEST_F(ServiceTest, CancelMidStreamStopsTheJobAndTheNextJobRuns) {
  Start(testing::TestServerOptions(1, 4));
  std::unique_ptr<OpenStream> stream = StartBlockingJob(1);
  v1::GenerateToolpathResponse level;
  ASSERT_TRUE(stream->Read(&level));
  ASSERT_TRUE(level.has_level());
  stream->Cancel();
  EXPECT_EQ(stream->ReadAll().status.error_code(), grpc::StatusCode::CANCELLED);
  // The worker is free again within one level's work.
  EXPECT_TRUE(WaitIdle());
  EXPECT_TRUE(WaitUntil([this] { return Stats().client_cancelled == 1; }, kWait));
  EXPECT_EQ(Stats().completed, 0u);

  const StreamResult next = testing::RunStream(*stub_, RectangleRequest(20, 10, 1, 1, 0.1));
  Pocket pocket;
  pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 20, 10);
  testing::ExpectStreamMatchesCore(
      next, testing::RunCore(pocket, Options(Scheme::kMultiStencil, 1, 1, 0.1), 1u << 22), "");
  EXPECT_EQ(Stats().completed, 1u);
}

TEST_F(ServiceTest, DeadlinePassingMidJobStopsIt) {
  Start(testing::TestServerOptions(1, 1));
  OpenStream stream(*slow_stub_, BlockingRequest(), milliseconds(700));
  v1::GenerateToolpathResponse accepted;
  ASSERT_TRUE(stream.Read(&accepted));
  ASSERT_TRUE(WaitUntil([this] { return server_->pool().running() == 1; }, kWait));
  // Read nothing more: the job blocks until the deadline ends the call.
  std::this_thread::sleep_for(milliseconds(900));
  EXPECT_EQ(stream.ReadAll().status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(WaitIdle());
  EXPECT_TRUE(WaitUntil([this] { return Stats().deadline_exceeded == 1; }, kWait));
  EXPECT_EQ(Stats().completed, 0u);
  EXPECT_TRUE(testing::RunStream(*stub_, ValidBase()).status.ok());
}

TEST_F(ServiceTest, DeadlinePassingInTheQueueFreesTheSlot) {
  Start(testing::TestServerOptions(1, 1));
  std::unique_ptr<OpenStream> running = StartBlockingJob(1);
  const StreamResult late = testing::RunStream(*stub_, ValidBase(), milliseconds(300));
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ASSERT_GE(late.events.size(), 1u);  // it was accepted (queued) first
  EXPECT_TRUE(late.events.front().has_accepted());
  EXPECT_TRUE(WaitUntil([this] { return server_->pool().waiting() == 0; }, kWait));
  EXPECT_TRUE(WaitUntil([this] { return Stats().deadline_exceeded == 1; }, kWait));
  running->Cancel();
  running->ReadAll();
  EXPECT_TRUE(WaitIdle());
}

TEST_F(ServiceTest, AlreadyPassedDeadlineRunsNothing) {
  Start(testing::TestServerOptions(1, 1));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() - std::chrono::seconds(1));
  auto reader = stub_->GenerateToolpath(&context, ValidBase());
  v1::GenerateToolpathResponse event;
  EXPECT_FALSE(reader->Read(&event));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(Stats().completed, 0u);
}

TEST_F(ServiceTest, StalledClientIsCutOffAndTheWorkerFreed) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.stall_timeout = milliseconds(300);
  options.max_unsent_levels = 2;
  Start(options);
  std::unique_ptr<OpenStream> stream = StartBlockingJob(1);
  EXPECT_TRUE(WaitUntil([this] { return Stats().client_stalled == 1; }, kWait));
  EXPECT_TRUE(WaitIdle());
  const StreamResult rest = stream->ReadAll();
  EXPECT_FALSE(rest.status.ok());
  for (const auto& e : rest.events) EXPECT_FALSE(e.has_summary());
  EXPECT_TRUE(testing::RunStream(*stub_, ValidBase()).status.ok());
}

// --- Drain.

TEST_F(ServiceTest, DrainLetsJobsInFlightFinish) {
  Start(testing::TestServerOptions(1, 2));
  std::unique_ptr<OpenStream> running = StartBlockingJob(1);
  StreamResult queued_result;
  std::thread queued([&] { queued_result = testing::RunStream(*stub_, ValidBase()); });
  ASSERT_TRUE(WaitUntil([this] { return server_->pool().waiting() == 1; }, kWait));

  DrainReport report;
  std::thread drain([&] { report = server_->Drain(std::chrono::seconds(20)); });
  ASSERT_TRUE(WaitUntil([this] { return server_->service().draining(); }, kWait));

  // While draining: new jobs UNAVAILABLE, health NOT_SERVING.
  const StreamResult refused = testing::RunStream(*stub_, ValidBase());
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(Health(""), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(Health("pocketing.v1.PocketingService"),
            grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  grpc::ClientContext context;
  v1::GetServerInfoResponse info;
  ASSERT_TRUE(stub_->GetServerInfo(&context, v1::GetServerInfoRequest(), &info).ok());
  EXPECT_TRUE(info.draining());

  // The accepted jobs both finish.
  const StreamResult rest = running->ReadAll();
  EXPECT_TRUE(rest.status.ok()) << rest.status.error_message();
  ASSERT_FALSE(rest.events.empty());
  EXPECT_TRUE(rest.events.back().has_summary());
  queued.join();
  drain.join();
  EXPECT_TRUE(queued_result.status.ok()) << queued_result.status.error_message();
  EXPECT_TRUE(report.finished_in_grace);
  EXPECT_EQ(report.cancelled, 0u);
  EXPECT_EQ(Stats().completed, 2u);
  EXPECT_EQ(Stats().rejected_draining, 1u);
}

TEST_F(ServiceTest, DrainPastGraceCancelsWithUnavailable) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.flush_timeout = std::chrono::seconds(10);
  Start(options);
  std::unique_ptr<OpenStream> running = StartBlockingJob(1);
  OpenStream queued(*slow_stub_, ValidBase());
  v1::GenerateToolpathResponse accepted;
  ASSERT_TRUE(queued.Read(&accepted));

  DrainReport report;
  std::thread drain([&] { report = server_->Drain(milliseconds(300)); });
  // Both jobs are cancelled when the grace ends.
  ASSERT_TRUE(WaitUntil([this] { return Stats().shutdown_cancelled == 2; }, kWait));
  const StreamResult rest = running->ReadAll();
  EXPECT_EQ(rest.status.error_code(), grpc::StatusCode::UNAVAILABLE) << rest.status.error_message();
  for (const auto& e : rest.events) EXPECT_TRUE(e.has_level());
  const StreamResult never_ran = queued.ReadAll();
  EXPECT_EQ(never_ran.status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(never_ran.events.empty());
  drain.join();
  EXPECT_FALSE(report.finished_in_grace);
  EXPECT_EQ(report.cancelled, 2u);
  EXPECT_EQ(Stats().completed, 0u);
}

// --- Load.

TEST_F(ServiceTest, ManyConcurrentClientsEachGetTheirOwnResult) {
  Start(testing::TestServerOptions(2, 16));
  constexpr int kClients = 8;
  std::vector<v1::GenerateToolpathRequest> requests;
  std::vector<testing::CoreRun> expected;
  for (int i = 0; i < kClients; ++i) {
    const double w = 20 + 3 * i, ht = 12 + 2 * i;
    v1::GenerateToolpathRequest request = RectangleRequest(w, ht, 1.0, 0.75 + 0.125 * i, 0.1);
    Pocket pocket;
    pocket.boundary = pocketing::testing::RectangleLoop(0, 0, w, ht);
    if (i % 2 == 1) {
      *request.mutable_pocket()->add_islands() = CircleProto(w / 2, ht / 2, 2);
      pocket.islands.push_back(pocketing::testing::CircleLoop({w / 2, ht / 2}, 2));
    }
    request.set_label("client " + std::to_string(i));
    requests.push_back(request);
    expected.push_back(testing::RunCore(
        pocket, Options(Scheme::kMultiStencil, 1.0, 0.75 + 0.125 * i, 0.1), 1u << 22));
  }
  std::vector<StreamResult> results(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      // One channel per client: separate connections, as separate machines.
      auto stub = v1::PocketingService::NewStub(testing::Channel(server_->address()));
      results[i] = testing::RunStream(*stub, requests[i]);
    });
  }
  for (std::thread& t : clients) t.join();
  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    testing::ExpectStreamMatchesCore(results[i], expected[i], "client " + std::to_string(i));
  }
  EXPECT_EQ(Stats().completed, static_cast<uint64_t>(kClients));
}

// --- Streaming latency.

// FirstLevelGate holds the solver back before it emits its second level
// until the client has received the first one (bounded: 30 s), and records
// whether that happened. If a level were only sent once the job ended, the
// gate would time out and first_level_streamed stay false: the test shows
// streaming as a fact of the order of events, not as a timing.
struct FirstLevelGate {
  std::mutex mu;
  std::condition_variable cv;
  bool client_has_first_level = false;
  bool first_level_streamed = false;
  bool gate_reached = false;
};
FirstLevelGate* g_gate = nullptr;

void HoldSecondLevel(const PreparedJob&, int64_t level) {
  if (level != 1 || g_gate == nullptr) return;
  std::unique_lock<std::mutex> lock(g_gate->mu);
  g_gate->gate_reached = true;
  g_gate->first_level_streamed = g_gate->cv.wait_for(lock, std::chrono::seconds(30),
                                                     [] { return g_gate->client_has_first_level; });
}

TEST_F(ServiceTest, FirstLevelArrivesBeforeTheSecondIsSolved) {
  Start(testing::TestServerOptions(1, 1));
  FirstLevelGate gate;
  g_gate = &gate;
  const internal::SolverFaultHook previous =
      internal::SetSolverFaultHookForTesting(&HoldSecondLevel);
  // 100 x 100, R = 1, S = 2: levels at 1, 3, ..., 49 on a 1005^2 grid.
  const auto start = std::chrono::steady_clock::now();
  OpenStream stream(*stub_, RectangleRequest(100, 100, 1.0, 2.0, 0.1));
  v1::GenerateToolpathResponse event;
  double first_level_seconds = -1.0;
  std::vector<v1::GenerateToolpathResponse> events;
  while (stream.Read(&event)) {
    if (event.has_level() && first_level_seconds < 0.0) {
      first_level_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard<std::mutex> lock(gate.mu);
      gate.client_has_first_level = true;
      gate.cv.notify_all();
    }
    events.push_back(event);
  }
  const StreamResult rest = stream.ReadAll();
  const double total_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  internal::SetSolverFaultHookForTesting(previous);
  g_gate = nullptr;
  ASSERT_TRUE(rest.status.ok()) << rest.status.error_message();
  ASSERT_FALSE(events.empty());
  ASSERT_TRUE(events.back().has_summary());
  const uint32_t levels = events.back().summary().level_count();
  std::printf("time to first level %.3f s, whole job %.3f s (%u levels, %llu nodes)\n",
              first_level_seconds, total_seconds, levels,
              static_cast<unsigned long long>(events.back().summary().grid_nodes()));
  ASSERT_GE(levels, 10u);
  EXPECT_TRUE(gate.gate_reached);
  // The client held the first level while the solver waited before the
  // second: level 0 was streamed while the job was still running.
  EXPECT_TRUE(gate.first_level_streamed);
}

// --- Machining.

// SquarePlan runs the 50 x 50 square at R 5, S 9.5 (S slightly below 2R: the
// corners of every gap between levels keep a cusp) with plunge entries (no
// helix bore cuts into a cusp) and the given clear_residuals.
StreamResult SquarePlan(v1::PocketingService::Stub& stub, bool clear_residuals) {
  v1::GenerateToolpathRequest request = RectangleRequest(50, 50, 5.0, 9.5, 0.0, v1::SCHEME_EXACT);
  request.mutable_machining()->set_entry(v1::ENTRY_KIND_PLUNGE);
  request.mutable_machining()->set_clear_residuals(clear_residuals);
  request.mutable_machining()->set_entry_depth(2.0);
  return testing::RunStream(stub, request);
}

// ExpectWholePlan checks the stream's shape and the links: accepted first,
// summary last, levels and passes between, pass indices 0, 1, ... in order;
// the first pass is reached by a retract; each link goes from the previous
// pass's end to this pass's start; the counts add up.
void ExpectWholePlan(const StreamResult& stream) {
  ASSERT_TRUE(stream.status.ok()) << stream.status.error_message();
  ASSERT_GE(stream.events.size(), 3u);
  ASSERT_TRUE(stream.events.front().has_accepted());
  ASSERT_TRUE(stream.events.back().has_summary());
  std::vector<const v1::MachiningPass*> passes;
  for (size_t k = 1; k + 1 < stream.events.size(); ++k) {
    const v1::GenerateToolpathResponse& e = stream.events[k];
    ASSERT_TRUE(e.has_level() || e.has_passes()) << "event " << k;
    if (!e.has_passes()) continue;
    for (const v1::MachiningPass& p : e.passes().passes()) passes.push_back(&p);
  }
  ASSERT_FALSE(passes.empty());
  uint32_t stay_down = 0, retracts = 0;
  for (size_t i = 0; i < passes.size(); ++i) {
    const v1::MachiningPass& p = *passes[i];
    EXPECT_EQ(p.index(), i);
    ASSERT_GE(p.points_size(), 2);
    EXPECT_EQ(p.link().to().x(), p.points(0).x());
    EXPECT_EQ(p.link().to().y(), p.points(0).y());
    if (i == 0) {
      EXPECT_EQ(p.link().kind(), v1::LINK_KIND_RETRACT);
    } else {
      const v1::MachiningPass& q = *passes[i - 1];
      const v1::Point& end = q.closed() ? q.points(0) : q.points(q.points_size() - 1);
      EXPECT_EQ(p.link().from().x(), end.x()) << "pass " << i;
      EXPECT_EQ(p.link().from().y(), end.y()) << "pass " << i;
    }
    if (p.link().kind() == v1::LINK_KIND_STAY_DOWN) {
      ++stay_down;
      EXPECT_EQ(p.entry().kind(), v1::ENTRY_KIND_NONE);
    } else {
      ASSERT_EQ(p.link().kind(), v1::LINK_KIND_RETRACT);
      ++retracts;
    }
  }
  const v1::MachiningSummary& m = stream.events.back().summary().machining();
  EXPECT_EQ(m.stay_down_links(), stay_down);
  EXPECT_EQ(m.retracts(), retracts);
  EXPECT_EQ(m.roughing_passes() + m.residual_passes() + m.finish_passes(), passes.size());
}

TEST_F(ServiceTest, MachiningSquareNearTwoRReportsTheCornerResidual) {
  Start(testing::TestServerOptions(1, 1));
  const StreamResult stream = SquarePlan(*stub_, false);
  ExpectWholePlan(stream);
  ASSERT_TRUE(stream.events.back().summary().has_machining());
  const v1::MachiningSummary& m = stream.events.back().summary().machining();
  const v1::Coverage& c = m.coverage();
  EXPECT_EQ(m.residual_passes(), 0u);
  EXPECT_GT(c.residual_area(), 0.0);
  // Levels at 5, 14.5, 24 (the centre is 25 deep): a cusp at each of the
  // four corners of each gap between levels, on the square's diagonals.
  // On the diagonal at (t, t) from the centre, between levels of half-sides
  // a > b, the nearest toolpath is the outer level's side (a - t away) or the
  // inner level's corner ((t - b)·sqrt(2) away): the cusp is deepest where
  // they are equal, t = (a + b·sqrt(2)) / (1 + sqrt(2)).
  std::vector<double> half_sides;
  for (const v1::GenerateToolpathResponse& e : stream.events) {
    if (e.has_level()) half_sides.push_back(25.0 - e.level().offset());
  }
  ASSERT_EQ(half_sides.size(), 3u);
  ASSERT_EQ(c.regions_size(), 4 * static_cast<int>(half_sides.size() - 1));
  double area = 0.0;
  for (const v1::ResidualRegion& region : c.regions()) {
    const double dx = region.deepest_point().x() - 25, dy = region.deepest_point().y() - 25;
    EXPECT_NEAR(std::abs(dx), std::abs(dy), 0.1);
    double nearest = 1e300;
    for (size_t k = 1; k < half_sides.size(); ++k) {
      const double t = (half_sides[k - 1] + half_sides[k] * std::sqrt(2.0)) / (1 + std::sqrt(2.0));
      nearest = std::min(nearest, std::abs(std::abs(dx) - t));
    }
    EXPECT_LT(nearest, 0.1) << "deepest point (" << dx << ", " << dy << ") from the centre";
    EXPECT_GT(region.area(), 0.0);
    EXPECT_GT(region.cusp_height(), 0.0);
    EXPECT_GE(region.sample_count(), 1u);
    ASSERT_GE(region.outline_size(), 1);
    for (const v1::Point& p : region.outline(0).points()) {
      EXPECT_GE(p.x(), region.bounds_min().x());
      EXPECT_LE(p.x(), region.bounds_max().x());
      EXPECT_GE(p.y(), region.bounds_min().y());
      EXPECT_LE(p.y(), region.bounds_max().y());
    }
    area += region.area();
  }
  EXPECT_NEAR(area, c.residual_area(), 1e-9 * c.residual_area());
  // There the distance is (a - b)·sqrt(2) / (1 + sqrt(2)) = S(2 - sqrt 2);
  // less R.
  EXPECT_NEAR(c.max_cusp_height(), 9.5 * (2.0 - std::sqrt(2.0)) - 5.0, 0.01);
  EXPECT_GT(c.grid_width(), 0u);
  EXPECT_GT(c.checked_nodes(), 0u);
  EXPECT_GE(m.coverage_seconds(), 0.0);
  ASSERT_GE(m.stepovers_size(), 1);
  for (double step : m.stepovers()) EXPECT_NEAR(step, 9.5, 1e-12);
}

TEST_F(ServiceTest, MachiningClearResidualsLeavesNoResidual) {
  Start(testing::TestServerOptions(1, 1));
  const StreamResult stream = SquarePlan(*stub_, true);
  ExpectWholePlan(stream);
  const v1::MachiningSummary& m = stream.events.back().summary().machining();
  EXPECT_EQ(m.coverage().residual_area(), 0.0);
  EXPECT_EQ(m.coverage().regions_size(), 0);
  EXPECT_EQ(m.coverage().max_cusp_height(), 0.0);
  EXPECT_GE(m.residual_passes(), 8u);
  EXPECT_GE(m.clearing_rounds(), 1u);
  // Residual passes come after every roughing pass and are open paths.
  bool seen_residual = false;
  for (const v1::GenerateToolpathResponse& e : stream.events) {
    if (!e.has_passes()) continue;
    for (const v1::MachiningPass& p : e.passes().passes()) {
      if (p.kind() == v1::PASS_KIND_RESIDUAL) {
        seen_residual = true;
        EXPECT_FALSE(p.closed());
      }
      if (seen_residual) {
        EXPECT_NE(p.kind(), v1::PASS_KIND_ROUGHING);
      }
    }
  }
  EXPECT_TRUE(seen_residual);
}

TEST_F(ServiceTest, MachiningEmbeddedRunJobGivesTheSameEventsAsTheServer) {
  Start(testing::TestServerOptions(1, 1));
  v1::GenerateToolpathRequest request = RectangleRequest(30, 20, 1.0, 1.5, 0.0, v1::SCHEME_EXACT);
  *request.mutable_pocket()->add_islands() = CircleProto(15, 10, 3);
  request.mutable_machining()->set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
  request.mutable_machining()->set_clear_residuals(true);
  const StreamResult remote = testing::RunStream(*stub_, request);
  ExpectWholePlan(remote);
  ExpectEmbeddedEqualsRemote(request, remote);
}

}  // namespace
}  // namespace pocketing::server
