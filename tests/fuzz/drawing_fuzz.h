// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// drawing_fuzz.h: what dxf_fuzzer.cc and svg_fuzzer.cc share. An input is one
// options byte and the drawing's text:
//   bits 0-1  DrawingOptions::tolerance: 1e-3, 1e-2, 0.5 or 1e-6
//   bit 2     strict
//   bit 3     keep_inches
//   bit 4     layers = {"0"} (DXF: only layer 0; SVG ignores it)
// Inputs beyond kMaxDrawingBytes are ignored (a drawing's cost grows with its
// size; the bound keeps every input to well under a second under ASan).
//
// Besides the sanitizers' findings, RunDrawingReader stops the process (a
// "crash" libFuzzer saves) on results that only a bug gives:
//  - an error that is not INVALID_ARGUMENT (client/dxf_input.h and
//    client/svg_input.h promise INVALID_ARGUMENT for every bad drawing);
//  - a success without a pocket, with a loop without segments, with a
//    non-finite number anywhere in a pocket or a non-positive scale;
//  - segment_sources (when given) not shaped like the pockets' loops and
//    segments (client/drawing.h).

#ifndef POCKETING_TESTS_FUZZ_DRAWING_FUZZ_H_
#define POCKETING_TESTS_FUZZ_DRAWING_FUZZ_H_

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/drawing.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/message.h"

namespace pocketing::fuzz {

// kMaxDrawingBytes bounds one input (the drawing's text and the options byte).
constexpr size_t kMaxDrawingBytes = 1 << 16;

[[noreturn]] inline void DrawingFail(const char* reader, const std::string& what) {
  std::fprintf(stderr, "%s fuzzer: %s\n", reader, what.c_str());
  std::abort();
}

// AllFinite is true when every double and float field of `m`, at any depth,
// is finite.
inline bool AllFinite(const google::protobuf::Message& m) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Reflection* r = m.GetReflection();
  const google::protobuf::Descriptor* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) {
      const int n = r->FieldSize(m, f);
      for (int k = 0; k < n; ++k) {
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE &&
            !std::isfinite(r->GetRepeatedDouble(m, f, k))) {
          return false;
        }
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_FLOAT &&
            !std::isfinite(r->GetRepeatedFloat(m, f, k))) {
          return false;
        }
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE &&
            !AllFinite(r->GetRepeatedMessage(m, f, k))) {
          return false;
        }
      }
      continue;
    }
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (r->HasField(m, f) && !AllFinite(r->GetMessage(m, f))) return false;
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
      if (!std::isfinite(r->GetDouble(m, f))) return false;
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_FLOAT) {
      if (!std::isfinite(r->GetFloat(m, f))) return false;
    }
  }
  return true;
}

// RunDrawingReader decodes the options byte, runs `parse` on the rest and
// checks the result (see the file comment).
template <typename Parse>
int RunDrawingReader(const char* reader, const uint8_t* data, size_t size, Parse parse) {
  if (size == 0 || size > kMaxDrawingBytes) return 0;
  static constexpr double kTolerances[] = {1e-3, 1e-2, 0.5, 1e-6};
  client::DrawingOptions options;
  options.tolerance = kTolerances[data[0] & 3];
  options.strict = (data[0] & 4) != 0;
  options.keep_inches = (data[0] & 8) != 0;
  if (data[0] & 16) options.layers = {"0"};
  const absl::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  const absl::StatusOr<client::ImportedDrawing> drawing = parse(text, options);
  if (!drawing.ok()) {
    if (drawing.status().code() != absl::StatusCode::kInvalidArgument) {
      DrawingFail(reader, "an error that is not INVALID_ARGUMENT: " + drawing.status().ToString());
    }
    return 0;
  }
  if (drawing->pockets.empty()) DrawingFail(reader, "a success without a pocket");
  if (!(drawing->scale > 0.0) || !std::isfinite(drawing->scale)) {
    DrawingFail(reader, "a scale that is not positive and finite");
  }
  for (const v1::Pocket& pocket : drawing->pockets) {
    if (pocket.boundary().segments_size() == 0) DrawingFail(reader, "an empty boundary");
    for (const v1::Loop& island : pocket.islands()) {
      if (island.segments_size() == 0) DrawingFail(reader, "an empty island");
    }
    if (!AllFinite(pocket)) DrawingFail(reader, "a pocket with a non-finite number");
  }
  const auto& sources = drawing->segment_sources;
  if (!sources.empty()) {
    if (sources.size() != drawing->pockets.size()) {
      DrawingFail(reader, "segment_sources not one per pocket");
    }
    for (size_t k = 0; k < sources.size(); ++k) {
      const v1::Pocket& pocket = drawing->pockets[k];
      if (sources[k].size() != static_cast<size_t>(1 + pocket.islands_size())) {
        DrawingFail(reader, "segment_sources not one per loop");
      }
      for (size_t j = 0; j < sources[k].size(); ++j) {
        const v1::Loop& loop = j == 0 ? pocket.boundary() : pocket.islands(static_cast<int>(j - 1));
        if (sources[k][j].size() != static_cast<size_t>(loop.segments_size())) {
          DrawingFail(reader, "segment_sources not one per segment");
        }
      }
    }
  }
  return 0;
}

}  // namespace pocketing::fuzz

#endif  // POCKETING_TESTS_FUZZ_DRAWING_FUZZ_H_
