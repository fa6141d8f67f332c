// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd: serves pocketing.v1 until SIGTERM or SIGINT, then drains and exits
// 0. See PocketdUsage() (`pocketd --help`) for the flags. Logs go to stderr.

#include <pthread.h>
#include <signal.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/fast_marcher.h"
#include "server/log_format.h"
#include "server/metrics_http.h"
#include "server/pocketd_flags.h"
#include "server/pocketing_server.h"
#include "spdlog/sinks/stdout_sinks.h"
#include "spdlog/spdlog.h"

namespace {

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

// KeepFreedHeap makes glibc keep the heap a finished job freed for the next
// job, instead of handing it back to the kernel, unless the operator chose
// otherwise through glibc's own environment variables. By default glibc
// maps a large block fresh and unmaps it when freed (the threshold moves
// up only as such blocks are freed) and trims the top of the heap past
// 128 KiB free, so every job faulted its contour and output buffers in
// again: about 1,200 page faults per warm job on Fig. 10 at h = 0.25. With
// blocks up to 64 MiB taken from the heap and up to 256 MiB of free heap
// kept, a warm job takes 26 faults and its contouring 0.025 s instead of
// 0.037 s (measured in-process on the project's VM). The grid arrays are
// mapped by the solver itself: --retain-march-memory keeps those
// (RetainMarchMemory).
void KeepFreedHeap() {
#if defined(__GLIBC__)
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") == nullptr) mallopt(M_MMAP_THRESHOLD, 64 << 20);
  if (std::getenv("MALLOC_TRIM_THRESHOLD_") == nullptr) mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

// IsLoopback reports whether a listen address (host:port) is on loopback
// only.
bool IsLoopback(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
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
  KeepFreedHeap();
  pocketing::RetainMarchMemory(static_cast<size_t>(flags->retain_march_mib) << 20);

  auto logger = spdlog::stderr_logger_mt("pocketd");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %L pocketd] %v");
  spdlog::set_level(spdlog::level::from_str(flags->log_level));
  spdlog::flush_on(spdlog::level::info);
  if (flags->log_format == "json") {
    pocketing::server::SetLogFormat(pocketing::server::LogFormat::kJson);
  }

  // The stop signals and SIGHUP are blocked in every thread (the threads
  // gRPC and the pools start inherit the mask) and the main thread takes
  // them with sigwait once it serves; one that arrives earlier stays pending
  // until then. No handler runs, so nothing needs to be async-signal-safe,
  // and TSan, which defers a handler until its thread leaves a blocking
  // call, has none to defer. SIGHUP re-reads the token file.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGHUP);
  if (pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr) != 0) {
    spdlog::critical("cannot block SIGTERM, SIGINT and SIGHUP");
    return 1;
  }

  absl::StatusOr<std::unique_ptr<PocketingServer>> server = PocketingServer::Start(flags->server);
  if (!server.ok()) {
    spdlog::critical("cannot start: {}", std::string(server.status().message()));
    return 1;
  }
  const PocketingServer& s = **server;
  spdlog::info(
      "listening on {} (workers={} queue={} max_grid_nodes={} max_segments={} "
      "max_request_bytes={} retain_march_memory={}MiB)",
      s.address(), s.pool().workers(), s.pool().queue_capacity(),
      flags->server.limits.max_grid_nodes, flags->server.limits.request.max_segments,
      flags->server.max_request_bytes, flags->retain_march_mib);
  if (s.tls()) {
    spdlog::info("TLS with {} ({}); the files are re-read every {}s", flags->server.tls_cert_file,
                 s.mutual_tls() ? absl::StrCat("client certificates required, CAs in ",
                                               flags->server.tls_client_ca_file)
                                : std::string("no client certificate asked"),
                 flags->server.tls_refresh_interval.count());
  } else if (!IsLoopback(s.address())) {
    spdlog::warn(
        "plaintext on {}, not a loopback address: calls and toolpaths cross the network "
        "unencrypted; give --tls-cert and --tls-key (or keep it behind a TLS proxy)",
        s.address());
  }
  if (!flags->server.auth_tokens_file.empty()) {
    spdlog::info("calls need a bearer token from {} (SIGHUP re-reads it); health and reflection {}",
                 flags->server.auth_tokens_file,
                 flags->server.auth_health ? "need one too" : "stay open");
  }
  std::unique_ptr<pocketing::server::MetricsServer> metrics;
  if (!flags->metrics_listen.empty()) {
    auto started = pocketing::server::MetricsServer::Start(
        flags->metrics_listen, [&s] { return pocketing::server::RenderMetrics(s); });
    if (!started.ok()) {
      spdlog::critical("cannot start: {}", std::string(started.status().message()));
      return 1;
    }
    metrics = *std::move(started);
    const size_t colon = flags->metrics_listen.rfind(':');
    spdlog::info("metrics on http://{}:{}/metrics", flags->metrics_listen.substr(0, colon),
                 metrics->port());
  }
  if (!flags->port_file.empty() && !WritePortFile(flags->port_file, s.port())) {
    spdlog::critical("cannot write the port file {}", flags->port_file);
    return 1;
  }

  int signal_number = 0;
  for (;;) {
    if (sigwait(&stop_signals, &signal_number) != 0) {
      spdlog::critical("waiting for SIGTERM or SIGINT failed; draining now");
      break;
    }
    if (signal_number != SIGHUP) break;
    absl::StatusOr<size_t> reloaded = (*server)->ReloadTokens();
    if (reloaded.ok()) {
      spdlog::info("SIGHUP: {} tokens loaded from {}", *reloaded, flags->server.auth_tokens_file);
    } else {
      spdlog::error("SIGHUP: {}; the tokens in use are kept",
                    std::string(reloaded.status().message()));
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
  metrics.reset();
  server->reset();
  return 0;
}
