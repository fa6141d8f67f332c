// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd: serves pocketing.v1 until SIGTERM or SIGINT, then drains and exits
// 0. See PocketdUsage() (`pocketd --help`) for the flags. Logs go to stderr.

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "server/pocketd_flags.h"
#include "server/pocketing_server.h"
#include "spdlog/sinks/stdout_sinks.h"
#include "spdlog/spdlog.h"

namespace {

// g_signal_pipe: OnStopSignal writes to [1], main reads [0].
int g_signal_pipe[2] = {-1, -1};

// OnStopSignal is the SIGTERM and SIGINT handler (async-signal-safe: one
// write, errno preserved).
void OnStopSignal(int signal_number) {
  const int saved_errno = errno;
  const unsigned char byte = static_cast<unsigned char>(signal_number);
  [[maybe_unused]] const ssize_t n = write(g_signal_pipe[1], &byte, 1);
  errno = saved_errno;
}

// WritePortFile writes `port` to `path` atomically (a temporary, then rename),
// so a reader never sees a partial file.
bool WritePortFile(const std::string& path, int port) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    if (!(out << port << '\n')) return false;
  }
  return std::rename(temporary.c_str(), path.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  using pocketing::server::PocketdFlags;
  using pocketing::server::PocketingServer;

  const std::vector<std::string> args(argv + 1, argv + argc);
  absl::StatusOr<PocketdFlags> flags = pocketing::server::ParsePocketdFlags(args);
  if (!flags.ok()) {
    std::fprintf(stderr, "pocketd: %s\n", std::string(flags.status().message()).c_str());
    return 2;
  }
  if (flags->help) {
    std::fputs(pocketing::server::PocketdUsage().c_str(), stdout);
    return 0;
  }

  auto logger = spdlog::stderr_logger_mt("pocketd");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %L pocketd] %v");
  spdlog::set_level(spdlog::level::from_str(flags->log_level));
  spdlog::flush_on(spdlog::level::info);

  // The stop signals are caught by a handler that writes the signal number to
  // a pipe, which the main thread reads: it works whichever thread the kernel
  // delivers the signal to (libraries may start threads before main).
  if (pipe2(g_signal_pipe, O_CLOEXEC) != 0) {
    spdlog::critical("cannot create the signal pipe");
    return 1;
  }
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);

  absl::StatusOr<std::unique_ptr<PocketingServer>> server = PocketingServer::Start(flags->server);
  if (!server.ok()) {
    spdlog::critical("cannot start: {}", std::string(server.status().message()));
    return 1;
  }
  const PocketingServer& s = **server;
  spdlog::info(
      "listening on {} (workers={} queue={} max_grid_nodes={} max_segments={} "
      "max_request_bytes={})",
      s.address(), s.pool().workers(), s.pool().queue_capacity(),
      flags->server.limits.max_grid_nodes, flags->server.limits.request.max_segments,
      flags->server.max_request_bytes);
  if (!flags->port_file.empty() && !WritePortFile(flags->port_file, s.port())) {
    spdlog::critical("cannot write the port file {}", flags->port_file);
    return 1;
  }

  unsigned char signal_number = 0;
  while (read(g_signal_pipe[0], &signal_number, 1) != 1) {
    if (errno != EINTR) {
      spdlog::critical("reading the signal pipe failed; draining now");
      break;
    }
  }
  spdlog::info("{}: draining (grace {:.3f}s): new jobs get UNAVAILABLE, health NOT_SERVING",
               signal_number == SIGTERM ? "SIGTERM" : "SIGINT", flags->grace.count() / 1000.0);
  const pocketing::server::DrainReport report = (*server)->Drain(flags->grace);
  const pocketing::server::ServiceStats stats = s.service().stats();
  spdlog::info(
      "stopped after {:.3f}s: {} jobs cancelled at the end of the grace period; "
      "since start: {} accepted, {} completed",
      report.seconds, report.cancelled, stats.accepted, stats.completed);
  server->reset();
  return 0;
}
