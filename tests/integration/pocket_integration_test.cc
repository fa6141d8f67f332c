// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The shipped binaries together: each test starts the real pocketd as a child
// on 127.0.0.1:0 (the bound port read from --port-file), waits for it to be
// healthy with the real `pocket health`, drives it with the real `pocket` on
// the bundled examples, and stops it with SIGTERM, which must end it with
// exit status 0 (checked after every test). Every wait is bounded and every
// child reaped (process_util.h).
//
// What "embedded gives the same output as the server" means here: the JSON
// lines of both runs parse to the same number of events, and event by event
// the messages are equal field for field (doubles bit for bit) once these
// fields, which name the job or time it, are cleared in both:
// JobAccepted.job_id, JobSummary.job_id and JobSummary.{queue, initialize,
// march, contour, total}_seconds (and, for machining plans,
// MachiningSummary.{coverage, plan}_seconds). The G-code programs are then byte for byte
// equal, and the SVG pictures too except their legend's "time:" line.

#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_split.h"
#include "client/drawing.h"
#include "client/dxf_input.h"
#include "client/internal/curves.h"
#include "client/internal/gcode_reader.h"
#include "client/json_input.h"
#include "client/jsonl_output.h"
#include "client/svg_input.h"
#include "core/pocket.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/json_util.h"
#include "google/protobuf/util/message_differencer.h"
#include "gtest/gtest.h"
#include "server/convert.h"
#include "tests/integration/process_util.h"

#ifndef POCKETD_PATH
#error "POCKETD_PATH must name the pocketd binary"
#endif
#ifndef POCKET_PATH
#error "POCKET_PATH must name the pocket binary"
#endif

namespace pocketing::integration {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::Not;
using Events = std::vector<v1::GenerateToolpathResponse>;

constexpr milliseconds kCommandTimeout{180000};

std::string ExamplePath(const std::string& name) {
  return std::string(POCKETING_SOURCE_DIR) + "/examples/" + name;
}

// Pocketd is the server child.
class Pocketd {
 public:
  // Start spawns pocketd on 127.0.0.1:0 with a port file, waits (at most
  // 20 s) for the port, then for `pocket health` to say SERVING (its own
  // --timeout 20 s bounds that).
  ::testing::AssertionResult Start(const std::string& dir) {
    dir_ = dir;
    const std::string port_file = dir + "/pocketd.port";
    if (!child_.Start({POCKETD_PATH, "--listen=127.0.0.1:0", "--port-file=" + port_file,
                       "--workers=2", "--queue=8", "--grace=20"},
                      dir + "/pocketd.stdout", log_path())) {
      return ::testing::AssertionFailure() << "cannot start " << POCKETD_PATH;
    }
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    std::string port;
    while ((port = ReadFileOrEmpty(port_file)).empty()) {
      if (!child_.Running()) return ::testing::AssertionFailure() << "pocketd exited: " << log();
      if (std::chrono::steady_clock::now() > give_up) {
        return ::testing::AssertionFailure() << "no port file after 20 s: " << log();
      }
      std::this_thread::sleep_for(milliseconds(10));
    }
    port.erase(port.find_last_not_of("\n") + 1);
    address_ = "127.0.0.1:" + port;
    if (log().find("listening on " + address_) == std::string::npos) {
      return ::testing::AssertionFailure() << "the log does not name " << address_ << ": " << log();
    }
    const RunResult health =
        RunCommand({POCKET_PATH, "health", "--server", address_, "--timeout", "20"}, dir,
                   "health-at-start", milliseconds(30000));
    if (!health.exit.exited || health.exit.code != 0 || health.out != "SERVING\n") {
      return ::testing::AssertionFailure()
             << "pocket health: " << health.exit.Describe() << " " << health.out << health.err;
    }
    return ::testing::AssertionSuccess();
  }

  // Stop sends SIGTERM and waits (at most 30 s) for the exit.
  ExitReport Stop() {
    child_.Signal(SIGTERM);
    return child_.Wait(milliseconds(30000));
  }

  bool Running() { return child_.Running(); }
  const std::string& address() const { return address_; }
  std::string log_path() const { return dir_ + "/pocketd.log"; }
  std::string log() const { return ReadFileOrEmpty(log_path()); }

