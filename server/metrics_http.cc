// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/metrics_http.h"

#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "civetweb.h"
#include "core/toolpath.h"

namespace pocketing::server {
namespace {

// LabelValue escapes a label value (backslash, quote, newline).
std::string LabelValue(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

void Family(std::string* out, const char* name, const char* type, const char* help) {
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type, "\n");
}

void Sample(std::string* out, const char* name, const std::string& labels, uint64_t value) {
  absl::StrAppend(out, name, labels.empty() ? "" : absl::StrCat("{", labels, "}"), " ", value,
                  "\n");
}

// ProcStatus reads a "Key:   value kB" field of /proc/self/status (0 when
// absent).
uint64_t ProcStatus(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) != 0) continue;
    std::vector<std::string> words =
        absl::StrSplit(line.substr(key.size() + 1), ' ', absl::SkipWhitespace());
    uint64_t v = 0;
    if (!words.empty() && absl::SimpleAtoi(words[0], &v)) {
      return words.size() > 1 && words[1] == "kB" ? v * 1024 : v;
    }
  }
  return 0;
}

}  // namespace

std::string RenderMetrics(const PocketingServer& server) {
  const ServiceStats s = server.service().stats();
  std::string out;
  Family(&out, "pocketing_jobs_accepted_total", "counter",
         "Jobs that passed validation and admission.");
  Sample(&out, "pocketing_jobs_accepted_total", "", s.accepted);
  Family(&out, "pocketing_jobs_total", "counter", "Accepted jobs that ended, by outcome.");
  for (const auto& [outcome, n] :
       std::vector<std::pair<const char*, uint64_t>>{{"completed", s.completed},
                                                     {"client_cancelled", s.client_cancelled},
                                                     {"deadline_exceeded", s.deadline_exceeded},
                                                     {"client_stalled", s.client_stalled},
                                                     {"shutdown_cancelled", s.shutdown_cancelled},
                                                     {"failed", s.failed}}) {
    Sample(&out, "pocketing_jobs_total", absl::StrCat("outcome=\"", outcome, "\""), n);
  }
  Family(&out, "pocketing_refusals_total", "counter", "Calls refused before a job ran, by reason.");
  for (const auto& [reason, n] : std::vector<std::pair<const char*, uint64_t>>{
           {"invalid_argument", s.rejected_invalid},
           {"grid_too_large", s.rejected_too_large},
           {"queue_full", s.rejected_queue_full},
           {"draining", s.rejected_draining},
           {"unauthenticated", s.rejected_unauthenticated},
           {"client_limit", s.rejected_client_limit}}) {
    Sample(&out, "pocketing_refusals_total", absl::StrCat("reason=\"", reason, "\""), n);
  }
  Family(&out, "pocketing_jobs_by_scheme_total", "counter", "Accepted jobs by solver scheme.");
  for (size_t i = 0; i < s.accepted_by_scheme.size(); ++i) {
    Sample(&out, "pocketing_jobs_by_scheme_total",
           absl::StrCat("scheme=\"", SchemeName(static_cast<Scheme>(i)), "\""),
           s.accepted_by_scheme[i]);
  }
  Family(&out, "pocketing_streamed_bytes_total", "counter",
         "Serialized response messages written to clients, in bytes (gRPC's framing and "
         "compression not counted).");
  Sample(&out, "pocketing_streamed_bytes_total", "", s.bytes_streamed);
  Family(&out, "pocketing_jobs_running", "gauge", "Jobs running on the workers now.");
  Sample(&out, "pocketing_jobs_running", "", server.pool().running());
  Family(&out, "pocketing_jobs_queued", "gauge", "Jobs waiting for a worker now.");
  Sample(&out, "pocketing_jobs_queued", "", server.pool().waiting());
  Family(&out, "pocketing_workers", "gauge", "Solver threads (--workers).");
  Sample(&out, "pocketing_workers", "", server.pool().workers());
  Family(&out, "pocketing_queue_capacity", "gauge", "Jobs that may wait (--queue).");
  Sample(&out, "pocketing_queue_capacity", "", server.pool().queue_capacity());
  Family(&out, "pocketing_client_jobs_total", "counter",
         "Jobs of each token's client, by outcome (accepted, completed, client_limit).");
  for (const auto& [client, counts] : server.service().client_stats()) {
    const std::string c = absl::StrCat("client=\"", LabelValue(client), "\",outcome=");
    Sample(&out, "pocketing_client_jobs_total", c + "\"accepted\"", counts.accepted);
    Sample(&out, "pocketing_client_jobs_total", c + "\"completed\"", counts.completed);
    Sample(&out, "pocketing_client_jobs_total", c + "\"client_limit\"", counts.client_limit);
  }
  const PocketingService& service = server.service();
  for (const auto& [name, help, histogram] :
       std::vector<std::tuple<const char*, const char*, const Histogram*>>{
           {"pocketing_queue_wait_seconds", "Seconds an accepted job waited for a worker.",
            &service.queue_wait_seconds()},
           {"pocketing_first_level_seconds", "Seconds from admission to the first level streamed.",
            &service.first_level_seconds()},
           {"pocketing_job_seconds", "Seconds a job ran on its worker.", &service.job_seconds()},
           {"pocketing_grid_nodes", "Grid nodes of each job that ran.", &service.grid_nodes()}}) {
    Family(&out, name, "histogram", help);
    const Histogram::Snapshot h = histogram->snapshot();
    for (size_t i = 0; i < h.bounds.size(); ++i) {
      absl::StrAppend(&out, name, "_bucket{le=\"", h.bounds[i], "\"} ", h.cumulative[i], "\n");
    }
    absl::StrAppend(&out, name, "_bucket{le=\"+Inf\"} ", h.count, "\n", name, "_sum ", h.sum, "\n",
                    name, "_count ", h.count, "\n");
  }
  Family(&out, "process_resident_memory_bytes", "gauge", "Resident memory (VmRSS).");
  Sample(&out, "process_resident_memory_bytes", "", ProcStatus("VmRSS"));
  Family(&out, "process_threads", "gauge", "Threads of the process.");
  Sample(&out, "process_threads", "", ProcStatus("Threads"));
  return out;
}

