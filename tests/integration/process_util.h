// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// process_util.h: child processes for the integration tests. Every wait is
// bounded; a child that outlives its bound is killed (SIGKILL) and reaped,
// and a ChildProcess kills and reaps its child when destroyed, so no test
// leaves a process behind.

#ifndef POCKETING_TESTS_INTEGRATION_PROCESS_UTIL_H_
#define POCKETING_TESTS_INTEGRATION_PROCESS_UTIL_H_

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace pocketing::integration {

// ExitReport is how a child ended.
struct ExitReport {
  // exited: it called exit (code is its status); otherwise it was killed by
  // `signal`, or it timed out (then the test killed it).
  bool exited = false;
  int code = -1;
  int signal = 0;
  bool timed_out = false;

  // Describe returns "exit 0", "signal 11", or "timed out".
  std::string Describe() const;
};

// ChildProcess is a running child with stdin from /dev/null and stdout and
// stderr sent to files.
class ChildProcess {
 public:
  // Start spawns argv[0] (a path) with `argv`; false when it cannot.
  bool Start(const std::vector<std::string>& argv, const std::string& stdout_path,
             const std::string& stderr_path);

  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // ~ChildProcess kills (SIGKILL) and reaps a child still running.
  ~ChildProcess();

  // Signal sends `signal_number` to the child; false when it has ended.
  bool Signal(int signal_number);

  // Running reports whether the child has not ended (reaping it if it has).
  bool Running();

  // Wait waits up to `timeout` for the child to end; past it the child is
  // killed and reaped and the report says timed_out.
  ExitReport Wait(std::chrono::milliseconds timeout);

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::optional<ExitReport> report_;
};

// RunResult is a finished command and what it printed.
struct RunResult {
  ExitReport exit;
  std::string out;
  std::string err;
};

// Run runs a command to its end (at most `timeout`), its output captured in
// files under `work_dir` named after `tag`.
RunResult RunCommand(const std::vector<std::string>& argv, const std::string& work_dir,
                     const std::string& tag, std::chrono::milliseconds timeout);

// ReadFileOrEmpty returns a file's contents, or "" when it cannot be read.
std::string ReadFileOrEmpty(const std::string& path);

// WriteTextFile writes a file (the test fails when it cannot).
void WriteTextFile(const std::string& path, const std::string& text);

// MakeTempDir creates a fresh directory under the test temporary directory.
std::string MakeTempDir(const std::string& prefix);

}  // namespace pocketing::integration

#endif  // POCKETING_TESTS_INTEGRATION_PROCESS_UTIL_H_
