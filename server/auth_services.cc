// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/auth_services.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <utility>

#include "absl/strings/string_view.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/descriptor.pb.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"
#include "google/protobuf/wire_format_lite.h"
#include "grpcpp/impl/server_builder_plugin.h"
#include "server/internal/tsan_annotations.h"
#include "spdlog/spdlog.h"

namespace pocketing::server {
namespace {

using google::protobuf::DescriptorPool;
using google::protobuf::FileDescriptor;
using google::protobuf::internal::WireFormatLite;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

// HealthInterface forwards the server's health calls to an
// AuthHealthService.
class HealthInterface final : public grpc::HealthCheckServiceInterface {
 public:
  explicit HealthInterface(AuthHealthService* service) : service_(service) {}
  void SetServingStatus(const std::string& name, bool serving) override {
    service_->SetServingStatus(name, serving);
  }
  void SetServingStatus(bool serving) override { service_->SetServingStatus(serving); }
  void Shutdown() override { service_->Shutdown(); }

 private:
  AuthHealthService* const service_;
};

// ReflectionRequest is what a ServerReflectionRequest asks (field numbers
// of grpc/reflection/v1alpha/reflection.proto).
struct ReflectionRequest {
  std::string host;          // 1
  int kind = 0;              // 3, 4, 5, 6 or 7: which of the oneof; 0: none
  std::string name;          // the string of 3, 4, 6, 7; containing_type of 5
  int32_t extension_number;  // of 5
};

// ParseExtensionRequest parses ExtensionRequest{containing_type = 1,
// extension_number = 2}.
bool ParseExtensionRequest(const std::string& bytes, ReflectionRequest* out) {
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  out->extension_number = 0;
  for (uint32_t tag = in.ReadTag(); tag != 0; tag = in.ReadTag()) {
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    const WireFormatLite::WireType type = WireFormatLite::GetTagWireType(tag);
    if (field == 1 && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      if (!WireFormatLite::ReadString(&in, &out->name)) return false;
    } else if (field == 2 && type == WireFormatLite::WIRETYPE_VARINT) {
      uint32_t v = 0;
      if (!in.ReadVarint32(&v)) return false;
      out->extension_number = static_cast<int32_t>(v);
    } else if (!WireFormatLite::SkipField(&in, tag)) {
      return false;
    }
  }
  return in.ConsumedEntireMessage();
}

bool ParseReflectionRequest(const std::string& bytes, ReflectionRequest* out) {
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  for (uint32_t tag = in.ReadTag(); tag != 0; tag = in.ReadTag()) {
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    const bool delimited =
        WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_LENGTH_DELIMITED;
    if (field == 1 && delimited) {
      if (!WireFormatLite::ReadString(&in, &out->host)) return false;
    } else if (delimited && (field == 3 || field == 4 || field == 6 || field == 7)) {
      out->kind = field;
      if (!WireFormatLite::ReadString(&in, &out->name)) return false;
    } else if (delimited && field == 5) {
      std::string sub;
      if (!WireFormatLite::ReadString(&in, &sub) || !ParseExtensionRequest(sub, out)) return false;
      out->kind = 5;
    } else if (!WireFormatLite::SkipField(&in, tag)) {
      return false;
    }
  }
  return in.ConsumedEntireMessage();
}

// Field appends a length-delimited field to `out`.
void Field(std::string* out, int field, const std::string& bytes) {
  google::protobuf::io::StringOutputStream stream(out);
  google::protobuf::io::CodedOutputStream coded(&stream);
  WireFormatLite::WriteBytes(field, bytes, &coded);
}

void VarintField(std::string* out, int field, int32_t value) {
  google::protobuf::io::StringOutputStream stream(out);
  google::protobuf::io::CodedOutputStream coded(&stream);
  WireFormatLite::WriteInt32(field, value, &coded);
}

// AddFile appends `file` and then its dependencies not in `sent` (each
// serialized FileDescriptorProto as a field 1 of FileDescriptorResponse).
// Bounded: each file is added once per stream.
void AddFile(const FileDescriptor* file, std::set<std::string>* sent, std::string* files) {
  if (!sent->insert(file->name()).second) return;
  google::protobuf::FileDescriptorProto proto;
  file->CopyTo(&proto);
  Field(files, 1, proto.SerializeAsString());
  for (int i = 0; i < file->dependency_count(); ++i) AddFile(file->dependency(i), sent, files);
}

std::string ErrorResponse(int code, const std::string& message) {
  std::string error;
  VarintField(&error, 1, code);
  Field(&error, 2, message);
  return error;
}

}  // namespace

grpc::Status AuthenticateMetadata(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata,
                                  const TokenStore& tokens, ClientIdentity* client) {
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "this server needs a token: send `authorization: Bearer <token>` "
                        "metadata");
  }
  const std::optional<std::string> token =
      ParseBearer(absl::string_view(it->second.data(), it->second.size()));
  if (!token.has_value()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "the authorization metadata is not `Bearer <token>`");
  }
  std::optional<ClientIdentity> found = tokens.Lookup(*token);
  if (!found.has_value()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "the token is not valid (unknown or revoked)");
  }
  *client = std::move(*found);
  return grpc::Status::OK;
}