 private:
  ChildProcess child_;
  std::string dir_;
  std::string address_;
};

class PocketIntegrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("pocket_integration_");
    ASSERT_TRUE(server_.Start(dir_));
  }

  void TearDown() override {
    if (server_.Running()) {
      const ExitReport exit = server_.Stop();
      EXPECT_TRUE(exit.exited && exit.code == 0) << exit.Describe() << "\n" << server_.log();
    }
    // Failures print what they need (logs, outputs) above; the directory goes.
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  // Pocket runs the pocket binary with `args`.
  RunResult Pocket(const std::vector<std::string>& args, const std::string& tag) {
    std::vector<std::string> argv = {POCKET_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv, dir_, tag, kCommandTimeout);
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  std::string dir_;
  Pocketd server_;
};

// Outputs are the three files of one `pocket generate` run.
struct Outputs {
  std::string jsonl, svg, gcode;
  Events events;
};

// Generate runs `pocket generate` on `input` with `extra` flags, remotely
// when `server` is not empty, writing <tag>.jsonl, .svg and .nc.
Outputs GenerateWith(const std::string& dir, const std::string& input,
                     const std::vector<std::string>& extra, const std::string& server,
                     const std::string& tag) {
  Outputs o{dir + "/" + tag + ".jsonl", dir + "/" + tag + ".svg", dir + "/" + tag + ".nc", {}};
  std::vector<std::string> args = {POCKET_PATH, "generate", "--input", input,     "--output",
                                   o.jsonl,     "--svg",    o.svg,     "--gcode", o.gcode};
  if (!server.empty()) {
    args.push_back("--server");
    args.push_back(server);
  }
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult r = RunCommand(args, dir, tag, kCommandTimeout);
  EXPECT_TRUE(r.exit.exited && r.exit.code == 0) << tag << ": " << r.exit.Describe() << "\n"
                                                 << r.err;
  // stderr is not a terminal: no progress line.
  EXPECT_THAT(r.err, Not(HasSubstr("level 0"))) << tag;
  EXPECT_THAT(r.out, HasSubstr("wrote " + o.jsonl + ", " + o.svg + ", " + o.gcode)) << tag;
  absl::StatusOr<Events> events = client::ParseJsonl(ReadFileOrEmpty(o.jsonl));
  EXPECT_TRUE(events.ok()) << tag << ": " << events.status();
  if (events.ok()) o.events = std::move(*events);
  return o;
}

// SplitJobs cuts a JSON lines stream into jobs, each starting at its
// JobAccepted.
std::vector<Events> SplitJobs(const Events& events) {
  std::vector<Events> jobs;
  for (const v1::GenerateToolpathResponse& e : events) {
    if (e.has_accepted() || jobs.empty()) jobs.emplace_back();
    jobs.back().push_back(e);
  }
  return jobs;
}

std::vector<const v1::OffsetLevel*> Levels(const Events& job) {
  std::vector<const v1::OffsetLevel*> levels;
  for (const v1::GenerateToolpathResponse& e : job) {
    if (e.has_level()) levels.push_back(&e.level());
  }
  return levels;
}

// ExpectStreamOrder checks one job's stream: JobAccepted, then levels 0, 1,
// ... at offsets R + k*S (strictly increasing), then the JobSummary, which
// counts them and repeats the job id and label.
void ExpectStreamOrder(const Events& job, const v1::GenerateToolpathRequest& request) {
  ASSERT_GE(job.size(), 2u);
  ASSERT_TRUE(job.front().has_accepted());
  ASSERT_TRUE(job.back().has_summary());
  const std::string& id = job.front().accepted().job_id();
  EXPECT_FALSE(id.empty());
  double previous = -std::numeric_limits<double>::infinity();
  for (size_t i = 1; i + 1 < job.size(); ++i) {
    ASSERT_TRUE(job[i].has_level()) << "event " << i << " is not a level";
    const v1::OffsetLevel& level = job[i].level();
    EXPECT_EQ(level.index(), i - 1);
    const double want = request.tool_radius() + level.index() * request.stepover();
    EXPECT_NEAR(level.offset(), want, 1e-9 * want);
    EXPECT_GT(level.offset(), previous);
    previous = level.offset();
    EXPECT_GT(level.contours_size(), 0);
  }
  const v1::JobSummary& summary = job.back().summary();
  EXPECT_EQ(summary.level_count(), job.size() - 2);
  EXPECT_EQ(summary.job_id(), id);
  EXPECT_EQ(summary.label(), request.label());
  const v1::JobAccepted& accepted = job.front().accepted();
  EXPECT_EQ(summary.grid_nodes(), uint64_t{accepted.grid_width()} * accepted.grid_height());
}

// CoreBoundary is core's Boundary of the request's pocket (the same input).
Boundary CoreBoundary(const v1::GenerateToolpathRequest& request) {
  const double tolerance = request.tolerance() > 0 ? request.tolerance() : kDefaultTolerance;
  return Boundary::Build(server::ToCorePocket(request.pocket()), tolerance);
}

// ExpectPointsInside checks phi > 0 at every contour point and returns the
// largest |phi - offset|.
double ExpectPointsInside(const Events& job, const v1::GenerateToolpathRequest& request) {
  const Boundary boundary = CoreBoundary(request);
  double worst = 0.0;
  int outside = 0;
  for (const v1::OffsetLevel* level : Levels(job)) {
    for (const v1::Contour& c : level->contours()) {
      for (const v1::Point& p : c.points()) {
        const double phi = boundary.SignedDistance({p.x(), p.y()});
        if (!(phi > 0.0) && ++outside <= 5) {
          ADD_FAILURE() << "level " << level->index() << ": (" << p.x() << ", " << p.y()
                        << ") is not inside the pocket (phi " << phi << ")";
        }
        worst = std::max(worst, std::abs(phi - level->contour_offset()));
      }
    }
    // The contours lie on contour_offset: the level's offset, or at most
    // half the tolerance below it (a level at a pinch or peak).
    EXPECT_LE(level->offset() - level->contour_offset(), 0.5 * request.tolerance() + 1e-15);
    EXPECT_GE(level->offset() - level->contour_offset(), 0.0);
  }
  EXPECT_EQ(outside, 0);
  return worst;
}

// SampledMaxDistance returns the largest phi over a square lattice of
// spacing `spacing` covering the pocket (exact distance queries: no solver).
double SampledMaxDistance(const Boundary& boundary, double spacing) {
  const Box box = boundary.bounds();
  double best = 0.0;
  for (double y = box.min.y; y <= box.max.y; y += spacing) {
    for (double x = box.min.x; x <= box.max.x; x += spacing) {
      best = std::max(best, boundary.SignedDistance({x, y}));
    }
  }
  return best;
}

// ExpectLevelCountFromGeometry checks the number of levels against the
// pocket's largest inscribed distance M, found by brute force: with M_s the
// lattice maximum (spacing s), M - s/sqrt(2) <= M_s <= M, and the solver's
// grid maximum G (spacing h) has M - h/sqrt(2) <= G <= M, so level k (offset
// R + kS) is certainly emitted when R + kS < M_s - h/sqrt(2) and certainly
// not when R + kS >= M_s + s/sqrt(2). The examples' R and S keep every
// offset out of that band, so the count is exact. Returns M_s.
double ExpectLevelCountFromGeometry(const Events& job, const v1::GenerateToolpathRequest& request) {
  const Boundary boundary = CoreBoundary(request);
  const Box box = boundary.bounds();
  const double s = std::max(box.width(), box.height()) / 400.0;
  const double m = SampledMaxDistance(boundary, s);
  const double h = job.front().accepted().grid_resolution();
  const double low = m - h / std::sqrt(2.0) - 1e-9, high = m + s / std::sqrt(2.0) + 1e-9;
  int surely = 0, maybe = 0;
  for (int k = 0;; ++k) {
    const double offset = request.tool_radius() + k * request.stepover();
    if (offset >= high) break;
    ++maybe;
    if (offset < low) ++surely;
  }
  EXPECT_EQ(surely, maybe) << "an offset lies within the uncertainty band [" << low << ", " << high
                           << "): choose another R or S for this example";
  const int levels = static_cast<int>(Levels(job).size());
  EXPECT_GE(levels, surely);
  EXPECT_LE(levels, maybe);
  // The summary's max_distance is G.
  const double g = job.back().summary().max_distance();
  EXPECT_GE(g, low);
  EXPECT_LE(g, high);
  return m;
}

// ExpectFirstLevelRoundsEveryLoop checks the first level: when R is below
// half the smallest gap between two loops (so no two offsets touch), it has
// one outer contour and one hole per island.
void ExpectFirstLevelRoundsEveryLoop(const Events& job,
                                     const v1::GenerateToolpathRequest& request) {
  std::vector<std::vector<Vec2>> loops = {
      client::internal::FlattenLoop(request.pocket().boundary(), 1e-3)};
  for (const v1::Loop& island : request.pocket().islands()) {
    loops.push_back(client::internal::FlattenLoop(island, 1e-3));
  }
  double gap = std::numeric_limits<double>::infinity();
  for (size_t a = 0; a < loops.size(); ++a) {
    for (size_t b = a + 1; b < loops.size(); ++b) {
      for (Vec2 p : loops[a]) {
        for (Vec2 q : loops[b]) gap = std::min(gap, Distance(p, q));
      }
    }
  }
  ASSERT_LT(2 * request.tool_radius(), gap) << "choose a smaller R for this check";
  const std::vector<const v1::OffsetLevel*> levels = Levels(job);
  ASSERT_FALSE(levels.empty());
  int holes = 0;
  for (const v1::Contour& c : levels[0]->contours()) holes += c.is_hole() ? 1 : 0;
  EXPECT_EQ(levels[0]->contours_size(), 1 + request.pocket().islands_size());
  EXPECT_EQ(holes, request.pocket().islands_size());
}

// DistanceToPolyline returns the distance from p to the polyline through
// `points` (closed: also the edge from the last point to the first).
double DistanceToPolyline(Vec2 p, const std::vector<Vec2>& points, bool closed) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = points.size();
  const size_t edges = closed ? n : (n > 0 ? n - 1 : 0);
  for (size_t i = 0; i < edges; ++i) {
    const Vec2 a = points[i], b = points[(i + 1) % n];
    const Vec2 ab = b - a;
    const double len2 = Dot(ab, ab);
    const double t = len2 > 0 ? std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, Distance(p, a + t * ab));
  }
  if (n == 1) best = Distance(p, points[0]);
  return best;
}

