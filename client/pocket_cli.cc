// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/pocket_cli.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "client/dxf_input.h"
#include "client/embedded_runner.h"
#include "client/internal/curves.h"
#include "client/json_input.h"
#include "client/jsonl_output.h"
#include "client/pocketing_client.h"
#include "client/svg_input.h"
#include "client/svg_output.h"
#include "google/protobuf/util/json_util.h"
#include "server/job_runner.h"

namespace pocketing::client {
namespace {

using Clock = std::chrono::steady_clock;

// Command bits: which commands a flag belongs to.
constexpr int kGen = 1, kInfo = 2, kHealth = 4;

absl::Status Bad(absl::string_view flag, absl::string_view value, absl::string_view want) {
  return absl::InvalidArgumentError(
      absl::StrCat("--", flag, "=", value, ": expected ", want, " (see pocket --help)"));
}

absl::Status ParseDouble(absl::string_view flag, absl::string_view value, double min, double max,
                         double* out) {
  double v = 0.0;
  if (!absl::SimpleAtod(value, &v) || !std::isfinite(v) || v < min || v > max) {
    return Bad(flag, value, absl::StrFormat("a number in [%g, %g]", min, max));
  }
  *out = v;
  return absl::OkStatus();
}

// A number the server validates: any finite value is passed on, so that the
// server's field violation (the one rule for every client) reports it.
absl::Status ParseFinite(absl::string_view flag, absl::string_view value,
                         std::optional<double>* out) {
  double v = 0.0;
  if (!absl::SimpleAtod(value, &v) || !std::isfinite(v)) return Bad(flag, value, "a number");
  *out = v;
  return absl::OkStatus();
}

absl::Status ParseInt(absl::string_view flag, absl::string_view value, int64_t min, int64_t max,
                      int64_t* out) {
  int64_t v = 0;
  if (!absl::SimpleAtoi(value, &v) || v < min || v > max) {
    return Bad(flag, value, absl::StrCat("an integer in [", min, ", ", max, "]"));
  }
  *out = v;
  return absl::OkStatus();
}

// Flag is one command-line flag.
struct Flag {
  const char* name;
  const char* value_name;  // nullptr: a switch without value
  int commands;
  const char* section;
  std::string help;
  std::function<absl::Status(absl::string_view, PocketInvocation*)> set;
};

std::vector<Flag> Flags() {
  const PocketInvocation d;
  const GcodeOptions g;
  std::vector<Flag> f;
  auto add = [&f](const char* name, const char* value_name, int commands, const char* section,
                  std::string help,
                  std::function<absl::Status(absl::string_view, PocketInvocation*)> set) {
    f.push_back({name, value_name, commands, section, std::move(help), std::move(set)});
  };
  // Files and where the job runs.
  add("input", "FILE", kGen, "files",
      "the pocket: .json (a GenerateToolpathRequest in the proto3 JSON mapping), .dxf (ASCII "
      "DXF) or .svg, chosen by the extension. Required",
      [](absl::string_view v, PocketInvocation* p) {
        p->input = std::string(v);
        return absl::OkStatus();
      });
  add("output", "FILE.jsonl", kGen, "files",
      "write every streamed event as one JSON object per line ('-': standard output). Default: "
      "standard output when neither --svg nor --gcode is given, otherwise none",
      [](absl::string_view v, PocketInvocation* p) {
        p->output_jsonl = std::string(v);
        return absl::OkStatus();
      });
  add("svg", "FILE.svg", kGen, "files",
      "write a picture: the pocket, every level's contours coloured by offset, a legend",
      [](absl::string_view v, PocketInvocation* p) {
        p->svg = std::string(v);
        return absl::OkStatus();
      });
  add("gcode", "FILE.nc", kGen, "files", "write a milling program (see the G-code flags)",
      [](absl::string_view v, PocketInvocation* p) {
        p->gcode = std::string(v);
        return absl::OkStatus();
      });
  add("server", "HOST:PORT", kGen | kInfo | kHealth, "files",
      "the pocketd to call. generate without it runs the job in this process (embedded mode: "
      "the job runner a pocketd worker runs, no network). Required for info and health",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty() || v.find(':') == absl::string_view::npos) {
          return Bad("server", v, "HOST:PORT");
        }
        p->server = std::string(v);
        return absl::OkStatus();
      });
  // The job.
  add("tool-radius", "R", kGen, "job",
      "tool radius R (> 0): the first level is at offset R. Overrides the input; required for "
      ".dxf and .svg",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseFinite("tool-radius", v, &p->tool_radius);
      });
  add("stepover", "S", kGen, "job",
      "stepover S (0 < S <= 2R): level k is at offset R + k*S. Overrides the input; required for "
      ".dxf and .svg",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseFinite("stepover", v, &p->stepover);
      });
  add("grid", "H", kGen, "job",
      "grid resolution h (node spacing); 0: the server chooses. Overrides the input. Default 0 "
      "for drawings",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseFinite("grid", v, &p->grid_resolution);
      });
  add("scheme", "axis|multi_stencil|exact", kGen, "job",
      "how the distance field is solved. Overrides the input. Default for drawings: the "
      "server's default (exact)",
      [](absl::string_view v, PocketInvocation* p) {
        const std::string name = absl::AsciiStrToLower(v);
        if (name == "axis") {
          p->scheme = v1::SCHEME_AXIS;
        } else if (name == "multi_stencil" || name == "multi-stencil") {
          p->scheme = v1::SCHEME_MULTI_STENCIL;
        } else if (name == "exact") {
          p->scheme = v1::SCHEME_EXACT;
        } else {
          return Bad("scheme", v, "axis, multi_stencil or exact");
        }
        return absl::OkStatus();
      });
  add("tolerance", "T", kGen, "job",
      "loop closure and chord tolerance, in the input's unit; drawings' curve ends are joined "
      "within it. Overrides the input. Default 0.001",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseFinite("tolerance", v, &p->tolerance);
      });
  add("max-levels", "N", kGen, "job", "at most N levels; 0: all. Overrides the input",
      [](absl::string_view v, PocketInvocation* p) {
        int64_t n = 0;
        absl::Status s = ParseInt("max-levels", v, 0, std::numeric_limits<uint32_t>::max(), &n);
        if (s.ok()) p->max_levels = static_cast<uint32_t>(n);
        return s;
      });
  add("sample-ratio", "RES", kGen, "job",
      "the paper's boundary sampling ratio res in (0, 1]; 0: 1. Overrides the input",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseFinite("sample-ratio", v, &p->boundary_sample_ratio);
      });
  add("label", "TEXT", kGen, "job",
      "the job's label (in the server's log, the summary, the picture's title). Overrides the "
      "input. Default for drawings: the file name without extension, with #k per pocket",
      [](absl::string_view v, PocketInvocation* p) {
        p->label = std::string(v);
        return absl::OkStatus();
      });
  // Machining plan.
  auto plan = [](PocketInvocation* p) -> v1::MachiningOptions& {
    if (!p->machining) p->machining.emplace();
    return *p->machining;
  };
  add("plan", nullptr, kGen, "machining",
      "ask for a machining plan with every default (inside-out, climb, helix entries): the "
      "passes in cut order with their links and entries, the coverage in the summary, and a "
      "G-code program written from the passes. Any flag of this section implies it",
      [plan](absl::string_view, PocketInvocation* p) {
        plan(p);
        return absl::OkStatus();
      });
  add("order", "inside-out|outside-in", kGen, "machining",
      "the order of the regions: inside-out (each region after the ones nested in it, the "
      "default) or outside-in",
      [plan](absl::string_view v, PocketInvocation* p) {
        if (v == "inside-out") {
          plan(p).set_order(v1::MachiningOptions::ORDER_INSIDE_OUT);
        } else if (v == "outside-in") {
          plan(p).set_order(v1::MachiningOptions::ORDER_OUTSIDE_IN);
        } else {
          return Bad("order", v, "inside-out or outside-in");
        }
        return absl::OkStatus();
      });
  add("direction", "climb|conventional", kGen, "machining",
      "cut direction with a clockwise (M3) spindle. Default climb",
      [plan](absl::string_view v, PocketInvocation* p) {
        if (v == "climb") {
          plan(p).set_cut_direction(v1::CUT_DIRECTION_CLIMB);
        } else if (v == "conventional") {
          plan(p).set_cut_direction(v1::CUT_DIRECTION_CONVENTIONAL);
        } else {
          return Bad("direction", v, "climb or conventional");
        }
        return absl::OkStatus();
      });
  add("stock", "D", kGen, "machining",
      "stock to leave on the walls (>= 0): the roughing levels start at R + D. Default 0",
      [plan](absl::string_view v, PocketInvocation* p) {
        std::optional<double> d;
        absl::Status s = ParseFinite("stock", v, &d);
        if (s.ok()) plan(p).set_stock_to_leave(*d);
        return s;
      });
  add("finish-pass", nullptr, kGen, "machining",
      "one more pass at exactly R after everything else (removes the stock)",
      [plan](absl::string_view, PocketInvocation* p) {
        plan(p).set_finish_pass(true);
        return absl::OkStatus();
      });
  add("clear-residuals", nullptr, kGen, "machining",
      "add the passes that remove what the levels leave (corner cusps when S is close to 2R)",
      [plan](absl::string_view, PocketInvocation* p) {
        plan(p).set_clear_residuals(true);
        return absl::OkStatus();
      });
  add("adapt-stepover", nullptr, kGen, "machining",
      "shrink each step (down to S/8) where the full S would leave material",
      [plan](absl::string_view, PocketInvocation* p) {
        plan(p).set_adapt_stepover(true);
        return absl::OkStatus();
      });
  add("entry", "helix|ramp|plunge", kGen, "machining",
      "the preferred entry into the material; when it does not fit the next is used (helix, "
      "ramp, plunge) with a warning. Default helix",
      [plan](absl::string_view v, PocketInvocation* p) {
        if (v == "helix") {
          plan(p).set_entry(v1::ENTRY_KIND_HELIX);
        } else if (v == "ramp") {
          plan(p).set_entry(v1::ENTRY_KIND_RAMP);
        } else if (v == "plunge") {
          plan(p).set_entry(v1::ENTRY_KIND_PLUNGE);
        } else {
          return Bad("entry", v, "helix, ramp or plunge");
        }
        return absl::OkStatus();
      });
  add("entry-angle", "RADIANS", kGen, "machining",
      "slope of helix and ramp entries, in (0, pi/2) radians. Default 0.05 (about 2.9 degrees)",
      [plan](absl::string_view v, PocketInvocation* p) {
        std::optional<double> d;
        absl::Status s = ParseFinite("entry-angle", v, &d);
        if (s.ok()) plan(p).set_entry_angle(*d);
        return s;
      });
  add("helix-radius", "R", kGen, "machining",
      "preferred helix radius, in [0, tool radius]; 0: half the tool radius. Default 0",
      [plan](absl::string_view v, PocketInvocation* p) {
        std::optional<double> d;
        absl::Status s = ParseFinite("helix-radius", v, &d);
        if (s.ok()) plan(p).set_helix_radius(*d);
        return s;
      });
  add("lead-in", "L", kGen, "machining",
      "longest final stretch of a stay-down link that may run into uncut material, in [0, 2R]. "
      "Default R",
      [plan](absl::string_view v, PocketInvocation* p) {
        std::optional<double> d;
        absl::Status s = ParseFinite("lead-in", v, &d);
        if (s.ok()) plan(p).set_lead_in(*d);
        return s;
      });
  add("report-engagement", nullptr, kGen, "machining",
      "measure the radial engagement angle along every pass and link (0: air, 90 degrees: a "
      "half-width cut, 180: a slot) on a material model, into the passes and the summary",
      [plan](absl::string_view, PocketInvocation* p) {
        plan(p).set_report_engagement(true);
        return absl::OkStatus();
      });
  add("engagement-limit", "DEG", kGen, "machining",
      "report the passes whose engagement exceeds DEG degrees, in (0, 180], with warnings naming "
      "where (implies --report-engagement; the passes are not changed)",
      [plan](absl::string_view v, PocketInvocation* p) {
        double deg = 0.0;
        absl::Status s = ParseDouble("engagement-limit", v, 1e-9, 180.0, &deg);
        if (s.ok()) {
          plan(p).set_report_engagement(true);
          plan(p).set_engagement_limit(deg * std::numbers::pi / 180.0);
        }
        return s;
      });
  // Drawings.
  add("keep-inches", nullptr, kGen, "drawing",
      "keep a DXF drawn in inches ($INSUNITS 1) in inches (G20) instead of converting it to mm",
      [](absl::string_view, PocketInvocation* p) {
        p->keep_inches = true;
        return absl::OkStatus();
      });
  add("layer", "NAME", kGen, "drawing", "DXF: read only entities on this layer (repeatable)",
      [](absl::string_view v, PocketInvocation* p) {
        p->layers.emplace_back(v);
        return absl::OkStatus();
      });
  add("strict", nullptr, kGen, "drawing",
      "DXF and SVG: refuse the drawing (exit 2, naming the place) when a piece cannot be used "
      "(an open stroke, a branch, a degenerate curve) instead of skipping it with a warning. "
      "JSON: no effect",
      [](absl::string_view, PocketInvocation* p) {
        p->strict = true;
        return absl::OkStatus();
      });
  add("unit", "mm|in", kGen, "drawing",
      "JSON: the unit of the request's lengths (G21 or G20, the legend). Default mm",
      [](absl::string_view v, PocketInvocation* p) {
        if (v == "mm") {
          p->json_unit = LengthUnit::kMillimetre;
        } else if (v == "in") {
          p->json_unit = LengthUnit::kInch;
        } else {
          return Bad("unit", v, "mm or in");
        }
        return absl::OkStatus();
      });
  // G-code.
  add("dialect", "grbl|linuxcnc", kGen, "gcode",
      "the controller: header and arc form (G2/G3 with I J relative). Default grbl",
      [](absl::string_view v, PocketInvocation* p) {
        if (!ParseGcodeDialect(v, &p->gcode_options.dialect)) {
          return Bad("dialect", v, "grbl or linuxcnc");
        }
        return absl::OkStatus();
      });
  add("feed", "F", kGen, "gcode",
      absl::StrFormat("cutting feed, input unit per minute. Default %g", g.feed_rate),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("feed", v, 1e-9, 1e9, &p->gcode_options.feed_rate);
      });
  add("plunge-feed", "F", kGen, "gcode",
      absl::StrFormat("feed of the plunge into the material. Default %g", g.plunge_rate),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("plunge-feed", v, 1e-9, 1e9, &p->gcode_options.plunge_rate);
      });
  add("depth", "D", kGen, "gcode",
      absl::StrFormat("pocket depth below Z 0 (the stock top). Default %g", g.depth),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("depth", v, 1e-9, 1e9, &p->gcode_options.depth);
      });
  add("step-down", "D", kGen, "gcode",
      "most depth cut per pass; 0: one pass at full depth. Default 0. With a plan it is also "
      "the entry depth (machining.entry_depth) when the input gives none",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("step-down", v, 0.0, 1e9, &p->gcode_options.step_down);
      });
  add("safe-z", "Z", kGen, "gcode", absl::StrFormat("height of rapid moves. Default %g", g.safe_z),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("safe-z", v, 1e-9, 1e9, &p->gcode_options.safe_z);
      });
  add("spindle", "RPM", kGen, "gcode",
      "spindle speed (M3 S<rpm> ... M5); 0: no spindle words. "
      "Default 0",
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("spindle", v, 0.0, 1e7, &p->gcode_options.spindle_rpm);
      });
  add("decimals", "N", kGen, "gcode",
      absl::StrFormat("decimals of coordinates, 1..8. Default %d", g.decimals),
      [](absl::string_view v, PocketInvocation* p) {
        int64_t n = 0;
        absl::Status s = ParseInt("decimals", v, 1, 8, &n);
        if (s.ok()) p->gcode_options.decimals = static_cast<int>(n);
        return s;
      });
  add("feed-by-engagement", nullptr, kGen, "gcode",
      "scale each move's feed by 1/sin(engagement) below 90 degrees (chip thinning: the chip of "
      "a full-width cut), at most --max-feed-scale; the passes are written as G1 moves (implies "
      "--report-engagement)",
      [plan](absl::string_view, PocketInvocation* p) {
        p->gcode_options.feed_by_engagement = true;
        plan(p).set_report_engagement(true);
        return absl::OkStatus();
      });
  add("max-feed-scale", "X", kGen, "gcode",
      absl::StrFormat("largest feed scale of --feed-by-engagement, in [1, 10]. Default %g",
                      g.max_feed_scale),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("max-feed-scale", v, 1.0, 10.0, &p->gcode_options.max_feed_scale);
      });
  add("no-arcs", nullptr, kGen, "gcode", "write arcs as G1 chords instead of G2/G3",
      [](absl::string_view, PocketInvocation* p) {
        p->gcode_options.use_arcs = false;
        return absl::OkStatus();
      });
  add("arc-tolerance", "T", kGen, "gcode",
      absl::StrFormat("chord error of flattened curves and LinuxCNC's G64 P. Default %g",
                      g.arc_tolerance),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("arc-tolerance", v, 1e-9, 1e9, &p->gcode_options.arc_tolerance);
      });
  // Picture.
  add("svg-size", "PX", kGen, "picture",
      absl::StrFormat("length in pixels of the drawing's longer side, 16..20000. Default %d",
                      d.svg_size_px),
      [](absl::string_view v, PocketInvocation* p) {
        int64_t n = 0;
        absl::Status s = ParseInt("svg-size", v, 16, 20000, &n);
        if (s.ok()) p->svg_size_px = static_cast<int>(n);
        return s;
      });
  add("svg-color", "offset|engagement", kGen, "picture",
      "colour of the toolpaths: by level offset (the default) or, with a plan, the passes by "
      "their engagement (implies --report-engagement)",
      [plan](absl::string_view v, PocketInvocation* p) {
        if (v == "offset") {
          p->svg_color_by_engagement = false;
        } else if (v == "engagement") {
          p->svg_color_by_engagement = true;
          plan(p).set_report_engagement(true);
        } else {
          return Bad("svg-color", v, "offset or engagement");
        }
        return absl::OkStatus();
      });
  // Connection and limits.
  add("deadline", "SECONDS", kGen, "connection",
      absl::StrFormat("with --server: deadline of each job's whole stream; 0: none. Default %g",
                      d.deadline_seconds),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("deadline", v, 0.0, 1e7, &p->deadline_seconds);
      });
  add("retries", "N", kGen | kInfo, "connection",
      absl::StrFormat("with --server: retries of a call that ends UNAVAILABLE or "
                      "RESOURCE_EXHAUSTED before any event (backoff from 0.1 s, doubling, at most "
                      "2 s). Default %d",
                      d.retries),
      [](absl::string_view v, PocketInvocation* p) {
        int64_t n = 0;
        absl::Status s = ParseInt("retries", v, 0, 100, &n);
        if (s.ok()) p->retries = static_cast<int>(n);
        return s;
      });
  add("retry-time", "SECONDS", kGen | kInfo, "connection",
      absl::StrFormat("with --server: no retry starts later than this after the first call. "
                      "Default %g",
                      d.retry_seconds),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("retry-time", v, 0.0, 1e6, &p->retry_seconds);
      });
  add("tls-ca", "FILE", kGen | kInfo | kHealth, "connection",
      "with --server: connect with TLS, trusting the CA certificates in this PEM file. Default: "
      "plaintext",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty()) return Bad("tls-ca", v, "a PEM file");
        p->security.tls_ca = std::string(v);
        return absl::OkStatus();
      });
  add("tls-cert", "FILE", kGen | kInfo | kHealth, "connection",
      "with --server: this client's PEM certificate, for a server that requires one (mutual "
      "TLS; with --tls-key, implies TLS)",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty()) return Bad("tls-cert", v, "a PEM file");
        p->security.tls_cert = std::string(v);
        return absl::OkStatus();
      });
  add("tls-key", "FILE", kGen | kInfo | kHealth, "connection",
      "with --server: the PEM private key of --tls-cert",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty()) return Bad("tls-key", v, "a PEM file");
        p->security.tls_key = std::string(v);
        return absl::OkStatus();
      });
  add("tls-server-name", "NAME", kGen | kInfo | kHealth, "connection",
      "with --server: the name the server's certificate must carry, when it is not the host "
      "of --server (implies TLS)",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty()) return Bad("tls-server-name", v, "a host name");
        p->tls_server_name = std::string(v);
        return absl::OkStatus();
      });
  add("token-file", "FILE", kGen | kInfo | kHealth, "connection",
      "with --server: send the token in FILE (its first line) as `authorization: Bearer "
      "<token>`. Default: the environment variable POCKETING_TOKEN, if set",
      [](absl::string_view v, PocketInvocation* p) {
        if (v.empty()) return Bad("token-file", v, "a file");
        p->security.token_file = std::string(v);
        return absl::OkStatus();
      });
  add("max-grid-nodes", "N", kGen, "connection",
      absl::StrFormat("embedded mode: the largest grid a job may use (pocketd's "
                      "--max-grid-nodes; the same default, %d, so grid 0 chooses the same grid)",
                      server::kDefaultMaxGridNodes),
      [](absl::string_view v, PocketInvocation* p) {
        int64_t n = 0;
        absl::Status s = ParseInt("max-grid-nodes", v, 16, int64_t{1} << 40, &n);
        if (s.ok()) p->max_grid_nodes = static_cast<uint64_t>(n);
        return s;
      });
  add("timeout", "SECONDS", kInfo | kHealth, "info",
      absl::StrFormat("how long to wait for the server's answer (health: including the "
                      "connection). Default %g",
                      d.timeout_seconds),
      [](absl::string_view v, PocketInvocation* p) {
        return ParseDouble("timeout", v, 0.001, 86400.0, &p->timeout_seconds);
      });
  add("service", "NAME", kHealth, "info",
      "health: the service to ask about, e.g. pocketing.v1.PocketingService. Default \"\" (the "
      "whole server)",
      [](absl::string_view v, PocketInvocation* p) {
        p->health_service = std::string(v);
        return absl::OkStatus();
      });
  add("json", nullptr, kInfo, "info", "info: print the GetServerInfoResponse as JSON",
      [](absl::string_view, PocketInvocation* p) {
        p->json = true;
        return absl::OkStatus();
      });
  return f;
}

