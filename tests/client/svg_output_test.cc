// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/svg_output.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/plan_job.h"
#include "tests/client/synthetic_job.h"

namespace pocketing::client {
namespace {

using ::testing::HasSubstr;

// TempFileRemover removes, after each test, the files TempPath named for it.
class TempFileRemover : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo&) override {
    for (const std::string& path : paths_) std::remove(path.c_str());
    paths_.clear();
  }
  std::vector<std::string> paths_;
};

TempFileRemover& Remover() {
  static TempFileRemover* remover = [] {
    auto* r = new TempFileRemover;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(r);
    return r;
  }();
  return *remover;
}

// TempPath returns a path in the test temp dir for this process, removed
// when the test ends.
std::string TempPath(const std::string& name) {
  std::string path = absl::StrCat(::testing::TempDir(), getpid(), "_", name);
  Remover().paths_.push_back(path);
  return path;
}

// WriteTemp writes `text` to TempPath(name) and returns the path.
std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

std::string Render(const v1::GenerateToolpathRequest& request, int levels) {
  absl::StatusOr<std::string> svg =
      RenderToolpathSvg(request, testing::Fig10Responses(levels), SvgPictureOptions{});
  EXPECT_TRUE(svg.ok()) << svg.status();
  return svg.ok() ? *svg : "";
}

TEST(SvgOutputTest, IsWellFormedXmlPerXmllint) {
  if (std::string(POCKETING_XMLLINT).empty()) GTEST_SKIP() << "xmllint not installed";
  v1::GenerateToolpathRequest request = testing::Fig10Request();
  request.set_label("fig 10 <two & \"islands\">");  // must be escaped
  const std::string path = WriteTemp("svg_output_test.svg", Render(request, 8));
  EXPECT_EQ(std::system((std::string(POCKETING_XMLLINT) + " --noout " + path).c_str()), 0);
  // And xmllint does fail on broken XML, so the check above means something.
  const std::string broken = WriteTemp("svg_output_broken.svg", "<svg><path></svg>");
  EXPECT_NE(
      std::system((std::string(POCKETING_XMLLINT) + " --noout " + broken + " 2>/dev/null").c_str()),
      0);
}

