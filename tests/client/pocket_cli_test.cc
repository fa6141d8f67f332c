// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The `pocket` command line: parsing, overrides, required flags, --help, and
// the input errors RunPocket reports before any job runs.

#include "client/pocket_cli.h"

#include <sstream>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using ::testing::HasSubstr;

TEST(PocketCliTest, ParsesGenerateWithEveryKindOfFlag) {
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs({"generate",
                                                        "--input",
                                                        "a.dxf",
                                                        "--server=127.0.0.1:5",
                                                        "--output",
                                                        "o.jsonl",
                                                        "--svg=o.svg",
                                                        "--gcode",
                                                        "o.nc",
                                                        "--tool-radius",
                                                        "3",
                                                        "--stepover=4",
                                                        "--grid",
                                                        "0.5",
                                                        "--scheme",
                                                        "multi_stencil",
                                                        "--tolerance",
                                                        "0.01",
                                                        "--max-levels",
                                                        "7",
                                                        "--dialect",
                                                        "linuxcnc",
                                                        "--feed",
                                                        "900",
                                                        "--plunge-feed",
                                                        "100",
                                                        "--depth",
                                                        "2",
                                                        "--safe-z",
                                                        "8",
                                                        "--no-arcs",
                                                        "--layer",
                                                        "A",
                                                        "--layer",
                                                        "B",
                                                        "--keep-inches",
                                                        "--retries",
                                                        "0",
                                                        "--deadline",
                                                        "5"});
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->command, PocketCommand::kGenerate);
  EXPECT_EQ(p->input, "a.dxf");
  EXPECT_EQ(p->server, "127.0.0.1:5");
  EXPECT_EQ(p->output_jsonl, "o.jsonl");
  EXPECT_EQ(p->svg, "o.svg");
  EXPECT_EQ(p->gcode, "o.nc");
  EXPECT_EQ(p->tool_radius, 3.0);
  EXPECT_EQ(p->stepover, 4.0);
  EXPECT_EQ(p->grid_resolution, 0.5);
  EXPECT_EQ(p->scheme, v1::SCHEME_MULTI_STENCIL);
  EXPECT_EQ(p->tolerance, 0.01);
  EXPECT_EQ(p->max_levels, 7u);
  EXPECT_EQ(p->gcode_options.dialect, GcodeDialect::kLinuxCnc);
  EXPECT_EQ(p->gcode_options.feed_rate, 900);
  EXPECT_EQ(p->gcode_options.plunge_rate, 100);
  EXPECT_EQ(p->gcode_options.depth, 2);
  EXPECT_EQ(p->gcode_options.safe_z, 8);
  EXPECT_FALSE(p->gcode_options.use_arcs);
  EXPECT_THAT(p->layers, ::testing::ElementsAre("A", "B"));
  EXPECT_TRUE(p->keep_inches);
  EXPECT_EQ(p->retries, 0);
  EXPECT_EQ(p->deadline_seconds, 5);
}

TEST(PocketCliTest, FlagsOverrideTheRequestOnlyWhenGiven) {
  absl::StatusOr<PocketInvocation> p =
      ParsePocketArgs({"generate", "--input=x.json", "--stepover", "5", "--scheme", "axis"});
  ASSERT_TRUE(p.ok()) << p.status();
  v1::GenerateToolpathRequest r;
  r.set_tool_radius(11);
  r.set_stepover(22);
  r.set_grid_resolution(1);
  r.set_label("keep");
  ApplyJobFlags(*p, &r);
  EXPECT_EQ(r.tool_radius(), 11);
  EXPECT_EQ(r.stepover(), 5);
  EXPECT_EQ(r.grid_resolution(), 1);
  EXPECT_EQ(r.scheme(), v1::SCHEME_AXIS);
  EXPECT_EQ(r.label(), "keep");
}