const char* CommandName(PocketCommand c) {
  switch (c) {
    case PocketCommand::kGenerate:
      return "generate";
    case PocketCommand::kInfo:
      return "info";
    case PocketCommand::kHealth:
      return "health";
    case PocketCommand::kHelp:
      break;
  }
  return "help";
}

int CommandBit(PocketCommand c) {
  switch (c) {
    case PocketCommand::kGenerate:
      return kGen;
    case PocketCommand::kInfo:
      return kInfo;
    case PocketCommand::kHealth:
      return kHealth;
    case PocketCommand::kHelp:
      break;
  }
  return 0;
}

std::chrono::milliseconds Millis(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(seconds * 1000.0)));
}

// ClientOptionsFor fills *options from the flags; an error names the TLS or
// token flag whose file cannot be used.
ClientStatus ClientOptionsFor(const PocketInvocation& p, ClientOptions* options) {
  options->generate_deadline = Millis(p.deadline_seconds);
  options->unary_deadline = Millis(p.timeout_seconds);
  options->retry.max_attempts = 1 + p.retries;
  options->retry.max_total = Millis(p.retry_seconds);
  options->tls_server_name = p.tls_server_name;
  SecurityFiles files = p.security;
  files.tls = files.tls || !p.tls_server_name.empty();
  return LoadSecurityFiles(files, options);
}

