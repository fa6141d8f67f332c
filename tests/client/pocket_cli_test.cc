// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The `pocket` command line: parsing, overrides, required flags, --help, and
// the input errors RunPocket reports before any job runs.

#include "client/pocket_cli.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "absl/strings/str_format.h"
#include "client/internal/curves.h"
#include "client/internal/gcode_reader.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/synthetic_job.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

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

  // The engagement flags ask for the report; the limit is in degrees.
  p = ParsePocketArgs({"generate", "--input=x.json", "--engagement-limit=60", "--svg-color",
                       "engagement", "--feed-by-engagement", "--max-feed-scale=3"});
  ASSERT_TRUE(p.ok()) << p.status();
  v1::GenerateToolpathRequest engaged;
  ApplyJobFlags(*p, &engaged);
  EXPECT_TRUE(engaged.machining().report_engagement());
  EXPECT_NEAR(engaged.machining().engagement_limit(), std::numbers::pi / 3, 1e-15);
  EXPECT_TRUE(p->svg_color_by_engagement);
  EXPECT_TRUE(p->gcode_options.feed_by_engagement);
  EXPECT_EQ(p->gcode_options.max_feed_scale, 3.0);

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
      {{"generate", "--input=a.json", "--engagement-limit=0"}, "--engagement-limit=0"},
      {{"generate", "--input=a.json", "--engagement-limit=181"}, "--engagement-limit=181"},
      {{"generate", "--input=a.json", "--svg-color=rainbow"}, "offset or engagement"},
      {{"generate", "--input=a.json", "--max-feed-scale=20"}, "--max-feed-scale=20"},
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

TEST(PocketCliTest, StrictIsASwitchOfGenerate) {
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs({"generate", "--input=a.dxf"});
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_FALSE(p->strict);
  p = ParsePocketArgs({"generate", "--input=a.dxf", "--strict"});
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_TRUE(p->strict);
  p = ParsePocketArgs({"generate", "--input=a.dxf", "--strict=yes"});
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(std::string(p.status().message()), HasSubstr("--strict takes no value"));
  p = ParsePocketArgs({"info", "--server=h:1", "--strict"});
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(std::string(p.status().message()), HasSubstr("not a flag of 'pocket info'"));
  EXPECT_THAT(PocketUsage(), HasSubstr("--strict   [generate]"));
}

// TempDirRemover removes, after each test, the directory TempPath made for
// it.
class TempDirRemover : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo&) override {
    if (dir_.empty()) return;
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
    dir_.clear();
  }
  std::filesystem::path dir_;
};

TempDirRemover& Remover() {
  static TempDirRemover* remover = [] {
    auto* r = new TempDirRemover;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(r);
    return r;
  }();
  return *remover;
}

// TempPath returns a fresh path in a directory of this test's own (named
// after the test and this process), removed when the test ends.
std::string TempPath(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) /
      absl::StrFormat("%s_%d", ::testing::UnitTest::GetInstance()->current_test_info()->name(),
                      getpid());
  std::filesystem::create_directories(dir);
  Remover().dir_ = dir;
  const std::filesystem::path path = dir / name;
  std::filesystem::remove(path);
  return path.string();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// DxfLines returns an ASCII DXF whose ENTITIES are LINEs (x1 y1 x2 y2 each).
std::string DxfLines(const std::vector<std::array<double, 4>>& lines) {
  std::string dxf = "  0\nSECTION\n  2\nENTITIES\n";
  for (const auto& l : lines) {
    absl::StrAppendFormat(&dxf, "  0\nLINE\n  8\n0\n 10\n%g\n 20\n%g\n 11\n%g\n 21\n%g\n", l[0],
                          l[1], l[2], l[3]);
  }
  return dxf + "  0\nENDSEC\n  0\nEOF\n";
}

TEST(PocketCliTest, StrictRefusesAStrayPieceThatIsOtherwiseSkipped) {
  const std::string dxf = TempPath("stray.dxf");
  {
    std::ofstream f(dxf);
    // A closed 20 x 20 square and an open LINE far from it.
    f << DxfLines(
        {{0, 0, 20, 0}, {20, 0, 20, 20}, {20, 20, 0, 20}, {0, 20, 0, 0}, {50, 50, 60, 50}});
  }
  const std::string nc = TempPath("stray.nc");
  std::string err;
  EXPECT_EQ(RunCli({"generate", "--input", dxf, "--tool-radius=2", "--stepover=1.5", "--gcode", nc},
                   &err),
            kPocketExitOk)
      << err;
  EXPECT_THAT(err, HasSubstr("pocket: warning: "));
  EXPECT_TRUE(std::filesystem::exists(nc));
  std::filesystem::remove(nc);
  EXPECT_EQ(RunCli({"generate", "--input", dxf, "--tool-radius=2", "--stepover=1.5", "--gcode", nc,
                    "--strict"},
                   &err),
            kPocketExitUsage)
      << err;
  EXPECT_THAT(err, HasSubstr("LINE"));
  EXPECT_FALSE(std::filesystem::exists(nc));
}