// ExpectGcodeRetracesTheContours reads the program back (the phase-one
// reader) and checks that its cutting paths are the contours, in order:
// same count, each path at -depth, starting at its contour's start, and the
// two within `tolerance` of each other both ways (Hausdorff). Returns the
// largest distance found.
double ExpectGcodeRetracesTheContours(const std::string& program_text,
                                      const std::vector<Events>& jobs, double depth,
                                      double tolerance) {
  absl::StatusOr<client::internal::GcodeProgram> program =
      client::internal::ParseGcode(program_text);
  EXPECT_TRUE(program.ok()) << program.status();
  if (!program.ok()) return 0.0;
  EXPECT_TRUE(program->saw_end);
  const std::vector<client::internal::CuttingPath> paths =
      client::internal::CuttingPaths(*program, 1e-4);
  std::vector<const v1::Contour*> contours;
  for (const Events& job : jobs) {
    for (const v1::OffsetLevel* level : Levels(job)) {
      for (const v1::Contour& c : level->contours()) contours.push_back(&c);
    }
  }
  EXPECT_EQ(paths.size(), contours.size());
  double worst = 0.0;
  for (size_t i = 0; i < std::min(paths.size(), contours.size()); ++i) {
    std::vector<Vec2> polygon;
    for (const v1::Point& p : contours[i]->points()) polygon.push_back({p.x(), p.y()});
    const std::vector<Vec2>& path = paths[i].points;
    EXPECT_NEAR(paths[i].z, -depth, 1e-9);
    const Vec2 start = contours[i]->segments_size() > 0
                           ? client::internal::StartPoint(contours[i]->segments(0))
                           : polygon.front();
    EXPECT_LE(Distance(path.front(), start), 1e-4) << "path " << i;
    EXPECT_LE(Distance(path.back(), start), 1e-4) << "path " << i << " does not close";
    double d = 0.0;
    for (Vec2 p : path) d = std::max(d, DistanceToPolyline(p, polygon, true));
    for (Vec2 p : polygon) d = std::max(d, DistanceToPolyline(p, path, false));
    EXPECT_LE(d, tolerance) << "path " << i;
    worst = std::max(worst, d);
  }
  return worst;
}