// ConnectFor connects to p.server, or writes why not to `err` and returns
// null.
std::unique_ptr<PocketingClient> ConnectFor(const PocketInvocation& p, std::ostream& err) {
  ClientOptions options;
  if (ClientStatus s = ClientOptionsFor(p, &options); !s.ok()) {
    err << "pocket: " << s.message << "\n";
    return nullptr;
  }
  return PocketingClient::Connect(p.server, options);
}

// The input's kind, from its extension.
enum class InputKind { kJson, kDxf, kSvg, kUnknown };

InputKind KindOf(const std::string& path) {
  const std::string ext = absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
  if (ext == ".json") return InputKind::kJson;
  if (ext == ".dxf") return InputKind::kDxf;
  if (ext == ".svg") return InputKind::kSvg;
  return InputKind::kUnknown;
}

// LoadedInput is the input as jobs.
struct LoadedInput {
  std::vector<v1::GenerateToolpathRequest> requests;
  // segment_sources[k]: ImportedDrawing::segment_sources of requests[k]'s
  // pocket (empty for JSON, which names no places beyond its field paths).
  std::vector<std::vector<std::vector<std::string>>> segment_sources;
  LengthUnit unit = LengthUnit::kMillimetre;
  std::vector<std::string> warnings;
  // title names the drawing (the labels without their "#k"), for a picture
  // of several pockets.
  std::string title;
};

