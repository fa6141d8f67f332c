// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/dxf_input.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <span>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/internal/curves.h"
#include "client/internal/loop_assembly.h"
#include "client/json_input.h"

namespace pocketing::client {
namespace {

using internal::Affine;
using internal::Piece;

constexpr double kPi = std::numbers::pi;

// kMaxBlockDepth bounds INSERT nesting; deeper nesting is almost surely a
// block that (indirectly) inserts itself.
constexpr int kMaxBlockDepth = 32;
// kMaxPlacedEntities bounds the entities visited through INSERTs: nested
// MINSERT grids multiply, and a small file could otherwise expand to more
// curves than memory holds.
constexpr long long kMaxPlacedEntities = 500'000;
// kMaxListedWarnings bounds the per-curve warnings listed one by one; the
// rest are counted.
constexpr size_t kMaxListedWarnings = 20;

constexpr absl::string_view kBinarySentinel("AutoCAD Binary DXF\r\n\x1a\0", 22);

// Group is one DXF group: a code and its value. `line` is the 1-based line
// number of the code (ASCII DXF) or its byte offset (binary DXF).
struct Group {
  int code = 0;
  absl::string_view value;
  int line = 0;
};

// GroupFile is a file's groups; `storage` holds the text of the values
// decoded from a binary DXF (the groups' values point into it).
struct GroupFile {
  std::vector<Group> groups;
  std::deque<std::string> storage;
  bool binary = false;
};

// Context names places in the file: "line 12" (ASCII) or "byte 340"
// (binary).
struct Context {
  absl::string_view source;
  bool binary = false;

  std::string At(int line) const { return absl::StrCat(binary ? "byte " : "line ", line); }
  absl::Status Error(int line, absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", At(line), ": ", message));
  }
};

// ReadAsciiGroups splits the text into groups: pairs of lines, the first an
// integer group code, the second its value (surrounding blanks and CRs
// trimmed, so CRLF files read the same).
absl::Status ReadAsciiGroups(absl::string_view text, const Context& ctx, GroupFile* file) {
  if (absl::StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
  // Files from old Macintosh programs end lines with a lone CR.
  const char eol = text.find('\n') == absl::string_view::npos ? '\r' : '\n';
  std::vector<absl::string_view> lines;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find(eol, begin);
    if (end == absl::string_view::npos) end = text.size();
    lines.push_back(absl::StripAsciiWhitespace(text.substr(begin, end - begin)));
    begin = end + 1;
  }
  // A final blank line is the file's last newline doubled, not a group.
  while (!lines.empty() && lines.back().empty() && lines.size() % 2 == 1) lines.pop_back();
  std::vector<Group>& groups = file->groups;
  groups.reserve(lines.size() / 2);
  for (size_t i = 0; i < lines.size(); i += 2) {
    const int line = static_cast<int>(i) + 1;
    int code = 0;
    const absl::string_view c = lines[i];
    const auto [ptr, ec] = std::from_chars(c.data(), c.data() + c.size(), code);
    if (ec != std::errc() || ptr != c.data() + c.size() || code < 0 || code > 1071) {
      return ctx.Error(line, absl::StrCat("expected a group code (an integer 0..1071), got \"",
                                          absl::CHexEscape(c.substr(0, 40)), "\""));
    }
    if (i + 1 >= lines.size()) {
      return ctx.Error(line, absl::StrCat("the file ends after group code ", code,
                                          " without its value: the DXF is truncated"));
    }
    groups.push_back({code, lines[i + 1], line});
  }
  return absl::OkStatus();
}

// BinaryValueSize returns the size in bytes of a binary DXF value with group
// `code`: 0 for a zero-terminated string, -1 for a length-prefixed chunk
// (the DXF reference's group code value types).
int BinaryValueSize(int code) {
  if ((code >= 310 && code <= 319) || code == 1004) return -1;
  if ((code >= 10 && code <= 59) || (code >= 110 && code <= 149) || (code >= 210 && code <= 239) ||
      (code >= 460 && code <= 469) || (code >= 1010 && code <= 1059)) {
    return 8;  // double
  }
  if ((code >= 60 && code <= 79) || (code >= 170 && code <= 179) || (code >= 270 && code <= 289) ||
      (code >= 370 && code <= 389) || (code >= 400 && code <= 409) ||
      (code >= 1060 && code <= 1070)) {
    return 2;  // int16
  }
  if ((code >= 90 && code <= 99) || (code >= 420 && code <= 459) || code == 1071) return 4;
  if (code >= 160 && code <= 169) return 8 + 100;  // int64 (marked apart from doubles)
  if (code >= 290 && code <= 299) return 1;        // boolean
  return 0;
}

// ReadBinaryGroups reads a binary DXF: after the 22-byte sentinel, groups of
// a code (1 byte, 255 escaping a 2-byte code, in R12 files; 2 bytes in later
// ones) and a little-endian value whose type the code determines. Values are
// stored as text (doubles with 17 digits, which round-trips) so that the
// rest of the reader is shared with ASCII DXF.
absl::Status ReadBinaryGroups(absl::string_view text, const Context& ctx, GroupFile* file) {
  if constexpr (std::endian::native != std::endian::little) {
    return absl::InvalidArgumentError(
        absl::StrCat(ctx.source,
                     ": a binary DXF; this build reads binary DXF only on little-endian machines "
                     "(save as ASCII DXF)"));
  }
  const auto* data = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  size_t i = kBinarySentinel.size();
  // The first group is "0 SECTION": a 2-byte code makes its second byte 0.
  const bool two_byte_codes = n > i + 1 && data[i + 1] == 0;
  auto truncated = [&](size_t at) {
    return ctx.Error(static_cast<int>(at), "the binary DXF ends inside a group: it is truncated");
  };
  while (i < n) {
    const size_t start = i;
    int code = 0;
    if (two_byte_codes) {
      if (i + 2 > n) return truncated(start);
      code = static_cast<int16_t>(data[i] | (data[i + 1] << 8));
      i += 2;
    } else {
      code = data[i++];
      if (code == 255) {
        if (i + 2 > n) return truncated(start);
        code = static_cast<int16_t>(data[i] | (data[i + 1] << 8));
        i += 2;
      }
    }
    if (code < 0 || code > 1071) {
      return ctx.Error(static_cast<int>(start), absl::StrCat("invalid group code ", code));
    }
    std::string value;
    const int size = BinaryValueSize(code);
    if (size == 0) {
      const void* end = std::memchr(data + i, 0, n - i);
      if (end == nullptr) return truncated(start);
      const size_t len = static_cast<const unsigned char*>(end) - (data + i);
      value = std::string(absl::StripAsciiWhitespace(text.substr(i, len)));
      i += len + 1;
    } else if (size < 0) {
      if (i + 1 > n || i + 1 + data[i] > n) return truncated(start);
      i += 1 + data[i];  // binary chunks (thumbnails, proxy data) are not read
    } else {
      const size_t bytes = size > 100 ? size - 100 : size;
      if (i + bytes > n) return truncated(start);
      if (size == 8) {
        double x;
        std::memcpy(&x, data + i, 8);
        value = absl::StrFormat("%.17g", x);
      } else if (size == 108) {
        int64_t x;
        std::memcpy(&x, data + i, 8);
        value = absl::StrCat(x);
      } else if (size == 4) {
        int32_t x;
        std::memcpy(&x, data + i, 4);
        value = absl::StrCat(x);
      } else if (size == 2) {
        int16_t x;
        std::memcpy(&x, data + i, 2);
        value = absl::StrCat(x);
      } else {
        value = absl::StrCat(static_cast<int>(data[i]));
      }
      i += bytes;
    }
    file->storage.push_back(std::move(value));
    file->groups.push_back({code, file->storage.back(), static_cast<int>(start)});
    if (code == 0 && file->groups.back().value == "EOF") break;
  }
  return absl::OkStatus();
}

absl::Status ReadGroups(absl::string_view text, Context* ctx, GroupFile* file) {
  if (absl::StartsWith(text, kBinarySentinel)) {
    ctx->binary = file->binary = true;
    if (text.size() > static_cast<size_t>(std::numeric_limits<int>::max())) {
      return absl::InvalidArgumentError(absl::StrCat(ctx->source, ": binary DXF too large"));
    }
    return ReadBinaryGroups(text, *ctx, file);
  }
  if (absl::StartsWith(text, "AutoCAD Binary DXF")) {
    return absl::InvalidArgumentError(
        absl::StrCat(ctx->source,
                     ": a binary DXF with a damaged sentinel (the first 22 bytes must be "
                     "\"AutoCAD Binary DXF\\r\\n\\x1a\\0\"); re-save it as ASCII DXF"));
  }
  return ReadAsciiGroups(text, *ctx, file);
}

// IsValidUtf8 reports whether s is well-formed UTF-8 (no overlong forms,
// surrogates or code points above U+10FFFF).
bool IsValidUtf8(absl::string_view s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    int len = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (i + len > n) return false;
    for (int k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += len;
  }
  return true;
}

void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

// TextDecoder turns names (layers, blocks) into printable UTF-8 for messages
// and for matching DrawingOptions::layers. DXF before R2007 ($ACADVER <
// AC1021) stores text in the code page $DWGCODEPAGE names, with \U+XXXX for
// characters outside it; R2007 and later store UTF-8.
class TextDecoder {
 public:
  void Configure(absl::string_view acadver, absl::string_view codepage) {
    utf8_ = acadver >= "AC1021";
    cp1252_ = codepage.empty() || absl::EqualsIgnoreCase(codepage, "ANSI_1252");
  }