// Two 10-unit-apart test pockets: a sound 20 x 20 square, and a square whose
// bottom edge has a piece shorter than the tolerance (0.0005 < 0.001), which
// the server refuses as pocket.boundary.segments[1].line.end.
ImportedDrawing SoundAndRefusedPockets() {
  ImportedDrawing drawing;
  v1::Pocket sound;
  *sound.mutable_boundary() = testing::SquareLoop(0, 0, 20, 20);
  drawing.pockets.push_back(sound);
  drawing.segment_sources.push_back(
      {{"LINE (handle 10, layer 0) at line 10", "LINE (handle 11, layer 0) at line 20",
        "LINE (handle 12, layer 0) at line 30", "LINE (handle 13, layer 0) at line 40"}});
  v1::Pocket refused;
  const std::vector<Vec2> corners = {{30, 0}, {40, 0}, {40.0005, 0}, {50, 0}, {50, 20}, {30, 20}};
  for (size_t i = 0; i < corners.size(); ++i) {
    *refused.mutable_boundary()->add_segments() =
        internal::MakeLine(corners[i], corners[(i + 1) % corners.size()]);
  }
  drawing.pockets.push_back(refused);
  drawing.segment_sources.push_back(
      {{"LINE (handle 20, layer 0) at line 100", "LINE (handle 21, layer 0) at line 110",
        "LINE (handle 22, layer 0) at line 120", "", "", ""}});
  return drawing;
}