// CheckDrawingFlags returns the error for drawing flags that cannot work:
// a drawing gives no tool, and its curves are joined within the tolerance.
absl::Status CheckDrawingFlags(const PocketInvocation& p, absl::string_view what) {
  if (!p.tool_radius || !p.stepover) {
    return absl::InvalidArgumentError(
        absl::StrCat(p.input,
                     ": a drawing gives no tool: --tool-radius and --stepover are "
                     "required for ",
                     what, " inputs"));
  }
  const double tolerance = p.tolerance.value_or(kDefaultTolerance);
  if (!(tolerance > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--tolerance=", tolerance,
                     ": a drawing's curves are joined within the tolerance, which must be > 0"));
  }
  return absl::OkStatus();
}

// DrawingInput returns the jobs of a drawing read with `p`'s flags.
LoadedInput DrawingInput(const PocketInvocation& p, const ImportedDrawing& drawing) {
  LoadedInput loaded;
  v1::GenerateToolpathRequest settings;
  settings.set_label(std::filesystem::path(p.input).stem().string());
  ApplyJobFlags(p, &settings);
  loaded.requests = RequestsForDrawing(drawing, settings, p.tolerance.value_or(kDefaultTolerance));
  loaded.segment_sources = drawing.segment_sources;
  loaded.segment_sources.resize(loaded.requests.size());
  loaded.title = settings.label();
  loaded.unit = drawing.unit;
  loaded.warnings = drawing.warnings;
  return loaded;
}

absl::StatusOr<LoadedInput> LoadInput(const PocketInvocation& p) {
  LoadedInput loaded;
  const InputKind kind = KindOf(p.input);
  if (kind == InputKind::kUnknown) {
    return absl::InvalidArgumentError(absl::StrCat(
        p.input, ": unknown input format (the extension must be .json, .dxf or .svg)"));
  }
  if (kind == InputKind::kJson) {
    absl::StatusOr<v1::GenerateToolpathRequest> request = ReadJsonRequestFile(p.input);
    if (!request.ok()) return request.status();
    ApplyJobFlags(p, &*request);
    loaded.requests.push_back(std::move(*request));
    loaded.segment_sources.emplace_back();
    loaded.unit = p.json_unit;
    return loaded;
  }
  if (absl::Status s = CheckDrawingFlags(p, kind == InputKind::kDxf ? ".dxf" : ".svg"); !s.ok()) {
    return s;
  }
  DrawingOptions drawing_options;
  drawing_options.tolerance = p.tolerance.value_or(kDefaultTolerance);
  drawing_options.keep_inches = p.keep_inches;
  drawing_options.layers = p.layers;
  drawing_options.strict = p.strict;
  absl::StatusOr<ImportedDrawing> drawing = kind == InputKind::kDxf
                                                ? ReadDxfFile(p.input, drawing_options)
                                                : ReadSvgFile(p.input, drawing_options);
  if (!drawing.ok()) return drawing.status();
  return DrawingInput(p, *drawing);
}