  std::string Decode(absl::string_view raw) const {
    bool plain = true;
    for (char c : raw) plain = plain && c >= 0x20 && c < 0x7F;
    if (plain && !absl::StrContains(raw, "\\U+")) return std::string(raw);
    std::string s = DecodeUnicodeEscapes(raw);
    std::string out;
    if (IsValidUtf8(s)) {
      // Valid multi-byte UTF-8 in a file that declares an ANSI code page is
      // almost surely UTF-8 (ANSI text rarely forms valid UTF-8 sequences).
      out = std::move(s);
    } else if (!utf8_ && cp1252_) {
      for (unsigned char c : s) {
        if (c < 0x80) {
          out.push_back(static_cast<char>(c));
        } else if (c >= 0xA0) {
          AppendUtf8(c, &out);
        } else if (const uint16_t cp = kCp1252[c - 0x80]; cp != 0) {
          AppendUtf8(cp, &out);
        } else {
          absl::StrAppend(&out, absl::StrFormat("\\x%02X", c));
        }
      }
    } else {
      for (unsigned char c : s) {
        if (c < 0x80) {
          out.push_back(static_cast<char>(c));
        } else {
          absl::StrAppend(&out, absl::StrFormat("\\x%02X", c));
        }
      }
    }
    // Control characters would garble a terminal.
    std::string printable;
    for (char c : out) {
      if ((c >= 0 && c < 0x20) || c == 0x7F) {
        absl::StrAppend(&printable, absl::StrFormat("\\x%02X", c));
      } else {
        printable.push_back(c);
      }
    }
    return printable;
  }

 private:
  static std::string DecodeUnicodeEscapes(absl::string_view raw) {
    std::string s;
    for (size_t i = 0; i < raw.size();) {
      if (raw.substr(i, 3) == "\\U+" && i + 7 <= raw.size() && absl::ascii_isxdigit(raw[i + 3]) &&
          absl::ascii_isxdigit(raw[i + 4]) && absl::ascii_isxdigit(raw[i + 5]) &&
          absl::ascii_isxdigit(raw[i + 6])) {
        uint32_t cp = 0;
        std::from_chars(raw.data() + i + 3, raw.data() + i + 7, cp, 16);
        if (cp >= 0xD800 && cp <= 0xDFFF) cp = 0xFFFD;
        AppendUtf8(cp, &s);
        i += 7;
      } else {
        s.push_back(raw[i++]);
      }
    }
    return s;
  }

  // kCp1252 maps bytes 0x80..0x9F of Windows-1252 (0: undefined).
  static constexpr uint16_t kCp1252[32] = {
      0x20AC, 0,      0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
      0x2039, 0x0152, 0,      0x017D, 0,      0,      0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
      0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0,      0x017E, 0x0178};

  bool utf8_ = false;
  bool cp1252_ = true;
};

// Parser reads numbers out of groups, keeping the first error so that entity
// code can read several values and check once.
class Parser {
 public:
  explicit Parser(const Context& ctx) : ctx_(ctx) {}

  double Real(const Group& g) {
    absl::string_view v = g.value;
    if (absl::StartsWith(v, "+")) v.remove_prefix(1);
    double x = 0.0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || ptr != v.data() + v.size() || !std::isfinite(x)) {
      Fail(ValueLine(g), absl::StrCat("group code ", g.code, " expects a number, got \"",
                                      absl::CHexEscape(g.value.substr(0, 40)), "\""));
      return 0.0;
    }
    return x;
  }

  long long Integer(const Group& g) {
    absl::string_view v = g.value;
    if (absl::StartsWith(v, "+")) v.remove_prefix(1);
    long long x = 0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || ptr != v.data() + v.size()) {
      Fail(ValueLine(g), absl::StrCat("group code ", g.code, " expects an integer, got \"",
                                      absl::CHexEscape(g.value.substr(0, 40)), "\""));
      return 0;
    }
    return x;
  }

  void Fail(int line, absl::string_view message) {
    if (status_.ok()) status_ = ctx_.Error(line, message);
  }
  // FailWith records an error that already names its place.
  void FailWith(absl::string_view message) {
    if (status_.ok())
      status_ = absl::InvalidArgumentError(absl::StrCat(ctx_.source, ": ", message));
  }
  const absl::Status& status() const { return status_; }
  const Context& ctx() const { return ctx_; }

 private:
  // ValueLine is where a group's value is: the line after its code (ASCII)
  // or the group's offset (binary).
  int ValueLine(const Group& g) const { return ctx_.binary ? g.line : g.line + 1; }

  const Context& ctx_;
  absl::Status status_;
};

// Entity is one entity's groups after its "0 <TYPE>" group.
struct Entity {
  absl::string_view type;
  int line = 0;
  std::span<const Group> groups;

