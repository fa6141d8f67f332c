// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// load_generator: drives a pocketd on loopback with C concurrent streams for
// a bounded time, accounts for every call (load_client.h), reports latency
// percentiles and jobs per second, and samples the server's resident memory,
// which must stay under
//
//   idle RSS + workers * max_grid_nodes * bytes_per_node
//            + (workers + queue) * kPerJobBytes + kSlackBytes
//
// (a running job holds its grid's solver state; a queued one only its
// prepared pocket and at most max_unsent_levels unsent levels). Exit status
// 0 when every call is accounted for and the memory stayed under the bound.
//
//   load_generator --pocketd=build/server/pocketd --streams=8 --seconds=60
//       --workers=2 --queue=8 --max-grid-nodes=1048576    (one line)
//
// --calibrate instead runs one large job at a time on a one-worker pocketd
// and prints the resident bytes per grid node it costs (the figure behind
// --bytes-per-node). --target=HOST:PORT drives a running server instead
// (no memory check unless --pid is given).

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "google/protobuf/util/json_util.h"
#include "tests/load/load_client.h"
#include "tests/load/pocketd_process.h"

namespace {

using pocketing::load::LoadOptions;
using pocketing::load::LoadReport;

// kDefaultBytesPerNode bounds the resident memory a running job costs per
// grid node (measured with --calibrate: see docs/reliability.md ("Load"); the bound
// leaves room above the measurement).
constexpr double kDefaultBytesPerNode = 64.0;
// kPerJobBytes bounds what a running or queued job holds besides its grid.
constexpr int64_t kPerJobBytes = int64_t{2} << 20;
// kSlackBytes covers gRPC's buffers, thread stacks and allocator slack.
constexpr int64_t kSlackBytes = int64_t{96} << 20;

struct Flags {
  std::string pocketd;
  std::string target;
  int pid = 0;
  uint32_t streams = 4;
  double seconds = 10;
  double deadline = 60;
  uint32_t workers = 2;
  uint32_t queue = 8;
  uint64_t max_grid_nodes = uint64_t{1} << 20;
  uint32_t weight_small = 5, weight_islands = 3, weight_large = 2, weight_invalid = 1;
  uint32_t weight_file = 0;
  std::string request;
  double cancel_fraction = 0.05;
  double bytes_per_node = kDefaultBytesPerNode;
  bool calibrate = false;
  std::string log = "/tmp/load_generator_pocketd.log";
};

const char kUsage[] =
    "usage: load_generator (--pocketd=PATH | --target=HOST:PORT [--pid=PID]) [flags]\n"
    "  --streams=C           concurrent streams (4)\n"
    "  --seconds=T           how long new calls start (10)\n"
    "  --deadline=S          deadline of every call, seconds (60)\n"
    "  --workers=W --queue=Q --max-grid-nodes=N   the spawned pocketd's flags (2, 8, 2^20);\n"
    "                        with --target, the server's, for the memory bound\n"
    "  --mix=small:5,islands:3,large:2,invalid:1  relative weights of the job kinds\n"
    "                        (kinds not named keep these weights; file: --request)\n"
    "  --request=FILE.json   the job of kind \"file\" (proto3 JSON, e.g.\n"
    "                        examples/fig10_two_islands.json); sets file:1 unless --mix says\n"
    "  --cancel-fraction=F   share of calls cancelled after their first level (0.05)\n"
    "  --bytes-per-node=B    resident bytes a running job may cost per grid node (64)\n"
    "  --calibrate           measure bytes per grid node instead of a load run\n"
    "  --log=PATH            the spawned pocketd's stderr\n";

bool ParseFlags(int argc, char** argv, Flags* f) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : arg.substr(eq + 1);
    bool ok = true;
    if (name == "--pocketd") {
      f->pocketd = value;
    } else if (name == "--target") {
      f->target = value;
    } else if (name == "--pid") {
      ok = absl::SimpleAtoi(value, &f->pid);
    } else if (name == "--streams") {
      ok = absl::SimpleAtoi(value, &f->streams) && f->streams > 0;
    } else if (name == "--seconds") {
      ok = absl::SimpleAtod(value, &f->seconds) && f->seconds > 0;
    } else if (name == "--deadline") {
      ok = absl::SimpleAtod(value, &f->deadline) && f->deadline > 0;
    } else if (name == "--workers") {
      ok = absl::SimpleAtoi(value, &f->workers) && f->workers > 0;
    } else if (name == "--queue") {
      ok = absl::SimpleAtoi(value, &f->queue);
    } else if (name == "--max-grid-nodes") {
      ok = absl::SimpleAtoi(value, &f->max_grid_nodes) && f->max_grid_nodes >= 16;
    } else if (name == "--cancel-fraction") {
      ok = absl::SimpleAtod(value, &f->cancel_fraction);
    } else if (name == "--bytes-per-node") {
      ok = absl::SimpleAtod(value, &f->bytes_per_node) && f->bytes_per_node > 0;
    } else if (name == "--calibrate") {
      f->calibrate = true;
    } else if (name == "--request") {
      f->request = value;
    } else if (name == "--log") {
      f->log = value;
    } else if (name == "--mix") {
      for (const absl::string_view part : absl::StrSplit(value, ',')) {
        const std::vector<std::string> kv = absl::StrSplit(part, ':');
        uint32_t w = 0;
        if (kv.size() != 2 || !absl::SimpleAtoi(kv[1], &w)) {
          ok = false;
        } else if (kv[0] == "small") {
          f->weight_small = w;
        } else if (kv[0] == "islands") {
          f->weight_islands = w;
        } else if (kv[0] == "large") {
          f->weight_large = w;
        } else if (kv[0] == "invalid") {
          f->weight_invalid = w;
        } else if (kv[0] == "file") {
          f->weight_file = w;
        } else {
          ok = false;
        }
      }
    } else {
      ok = false;
    }
    if (!ok) {
      std::fprintf(stderr, "load_generator: bad flag %s\n%s", arg.c_str(), kUsage);
      return false;
    }
  }
  if (f->pocketd.empty() == f->target.empty()) {
    std::fprintf(stderr, "load_generator: give one of --pocketd or --target\n%s", kUsage);
    return false;
  }
  return true;
}