// JobRecord is one job as it ran.
struct JobRecord {
  v1::GenerateToolpathRequest request;
  std::vector<v1::GenerateToolpathResponse> events;
  ClientStatus status;
  double seconds = 0.0;
};

// Progress draws the progress line on a terminal.
class Progress {
 public:
  Progress(std::ostream* err, bool enabled, size_t job_count)
      : err_(err), enabled_(enabled), job_count_(job_count) {}

  void StartJob(size_t job) {
    job_ = job;
    passes_ = 0;
    start_ = Clock::now();
  }

  void Event(const v1::GenerateToolpathResponse& event) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const std::string prefix =
        job_count_ > 1 ? absl::StrFormat("pocket %d/%d  ", job_ + 1, job_count_) : std::string();
    if (event.has_accepted()) {
      Draw(absl::StrFormat("%saccepted %s: grid %u x %u, h %g", prefix, event.accepted().job_id(),
                           event.accepted().grid_width(), event.accepted().grid_height(),
                           event.accepted().grid_resolution()));
    } else if (event.has_level()) {
      Draw(absl::StrFormat("%slevel %u  offset %g  loops %d  elapsed %.2fs", prefix,
                           event.level().index(), event.level().offset(),
                           event.level().contours_size(), elapsed));
    } else if (event.has_passes()) {
      passes_ += event.passes().passes_size();
      Draw(absl::StrFormat("%spasses %d  elapsed %.2fs", prefix, passes_, elapsed));
    } else if (event.has_summary()) {
      Draw(absl::StrFormat("%sdone: %u levels in %.2fs", prefix, event.summary().level_count(),
                           elapsed));
      *err_ << "\n";
      err_->flush();
      drawn_ = false;
    }
  }

  // EndJob ends a line left open by a failed job.
  void EndJob() {
    if (enabled_ && drawn_) {
      *err_ << "\n";
      err_->flush();
      drawn_ = false;
    }
  }

 private:
  void Draw(const std::string& text) {
    *err_ << "\r" << text << "\x1b[K";
    err_->flush();
    drawn_ = true;
  }

  std::ostream* err_;
  bool enabled_;
  size_t job_count_;
  size_t job_ = 0;
  int passes_ = 0;
  Clock::time_point start_;
  bool drawn_ = false;
};

absl::Status WriteFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return absl::PermissionDeniedError(absl::StrCat("cannot create ", path));
  out << contents;
  out.flush();
  if (!out) return absl::DataLossError(absl::StrCat("writing ", path, " failed"));
  return absl::OkStatus();
}

std::string JobName(const JobRecord& job, size_t k, size_t count) {
  if (count <= 1) return job.request.label().empty() ? std::string("job") : job.request.label();
  return absl::StrFormat("pocket %d of %d (%s)", k + 1, count, job.request.label());
}

