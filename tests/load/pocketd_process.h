// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd_process.h: a pocketd child process on 127.0.0.1:0 (its port read
// from --port-file), its resident memory from /proc/PID/status, and its
// end (a signal, then its exit status, each wait bounded).

#ifndef POCKETING_TESTS_LOAD_POCKETD_PROCESS_H_
#define POCKETING_TESTS_LOAD_POCKETD_PROCESS_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"

namespace pocketing::load {

// ResidentBytes returns VmRSS of process `pid` in bytes, or -1 when it cannot
// be read (the process is gone).
int64_t ResidentBytes(pid_t pid);

// PocketdProcess is one running pocketd. Not thread-safe; the destructor
// kills a child that is still running (SIGKILL) and reaps it.
class PocketdProcess {
 public:
  // Start runs `binary` with `args` plus --listen=127.0.0.1:0 and a port
  // file, its stderr to `log_path`, and waits up to `timeout` for the port.
  static absl::StatusOr<PocketdProcess> Start(const std::string& binary,
                                              const std::vector<std::string>& args,
                                              const std::string& log_path,
                                              std::chrono::milliseconds timeout);

  PocketdProcess(PocketdProcess&& other) noexcept;
  PocketdProcess& operator=(PocketdProcess&& other) = delete;
  PocketdProcess(const PocketdProcess&) = delete;
  ~PocketdProcess();

  pid_t pid() const { return pid_; }
  // address returns "127.0.0.1:PORT".
  const std::string& address() const { return address_; }
  const std::string& log_path() const { return log_path_; }

  // Signal sends `signal_number` to the child.
  bool Signal(int signal_number) const;

  // WaitExit waits up to `timeout` for the child to exit and returns its exit
  // status; -1 when it did not exit in time (it is then killed) or died of a
  // signal (then *signal_number says which).
  int WaitExit(std::chrono::milliseconds timeout, int* signal_number = nullptr);

  // Log returns what the child wrote to stderr so far.
  std::string Log() const;

 private:
  PocketdProcess() = default;

  pid_t pid_ = -1;
  std::string address_;
  std::string log_path_;
  std::string port_path_;
};

// RssSampler samples a process's resident memory every `period` on its own
// thread until Stop and keeps the largest value.
class RssSampler {
 public:
  RssSampler(pid_t pid, std::chrono::milliseconds period);
  ~RssSampler();
  RssSampler(const RssSampler&) = delete;
  RssSampler& operator=(const RssSampler&) = delete;

  // Stop ends the sampling (idempotent).
  void Stop();

  // peak_bytes returns the largest VmRSS seen (0 before the first sample).
  int64_t peak_bytes() const { return peak_.load(); }
  // samples returns how many samples were taken.
  uint64_t samples() const { return samples_.load(); }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> peak_{0};
  std::atomic<uint64_t> samples_{0};
  std::thread thread_;
};

}  // namespace pocketing::load

#endif  // POCKETING_TESTS_LOAD_POCKETD_PROCESS_H_