AuthHealthService::AuthHealthService(const TokenStore* tokens) : tokens_(tokens) {
  serving_[""] = true;
}

AuthHealthService::ServingStatus AuthHealthService::StatusLocked(const std::string& service) const {
  const auto it = serving_.find(service);
  if (it == serving_.end()) return HealthCheckResponse::SERVICE_UNKNOWN;
  return it->second ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING;
}

grpc::Status AuthHealthService::Check(grpc::ServerContext* context,
                                      const HealthCheckRequest* request,
                                      HealthCheckResponse* response) {
  ClientIdentity client;
  if (grpc::Status auth = AuthenticateMetadata(context->client_metadata(), *tokens_, &client);
      !auth.ok()) {
    spdlog::debug("health check refused: {}", auth.error_message());
    return auth;
  }
  std::lock_guard<std::mutex> lock(mu_);
  const ServingStatus status = StatusLocked(request->service());
  if (status == HealthCheckResponse::SERVICE_UNKNOWN) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown service");
  }
  response->set_status(status);
  return grpc::Status::OK;
}

grpc::Status AuthHealthService::Watch(grpc::ServerContext* context,
                                      const HealthCheckRequest* request,
                                      grpc::ServerWriter<HealthCheckResponse>* writer) {
  ClientIdentity client;
  if (grpc::Status auth = AuthenticateMetadata(context->client_metadata(), *tokens_, &client);
      !auth.ok()) {
    spdlog::debug("health watch refused: {}", auth.error_message());
    return auth;
  }
  std::unique_lock<std::mutex> lock(mu_);
  std::optional<ServingStatus> last;
  // Ends when the client cancels or the server shuts down (which cancels
  // the call).
  while (!context->IsCancelled()) {
    const ServingStatus now = StatusLocked(request->service());
    if (!last.has_value() || *last != now) {
      lock.unlock();
      HealthCheckResponse response;
      response.set_status(now);
      if (!writer->Write(response)) return grpc::Status(grpc::StatusCode::CANCELLED, "gone");
      lock.lock();
      last = now;
    }
    changed_.wait_for(lock, std::chrono::milliseconds(200));
  }
  return grpc::Status(grpc::StatusCode::CANCELLED, "watch cancelled");
}

void AuthHealthService::SetServingStatus(const std::string& service, bool serving) {
  std::lock_guard<std::mutex> lock(mu_);
  if (shutdown_) return;
  serving_[service] = serving;
  changed_.notify_all();
}

void AuthHealthService::SetServingStatus(bool serving) {
  std::lock_guard<std::mutex> lock(mu_);
  if (shutdown_) return;
  for (auto& [name, value] : serving_) value = serving;
  changed_.notify_all();
}

void AuthHealthService::Shutdown() {
  std::lock_guard<std::mutex> lock(mu_);
  if (shutdown_) return;
  for (auto& [name, value] : serving_) value = false;
  shutdown_ = true;
  changed_.notify_all();
}

std::unique_ptr<grpc::HealthCheckServiceInterface> AuthHealthService::Interface() {
  return std::make_unique<HealthInterface>(this);
}