  const Group* Find(int code) const {
    for (const Group& g : groups) {
      if (g.code == code) return &g;
    }
    return nullptr;
  }
  absl::string_view Value(int code, absl::string_view fallback) const {
    const Group* g = Find(code);
    return g ? g->value : fallback;
  }
};

// Item is an entity with the entities that belong to it: a POLYLINE's
// VERTEXes, an INSERT's ATTRIBs (each without the closing SEQEND).
struct Item {
  size_t index = 0;
  size_t sub_begin = 0, sub_end = 0;
};

// EntityList is the entities of the ENTITIES section or of one block.
struct EntityList {
  std::vector<Entity> entities;
  std::vector<Item> items;
};

// SplitEntities splits a span of groups into entities ("0 <TYPE>" and the
// groups up to the next code 0); `where` names the span for errors.
absl::Status SplitEntities(std::span<const Group> groups, const Context& ctx,
                           absl::string_view where, std::vector<Entity>* out) {
  for (size_t i = 0; i < groups.size();) {
    if (groups[i].code == 999) {  // comment
      ++i;
      continue;
    }
    if (groups[i].code != 0) {
      return ctx.Error(groups[i].line, absl::StrCat("expected an entity (\"0 <TYPE>\") in ", where,
                                                    ", got group ", groups[i].code));
    }
    size_t end = i + 1;
    while (end < groups.size() && groups[end].code != 0) ++end;
    out->push_back({groups[i].value, groups[i].line, groups.subspan(i + 1, end - (i + 1))});
    i = end;
  }
  return absl::OkStatus();
}

// GroupItems attaches VERTEXes to their POLYLINE and ATTRIBs to their
// INSERT, dropping the SEQENDs that close them.
absl::Status GroupItems(const Context& ctx, EntityList* list) {
  const std::vector<Entity>& all = list->entities;
  for (size_t i = 0; i < all.size(); ++i) {
    const Entity& e = all[i];
    if (e.type == "POLYLINE") {
      size_t end = i + 1;
      while (end < all.size() && all[end].type == "VERTEX") ++end;
      if (end == all.size() || all[end].type != "SEQEND") {
        return ctx.Error(e.line, absl::StrCat("POLYLINE has no SEQEND after its ", end - i - 1,
                                              " vertices: the DXF is truncated or malformed"));
      }
      list->items.push_back({i, i + 1, end});
      i = end;
    } else if (e.type == "INSERT" || e.type == "MINSERT") {
      size_t end = i + 1;
      while (end < all.size() && all[end].type == "ATTRIB") ++end;
      list->items.push_back({i, i + 1, end});
      // The SEQEND after the attributes is optional here: some writers
      // leave it out, and nothing else can follow attributes.
      i = (end < all.size() && all[end].type == "SEQEND") ? end : end - 1;
    } else {
      list->items.push_back({i, i + 1, i + 1});
    }
  }
  return absl::OkStatus();
}

// Block is one BLOCK ... ENDBLK definition.
struct Block {
  std::string name;  // printable (decoded)
  int line = 0;
  absl::string_view handle;
  Vec2 base;
  long long flags = 0;
  absl::string_view xref_path;
  EntityList list;
};

// UnitScale returns the factor from $INSUNITS `code` to millimetres and the
// unit's name, or nullopt for units no drawing of a part is in.
std::optional<std::pair<double, const char*>> UnitScale(long long code) {
  switch (code) {
    case 0:
      return {{1.0, "unitless"}};
    case 1:
      return {{25.4, "inches"}};
    case 2:
      return {{304.8, "feet"}};
    case 3:
      return {{1609344.0, "miles"}};
    case 4:
      return {{1.0, "millimetres"}};
    case 5:
      return {{10.0, "centimetres"}};
    case 6:
      return {{1000.0, "metres"}};
    case 7:
      return {{1e6, "kilometres"}};
    case 8:
      return {{25.4e-6, "microinches"}};
    case 9:
      return {{25.4e-3, "mils"}};
    case 10:
      return {{914.4, "yards"}};
    case 11:
      return {{1e-7, "angstroms"}};
    case 12:
      return {{1e-6, "nanometres"}};
    case 13:
      return {{1e-3, "micrometres"}};
    case 14:
      return {{100.0, "decimetres"}};
    case 15:
      return {{1e4, "decametres"}};
    case 16:
      return {{1e5, "hectometres"}};
    case 21:
      return {{1200.0 / 3937.0 * 1000.0, "US survey feet"}};
    case 22:
      return {{1000.0 / 39.37, "US survey inches"}};
    case 23:
      return {{3600.0 / 3937.0 * 1000.0, "US survey yards"}};
    case 24:
      return {{6336000.0 / 3937.0 * 1000.0, "US survey miles"}};
    default:
      return std::nullopt;
  }
}

// MaxStretch returns the largest factor by which the map lengthens a vector
// (its largest singular value).
double MaxStretch(const Affine& m) {
  const double t = m.a * m.a + m.b * m.b + m.c * m.c + m.d * m.d;
  const double det = m.Determinant();
  return std::sqrt(0.5 * (t + std::sqrt(std::max(0.0, t * t - 4.0 * det * det))));
}

// CosSinDegrees returns cos and sin of an angle in degrees, exact at
// multiples of 90 degrees so that axis-aligned rotations keep arcs exact.
std::pair<double, double> CosSinDegrees(double degrees) {
  const double d = std::fmod(degrees, 360.0);
  const double q = d / 90.0;
  if (q == std::round(q)) {
    static constexpr double kCos[4] = {1, 0, -1, 0};
    static constexpr double kSin[4] = {0, 1, 0, -1};
    const int k = ((static_cast<int>(q) % 4) + 4) % 4;
    return {kCos[k], kSin[k]};
  }
  const double r = d * kPi / 180.0;
  return {std::cos(r), std::sin(r)};
}

// Placement says how the entities being read reach the world: the map from
// their coordinates (their block's, or the world's, in file units) to output
// units, the layer entities on layer "0" take (the INSERT's, DXF's
// convention; empty at the top level), and the INSERT chain that placed them
// for messages.
struct Placement {
  Affine to_world;
  std::string layer;
  std::string chain;                 // " of block \"B\", placed by INSERT at line 9 (...)..."
  std::vector<const Block*> blocks;  // outermost first
};

// EntityReader turns entities into pieces, in output units.
class EntityReader {
 public:
  EntityReader(Parser& parser, const DrawingOptions& options, const TextDecoder& decoder,
               const std::map<std::string, Block>& blocks, absl::string_view unit)
      : p_(parser), options_(options), decoder_(decoder), blocks_(blocks), unit_(unit) {}

  // ReadList reads every item of a list (ENTITIES, or a block as placed).
  void ReadList(const EntityList& list, const Placement& pl) {
    for (const Item& item : list.items) {
      if (!p_.status().ok()) return;
      if (++visited_ > kMaxPlacedEntities) {
        p_.FailWith(absl::StrCat("the drawing places more than ", kMaxPlacedEntities,
                                 " entities (through nested INSERT grids", pl.chain,
                                 "); refusing to expand it"));
        return;
      }
      const Entity& e = list.entities[item.index];
      Read(e,
           std::span<const Entity>(list.entities)
               .subspan(item.sub_begin, item.sub_end - item.sub_begin),
           pl);
    }
  }

  std::vector<Piece>& pieces() { return pieces_; }