// Normalized returns the events with the fields that name or time the job
// cleared (see the file comment).
Events Normalized(Events events) {
  for (v1::GenerateToolpathResponse& e : events) {
    if (e.has_accepted()) e.mutable_accepted()->clear_job_id();
    if (e.has_summary()) {
      v1::JobSummary* s = e.mutable_summary();
      s->clear_job_id();
      s->clear_queue_seconds();
      s->clear_initialize_seconds();
      s->clear_march_seconds();
      s->clear_contour_seconds();
      s->clear_total_seconds();
      s->clear_certify_seconds();
      if (s->has_machining()) {
        s->mutable_machining()->clear_coverage_seconds();
        s->mutable_machining()->clear_plan_seconds();
      }
    }
  }
  return events;
}

std::string WithoutTimeLine(const std::string& svg) {
  std::string out;
  for (absl::string_view line : absl::StrSplit(svg, '\n')) {
    if (line.find(">time: ") != absl::string_view::npos) continue;
    out.append(line.data(), line.size());
    out += '\n';
  }
  return out;
}

// ExpectSameOutputs checks the embedded run against the remote one.
void ExpectSameOutputs(const Outputs& remote, const Outputs& embedded) {
  const Events a = Normalized(remote.events), b = Normalized(embedded.events);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    std::string diff;
    google::protobuf::util::MessageDifferencer differencer;
    differencer.ReportDifferencesToString(&diff);
    EXPECT_TRUE(differencer.Compare(a[i], b[i])) << "event " << i << ": " << diff;
  }
  EXPECT_EQ(remote.events.front().accepted().job_id().rfind("embedded-", 0), std::string::npos);
  EXPECT_EQ(embedded.events.front().accepted().job_id(), "embedded-1");
  EXPECT_EQ(ReadFileOrEmpty(remote.gcode), ReadFileOrEmpty(embedded.gcode));
  const std::string svg = ReadFileOrEmpty(remote.svg);
  EXPECT_THAT(svg, HasSubstr(">time: "));
  EXPECT_EQ(WithoutTimeLine(svg), WithoutTimeLine(ReadFileOrEmpty(embedded.svg)));
}

void ExpectWellFormedSvg(const std::string& path, size_t levels) {
  const std::string xmllint = POCKETING_XMLLINT;
  ASSERT_FALSE(xmllint.empty()) << "xmllint not found (scripts/install-deps.sh installs it)";
  const RunResult r =
      RunCommand({xmllint, "--noout", path}, std::filesystem::path(path).parent_path(), "xmllint",
                 milliseconds(30000));
  EXPECT_TRUE(r.exit.exited && r.exit.code == 0) << r.exit.Describe() << " " << r.err;
  const std::string svg = ReadFileOrEmpty(path);
  size_t count = 0;
  for (size_t at = svg.find("class=\"level\""); at != std::string::npos;
       at = svg.find("class=\"level\"", at + 1)) {
    ++count;
  }
  EXPECT_EQ(count, levels);
}

// Example is one bundled input and how it is run.
struct Example {
  std::string file;
  std::vector<std::string> flags;  // R and S for drawings
  double tool_radius = 0, stepover = 0;
};

// RequestsFor rebuilds the requests `pocket` sends for an example with the
// phase-one readers (what the CLI's input step does: the file, then R and S
// and the file's stem as label for drawings).
std::vector<v1::GenerateToolpathRequest> RequestsFor(const Example& example) {
  const std::string path = ExamplePath(example.file);
  if (example.file.ends_with(".json")) {
    absl::StatusOr<v1::GenerateToolpathRequest> r = client::ReadJsonRequestFile(path);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? std::vector<v1::GenerateToolpathRequest>{*r}
                  : std::vector<v1::GenerateToolpathRequest>{};
  }
  client::DrawingOptions options;
  absl::StatusOr<client::ImportedDrawing> drawing = example.file.ends_with(".dxf")
                                                        ? client::ReadDxfFile(path, options)
                                                        : client::ReadSvgFile(path, options);
  EXPECT_TRUE(drawing.ok()) << drawing.status();
  if (!drawing.ok()) return {};
  v1::GenerateToolpathRequest settings;
  settings.set_tool_radius(example.tool_radius);
  settings.set_stepover(example.stepover);
  settings.set_label(std::filesystem::path(example.file).stem().string());
  return client::RequestsForDrawing(*drawing, settings, options.tolerance);
}