std::vector<std::string> PocketdArgs(const Flags& f) {
  return {absl::StrCat("--workers=", f.workers), absl::StrCat("--queue=", f.queue),
          absl::StrCat("--max-grid-nodes=", f.max_grid_nodes), "--grace=30", "--log-level=warn"};
}

double MiB(int64_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

// Calibrate runs large jobs one at a time on a one-worker pocketd and
// reports the peak resident memory above idle per grid node.
int Calibrate(Flags f) {
  f.workers = 1;
  f.queue = 0;
  absl::StatusOr<pocketing::load::PocketdProcess> server = pocketing::load::PocketdProcess::Start(
      f.pocketd, PocketdArgs(f), f.log, std::chrono::seconds(30));
  if (!server.ok()) {
    std::fprintf(stderr, "load_generator: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int64_t idle = pocketing::load::ResidentBytes(server->pid());
  pocketing::load::RssSampler sampler(server->pid(), std::chrono::milliseconds(2));
  LoadOptions options;
  options.address = server->address();
  options.streams = 1;
  options.duration = std::chrono::milliseconds(static_cast<int64_t>(f.seconds * 1000));
  options.weight_small = options.weight_islands = options.weight_invalid = 0;
  options.weight_large = 1;
  options.large_grid_nodes = f.max_grid_nodes;
  const LoadReport report = pocketing::load::RunLoad(options);
  sampler.Stop();
  std::fputs(pocketing::load::FormatReport(report).c_str(), stdout);
  // The large job's grid: (ceil(100 / h) + 5)^2 <= max_grid_nodes nodes.
  const double nodes = static_cast<double>(f.max_grid_nodes);
  std::printf(
      "calibration: idle RSS %.1f MiB, peak %.1f MiB over %d samples; one job of <= %.0f grid "
      "nodes costs %.1f bytes per node\n",
      MiB(idle), MiB(sampler.peak_bytes()), static_cast<int>(sampler.samples()), nodes,
      static_cast<double>(sampler.peak_bytes() - idle) / nodes);
  server->Signal(SIGTERM);
  return server->WaitExit(std::chrono::seconds(60)) == 0 && report.violations.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Flags f;
  if (!ParseFlags(argc, argv, &f)) return 2;
  if (f.calibrate) {
    if (f.pocketd.empty()) {
      std::fprintf(stderr, "load_generator: --calibrate needs --pocketd\n");
      return 2;
    }
    return Calibrate(f);
  }

  std::optional<pocketing::load::PocketdProcess> server;
  LoadOptions options;
  pid_t pid = f.pid;
  if (!f.pocketd.empty()) {
    absl::StatusOr<pocketing::load::PocketdProcess> started =
        pocketing::load::PocketdProcess::Start(f.pocketd, PocketdArgs(f), f.log,
                                               std::chrono::seconds(30));
    if (!started.ok()) {
      std::fprintf(stderr, "load_generator: %s\n", std::string(started.status().message()).c_str());
      return 1;
    }
    server.emplace(std::move(*started));
    options.address = server->address();
    pid = server->pid();
  } else {
    options.address = f.target;
  }
  options.streams = f.streams;
  options.duration = std::chrono::milliseconds(static_cast<int64_t>(f.seconds * 1000));
  options.call_deadline = std::chrono::milliseconds(static_cast<int64_t>(f.deadline * 1000));
  options.weight_small = f.weight_small;
  options.weight_islands = f.weight_islands;
  options.weight_large = f.weight_large;
  options.weight_invalid = f.weight_invalid;
  if (!f.request.empty()) {
    std::ifstream in(f.request);
    std::stringstream text;
    text << in.rdbuf();
    if (!in ||
        !google::protobuf::util::JsonStringToMessage(text.str(), &options.file_request).ok()) {
      std::fprintf(stderr, "load_generator: %s is not a request in the proto3 JSON mapping\n",
                   f.request.c_str());
      return 2;
    }
    options.weight_file = f.weight_file > 0 ? f.weight_file : 1;
  } else if (f.weight_file > 0) {
    std::fprintf(stderr, "load_generator: --mix=file:N needs --request\n");
    return 2;
  }
  options.cancel_fraction = f.cancel_fraction;
  options.large_grid_nodes = f.max_grid_nodes;

  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int64_t idle = pid > 0 ? pocketing::load::ResidentBytes(pid) : -1;
  std::optional<pocketing::load::RssSampler> sampler;
  if (pid > 0) sampler.emplace(pid, std::chrono::milliseconds(10));
  std::printf("load: %u streams for %.1f s on %s (workers %u, queue %u, max grid nodes %llu)\n",
              f.streams, f.seconds, options.address.c_str(), f.workers, f.queue,
              static_cast<unsigned long long>(f.max_grid_nodes));
  const LoadReport report = pocketing::load::RunLoad(options);
  if (sampler) sampler->Stop();
  std::fputs(pocketing::load::FormatReport(report).c_str(), stdout);

  bool ok = report.violations.empty() && report.hung == 0;
  if (pid > 0) {
    const int64_t bound =
        idle +
        static_cast<int64_t>(f.workers * static_cast<double>(f.max_grid_nodes) * f.bytes_per_node) +
        (f.workers + f.queue) * kPerJobBytes + kSlackBytes;
    const bool under = sampler->peak_bytes() <= bound;
    std::printf(
        "server RSS: idle %.1f MiB, peak %.1f MiB (%llu samples), bound %.1f MiB = idle + %u "
        "workers x %llu nodes x %.0f B + %u jobs x %.0f MiB + %.0f MiB: %s\n",
        MiB(idle), MiB(sampler->peak_bytes()), static_cast<unsigned long long>(sampler->samples()),
        MiB(bound), f.workers, static_cast<unsigned long long>(f.max_grid_nodes), f.bytes_per_node,
        f.workers + f.queue, MiB(kPerJobBytes), MiB(kSlackBytes), under ? "under" : "OVER");
    ok = ok && under;
  }
  if (server) {
    server->Signal(SIGTERM);
    const int exit_status = server->WaitExit(std::chrono::seconds(60));
    std::printf("pocketd exit status after SIGTERM: %d\n", exit_status);
    ok = ok && exit_status == 0;
  }
  std::printf("load_generator: %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
