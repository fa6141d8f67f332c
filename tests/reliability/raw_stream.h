// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// raw_stream.h: a GenerateToolpath call whose request is given as bytes, so
// that tests can send what the generated stub never would (bytes that do not
// parse, messages beyond any limit).

#ifndef POCKETING_TESTS_RELIABILITY_RAW_STREAM_H_
#define POCKETING_TESTS_RELIABILITY_RAW_STREAM_H_

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "grpcpp/grpcpp.h"
#include "tests/server/server_test_util.h"

namespace pocketing::server::testing {

// kGenerateToolpathMethod is the method's full name on the wire.
inline constexpr char kGenerateToolpathMethod[] = "/pocketing.v1.PocketingService/GenerateToolpath";

// RawStream sends `request_bytes` as the request of one GenerateToolpath
// call on `channel` and reads the whole stream (each event parsed as a
// GenerateToolpathResponse; one that does not parse ends the read with an
// INTERNAL status). The call has a deadline of `deadline_after` and carries
// `metadata` (key, value pairs, e.g. an authorization header).
StreamResult RawStream(const std::shared_ptr<grpc::Channel>& channel,
                       const std::string& request_bytes, std::chrono::milliseconds deadline_after,
                       const std::vector<std::pair<std::string, std::string>>& metadata = {});

// StreamWithoutRequest makes one GenerateToolpath call that sends no request
// message at all (it half-closes at once) and reads the whole stream.
StreamResult StreamWithoutRequest(const std::shared_ptr<grpc::Channel>& channel,
                                  std::chrono::milliseconds deadline_after);

}  // namespace pocketing::server::testing

#endif  // POCKETING_TESTS_RELIABILITY_RAW_STREAM_H_