// RunExample runs an example remotely and embedded and checks everything
// but the example-specific counts; returns the remote jobs.
std::vector<Events> RunExample(const std::string& dir, const std::string& server,
                               const Example& example,
                               std::vector<v1::GenerateToolpathRequest>* requests_out) {
  const std::string tag = std::filesystem::path(example.file).stem().string();
  const Outputs remote =
      GenerateWith(dir, ExamplePath(example.file), example.flags, server, tag + ".remote");
  const Outputs embedded =
      GenerateWith(dir, ExamplePath(example.file), example.flags, "", tag + ".embedded");
  const std::vector<v1::GenerateToolpathRequest> requests = RequestsFor(example);
  const std::vector<Events> jobs = SplitJobs(remote.events);
  EXPECT_EQ(jobs.size(), requests.size());
  if (jobs.size() != requests.size()) return jobs;
  size_t level_count = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    SCOPED_TRACE("job " + std::to_string(j + 1) + " (" + requests[j].label() + ")");
    ExpectStreamOrder(jobs[j], requests[j]);
    if (::testing::Test::HasFatalFailure()) return jobs;
    const double worst_offset_error = ExpectPointsInside(jobs[j], requests[j]);
    // Exact scheme: every point lies on the exact offset of the curves, to
    // well within the grid spacing (measured ~1e-9).
    EXPECT_LE(worst_offset_error, 1e-3 * jobs[j].front().accepted().grid_resolution());
    const double m = ExpectLevelCountFromGeometry(jobs[j], requests[j]);
    ExpectFirstLevelRoundsEveryLoop(jobs[j], requests[j]);
    level_count += Levels(jobs[j]).size();
    std::cout << "[ measured ] " << tag << " job " << j + 1 << ": " << Levels(jobs[j]).size()
              << " levels, max |phi - offset| " << worst_offset_error << ", sampled max phi " << m
              << ", summary max_distance " << jobs[j].back().summary().max_distance() << "\n";
  }
  ExpectWellFormedSvg(remote.svg, level_count);
  const double gcode_distance =
      ExpectGcodeRetracesTheContours(ReadFileOrEmpty(remote.gcode), jobs, 1.0, 2e-3);
  std::cout << "[ measured ] " << tag << ": G-code paths within " << gcode_distance
            << " of the contours\n";
  ExpectSameOutputs(remote, embedded);
  if (requests_out) *requests_out = requests;
  return jobs;
}

TEST_F(PocketIntegrationTest, Fig10JsonLevelsAndLoopsFollowFromItsGeometry) {
  std::vector<v1::GenerateToolpathRequest> requests;
  const std::vector<Events> jobs =
      RunExample(dir_, server_.address(), {"fig10_two_islands.json", {}, 0, 0}, &requests);
  ASSERT_EQ(jobs.size(), 1u);
  const v1::GenerateToolpathRequest& r = requests[0];
  // The geometry (examples/README.md): the boundary [0, W]^2, islands
  // A = [a0, a1] x [W - a1, W - a0] (top left) and B = its mirror in the
  // diagonal y = W - x (bottom right), each `gap` from its two nearest
  // walls. Read the numbers from the file.
  const Box outer =
      client::internal::PolygonBox(client::internal::FlattenLoop(r.pocket().boundary(), 1));
  ASSERT_EQ(r.pocket().islands_size(), 2);
  const Box a =
      client::internal::PolygonBox(client::internal::FlattenLoop(r.pocket().islands(0), 1));
  const Box b =
      client::internal::PolygonBox(client::internal::FlattenLoop(r.pocket().islands(1), 1));
  const double w = outer.width();
  const double gap = a.min.x - outer.min.x;  // island to its nearest walls
  ASSERT_EQ(outer.max.y - a.max.y, gap);
  ASSERT_EQ(b.min.y - outer.min.y, gap);
  ASSERT_EQ(outer.max.x - b.max.x, gap);
  // The islands' facing corners, (a1, W - a1) and (W - a1, a1)... here A's
  // bottom-right corner and B's top-left corner: the corridor between them.
  const double corridor = Distance({a.max.x, a.min.y}, {b.min.x, b.max.y});
  // The free corners (top right, bottom left) are squares between a wall
  // and an island's far side: the distance field peaks on the diagonal
  // halfway between wall and island, at (W - a.max.x) / 2.
  const double peak = (w - a.max.x) / 2;
  // The two other pocket corners (bottom right, top left) face an island's
  // corner across a gap x gap square: on the diagonal, at t from the island
  // corner, the walls are gap - t away and the island corner t*sqrt(2), so
  // a small piece of region survives there until gap * (2 - sqrt(2)).
  const double corner_piece_ends = gap * (2 - std::sqrt(2.0));
  const double wall_and_island_meet = gap / 2, corridor_closes = corridor / 2;
  ASSERT_LT(wall_and_island_meet, corner_piece_ends);
  ASSERT_LT(corner_piece_ends, corridor_closes);
  ASSERT_LT(corridor_closes, peak);
  // Expected per level: below gap/2 every loop has its own contour (outer +
  // two holes: 3); up to gap*(2 - sqrt(2)) the main region (no holes: the
  // islands touch the walls' offsets) and the two corner pieces (3); up to
  // corridor/2 the main region alone (1); beyond, two pieces until the peak.
  std::vector<int> expected;
  for (int k = 0;; ++k) {
    const double offset = r.tool_radius() + k * r.stepover();
    if (offset >= peak) break;
    for (double edge : {wall_and_island_meet, corner_piece_ends, corridor_closes}) {
      ASSERT_GT(std::abs(offset - edge), r.grid_resolution()) << "an offset too near a change";
    }
    expected.push_back(offset < corner_piece_ends ? 3 : offset < corridor_closes ? 1 : 2);
  }
  std::vector<int> got;
  for (const v1::OffsetLevel* level : Levels(jobs[0])) got.push_back(level->contours_size());
  EXPECT_EQ(got, expected);
  // With W = 500, gap = 100, islands 100 wide: peak 150, corner pieces
  // until 58.6, corridor until 70.7, so R = 11, S = 22 give 7 levels of 3,
  // 3, 3, 2, 2, 2, 2 contours.
  std::cout << "[ measured ] fig10: " << got.size() << " levels (derived " << expected.size()
            << "), peak " << peak << ", corridor/2 " << corridor_closes << "\n";
  for (const v1::OffsetLevel* level : Levels(jobs[0])) {
    int holes = 0;
    for (const v1::Contour& c : level->contours()) holes += c.is_hole() ? 1 : 0;
    EXPECT_EQ(holes, level->offset() < wall_and_island_meet ? 2 : 0) << "level " << level->index();
  }
}

