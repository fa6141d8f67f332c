// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The bundled examples read as documented, stay small, and drawings become
// one request per pocket.

#include <filesystem>

#include "client/drawing.h"
#include "client/dxf_input.h"
#include "client/internal/curves.h"
#include "client/json_input.h"
#include "client/svg_input.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace pocketing::client {
namespace {

TEST(ExamplesTest, AreSmall) {
  for (const char* name : {"fig10_two_islands.json", "bracket.dxf", "plate.svg"}) {
    EXPECT_LT(std::filesystem::file_size(testing::ExamplePath(name)), 8192u) << name;
  }
}

TEST(ExamplesTest, Fig10IslandsAreSquaresInsideTheBoundaryApartFromEachOther) {
  absl::StatusOr<v1::GenerateToolpathRequest> r =
      ReadJsonRequestFile(testing::ExamplePath("fig10_two_islands.json"));
  ASSERT_TRUE(r.ok()) << r.status();
  const Box outer = internal::PolygonBox(internal::FlattenLoop(r->pocket().boundary(), 1));
  EXPECT_EQ(outer.width(), 500);
  EXPECT_EQ(outer.height(), 500);
  ASSERT_EQ(r->pocket().islands_size(), 2);
  std::vector<Box> boxes;
  for (const v1::Loop& island : r->pocket().islands()) {
    boxes.push_back(internal::PolygonBox(internal::FlattenLoop(island, 1)));
    EXPECT_EQ(boxes.back().width(), 100);
    EXPECT_EQ(boxes.back().height(), 100);
    EXPECT_EQ(std::abs(internal::SignedArea(internal::FlattenLoop(island, 1))), 100 * 100);
    // 100 from the two nearest walls: the offsets meet at 50.
    EXPECT_EQ(std::min(boxes.back().min.x, 500 - boxes.back().max.x), 100);
    EXPECT_EQ(std::min(boxes.back().min.y, 500 - boxes.back().max.y), 100);
  }
  EXPECT_EQ(boxes[1].min.x - boxes[0].max.x, 100);
  // The stepover the paper uses is 2R: passes just touch.
  EXPECT_EQ(r->stepover(), 2 * r->tool_radius());
}

TEST(ExamplesTest, DrawingsGiveOnePocketWithTwoIslands) {
  absl::StatusOr<ImportedDrawing> dxf = ReadDxfFile(testing::ExamplePath("bracket.dxf"), {});
  ASSERT_TRUE(dxf.ok()) << dxf.status();
  ASSERT_EQ(dxf->pockets.size(), 1u);
  EXPECT_EQ(dxf->pockets[0].islands_size(), 2);
  absl::StatusOr<ImportedDrawing> svg = ReadSvgFile(testing::ExamplePath("plate.svg"), {});
  ASSERT_TRUE(svg.ok()) << svg.status();
  ASSERT_EQ(svg->pockets.size(), 1u);
  EXPECT_EQ(svg->pockets[0].islands_size(), 2);
}

TEST(ExamplesTest, AsDrawnIsMachinedAsDrawn) {
  // examples/as_drawn.dxf (written by ezdxf, examples/make_as_drawn.py): the
  // plate's seven holes are block placements, two rectangles overlap, and a
  // centre line is a stray.
  absl::StatusOr<ImportedDrawing> d = ReadDxfFile(testing::ExamplePath("as_drawn.dxf"), {});
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->pockets.size(), 4u);
  // The plate: every INSERT and MINSERT cell an island at its insertion
  // point with the block's radius (6, or 3 for the MINSERT row).
  const v1::Pocket& plate = d->pockets[0];
  ASSERT_EQ(plate.islands_size(), 7);
  const double expected[7][3] = {{18, 18, 6}, {72, 18, 6}, {72, 42, 6}, {18, 42, 6},
                                 {33, 30, 3}, {45, 30, 3}, {57, 30, 3}};
  for (const auto& e : expected) {
    bool found = false;
    for (const v1::Loop& island : plate.islands()) {
      // Flattened within 1e-4 of the curve: centre and radius within 2e-4.
      const Box b = internal::PolygonBox(internal::FlattenLoop(island, 1e-4));
      found = found || (std::abs(0.5 * (b.min.x + b.max.x) - e[0]) < 2e-4 &&
                        std::abs(0.5 * (b.min.y + b.max.y) - e[1]) < 2e-4 &&
                        std::abs(0.5 * b.width() - e[2]) < 2e-4);
    }
    EXPECT_TRUE(found) << "no island of radius " << e[2] << " at (" << e[0] << ", " << e[1] << ")";
  }
  // The overlapping 40 x 30 rectangles, even-odd: two L-shapes of
  // 1200 - 20 x 15 = 900 each, the overlap cut by neither.
  for (int k : {1, 2}) {
    EXPECT_EQ(d->pockets[k].islands_size(), 0);
    EXPECT_NEAR(
        std::abs(internal::SignedArea(internal::FlattenLoop(d->pockets[k].boundary(), 1e-6))),
        900.0, 1e-6);
  }
  // The rounded part; its centre line is skipped with a warning naming it.
  EXPECT_EQ(d->pockets[3].islands_size(), 0);
  bool warned = false;
  for (const std::string& w : d->warnings) {
    warned = warned || (w.find("layer CENTER") != std::string::npos &&
                        w.find("(185, 30)") != std::string::npos);
  }
  EXPECT_TRUE(warned);
}

TEST(DrawingTest, RequestsForDrawingOnePerPocket) {
  ImportedDrawing drawing;
  drawing.pockets.resize(2);
  *drawing.pockets[1].add_islands() = v1::Loop();
  v1::GenerateToolpathRequest settings;
  settings.set_tool_radius(3);
  settings.set_label("plate");
  std::vector<v1::GenerateToolpathRequest> requests = RequestsForDrawing(drawing, settings, 0.01);
  ASSERT_EQ(requests.size(), 2u);
  EXPECT_EQ(requests[0].label(), "plate#1");
  EXPECT_EQ(requests[1].label(), "plate#2");
  EXPECT_EQ(requests[1].pocket().islands_size(), 1);
  EXPECT_EQ(requests[0].tool_radius(), 3);
  EXPECT_EQ(requests[0].tolerance(), 0.01);
  settings.set_tolerance(0.5);  // a tolerance the user gave is kept
  drawing.pockets.resize(1);
  requests = RequestsForDrawing(drawing, settings, 0.01);
  ASSERT_EQ(requests.size(), 1u);
  EXPECT_EQ(requests[0].tolerance(), 0.5);
  EXPECT_EQ(requests[0].label(), "plate");
}

}  // namespace
}  // namespace pocketing::client