// RunJobs runs every job of `input` and writes the outputs: see
// pocket_cli.h for what happens when a job fails or has nothing to cut.
int RunJobs(const PocketInvocation& p, LoadedInput input, std::ostream& out, std::ostream& err,
            bool err_is_terminal) {
  for (const std::string& w : input.warnings) err << "pocket: warning: " << w << "\n";

  // The JSON lines go to a file, to standard output, or nowhere.
  std::unique_ptr<std::ofstream> jsonl_file;
  std::ostream* jsonl = nullptr;
  const bool jsonl_to_stdout =
      p.output_jsonl == "-" || (p.output_jsonl.empty() && p.svg.empty() && p.gcode.empty());
  if (jsonl_to_stdout) {
    jsonl = &out;
  } else if (!p.output_jsonl.empty()) {
    jsonl_file = std::make_unique<std::ofstream>(p.output_jsonl, std::ios::trunc);
    if (!*jsonl_file) {
      err << "pocket: cannot create " << p.output_jsonl << "\n";
      return kPocketExitUsage;
    }
    jsonl = jsonl_file.get();
  }
  JsonlWriter writer(jsonl);

  std::unique_ptr<ToolpathRunner> runner;
  if (p.server.empty()) {
    server::JobLimits limits;
    if (p.max_grid_nodes > 0) limits.max_grid_nodes = p.max_grid_nodes;
    runner = std::make_unique<EmbeddedRunner>(limits);
  } else {
    runner = ConnectFor(p, err);
    if (runner == nullptr) return kPocketExitUsage;
  }

  // Every job runs even when an earlier one failed: the pockets of a drawing
  // are independent, and a user fixing one refused pocket still wants the
  // others' toolpaths (and every refusal at once, not one per run).
  std::vector<JobRecord> jobs(input.requests.size());
  // empty[k]: why job k, which succeeded, has nothing to cut.
  std::vector<std::optional<std::string>> empty(jobs.size());
  std::vector<std::string> failed_names;
  Progress progress(&err, err_is_terminal, jobs.size());
  absl::Status write_status;
  for (size_t k = 0; k < jobs.size(); ++k) {
    JobRecord& job = jobs[k];
    job.request = std::move(input.requests[k]);
    progress.StartJob(k);
    const Clock::time_point start = Clock::now();
    job.status = runner->Generate(job.request, [&](const v1::GenerateToolpathResponse& event) {
      progress.Event(event);
      if (jsonl != nullptr && write_status.ok()) write_status = writer.Write(event);
      job.events.push_back(event);
      return write_status.ok();
    });
    job.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    progress.EndJob();
    // A write error stops everything: the outputs could not hold the rest.
    if (!write_status.ok()) {
      err << "pocket: " << write_status.message() << "\n";
      return kPocketExitFailed;
    }
    const std::string name = JobName(job, k, jobs.size());
    if (!job.status.ok()) {
      const ClientStatus located =
          LocateStatus(job.status, job.request.pocket(), input.segment_sources[k], input.unit);
      err << "pocket: " << name << " failed"
          << (p.server.empty() ? "" : absl::StrCat(" on ", p.server)) << ": " << located.ToString()
          << "\n";
      failed_names.push_back(name);
      // An unreachable server (after the retries) would refuse every later
      // job the same way, each after its own retries: those are not run.
      if (job.status.code == grpc::StatusCode::UNAVAILABLE && job.events.empty() &&
          !p.server.empty() && k + 1 < jobs.size()) {
        for (size_t rest = k + 1; rest < jobs.size(); ++rest) {
          jobs[rest].request = std::move(input.requests[rest]);
          jobs[rest].status = MakeClientStatus(grpc::StatusCode::UNAVAILABLE,
                                               "not run: the server was unavailable");
          failed_names.push_back(JobName(jobs[rest], rest, jobs.size()));
        }
        err << "pocket: " << p.server << " is unavailable: the other " << jobs.size() - k - 1
            << " pockets were not run\n";
        break;
      }
      continue;
    }
    empty[k] = NothingToCutReason(job.events);
    if (empty[k]) err << "pocket: warning: " << name << ": nothing to cut: " << *empty[k] << "\n";
  }
  if (jsonl_file) {
    jsonl_file->close();
    if (!*jsonl_file) {
      err << "pocket: writing " << p.output_jsonl << " failed\n";
      return kPocketExitFailed;
    }
  }

  // The picture and the program hold the pockets whose job succeeded.
  std::vector<ToolpathJobView> views;
  for (const JobRecord& job : jobs) {
    if (job.status.ok()) views.push_back({&job.request, &job.events});
  }
  std::vector<std::string> written;
  if (!p.output_jsonl.empty() && !jsonl_to_stdout) written.push_back(p.output_jsonl);
  if (!views.empty() && !p.svg.empty()) {
    SvgPictureOptions options;
    options.drawing_size_px = p.svg_size_px;
    options.color_by_engagement = p.svg_color_by_engagement;
    options.unit = input.unit;
    if (jobs.size() > 1) options.title = input.title;
    if (!failed_names.empty()) {
      absl::StrAppend(&options.title, " (", failed_names.size(), " of ", jobs.size(),
                      " pockets failed, not shown)");
    }
    absl::StatusOr<std::string> svg = RenderToolpathsSvg(views, options);
    absl::Status s = svg.ok() ? WriteFile(p.svg, *svg) : svg.status();
    if (!s.ok()) {
      err << "pocket: picture: " << s.message() << "\n";
      return kPocketExitFailed;
    }
    written.push_back(p.svg);
  }
  if (!views.empty() && !p.gcode.empty()) {
    GcodeOptions options = p.gcode_options;
    options.unit = input.unit;
    // A program that misses a pocket says so: the machinist reads it.
    for (const std::string& name : failed_names) {
      options.notes.push_back(absl::StrCat(name, " failed: not in this program"));
    }
    absl::StatusOr<std::string> program = WriteGcodeJobs(views, options);
    absl::Status s = program.ok() ? WriteFile(p.gcode, *program) : program.status();
    if (!s.ok()) {
      err << "pocket: G-code: " << s.message() << "\n";
      return kPocketExitFailed;
    }
    written.push_back(p.gcode);
  }
  if (!jsonl_to_stdout) {
    for (size_t k = 0; k < jobs.size(); ++k) {
      const JobRecord& job = jobs[k];
      if (!job.status.ok()) {
        out << JobName(job, k, jobs.size()) << ": failed (" << StatusCodeName(job.status.code)
            << ")\n";
        continue;
      }
      int contours = 0, levels = 0;
      const v1::JobAccepted* accepted = nullptr;
      for (const v1::GenerateToolpathResponse& e : job.events) {
        if (e.has_accepted()) accepted = &e.accepted();
        if (!e.has_level()) continue;
        ++levels;
        contours += e.level().contours_size();
      }
      out << absl::StrFormat("%s: %d levels, %d contours", JobName(job, k, jobs.size()), levels,
                             contours);
      if (accepted) {
        out << absl::StrFormat(
            " (grid %u x %u, h %g, %s)", accepted->grid_width(), accepted->grid_height(),
            accepted->grid_resolution(),
            absl::AsciiStrToLower(v1::Scheme_Name(accepted->scheme()).substr(7)));
      }
      if (!job.events.empty() && job.events.back().has_summary() &&
          job.events.back().summary().has_machining()) {
        const v1::MachiningSummary& m = job.events.back().summary().machining();
        out << absl::StrFormat(
            ", %d passes (%d stay-down links, %d retracts), residual area %g in %d region(s)",
            m.roughing_passes() + m.residual_passes() + m.finish_passes(), m.stay_down_links(),
            m.retracts(), m.coverage().residual_area(), m.coverage().regions_size());
        if (m.has_engagement()) {
          const v1::EngagementReport& g = m.engagement();
          const double deg = 180.0 / std::numbers::pi;
          out << absl::StrFormat(", engagement max %.0f / p95 %.0f / median %.0f deg",
                                 g.job().max() * deg, g.job().p95() * deg, g.job().p50() * deg);
          if (g.limit() > 0.0) {
            out << absl::StrFormat(" (%d pass(es) over %.0f)", g.passes_over_limit(),
                                   g.limit() * deg);
          }
        }
      }
      if (empty[k]) out << ", nothing to cut";
      out << absl::StrFormat(" in %.3f s%s\n", job.seconds,
                             p.server.empty() ? " (embedded)" : absl::StrCat(" on ", p.server));
    }
    out << "wrote " << (written.empty() ? std::string("nothing") : absl::StrJoin(written, ", "))
        << "\n";
  }
  if (!failed_names.empty()) {
    if (jobs.size() > 1) {
      err << "pocket: " << failed_names.size() << " of " << jobs.size()
          << " pockets failed: " << absl::StrJoin(failed_names, ", ");
      if (!views.empty()) err << "; the other " << views.size() << " were written";
      err << "\n";
    }
    return kPocketExitFailed;
  }
  // Nothing cut at all is not a success a script should take for one.
  size_t cut = 0;
  for (const std::optional<std::string>& e : empty) cut += e.has_value() ? 0 : 1;
  if (cut == 0 && !jobs.empty()) {
    err << "pocket: no pocket has anything to cut (exit status 3)\n";
    return kPocketExitNothingToCut;
  }
  return kPocketExitOk;
}

int RunGenerate(const PocketInvocation& p, std::ostream& out, std::ostream& err,
                bool err_is_terminal) {
  absl::StatusOr<LoadedInput> input = LoadInput(p);
  if (!input.ok()) {
    err << "pocket: " << input.status().message() << "\n";
    return kPocketExitUsage;
  }
  return RunJobs(p, *std::move(input), out, err, err_is_terminal);
}

int RunInfo(const PocketInvocation& p, std::ostream& out, std::ostream& err) {
  std::unique_ptr<PocketingClient> client = ConnectFor(p, err);
  if (client == nullptr) return kPocketExitUsage;
  v1::GetServerInfoResponse info;
  const ClientStatus status = client->GetServerInfo(&info);
  if (!status.ok()) {
    err << "pocket: info from " << p.server << " failed: " << status.ToString() << "\n";
    return kPocketExitFailed;
  }
  if (p.json) {
    google::protobuf::util::JsonPrintOptions options;
    options.add_whitespace = true;
    options.always_print_primitive_fields = true;
    std::string text;
    if (!google::protobuf::util::MessageToJsonString(info, &text, options).ok()) {
      err << "pocket: cannot print the server info as JSON\n";
      return kPocketExitFailed;
    }
    out << text;
    return kPocketExitOk;
  }
  std::vector<std::string> schemes;
  for (int s : info.schemes()) {
    schemes.push_back(absl::AsciiStrToLower(v1::Scheme_Name(static_cast<v1::Scheme>(s)).substr(7)));
  }
  out << "server: " << p.server << "\n"
      << "version: " << info.version() << "\n"
      << "schemes: " << absl::StrJoin(schemes, ", ") << "\n"
      << "default scheme: "
      << absl::AsciiStrToLower(v1::Scheme_Name(info.default_scheme()).substr(7)) << "\n"
      << "default tolerance: " << info.default_tolerance() << "\n"
      << "max grid nodes: " << info.max_grid_nodes() << "\n"
      << "max segments: " << info.max_segments() << "\n"
      << "max request bytes: " << info.max_request_bytes() << "\n"
      << "max label bytes: " << info.max_label_bytes() << "\n"
      << "workers: " << info.workers() << "\n"
      << "queue capacity: " << info.queue_capacity() << "\n"
      << "features: "
      << (info.features().empty() ? std::string("none") : absl::StrJoin(info.features(), ", "))
      << "\n"
      << "draining: " << (info.draining() ? "yes" : "no") << "\n";
  return kPocketExitOk;
}