TEST_F(PocketIntegrationTest, BracketDxfWithBulgesAndASpline) {
  const std::vector<Events> jobs =
      RunExample(dir_, server_.address(),
                 {"bracket.dxf", {"--tool-radius", "3", "--stepover", "4.5"}, 3, 4.5}, nullptr);
  ASSERT_EQ(jobs.size(), 1u);
}

TEST_F(PocketIntegrationTest, PlateSvg) {
  const std::vector<Events> jobs =
      RunExample(dir_, server_.address(),
                 {"plate.svg", {"--tool-radius", "1.5", "--stepover", "3"}, 1.5, 3}, nullptr);
  ASSERT_EQ(jobs.size(), 1u);
}

TEST_F(PocketIntegrationTest, TwoPocketsAreTwoJobsInOneOutput) {
  const std::vector<Events> jobs =
      RunExample(dir_, server_.address(),
                 {"two_pockets.svg", {"--tool-radius", "2", "--stepover", "3.5"}, 2, 3.5}, nullptr);
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_NE(jobs[0].front().accepted().job_id(), jobs[1].front().accepted().job_id());
  EXPECT_EQ(jobs[0].back().summary().label(), "two_pockets#1");
  EXPECT_EQ(jobs[1].back().summary().label(), "two_pockets#2");
  const std::string svg = ReadFileOrEmpty(Path("two_pockets.remote.svg"));
  for (const char* part : {"data-pocket=\"1\"", "data-pocket=\"2\"", ">pockets: 2</text>",
                           "<title>two_pockets</title>"}) {
    EXPECT_NE(svg.find(part), std::string::npos) << part << " not in the picture";
  }
  EXPECT_THAT(ReadFileOrEmpty(Path("two_pockets.remote.nc")),
              HasSubstr("(pocket 2 of 2: two_pockets#2)"));
}

// ExpectCleanFailure checks a run that must fail: an exit (no signal) with
// `code`, and stderr holding `message`.
void ExpectCleanFailure(const RunResult& r, int code, const std::string& message) {
  EXPECT_TRUE(r.exit.exited) << r.exit.Describe() << ": " << r.err;
  EXPECT_EQ(r.exit.code, code) << r.err;
  EXPECT_THAT(r.err, ::testing::StartsWith("pocket: "));
  EXPECT_THAT(r.err, HasSubstr(message));
}

TEST_F(PocketIntegrationTest, BadFilesGiveAClearMessageAndNoCrash) {
  // A DXF cut off inside the LWPOLYLINE.
  const std::string dxf = ReadFileOrEmpty(ExamplePath("bracket.dxf"));
  const size_t cut = dxf.find("LWPOLYLINE");
  ASSERT_NE(cut, std::string::npos);
  WriteTextFile(Path("truncated.dxf"), dxf.substr(0, cut + 40));
  // Three sides of a square: an open chain.
  std::string open = "  0\nSECTION\n  2\nENTITIES\n";
  const double x[4] = {0, 10, 10, 0}, y[4] = {0, 0, 10, 10};
  for (int i = 0; i < 3; ++i) {
    open += "  0\nLINE\n  8\n0\n 10\n" + std::to_string(x[i]) + "\n 20\n" + std::to_string(y[i]) +
            "\n 11\n" + std::to_string(x[i + 1]) + "\n 21\n" + std::to_string(y[i + 1]) + "\n";
  }
  open += "  0\nENDSEC\n  0\nEOF\n";
  WriteTextFile(Path("open.dxf"), open);
  WriteTextFile(Path("open.svg"),
                "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 20 20\">"
                "<path d=\"M 1 1 L 10 1 L 10 10\"/><text x=\"1\" y=\"1\">hi</text></svg>\n");
  WriteTextFile(Path("empty.svg"),
                "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 20 20\">"
                "<text x=\"1\" y=\"1\">no outline</text></svg>\n");
  WriteTextFile(Path("bad_field.json"), "{\"toolRadius\": 3, \"stepOver\": 2}\n");
  WriteTextFile(Path("bad_value.json"), "{\"toolRadius\": \"three\"}\n");
  WriteTextFile(Path("not_json.json"), "tool radius 3\n");

  const std::vector<std::string> tool = {"--tool-radius", "1", "--stepover", "1"};
  struct Case {
    std::string file;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"truncated.dxf", "truncated"},
      {"open.dxf", "open chain"},
      {"open.svg", "no closed path"},
      {"empty.svg", "no closed path"},
      {"bad_field.json", "stepOver"},
      {"bad_value.json", "invalid value \"three\""},
      {"not_json.json", "not a GenerateToolpathRequest"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    std::vector<std::string> args = {
        "generate",        "--input",  Path(c.file),           "--server",
        server_.address(), "--output", Path(c.file + ".jsonl")};
    args.insert(args.end(), tool.begin(), tool.end());
    ExpectCleanFailure(Pocket(args, c.file), 2, c.message);
  }
  // A drawing without a tool.
  ExpectCleanFailure(Pocket({"generate", "--input", ExamplePath("plate.svg")}, "no-tool"), 2,
                     "--tool-radius and --stepover are required");
  // The server is still serving after all that.
  EXPECT_EQ(Pocket({"health", "--server", server_.address()}, "health-after").exit.code, 0);
}

