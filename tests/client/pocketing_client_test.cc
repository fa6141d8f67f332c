// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The client library against a scripted in-process service on 127.0.0.1:0:
// retries (which codes, how many, never after an event), deadlines,
// cancellation from the callback, decoded error details (encoded by the
// server's own rpc_status.h), health, and the embedded runner.

#include "client/pocketing_client.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>
#include <thread>

#include "client/embedded_runner.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/health_check_service_interface.h"
#include "gtest/gtest.h"
#include "server/job_runner.h"
#include "server/rpc_status.h"

namespace pocketing::client {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

// Outcome is what the scripted service does with one GenerateToolpath call:
// send `events` events (accepted first, then levels), then end with
// `status`; with `hold`, wait (at most 10 s) for the client to go away
// instead.
struct Outcome {
  int events = 0;
  grpc::Status status = grpc::Status::OK;
  bool hold = false;
};

class ScriptedService final : public v1::PocketingService::Service {
 public:
  // Script sets the outcomes of the next calls; when they run out, calls
  // get `fallback`.
  void Script(std::deque<Outcome> outcomes, Outcome fallback) {
    std::lock_guard<std::mutex> lock(mu_);
    outcomes_ = std::move(outcomes);
    fallback_ = fallback;
  }
  void FailInfo(int times) { info_failures_ = times; }
  int calls() const { return calls_.load(); }
  int info_calls() const { return info_calls_.load(); }

  grpc::Status GenerateToolpath(grpc::ServerContext* context,
                                const v1::GenerateToolpathRequest* request,
                                grpc::ServerWriter<v1::GenerateToolpathResponse>* writer) override {
    ++calls_;
    Outcome outcome;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (outcomes_.empty()) {
        outcome = fallback_;
      } else {
        outcome = outcomes_.front();
        outcomes_.pop_front();
      }
    }
    for (int i = 0; i < outcome.events; ++i) {
      v1::GenerateToolpathResponse event;
      if (i == 0) {
        event.mutable_accepted()->set_job_id("scripted");
      } else {
        event.mutable_level()->set_index(i - 1);
        event.mutable_level()->set_offset(request->tool_radius() + (i - 1) * request->stepover());
      }
      if (!writer->Write(event)) return grpc::Status::CANCELLED;
    }
    if (outcome.hold) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!context->IsCancelled() && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(milliseconds(5));
      }
      return grpc::Status::CANCELLED;
    }
    return outcome.status;
  }

  grpc::Status GetServerInfo(grpc::ServerContext*, const v1::GetServerInfoRequest*,
                             v1::GetServerInfoResponse* response) override {
    ++info_calls_;
    if (info_failures_.fetch_sub(1) > 0) {
      return grpc::Status(grpc::StatusCode::UNAVAILABLE, "not yet");
    }
    response->set_version("scripted-1");
    response->set_max_grid_nodes(1234);
    return grpc::Status::OK;
  }

 private:
  std::mutex mu_;
  std::deque<Outcome> outcomes_;
  Outcome fallback_;
  std::atomic<int> calls_{0};
  std::atomic<int> info_calls_{0};
  std::atomic<int> info_failures_{0};
};

class PocketingClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder builder;
    builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port_, 0);
  }
  void TearDown() override {
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + milliseconds(2000));
  }

  // Client returns a client with short backoffs (10 ms, doubling, at most
  // 40 ms, no jitter) and `attempts` attempts.
  std::unique_ptr<PocketingClient> Client(int attempts = 4) {
    ClientOptions options;
    options.retry.max_attempts = attempts;
    options.retry.initial_backoff = milliseconds(10);
    options.retry.max_backoff = milliseconds(40);
    options.retry.jitter = 0.0;
    options.retry.max_total = milliseconds(5000);
    options.unary_deadline = milliseconds(5000);
    options.generate_deadline = milliseconds(10000);
    return PocketingClient::Connect("127.0.0.1:" + std::to_string(port_), options);
  }

  static v1::GenerateToolpathRequest Request() {
    v1::GenerateToolpathRequest r;
    r.set_tool_radius(2);
    r.set_stepover(3);
    return r;
  }

  ScriptedService service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

