// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// bad_input_cases.h: THE table of hostile GenerateToolpath requests (issue 8)
// and what pocketd must answer each one. bad_input_test.cc sends every case
// to one in-process server with the shipped limits and then checks that the
// server still answers a good job; write_seed_corpus.cc writes the small
// cases as the fuzzer's seeds.
//
// The rules already covered one per case by tests/server/pocketing_service_test
// (ValidationCases) are not repeated here; this table adds the variants and
// the sizes that only a hostile client sends.

#ifndef POCKETING_TESTS_RELIABILITY_BAD_INPUT_CASES_H_
#define POCKETING_TESTS_RELIABILITY_BAD_INPUT_CASES_H_

#include <functional>
#include <string>
#include <vector>

#include "grpcpp/support/status.h"
#include "pocketing/v1/pocketing.pb.h"

namespace pocketing::server::testing {

// BadInputCase is one request and the answer it must get.
struct BadInputCase {
  std::string name;
  // bytes returns the request exactly as sent on the wire: a serialized
  // GenerateToolpathRequest, or bytes that do not parse as one.
  std::function<std::string()> bytes;
  // code is the status the call must end with.
  grpc::StatusCode code = grpc::StatusCode::OK;
  // detail, by code:
  //  INVALID_ARGUMENT: a field path that a google.rpc.BadRequest violation
  //    must name ("" for bytes that do not parse: no details then);
  //  RESOURCE_EXHAUSTED: the google.rpc.ErrorInfo reason ("" for gRPC's own
  //    message size limit, which sends no details);
  //  OK: a substring one of the summary's warnings must contain ("": none
  //    required).
  std::string detail;
  // levels is the level count an OK case must stream (-1: at least one).
  int levels = -1;
};

// AuthCase is one GenerateToolpath call (the valid base request) to a
// server with --auth-tokens holding AuthTokenFile(), and the answer it must
// get.
struct AuthCase {
  std::string name;
  // authorization: the values of the call's `authorization` metadata, in
  // order (empty: none sent).
  std::vector<std::string> authorization;
  // over_limit: sent while kAuthLimitedToken's client has its limit's worth
  // of jobs in the server (the test holds them).
  bool over_limit = false;
  grpc::StatusCode code = grpc::StatusCode::OK;
  // detail: UNAUTHENTICATED: a substring of the message (which must not
  // hold any token of the file); RESOURCE_EXHAUSTED: the ErrorInfo reason.
  std::string detail;
};

// kAuthToken is the token of client "frontend" (no limits) and
// kAuthLimitedToken that of "limited" (max_running=1 max_queued=0).
inline constexpr char kAuthToken[] = "frontend-token-0123456789abcdef";
inline constexpr char kAuthLimitedToken[] = "limited-token-0123456789abcdef";

// AuthTokenFile returns the text of the token file the auth cases run
// against.
std::string AuthTokenFile();

// AuthCases returns the auth table: no token, wrong tokens, malformed
// authorization headers, the right token (also with a lower-case scheme)
// and a client over its limit.
std::vector<AuthCase> AuthCases();

// ValidBaseRequest is the valid request most cases break: the 40 x 30
// rectangle [0, 40] x [0, 30] (four lines) with a circular island of radius
// 3 about (20, 15) and a 5 x 5 square island [5, 10] x [5, 10] (four lines),
// tool radius 1, stepover 1, grid resolution 0.5, multi-stencil scheme.
v1::GenerateToolpathRequest ValidBaseRequest();

// BadInputCases returns the table (at least 40 cases; names are unique and
// fit gtest and file names).
std::vector<BadInputCase> BadInputCases();

}  // namespace pocketing::server::testing

#endif  // POCKETING_TESTS_RELIABILITY_BAD_INPUT_CASES_H_