  void AppendWarnings(std::vector<std::string>* warnings) const {
    if (!ignored_.empty()) {
      warnings->push_back(absl::StrCat("ignored entities (not pocket curves): ", IgnoredList()));
    }
    if (paper_space_ > 0) {
      warnings->push_back(absl::StrCat("ignored ", paper_space_, " paper-space entities"));
    }
    for (const std::string& w : degenerate_) warnings->push_back(w);
    if (degenerate_count_ > static_cast<int>(degenerate_.size())) {
      warnings->push_back(absl::StrCat("... and ",
                                       degenerate_count_ - static_cast<int>(degenerate_.size()),
                                       " more degenerate curves skipped"));
    }
    for (const std::string& w : notes_) warnings->push_back(w);
  }

  // Summary lists what was expanded and skipped, for error messages (which
  // carry no warnings).
  std::string Summary() const {
    std::vector<std::string> parts;
    if (placements_ > 0) {
      parts.push_back(absl::StrCat(placements_, " INSERT placements of ", placed_blocks_.size(),
                                   " blocks expanded"));
    }
    if (!ignored_.empty()) parts.push_back(absl::StrCat(IgnoredList(), " ignored"));
    if (paper_space_ > 0) {
      parts.push_back(absl::StrCat(paper_space_, " paper-space entities ignored"));
    }
    if (filtered_ > 0) {
      parts.push_back(absl::StrCat(filtered_, " entities on other layers (",
                                   absl::StrJoin(other_layers_, ", "),
                                   other_layers_.size() >= 10 ? ", ..." : "", ")"));
    }
    if (degenerate_count_ > 0) {
      parts.push_back(absl::StrCat(degenerate_count_, " degenerate curves skipped"));
    }
    if (parts.empty()) return "";
    return absl::StrCat(" (", absl::StrJoin(parts, "; "), ")");
  }

 private:
  std::string IgnoredList() const {
    std::vector<std::string> parts;
    for (const auto& [type, count] : ignored_) parts.push_back(absl::StrCat(count, " ", type));
    return absl::StrJoin(parts, ", ");
  }

  std::string Layer(const Entity& e) const { return decoder_.Decode(e.Value(8, "0")); }

  // EffectiveLayer is the layer the --layers filter sees: block entities on
  // layer "0" take the layer of the INSERT that placed them.
  std::string EffectiveLayer(const Entity& e, const Placement& pl) const {
    std::string own = Layer(e);
    return (own == "0" && !pl.layer.empty()) ? pl.layer : own;
  }

  // Describe names an entity: "CIRCLE at line 12 (handle 2A, layer HOLES)".
  std::string Describe(const Entity& e) const {
    const Group* handle = e.Find(5);
    return absl::StrCat(decoder_.Decode(e.type), " at ", p_.ctx().At(e.line), " (",
                        handle ? absl::StrCat("handle ", decoder_.Decode(handle->value), ", ") : "",
                        "layer ", Layer(e), ")");
  }
  std::string Source(const Entity& e, const Placement& pl) const {
    return absl::StrCat(Describe(e), pl.chain);
  }
  std::string Point(Vec2 p) const { return absl::StrFormat("(%.10g, %.10g) %s", p.x, p.y, unit_); }

  double RealOr(const Entity& e, int code, double fallback) {
    const Group* g = e.Find(code);
    return g ? p_.Real(*g) : fallback;
  }

  double RequiredReal(const Entity& e, const Placement& pl, int code, absl::string_view what) {
    const Group* g = e.Find(code);
    if (!g) {
      p_.FailWith(absl::StrCat(Source(e, pl), " has no group ", code, " (", what, ")"));
      return 0.0;
    }
    return p_.Real(*g);
  }

  // Read handles one entity (for POLYLINE, with its VERTEX entities; for
  // INSERT, with its ATTRIBs).
  void Read(const Entity& e, std::span<const Entity> sub, const Placement& pl) {
    // Group 67 means paper space only for entities of the ENTITIES section;
    // inside blocks it is meaningless (the *Paper_Space block's entities
    // carry it but are never placed).
    if (pl.blocks.empty()) {
      if (const Group* space = e.Find(67); space && p_.Integer(*space) == 1) {
        ++paper_space_;
        return;
      }
    }
    if (e.type == "INSERT" || e.type == "MINSERT") return ReadInsert(e, pl);
    // Attribute definitions and stray attribute ends are text, not curves.
    if (e.type == "ATTDEF" || e.type == "ATTRIB" || e.type == "SEQEND") return;
    if (!options_.layers.empty()) {
      const std::string layer = EffectiveLayer(e, pl);
      const std::string raw(e.Value(8, "0"));
      bool wanted = false;
      for (const std::string& l : options_.layers) wanted = wanted || l == layer || l == raw;
      if (!wanted) {
        ++filtered_;
        if (other_layers_.size() < 10) other_layers_.insert(layer);
        return;
      }
    }
    if (e.type == "LINE") return ReadLine(e, pl);
    if (e.type == "ARC") return ReadArc(e, pl, false);
    if (e.type == "CIRCLE") return ReadArc(e, pl, true);
    if (e.type == "LWPOLYLINE") return ReadLwPolyline(e, pl);
    if (e.type == "POLYLINE") return ReadPolyline(e, sub, pl);
    if (e.type == "SPLINE") return ReadSpline(e, pl);
    if (e.type == "ELLIPSE") return ReadEllipse(e, pl);
    ++ignored_[decoder_.Decode(e.type)];
  }

  // ExtrusionSign returns +1 or -1 for an entity whose object coordinate
  // system is the XY plane seen from above or below, or nullopt (with the
  // error recorded) otherwise.
  std::optional<int> ExtrusionSign(const Entity& e, const Placement& pl) {
    const double nx = RealOr(e, 210, 0.0);
    const double ny = RealOr(e, 220, 0.0);
    const double nz = RealOr(e, 230, 1.0);
    const double n = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (!(n > 0.0) || std::abs(nx) > 1e-9 * n || std::abs(ny) > 1e-9 * n) {
      p_.FailWith(absl::StrFormat(
          "%s is not in the XY plane (extrusion direction (%g, %g, %g)): only planar drawings in "
          "XY can be pocketed",
          Source(e, pl), nx, ny, nz));
      return std::nullopt;
    }
    return nz > 0.0 ? 1 : -1;
  }

  // OcsToWorld returns the map from the entity's object coordinates (file
  // units) to world coordinates in output units, or nullopt (with the error
  // recorded) when the entity is not in the XY plane.
  std::optional<Affine> OcsToWorld(const Entity& e, const Placement& pl) {
    const std::optional<int> sign = ExtrusionSign(e, pl);
    if (!sign) return std::nullopt;
    // The arbitrary axis algorithm for extrusion (0, 0, -1) gives the object
    // x axis (-1, 0, 0) and y axis (0, 1, 0).
    if (*sign < 0) return internal::Compose(pl.to_world, Affine{-1.0, 0.0, 0.0, 1.0, 0.0, 0.0});
    return pl.to_world;
  }

  void Add(const Entity& e, const Placement& pl, std::vector<v1::Segment> segments) {
    pieces_.push_back(Piece{std::move(segments), Source(e, pl)});
  }

