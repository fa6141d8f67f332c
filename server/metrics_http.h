// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// metrics_http.h: pocketd's Prometheus endpoint (--metrics-listen): GET
// /metrics on a small HTTP server from Debian's civetweb (MIT), answering
// with the text exposition format RenderMetrics writes.

#ifndef POCKETING_SERVER_METRICS_HTTP_H_
#define POCKETING_SERVER_METRICS_HTTP_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/pocketing_server.h"

struct mg_context;
struct mg_connection;

namespace pocketing::server {

// RenderMetrics returns the Prometheus text exposition (version 0.0.4) of
// `server`: jobs by outcome and by scheme, bytes streamed, refusals by
// reason, running and queued jobs,
// workers and queue capacity, per-client job counts, and the process's
// resident memory and threads.
std::string RenderMetrics(const PocketingServer& server);

// MetricsServer serves GET /metrics with what `render` returns (called on
// civetweb's threads, so it must be thread-safe). Other paths get 404.
class MetricsServer {
 public:
  // Start listens on `listen` (host:port; port 0 picks a free port) or
  // returns why it cannot.
  static absl::StatusOr<std::unique_ptr<MetricsServer>> Start(const std::string& listen,
                                                              std::function<std::string()> render);

  // ~MetricsServer stops the HTTP server (waiting for requests in progress).
  ~MetricsServer();

  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;

  // port returns the bound port.
  int port() const { return port_; }

 private:
  MetricsServer() = default;
  static int Handle(mg_connection* connection, void* self);

  std::function<std::string()> render_;
  mg_context* context_ = nullptr;
  int port_ = 0;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_METRICS_HTTP_H_