// Reactor is one ServerReflectionInfo stream: the token check, then one
// response per request until the client half-closes.
class AuthReflectionService::Reactor final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  Reactor(const AuthReflectionService* service, grpc::CallbackServerContext* context)
      : service_(service) {
    ClientIdentity client;
    if (grpc::Status auth =
            AuthenticateMetadata(context->client_metadata(), *service_->tokens_, &client);
        !auth.ok()) {
      spdlog::debug("reflection refused: {}", auth.error_message());
      internal::HandOffToGrpc(this);
      Finish(auth);
      return;
    }
    internal::HandOffToGrpc(this);
    StartRead(&request_);
  }

  // Each callback follows the one operation in flight (gRPC orders them;
  // tsan_annotations.h states it to TSan).
  void OnReadDone(bool ok) override {
    internal::CalledBackByGrpc(this);
    if (!ok) {
      internal::HandOffToGrpc(this);
      Finish(grpc::Status::OK);
      return;
    }
    std::vector<grpc::Slice> slices;
    std::string bytes;
    if (request_.Dump(&slices).ok()) {
      for (const grpc::Slice& slice : slices) {
        bytes.append(reinterpret_cast<const char*>(slice.begin()), slice.size());
      }
    }
    request_.Clear();
    std::string answer;
    if (!service_->Answer(bytes, &sent_, &answer)) {
      internal::HandOffToGrpc(this);
      Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "the request is not a valid ServerReflectionRequest"));
      return;
    }
    grpc::Slice slice(answer);
    response_ = grpc::ByteBuffer(&slice, 1);
    internal::HandOffToGrpc(this);
    StartWrite(&response_);
  }

  void OnWriteDone(bool ok) override {
    internal::CalledBackByGrpc(this);
    internal::HandOffToGrpc(this);
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "the stream ended"));
      return;
    }
    StartRead(&request_);
  }

  void OnDone() override {
    internal::CalledBackByGrpc(this);
    delete this;
  }

 private:
  const AuthReflectionService* const service_;
  grpc::ByteBuffer request_;
  grpc::ByteBuffer response_;
  std::set<std::string> sent_;
};

AuthReflectionService::AuthReflectionService(const TokenStore* tokens,
                                             std::vector<std::string> services)
    : tokens_(tokens), services_(std::move(services)) {
  static const std::string kMethod =
      std::string("/") + kReflectionService + "/ServerReflectionInfo";
  AddMethod(new grpc::internal::RpcServiceMethod(
      kMethod.c_str(), grpc::internal::RpcMethod::BIDI_STREAMING, nullptr));
  MarkMethodRawCallback(
      0, new grpc::internal::CallbackBidiHandler<grpc::ByteBuffer, grpc::ByteBuffer>(
             [this](grpc::CallbackServerContext* context) { return new Reactor(this, context); }));
}

bool AuthReflectionService::Answer(const std::string& request, std::set<std::string>* sent,
                                   std::string* response) const {
  ReflectionRequest r;
  if (!ParseReflectionRequest(request, &r)) return false;
  const DescriptorPool* pool = DescriptorPool::generated_pool();
  std::string body;  // the oneof message_response member
  int body_field = 7;
  auto file_response = [&](const FileDescriptor* file, const char* missing) {
    if (file == nullptr) {
      body = ErrorResponse(static_cast<int>(grpc::StatusCode::NOT_FOUND), missing);
      return;
    }
    AddFile(file, sent, &body);
    body_field = 4;
  };
  switch (r.kind) {
    case 3:
      file_response(pool->FindFileByName(r.name), "File not found.");
      break;
    case 4:
      file_response(pool->FindFileContainingSymbol(r.name), "Symbol not found.");
      break;
    case 5: {
      const google::protobuf::Descriptor* type = pool->FindMessageTypeByName(r.name);
      const google::protobuf::FieldDescriptor* extension =
          type == nullptr ? nullptr : pool->FindExtensionByNumber(type, r.extension_number);
      file_response(extension == nullptr ? nullptr : extension->file(), "Extension not found.");
      break;
    }
    case 6: {
      const google::protobuf::Descriptor* type = pool->FindMessageTypeByName(r.name);
      if (type == nullptr) {
        body = ErrorResponse(static_cast<int>(grpc::StatusCode::NOT_FOUND), "Type not found.");
        break;
      }
      std::vector<const google::protobuf::FieldDescriptor*> extensions;
      pool->FindAllExtensions(type, &extensions);
      Field(&body, 1, type->full_name());
      for (const google::protobuf::FieldDescriptor* e : extensions) {
        VarintField(&body, 2, e->number());
      }
      body_field = 5;
      break;
    }
    case 7:
      for (const std::string& name : services_) {
        std::string service;
        Field(&service, 1, name);
        Field(&body, 1, service);
      }
      body_field = 6;
      break;
    default:
      body = ErrorResponse(static_cast<int>(grpc::StatusCode::UNIMPLEMENTED),
                           "The server does not support this message_request type.");
      break;
  }
  response->clear();
  Field(response, 1, r.host);
  Field(response, 2, request);
  Field(response, body_field, body);
  return true;
}

void WithoutReflectionPlugin::UpdateArguments(grpc::ChannelArguments*) {}

void WithoutReflectionPlugin::UpdatePlugins(
    std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) {
  plugins->erase(std::remove_if(plugins->begin(), plugins->end(),
                                [](const std::unique_ptr<grpc::ServerBuilderPlugin>& p) {
                                  return p->name() == "proto_server_reflection";
                                }),
                 plugins->end());
}

}  // namespace pocketing::server
