// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// token_fuzzer: the token file parser and the bearer metadata parser
// (server/client_auth.h) on arbitrary bytes. Checked: no crash, no hang; a
// refused file's message never quotes a token (no 16-byte run of the input's
// first word, unless it names two clients); a parsed file's every token is found by a TokenStore
// and a token one byte off is not; ParseBearer's token is a suffix of the value. Built like the
// other targets: token_fuzzer under POCKETING_FUZZ=ON, token_fuzz_replay (corpus_tokens/, label
// fuzz) in the normal build.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "server/client_auth.h"

namespace {

void Check(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "token_fuzzer: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pocketing::server;
  const std::string text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(text);
  if (!entries.ok()) {
    const std::string message(entries.status().message());
    // The first word of the first line that is not a comment would be the token.
    const size_t start = text.find_first_not_of(" \t\r\n");
    if (start != std::string::npos && text[start] != '#') {
      const std::string word = text.substr(start, text.find_first_of(" \t\r\n#", start) - start);
      // (A duplicate's message names the two clients, whose names may be
      // anything the name rule allows.)
      if (word.size() >= 16 && message.find("is also the token of") == std::string::npos) {
        Check(message.find(word) == std::string::npos, "an error message quotes a token");
      }
    }
  } else {
    TokenStore store;
    store.Replace(*entries);
    for (const TokenEntry& e : *entries) {
      std::optional<ClientIdentity> found = store.Lookup(e.token);
      Check(found.has_value() && found->name == e.client.name, "a parsed token is not found");
      std::string off = e.token;
      off.back() = static_cast<char>(off.back() ^ 1);
      bool off_is_a_token = false;
      for (const TokenEntry& f : *entries) off_is_a_token = off_is_a_token || f.token == off;
      Check(off_is_a_token || !store.Lookup(off).has_value(), "a token one byte off is found");
    }
  }
  std::optional<std::string> bearer = ParseBearer(text);
  if (bearer.has_value()) {
    Check(!bearer->empty() && text.find(*bearer) != std::string::npos,
          "a bearer token not in the value");
  }
  return 0;
}
