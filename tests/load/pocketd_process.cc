// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/load/pocketd_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace pocketing::load {
namespace {

using Clock = std::chrono::steady_clock;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int64_t ResidentBytes(pid_t pid) {
  std::ifstream in(absl::StrCat("/proc/", pid, "/status"));
  std::string line;
  while (std::getline(in, line)) {
    long long kib = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %lld kB", &kib) == 1) return kib * 1024;
  }
  return -1;
}

absl::StatusOr<PocketdProcess> PocketdProcess::Start(const std::string& binary,
                                                     const std::vector<std::string>& args,
                                                     const std::string& log_path,
                                                     std::chrono::milliseconds timeout) {
  PocketdProcess p;
  p.log_path_ = log_path;
  p.port_path_ = log_path + ".port";
  unlink(p.port_path_.c_str());
  std::vector<std::string> argv_storage = {binary, "--listen=127.0.0.1:0",
                                           "--port-file=" + p.port_path_};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls.
  const int log_fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) return absl::InternalError(absl::StrCat("cannot open ", log_path));
  p.pid_ = fork();
  if (p.pid_ < 0) {
    close(log_fd);
    return absl::InternalError("fork failed");
  }
  if (p.pid_ == 0) {
    dup2(log_fd, 2);
    const int null_fd = open("/dev/null", O_WRONLY);
    if (null_fd >= 0) dup2(null_fd, 1);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(log_fd);
  const Clock::time_point give_up = Clock::now() + timeout;
  for (;;) {
    const std::string port = ReadFile(p.port_path_);
    if (!port.empty() && port.back() == '\n') {
      p.address_ = absl::StrCat("127.0.0.1:", std::stoi(port));
      return p;
    }
    int status = 0;
    if (waitpid(p.pid_, &status, WNOHANG) == p.pid_) {
      p.pid_ = -1;
      return absl::InternalError(
          absl::StrCat(binary, " exited before serving: ", ReadFile(log_path)));
    }
    if (Clock::now() > give_up) {
      return absl::DeadlineExceededError(
          absl::StrCat(binary, " wrote no port within the timeout: ", ReadFile(log_path)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

PocketdProcess::PocketdProcess(PocketdProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      address_(std::move(other.address_)),
      log_path_(std::move(other.log_path_)),
      port_path_(std::move(other.port_path_)) {}

PocketdProcess::~PocketdProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  if (!port_path_.empty()) unlink(port_path_.c_str());
}

bool PocketdProcess::Signal(int signal_number) const {
  return pid_ > 0 && kill(pid_, signal_number) == 0;
}

int PocketdProcess::WaitExit(std::chrono::milliseconds timeout, int* signal_number) {
  if (signal_number != nullptr) *signal_number = 0;
  if (pid_ <= 0) return -1;
  const Clock::time_point give_up = Clock::now() + timeout;
  for (;;) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status) && signal_number != nullptr) *signal_number = WTERMSIG(status);
      return -1;
    }
    if (Clock::now() > give_up) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      pid_ = -1;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

std::string PocketdProcess::Log() const { return ReadFile(log_path_); }

RssSampler::RssSampler(pid_t pid, std::chrono::milliseconds period) {
  thread_ = std::thread([this, pid, period] {
    while (!stop_.load()) {
      const int64_t rss = ResidentBytes(pid);
      if (rss > 0) {
        ++samples_;
        int64_t seen = peak_.load();
        while (rss > seen && !peak_.compare_exchange_weak(seen, rss)) {
        }
      }
      std::this_thread::sleep_for(period);
    }
  });
}

RssSampler::~RssSampler() { Stop(); }

void RssSampler::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

}  // namespace pocketing::load