// Collect returns a callback that appends every event to *events.
EventCallback Collect(std::vector<v1::GenerateToolpathResponse>* events) {
  return [events](const v1::GenerateToolpathResponse& e) {
    events->push_back(e);
    return true;
  };
}

TEST(BackoffTest, DoublesFromTheInitialBackoffUpToTheCap) {
  RetryPolicy p;
  p.initial_backoff = milliseconds(100);
  p.multiplier = 2.0;
  p.max_backoff = milliseconds(1000);
  EXPECT_EQ(BackoffDelay(p, 1), milliseconds(100));
  EXPECT_EQ(BackoffDelay(p, 2), milliseconds(200));
  EXPECT_EQ(BackoffDelay(p, 3), milliseconds(400));
  EXPECT_EQ(BackoffDelay(p, 4), milliseconds(800));
  EXPECT_EQ(BackoffDelay(p, 5), milliseconds(1000));
  EXPECT_EQ(BackoffDelay(p, 60), milliseconds(1000));
}

TEST(BackoffTest, RetryableCodes) {
  EXPECT_TRUE(IsRetryable(MakeClientStatus(grpc::StatusCode::UNAVAILABLE, "")));
  ClientStatus full = MakeClientStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "");
  full.error_reason = "QUEUE_FULL";
  EXPECT_TRUE(IsRetryable(full));
  full.error_reason = "GRID_TOO_LARGE";
  EXPECT_FALSE(IsRetryable(full));
  EXPECT_TRUE(IsRetryable(MakeClientStatus(grpc::StatusCode::CANCELLED, "")));
  for (grpc::StatusCode code : {grpc::StatusCode::INVALID_ARGUMENT,
                                grpc::StatusCode::DEADLINE_EXCEEDED, grpc::StatusCode::INTERNAL}) {
    EXPECT_FALSE(IsRetryable(MakeClientStatus(code, ""))) << StatusCodeName(code);
  }
}

TEST(ClientStatusTest, DecodesTheServersDetailsAndSaysWhenItCannot) {
  const ClientStatus ok = DecodeStatus(grpc::Status::OK);
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.ToString(), "OK: (no message)");
  const ClientStatus bad =
      DecodeStatus(server::BadRequestStatus({{"stepover", "must be > 0"}, {"label", "too long"}}));
  EXPECT_EQ(bad.code, grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_EQ(bad.field_violations.size(), 2u);
  EXPECT_EQ(bad.field_violations[1].field, "label");
  EXPECT_FALSE(bad.details_undecodable);
  const ClientStatus garbled =
      DecodeStatus(grpc::Status(grpc::StatusCode::INTERNAL, "x", std::string("\xff\xff\x01", 3)));
  EXPECT_TRUE(garbled.details_undecodable);
  EXPECT_THAT(garbled.ToString(), HasSubstr("undecodable"));
  // 20 is no grpc::StatusCode but within the enum's range (values -32 to 31):
  // 99 could not even be formed (UBSan: load of an invalid enum value).
  EXPECT_EQ(StatusCodeName(static_cast<grpc::StatusCode>(20)), "CODE_20");
}

