// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/internal/gcode_reader.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace pocketing::client::internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

absl::Status LineError(int line, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat("G-code line ", line, ": ", message));
}

}  // namespace

absl::StatusOr<GcodeProgram> ParseGcode(absl::string_view text) {
  GcodeProgram program;
  double x = kNaN, y = kNaN, z = kNaN, feed = 0.0;
  GcodeMove::Kind motion = GcodeMove::kRapid;
  bool have_motion = false;
  bool absolute = true;
  bool arc_incremental = true;
  int line_number = 0;
  size_t begin = 0;
  while (begin <= text.size()) {
    size_t end = text.find('\n', begin);
    if (end == absl::string_view::npos) end = text.size();
    const absl::string_view raw = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    // Strip comments and blanks.
    std::string code;
    bool in_paren = false;
    for (char c : raw) {
      if (in_paren) {
        if (c == ')') in_paren = false;
        continue;
      }
      if (c == '(') {
        in_paren = true;
        continue;
      }
      if (c == ';') break;
      if (!absl::ascii_isspace(static_cast<unsigned char>(c))) code += absl::ascii_toupper(c);
    }
    if (in_paren) return LineError(line_number, "unclosed comment");
    if (code.empty() || code == "%") continue;
    // Words: a letter and a number.
    std::vector<std::pair<char, double>> words;
    for (size_t i = 0; i < code.size();) {
      const char letter = code[i++];
      if (!absl::ascii_isalpha(static_cast<unsigned char>(letter))) {
        return LineError(line_number, absl::StrCat("expected a word letter, got '",
                                                   std::string(1, letter), "'"));
      }
      size_t j = i;
      if (j < code.size() && (code[j] == '+' || code[j] == '-')) ++j;
      while (j < code.size() &&
             (absl::ascii_isdigit(static_cast<unsigned char>(code[j])) || code[j] == '.'))
        ++j;
      std::string number = code.substr(i, j - i);
      if (!number.empty() && number[0] == '+') number.erase(0, 1);
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
      if (number.empty() || ec != std::errc() || ptr != number.data() + number.size()) {
        return LineError(line_number,
                         absl::StrCat("malformed number after ", std::string(1, letter)));
      }
      words.push_back({letter, value});
      i = j;
    }
    std::optional<double> wx, wy, wz, wi, wj;
    bool motion_word = false;
    for (const auto& [letter, value] : words) {
      switch (letter) {
        case 'N':
        case 'S':
        case 'P':
          break;
        case 'F':
          feed = value;
          break;
        case 'X':
          wx = value;
          break;
        case 'Y':
          wy = value;
          break;
        case 'Z':
          wz = value;
          break;
        case 'I':
          wi = value;
          break;
        case 'J':
          wj = value;
          break;
        case 'G': {
          const int g10 = static_cast<int>(std::lround(value * 10));
          switch (g10) {
            case 0:
              motion = GcodeMove::kRapid;
              motion_word = have_motion = true;
              break;
            case 10:
              motion = GcodeMove::kLinear;
              motion_word = have_motion = true;
              break;
            case 20:
              motion = GcodeMove::kArcClockwise;
              motion_word = have_motion = true;
              break;
            case 30:
              motion = GcodeMove::kArcCounterClockwise;
              motion_word = have_motion = true;
              break;
            case 170:
            case 940:
            case 400:
            case 490:
            case 640:
              break;
            case 200:
              program.metric = false;
              program.saw_units = true;
              break;
            case 210:
              program.metric = true;
              program.saw_units = true;
              break;
            case 900:
              absolute = true;
              break;
            case 910:
              absolute = false;
              break;
            case 901:
              arc_incremental = false;
              break;
            case 911:
              arc_incremental = true;
              break;
            default:
              return LineError(line_number, absl::StrCat("G", value, " is not read"));
          }
          break;
        }
        case 'M': {
          const int m = static_cast<int>(std::lround(value));
          if (m == 2 || m == 30) {
            program.saw_end = true;
          } else if (m == 3) {
            ++program.spindle_starts;
          } else if (m != 5) {
            return LineError(line_number, absl::StrCat("M", value, " is not read"));
          }
          break;
        }
        default:
          return LineError(line_number,
                           absl::StrCat("word ", std::string(1, letter), " is not read"));
      }
    }
    const bool has_axis = wx || wy || wz;
    if (!has_axis) {
      if (wi || wj) return LineError(line_number, "I/J without an end point");
      continue;
    }
    if (!have_motion && !motion_word)
      return LineError(line_number, "coordinates without a motion mode");
    GcodeMove move;
    move.kind = motion;
    move.line = line_number;
    move.from_x = x, move.from_y = y, move.from_z = z;
    auto target = [absolute](double current, const std::optional<double>& w) {
      if (!w) return current;
      return absolute ? *w : current + *w;
    };
    x = target(x, wx);
    y = target(y, wy);
    z = target(z, wz);
    if ((wx || wy) && (std::isnan(x) || std::isnan(y))) {
      return LineError(line_number, "an XY move before both X and Y are known");
    }
    move.to_x = x, move.to_y = y, move.to_z = z;
    move.feed = feed;
    if (motion == GcodeMove::kArcClockwise || motion == GcodeMove::kArcCounterClockwise) {
      if (!wi && !wj) return LineError(line_number, "an arc without I or J (R form is not read)");
      if (std::isnan(move.from_x) || std::isnan(move.from_y)) {
        return LineError(line_number, "an arc before the position is known");
      }
      const double i = wi.value_or(0.0), j = wj.value_or(0.0);
      move.center = arc_incremental ? Vec2{move.from_x + i, move.from_y + j} : Vec2{i, j};
    } else if (motion != GcodeMove::kRapid && feed <= 0.0) {
      return LineError(line_number, "a feed move before any F");
    }
    program.moves.push_back(move);
  }
  return program;
}