int RunHealth(const PocketInvocation& p, std::ostream& out, std::ostream& err) {
  std::unique_ptr<PocketingClient> client = ConnectFor(p, err);
  if (client == nullptr) return kPocketExitUsage;
  grpc::health::v1::HealthCheckResponse::ServingStatus serving =
      grpc::health::v1::HealthCheckResponse::UNKNOWN;
  const ClientStatus status =
      client->CheckHealth(p.health_service, &serving, Millis(p.timeout_seconds));
  if (!status.ok()) {
    err << "pocket: health of " << p.server << " failed: " << status.ToString() << "\n";
    return kPocketExitFailed;
  }
  out << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(serving) << "\n";
  return serving == grpc::health::v1::HealthCheckResponse::SERVING ? kPocketExitOk
                                                                   : kPocketExitFailed;
}

}  // namespace

absl::StatusOr<PocketInvocation> ParsePocketArgs(const std::vector<std::string>& args) {
  PocketInvocation p;
  if (args.empty()) {
    return absl::InvalidArgumentError("no command given (generate, info, health or --help)");
  }
  const std::string& command = args[0];
  if (command == "--help" || command == "-h" || command == "help") {
    p.command = PocketCommand::kHelp;
    return p;
  }
  if (command == "generate") {
    p.command = PocketCommand::kGenerate;
  } else if (command == "info") {
    p.command = PocketCommand::kInfo;
  } else if (command == "health") {
    p.command = PocketCommand::kHealth;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("unknown command '", command, "' (generate, info, health or --help)"));
  }
  const std::vector<Flag> flags = Flags();
  for (size_t i = 1; i < args.size(); ++i) {
    absl::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      p.command = PocketCommand::kHelp;
      return p;
    }
    if (arg.substr(0, 2) != "--") {
      return absl::InvalidArgumentError(absl::StrCat("unexpected argument '", arg, "'"));
    }
    arg.remove_prefix(2);
    absl::string_view name = arg, value;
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
      return absl::InvalidArgumentError(
          absl::StrCat("unknown flag --", name, " (see pocket --help)"));
    }
    if ((flag->commands & CommandBit(p.command)) == 0) {
      return absl::InvalidArgumentError(absl::StrCat("--", name, " is not a flag of 'pocket ",
                                                     CommandName(p.command),
                                                     "' (see pocket --help)"));
    }
    if (flag->value_name == nullptr) {
      if (has_value) {
        return absl::InvalidArgumentError(absl::StrCat("--", name, " takes no value"));
      }
    } else if (!has_value) {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(absl::StrCat("--", name, " needs a value"));
      }
      value = args[++i];
    }
    if (absl::Status s = flag->set(value, &p); !s.ok()) return s;
  }
  if (p.command == PocketCommand::kGenerate && p.input.empty()) {
    return absl::InvalidArgumentError("pocket generate needs --input FILE");
  }
  if ((p.command == PocketCommand::kInfo || p.command == PocketCommand::kHealth) &&
      p.server.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("pocket ", CommandName(p.command), " needs --server HOST:PORT"));
  }
  return p;
}

std::string PocketUsage() {
  std::string usage =
      "pocket: contour-parallel pocket toolpaths by fast marching (pocketing.v1), computed in "
      "this process or by pocketd.\n\n"
      "Usage:\n"
      "  pocket generate --input FILE [--server HOST:PORT] [--output FILE.jsonl] "
      "[--svg FILE.svg] [--gcode FILE.nc] [flags]\n"
      "  pocket info --server HOST:PORT [--timeout SECONDS] [--json] [--retries N]\n"
      "  pocket health --server HOST:PORT [--service NAME] [--timeout SECONDS]\n"
      "  pocket --help\n\n"
      "generate: reads a pocket, runs one job per pocket (a drawing with several disjoint "
      "outer loops is several pockets) and writes what was asked: the JSON lines hold every "
      "job's events in job order, the picture and the program hold every pocket. A progress "
      "line (level, offset, loops, elapsed) is drawn on stderr when it is a terminal.\n"
      "info: prints the server's version, schemes and limits.\n"
      "health: prints the grpc.health.v1 status; exit 0 only when SERVING (a container's "
      "probe).\n\n"
      "Several pockets: every job runs even when one fails; the JSON lines hold the events "
      "each job sent, the picture and the program the pockets whose job succeeded (the "
      "program names the failed ones in a comment); each failed pocket is named on stderr "
      "with its reason (a field violation in a pocket also with the place in the drawing it "
      "was read from, when known, and its start point). A write error stops at once; so "
      "does a --server that stays UNAVAILABLE (the pockets not run are named).\n"
      "Nothing to cut: a job that succeeds without any toolpath (the tool fits nowhere) gets "
      "'pocket: warning: <pocket>: nothing to cut: <reason>' on stderr and a '(nothing to "
      "cut: <reason>)' comment in the program where its moves would be.\n\n"
      "Exit status: 0 success (also when some pockets have nothing to cut, as long as one "
      "is cut); 1 a job or call failed (the status code and every field violation are "
      "printed; the other pockets are still written) or health is not SERVING; 2 a usage "
      "error or an unreadable input (with --strict also a drawing with a stray piece); 3 "
      "every job succeeded but no pocket has anything to cut (the outputs are still "
      "written).\n";
  const std::vector<std::pair<const char*, const char*>> sections = {
      {"files", "Files and server"},
      {"job",
       "Job (override the input; for .dxf and .svg --tool-radius and --stepover are "
       "required)"},
      {"machining",
       "Machining plan (any of these asks for one; the server then also streams the passes "
       "and reports coverage)"},
      {"drawing", "Drawings"},
      {"gcode", "G-code (lengths in the input's unit)"},
      {"picture", "Picture"},
      {"connection", "Connection and limits"},
      {"info", "info and health"}};
  for (const auto& [key, title] : sections) {
    absl::StrAppend(&usage, "\n", title, ":\n");
    for (const Flag& f : Flags()) {
      if (absl::string_view(f.section) != key) continue;
      std::vector<std::string> commands;
      if (f.commands & kGen) commands.push_back("generate");
      if (f.commands & kInfo) commands.push_back("info");
      if (f.commands & kHealth) commands.push_back("health");
      absl::StrAppendFormat(&usage, "  --%s%s%s   [%s]\n      %s\n", f.name,
                            f.value_name ? "=" : "", f.value_name ? f.value_name : "",
                            absl::StrJoin(commands, ", "), f.help);
    }
  }
  absl::StrAppend(&usage, "\n  --help\n      print this text and exit 0\n");
  return usage;
}