  // Degenerate skips a curve that has no extent, with a warning, or refuses
  // the drawing when strict.
  void Degenerate(const Entity& e, const Placement& pl, absl::string_view why) {
    if (options_.strict) {
      p_.FailWith(absl::StrCat(Source(e, pl), ": ", why,
                               "; refused because strict (without it the curve is skipped)"));
      return;
    }
    ++degenerate_count_;
    if (degenerate_.size() < kMaxListedWarnings) {
      degenerate_.push_back(absl::StrCat("skipped ", Source(e, pl), ": ", why));
    }
  }

  void ReadInsert(const Entity& e, const Placement& pl) {
    const Group* name_group = e.Find(2);
    if (!name_group) {
      p_.FailWith(absl::StrCat(Source(e, pl), " names no block (group 2)"));
      return;
    }
    const std::string name = decoder_.Decode(name_group->value);
    // Block names are case-insensitive in DXF.
    const auto it = blocks_.find(absl::AsciiStrToLower(name_group->value));
    if (it == blocks_.end()) {
      p_.FailWith(absl::StrCat(Source(e, pl), " places block \"", name,
                               "\", which the BLOCKS section does not define",
                               blocks_.empty() ? " (the file has no blocks)" : ""));
      return;
    }
    const Block& block = it->second;
    if ((block.flags & (4 | 8)) != 0) {
      p_.FailWith(absl::StrCat(Source(e, pl), " places block \"", name,
                               "\", an external reference to \"", decoder_.Decode(block.xref_path),
                               "\" whose curves are not in this file (bind the reference first)"));
      return;
    }
    for (const Block* b : pl.blocks) {
      if (b != &block && pl.blocks.size() < kMaxBlockDepth) continue;
      std::vector<std::string> names;
      for (const Block* c : pl.blocks) names.push_back(absl::StrCat("\"", c->name, "\""));
      names.push_back(absl::StrCat("\"", name, "\""));
      p_.FailWith(absl::StrCat(
          Source(e, pl), " places block \"", name, "\"",
          b == &block ? ", which contains itself"
                      : absl::StrCat(" nested deeper than ", kMaxBlockDepth, " blocks"),
          ": block chain ", absl::StrJoin(names, " -> ")));
      return;
    }
    const Vec2 p{RealOr(e, 10, 0.0), RealOr(e, 20, 0.0)};
    const double sx = RealOr(e, 41, 1.0), sy = RealOr(e, 42, 1.0);
    const double rotation = RealOr(e, 50, 0.0);
    const Group* cg = e.Find(70);
    const Group* rg = e.Find(71);
    long long columns = cg ? p_.Integer(*cg) : 1, rows = rg ? p_.Integer(*rg) : 1;
    double dx = RealOr(e, 44, 0.0), dy = RealOr(e, 45, 0.0);
    const std::optional<Affine> ocs = OcsToWorld(e, pl);
    if (!p_.status().ok() || !ocs) return;
    if (columns < 0 || rows < 0) {
      p_.FailWith(absl::StrCat(Source(e, pl), " has ", columns, " columns and ", rows,
                               " rows (groups 70, 71); they must be >= 1"));
      return;
    }
    // 0 is written by some programs for "not an array".
    columns = std::max(columns, 1LL);
    rows = std::max(rows, 1LL);
    // Copies at one place would be coincident loops.
    if (dx == 0.0) columns = 1;
    if (dy == 0.0) rows = 1;
    if (sx == 0.0 || sy == 0.0) {
      return Degenerate(e, pl,
                        absl::StrFormat("scale (%g, %g) flattens block \"%s\"; placed at %s", sx,
                                        sy, name, Point(ocs->Apply(p))));
    }
    ++placements_;
    placed_blocks_.insert(&block);
    const auto [cos, sin] = CosSinDegrees(rotation);
    // Block coordinates q map to the INSERT's object coordinates
    // p + R·(S·(q - base) + (column·dx, row·dy)): the grid is rotated with
    // the block but not scaled (DXF's MINSERT).
    Affine local{cos * sx, sin * sx, -sin * sy, cos * sy, 0.0, 0.0};
    const Vec2 base = local.ApplyLinear(block.base);
    Placement child;
    child.layer = EffectiveLayer(e, pl);
    child.blocks = pl.blocks;
    child.blocks.push_back(&block);
    for (long long r = 0; r < rows && p_.status().ok(); ++r) {
      for (long long c = 0; c < columns && p_.status().ok(); ++c) {
        if (++visited_ > kMaxPlacedEntities) {
          p_.FailWith(absl::StrCat(Source(e, pl), " places more than ", kMaxPlacedEntities,
                                   " copies of block \"", name, "\"; refusing to expand it"));
          return;
        }
        const Vec2 offset{static_cast<double>(c) * dx, static_cast<double>(r) * dy};
        const Vec2 t =
            p + Vec2{cos * offset.x - sin * offset.y, sin * offset.x + cos * offset.y} - base;
        local.e = t.x;
        local.f = t.y;
        child.to_world = internal::Compose(*ocs, local);
        child.chain = absl::StrCat(
            " of block \"", block.name, "\", placed by ", Describe(e),
            rows * columns > 1 ? absl::StrCat(" [column ", c + 1, ", row ", r + 1, "]") : "",
            pl.chain);
        ReadList(block.list, child);
      }
    }
  }

  void ReadLine(const Entity& e, const Placement& pl) {
    const Vec2 a{RequiredReal(e, pl, 10, "start x"), RequiredReal(e, pl, 20, "start y")};
    const Vec2 b{RequiredReal(e, pl, 11, "end x"), RequiredReal(e, pl, 21, "end y")};
    if (!p_.status().ok()) return;
    // LINE is in world (block) coordinates, not an object coordinate system.
    const Vec2 wa = pl.to_world.Apply(a), wb = pl.to_world.Apply(b);
    if (Distance(wa, wb) < options_.tolerance) {
      return Degenerate(
          e, pl,
          absl::StrCat(wa == wb ? "zero length" : "shorter than the tolerance", " at ", Point(wa)));
    }
    Add(e, pl, {internal::MakeLine(wa, wb)});
  }

  void ReadArc(const Entity& e, const Placement& pl, bool full_circle) {
    const Vec2 c{RequiredReal(e, pl, 10, "center x"), RequiredReal(e, pl, 20, "center y")};
    const double r = RequiredReal(e, pl, 40, "radius");
    double start = 0.0, sweep = 2.0 * kPi;
    if (!full_circle) {
      const double a0 = RequiredReal(e, pl, 50, "start angle");
      const double a1 = RequiredReal(e, pl, 51, "end angle");
      // Counter-clockwise from a0 to a1, in degrees; equal angles: a full turn.
      double d = std::fmod(a1 - a0, 360.0);
      if (d <= 0.0) d += 360.0;
      start = a0 * kPi / 180.0;
      sweep = d * kPi / 180.0;
    }
    const std::optional<Affine> map = OcsToWorld(e, pl);
    if (!p_.status().ok() || !map) return;
    const Vec2 wc = map->Apply(c);
    if (r < 0.0) {
      p_.FailWith(
          absl::StrFormat("%s has radius %g at %s; it must be > 0", Source(e, pl), r, Point(wc)));
      return;
    }
    if (r == 0.0) return Degenerate(e, pl, absl::StrCat("radius 0 at ", Point(wc)));
    if (r * MaxStretch(*map) * sweep < options_.tolerance) {
      return Degenerate(e, pl, absl::StrCat("shorter than the tolerance at ", Point(wc)));
    }
    Add(e, pl, internal::Transformed(internal::MakeArc(c, r, start, sweep), *map));
  }

