// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// server_test_util.h: requests, a direct core run to compare against, an
// in-process server on 127.0.0.1:0 and a stream reader, for the server tests.

#ifndef POCKETING_TESTS_SERVER_SERVER_TEST_UTIL_H_
#define POCKETING_TESTS_SERVER_SERVER_TEST_UTIL_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/pocket.h"
#include "core/toolpath.h"
#include "grpcpp/grpcpp.h"
#include "pocketing/v1/pocketing.grpc.pb.h"
#include "server/pocketing_server.h"

namespace pocketing::server::testing {

// RectangleProto returns [x0, x1] x [y0, y1] as four lines, counter-clockwise
// (the same loop as pocketing::testing::RectangleLoop).
v1::Loop RectangleProto(double x0, double y0, double x1, double y1);

// CircleProto returns the full circle of `radius` about (cx, cy) as one arc.
v1::Loop CircleProto(double cx, double cy, double radius);

// RectangleRequest returns a job on the rectangle [0, w] x [0, ht] with the
// given tool radius, stepover, grid resolution and scheme.
v1::GenerateToolpathRequest RectangleRequest(double w, double ht, double r, double s, double h,
                                             v1::Scheme scheme = v1::SCHEME_MULTI_STENCIL);

// CoreRun is what core gives for a pocket, called directly.
struct CoreRun {
  Grid grid;
  std::vector<OffsetLevel> levels;
  ToolpathSummary summary;
};

// RunCore runs core on a pocket exactly as the docs say a caller does
// (CheckPocket, Boundary::Build, PlanGrid, GenerateToolpath).
CoreRun RunCore(const Pocket& pocket, const ToolpathOptions& options, uint64_t max_grid_nodes);

// ExpectLevelEqual checks that an API level is exactly core's level (every
// coordinate equal as a double, same parents, holes, topology notes).
void ExpectLevelEqual(const v1::OffsetLevel& got, const OffsetLevel& want);

// TestServerOptions returns ServerOptions on 127.0.0.1:0 with small limits
// fit for tests.
ServerOptions TestServerOptions(uint32_t workers, uint32_t queue);

// StartTestServer starts a server (failing the test when it cannot).
std::unique_ptr<PocketingServer> StartTestServer(const ServerOptions& options);

// SlowReaderChannel returns a channel to `address` whose receive window stays
// small (no BDP probing), so that a client that stops reading stops the
// server's writes quickly.
std::shared_ptr<grpc::Channel> SlowReaderChannel(const std::string& address);

// Channel returns an ordinary channel to `address`.
std::shared_ptr<grpc::Channel> Channel(const std::string& address);

// StreamResult is a whole GenerateToolpath call seen by a client.
struct StreamResult {
  grpc::Status status;
  std::vector<v1::GenerateToolpathResponse> events;
  // Seconds from the call's start to its first level event (-1: none) and to
  // the end of the stream.
  double first_level_seconds = -1.0;
  double total_seconds = 0.0;
};

// RunStream makes one call and reads it to the end. `deadline_after`: 0 for
// none.
StreamResult RunStream(v1::PocketingService::Stub& stub, const v1::GenerateToolpathRequest& request,
                       std::chrono::milliseconds deadline_after = std::chrono::milliseconds(0));

// OpenStream is a GenerateToolpath call a test reads at its own pace.
class OpenStream {
 public:
  OpenStream(v1::PocketingService::Stub& stub, const v1::GenerateToolpathRequest& request,
             std::chrono::milliseconds deadline_after = std::chrono::milliseconds(0));

  // Read reads the next event; false at the end of the stream.
  bool Read(v1::GenerateToolpathResponse* event) { return reader_->Read(event); }

  // ReadAll reads the rest of the stream and its status.
  StreamResult ReadAll();

  // Cancel cancels the call from the client side.
  void Cancel() { context_.TryCancel(); }

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader_;
};

// WaitUntil polls `condition` every 5 ms until it holds or `timeout` passes;
// returns whether it held.
bool WaitUntil(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

// ExpectStreamMatchesCore checks a completed stream: accepted (grid equal to
// core's), every level equal to core's in order, the summary last.
void ExpectStreamMatchesCore(const StreamResult& stream, const CoreRun& core,
                             const std::string& label);

}  // namespace pocketing::server::testing

#endif  // POCKETING_TESTS_SERVER_SERVER_TEST_UTIL_H_
