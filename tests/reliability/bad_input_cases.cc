// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/reliability/bad_input_cases.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

#include "tests/server/server_test_util.h"

namespace pocketing::server::testing {
namespace {

using Request = v1::GenerateToolpathRequest;
using grpc::StatusCode;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

void SetPoint(v1::Point* p, double x, double y) {
  p->set_x(x);
  p->set_y(y);
}

// PolylineLoop returns a loop of one polyline through `points` (with
// `bulges`, if any).
v1::Loop PolylineLoop(const std::vector<std::pair<double, double>>& points,
                      const std::vector<double>& bulges = {}) {
  v1::Loop loop;
  v1::Polyline* p = loop.add_segments()->mutable_polyline();
  for (const auto& [x, y] : points) SetPoint(p->add_points(), x, y);
  for (double b : bulges) p->add_bulges(b);
  return loop;
}

// NurbsIsland appends a closed quadratic NURBS island about (30, 23) (7
// control points, first = last, clamped uniform knots) and returns it.
v1::Nurbs* NurbsIsland(Request* r) {
  v1::Nurbs* n = r->mutable_pocket()->add_islands()->add_segments()->mutable_nurbs();
  n->set_degree(2);
  const double pts[7][2] = {{30, 20}, {33, 20}, {33, 23}, {30, 26}, {27, 23}, {27, 20}, {30, 20}};
  for (const auto& p : pts) SetPoint(n->add_control_points(), p[0], p[1]);
  for (double k : {0.0, 0.0, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 1.0}) n->add_knots(k);
  return n;
}

// CubicIsland appends a closed island of two cubics (a lens between (30, 22)
// and (36, 22)) and returns the first.
v1::CubicBezier* CubicIsland(Request* r) {
  v1::Loop* loop = r->mutable_pocket()->add_islands();
  v1::CubicBezier* a = loop->add_segments()->mutable_cubic();
  SetPoint(a->mutable_p0(), 30, 22);
  SetPoint(a->mutable_p1(), 32, 25);
  SetPoint(a->mutable_p2(), 34, 25);
  SetPoint(a->mutable_p3(), 36, 22);
  v1::CubicBezier* b = loop->add_segments()->mutable_cubic();
  SetPoint(b->mutable_p0(), 36, 22);
  SetPoint(b->mutable_p1(), 34, 19);
  SetPoint(b->mutable_p2(), 32, 19);
  SetPoint(b->mutable_p3(), 30, 22);
  return a;
}

// Mutated returns the bytes of ValidBaseRequest() changed by `change`.
std::function<std::string()> Mutated(std::function<void(Request*)> change) {
  return [change = std::move(change)] {
    Request r = ValidBaseRequest();
    change(&r);
    return r.SerializeAsString();
  };
}

// Raw returns fixed bytes.
std::function<std::string()> Raw(std::string bytes) {
  return [bytes = std::move(bytes)] { return bytes; };
}

// Wire-format pieces for requests that are not valid messages.
std::string Varint(uint64_t v) {
  std::string out;
  while (v >= 0x80) {
    out += static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  out += static_cast<char>(v);
  return out;
}
std::string Tag(uint32_t field, uint32_t wire_type) { return Varint((field << 3) | wire_type); }

v1::Loop* Boundary(Request* r) { return r->mutable_pocket()->mutable_boundary(); }
v1::Loop* Island(Request* r, int i) { return r->mutable_pocket()->mutable_islands(i); }

}  // namespace

Request ValidBaseRequest() {
  Request request = RectangleRequest(40, 30, 1.0, 1.0, 0.5);
  *request.mutable_pocket()->add_islands() = CircleProto(20, 15, 3);
  *request.mutable_pocket()->add_islands() = RectangleProto(5, 5, 10, 10);
  return request;
}

std::vector<BadInputCase> BadInputCases() {
  const StatusCode kInvalid = StatusCode::INVALID_ARGUMENT;
  const StatusCode kExhausted = StatusCode::RESOURCE_EXHAUSTED;
  std::vector<BadInputCase> cases = {
      // --- Non-finite numbers, in every kind of field.
      {"inf_line_start_y", Mutated([](Request* r) {
         Island(r, 1)->mutable_segments(2)->mutable_line()->mutable_start()->set_y(-kInf);
       }),
       kInvalid, "pocket.islands[1].segments[2].line.start.y"},
      {"nan_arc_center_x", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->mutable_center()->set_x(kNaN);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.center.x"},
      {"inf_arc_start_angle", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->set_start_angle(kInf);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.start_angle"},
      {"nan_arc_sweep", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->set_sweep_angle(kNaN);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.sweep_angle"},
      {"nan_cubic_p2_y", Mutated([](Request* r) { CubicIsland(r)->mutable_p2()->set_y(kNaN); }),
       kInvalid, "pocket.islands[2].segments[0].cubic.p2.y"},
      {"inf_nurbs_control_point",
       Mutated([](Request* r) { NurbsIsland(r)->mutable_control_points(3)->set_x(kInf); }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.control_points[3].x"},
      {"nan_polyline_point", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{30, 20}, {35, 20}, {35, kNaN}, {30, 20}});
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.points[2].y"},
      {"nan_bulge", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{30, 20}, {35, 20}, {35, 25}, {30, 20}}, {kNaN});
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.bulges[0]"},
      {"inf_bulge", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{30, 20}, {35, 20}, {35, 25}, {30, 20}}, {0.0, -kInf});
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.bulges[1]"},
      {"tool_radius_inf", Mutated([](Request* r) { r->set_tool_radius(kInf); }), kInvalid,
       "tool_radius"},
      {"tool_radius_minus_inf", Mutated([](Request* r) { r->set_tool_radius(-kInf); }), kInvalid,
       "tool_radius"},
      {"stepover_nan", Mutated([](Request* r) { r->set_stepover(kNaN); }), kInvalid, "stepover"},
      {"grid_resolution_inf", Mutated([](Request* r) { r->set_grid_resolution(kInf); }), kInvalid,
       "grid_resolution"},
      {"tolerance_nan", Mutated([](Request* r) { r->set_tolerance(kNaN); }), kInvalid, "tolerance"},
      {"sample_ratio_inf", Mutated([](Request* r) { r->set_boundary_sample_ratio(kInf); }),
       kInvalid, "boundary_sample_ratio"},
      {"everything_nan", Mutated([](Request* r) {
         r->set_tool_radius(kNaN);
         r->set_stepover(kNaN);
         r->set_grid_resolution(kNaN);
         r->set_tolerance(kNaN);
         r->set_boundary_sample_ratio(kNaN);
         for (v1::Segment& s : *Boundary(r)->mutable_segments()) {
           SetPoint(s.mutable_line()->mutable_start(), kNaN, kNaN);
         }
       }),
       kInvalid, "pocket.boundary.segments[3].line.start.x"},

      // --- Empty and degenerate loops and segments.
      {"empty_pocket", Mutated([](Request* r) { r->mutable_pocket()->Clear(); }), kInvalid,
       "pocket.boundary"},
      {"one_point_boundary", Mutated([](Request* r) {
         *Boundary(r) = PolylineLoop({{20, 15}});
       }),
       kInvalid, "pocket.boundary.segments[0].polyline.points"},
      {"boundary_one_zero_length_line", Mutated([](Request* r) {
         *Boundary(r) = v1::Loop();
         v1::Line* line = Boundary(r)->add_segments()->mutable_line();
         SetPoint(line->mutable_start(), 3, 3);
         SetPoint(line->mutable_end(), 3, 3);
       }),
       kInvalid, "pocket.boundary.segments[0].line.end"},
      {"open_polyline_boundary", Mutated([](Request* r) {
         *Boundary(r) = PolylineLoop({{0, 0}, {40, 0}, {40, 30}, {0, 30}});
       }),
       kInvalid, "pocket.boundary.segments[0]"},
      {"island_gap_mid_loop", Mutated([](Request* r) {
         SetPoint(Island(r, 1)->mutable_segments(2)->mutable_line()->mutable_start(), 10, 10.5);
       }),
       kInvalid, "pocket.islands[1].segments[2]"},
      {"gap_twice_the_tolerance", Mutated([](Request* r) {
         Boundary(r)->mutable_segments(1)->mutable_line()->mutable_end()->set_y(30 + 2e-3);
       }),
       kInvalid, "pocket.boundary.segments[2]"},
      {"duplicate_consecutive_points", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{30, 20}, {35, 20}, {35, 20}, {35, 25}, {30, 20}});
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.points[2]"},
      {"zero_length_line_in_island", Mutated([](Request* r) {
         v1::Loop* island = Island(r, 1);
         v1::Segment zero;
         SetPoint(zero.mutable_line()->mutable_start(), 10, 10);
         SetPoint(zero.mutable_line()->mutable_end(), 10, 10);
         island->mutable_segments()->Add(std::move(zero));
         // Move it between segments 1 (ends at (10, 10)) and 2.
         for (int i = island->segments_size() - 1; i > 2; --i) {
           island->mutable_segments()->SwapElements(i, i - 1);
         }
       }),
       kInvalid, "pocket.islands[1].segments[2].line.end"},
      {"arc_negative_radius", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->set_radius(-3);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.radius"},
      {"arc_radius_below_tolerance",
       Mutated([](Request* r) { *r->mutable_pocket()->add_islands() = CircleProto(30, 22, 1e-4); }),
       kInvalid, "pocket.islands[2].segments[0].arc.radius"},
      {"arc_sweep_beyond_a_turn", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->set_sweep_angle(7.0);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.sweep_angle"},
      {"arc_sweep_shorter_than_tolerance", Mutated([](Request* r) {
         Island(r, 0)->mutable_segments(0)->mutable_arc()->set_sweep_angle(1e-5);
       }),
       kInvalid, "pocket.islands[0].segments[0].arc.sweep_angle"},
      {"cubic_collapsed_to_a_point", Mutated([](Request* r) {
         v1::CubicBezier* c = CubicIsland(r);
         for (v1::Point* p : {c->mutable_p0(), c->mutable_p1(), c->mutable_p2(), c->mutable_p3()}) {
           SetPoint(p, 30, 22);
         }
       }),
       kInvalid, "pocket.islands[2].segments[0].cubic"},

      // --- NURBS defects.
      {"nurbs_too_few_control_points", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         n->set_degree(3);
         n->mutable_control_points()->DeleteSubrange(3, 4);  // 3 points for degree 3
         n->clear_knots();
         for (int i = 0; i < 7; ++i) n->add_knots(i < 4 ? 0 : 1);
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.control_points"},
      {"nurbs_knots_reversed", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         for (int i = 0; i < n->knots_size(); ++i) n->set_knots(i, 1.0 - n->knots(i));
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.knots[3]"},
      {"nurbs_zero_weight", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         for (int i = 0; i < n->control_points_size(); ++i) n->add_weights(i == 4 ? 0.0 : 1.0);
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.weights[4]"},
      {"nurbs_degree_eleven", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         n->set_degree(11);
         n->clear_knots();
         for (int i = 0; i < 12; ++i) SetPoint(n->add_control_points(), 30 + 0.1 * i, 20);
         const int count = n->control_points_size() + 12;
         for (int i = 0; i < count; ++i) n->add_knots(i < 12 ? 0 : (i >= count - 12 ? 1 : 0.5));
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.degree"},
      {"nurbs_degree_max_uint32",
       Mutated([](Request* r) { NurbsIsland(r)->set_degree(4294967295u); }), kInvalid,
       "pocket.islands[2].segments[0].nurbs.degree"},
      {"nurbs_empty_domain", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         for (int i = 0; i < n->knots_size(); ++i) n->set_knots(i, 0.5);
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.knots"},
      {"nurbs_no_knots", Mutated([](Request* r) { NurbsIsland(r)->clear_knots(); }), kInvalid,
       "pocket.islands[2].segments[0].nurbs.knots"},
      {"nurbs_interior_knot_beyond_degree", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         n->set_knots(4, 0.2);
         n->set_knots(5, 0.2);  // 0.2 three times, degree 2
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.knots[3]"},

      // --- Bulges.
      {"bulge_1e300", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{30, 20}, {35, 20}, {35, 25}, {30, 20}}, {1e300});
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.bulges[0]"},

      // --- Self-intersection.
      {"island_bow_tie", Mutated([](Request* r) {
         *r->mutable_pocket()->add_islands() =
             PolylineLoop({{28, 20}, {36, 26}, {36, 20}, {28, 26}, {28, 20}});
       }),
       kInvalid, "pocket.islands[2].segments[0]"},
      {"boundary_figure_eight", Mutated([](Request* r) {
         r->mutable_pocket()->clear_islands();
         *Boundary(r) =
             PolylineLoop({{0, 0}, {20, 0}, {20, 30}, {40, 30}, {40, 15}, {0, 15}, {0, 0}});
       }),
       kInvalid, "pocket.boundary.segments[0]"},
      {"boundary_folds_back", Mutated([](Request* r) {
         r->mutable_pocket()->clear_islands();
         *Boundary(r) =
             PolylineLoop({{0, 0}, {40, 0}, {20, 0}, {40, 0}, {40, 30}, {0, 30}, {0, 0}});
       }),
       kInvalid, "pocket.boundary.segments[0]"},

      // --- Islands against the wall and each other.
      {"island_touching_wall", Mutated([](Request* r) { *Island(r, 0) = CircleProto(37, 15, 3); }),
       kInvalid, "pocket.islands[0].segments[0]"},
      {"island_touching_island",
       Mutated([](Request* r) { *r->mutable_pocket()->add_islands() = CircleProto(26, 15, 3); }),
       kInvalid, "pocket.islands[2].segments[0]"},
      {"island_duplicated",
       Mutated([](Request* r) { *r->mutable_pocket()->add_islands() = CircleProto(20, 15, 3); }),
       kInvalid, "pocket.islands[2].segments[0]"},
      {"island_equal_to_the_boundary",
       Mutated([](Request* r) { *Island(r, 1) = RectangleProto(0, 0, 40, 30); }), kInvalid,
       "pocket.islands[1].segments[0]"},
      {"island_containing_the_boundary",
       Mutated([](Request* r) { *Island(r, 1) = RectangleProto(-10, -10, 50, 40); }), kInvalid,
       "pocket.islands[1]"},

      // --- Tool and stepover.
      {"tool_too_large_to_enter", Mutated([](Request* r) {
         r->set_tool_radius(16);
         r->set_stepover(16);
       }),
       StatusCode::OK, "does not fit", 0},
      {"stepover_negative_zero", Mutated([](Request* r) { r->set_stepover(-0.0); }), kInvalid,
       "stepover"},
      {"stepover_one_ulp_above_diameter",
       Mutated([](Request* r) { r->set_stepover(std::nextafter(2.0, 3.0)); }), kInvalid,
       "stepover"},
      {"stepover_exactly_the_diameter", Mutated([](Request* r) { r->set_stepover(2.0); }),
       StatusCode::OK, ""},
      {"stepover_below_tolerance", Mutated([](Request* r) { r->set_stepover(1e-300); }), kInvalid,
       "stepover"},
      {"stepover_gives_too_many_levels", Mutated([](Request* r) {
         r->mutable_pocket()->clear_islands();
         *Boundary(r) = RectangleProto(0, 0, 400, 300);
         r->set_tolerance(1e-4);
         r->set_stepover(1e-3);
       }),
       kInvalid, "stepover"},
      {"too_many_levels_capped_by_max_levels", Mutated([](Request* r) {
         r->mutable_pocket()->clear_islands();
         *Boundary(r) = RectangleProto(0, 0, 400, 300);
         r->set_tolerance(1e-4);
         r->set_stepover(1e-3);
         r->set_max_levels(3);
       }),
       StatusCode::OK, "", 3},
      {"sample_ratio_1e-300", Mutated([](Request* r) { r->set_boundary_sample_ratio(1e-300); }),
       kInvalid, "boundary_sample_ratio"},

      // --- Grids.
      {"grid_of_1e12_nodes", Mutated([](Request* r) { r->set_grid_resolution(3.4e-5); }),
       kExhausted, "GRID_TOO_LARGE"},
      {"grid_resolution_denormal", Mutated([](Request* r) { r->set_grid_resolution(5e-324); }),
       kExhausted, "GRID_TOO_LARGE"},
      // Found by request_fuzzer: the grid's origin overflowed to -inf.
      {"grid_resolution_near_the_largest_double",
       Mutated([](Request* r) { r->set_grid_resolution(8.98847e307); }), kInvalid,
       "grid_resolution"},
      {"grid_resolution_beyond_the_pocket",
       Mutated([](Request* r) { r->set_grid_resolution(1e6); }), kInvalid, "grid_resolution"},
      {"coordinates_beyond_the_tolerance", Mutated([](Request* r) {
         r->mutable_pocket()->clear_islands();
         *Boundary(r) = RectangleProto(1e15, 1e15, 1e15 + 4e13, 1e15 + 3e13);
       }),
       kInvalid, "tolerance"},

      // --- Sizes.
      {"million_empty_segments", Mutated([](Request* r) {
         for (int i = 0; i < 1000000; ++i) Boundary(r)->add_segments()->mutable_line();
       }),
       kInvalid, "pocket"},
      {"million_polyline_points", Mutated([](Request* r) {
         v1::Polyline* p = r->mutable_pocket()->add_islands()->add_segments()->mutable_polyline();
         for (int i = 0; i < 1000000; ++i) p->add_points();
       }),
       kInvalid, "pocket"},
      {"request_of_100_mib", Mutated([](Request* r) { r->set_label(std::string(100 << 20, 'x')); }),
       kExhausted, ""},
      {"label_of_10_mib", Mutated([](Request* r) { r->set_label(std::string(10 << 20, 'x')); }),
       kInvalid, "label"},
      {"islands_200k_empty", Mutated([](Request* r) {
         for (int i = 0; i < 200000; ++i) r->mutable_pocket()->add_islands();
       }),
       kInvalid, "pocket.islands[2]"},
      {"nurbs_million_knots", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         for (int i = 0; i < 1000000; ++i) n->add_knots(1.0);
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.knots"},
      {"nurbs_million_weights", Mutated([](Request* r) {
         v1::Nurbs* n = NurbsIsland(r);
         for (int i = 0; i < 1000000; ++i) n->add_weights(1.0);
       }),
       kInvalid, "pocket.islands[2].segments[0].nurbs.weights"},
      {"polyline_million_bulges", Mutated([](Request* r) {
         v1::Polyline* p = r->mutable_pocket()->add_islands()->add_segments()->mutable_polyline();
         SetPoint(p->add_points(), 30, 20);
         SetPoint(p->add_points(), 35, 20);
         for (int i = 0; i < 1000000; ++i) p->add_bulges(0.5);
       }),
       kInvalid, "pocket.islands[2].segments[0].polyline.bulges"},
      {"unknown_fields_100k_are_ignored",
       [] {
         std::string bytes = ValidBaseRequest().SerializeAsString();
         for (int i = 0; i < 100000; ++i) bytes += Tag(1000 + i % 7, 0) + Varint(i);
         return bytes;
       },
       StatusCode::OK, ""},

      // --- Bytes that are not a valid message.
      {"empty_message", Raw(""), kInvalid, "pocket"},
      {"deeply_nested_groups",
       [] {
         // 100000 nested groups in an unknown field: beyond protobuf's
         // recursion limit (100), so the request does not parse.
         std::string bytes;
         for (int i = 0; i < 100000; ++i) bytes += Tag(15, 3);
         for (int i = 0; i < 100000; ++i) bytes += Tag(15, 4);
         return bytes;
       },
       kInvalid, ""},
      {"deeply_nested_length_delimited",
       [] {
         // 20 levels of unknown length-delimited fields are opaque bytes to
         // the parser: the request parses (and has no pocket).
         std::string inner;
         for (int i = 0; i < 20; ++i) inner = Tag(15, 2) + Varint(inner.size()) + inner;
         return inner;
       },
       kInvalid, "pocket"},
      {"truncated_varint", Raw(Tag(8, 0) + std::string(11, '\xff')), kInvalid, ""},
      {"length_beyond_the_end", Raw(Tag(1, 2) + Varint(1000) + "abc"), kInvalid, ""},
      {"double_sent_as_varint",
       [] {
         // tool_radius (a double) with the varint wire type is an unknown
         // field to protobuf: tool_radius reads 0.
         Request r = ValidBaseRequest();
         r.clear_tool_radius();
         return r.SerializeAsString() + Tag(2, 0) + Varint(5);
       },
       kInvalid, "tool_radius"},
      {"label_not_utf8", Mutated([](Request* r) { r->set_label("\xff\xfe bad"); }), kInvalid, ""},
      {"scheme_negative", Mutated([](Request* r) { r->set_scheme(static_cast<v1::Scheme>(-1)); }),
       kInvalid, "scheme"},
      {"max_levels_max_uint32", Mutated([](Request* r) { r->set_max_levels(4294967295u); }),
       StatusCode::OK, ""},
  };
  return cases;
}

std::string AuthTokenFile() {
  return std::string("# the bad-input table's clients\n") + kAuthToken + " frontend\n" +
         kAuthLimitedToken + " limited max_running=1 max_queued=0\n";
}

std::vector<AuthCase> AuthCases() {
  const std::string token = kAuthToken;
  std::string one_off = token;
  one_off.back() = one_off.back() == 'f' ? 'e' : 'f';  // differs in the last byte only
  const StatusCode kUnauthenticated = StatusCode::UNAUTHENTICATED;
  return {
      {"no_token", {}, false, kUnauthenticated, "needs a token"},
      {"wrong_token",
       {"Bearer wrong-token-0123456789abcdef"},
       false,
       kUnauthenticated,
       "not valid"},
      {"token_wrong_in_the_last_byte", {"Bearer " + one_off}, false, kUnauthenticated, "not valid"},
      {"token_prefix",
       {"Bearer " + token.substr(0, token.size() - 1)},
       false,
       kUnauthenticated,
       "not valid"},
      {"token_of_4_kib",
       {"Bearer " + token + std::string(4096, 'x')},
       false,
       kUnauthenticated,
       "not valid"},
      {"header_without_scheme", {token}, false, kUnauthenticated, "not `Bearer <token>`"},
      {"header_basic_scheme",
       {"Basic ZnJvbnRlbmQ6c2VjcmV0"},
       false,
       kUnauthenticated,
       "not `Bearer <token>`"},
      {"header_bearer_without_token", {"Bearer"}, false, kUnauthenticated, "not `Bearer <token>`"},
      {"header_bearer_and_spaces", {"Bearer    "}, false, kUnauthenticated, "not `Bearer <token>`"},
      {"header_empty", {""}, false, kUnauthenticated, "not `Bearer <token>`"},
      {"right_token", {"Bearer " + token}, false, StatusCode::OK, ""},
      {"right_token_lower_case_scheme", {"bearer " + token}, false, StatusCode::OK, ""},
      {"client_over_its_limit",
       {std::string("Bearer ") + kAuthLimitedToken},
       true,
       StatusCode::RESOURCE_EXHAUSTED,
       "CLIENT_LIMIT"},
  };
}

}  // namespace pocketing::server::testing
