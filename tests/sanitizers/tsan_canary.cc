// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// tsan_canary: a deliberate data race in our code, to show that the TSan
// build with tests/sanitizers/tsan.supp still reports races outside the
// uninstrumented Debian libraries. Two modes (ctest expects a TSan report
// naming this file in each):
//  - threads: two std::threads write one int without synchronization;
//  - grpc-callback: a grpc::Alarm callback (run on one of gRPC's threads,
//    so gRPC's frames are on its stack) and the main thread write one int.
//    The second mode fails if a suppression hides every race whose stack
//    passes through libgrpc, which would also hide races in our reactors.
// Exit status 0 when no race is reported (a canary that did not sing).

#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include "grpcpp/alarm.h"
#include "grpcpp/grpcpp.h"

namespace {

// g_shared is written without synchronization on purpose.
int g_shared = 0;

// CanaryWrite is the racing access (noinline: its name is in the report).
__attribute__((noinline)) void CanaryWrite(int value) { g_shared = value; }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s threads|grpc-callback\n", argv[0]);
    return 2;
  }
  if (std::strcmp(argv[1], "threads") == 0) {
    std::thread a([] { CanaryWrite(1); });
    std::thread b([] { CanaryWrite(2); });
    a.join();
    b.join();
  } else if (std::strcmp(argv[1], "grpc-callback") == 0) {
    // A channel starts gRPC's executor threads; the alarm fires on one.
    auto channel = grpc::CreateChannel("127.0.0.1:1", grpc::InsecureChannelCredentials());
    std::mutex mu;
    std::condition_variable cv;
    bool fired = false;
    grpc::Alarm alarm;
    alarm.Set(std::chrono::system_clock::now(), [&](bool) {
      CanaryWrite(3);
      std::lock_guard<std::mutex> lock(mu);
      fired = true;
      cv.notify_one();
    });
    CanaryWrite(4);  // races with the callback's write
    std::unique_lock<std::mutex> lock(mu);
    cv.wait_for(lock, std::chrono::seconds(10), [&] { return fired; });
  } else {
    std::fprintf(stderr, "unknown mode %s\n", argv[1]);
    return 2;
  }
  std::printf("no race reported (g_shared = %d)\n", g_shared);
  return 0;
}