TEST(PocketCliTest, MachiningFlagsAskForAPlanAndMergeOverTheInput) {
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs(
      {"generate", "--input=x.json", "--order", "outside-in", "--direction=conventional",
       "--stock=0.25", "--finish-pass", "--clear-residuals", "--adapt-stepover", "--entry=ramp",
       "--entry-angle=0.1", "--helix-radius=1.5", "--lead-in=2", "--depth=3", "--step-down=1"});
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_TRUE(p->machining.has_value());
  v1::GenerateToolpathRequest r;
  r.set_tool_radius(4);
  r.mutable_machining()->set_coverage_resolution(0.5);                       // from the input: kept
  r.mutable_machining()->set_order(v1::MachiningOptions::ORDER_INSIDE_OUT);  // overridden
  ApplyJobFlags(*p, &r);
  const v1::MachiningOptions& m = r.machining();
  EXPECT_EQ(m.order(), v1::MachiningOptions::ORDER_OUTSIDE_IN);
  EXPECT_EQ(m.cut_direction(), v1::CUT_DIRECTION_CONVENTIONAL);
  EXPECT_EQ(m.stock_to_leave(), 0.25);
  EXPECT_TRUE(m.finish_pass());
  EXPECT_TRUE(m.clear_residuals());
  EXPECT_TRUE(m.adapt_stepover());
  EXPECT_EQ(m.entry(), v1::ENTRY_KIND_RAMP);
  EXPECT_EQ(m.entry_angle(), 0.1);
  EXPECT_EQ(m.helix_radius(), 1.5);
  ASSERT_TRUE(m.has_lead_in());
  EXPECT_EQ(m.lead_in(), 2);
  EXPECT_EQ(m.coverage_resolution(), 0.5);
  EXPECT_EQ(m.entry_depth(), 1);  // the step-down: one layer's depth

  // --plan alone: a plan with every default; the entry depth is the whole
  // depth when there is no step-down.
  p = ParsePocketArgs({"generate", "--input=x.json", "--plan", "--depth=2.5"});
  ASSERT_TRUE(p.ok()) << p.status();
  v1::GenerateToolpathRequest plain;
  ApplyJobFlags(*p, &plain);
  ASSERT_TRUE(plain.has_machining());
  EXPECT_EQ(plain.machining().order(), v1::MachiningOptions::ORDER_UNSPECIFIED);
  EXPECT_FALSE(plain.machining().has_lead_in());
  EXPECT_EQ(plain.machining().entry_depth(), 2.5);

  // No machining flag and no machining in the input: levels only.
  p = ParsePocketArgs({"generate", "--input=x.json", "--step-down=1"});
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_FALSE(p->machining.has_value());
  v1::GenerateToolpathRequest levels_only;
  ApplyJobFlags(*p, &levels_only);
  EXPECT_FALSE(levels_only.has_machining());
}

TEST(PocketCliTest, ErrorsNameTheFlag) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{}, "no command"},
      {{"mill"}, "unknown command 'mill'"},
      {{"generate"}, "--input"},
      {{"generate", "--input"}, "--input needs a value"},
      {{"generate", "--input=a.json", "--frobnicate=1"}, "unknown flag --frobnicate"},
      {{"generate", "--input=a.json", "--tool-radius=big"}, "--tool-radius=big"},
      {{"generate", "--input=a.json", "--scheme=fast"}, "axis, multi_stencil or exact"},
      {{"generate", "--input=a.json", "--dialect=fanuc"}, "grbl or linuxcnc"},
      {{"generate", "--input=a.json", "--decimals=9"}, "--decimals=9"},
      {{"generate", "--input=a.json", "--no-arcs=yes"}, "takes no value"},
      {{"generate", "--input=a.json", "--service=x"}, "not a flag of 'pocket generate'"},
      {{"generate", "--input=a.json", "--server=nocolon"}, "HOST:PORT"},
      {{"generate", "--input=a.json", "--order=random"}, "inside-out or outside-in"},
      {{"generate", "--input=a.json", "--direction=up"}, "climb or conventional"},
      {{"generate", "--input=a.json", "--entry=drill"}, "helix, ramp or plunge"},
      {{"generate", "--input=a.json", "--entry-angle=steep"}, "--entry-angle=steep"},
      {{"generate", "--input=a.json", "--stock=nan"}, "--stock=nan"},
      {{"generate", "--input=a.json", "--finish-pass=1"}, "takes no value"},
      {{"info"}, "needs --server"},
      {{"health", "--timeout=1"}, "needs --server"},
      {{"health", "--server=h:1", "--input=a.json"}, "not a flag of 'pocket health'"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<PocketInvocation> p = ParsePocketArgs(c.args);
    ASSERT_FALSE(p.ok()) << ::testing::PrintToString(c.args);
    EXPECT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(p.status().message()), HasSubstr(c.message))
        << ::testing::PrintToString(c.args);
  }
}