  // AddPolyline adds a polyline from vertices (object coordinates, file
  // units) with per-vertex bulges (bulges[i]: the piece from vertex i to
  // i + 1), closing it when `closed`.
  void AddPolyline(const Entity& e, const Placement& pl, std::vector<Vec2> points,
                   std::vector<double> bulges, bool closed, const Affine& map) {
    if (closed && !points.empty()) {
      points.push_back(points.front());
      bulges.push_back(0.0);
    }
    // Lengths compare with the tolerance in output units.
    std::vector<Vec2> world(points.size());
    for (size_t i = 0; i < points.size(); ++i) world[i] = map.Apply(points[i]);
    // Drop pieces shorter than the tolerance (repeated vertices): the piece
    // after a dropped vertex starts at the kept one, with its own bulge.
    std::vector<size_t> kept;
    std::vector<double> kept_bulges;
    int dropped = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!kept.empty() && Distance(world[kept.back()], world[i]) < options_.tolerance) {
        if (i + 1 < points.size()) kept_bulges.back() = bulges[i];
        // The closing vertex is the first one again: keep it exact.
        if (i + 1 == points.size()) kept.back() = i;
        ++dropped;
        continue;
      }
      kept.push_back(i);
      kept_bulges.push_back(i < bulges.size() ? bulges[i] : 0.0);
    }
    if (dropped > 0 && !(closed && dropped == 1 && kept.size() >= 3)) {
      notes_.push_back(absl::StrCat(Source(e, pl), ": dropped ", dropped,
                                    " piece(s) shorter than the tolerance"));
    }
    if (kept.size() < 2) {
      return Degenerate(e, pl,
                        absl::StrCat("fewer than two distinct vertices, at ",
                                     Point(world.empty() ? map.Apply({0, 0}) : world.front())));
    }
    bool any_bulge = false;
    for (size_t i = 0; i + 1 < kept.size(); ++i) any_bulge = any_bulge || kept_bulges[i] != 0.0;
    const bool similar = map.IsSimilarity();
    v1::Segment segment;
    v1::Polyline* polyline = segment.mutable_polyline();
    // A straight polyline maps exactly through its vertices; bulges stay
    // arcs only under a similarity (a mirror reverses them).
    for (size_t i : kept) {
      internal::SetPoint(similar || !any_bulge ? world[i] : points[i], polyline->add_points());
    }
    if (any_bulge) {
      const double flip = similar && map.Determinant() < 0.0 ? -1.0 : 1.0;
      for (size_t i = 0; i + 1 < kept.size(); ++i) polyline->add_bulges(flip * kept_bulges[i]);
    }
    if (!similar && any_bulge) return Add(e, pl, internal::Transformed(segment, map));
    Add(e, pl, {std::move(segment)});
  }

  void ReadLwPolyline(const Entity& e, const Placement& pl) {
    std::vector<Vec2> points;
    std::vector<double> bulges;
    long long flags = 0;
    // Vertex groups come in order: 10 starts a vertex, 20 and 42 belong to
    // the latest one.
    for (const Group& g : e.groups) {
      if (g.code == 70) flags = p_.Integer(g);
      if (g.code == 10) {
        points.push_back({p_.Real(g), 0.0});
        bulges.push_back(0.0);
      } else if ((g.code == 20 || g.code == 42) && points.empty()) {
        p_.FailWith(absl::StrCat(Source(e, pl), ": group ", g.code, " at ", p_.ctx().At(g.line),
                                 " before the first vertex (10)"));
      } else if (g.code == 20) {
        points.back().y = p_.Real(g);
      } else if (g.code == 42) {
        bulges.back() = p_.Real(g);
      }
    }
    if (const Group* count = e.Find(90); count && p_.status().ok()) {
      const long long n = p_.Integer(*count);
      if (n != static_cast<long long>(points.size())) {
        p_.FailWith(absl::StrCat(Source(e, pl), " declares ", n, " vertices (group 90) but has ",
                                 points.size(), ": truncated or malformed"));
      }
    }
    const std::optional<Affine> map = OcsToWorld(e, pl);
    if (!p_.status().ok() || !map) return;
    AddPolyline(e, pl, std::move(points), std::move(bulges), (flags & 1) != 0, *map);
  }

  void ReadPolyline(const Entity& e, std::span<const Entity> vertices, const Placement& pl) {
    const Group* f = e.Find(70);
    const long long flags = f ? p_.Integer(*f) : 0;
    if ((flags & (16 | 64)) != 0) {
      ++ignored_[flags & 64 ? "POLYLINE (polyface mesh)" : "POLYLINE (3D mesh)"];
      return;
    }
    const bool three_d = (flags & 8) != 0;
    std::vector<Vec2> points;
    std::vector<double> bulges;
    for (const Entity& v : vertices) {
      const Group* vf = v.Find(70);
      const long long vflags = vf ? p_.Integer(*vf) : 0;
      // Spline frame control points are not on the curve; the fitted
      // vertices (flag 8) are.
      if ((vflags & 16) != 0) continue;
      points.push_back({RequiredReal(v, pl, 10, "x"), RequiredReal(v, pl, 20, "y")});
      bulges.push_back(three_d ? 0.0 : RealOr(v, 42, 0.0));
    }
    // A 3D polyline's vertices are world (block) coordinates.
    std::optional<Affine> map = pl.to_world;
    if (!three_d) map = OcsToWorld(e, pl);
    if (!p_.status().ok() || !map) return;
    AddPolyline(e, pl, std::move(points), std::move(bulges), (flags & 1) != 0, *map);
  }

  void ReadSpline(const Entity& e, const Placement& pl) {
    const Group* dg = e.Find(71);
    const long long degree = dg ? p_.Integer(*dg) : 3;
    std::vector<double> knots, weights;
    std::vector<Vec2> control;
    int fit_points = 0;
    for (const Group& g : e.groups) {
      if (g.code == 40) knots.push_back(p_.Real(g));
      if (g.code == 41) weights.push_back(p_.Real(g));
      if (g.code == 10) control.push_back({p_.Real(g), 0.0});
      if (g.code == 20 && !control.empty()) control.back().y = p_.Real(g);
      if (g.code == 11) ++fit_points;
    }
    if (!p_.status().ok()) return;
    const std::string name = Source(e, pl);
    const long long n = static_cast<long long>(control.size());
    if (n == 0) {
      p_.FailWith(absl::StrCat(name, " has ", fit_points,
                               " fit points but no control points; only splines with control "
                               "points are read (re-save the spline with its control points)"));
      return;
    }
    if (const Group* g = e.Find(73); g && p_.Integer(*g) != n) {
      p_.FailWith(absl::StrCat(name, " declares ", p_.Integer(*g),
                               " control points (group 73) but has ", n));
      return;
    }
    if (const Group* g = e.Find(72); g && p_.Integer(*g) != static_cast<long long>(knots.size())) {
      p_.FailWith(absl::StrCat(name, " declares ", p_.Integer(*g), " knots (group 72) but has ",
                               knots.size()));
      return;
    }
    if (degree < 1 || degree > 10) {
      p_.FailWith(absl::StrCat(name, " has degree ", degree, "; 1..10 are read"));
      return;
    }
    if (n < degree + 1 || static_cast<long long>(knots.size()) != n + degree + 1) {
      p_.FailWith(absl::StrCat(name, " has ", n, " control points and ", knots.size(),
                               " knots; degree ", degree, " needs at least ", degree + 1,
                               " control points and control points + ", degree + 1, " knots"));
      return;
    }
    if (!weights.empty() && static_cast<long long>(weights.size()) != n) {
      p_.FailWith(
          absl::StrCat(name, " has ", weights.size(), " weights for ", n, " control points"));
      return;
    }
    bool all_one = true;
    for (double w : weights) all_one = all_one && w == 1.0;
    v1::Segment segment;
    v1::Nurbs* nurbs = segment.mutable_nurbs();
    nurbs->set_degree(static_cast<uint32_t>(degree));
    for (double k : knots) nurbs->add_knots(k);
    // Control points are world (block) coordinates; a NURBS maps exactly
    // through them.
    for (Vec2 q : control) internal::SetPoint(pl.to_world.Apply(q), nurbs->add_control_points());
    if (!all_one) {
      for (double w : weights) nurbs->add_weights(w);
    }
    if (!internal::IsWellFormed(*nurbs)) {
      p_.FailWith(absl::StrCat(name,
                               ": knots must not decrease and must span a non-empty domain, "
                               "weights must be > 0"));
      return;
    }
    Add(e, pl, {std::move(segment)});
  }

  void ReadEllipse(const Entity& e, const Placement& pl) {
    const Vec2 c{RequiredReal(e, pl, 10, "center x"), RequiredReal(e, pl, 20, "center y")};
    const Vec2 major{RequiredReal(e, pl, 11, "major axis x"),
                     RequiredReal(e, pl, 21, "major axis y")};
    const double ratio = RequiredReal(e, pl, 40, "minor/major ratio");
    const double t0 = RealOr(e, 41, 0.0);
    const double t1 = RealOr(e, 42, 2.0 * kPi);
    const std::optional<int> sign = ExtrusionSign(e, pl);
    if (!p_.status().ok() || !sign) return;
    const Vec2 wc = pl.to_world.Apply(c);
    if (ratio < 0.0) {
      p_.FailWith(absl::StrFormat("%s has minor/major ratio %g at %s; it must be > 0",
                                  Source(e, pl), ratio, Point(wc)));
      return;
    }
    if (ratio == 0.0 || !(Norm(major) > 0.0)) {
      return Degenerate(e, pl, absl::StrCat("an ellipse with no area at ", Point(wc)));
    }
    // Center and major axis are world (block) coordinates. Parameter t runs
    // counter-clockwise about the extrusion direction: the minor axis is
    // ratio · (N × major). A ratio > 1 (written by some programs) makes the
    // "minor" axis the longer one; u and v are conjugate semi-diameters for
    // EllipticalArc, so the curve is the same ellipse with its axes swapped.
    const Vec2 minor = ratio * (*sign > 0 ? LeftNormal(major) : -LeftNormal(major));
    double sweep = std::fmod(t1 - t0, 2.0 * kPi);
    if (sweep <= 1e-12) sweep += 2.0 * kPi;
    const Affine& m = pl.to_world;
    internal::EllipticalArc arc{wc, m.ApplyLinear(major), m.ApplyLinear(minor), t0, sweep};
    if (Norm(arc.u) * sweep < options_.tolerance && Norm(arc.v) * sweep < options_.tolerance) {
      return Degenerate(e, pl, absl::StrCat("shorter than the tolerance at ", Point(wc)));
    }
    Add(e, pl, {internal::ToSegment(arc)});
  }

  Parser& p_;
  const DrawingOptions& options_;
  const TextDecoder& decoder_;
  const std::map<std::string, Block>& blocks_;
  absl::string_view unit_;
  std::vector<Piece> pieces_;
  std::map<std::string, int> ignored_;
  int paper_space_ = 0;
  int filtered_ = 0;
  std::set<std::string> other_layers_;
  std::vector<std::string> degenerate_;
  int degenerate_count_ = 0;
  std::vector<std::string> notes_;
  long long visited_ = 0;
  long long placements_ = 0;
  std::set<const Block*> placed_blocks_;
};