TEST_F(PocketIntegrationTest, InvalidRequestPrintsTheCodeAndEveryFieldViolation) {
  const std::vector<std::string> args = {"generate",
                                         "--input",
                                         ExamplePath("fig10_two_islands.json"),
                                         "--tool-radius",
                                         "-1",
                                         "--stepover",
                                         "0",
                                         "--tolerance",
                                         "-0.5"};
  std::vector<std::string> remote_args = args;
  remote_args.insert(remote_args.end(), {"--server", server_.address()});
  const RunResult remote = Pocket(remote_args, "invalid-remote");
  const RunResult embedded = Pocket(args, "invalid-embedded");
  for (const RunResult* r : {&remote, &embedded}) {
    ExpectCleanFailure(*r, 1, "INVALID_ARGUMENT: ");
    EXPECT_THAT(r->err, HasSubstr("\n  tool_radius: "));
    EXPECT_THAT(r->err, HasSubstr("\n  stepover: "));
    EXPECT_THAT(r->err, HasSubstr("\n  tolerance: "));
    EXPECT_THAT(r->out, Not(HasSubstr("accepted")));  // no event
  }
  // The same violations from both: the text after the first line.
  auto violations = [](const std::string& err) { return err.substr(err.find('\n')); };
  EXPECT_EQ(violations(remote.err), violations(embedded.err));
  EXPECT_THAT(remote.err, HasSubstr(" on " + server_.address() + ": "));

  // A grid beyond the server's limit: RESOURCE_EXHAUSTED, its reason, and
  // no retry (one job start in the log at most: none, refused at admission).
  const RunResult big = Pocket({"generate", "--input", ExamplePath("fig10_two_islands.json"),
                                "--grid", "0.001", "--server", server_.address()},
                               "grid-too-large");
  ExpectCleanFailure(big, 1, "RESOURCE_EXHAUSTED: ");
  EXPECT_THAT(big.err, HasSubstr("reason: GRID_TOO_LARGE"));
  EXPECT_THAT(big.err, Not(HasSubstr("attempts")));
}

TEST_F(PocketIntegrationTest, InfoAndHealth) {
  const RunResult info = Pocket({"info", "--server", server_.address()}, "info");
  ASSERT_EQ(info.exit.code, 0) << info.err;
  EXPECT_THAT(info.out, HasSubstr("version: " POCKETING_VERSION "\n"));
  EXPECT_THAT(info.out, HasSubstr("schemes: axis, multi_stencil, exact\n"));
  EXPECT_THAT(info.out, HasSubstr("workers: 2\n"));
  EXPECT_THAT(info.out, HasSubstr("queue capacity: 8\n"));
  EXPECT_THAT(info.out, HasSubstr("features: machining\n"));
  const RunResult json = Pocket({"info", "--server", server_.address(), "--json"}, "info-json");
  ASSERT_EQ(json.exit.code, 0) << json.err;
  v1::GetServerInfoResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &parsed).ok()) << json.out;
  EXPECT_EQ(parsed.workers(), 2u);
  EXPECT_EQ(parsed.max_grid_nodes(), uint64_t{4096} * 4096);

  RunResult health = Pocket({"health", "--server", server_.address()}, "health");
  EXPECT_EQ(health.exit.code, 0);
  EXPECT_EQ(health.out, "SERVING\n");
  health = Pocket({"health", "--server", server_.address(), "--service",
                   "pocketing.v1.PocketingService", "--timeout", "5"},
                  "health-service");
  EXPECT_EQ(health.exit.code, 0);
  EXPECT_EQ(health.out, "SERVING\n");
  health =
      Pocket({"health", "--server", server_.address(), "--service", "no.Such"}, "health-unknown");
  ExpectCleanFailure(health, 1, "NOT_FOUND");
}

TEST_F(PocketIntegrationTest, SigtermStopsTheServerWithExitZero) {
  const ExitReport exit = server_.Stop();
  EXPECT_TRUE(exit.exited) << exit.Describe();
  EXPECT_EQ(exit.code, 0);
  const std::string log = server_.log();
  EXPECT_THAT(log, HasSubstr("SIGTERM: draining"));
  EXPECT_THAT(log, HasSubstr("stopped after"));
  // Nothing answers any more: health fails within its timeout.
  const RunResult health =
      Pocket({"health", "--server", server_.address(), "--timeout", "1"}, "health-stopped");
  ExpectCleanFailure(health, 1, "health of " + server_.address() + " failed");
}

// RunOnTerminal runs `pocket` with stdout and stderr on a pseudo-terminal
// (at most 120 s) and returns what it printed there and its exit code.
std::string RunOnTerminal(const std::vector<std::string>& args, int* exit_code) {
  std::vector<std::string> storage = {POCKET_PATH};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) {
    ADD_FAILURE() << "forkpty failed";
    return "";
  }
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  std::string text;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < give_up) {
    pollfd fd = {master, POLLIN, 0};
    if (poll(&fd, 1, 100) <= 0) continue;
    char buffer[4096];
    const ssize_t n = read(master, buffer, sizeof(buffer));
    if (n <= 0) break;  // EIO once the child has closed the terminal
    text.append(buffer, n);
  }
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > give_up) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(milliseconds(5));
  }
  close(master);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return text;
}

