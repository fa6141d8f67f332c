// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// write_seed_corpus: writes request_fuzzer's seed corpus (tests/fuzz/corpus/,
// committed) from the bad-input table (tests/reliability/bad_input_cases.h),
// the bundled JSON examples and a valid request per scheme. Each request is
// written in both encodings the fuzzer reads: "bin-NAME" is byte 0 then the
// binary protobuf, "json-NAME" is byte 1 then the proto3 JSON. Cases larger
// than kMaxSeedBytes (the 10^6-segment and 100 MiB requests) are left out:
// the fuzzer's job is small inputs, and the bad-input suite sends the big
// ones. Usage: write_seed_corpus OUT_DIR EXAMPLE.json...

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

#include "google/protobuf/util/json_util.h"
#include "pocketing/v1/pocketing.pb.h"
#include "tests/reliability/bad_input_cases.h"

namespace {

namespace fs = std::filesystem;
using pocketing::v1::GenerateToolpathRequest;

// kMaxSeedBytes bounds a seed's size (libFuzzer's -max_len default is 4096
// for inputs it makes; seeds may be longer).
constexpr size_t kMaxSeedBytes = 64 * 1024;

bool WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(out);
}

// WriteBoth writes a request's binary and JSON seeds; false on a write error.
bool WriteBoth(const fs::path& dir, const std::string& name, const GenerateToolpathRequest& r) {
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(r, &json).ok()) return false;
  return WriteFile(dir / ("bin-" + name), std::string(1, '\0') + r.SerializeAsString()) &&
         WriteFile(dir / ("json-" + name), std::string(1, '\1') + json);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR EXAMPLE.json...\n", argv[0]);
    return 2;
  }
  const fs::path dir(argv[1]);
  fs::create_directories(dir);
  int written = 0;
  bool ok = true;

  for (const auto& c : pocketing::server::testing::BadInputCases()) {
    const std::string bytes = c.bytes();
    if (bytes.size() > kMaxSeedBytes) continue;
    GenerateToolpathRequest r;
    if (r.ParseFromString(bytes)) {
      ok = ok && WriteBoth(dir, "case-" + c.name, r);
      written += 2;
    } else {  // bytes that are no message: the binary seed alone
      ok = ok && WriteFile(dir / ("bin-case-" + c.name), std::string(1, '\0') + bytes);
      ++written;
    }
  }

  for (int i = 2; i < argc; ++i) {
    const fs::path path(argv[i]);
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    GenerateToolpathRequest r;
    if (!in || !google::protobuf::util::JsonStringToMessage(text, &r).ok()) {
      std::fprintf(stderr, "%s: not a request in the proto3 JSON mapping\n", argv[i]);
      return 1;
    }
    const std::string stem = path.stem().string();
    // The file as written (its formatting is JSON the fuzzer can mutate).
    ok = ok && WriteFile(dir / ("json-example-" + stem), std::string(1, '\1') + text);
    ok = ok &&
         WriteFile(dir / ("bin-example-" + stem), std::string(1, '\0') + r.SerializeAsString());
    // The same pocket on a grid the server chooses within the fuzzer's limit.
    r.clear_grid_resolution();
    ok = ok && WriteBoth(dir, "example-" + stem + "-auto-grid", r);
    written += 4;
  }

  for (const auto& [scheme, name] :
       {std::pair{pocketing::v1::SCHEME_AXIS, "axis"},
        std::pair{pocketing::v1::SCHEME_MULTI_STENCIL, "multi-stencil"},
        std::pair{pocketing::v1::SCHEME_EXACT, "exact"}}) {
    GenerateToolpathRequest r = pocketing::server::testing::ValidBaseRequest();
    r.set_scheme(scheme);
    ok = ok && WriteBoth(dir, std::string("valid-base-") + name, r);
    written += 2;
  }

  if (!ok) {
    std::fprintf(stderr, "cannot write into %s\n", dir.c_str());
    return 1;
  }
  std::printf("wrote %d seeds into %s\n", written, dir.c_str());
  return 0;
}
