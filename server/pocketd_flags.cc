// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/pocketd_flags.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"

namespace pocketing::server {
namespace {

absl::Status Bad(absl::string_view flag, absl::string_view value, absl::string_view want) {
  return absl::InvalidArgumentError(
      absl::StrCat("--", flag, "=", value, ": expected ", want, " (see --help)"));
}

absl::Status ParseU64(absl::string_view flag, absl::string_view value, uint64_t min, uint64_t max,
                      uint64_t* out) {
  uint64_t v = 0;
  if (!absl::SimpleAtoi(value, &v) || v < min || v > max) {
    return Bad(flag, value, absl::StrCat("an integer in [", min, ", ", max, "]"));
  }
  *out = v;
  return absl::OkStatus();
}

absl::Status ParseU32(absl::string_view flag, absl::string_view value, uint32_t min, uint32_t max,
                      uint32_t* out) {
  uint64_t v = 0;
  absl::Status s = ParseU64(flag, value, min, max, &v);
  if (s.ok()) *out = static_cast<uint32_t>(v);
  return s;
}

absl::Status ParseSeconds(absl::string_view flag, absl::string_view value, double min, double max,
                          std::chrono::milliseconds* out) {
  double v = 0.0;
  if (!absl::SimpleAtod(value, &v) || !std::isfinite(v) || v < min || v > max) {
    return Bad(flag, value, absl::StrFormat("seconds in [%g, %g]", min, max));
  }
  *out = std::chrono::milliseconds(static_cast<int64_t>(std::llround(v * 1000.0)));
  return absl::OkStatus();
}

// Flag is one command-line flag: its name, the value shown in the usage,
// its help text and how it stores a value.
struct Flag {
  const char* name;
  const char* value_name;
  std::string help;
  std::function<absl::Status(absl::string_view, PocketdFlags*)> set;
  // boolean: `--name` alone means true (the next argument is not its value).
  bool boolean = false;
};

std::vector<Flag> Flags() {
  const PocketdFlags d;
  std::vector<Flag> flags;
  flags.push_back({"listen", "HOST:PORT",
                   absl::StrCat("address to serve on; port 0 picks a free port (logged as "
                                "\"listening on HOST:PORT\"). Default ",
                                d.server.listen),
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v.empty() || v.find(':') == absl::string_view::npos) {
                       return Bad("listen", v, "HOST:PORT");
                     }
                     f->server.listen = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"workers", "N",
                   "solver threads: jobs that run at once. Default 0: one per hardware thread",
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseU32("workers", v, 0, 1024, &f->server.workers);
                   }});
  flags.push_back({"queue", "N",
                   absl::StrCat("jobs that may wait beyond the running ones; more are refused "
                                "with RESOURCE_EXHAUSTED. Default ",
                                d.server.queue_capacity),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseU32("queue", v, 0, 1000000, &f->server.queue_capacity);
                   }});
  flags.push_back({"max-grid-nodes", "N",
                   absl::StrCat("largest grid (width * height) a job may use; larger explicit "
                                "grids are refused with RESOURCE_EXHAUSTED before anything is "
                                "allocated. Default ",
                                d.server.limits.max_grid_nodes),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseU64("max-grid-nodes", v, 16, uint64_t{1} << 40,
                                     &f->server.limits.max_grid_nodes);
                   }});
  flags.push_back({"max-segments", "N",
                   absl::StrCat("most segment pieces a pocket may have (a polyline counts one "
                                "per piece). Default ",
                                d.server.limits.request.max_segments),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseU32("max-segments", v, 1, 10000000,
                                     &f->server.limits.request.max_segments);
                   }});
  flags.push_back(
      {"max-request-bytes", "N",
       absl::StrCat("largest request message accepted. Default ", d.server.max_request_bytes),
       [](absl::string_view v, PocketdFlags* f) {
         return ParseU64("max-request-bytes", v, 1024, std::numeric_limits<int32_t>::max(),
                         &f->server.max_request_bytes);
       }});
  flags.push_back({"grace", "SECONDS",
                   absl::StrCat("on SIGTERM or SIGINT, how long running and queued jobs may go "
                                "on before they are cancelled (UNAVAILABLE). Default ",
                                d.grace.count() / 1000.0),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseSeconds("grace", v, 0.0, 86400.0, &f->grace);
                   }});
  flags.push_back({"stall-timeout", "SECONDS",
                   absl::StrCat("a job whose client reads nothing for this long is cancelled. "
                                "Default ",
                                d.server.stall_timeout.count() / 1000.0),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseSeconds("stall-timeout", v, 0.001, 86400.0,
                                         &f->server.stall_timeout);
                   }});
  flags.push_back({"retain-march-memory", "MIB",
                   absl::StrCat("MiB of finished jobs' grid arrays (13 bytes per node for the "
                                "exact scheme) kept mapped for later jobs, which then skip the "
                                "kernel's zeroing of fresh pages; 0 returns every job's arrays "
                                "when it ends. Default ",
                                d.retain_march_mib),
                   [](absl::string_view v, PocketdFlags* f) {
                     return ParseU64("retain-march-memory", v, 0, uint64_t{1} << 24,
                                     &f->retain_march_mib);
                   }});
  flags.push_back(
      {"log-level", "LEVEL", "trace, debug, info, warn, error, critical or off. Default info",
       [](absl::string_view v, PocketdFlags* f) {
         for (const char* level : {"trace", "debug", "info", "warn", "error", "critical", "off"}) {
           if (v == level) {
             f->log_level = std::string(v);
             return absl::OkStatus();
           }
         }
         return Bad("log-level", v, "one of trace, debug, info, warn, error, critical, off");
       }});
  flags.push_back({"log-format", "text|json",
                   "text: one readable line per event; json: one JSON object per line (time, "
                   "level, and the job start and end lines' fields: job, client, label, grid, "
                   "levels, timings, outcome). Default text",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v != "text" && v != "json") return Bad("log-format", v, "text or json");
                     f->log_format = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"tls-cert", "FILE",
                   "serve TLS with this PEM certificate chain (with --tls-key); re-read when it "
                   "changes. Default: none (plaintext, with a warning unless the address is "
                   "loopback)",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v.empty()) return Bad("tls-cert", v, "a PEM file");
                     f->server.tls_cert_file = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"tls-key", "FILE", "the PEM private key of --tls-cert. Default: none",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v.empty()) return Bad("tls-key", v, "a PEM file");
                     f->server.tls_key_file = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"tls-client-ca", "FILE",
                   "mutual TLS: refuse at the handshake every client without a certificate "
                   "signed by a CA in this PEM file (needs --tls-cert). Default: none",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v.empty()) return Bad("tls-client-ca", v, "a PEM file");
                     f->server.tls_client_ca_file = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"tls-refresh", "SECONDS",
                   absl::StrCat("how often the TLS files are checked for changes (a renewed "
                                "certificate is used by new connections). Default ",
                                d.server.tls_refresh_interval.count()),
                   [](absl::string_view v, PocketdFlags* f) {
                     uint32_t seconds = 0;
                     absl::Status s = ParseU32("tls-refresh", v, 1, 86400, &seconds);
                     if (s.ok()) f->server.tls_refresh_interval = std::chrono::seconds(seconds);
                     return s;
                   }});
  flags.push_back(
      {"auth-tokens", "FILE",
       "calls need `authorization: Bearer <token>` with a token of FILE, else "
       "UNAUTHENTICATED (health and reflection stay open unless --auth-health). One `TOKEN NAME "
       "[max_running=N] [max_queued=N]` per line, # comments; re-read on SIGHUP. "
       "Default: none (every caller is let in)",
       [](absl::string_view v, PocketdFlags* f) {
         if (v.empty()) return Bad("auth-tokens", v, "a token file");
         f->server.auth_tokens_file = std::string(v);
         return absl::OkStatus();
       }});
  Flag auth_health{"auth-health", "true|false",
                   "grpc.health.v1 and server reflection need a token too (UNAUTHENTICATED "
                   "without one; needs --auth-tokens). `--auth-health` alone is true. Default "
                   "false: they stay open, for probes",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v != "true" && v != "false") return Bad("auth-health", v, "true or false");
                     f->server.auth_health = v == "true";
                     return absl::OkStatus();
                   }};
  auth_health.boolean = true;
  flags.push_back(std::move(auth_health));
  flags.push_back({"metrics-listen", "HOST:PORT",
                   "serve Prometheus metrics (GET /metrics, plain HTTP) on this address; port 0 "
                   "picks a free port (logged as \"metrics on\"). Default: none",
                   [](absl::string_view v, PocketdFlags* f) {
                     if (v.empty() || v.find(':') == absl::string_view::npos) {
                       return Bad("metrics-listen", v, "HOST:PORT");
                     }
                     f->metrics_listen = std::string(v);
                     return absl::OkStatus();
                   }});
  flags.push_back({"port-file", "PATH",
                   "write the bound port to PATH (one line) once serving. Default: none",
                   [](absl::string_view v, PocketdFlags* f) {
                     f->port_file = std::string(v);
                     return absl::OkStatus();
                   }});
  return flags;
}

}  // namespace

