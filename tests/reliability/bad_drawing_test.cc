// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// bad_drawing_test: the bad-input table for drawings. Each row is a hostile
// or damaged DXF or SVG drawing, the outcome it must get (refused, or read
// with a warning) and what the message must name: the entity or element, and
// the place (line, coordinates). A drawing that is read must also give the
// pockets the drawing means (counts of pockets and islands), never a silently
// different part.

#include <cctype>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/dxf_input.h"
#include "client/svg_input.h"
#include "gtest/gtest.h"

namespace pocketing::client {
namespace {

enum class Format { kDxf, kSvg };

// BadDrawing is one row of the table.
struct BadDrawing {
  const char* name;
  Format format;
  std::string text;
  bool strict = false;
  // ok: the drawing must be read (with `pockets` pockets and `islands`
  // islands in all); otherwise refused with INVALID_ARGUMENT.
  bool ok = false;
  int pockets = 0;
  int islands = 0;
  // needles: every one must appear in the error message (refused) or in one
  // warning (read).
  std::vector<std::string> needles;
};

// Dxf wraps ENTITIES (and optional BLOCKS) groups, one "code\nvalue" pair
// per line pair, into a minimal ASCII DXF.
std::string Dxf(const std::string& entities, const std::string& blocks = "") {
  std::string text;
  if (!blocks.empty()) text += "0\nSECTION\n2\nBLOCKS\n" + blocks + "0\nENDSEC\n";
  return text + "0\nSECTION\n2\nENTITIES\n" + entities + "0\nENDSEC\n0\nEOF\n";
}

std::string Line(double x0, double y0, double x1, double y1, const char* handle = "A1") {
  return absl::StrCat("0\nLINE\n5\n", handle, "\n8\n0\n10\n", x0, "\n20\n", y0, "\n11\n", x1,
                      "\n21\n", y1, "\n");
}

std::string Circle(double x, double y, double r, const char* handle = "C1") {
  return absl::StrCat("0\nCIRCLE\n5\n", handle, "\n8\n0\n10\n", x, "\n20\n", y, "\n40\n", r, "\n");
}

std::string Square(double x0, double y0, double size) {
  return Line(x0, y0, x0 + size, y0, "S1") + Line(x0 + size, y0, x0 + size, y0 + size, "S2") +
         Line(x0 + size, y0 + size, x0, y0 + size, "S3") + Line(x0, y0 + size, x0, y0, "S4");
}

std::string Insert(const char* block, double x, double y, const char* handle = "I1") {
  return absl::StrCat("0\nINSERT\n5\n", handle, "\n8\n0\n2\n", block, "\n10\n", x, "\n20\n", y,
                      "\n");
}

std::string Block(const char* name, const std::string& entities) {
  return absl::StrCat("0\nBLOCK\n8\n0\n2\n", name, "\n70\n0\n10\n0\n20\n0\n", entities,
                      "0\nENDBLK\n");
}

std::string Svg(const std::string& body) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" "
         "width=\"100mm\" height=\"100mm\" viewBox=\"0 0 100 100\">\n" +
         body + "\n</svg>\n";
}

std::vector<BadDrawing> Table() {
  std::vector<BadDrawing> t;
  // Blocks.
  t.push_back({"island placed by INSERT is an island",
               Format::kDxf,
               Dxf(Square(0, 0, 100) + Insert("HOLE", 50, 50), Block("HOLE", Circle(0, 0, 5))),
               false,
               true,
               1,
               1,
               {}});
  t.push_back({"INSERT of a missing block",
               Format::kDxf,
               Dxf(Square(0, 0, 100) + Insert("NOPE", 50, 50, "3F")),
               false,
               false,
               0,
               0,
               {"NOPE", "3F"}});
  t.push_back({"block inserting itself",
               Format::kDxf,
               Dxf(Square(0, 0, 100) + Insert("LOOP", 50, 50),
                   Block("LOOP", Circle(0, 0, 1) + Insert("LOOP", 1, 1, "I2"))),
               false,
               false,
               0,
               0,
               {"LOOP"}});
  t.push_back({"all blocks, none defined",
               Format::kDxf,
               Dxf(Insert("GONE", 0, 0, "9A")),
               false,
               false,
               0,
               0,
               {"GONE"}});
  // Overlaps and duplicates.
  t.push_back({"two overlapping squares (even-odd)",
               Format::kDxf,
               Dxf(Square(0, 0, 10) + Square(5, 5, 10)),
               false,
               true,
               2,
               0,
               {"cross"}});
  t.push_back({"the same circle twice is one island",
               Format::kDxf,
               Dxf(Square(0, 0, 100) + Circle(50, 50, 5, "C1") + Circle(50, 50, 5, "C2")),
               false,
               true,
               1,
               1,
               {"C2"}});
  // Strays.
  t.push_back({"stray centre line skipped",
               Format::kDxf,
               Dxf(Square(0, 0, 10) + Line(-2, 5, 12, 5, "CL")),
               false,
               true,
               1,
               0,
               {"CL", "(-2, 5)"}});
  t.push_back({"stray centre line refused by strict",
               Format::kDxf,
               Dxf(Square(0, 0, 10) + Line(-2, 5, 12, 5, "CL")),
               true,
               false,
               0,
               0,
               {"CL", "(-2, 5)"}});
  t.push_back(
      {"gap of 3x the tolerance names the tolerance that closes it",
       Format::kDxf,
       Dxf(Line(0, 0, 10, 0) + Line(10, 0, 10, 10) + Line(10, 10, 0, 10) + Line(0, 10, 0, 0.003)),
       false,
       false,
       0,
       0,
       {"--tolerance", "(0, 0.003)"}});
  t.push_back({"zero-radius ARC skipped",
               Format::kDxf,
               Dxf(Square(0, 0, 10) + "0\nARC\n5\nZ0\n8\n0\n10\n3\n20\n3\n40\n0\n50\n0\n51\n90\n"),
               false,
               true,
               1,
               0,
               {"Z0"}});
  t.push_back({"zero-radius ARC refused by strict",
               Format::kDxf,
               Dxf(Square(0, 0, 10) + "0\nARC\n5\nZ0\n8\n0\n10\n3\n20\n3\n40\n0\n50\n0\n51\n90\n"),
               true,
               false,
               0,
               0,
               {"Z0"}});
  t.push_back({"only open strokes",
               Format::kDxf,
               Dxf(Line(0, 0, 10, 0) + Line(20, 0, 30, 5)),
               false,
               false,
               0,
               0,
               {"no closed loop", "(30, 5)"}});
  // Damaged files.
  t.push_back({"stray ENDSEC inside HEADER",
               Format::kDxf,
               "0\nSECTION\n2\nHEADER\n9\n$ACADVER\n1\nAC1009\n0\nENDSEC\n9\n$DIMASZ\n40\n2.5\n0\n"
               "ENDSEC\n" +
                   Dxf(Square(0, 0, 10)),
               false,
               true,
               1,
               0,
               {"ENDSEC"}});
  t.push_back({"truncated inside ENTITIES",
               Format::kDxf,
               "0\nSECTION\n2\nENTITIES\n" + Square(0, 0, 10) + "0\nLINE\n10\n",
               false,
               false,
               0,
               0,
               {"line"}});
  // SVG.
  t.push_back({"<use> clone of a hole is an island",
               Format::kSvg,
               Svg("<defs><circle id=\"h\" r=\"5\"/></defs>\n<rect width=\"80\" height=\"80\"/>\n"
                   "<use xlink:href=\"#h\" x=\"40\" y=\"40\"/>"),
               false,
               true,
               1,
               1,
               {}});
  t.push_back(
      {"<use> of a missing id",
       Format::kSvg,
       Svg("<rect width=\"80\" height=\"80\"/>\n<use href=\"#nothing\" x=\"40\" y=\"40\"/>"),
       false,
       false,
       0,
       0,
       {"nothing", "line 3"}});
  t.push_back({"<use> cycle",
               Format::kSvg,
               Svg("<g id=\"g\"><rect width=\"10\" height=\"10\"/><use href=\"#g\" x=\"20\"/></g>"),
               false,
               false,
               0,
               0,
               {"g"}});
  t.push_back(
      {"zero-radius circle refused by strict",
       Format::kSvg,
       Svg("<rect width=\"80\" height=\"80\"/>\n<circle id=\"z\" cx=\"5\" cy=\"5\" r=\"0\"/>"),
       true,
       false,
       0,
       0,
       {"z"}});
  t.push_back({"not XML", Format::kSvg, "<svg><rect", false, false, 0, 0, {"line"}});
  return t;
}

class BadDrawingTest : public ::testing::TestWithParam<BadDrawing> {};

TEST_P(BadDrawingTest, GetsItsOutcomeAndNamesThePlace) {
  const BadDrawing& c = GetParam();
  DrawingOptions options;
  options.strict = c.strict;
  absl::StatusOr<ImportedDrawing> r = c.format == Format::kDxf
                                          ? ParseDxf(c.text, options, "bad.dxf")
                                          : ParseSvg(c.text, options, "bad.svg");
  if (!c.ok) {
    ASSERT_FALSE(r.ok()) << c.name << ": read " << (r.ok() ? r->pockets.size() : 0) << " pockets";
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    for (const std::string& n : c.needles) {
      EXPECT_NE(r.status().message().find(n), std::string::npos)
          << c.name << ": the message does not name '" << n << "': " << r.status().message();
    }
    return;
  }
  ASSERT_TRUE(r.ok()) << c.name << ": " << r.status();
  int islands = 0;
  for (const v1::Pocket& p : r->pockets) islands += p.islands_size();
  EXPECT_EQ(static_cast<int>(r->pockets.size()), c.pockets) << c.name;
  EXPECT_EQ(islands, c.islands) << c.name;
  const std::string warnings = absl::StrJoin(r->warnings, "\n");
  for (const std::string& n : c.needles) {
    EXPECT_NE(warnings.find(n), std::string::npos)
        << c.name << ": no warning names '" << n << "':\n"
        << warnings;
  }
}

std::string CaseName(const ::testing::TestParamInfo<BadDrawing>& info) {
  std::string name;
  for (const char* p = info.param.name; *p != '\0'; ++p) {
    name += std::isalnum(static_cast<unsigned char>(*p)) ? *p : '_';
  }
  return absl::StrCat(info.index, "_", name);
}

INSTANTIATE_TEST_SUITE_P(Table, BadDrawingTest, ::testing::ValuesIn(Table()), CaseName);

}  // namespace
}  // namespace pocketing::client