TEST_F(PocketIntegrationTest, ProgressLineOnlyWhenStderrIsATerminal) {
  int code = -1;
  const std::string terminal =
      RunOnTerminal({"generate", "--input", ExamplePath("fig10_two_islands.json"), "--server",
                     server_.address(), "--output", Path("tty.jsonl")},
                    &code);
  EXPECT_EQ(code, 0) << terminal;
  // Every level's line: level, offset, loops, elapsed.
  EXPECT_THAT(terminal, HasSubstr("level 0  offset 11  loops 3  elapsed "));
  EXPECT_THAT(terminal, HasSubstr("level 6  offset 143  loops 2  elapsed "));
  EXPECT_THAT(terminal, HasSubstr("done: 7 levels"));
  const RunResult file = Pocket({"generate", "--input", ExamplePath("fig10_two_islands.json"),
                                 "--server", server_.address(), "--output", Path("file.jsonl")},
                                "not-a-terminal");
  EXPECT_EQ(file.exit.code, 0) << file.err;
  EXPECT_EQ(file.err, "");
}

// A machining plan through the real binaries: the fig10 example with plan
// flags, remote and embedded, gives the same events, program and picture;
// the program is the whole toolpath (every rapid at safe Z, one rapid XY
// move per retract link and layer, each stay-down link a G1 at depth); and
// clear_residuals takes the residual area the plain plan reports to zero.
TEST_F(PocketIntegrationTest, MachiningPlanFlagsEmbeddedEqualsRemote) {
  const std::string input = ExamplePath("fig10_two_islands.json");
  const std::vector<std::string> plain_flags = {"--plan", "--entry", "plunge"};
  const std::vector<std::string> flags = {"--order", "outside-in",  "--clear-residuals",
                                          "--entry", "helix",       "--depth",
                                          "2",       "--step-down", "1"};
  const Outputs plain = GenerateWith(dir_, input, plain_flags, server_.address(), "plan.plain");
  const Outputs remote = GenerateWith(dir_, input, flags, server_.address(), "plan.remote");
  const Outputs embedded = GenerateWith(dir_, input, flags, "", "plan.embedded");
  ExpectSameOutputs(remote, embedded);
  ASSERT_FALSE(plain.events.empty());
  ASSERT_FALSE(remote.events.empty());
  ASSERT_TRUE(plain.events.back().has_summary());
  ASSERT_TRUE(remote.events.back().has_summary());
  const v1::MachiningSummary& before = plain.events.back().summary().machining();
  const v1::MachiningSummary& after = remote.events.back().summary().machining();
  // R 11, S 22 = 2R: the corners of the gaps between levels keep cusps.
  EXPECT_GT(before.coverage().residual_area(), 0.0);
  EXPECT_EQ(after.coverage().residual_area(), 0.0);
  EXPECT_GE(after.residual_passes(), 1u);

  std::vector<const v1::MachiningPass*> passes;
  for (const v1::GenerateToolpathResponse& e : remote.events) {
    if (!e.has_passes()) continue;
    for (const v1::MachiningPass& p : e.passes().passes()) passes.push_back(&p);
  }
  ASSERT_EQ(passes.size(),
            after.roughing_passes() + after.residual_passes() + after.finish_passes());
  absl::StatusOr<client::internal::GcodeProgram> program =
      client::internal::ParseGcode(ReadFileOrEmpty(remote.gcode));
  ASSERT_TRUE(program.ok()) << program.status();
  size_t rapid_xy = 0;
  for (const client::internal::GcodeMove& m : program->moves) {
    if (m.kind != client::internal::GcodeMove::kRapid || std::isnan(m.from_z)) continue;
    EXPECT_EQ(m.to_z, 5.0) << "a rapid not at safe Z, line " << m.line;
    if (!std::isnan(m.to_x) && (std::isnan(m.from_x) || m.from_x != m.to_x || m.from_y != m.to_y)) {
      ++rapid_xy;
      EXPECT_EQ(m.from_z, 5.0) << "line " << m.line;
    }
  }
  EXPECT_EQ(rapid_xy, 2 * after.retracts());  // two layers
  size_t checked = 0;
  for (int layer = 1; layer <= 2; ++layer) {
    const double z = -1.0 * layer;
    for (size_t i = 1; i < passes.size(); ++i) {
      const v1::MachiningPass::Link& link = passes[i]->link();
      if (link.kind() != v1::LINK_KIND_STAY_DOWN) continue;
      const Vec2 from{link.from().x(), link.from().y()}, to{link.to().x(), link.to().y()};
      if (Distance(from, to) < 2e-4) continue;
      bool found = false;
      for (const client::internal::GcodeMove& g : program->moves) {
        found |= g.kind == client::internal::GcodeMove::kLinear && g.from_z == z && g.to_z == z &&
                 Distance({g.from_x, g.from_y}, from) <= 1e-4 &&
                 Distance({g.to_x, g.to_y}, to) <= 1e-4;
      }
      EXPECT_TRUE(found) << "stay-down link " << i << " at Z " << z;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0u);
  std::cout << "[ measured ] fig10 plan: residual area " << before.coverage().residual_area()
            << " in " << before.coverage().regions_size() << " regions (max cusp "
            << before.coverage().max_cusp_height() << ") without clear_residuals, "
            << after.coverage().residual_area() << " with (" << after.residual_passes()
            << " residual passes); " << passes.size() << " passes, " << after.stay_down_links()
            << " stay-down links, " << after.retracts() << " retracts, " << after.helix_entries()
            << " helix entries\n";
}

}  // namespace
}  // namespace pocketing::integration