absl::StatusOr<PocketdFlags> ParsePocketdFlags(const std::vector<std::string>& args) {
  const std::vector<Flag> flags = Flags();
  PocketdFlags out;
  for (size_t i = 0; i < args.size(); ++i) {
    absl::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      out.help = true;
      continue;
    }
    if (arg.substr(0, 2) != "--") {
      return absl::InvalidArgumentError(absl::StrCat("unexpected argument '", arg, "'"));
    }
    arg.remove_prefix(2);
    absl::string_view name = arg;
    absl::string_view value;
    bool has_value = false;
    if (const size_t eq = arg.find('='); eq != absl::string_view::npos) {
      name = arg.substr(0, eq);
      value = arg.substr(eq + 1);
      has_value = true;
    }
    const Flag* flag = nullptr;
    for (const Flag& f : flags) {
      if (name == f.name) flag = &f;
    }
    if (flag == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name, " (see --help)"));
    }
    if (!has_value && flag->boolean) {
      value = "true";
    } else if (!has_value) {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(absl::StrCat("--", name, " needs a value"));
      }
      value = args[++i];
    }
    if (absl::Status s = flag->set(value, &out); !s.ok()) return s;
  }
  return out;
}

std::string PocketdUsage() {
  std::string usage =
      "pocketd: the pocketing.v1 gRPC service (contour-parallel pocket toolpaths by fast "
      "marching).\n\nUsage: pocketd [--flag=value ...]\n\nFlags:\n";
  for (const Flag& f : Flags()) {
    absl::StrAppend(&usage, absl::StrFormat("  --%s=%s\n      %s\n", f.name, f.value_name, f.help));
  }
  absl::StrAppend(&usage,
                  "  --help\n      print this text and exit\n\n"
                  "Serves pocketing.v1.PocketingService, grpc.health.v1.Health (NOT_SERVING while "
                  "draining) and server reflection. SIGTERM or SIGINT drains: new jobs get "
                  "UNAVAILABLE, accepted jobs run within --grace, the rest are cancelled, exit "
                  "0. SIGHUP re-reads --auth-tokens (a bad file keeps the tokens in use).\n");
  return usage;
}

}  // namespace pocketing::server
