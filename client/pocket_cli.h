// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocket_cli.h: the `pocket` command (client/pocket_main.cc is its main):
//
//   pocket generate --input FILE [--server HOST:PORT] [--output FILE.jsonl]
//                   [--svg FILE.svg] [--gcode FILE.nc] [job, drawing, G-code,
//                   picture and connection flags]
//   pocket info     --server HOST:PORT [--timeout SECONDS] [--json]
//   pocket health   --server HOST:PORT [--service NAME] [--timeout SECONDS]
//
// PocketUsage() (`pocket --help`) documents every command and flag. A
// drawing with several disjoint pockets is one job per pocket, run one after
// the other; the JSON lines hold every job's events in job order (each job's
// stream starts with its JobAccepted and ends with its JobSummary, and the
// job ids tell them apart), the SVG picture and the G-code program hold
// every pocket (client/svg_output.h RenderToolpathsSvg, client/gcode_output.h
// WriteGcodeJobs).
//
// Exit status: 0 success (health: SERVING); 1 a job or a call failed (the
// status code and every field violation are printed; health: not SERVING or
// no answer); 2 a usage error or an input file that cannot be read.

#ifndef POCKETING_CLIENT_POCKET_CLI_H_
#define POCKETING_CLIENT_POCKET_CLI_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/drawing.h"
#include "client/gcode_output.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// kPocketExitOk, kPocketExitFailed and kPocketExitUsage are the exit
// statuses above.
inline constexpr int kPocketExitOk = 0;
inline constexpr int kPocketExitFailed = 1;
inline constexpr int kPocketExitUsage = 2;

// PocketCommand is what `pocket` was asked to do.
enum class PocketCommand { kHelp, kGenerate, kInfo, kHealth };

// PocketInvocation is a parsed command line. Optional job fields are set
// only when their flag was given; they then override the input's value.
struct PocketInvocation {
  PocketCommand command = PocketCommand::kHelp;

  // generate: files.
  std::string input;
  std::string output_jsonl;  // "-": standard output
  std::string svg;
  std::string gcode;
  // server: HOST:PORT of pocketd; empty (generate only): embedded mode.
  std::string server;

  // generate: job parameters (request fields).
  std::optional<double> tool_radius;
  std::optional<double> stepover;
  std::optional<double> grid_resolution;
  std::optional<v1::Scheme> scheme;
  std::optional<double> tolerance;
  std::optional<uint32_t> max_levels;
  std::optional<double> boundary_sample_ratio;
  std::optional<std::string> label;
  // machining is set when --plan or any machining flag was given: the plan
  // options the flags set (merged over the input's own `machining`).
  std::optional<v1::MachiningOptions> machining;

  // generate: drawings.
  bool keep_inches = false;
  std::vector<std::string> layers;
  // json_unit is the unit a JSON request's lengths are in (JSON says none).
  LengthUnit json_unit = LengthUnit::kMillimetre;

  // generate: outputs.
  GcodeOptions gcode_options;
  int svg_size_px = 800;

  // generate with --server: connection.
  double deadline_seconds = 600.0;  // whole stream; 0: none
  int retries = 4;                  // retries after the first attempt
  double retry_seconds = 20.0;      // no retry starts later than this

  // generate without --server: the embedded runner's grid limit (pocketd's
  // default, so that both give the same grid for grid 0).
  uint64_t max_grid_nodes = 0;

  // info and health.
  double timeout_seconds = 10.0;
  std::string health_service;  // "": the whole server
  bool json = false;           // info: print the response as JSON
};

// ParsePocketArgs parses argv[1..] (the command first). Flags are
// `--name=value` or `--name value`. INVALID_ARGUMENT naming the flag for an
// unknown command or flag, a flag of another command, a missing or malformed
// value, or a missing required flag (--input; --server for info and health).
absl::StatusOr<PocketInvocation> ParsePocketArgs(const std::vector<std::string>& args);

// PocketUsage returns the --help text: every command and every flag with its
// meaning and default.
std::string PocketUsage();

// ApplyJobFlags overrides the request fields whose flags were given. The
// machining flags are merged into the request's `machining` (created when
// absent); then, for a request with `machining` whose entry_depth is 0, the
// entry depth is set to the G-code's layer depth (--step-down when it splits
// --depth, else --depth), so the ramps the plan checks are the ones written.
void ApplyJobFlags(const PocketInvocation& invocation, v1::GenerateToolpathRequest* request);

// RunPocket carries out a parsed command and returns the exit status.
// Results go to `out` (JSON lines when no output file is named, info, health
// status, the summary), messages and errors to `err`; a progress line is
// drawn on `err` as levels arrive only when `err_is_terminal`.
int RunPocket(const PocketInvocation& invocation, std::ostream& out, std::ostream& err,
              bool err_is_terminal);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_POCKET_CLI_H_
