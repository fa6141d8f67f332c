// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// dxf_fuzzer: bytes -> ParseDxf (client/dxf_input.h), the reader every
// `pocket generate --input x.dxf` runs. The first byte picks the drawing
// options, the rest is the file's text; what counts as a bug is in
// drawing_fuzz.h. Built with libFuzzer under POCKETING_FUZZ and with
// replay_main.cc in the normal build (dxf_fuzz_replay), where every file of
// tests/fuzz/regressions_dxf/ is replayed as a ctest.

#include <cstddef>
#include <cstdint>

#include "client/dxf_input.h"
#include "tests/fuzz/drawing_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return pocketing::fuzz::RunDrawingReader(
      "dxf", data, size,
      [](absl::string_view text, const pocketing::client::DrawingOptions& options) {
        return pocketing::client::ParseDxf(text, options, "fuzz.dxf");
      });
}