TEST(PocketCliTest, HelpDocumentsEveryCommandAndFlag) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--help"}, {"help"}, {"generate", "--help"}}) {
    absl::StatusOr<PocketInvocation> p = ParsePocketArgs(args);
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->command, PocketCommand::kHelp);
  }
  const std::string usage = PocketUsage();
  for (const char* word : {"pocket generate",
                           "pocket info",
                           "pocket health",
                           "--input=FILE",
                           "--server=HOST:PORT",
                           "--output=FILE.jsonl",
                           "--svg=FILE.svg",
                           "--gcode=FILE.nc",
                           "--tool-radius=R",
                           "--stepover=S",
                           "--grid=H",
                           "--scheme=axis|multi_stencil|exact",
                           "--tolerance=T",
                           "--max-levels=N",
                           "--sample-ratio",
                           "--label",
                           "--keep-inches",
                           "--layer",
                           "--unit",
                           "--dialect=grbl|linuxcnc",
                           "--feed",
                           "--plunge-feed",
                           "--depth",
                           "--step-down",
                           "--safe-z",
                           "--spindle",
                           "--decimals",
                           "--no-arcs",
                           "--arc-tolerance",
                           "--svg-size",
                           "--plan",
                           "--order=inside-out|outside-in",
                           "--direction=climb|conventional",
                           "--stock",
                           "--finish-pass",
                           "--clear-residuals",
                           "--adapt-stepover",
                           "--entry=helix|ramp|plunge",
                           "--entry-angle",
                           "--helix-radius",
                           "--lead-in",
                           "--deadline",
                           "--retries",
                           "--retry-time",
                           "--max-grid-nodes",
                           "--timeout",
                           "--service",
                           "--json",
                           "--help",
                           "Exit status",
                           "SERVING"}) {
    EXPECT_THAT(usage, HasSubstr(word));
  }
  std::ostringstream out, err;
  EXPECT_EQ(RunPocket(*ParsePocketArgs({"--help"}), out, err, false), kPocketExitOk);
  EXPECT_EQ(out.str(), usage);
}

int RunCli(const std::vector<std::string>& args, std::string* err_text) {
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs(args);
  if (!p.ok()) return -1;
  std::ostringstream out, err;
  const int code = RunPocket(*p, out, err, false);
  *err_text = err.str();
  return code;
}

TEST(PocketCliTest, DrawingsNeedAToolAndUnknownExtensionsAreRefused) {
  std::string err;
  EXPECT_EQ(RunCli({"generate", "--input", testing::ExamplePath("bracket.dxf")}, &err),
            kPocketExitUsage);
  EXPECT_THAT(err, HasSubstr("--tool-radius and --stepover are required"));
  EXPECT_EQ(
      RunCli({"generate", "--input", testing::ExamplePath("plate.svg"), "--tool-radius=2"}, &err),
      kPocketExitUsage);
  EXPECT_THAT(err, HasSubstr("--tool-radius and --stepover are required"));
  EXPECT_EQ(RunCli({"generate", "--input", testing::ExamplePath("README.md")}, &err),
            kPocketExitUsage);
  EXPECT_THAT(err, HasSubstr("unknown input format"));
  EXPECT_EQ(RunCli({"generate", "--input", "/nonexistent/x.json"}, &err), kPocketExitUsage);
  EXPECT_THAT(err, HasSubstr("cannot open /nonexistent/x.json"));
}

}  // namespace
}  // namespace pocketing::client