TEST(ClientStatusTest, EveryCodeHasItsCanonicalName) {
  // google.rpc.Code's names, by value (code.proto).
  const char* const names[] = {"OK",
                               "CANCELLED",
                               "UNKNOWN",
                               "INVALID_ARGUMENT",
                               "DEADLINE_EXCEEDED",
                               "NOT_FOUND",
                               "ALREADY_EXISTS",
                               "PERMISSION_DENIED",
                               "RESOURCE_EXHAUSTED",
                               "FAILED_PRECONDITION",
                               "ABORTED",
                               "OUT_OF_RANGE",
                               "UNIMPLEMENTED",
                               "INTERNAL",
                               "UNAVAILABLE",
                               "DATA_LOSS",
                               "UNAUTHENTICATED"};
  for (int code = 0; code < 17; ++code) {
    EXPECT_EQ(StatusCodeName(static_cast<grpc::StatusCode>(code)), names[code]) << code;
  }
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::UNAUTHENTICATED), "UNAUTHENTICATED");
  // The client's own name for numbers neither gRPC nor Abseil names.
  EXPECT_EQ(StatusCodeName(static_cast<grpc::StatusCode>(17)), "CODE_17");
  EXPECT_EQ(StatusCodeName(static_cast<grpc::StatusCode>(-1)), "CODE_-1");
}

TEST_F(PocketingClientTest, RetriesUnavailableAndQueueFullThenStreams) {
  service_.Script({{0, grpc::Status(grpc::StatusCode::UNAVAILABLE, "draining")},
                   {0, server::ErrorInfoStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "busy",
                                               "QUEUE_FULL", {})}},
                  {3, grpc::Status::OK});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client()->Generate(Request(), Collect(&events));
  EXPECT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(status.attempts, 3);
  EXPECT_EQ(service_.calls(), 3);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_TRUE(events[0].has_accepted());
  EXPECT_EQ(events[2].level().offset(), 2 + 3);
}

TEST_F(PocketingClientTest, RetriesStopAtTheAttemptLimit) {
  service_.Script({}, {0, grpc::Status(grpc::StatusCode::UNAVAILABLE, "down")});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client(3)->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.attempts, 3);
  EXPECT_EQ(service_.calls(), 3);
  EXPECT_THAT(status.ToString(), HasSubstr("after 3 attempts"));
}

TEST_F(PocketingClientTest, RetriesStopAtTheTimeLimit) {
  service_.Script({}, {0, grpc::Status(grpc::StatusCode::UNAVAILABLE, "down")});
  ClientOptions options;
  options.retry.max_attempts = 1000;
  options.retry.initial_backoff = milliseconds(100);
  options.retry.multiplier = 1.0;
  options.retry.max_backoff = milliseconds(100);
  options.retry.jitter = 0.0;
  options.retry.max_total = milliseconds(1000);
  auto client = PocketingClient::Connect("127.0.0.1:" + std::to_string(port_), options);
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = client->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::UNAVAILABLE);
  // A retry starts only when its 100 ms wait ends within 1000 ms of the
  // first call: at most 1000 / 100 = 10 retries, 11 calls (and at least one
  // retry unless the first call alone took 900 ms).
  EXPECT_GE(service_.calls(), 2);
  EXPECT_LE(service_.calls(), 11);
  EXPECT_EQ(status.attempts, service_.calls());
}

TEST_F(PocketingClientTest, NeverRetriesAJobThatHasStreamed) {
  service_.Script({{1, grpc::Status(grpc::StatusCode::UNAVAILABLE, "shutting down")}},
                  {3, grpc::Status::OK});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client()->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.attempts, 1);
  EXPECT_EQ(service_.calls(), 1);
  EXPECT_EQ(events.size(), 1u);
}

// A call the server cancelled before any event (as gRPC does to calls that
// race with a server's final shutdown) is made again.
TEST_F(PocketingClientTest, RetriesACancelBeforeAnyEvent) {
  service_.Script({{0, grpc::Status(grpc::StatusCode::CANCELLED, "server shutting down")}},
                  {3, grpc::Status::OK});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client()->Generate(Request(), Collect(&events));
  EXPECT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(status.attempts, 2);
  EXPECT_EQ(service_.calls(), 2);
  EXPECT_EQ(events.size(), 3u);
}

