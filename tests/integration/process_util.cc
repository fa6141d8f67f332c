// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/integration/process_util.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"

extern char** environ;

namespace pocketing::integration {
namespace {

ExitReport FromWaitStatus(int status) {
  ExitReport r;
  if (WIFEXITED(status)) {
    r.exited = true;
    r.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.signal = WTERMSIG(status);
  }
  return r;
}

}  // namespace

std::string ExitReport::Describe() const {
  if (timed_out) return "timed out";
  if (exited) return "exit " + std::to_string(code);
  return "signal " + std::to_string(signal);
}

bool ChildProcess::Start(const std::vector<std::string>& argv, const std::string& stdout_path,
                         const std::string& stderr_path) {
  if (pid_ > 0 || argv.empty()) return false;
  std::vector<std::string> storage = argv;
  std::vector<char*> args;
  for (std::string& a : storage) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return false;
  pid_ = pid;
  report_.reset();
  return true;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !report_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

bool ChildProcess::Signal(int signal_number) {
  if (!Running()) return false;
  return kill(pid_, signal_number) == 0;
}

bool ChildProcess::Running() {
  if (pid_ <= 0 || report_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    report_ = FromWaitStatus(status);
    return false;
  }
  return true;
}

ExitReport ChildProcess::Wait(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return ExitReport{};
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (Running()) {
    if (std::chrono::steady_clock::now() > give_up) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
      report_ = FromWaitStatus(status);
      report_->timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return *report_;
}

RunResult RunCommand(const std::vector<std::string>& argv, const std::string& work_dir,
                     const std::string& tag, std::chrono::milliseconds timeout) {
  const std::string out_path = work_dir + "/" + tag + ".stdout";
  const std::string err_path = work_dir + "/" + tag + ".stderr";
  RunResult result;
  ChildProcess child;
  if (!child.Start(argv, out_path, err_path)) {
    ADD_FAILURE() << "cannot start " << argv[0];
    return result;
  }
  result.exit = child.Wait(timeout);
  result.out = ReadFileOrEmpty(out_path);
  result.err = ReadFileOrEmpty(err_path);
  return result;
}

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  ASSERT_TRUE(out.good()) << "cannot write " << path;
}

std::string MakeTempDir(const std::string& prefix) {
  std::string pattern = ::testing::TempDir() + prefix + "XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    ADD_FAILURE() << "mkdtemp " << pattern << " failed";
    return ::testing::TempDir();
  }
  return pattern;
}

}  // namespace pocketing::integration