absl::StatusOr<std::unique_ptr<MetricsServer>> MetricsServer::Start(
    const std::string& listen, std::function<std::string()> render) {
  static const unsigned initialized = mg_init_library(0);
  (void)initialized;
  std::unique_ptr<MetricsServer> m(new MetricsServer());
  m->render_ = std::move(render);
  const char* options[] = {"listening_ports", listen.c_str(), "num_threads", "2", nullptr};
  mg_callbacks callbacks{};
  m->context_ = mg_start(&callbacks, m.get(), options);
  if (m->context_ == nullptr) {
    return absl::UnavailableError(
        absl::StrCat("--metrics-listen=", listen, ": cannot listen (address in use or not valid)"));
  }
  mg_set_request_handler(m->context_, "/metrics$", &MetricsServer::Handle, m.get());
  mg_server_port ports[4] = {};
  const int n = mg_get_server_ports(m->context_, 4, ports);
  if (n < 1) return absl::InternalError("the metrics server has no port");
  m->port_ = ports[0].port;
  return m;
}

MetricsServer::~MetricsServer() {
  if (context_ != nullptr) mg_stop(context_);
}

int MetricsServer::Handle(mg_connection* connection, void* self) {
  const mg_request_info* request = mg_get_request_info(connection);
  if (request == nullptr || std::string(request->request_method) != "GET") {
    mg_send_http_error(connection, 405, "only GET");
    return 405;
  }
  const std::string body = static_cast<MetricsServer*>(self)->render_();
  mg_printf(connection,
            "HTTP/1.1 200 OK\r\nContent-Type: text/plain; version=0.0.4; charset=utf-8\r\n"
            "Content-Length: %zu\r\nConnection: close\r\n\r\n",
            body.size());
  mg_write(connection, body.data(), body.size());
  return 200;
}

}  // namespace pocketing::server