TEST_F(PocketingClientTest, GridTooLargeIsNotRetriedAndItsErrorInfoIsDecoded) {
  service_.Script(
      {}, {0, server::ErrorInfoStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "grid too large",
                                      "GRID_TOO_LARGE",
                                      {{"requested_nodes", "99"}, {"max_grid_nodes", "16"}})});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client()->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(service_.calls(), 1);
  EXPECT_EQ(status.error_reason, "GRID_TOO_LARGE");
  EXPECT_EQ(status.error_metadata.at("requested_nodes"), "99");
  EXPECT_EQ(status.error_metadata.at("max_grid_nodes"), "16");
  EXPECT_THAT(status.ToString(), HasSubstr("reason: GRID_TOO_LARGE"));
}

TEST_F(PocketingClientTest, InvalidArgumentCarriesEveryFieldViolation) {
  const std::vector<server::FieldViolation> violations = {
      {"tool_radius", "must be > 0"},
      {"stepover", "must be in (0, 2 * tool_radius]"},
      {"pocket.islands[1].segments[0].arc.radius", "must be > 0"}};
  service_.Script({}, {0, server::BadRequestStatus(violations)});
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = Client()->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(service_.calls(), 1);
  ASSERT_EQ(status.field_violations.size(), violations.size());
  const std::string text = status.ToString();
  EXPECT_THAT(text, ::testing::StartsWith("INVALID_ARGUMENT: "));
  for (size_t i = 0; i < violations.size(); ++i) {
    EXPECT_EQ(status.field_violations[i].field, violations[i].field);
    EXPECT_EQ(status.field_violations[i].description, violations[i].description);
    EXPECT_THAT(text, HasSubstr("\n  " + violations[i].field + ": " + violations[i].description));
  }
}