void ApplyJobFlags(const PocketInvocation& p, v1::GenerateToolpathRequest* request) {
  if (p.tool_radius) request->set_tool_radius(*p.tool_radius);
  if (p.stepover) request->set_stepover(*p.stepover);
  if (p.grid_resolution) request->set_grid_resolution(*p.grid_resolution);
  if (p.scheme) request->set_scheme(*p.scheme);
  if (p.tolerance) request->set_tolerance(*p.tolerance);
  if (p.max_levels) request->set_max_levels(*p.max_levels);
  if (p.boundary_sample_ratio) request->set_boundary_sample_ratio(*p.boundary_sample_ratio);
  if (p.label) request->set_label(*p.label);
  if (p.machining) request->mutable_machining()->MergeFrom(*p.machining);
  if (request->has_machining() && request->machining().entry_depth() == 0.0) {
    const GcodeOptions& g = p.gcode_options;
    request->mutable_machining()->set_entry_depth(
        g.step_down > 0.0 && g.step_down < g.depth ? g.step_down : g.depth);
  }
}

namespace {

// A character of a field path ("pocket.islands[0].segments[3].arc.radius").
bool IsPathChar(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' ||
         c == ']';
}

// ConsumeIndex removes "[<n>]" from the front of `s` and sets `index`; false
// (s unchanged) when `s` does not start with one.
bool ConsumeIndex(absl::string_view* s, size_t* index) {
  absl::string_view rest = *s;
  if (!absl::ConsumePrefix(&rest, "[")) return false;
  const size_t close = rest.find(']');
  // At most 9 digits: an index beyond any pocket, never an overflow.
  if (close == absl::string_view::npos || close == 0 || close > 9) return false;
  uint32_t value = 0;
  if (!absl::SimpleAtoi(rest.substr(0, close), &value)) return false;
  for (char c : rest.substr(0, close)) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) return false;
  }
  *index = value;
  rest.remove_prefix(close + 1);
  *s = rest;
  return true;
}

// PocketPath is a field path's place in a pocket: loop 0 the boundary, 1 + i
// island i; segment nullopt: the loop as a whole.
struct PocketPath {
  size_t loop = 0;
  std::optional<size_t> segment;
};

std::optional<PocketPath> ParsePocketPath(absl::string_view field) {
  PocketPath path;
  if (absl::ConsumePrefix(&field, "pocket.boundary")) {
    path.loop = 0;
  } else if (absl::ConsumePrefix(&field, "pocket.islands")) {
    size_t island = 0;
    if (!ConsumeIndex(&field, &island)) return std::nullopt;
    path.loop = 1 + island;
  } else {
    return std::nullopt;
  }
  if (field.empty()) return path;
  if (field.front() != '.') return std::nullopt;  // "pocket.boundaryX": not a loop
  size_t segment = 0;
  if (absl::ConsumePrefix(&field, ".segments") && ConsumeIndex(&field, &segment)) {
    path.segment = segment;
  }
  return path;
}

// AnnotatePaths returns `text` with " (<place>)" after every pocket field
// path whose place is known.
std::string AnnotatePaths(absl::string_view text, const v1::Pocket& pocket,
                          const std::vector<std::vector<std::string>>& sources, LengthUnit unit) {
  std::string out;
  size_t done = 0;
  for (size_t at = text.find("pocket."); at != absl::string_view::npos;
       at = text.find("pocket.", done)) {
    size_t end = at;
    while (end < text.size() && IsPathChar(text[end])) ++end;
    // A sentence's full stop is not part of the path.
    while (end > at && text[end - 1] == '.') --end;
    absl::StrAppend(&out, text.substr(done, end - done));
    done = end;
    if (at > 0 && IsPathChar(text[at - 1])) continue;  // "xpocket.": another name
    const std::string place = PocketFieldPlace(text.substr(at, end - at), pocket, sources, unit);
    if (!place.empty()) absl::StrAppend(&out, " (", place, ")");
  }
  absl::StrAppend(&out, text.substr(done));
  return out;
}

}  // namespace

std::string PocketFieldPlace(absl::string_view field, const v1::Pocket& pocket,
                             const std::vector<std::vector<std::string>>& sources,
                             LengthUnit unit) {
  const std::optional<PocketPath> path = ParsePocketPath(field);
  if (!path || path->loop >= sources.size()) return "";
  const std::vector<std::string>& names = sources[path->loop];
  const v1::Loop* loop = nullptr;
  if (path->loop == 0) {
    loop = &pocket.boundary();
  } else if (path->loop - 1 < static_cast<size_t>(pocket.islands_size())) {
    loop = &pocket.islands(static_cast<int>(path->loop - 1));
  }
  if (path->segment) {
    const size_t s = *path->segment;
    if (s >= names.size() || names[s].empty()) return "";
    std::string place = names[s];
    if (loop != nullptr && s < static_cast<size_t>(loop->segments_size()) &&
        loop->segments(static_cast<int>(s)).curve_case() != v1::Segment::CURVE_NOT_SET) {
      const Vec2 start = internal::StartPoint(loop->segments(static_cast<int>(s)));
      if (std::isfinite(start.x) && std::isfinite(start.y)) {
        absl::StrAppendFormat(&place, ", from (%.6g, %.6g) %s", start.x, start.y,
                              LengthUnitName(unit));
      }
    }
    return place;
  }
  // The loop as a whole: the places it was made from, each once.
  constexpr size_t kMaxNamed = 3;
  std::vector<absl::string_view> named;
  std::set<absl::string_view> seen;
  for (const std::string& name : names) {
    if (name.empty() || !seen.insert(name).second) continue;
    if (named.size() < kMaxNamed) named.push_back(name);
  }
  std::string place = absl::StrJoin(named, "; ");
  if (seen.size() > named.size()) {
    absl::StrAppend(&place, " and ", seen.size() - named.size(), " more");
  }
  return place;
}

ClientStatus LocateStatus(const ClientStatus& status, const v1::Pocket& pocket,
                          const std::vector<std::vector<std::string>>& sources, LengthUnit unit) {
  ClientStatus located = status;
  located.message = AnnotatePaths(status.message, pocket, sources, unit);
  for (RequestFieldViolation& v : located.field_violations) {
    v.field = AnnotatePaths(v.field, pocket, sources, unit);
  }
  return located;
}

int RunGenerateDrawing(const PocketInvocation& invocation, const ImportedDrawing& drawing,
                       std::ostream& out, std::ostream& err, bool err_is_terminal) {
  if (absl::Status s = CheckDrawingFlags(invocation, "drawing"); !s.ok()) {
    err << "pocket: " << s.message() << "\n";
    return kPocketExitUsage;
  }
  return RunJobs(invocation, DrawingInput(invocation, drawing), out, err, err_is_terminal);
}

int RunPocket(const PocketInvocation& invocation, std::ostream& out, std::ostream& err,
              bool err_is_terminal) {
  switch (invocation.command) {
    case PocketCommand::kHelp:
      out << PocketUsage();
      return kPocketExitOk;
    case PocketCommand::kGenerate:
      return RunGenerate(invocation, out, err, err_is_terminal);
    case PocketCommand::kInfo:
      return RunInfo(invocation, out, err);
    case PocketCommand::kHealth:
      return RunHealth(invocation, out, err);
  }
  return kPocketExitUsage;
}

}  // namespace pocketing::client