TEST(SvgOutputTest, RendersWithRsvgConvert) {
  if (std::string(POCKETING_RSVG_CONVERT).empty()) GTEST_SKIP() << "rsvg-convert not installed";
  const std::string path = WriteTemp("svg_output_render.svg", Render(testing::Fig10Request(), 8));
  const std::string png = TempPath("svg_output_render.png");
  std::remove(png.c_str());
  ASSERT_EQ(std::system((std::string(POCKETING_RSVG_CONVERT) + " -o " + png + " " + path).c_str()),
            0);
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST(SvgOutputTest, OnePathPerLevelColouredByOffset) {
  const std::string svg = Render(testing::Fig10Request(), 8);
  EXPECT_EQ(Count(svg, "class=\"level\""), 8);
  // Viridis ends: the first level dark purple, the last yellow.
  EXPECT_THAT(svg, HasSubstr("data-index=\"0\" data-offset=\"11\" stroke=\"#440154\""));
  EXPECT_THAT(svg, HasSubstr("data-index=\"7\" data-offset=\"165\" stroke=\"#fde725\""));
  // Level 0 has three contours (the wall's and two islands'), level 7 one.
  const std::regex level0("data-index=\"0\"[^>]* d=\"([^\"]*)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, level0));
  EXPECT_EQ(Count(m[1].str(), "M"), 3);
  EXPECT_EQ(Count(m[1].str(), "Z"), 3);
}

TEST(SvgOutputTest, PocketIsFilledEvenOddWithIslandsAndYUp) {
  const std::string svg = Render(testing::Fig10Request(), 2);
  const std::regex pocket("<path id=\"pocket\" [^>]*fill-rule=\"evenodd\"[^>]* d=\"([^\"]*)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, pocket));
  EXPECT_EQ(Count(m[1].str(), "M"), 3);  // boundary and two islands
  // 500 units on 800 px with a 24 px margin; (0, 0) is the bottom-left
  // corner: pixel (24, 824). Island corner (100, 300) is at (24 + 160, 24 + 320).
  EXPECT_THAT(m[1].str(), ::testing::StartsWith("M24.000 824.000 L824.000 824.000 "));
  EXPECT_THAT(m[1].str(), HasSubstr("M184.000 344.000 "));
}

TEST(SvgOutputTest, LegendNamesTheJob) {
  const std::string svg = Render(testing::Fig10Request(), 3);
  EXPECT_THAT(svg, HasSubstr(">fig10</text>"));
  EXPECT_THAT(svg, HasSubstr(">tool radius R = 11 mm</text>"));
  EXPECT_THAT(svg, HasSubstr(">stepover S = 22 mm</text>"));
  EXPECT_THAT(svg, HasSubstr(">levels: 3 (offsets 11 to 55 mm)</text>"));
  EXPECT_THAT(svg, HasSubstr(">scheme: exact</text>"));
  EXPECT_THAT(svg, HasSubstr(">grid: 501 x 501 nodes, h = 1 mm</text>"));
  EXPECT_THAT(svg, HasSubstr(">islands: 2</text>"));
}

TEST(SvgOutputTest, ArcsAndBulgesAreDrawnAsSvgArcs) {
  v1::GenerateToolpathRequest request;
  *request.mutable_pocket()->mutable_boundary()->add_segments() =
      internal::MakeArc({0, 0}, 10, 0, 2 * std::numbers::pi);
  absl::StatusOr<std::string> svg = RenderToolpathSvg(request, {}, SvgPictureOptions{});
  ASSERT_TRUE(svg.ok()) << svg.status();
  // A full circle in three pieces of 0.9 pi or less, radius 10 -> 400 px
  // (within the 1e-4 relative accuracy of the picture's box),
  // counter-clockwise with y up = sweep-flag 0.
  const std::regex arc("A40[0-9]\\.[0-9]{3} 40[0-9]\\.[0-9]{3} 0 0 0 ");
  EXPECT_EQ(
      std::distance(std::sregex_iterator(svg->begin(), svg->end(), arc), std::sregex_iterator()), 3)
      << *svg;
  EXPECT_THAT(*svg, HasSubstr(">levels: none</text>"));
}

TEST(SvgOutputTest, EmptyPocketIsAnError) {
  EXPECT_EQ(RenderToolpathSvg({}, {}, SvgPictureOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SvgOutputTest, SeveralJobsAreOnePicture) {
  const v1::GenerateToolpathRequest first = testing::Fig10Request();
  // The second pocket: the same one moved 600 to the right.
  v1::GenerateToolpathRequest second = testing::Fig10Request();
  second.set_label("second");
  auto b = testing::Fig10Responses(2);
  auto shift = [](v1::Loop* loop) {
    for (v1::Segment& s : *loop->mutable_segments()) {
      s.mutable_line()->mutable_start()->set_x(s.line().start().x() + 600);
      s.mutable_line()->mutable_end()->set_x(s.line().end().x() + 600);
    }
  };
  shift(second.mutable_pocket()->mutable_boundary());
  for (v1::Loop& island : *second.mutable_pocket()->mutable_islands()) shift(&island);
  for (auto& r : b) {
    if (!r.has_level()) continue;
    for (v1::Contour& c : *r.mutable_level()->mutable_contours()) {
      c.clear_segments();
      for (v1::Point& p : *c.mutable_points()) p.set_x(p.x() + 600);
    }
  }
  const auto a = testing::Fig10Responses(3);
  absl::StatusOr<std::string> svg = RenderToolpathsSvg({{&first, &a}, {&second, &b}}, {});
  ASSERT_TRUE(svg.ok()) << svg.status();
  EXPECT_EQ(Count(*svg, "class=\"level\""), 3 + 2);
  EXPECT_EQ(Count(*svg, "data-pocket=\"1\""), 3);
  EXPECT_EQ(Count(*svg, "data-pocket=\"2\""), 2);
  EXPECT_THAT(*svg, HasSubstr(">pockets: 2</text>"));
  EXPECT_THAT(*svg, HasSubstr(">levels: 5 (offsets 11 to 55 mm)</text>"));
  EXPECT_THAT(*svg, HasSubstr(">islands: 4</text>"));
  EXPECT_THAT(*svg, HasSubstr(">  #2: 501 x 501 nodes, h = 1 mm</text>"));
  // Both pockets in one even-odd path: 2 boundaries + 4 islands; the
  // drawing spans 1100 x 500 units at 800 px for the longer side.
  std::smatch m;
  const std::regex pocket("<path id=\"pocket\"[^>]* d=\"([^\"]*)\"");
  ASSERT_TRUE(std::regex_search(*svg, m, pocket));
  EXPECT_EQ(Count(m[1].str(), "M"), 6);
  EXPECT_THAT(*svg, HasSubstr("width=\"1148\""));  // 800 + 2 * 24 margin + 300 legend
  // One job through RenderToolpathsSvg is RenderToolpathSvg.
  EXPECT_EQ(*RenderToolpathsSvg({{&first, &a}}, {}), *RenderToolpathSvg(first, a, {}));
  EXPECT_EQ(RenderToolpathsSvg({}, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(SvgOutputTest, LongWarningsAreWrappedToTheLegendPanel) {
  const std::string warning =
      "exact projection: 4 transitions between offset pieces were joined by straight chords "
      "(0 grid vertices had no exact projection)";
  auto responses = testing::Fig10Responses(2);
  ASSERT_TRUE(responses.back().has_summary());
  responses.back().mutable_summary()->add_warnings(warning);
  absl::StatusOr<std::string> svg =
      RenderToolpathSvg(testing::Fig10Request(), responses, SvgPictureOptions{});
  ASSERT_TRUE(svg.ok()) << svg.status();
  // The warning's lines: red 11 px text, in order, each at most 44
  // characters, together the whole warning.
  const std::regex red("<text [^>]*fill=\"#b00020\" font-size=\"11\">([^<]*)</text>");
  std::string joined;
  int lines = 0;
  for (auto it = std::sregex_iterator(svg->begin(), svg->end(), red); it != std::sregex_iterator();
       ++it) {
    const std::string text = (*it)[1].str();
    EXPECT_LE(text.size(), 44u) << text;
    joined += (joined.empty() ? "" : " ") + text;
    ++lines;
  }
  EXPECT_EQ(lines, 3);
  EXPECT_EQ(joined, warning);
}

// A real plan: its links drawn (stay-down solid and thin, retracts dashed,
// the first pass's approach left out), residual passes drawn, residual
// regions filled, the legend counting them; well-formed per xmllint.
TEST(SvgOutputTest, PlanDrawsLinksResidualPassesAndResidualRegions) {
  for (bool clear : {false, true}) {
    v1::MachiningOptions machining;
    machining.set_entry(v1::ENTRY_KIND_PLUNGE);
    machining.set_clear_residuals(clear);
    const v1::GenerateToolpathRequest request = testing::SquarePlanRequest(machining);
    const std::vector<v1::GenerateToolpathResponse> events = testing::RunPlan(request);
    ASSERT_FALSE(events.empty());
    const std::vector<const v1::MachiningPass*> passes = testing::Passes(events);
    ASSERT_GE(passes.size(), 3u);
    const v1::MachiningSummary& m = events.back().summary().machining();
    absl::StatusOr<std::string> svg = RenderToolpathSvg(request, events, SvgPictureOptions{});
    ASSERT_TRUE(svg.ok()) << svg.status();
    EXPECT_EQ(Count(*svg, "class=\"stay-down\""), static_cast<int>(m.stay_down_links()));
    EXPECT_EQ(Count(*svg, "class=\"retract\""), static_cast<int>(m.retracts()) - 1);
    EXPECT_EQ(Count(*svg, "stroke-dasharray"), static_cast<int>(m.retracts()) - 1);
    EXPECT_EQ(Count(*svg, "class=\"residual\""), m.coverage().regions_size());
    EXPECT_EQ(Count(*svg, "class=\"residual-pass\""), static_cast<int>(m.residual_passes()));
    EXPECT_THAT(*svg, HasSubstr(absl::StrCat("passes: ", passes.size())));
    if (clear) {
      EXPECT_EQ(m.coverage().regions_size(), 0);
      EXPECT_GE(m.residual_passes(), 1u);
      EXPECT_THAT(*svg, HasSubstr("residual area: 0 mm^2"));
    } else {
      EXPECT_GE(m.coverage().regions_size(), 1);
    }
    if (!std::string(POCKETING_XMLLINT).empty()) {
      const std::string path = WriteTemp("svg_output_plan.svg", *svg);
      EXPECT_EQ(std::system((std::string(POCKETING_XMLLINT) + " --noout " + path).c_str()), 0);
    }
  }
}

TEST(SvgOutputTest, ColourByEngagementDrawsEveryMoveInItsBand) {
  v1::MachiningOptions machining;
  machining.set_report_engagement(true);
  machining.set_engagement_limit(std::numbers::pi / 2);
  const v1::GenerateToolpathRequest request = testing::SquarePlanRequest(machining);
  const std::vector<v1::GenerateToolpathResponse> events = testing::RunPlan(request);
  const std::vector<const v1::MachiningPass*> passes = testing::Passes(events);
  ASSERT_FALSE(passes.empty());
  SvgPictureOptions options;
  options.color_by_engagement = true;
  absl::StatusOr<std::string> svg = RenderToolpathSvg(request, events, options);
  ASSERT_TRUE(svg.ok()) << svg.status();
  // One path per run of moves in one 5-degree band: as many runs as band
  // changes along each pass, counted here from the passes themselves.
  int runs = 0;
  std::vector<int> bands;
  for (const v1::MachiningPass* p : passes) {
    int last = -1;
    for (double e : p->engagement()) {
      const int b = static_cast<int>(std::floor(e * 180.0 / std::numbers::pi / 5.0));
      if (b != last) ++runs;
      last = b;
      bands.push_back(b);
    }
  }
  EXPECT_EQ(Count(*svg, "class=\"engaged\""), runs);
  // Each run says its band, and the highest band drawn is the worst move's.
  const int top = *std::max_element(bands.begin(), bands.end());
  EXPECT_THAT(*svg, HasSubstr(absl::StrCat("data-engagement-deg=\"", 5 * top, "\"")));
  EXPECT_EQ(Count(*svg, absl::StrCat("data-engagement-deg=\"", 5 * (top + 1), "\"")), 0);
  EXPECT_THAT(*svg, HasSubstr("engagement of the passes"));
  EXPECT_THAT(*svg, HasSubstr("engagement: max "));
  // Without the option the passes are not drawn by engagement.
  absl::StatusOr<std::string> plain = RenderToolpathSvg(request, events, SvgPictureOptions{});
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(Count(*plain, "class=\"engaged\""), 0);
  if (!std::string(POCKETING_XMLLINT).empty()) {
    const std::string path = WriteTemp("svg_output_engagement.svg", *svg);
    EXPECT_EQ(std::system((std::string(POCKETING_XMLLINT) + " --noout " + path).c_str()), 0);
  }
}

}  // namespace
}  // namespace pocketing::client