TEST_F(PocketingClientTest, DeadlineEndsAStreamThatTakesTooLong) {
  service_.Script({}, {1, grpc::Status::OK, /*hold=*/true});
  ClientOptions options;
  options.generate_deadline = milliseconds(2000);
  auto client = PocketingClient::Connect("127.0.0.1:" + std::to_string(port_), options);
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = client->Generate(Request(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(status.attempts, 1);
  EXPECT_EQ(events.size(), 1u);
}

TEST_F(PocketingClientTest, CallbackReturningFalseCancelsTheCall) {
  service_.Script({}, {2, grpc::Status::OK, /*hold=*/true});
  int seen = 0;
  const ClientStatus status =
      Client()->Generate(Request(), [&](const v1::GenerateToolpathResponse&) {
        ++seen;
        return false;
      });
  EXPECT_EQ(status.code, grpc::StatusCode::CANCELLED);
  EXPECT_EQ(seen, 1);
  EXPECT_EQ(service_.calls(), 1);
}

TEST_F(PocketingClientTest, GetServerInfoIsRetried) {
  service_.FailInfo(2);
  v1::GetServerInfoResponse info;
  const ClientStatus status = Client()->GetServerInfo(&info);
  EXPECT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(status.attempts, 3);
  EXPECT_EQ(service_.info_calls(), 3);
  EXPECT_EQ(info.version(), "scripted-1");
  EXPECT_EQ(info.max_grid_nodes(), 1234u);
}

TEST_F(PocketingClientTest, HealthReportsServingAndNotServing) {
  grpc::health::v1::HealthCheckResponse::ServingStatus serving;
  auto client = Client();
  ClientStatus status = client->CheckHealth("", &serving);
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(serving, grpc::health::v1::HealthCheckResponse::SERVING);
  server_->GetHealthCheckService()->SetServingStatus(false);
  status = client->CheckHealth("", &serving);
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(serving, grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  status = client->CheckHealth("no.such.Service", &serving);
  EXPECT_EQ(status.code, grpc::StatusCode::NOT_FOUND);
}

// FreePort returns a loopback port nothing listens on (bound, then closed).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address = {};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    close(fd);
    return -1;
  }
  close(fd);
  return ntohs(address.sin_port);
}

TEST(PocketingClientNoServerTest, NothingListeningIsUnavailableAfterEveryAttempt) {
  const int port = FreePort();
  ASSERT_GT(port, 0);
  ClientOptions options;
  options.retry.max_attempts = 3;
  options.retry.initial_backoff = milliseconds(10);
  options.retry.jitter = 0.0;
  auto client = PocketingClient::Connect("127.0.0.1:" + std::to_string(port), options);
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = client->Generate(v1::GenerateToolpathRequest(), Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.attempts, 3);
  EXPECT_TRUE(events.empty());
  grpc::health::v1::HealthCheckResponse::ServingStatus serving;
  const ClientStatus health = client->CheckHealth("", &serving, milliseconds(200));
  EXPECT_FALSE(health.ok());
  EXPECT_EQ(serving, grpc::health::v1::HealthCheckResponse::UNKNOWN);
}

v1::GenerateToolpathRequest Rectangle(double w, double h) {
  v1::GenerateToolpathRequest r;
  const double x[4] = {0, w, w, 0}, y[4] = {0, 0, h, h};
  for (int i = 0; i < 4; ++i) {
    v1::Line* line = r.mutable_pocket()->mutable_boundary()->add_segments()->mutable_line();
    line->mutable_start()->set_x(x[i]);
    line->mutable_start()->set_y(y[i]);
    line->mutable_end()->set_x(x[(i + 1) % 4]);
    line->mutable_end()->set_y(y[(i + 1) % 4]);
  }
  r.set_tool_radius(1);
  r.set_stepover(1.5);
  r.set_grid_resolution(0.25);
  r.set_scheme(v1::SCHEME_MULTI_STENCIL);
  return r;
}

TEST(EmbeddedRunnerTest, GivesTheJobRunnersEventsWithItsOwnJobIds) {
  const v1::GenerateToolpathRequest request = Rectangle(20, 10);
  EmbeddedRunner runner;
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = runner.Generate(request, Collect(&events));
  ASSERT_TRUE(status.ok()) << status.ToString();
  std::vector<v1::GenerateToolpathResponse> direct;
  ASSERT_TRUE(
      server::RunJob(request, server::JobLimits{}, "direct", [&](v1::GenerateToolpathResponse&& e) {
        direct.push_back(std::move(e));
        return true;
      }).ok());
  ASSERT_EQ(events.size(), direct.size());
  // Levels: offsets 1, 2.5, 4 inside a 10-wide rectangle (centre at 5).
  ASSERT_EQ(events.size(), 1u + 3u + 1u);
  EXPECT_EQ(events.front().accepted().job_id(), "embedded-1");
  EXPECT_EQ(events.back().summary().job_id(), "embedded-1");
  for (size_t i = 1; i + 1 < events.size(); ++i) {
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(events[i], direct[i])) << i;
  }
  events.clear();
  ASSERT_TRUE(runner.Generate(request, Collect(&events)).ok());
  EXPECT_EQ(events.front().accepted().job_id(), "embedded-2");
}

TEST(EmbeddedRunnerTest, InvalidRequestGivesEveryFieldViolation) {
  v1::GenerateToolpathRequest request = Rectangle(20, 10);
  request.set_tool_radius(-1);
  request.set_stepover(0);
  request.set_tolerance(-2);
  EmbeddedRunner runner;
  std::vector<v1::GenerateToolpathResponse> events;
  const ClientStatus status = runner.Generate(request, Collect(&events));
  EXPECT_EQ(status.code, grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(events.empty());
  std::vector<std::string> fields;
  for (const RequestFieldViolation& v : status.field_violations) fields.push_back(v.field);
  EXPECT_THAT(fields, ::testing::IsSupersetOf({"tool_radius", "stepover", "tolerance"}));
}

TEST(EmbeddedRunnerTest, CallbackReturningFalseStopsTheJob) {
  EmbeddedRunner runner;
  int seen = 0;
  const ClientStatus status = runner.Generate(Rectangle(20, 10), [&](const auto&) {
    ++seen;
    return seen < 2;
  });
  EXPECT_EQ(status.code, grpc::StatusCode::CANCELLED);
  EXPECT_EQ(seen, 2);
}

}  // namespace
}  // namespace pocketing::client