TEST(PocketCliTest, FieldPathsMapToTheirPlaceInTheDrawing) {
  const ImportedDrawing d = SoundAndRefusedPockets();
  const v1::Pocket& pocket = d.pockets[1];
  const auto& sources = d.segment_sources[1];
  EXPECT_EQ(PocketFieldPlace("pocket.boundary.segments[1].line.end", pocket, sources,
                             LengthUnit::kMillimetre),
            "LINE (handle 21, layer 0) at line 110, from (40, 0) mm");
  EXPECT_EQ(PocketFieldPlace("pocket.boundary.segments[2]", pocket, sources, LengthUnit::kInch),
            "LINE (handle 22, layer 0) at line 120, from (40.0005, 0) in");
  // The loop as a whole: its places, each once, at most three named.
  EXPECT_EQ(PocketFieldPlace("pocket.boundary", pocket, sources, LengthUnit::kMillimetre),
            "LINE (handle 20, layer 0) at line 100; LINE (handle 21, layer 0) at line 110; "
            "LINE (handle 22, layer 0) at line 120");
  EXPECT_EQ(PocketFieldPlace("pocket.boundary", d.pockets[0], {{"A", "B", "A", "C", "D", "E"}},
                             LengthUnit::kMillimetre),
            "A; B; C and 2 more");
  // Unknown places give nothing: an empty source, a segment or loop out of
  // range, a field outside the pocket's loops, a malformed path.
  for (const char* field : {"pocket.boundary.segments[3]", "pocket.boundary.segments[6]",
                            "pocket.islands[0]", "pocket.islands[0].segments[0]", "tolerance",
                            "pocket", "pocket.boundaryX", "pocket.islands[x].segments[0]",
                            "pocket.islands[99999999999999].segments[0]", "pocket.islands[-1]"}) {
    EXPECT_EQ(PocketFieldPlace(field, pocket, sources, LengthUnit::kMillimetre), "") << field;
  }
  EXPECT_EQ(PocketFieldPlace("pocket.boundary.segments[1]", pocket, {}, LengthUnit::kMillimetre),
            "");

  ClientStatus status = MakeClientStatus(
      grpc::StatusCode::INVALID_ARGUMENT,
      "invalid request: pocket.boundary.segments[1].line.end: line is shorter (and 1 more)");
  status.field_violations = {{"pocket.boundary.segments[1].line.end", "line is shorter"},
                             {"stepover", "must be > 0"},
                             {"pocket.boundary.segments[3]", "unknown place"}};
  const ClientStatus located = LocateStatus(status, pocket, sources, LengthUnit::kMillimetre);
  EXPECT_EQ(located.message,
            "invalid request: pocket.boundary.segments[1].line.end (LINE (handle 21, layer 0) at "
            "line 110, from (40, 0) mm): line is shorter (and 1 more)");
  ASSERT_EQ(located.field_violations.size(), 3u);
  EXPECT_EQ(located.field_violations[0].field,
            "pocket.boundary.segments[1].line.end (LINE (handle 21, layer 0) at line 110, from "
            "(40, 0) mm)");
  EXPECT_EQ(located.field_violations[1].field, "stepover");
  EXPECT_EQ(located.field_violations[2].field, "pocket.boundary.segments[3]");
  EXPECT_EQ(located.code, grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(PocketCliTest, ARefusedPocketIsNamedWithItsPlaceAndTheOthersAreWritten) {
  const std::string nc = TempPath("plate.nc"), svg = TempPath("plate.svg"),
                    jsonl = TempPath("plate.jsonl");
  absl::StatusOr<PocketInvocation> p =
      ParsePocketArgs({"generate", "--input=drawings/plate.dxf", "--tool-radius=2",
                       "--stepover=1.5", "--gcode", nc, "--svg", svg, "--output", jsonl});
  ASSERT_TRUE(p.ok()) << p.status();
  std::ostringstream out, err;
  EXPECT_EQ(RunGenerateDrawing(*p, SoundAndRefusedPockets(), out, err, false), kPocketExitFailed);
  // The refusal names the pocket, the field, and the place in the drawing.
  EXPECT_THAT(err.str(), HasSubstr("pocket: pocket 2 of 2 (plate#2) failed: INVALID_ARGUMENT"));
  EXPECT_THAT(err.str(), HasSubstr("pocket.boundary.segments[1].line.end (LINE (handle 21, layer "
                                   "0) at line 110, from (40, 0) mm): line is shorter than the "
                                   "tolerance"));
  EXPECT_THAT(err.str(), HasSubstr("1 of 2 pockets failed: pocket 2 of 2 (plate#2); the other 1 "
                                   "were written"));
  EXPECT_THAT(out.str(), HasSubstr("pocket 2 of 2 (plate#2): failed (INVALID_ARGUMENT)"));
  EXPECT_THAT(out.str(), HasSubstr("pocket 1 of 2 (plate#1): "));
  // The sound pocket is written: cut inside its own square only, and the
  // program says which pocket is missing.
  const std::string program_text = ReadText(nc);
  EXPECT_THAT(program_text, HasSubstr("(pocketing: plate#1)"));
  EXPECT_THAT(program_text, HasSubstr("(pocket 2 of 2 [plate#2] failed: not in this program)"));
  absl::StatusOr<internal::GcodeProgram> program = internal::ParseGcode(program_text);
  ASSERT_TRUE(program.ok()) << program.status();
  const std::vector<internal::CuttingPath> paths = internal::CuttingPaths(*program, 1e-3);
  ASSERT_FALSE(paths.empty());
  for (const internal::CuttingPath& path : paths) {
    for (Vec2 q : path.points) EXPECT_LT(q.x, 20.0);
  }
  EXPECT_THAT(ReadText(svg), HasSubstr("1 of 2 pockets failed, not shown"));
  const std::string events = ReadText(jsonl);
  EXPECT_THAT(events, HasSubstr("plate#1"));
  size_t summaries = 0;
  for (size_t at = events.find("\"summary\""); at != std::string::npos;
       at = events.find("\"summary\"", at + 1)) {
    ++summaries;
  }
  EXPECT_EQ(summaries, 1u);
}

TEST(PocketCliTest, EveryPocketRefusedWritesNoProgram) {
  ImportedDrawing drawing = SoundAndRefusedPockets();
  drawing.pockets.erase(drawing.pockets.begin());
  drawing.segment_sources.erase(drawing.segment_sources.begin());
  const std::string nc = TempPath("refused.nc");
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs(
      {"generate", "--input=refused.dxf", "--tool-radius=2", "--stepover=1.5", "--gcode", nc});
  ASSERT_TRUE(p.ok()) << p.status();
  std::ostringstream out, err;
  EXPECT_EQ(RunGenerateDrawing(*p, drawing, out, err, false), kPocketExitFailed);
  EXPECT_THAT(err.str(), HasSubstr("pocket: refused failed: INVALID_ARGUMENT"));
  EXPECT_THAT(err.str(), HasSubstr("(LINE (handle 21, layer 0) at line 110, from (40, 0) mm)"));
  EXPECT_FALSE(std::filesystem::exists(nc));
  EXPECT_THAT(out.str(), HasSubstr("wrote nothing"));
}

TEST(PocketCliTest, AnUnavailableServerStopsTheRemainingPockets) {
  // Port 1 on loopback: nothing listens, the call fails UNAVAILABLE at once.
  const std::string nc = TempPath("down.nc");
  absl::StatusOr<PocketInvocation> p =
      ParsePocketArgs({"generate", "--input=down.dxf", "--tool-radius=2", "--stepover=1.5",
                       "--gcode", nc, "--server=127.0.0.1:1", "--retries=0", "--deadline=10"});
  ASSERT_TRUE(p.ok()) << p.status();
  std::ostringstream out, err;
  EXPECT_EQ(RunGenerateDrawing(*p, SoundAndRefusedPockets(), out, err, false), kPocketExitFailed);
  EXPECT_THAT(err.str(), HasSubstr("pocket 1 of 2 (down#1) failed on 127.0.0.1:1: UNAVAILABLE"));
  EXPECT_THAT(err.str(), HasSubstr("the other 1 pockets were not run"));
  EXPECT_THAT(err.str(),
              HasSubstr("2 of 2 pockets failed: pocket 1 of 2 (down#1), pocket 2 of 2 (down#2)"));
  EXPECT_FALSE(std::filesystem::exists(nc));
}

TEST(PocketCliTest, NothingToCutWarnsCommentsTheProgramAndSetsTheExitStatus) {
  // A 20 x 20 square and a 2 x 2 one, where a tool of radius 2 fits nowhere.
  ImportedDrawing drawing;
  drawing.pockets.resize(2);
  *drawing.pockets[0].mutable_boundary() = testing::SquareLoop(0, 0, 20, 20);
  *drawing.pockets[1].mutable_boundary() = testing::SquareLoop(30, 0, 32, 2);
  const std::string nc = TempPath("holes.nc");
  absl::StatusOr<PocketInvocation> p = ParsePocketArgs(
      {"generate", "--input=holes.svg", "--tool-radius=2", "--stepover=1.5", "--gcode", nc});
  ASSERT_TRUE(p.ok()) << p.status();
  {
    // One pocket cut, one not: success, with the warning.
    std::ostringstream out, err;
    EXPECT_EQ(RunGenerateDrawing(*p, drawing, out, err, false), kPocketExitOk) << err.str();
    EXPECT_THAT(err.str(), HasSubstr("pocket: warning: pocket 2 of 2 (holes#2): nothing to cut: "
                                     "the tool (radius 2) does not fit anywhere"));
    EXPECT_THAT(err.str(), Not(HasSubstr("holes#1): nothing to cut")));
    EXPECT_THAT(out.str(), HasSubstr("pocket 2 of 2 (holes#2): 0 levels, 0 contours"));
    const std::string text = ReadText(nc);
    EXPECT_THAT(text, HasSubstr("(pocket 2 of 2: holes#2)\n(nothing to cut: the tool [radius 2] "
                                "does not fit anywhere"));
    absl::StatusOr<internal::GcodeProgram> program = internal::ParseGcode(text);
    ASSERT_TRUE(program.ok()) << program.status();
    EXPECT_FALSE(internal::CuttingPaths(*program, 1e-3).empty());
  }
  {
    // Nothing cut at all: the distinct exit status, the program still
    // written and valid, saying why.
    drawing.pockets.erase(drawing.pockets.begin());
    std::filesystem::remove(nc);
    std::ostringstream out, err;
    EXPECT_EQ(RunGenerateDrawing(*p, drawing, out, err, false), kPocketExitNothingToCut)
        << err.str();
    EXPECT_THAT(err.str(),
                HasSubstr("pocket: warning: holes: nothing to cut: the tool (radius 2)"));
    EXPECT_THAT(err.str(), HasSubstr("no pocket has anything to cut (exit status 3)"));
    const std::string text = ReadText(nc);
    EXPECT_THAT(text, HasSubstr("(nothing to cut: the tool [radius 2] does not fit anywhere"));
    absl::StatusOr<internal::GcodeProgram> program = internal::ParseGcode(text);
    ASSERT_TRUE(program.ok()) << program.status();
    EXPECT_TRUE(program->saw_end);
    EXPECT_TRUE(internal::CuttingPaths(*program, 1e-3).empty());
  }
}

}  // namespace
}  // namespace pocketing::client
