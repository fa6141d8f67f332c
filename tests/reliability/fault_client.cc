// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fault_client: a GenerateToolpath client in a process of its own, so that a
// test can kill it (SIGKILL: the client vanishes, the kernel closes its
// connection) or freeze it (SIGSTOP: it stops reading with the connection
// open) at a known point of its stream.
//
//   fault_client ADDRESS MODE
//
// It sends the job of tests/reliability/fault_test.cc's BlockingJob (about 19
// levels of ~5000 points on a channel with a small receive window, so the
// server soon waits for it) and reports on stdout, one line each, flushed:
// "accepted", "level K", and at the end "status CODE levels N summary 0|1".
// MODE:
//   hold-after-accepted  read the accepted event, then wait (to be killed)
//   hold-after-level     read the accepted event and one level, then wait
//   pause-then-read      read the accepted event, sleep 300 ms (the test
//                        freezes it meanwhile), then read the rest

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "tests/server/server_test_util.h"

int main(int argc, char** argv) {
  namespace testing = pocketing::server::testing;
  namespace v1 = pocketing::v1;
  if (argc != 3) {
    std::fprintf(stderr, "usage: fault_client ADDRESS MODE\n");
    return 2;
  }
  const std::string mode = argv[2];
  auto stub = v1::PocketingService::NewStub(testing::SlowReaderChannel(argv[1]));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto reader =
      stub->GenerateToolpath(&context, testing::RectangleRequest(100, 20, 0.5, 0.5, 0.05));
  v1::GenerateToolpathResponse event;
  int levels = 0;
  bool summary = false;
  auto hold = [] {
    for (int i = 0; i < 1200; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  };
  if (reader->Read(&event) && event.has_accepted()) {
    std::printf("accepted\n");
    std::fflush(stdout);
    if (mode == "hold-after-accepted") hold();
    if (mode == "pause-then-read") std::this_thread::sleep_for(std::chrono::milliseconds(300));
    while (reader->Read(&event)) {
      if (event.has_level()) {
        std::printf("level %d\n", levels++);
        std::fflush(stdout);
        if (mode == "hold-after-level") hold();
      }
      summary |= event.has_summary();
    }
  }
  const grpc::Status status = reader->Finish();
  std::printf("status %d levels %d summary %d\n", static_cast<int>(status.error_code()), levels,
              summary ? 1 : 0);
  std::fflush(stdout);
  return 0;
}
