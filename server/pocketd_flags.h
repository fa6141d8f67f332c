// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd_flags.h: pocketd's command line. Each flag is `--name=value` or
// `--name value`; PocketdUsage() documents every one (what `--help` prints).
// Abseil's flag library needs identifiers for names; pocketd's flags are
// dashed (`--max-grid-nodes`), hence this small parser.

#ifndef POCKETING_SERVER_POCKETD_FLAGS_H_
#define POCKETING_SERVER_POCKETD_FLAGS_H_

#include <chrono>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/pocketing_server.h"

namespace pocketing::server {

// PocketdFlags is a parsed command line. A boolean flag (--auth-health) is
// `--name` (true) or `--name=true|false`; it never takes the next argument.
struct PocketdFlags {
  ServerOptions server;
  // grace: how long a drain (SIGTERM, SIGINT) lets accepted jobs run.
  std::chrono::milliseconds grace{30000};
  // log_level: trace, debug, info, warn, error, critical or off.
  std::string log_level = "info";
  // log_format: "text" (one readable line per event) or "json" (one JSON
  // object per line: log_format.h).
  std::string log_format = "text";
  // retain_march_mib: MiB of finished jobs' grid arrays kept mapped for
  // later jobs (RetainMarchMemory, core/fast_marcher.h); 0 keeps none.
  uint64_t retain_march_mib = 512;
  // metrics_listen: when not empty, host:port of the Prometheus endpoint
  // (GET /metrics; port 0 picks a free port, logged).
  std::string metrics_listen;
  // port_file: when not empty, the bound port is written there (one line).
  std::string port_file;
  // help: --help was given; print PocketdUsage() and exit 0.
  bool help = false;
};

// ParsePocketdFlags parses argv[1..argc-1]. Returns InvalidArgument naming the
// flag for an unknown flag, a missing value or a value out of range.
absl::StatusOr<PocketdFlags> ParsePocketdFlags(const std::vector<std::string>& args);

// PocketdUsage returns the --help text: every flag, its meaning and default.
std::string PocketdUsage();

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_POCKETD_FLAGS_H_