// Section is the groups between "0 SECTION / 2 <name>" and "0 ENDSEC".
struct Section {
  absl::string_view name;
  int line = 0;
  std::span<const Group> groups;
};

// ReadBlocks reads the BLOCK ... ENDBLK definitions of a BLOCKS section into
// `blocks`, keyed by lower-case name (DXF block names are case-insensitive).
absl::Status ReadBlocks(const Section& s, const Context& ctx, const TextDecoder& decoder,
                        std::map<std::string, Block>* blocks, std::vector<std::string>* warnings) {
  std::vector<Entity> all;
  if (absl::Status st = SplitEntities(s.groups, ctx, "BLOCKS", &all); !st.ok()) return st;
  for (size_t i = 0; i < all.size();) {
    const Entity& begin = all[i];
    if (begin.type != "BLOCK") {
      return ctx.Error(begin.line,
                       absl::StrCat("expected \"0 BLOCK\" in the BLOCKS section, got \"0 ",
                                    absl::CHexEscape(begin.type.substr(0, 40)), "\""));
    }
    size_t end = i + 1;
    while (end < all.size() && all[end].type != "ENDBLK" && all[end].type != "BLOCK") ++end;
    const absl::string_view raw_name = begin.Value(2, begin.Value(3, ""));
    const std::string name = decoder.Decode(raw_name);
    if (end == all.size() || all[end].type != "ENDBLK") {
      return ctx.Error(begin.line, absl::StrCat("BLOCK \"", name, "\" has no ENDBLK",
                                                end == all.size() ? ": the DXF is truncated" : ""));
    }
    if (raw_name.empty()) return ctx.Error(begin.line, "BLOCK without a name (group 2)");
    Block block;
    block.name = name;
    block.line = begin.line;
    block.handle = begin.Value(5, "");
    block.xref_path = begin.Value(1, "");
    Parser parser(ctx);
    for (const Group& g : begin.groups) {
      if (g.code == 10) block.base.x = parser.Real(g);
      if (g.code == 20) block.base.y = parser.Real(g);
      if (g.code == 70) block.flags = parser.Integer(g);
    }
    if (!parser.status().ok()) return parser.status();
    block.list.entities.assign(all.begin() + i + 1, all.begin() + end);
    if (absl::Status st = GroupItems(ctx, &block.list); !st.ok()) return st;
    const std::string key = absl::AsciiStrToLower(raw_name);
    if (blocks->contains(key)) {
      warnings->push_back(absl::StrCat("BLOCK \"", name, "\" at ", ctx.At(begin.line),
                                       " is defined twice; the first definition, at ",
                                       ctx.At(blocks->at(key).line), ", is used"));
    } else {
      blocks->emplace(key, std::move(block));
    }
    i = end + 1;
  }
  return absl::OkStatus();
}

