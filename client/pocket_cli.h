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
// Several pockets: every job runs even when one fails; the picture and the
// program are written for the pockets whose job succeeded (the program names
// the failed ones in a comment), each failed pocket is named on stderr with
// its reason, and the exit status is then 1. A write error stops at once;
// so does a server that stays UNAVAILABLE (the pockets not run are named).
// A job that succeeds with nothing to cut (the tool fits nowhere) gets
// "pocket: warning: <pocket>: nothing to cut: <reason>" on stderr and a
// "(nothing to cut: <reason>)" comment in the program where its moves would
// be.
//
// A field violation that names a place in a pocket ("pocket.islands[0].
// segments[3]...", "pocket.boundary") is printed with the place in the
// drawing it was read from when the reader knows it
// (ImportedDrawing::segment_sources) and the segment's start point.
//
// Exit status: 0 success (health: SERVING), also when some pockets have
// nothing to cut as long as one is cut; 1 a job or a call failed (the status
// code and every field violation are printed; health: not SERVING or no
// answer), after writing the rest; 2 a usage error or an input file that
// cannot be read (or, with --strict, a drawing with a stray piece); 3 every
// job succeeded but no pocket has anything to cut (the outputs are still
// written).

#ifndef POCKETING_CLIENT_POCKET_CLI_H_
#define POCKETING_CLIENT_POCKET_CLI_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/client_status.h"
#include "client/drawing.h"
#include "client/gcode_output.h"
#include "client/pocketing_client.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::client {

// kPocketExitOk, kPocketExitFailed, kPocketExitUsage and
// kPocketExitNothingToCut are the exit statuses above.
inline constexpr int kPocketExitOk = 0;
inline constexpr int kPocketExitFailed = 1;
inline constexpr int kPocketExitUsage = 2;
inline constexpr int kPocketExitNothingToCut = 3;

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
  // strict: DrawingOptions::strict (a stray piece refuses the drawing).
  bool strict = false;
  // json_unit is the unit a JSON request's lengths are in (JSON says none).
  LengthUnit json_unit = LengthUnit::kMillimetre;

  // generate: outputs.
  GcodeOptions gcode_options;
  int svg_size_px = 800;
  // svg_color_by_engagement: SvgPictureOptions::color_by_engagement.
  bool svg_color_by_engagement = false;

  // generate with --server: connection.
  double deadline_seconds = 600.0;  // whole stream; 0: none
  int retries = 4;                  // retries after the first attempt
  double retry_seconds = 20.0;      // no retry starts later than this
  // with --server (generate, info, health): TLS and token files
  // (--tls-ca, --tls-cert, --tls-key, --token-file; POCKETING_TOKEN) and the
  // name the server's certificate must carry (--tls-server-name).
  SecurityFiles security;
  std::string tls_server_name;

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

// RunGenerateDrawing runs `pocket generate` on a drawing already read, as
// RunPocket does after reading a .dxf or .svg --input (whose stem names the
// jobs unless --label is given): one job per pocket, the outputs and the
// exit status of `pocket generate`. --tool-radius and --stepover are
// required (kPocketExitUsage otherwise).
int RunGenerateDrawing(const PocketInvocation& invocation, const ImportedDrawing& drawing,
                       std::ostream& out, std::ostream& err, bool err_is_terminal);

// PocketFieldPlace returns where the request field `field` of a job for
// `pocket` is in the drawing: for "pocket.boundary.segments[s]..." or
// "pocket.islands[i].segments[s]..." the segment's source
// (`sources[loop][s]`, loop 0 the boundary, 1 + i island i) and its start
// point ("ARC (handle 4B, layer 0) at line 210, from (10, 4) mm"); for
// "pocket.boundary" or "pocket.islands[i]" (the loop as a whole) the loop's
// distinct sources. Empty when the field is not in a pocket's loop, is out of
// range, or its source is unknown (empty).
std::string PocketFieldPlace(absl::string_view field, const v1::Pocket& pocket,
                             const std::vector<std::vector<std::string>>& sources, LengthUnit unit);

// LocateStatus returns `status` with " (<place>)" after every pocket field
// path in its message and its field violations whose PocketFieldPlace is
// known; unchanged otherwise.
ClientStatus LocateStatus(const ClientStatus& status, const v1::Pocket& pocket,
                          const std::vector<std::vector<std::string>>& sources, LengthUnit unit);

// RunPocket carries out a parsed command and returns the exit status.
// Results go to `out` (JSON lines when no output file is named, info, health
// status, the summary), messages and errors to `err`; a progress line is
// drawn on `err` as levels arrive only when `err_is_terminal`.
int RunPocket(const PocketInvocation& invocation, std::ostream& out, std::ostream& err,
              bool err_is_terminal);

}  // namespace pocketing::client

#endif  // POCKETING_CLIENT_POCKET_CLI_H_