std::vector<CuttingPath> CuttingPaths(const GcodeProgram& program, double chord_tolerance) {
  std::vector<CuttingPath> paths;
  CuttingPath current;
  bool cutting = false;
  auto flush = [&] {
    if (cutting) paths.push_back(std::move(current));
    current = {};
    cutting = false;
  };
  for (const GcodeMove& m : program.moves) {
    const bool xy_move = m.to_x != m.from_x || m.to_y != m.from_y;
    const bool z_move = m.to_z != m.from_z && !(std::isnan(m.to_z) && std::isnan(m.from_z));
    if (m.kind == GcodeMove::kRapid || (z_move && !(m.to_z < 0.0))) {
      flush();
      continue;
    }
    if (z_move && !xy_move && m.to_z < 0.0) {  // a plunge starts a path
      flush();
      cutting = true;
      current.z = m.to_z;
      current.points.push_back({m.to_x, m.to_y});
      continue;
    }
    if (!cutting) continue;
    current.moves.push_back(m);
    const Vec2 to{m.to_x, m.to_y};
    if (m.kind == GcodeMove::kLinear) {
      current.points.push_back(to);
      continue;
    }
    // An arc, flattened.
    const Vec2 from{m.from_x, m.from_y};
    const double r = Distance(from, m.center);
    const double a0 = std::atan2(from.y - m.center.y, from.x - m.center.x);
    const double a1 = std::atan2(to.y - m.center.y, to.x - m.center.x);
    const double two_pi = 2.0 * std::numbers::pi;
    double sweep = a1 - a0;
    if (m.kind == GcodeMove::kArcCounterClockwise) {
      while (sweep <= 0.0) sweep += two_pi;
    } else {
      while (sweep >= 0.0) sweep -= two_pi;
    }
    double step = two_pi / 3.0;
    if (chord_tolerance < r) step = std::min(step, 2.0 * std::acos(1.0 - chord_tolerance / r));
    const int n = std::clamp(static_cast<int>(std::ceil(std::abs(sweep) / step)), 1, 100000);
    for (int k = 1; k < n; ++k) {
      const double a = a0 + sweep * k / n;
      current.points.push_back(m.center + r * Vec2{std::cos(a), std::sin(a)});
    }
    current.points.push_back(to);
  }
  flush();
  return paths;
}

}  // namespace pocketing::client::internal