// HeaderValue returns the value group of header variable `name` with `code`
// (for example $INSUNITS, 70), or nullptr.
const Group* HeaderValue(std::span<const Group> header, absl::string_view name, int code) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i].code != 9 || header[i].value != name) continue;
    for (size_t j = i + 1; j < header.size() && header[j].code != 9; ++j) {
      if (header[j].code == code) return &header[j];
    }
  }
  return nullptr;
}

}  // namespace

absl::StatusOr<ImportedDrawing> ParseDxf(absl::string_view text, const DrawingOptions& options,
                                         absl::string_view source) {
  if (!(options.tolerance > 0.0)) {
    return absl::InvalidArgumentError("the joining tolerance must be > 0");
  }
  Context ctx{source};
  GroupFile file;
  if (absl::Status st = ReadGroups(text, &ctx, &file); !st.ok()) return st;
  const std::vector<Group>& groups = file.groups;
  const int last_line = groups.empty() ? 0 : groups.back().line + (ctx.binary ? 0 : 1);
  ImportedDrawing drawing;

  // The file: sections until "0 EOF" (optional when the last section ended).
  std::vector<Section> sections;
  std::vector<std::span<const Group>> header;
  for (size_t i = 0; i < groups.size();) {
    const Group& g = groups[i];
    if (g.code == 999) {  // comment
      ++i;
      continue;
    }
    if (g.code == 0 && g.value == "EOF") break;
    if (g.code != 0 || g.value != "SECTION") {
      // A stray "0 ENDSEC" inside HEADER (written by dxflib-based programs)
      // ends the section early: the header variables after it are read as
      // HEADER up to the next section.
      if (!sections.empty() && sections.back().name == "HEADER") {
        size_t end = i;
        while (end < groups.size() && !(groups[end].code == 0 && (groups[end].value == "SECTION" ||
                                                                  groups[end].value == "EOF"))) {
          ++end;
        }
        header.push_back(std::span<const Group>(groups).subspan(i, end - i));
        drawing.warnings.push_back(
            absl::StrCat(ctx.At(g.line),
                         ": groups after the HEADER section's ENDSEC (a stray ENDSEC inside "
                         "HEADER); read as HEADER up to ",
                         end < groups.size() ? ctx.At(groups[end].line) : "the end of the file"));
        i = end;
        continue;
      }
      return ctx.Error(g.line, absl::StrCat("expected \"0 SECTION\" or \"0 EOF\", got \"", g.code,
                                            " ", absl::CHexEscape(g.value.substr(0, 40)), "\""));
    }
    if (i + 1 >= groups.size() || groups[i + 1].code != 2) {
      return ctx.Error(g.line, "SECTION without a name (group 2): the DXF is truncated?");
    }
    size_t end = i + 2;
    while (end < groups.size() && !(groups[end].code == 0 && groups[end].value == "ENDSEC")) ++end;
    if (end == groups.size()) {
      return ctx.Error(last_line, absl::StrCat("the file ends inside the ", groups[i + 1].value,
                                               " section that starts at ", ctx.At(g.line),
                                               " (no ENDSEC): the DXF is truncated"));
    }
    sections.push_back({groups[i + 1].value, g.line,
                        std::span<const Group>(groups).subspan(i + 2, end - (i + 2))});
    if (sections.back().name == "HEADER") header.push_back(sections.back().groups);
    i = end + 1;
  }

  Parser parser(ctx);
  // Header variables: units and text encoding.
  long long insunits = -1;
  absl::string_view acadver, codepage;
  for (std::span<const Group> h : header) {
    if (const Group* g = HeaderValue(h, "$INSUNITS", 70)) insunits = parser.Integer(*g);
    if (const Group* g = HeaderValue(h, "$ACADVER", 1)) acadver = g->value;
    if (const Group* g = HeaderValue(h, "$DWGCODEPAGE", 3)) codepage = g->value;
  }
  if (!parser.status().ok()) return parser.status();
  TextDecoder decoder;
  decoder.Configure(acadver, codepage);
  double scale = 1.0;
  if (insunits < 0) {
    drawing.source_unit = "no $INSUNITS: taken as millimetres";
  } else {
    const auto unit = UnitScale(insunits);
    if (!unit) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, ": $INSUNITS ", insunits, " is not a unit this reader knows"));
    }
    scale = unit->first;
    if (insunits == 1 && options.keep_inches) {
      scale = 1.0;
      drawing.unit = LengthUnit::kInch;
      drawing.source_unit = "$INSUNITS 1 (inches), kept in inches";
    } else if (insunits == 0) {
      drawing.source_unit = "$INSUNITS 0 (unitless): taken as millimetres";
    } else if (insunits == 4) {
      drawing.source_unit = "$INSUNITS 4 (millimetres)";
    } else {
      drawing.source_unit = absl::StrCat("$INSUNITS ", insunits, " (", unit->second,
                                         "), converted to millimetres (x", scale, ")");
    }
  }
  drawing.scale = scale;

  std::map<std::string, Block> blocks;
  for (const Section& s : sections) {
    if (s.name != "BLOCKS") continue;
    if (absl::Status st = ReadBlocks(s, ctx, decoder, &blocks, &drawing.warnings); !st.ok()) {
      return st;
    }
  }

  // Entities (every ENTITIES section, in order: a file has one).
  std::vector<EntityList> lists;
  for (const Section& s : sections) {
    if (s.name != "ENTITIES") continue;
    EntityList& list = lists.emplace_back();
    if (absl::Status st = SplitEntities(s.groups, ctx, "ENTITIES", &list.entities); !st.ok()) {
      return st;
    }
    if (absl::Status st = GroupItems(ctx, &list); !st.ok()) return st;
  }
  if (lists.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no ENTITIES section"));
  }
  EntityReader reader(parser, options, decoder, blocks, LengthUnitName(drawing.unit));
  Placement top;
  top.to_world = internal::Scaling(scale);
  for (const EntityList& list : lists) reader.ReadList(list, top);
  if (!parser.status().ok()) return parser.status();
  reader.AppendWarnings(&drawing.warnings);
  if (reader.pieces().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": no curves (LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE, SPLINE, ELLIPSE) in ",
        options.layers.empty() ? "the ENTITIES section or the blocks it places"
                               : absl::StrCat("layers ", absl::StrJoin(options.layers, ", ")),
        reader.Summary()));
  }
  internal::AssemblyOptions assembly;
  assembly.tolerance = options.tolerance;
  assembly.strict = options.strict;
  absl::StatusOr<internal::AssembledDrawing> assembled =
      internal::AssemblePockets(reader.pieces(), assembly);
  if (!assembled.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", absl::IsNotFound(assembled.status()) ? "no closed loop: " : "",
                     assembled.status().message(), reader.Summary()));
  }
  drawing.pockets = std::move(assembled->pockets);
  drawing.segment_sources = std::move(assembled->segment_sources);
  for (std::string& w : assembled->warnings) drawing.warnings.push_back(std::move(w));
  if (drawing.pockets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no closed loop", reader.Summary()));
  }
  return drawing;
}

absl::StatusOr<ImportedDrawing> ReadDxfFile(const std::string& path,
                                            const DrawingOptions& options) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseDxf(*text, options, path);
}

}  // namespace pocketing::client
