// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "tests/reliability/raw_stream.h"

#include <cstdint>
#include <utility>
#include <vector>

#include "grpcpp/generic/generic_stub.h"

namespace pocketing::server::testing {
namespace {

using Clock = std::chrono::steady_clock;

// Step waits for the completion queue's next event, which must be `tag`;
// returns its ok bit (false also when the queue gave something else).
bool Step(grpc::CompletionQueue& cq, intptr_t tag) {
  void* got = nullptr;
  bool ok = false;
  if (!cq.Next(&got, &ok)) return false;
  return ok && reinterpret_cast<intptr_t>(got) == tag;
}

void* Tag(intptr_t tag) { return reinterpret_cast<void*>(tag); }

// RunRawCall is RawStream; `request_bytes` nullptr sends no message at all
// (the client half-closes right away).
StreamResult RunRawCall(const std::shared_ptr<grpc::Channel>& channel,
                        const std::string* request_bytes, std::chrono::milliseconds deadline_after,
                        const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  StreamResult result;
  const Clock::time_point start = Clock::now();
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  for (const auto& [key, value] : metadata) context.AddMetadata(key, value);
  context.set_deadline(std::chrono::system_clock::now() + deadline_after);
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      stub.PrepareCall(&context, kGenerateToolpathMethod, &cq);
  call->StartCall(Tag(1));
  bool alive = Step(cq, 1);
  if (alive && request_bytes != nullptr) {
    grpc::Slice slice(*request_bytes);
    grpc::ByteBuffer buffer(&slice, 1);
    call->WriteLast(buffer, grpc::WriteOptions(), Tag(2));
    alive = Step(cq, 2);
  } else if (alive) {
    call->WritesDone(Tag(2));
    alive = Step(cq, 2);
  }
  // Reads fail once the stream has ended (or the write failed because the
  // server already ended the call); Finish then gives the status.
  bool parse_failed = false;
  while (alive) {
    grpc::ByteBuffer response;
    call->Read(&response, Tag(3));
    if (!Step(cq, 3)) break;
    std::vector<grpc::Slice> slices;
    std::string bytes;
    if (response.Dump(&slices).ok()) {
      for (const grpc::Slice& s : slices) bytes.append(s.begin(), s.end());
    }
    v1::GenerateToolpathResponse event;
    if (!event.ParseFromString(bytes)) {
      parse_failed = true;
      context.TryCancel();
      break;
    }
    if (event.has_level() && result.first_level_seconds < 0) {
      result.first_level_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    }
    result.events.push_back(std::move(event));
  }
  call->Finish(&result.status, Tag(4));
  Step(cq, 4);
  cq.Shutdown();
  void* got = nullptr;
  bool ok = false;
  while (cq.Next(&got, &ok)) {
  }
  if (parse_failed) {
    result.status = grpc::Status(grpc::StatusCode::INTERNAL, "a response did not parse");
  }
  result.total_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

StreamResult RawStream(const std::shared_ptr<grpc::Channel>& channel,
                       const std::string& request_bytes, std::chrono::milliseconds deadline_after,
                       const std::vector<std::pair<std::string, std::string>>& metadata) {
  return RunRawCall(channel, &request_bytes, deadline_after, metadata);
}

StreamResult StreamWithoutRequest(const std::shared_ptr<grpc::Channel>& channel,
                                  std::chrono::milliseconds deadline_after) {
  return RunRawCall(channel, nullptr, deadline_after);
}

}  // namespace pocketing::server::testing
