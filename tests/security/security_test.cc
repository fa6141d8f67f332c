// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// TLS, mutual TLS, bearer tokens and per-client limits of pocketd, in
// process on 127.0.0.1:0 with real handshakes: the certificates are made at
// the start of the suite by make_test_certs.sh (the openssl command) in a
// temporary directory that the suite removes. Every refusal is followed by a
// call that must succeed: the server keeps serving.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/pocketing_client.h"
#include "google/protobuf/descriptor.pb.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/wire_format_lite.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/generic/generic_stub.h"
#include "server/pocketing_server.h"
#include "server/rpc_status.h"
#include "tests/server/server_test_util.h"

#ifndef MAKE_TEST_CERTS
#error "MAKE_TEST_CERTS must name tests/security/make_test_certs.sh"
#endif

namespace pocketing::server {
namespace {

using client::ClientOptions;
using client::ClientStatus;
using client::PocketingClient;
using testing::RectangleRequest;
using testing::WaitUntil;

constexpr auto kWait = std::chrono::seconds(20);

constexpr char kAliceToken[] = "alice-0123456789abcdef";
constexpr char kBobToken[] = "bob-0123456789abcdef01";

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteAll(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc | std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// A small job that completes quickly.
v1::GenerateToolpathRequest SmallRequest() { return RectangleRequest(20, 10, 1, 1.5, 0.25); }

// A job too large for a non-reading client's window: it stays running.
v1::GenerateToolpathRequest BlockingRequest() { return RectangleRequest(100, 20, 0.5, 0.5, 0.05); }

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "pocketing-security-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = new std::string(pattern);
    const std::string command =
        std::string("sh '") + MAKE_TEST_CERTS + "' '" + *dir_ + "' >/dev/null 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }

  static void TearDownTestSuite() {
    if (dir_ != nullptr) {
      std::error_code ignored;
      std::filesystem::remove_all(*dir_, ignored);
      delete dir_;
      dir_ = nullptr;
    }
  }

  static std::string File(const std::string& name) { return *dir_ + "/" + name; }

  void TearDown() override {
    if (server_ != nullptr) server_->Drain(std::chrono::milliseconds(0));
  }

  void Start(ServerOptions options) {
    server_ = testing::StartTestServer(options);
    ASSERT_NE(server_, nullptr);
  }

  ServerOptions TlsOptions(bool mutual) const {
    ServerOptions o = testing::TestServerOptions(2, 4);
    o.tls_cert_file = File("server.pem");
    o.tls_key_file = File("server.key");
    if (mutual) o.tls_client_ca_file = File("ca.pem");
    return o;
  }

  // Client returns a client of the server with the given PEM files (empty:
  // none) and no retries.
  std::unique_ptr<PocketingClient> Client(bool tls, const std::string& cert = "",
                                          const std::string& server_name = "",
                                          const std::string& token = "") const {
    ClientOptions o;
    o.retry.max_attempts = 1;
    o.unary_deadline = std::chrono::milliseconds(10000);
    o.generate_deadline = std::chrono::milliseconds(30000);
    o.tls = tls;
    if (tls) o.tls_root_pem = ReadAll(File("ca.pem"));
    if (!cert.empty()) {
      o.tls_cert_pem = ReadAll(File(cert + ".pem"));
      o.tls_key_pem = ReadAll(File(cert + ".key"));
    }
    o.tls_server_name = server_name;
    o.token = token;
    // "localhost" is in the server's certificate; 127.0.0.1 is too.
    return PocketingClient::Connect(absl::StrCat("localhost:", server_->port()), o);
  }

  static ClientStatus Info(PocketingClient& client) {
    v1::GetServerInfoResponse info;
    return client.GetServerInfo(&info);
  }

  static ClientStatus Job(PocketingClient& client) {
    int levels = 0;
    ClientStatus status = client.Generate(SmallRequest(), [&](const auto& event) {
      if (event.has_level()) ++levels;
      return true;
    });
    if (status.ok()) {
      EXPECT_GT(levels, 0);
    }
    return status;
  }

  static std::string* dir_;
  std::unique_ptr<PocketingServer> server_;
};

std::string* SecurityTest::dir_ = nullptr;

TEST_F(SecurityTest, TlsServesATrustingClientAndRefusesPlaintext) {
  Start(TlsOptions(false));
  EXPECT_TRUE(server_->tls());
  auto good = Client(true);
  ClientStatus s = Job(*good);
  EXPECT_TRUE(s.ok()) << s.ToString();

  auto plain = Client(false);
  s = Info(*plain);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAVAILABLE) << s.ToString();
  EXPECT_TRUE(Job(*good).ok());
}

TEST_F(SecurityTest, TlsRefusesAWrongServerNameAndAnUntrustedServer) {
  Start(TlsOptions(false));
  auto wrong_name = Client(true, "", "wrong.example");
  ClientStatus s = Info(*wrong_name);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAVAILABLE) << s.ToString();
  EXPECT_NE(s.message.find("TLS failed"), std::string::npos) << s.message;

  // A client that trusts another CA does not trust the server.
  ClientOptions o;
  o.retry.max_attempts = 1;
  o.tls = true;
  o.tls_root_pem = ReadAll(File("other-ca.pem"));
  auto untrusting = PocketingClient::Connect(absl::StrCat("localhost:", server_->port()), o);
  s = Info(*untrusting);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAVAILABLE) << s.ToString();
  EXPECT_NE(s.message.find("TLS failed"), std::string::npos) << s.message;

  auto good = Client(true);
  s = Job(*good);
  EXPECT_TRUE(s.ok()) << s.ToString();
}

TEST_F(SecurityTest, MutualTlsServesASignedClientAndRefusesTheOthers) {
  Start(TlsOptions(true));
  EXPECT_TRUE(server_->mutual_tls());
  auto good = Client(true, "client");
  ClientStatus s = Job(*good);
  EXPECT_TRUE(s.ok()) << s.ToString();

  for (const char* cert : {"", "other-client", "expired"}) {
    SCOPED_TRACE(std::string("client certificate: ") + (*cert ? cert : "none"));
    auto refused = Client(true, cert);
    s = Info(*refused);
    EXPECT_EQ(s.code, grpc::StatusCode::UNAVAILABLE) << s.ToString();
    EXPECT_NE(s.message.find("TLS failed"), std::string::npos) << s.message;
    s = Job(*refused);
    EXPECT_FALSE(s.ok());
    // The server goes on serving the good client.
    s = Job(*good);
    EXPECT_TRUE(s.ok()) << s.ToString();
  }
}

TEST_F(SecurityTest, ReplacedCertificateFilesAreUsedWithoutDroppingARunningJob) {
  // The server's files are copies the test replaces; gRPC's watcher looks
  // every second here (10 s by default).
  const std::string cert = File("rotating.pem");
  const std::string key = File("rotating.key");
  WriteAll(cert, ReadAll(File("server.pem")));
  WriteAll(key, ReadAll(File("server.key")));
  ServerOptions o = TlsOptions(false);
  o.tls_cert_file = cert;
  o.tls_key_file = key;
  o.tls_refresh_interval = std::chrono::seconds(1);
  Start(o);

  // A job that stays running on a TLS connection whose client reads nothing.
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadAll(File("ca.pem"));
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 16 * 1024);
  args.SetMaxReceiveMessageSize(-1);
  auto held_stub = v1::PocketingService::NewStub(grpc::CreateCustomChannel(
      absl::StrCat("localhost:", server_->port()), grpc::SslCredentials(ssl), args));
  grpc::ClientContext held_context;
  held_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto held = held_stub->GenerateToolpath(&held_context, BlockingRequest());
  v1::GenerateToolpathResponse event;
  ASSERT_TRUE(held->Read(&event));
  ASSERT_TRUE(event.has_accepted());
  ASSERT_TRUE(WaitUntil([&] { return server_->pool().running() == 1; }, kWait));

  // Rotate to a certificate of another CA (each file replaced by a rename).
  WriteAll(cert + ".new", ReadAll(File("other-server.pem")));
  WriteAll(key + ".new", ReadAll(File("other-server.key")));
  std::filesystem::rename(key + ".new", key);
  std::filesystem::rename(cert + ".new", cert);

  ClientOptions trusting_other;
  trusting_other.retry.max_attempts = 1;
  trusting_other.tls = true;
  trusting_other.tls_root_pem = ReadAll(File("other-ca.pem"));
  // New connections get the new certificate within a few refresh intervals.
  ASSERT_TRUE(WaitUntil(
      [&] {
        auto c =
            PocketingClient::Connect(absl::StrCat("localhost:", server_->port()), trusting_other);
        return Info(*c).ok();
      },
      kWait));
  auto old_trust = Client(true);
  EXPECT_EQ(Info(*old_trust).code, grpc::StatusCode::UNAVAILABLE);

  // The running job was not dropped: it streams to its end.
  int levels = 0;
  bool summary = false;
  while (held->Read(&event)) {
    if (event.has_level()) ++levels;
    if (event.has_summary()) summary = true;
  }
  const grpc::Status status = held->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(summary);
  EXPECT_GT(levels, 10);
}

TEST_F(SecurityTest, BadCertificateFilesAreRefusedAtStartNamingTheFlag) {
  ServerOptions o = TlsOptions(false);
  o.tls_key_file = File("ca.pem");  // a certificate, not a key
  absl::StatusOr<std::unique_ptr<PocketingServer>> s = PocketingServer::Start(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("--tls-key"), absl::string_view::npos) << s.status();
  o = TlsOptions(true);
  o.tls_client_ca_file = File("missing.pem");
  s = PocketingServer::Start(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("--tls-client-ca"), absl::string_view::npos) << s.status();
  o = testing::TestServerOptions(1, 1);
  o.tls_client_ca_file = File("ca.pem");  // mutual TLS without TLS
  EXPECT_FALSE(PocketingServer::Start(o).ok());
}

TEST_F(SecurityTest, TokensNoneWrongRightAndRevokedByAReload) {
  const std::string tokens = File("tokens");
  WriteAll(tokens, absl::StrCat("# test clients\n", kAliceToken, " alice\n", kBobToken,
                                " bob max_running=1\n"));
  ServerOptions o = TlsOptions(false);
  o.auth_tokens_file = tokens;
  Start(o);

  auto none = Client(true);
  ClientStatus s = Job(*none);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAUTHENTICATED) << s.ToString();
  EXPECT_NE(s.message.find("no token was sent"), std::string::npos) << s.message;
  EXPECT_EQ(Info(*none).code, grpc::StatusCode::UNAUTHENTICATED);

  auto wrong = Client(true, "", "", "alice-0123456789abcdeX");
  s = Job(*wrong);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAUTHENTICATED) << s.ToString();
  EXPECT_EQ(s.message.find(kAliceToken), std::string::npos);

  auto alice = Client(true, "", "", kAliceToken);
  s = Job(*alice);
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(Info(*alice).ok());

  // Health stays open to probes without a token.
  grpc::health::v1::HealthCheckResponse::ServingStatus serving{};
  s = none->CheckHealth("", &serving);
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(serving, grpc::health::v1::HealthCheckResponse::SERVING);

  // A bad file keeps the tokens in use.
  WriteAll(tokens, "short alice\n");
  absl::StatusOr<size_t> reloaded = server_->ReloadTokens();
  EXPECT_FALSE(reloaded.ok());
  EXPECT_NE(reloaded.status().message().find("line 1"), absl::string_view::npos);
  EXPECT_EQ(reloaded.status().message().find("short"), absl::string_view::npos)
      << "a token is quoted: " << reloaded.status();
  EXPECT_TRUE(Job(*alice).ok());

  // Alice's token revoked.
  WriteAll(tokens, absl::StrCat(kBobToken, " bob\n"));
  reloaded = server_->ReloadTokens();
  ASSERT_TRUE(reloaded.ok()) << reloaded.status();
  EXPECT_EQ(*reloaded, 1u);
  s = Job(*alice);
  EXPECT_EQ(s.code, grpc::StatusCode::UNAUTHENTICATED) << s.ToString();
  auto bob = Client(true, "", "", kBobToken);
  s = Job(*bob);
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_GE(server_->service().stats().rejected_unauthenticated, 4u);
}

// HeldCall is a GenerateToolpath call of a client that reads nothing after
// the accepted event, so its job stays running (or queued) until cancelled.
class HeldCall {
 public:
  HeldCall(v1::PocketingService::Stub& stub, const char* token) {
    context_.AddMetadata("authorization", absl::StrCat("Bearer ", token));
    context_.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    reader_ = stub.GenerateToolpath(&context_, BlockingRequest());
  }
  ~HeldCall() { Cancel(); }
  bool ReadAccepted() {
    v1::GenerateToolpathResponse event;
    return reader_->Read(&event) && event.has_accepted();
  }
  void Cancel() {
    if (reader_ == nullptr) return;
    context_.TryCancel();
    v1::GenerateToolpathResponse event;
    while (reader_->Read(&event)) {
    }
    reader_->Finish();
    reader_.reset();
  }

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader_;
};

TEST_F(SecurityTest, AClientOverItsLimitGetsClientLimitWhileAnotherClientsJobRuns) {
  const std::string tokens = File("limit-tokens");
  WriteAll(tokens,
           absl::StrCat(kAliceToken, " alice max_running=1 max_queued=1\n", kBobToken, " bob\n"));
  ServerOptions o = testing::TestServerOptions(3, 4);  // plaintext: limits do not need TLS
  o.auth_tokens_file = tokens;
  Start(o);

  // Alice's first job stays running (her client reads nothing); her second
  // waits in the queue although workers are free (max_running=1).
  auto slow = v1::PocketingService::NewStub(testing::SlowReaderChannel(server_->address()));
  HeldCall first(*slow, kAliceToken);
  ASSERT_TRUE(first.ReadAccepted());
  ASSERT_TRUE(WaitUntil([&] { return server_->pool().running() == 1; }, kWait));
  HeldCall second(*slow, kAliceToken);
  ASSERT_TRUE(second.ReadAccepted());
  ASSERT_TRUE(WaitUntil([&] { return server_->pool().waiting() == 1; }, kWait));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(server_->pool().running(), 1u);

  // Her third job is refused with CLIENT_LIMIT.
  auto alice = v1::PocketingService::NewStub(testing::Channel(server_->address()));
  grpc::Status refused;
  {
    grpc::ClientContext context;
    context.AddMetadata("authorization", absl::StrCat("Bearer ", kAliceToken));
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    auto reader = alice->GenerateToolpath(&context, SmallRequest());
    v1::GenerateToolpathResponse event;
    while (reader->Read(&event)) {
    }
    refused = reader->Finish();
  }
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(refused);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "CLIENT_LIMIT");
  EXPECT_EQ(info->metadata().at("client"), "alice");
  EXPECT_EQ(info->metadata().at("max_running"), "1");
  EXPECT_EQ(server_->service().stats().rejected_client_limit, 1u);

  // Bob's job runs meanwhile, past alice's waiting one.
  ClientOptions bob_options;
  bob_options.retry.max_attempts = 1;
  bob_options.token = kBobToken;
  auto bob = PocketingClient::Connect(server_->address(), bob_options);
  ClientStatus s = Job(*bob);
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(server_->pool().running(), 1u);  // alice's first
  EXPECT_EQ(server_->pool().waiting(), 1u);  // alice's second

  // When her first job ends, her second starts.
  first.Cancel();
  ASSERT_TRUE(WaitUntil(
      [&] { return server_->pool().waiting() == 0 && server_->pool().running() == 1; }, kWait));
  second.Cancel();
  ASSERT_TRUE(WaitUntil([&] { return server_->pool().running() == 0; }, kWait));
  ClientOptions alice_options = bob_options;
  alice_options.token = kAliceToken;
  auto alice_client = PocketingClient::Connect(server_->address(), alice_options);
  // The cancelled calls' reactors may still be finishing: allow them a moment.
  ASSERT_TRUE(WaitUntil([&] { return Job(*alice_client).ok(); }, kWait));
}

// ReflectionReply is what one ServerReflectionInfo call with one request
// got: the first response's bytes (empty when none) and the call's status.
struct ReflectionReply {
  grpc::Status status;
  std::string response;
};

// Reflect sends one serialized ServerReflectionRequest on a new
// ServerReflectionInfo stream (with `token` as a bearer token unless empty),
// reads one response and half-closes. Every step is bounded by a 10 s
// deadline.
ReflectionReply Reflect(const std::string& address, const std::string& token,
                        const std::string& request) {
  ReflectionReply reply;
  grpc::GenericStub stub(testing::Channel(address));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  if (!token.empty()) context.AddMetadata("authorization", absl::StrCat("Bearer ", token));
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  auto step = [&cq](std::intptr_t expected) {
    void* tag = nullptr;
    bool ok = false;
    if (!cq.Next(&tag, &ok)) return false;
    EXPECT_EQ(reinterpret_cast<std::intptr_t>(tag), expected);
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  bool ok = step(1);
  if (ok) {
    grpc::Slice slice(request);
    grpc::ByteBuffer bytes(&slice, 1);
    call->Write(bytes, reinterpret_cast<void*>(2));
    ok = step(2);
  }
  if (ok) {
    grpc::ByteBuffer response;
    call->Read(&response, reinterpret_cast<void*>(3));
    if (step(3)) {
      std::vector<grpc::Slice> slices;
      EXPECT_TRUE(response.Dump(&slices).ok());
      for (const grpc::Slice& s : slices) {
        reply.response.append(reinterpret_cast<const char*>(s.begin()), s.size());
      }
    }
  }
  call->WritesDone(reinterpret_cast<void*>(4));
  step(4);
  call->Finish(&reply.status, reinterpret_cast<void*>(5));
  step(5);
  cq.Shutdown();
  void* tag = nullptr;
  bool drained = false;
  while (cq.Next(&tag, &drained)) {
  }
  return reply;
}

// Fields returns the length-delimited fields number `field` of a
// serialized message.
std::vector<std::string> Fields(const std::string& message, int field) {
  std::vector<std::string> out;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(message.data()),
                                            static_cast<int>(message.size()));
  for (uint32_t tag = in.ReadTag(); tag != 0; tag = in.ReadTag()) {
    using google::protobuf::internal::WireFormatLite;
    if (WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      std::string bytes;
      if (!WireFormatLite::ReadString(&in, &bytes)) break;
      if (WireFormatLite::GetTagFieldNumber(tag) == field) out.push_back(bytes);
    } else if (!WireFormatLite::SkipField(&in, tag)) {
      break;
    }
  }
  return out;
}

// ListedServices returns the service names of a ServerReflectionResponse's
// list_services_response (field 6: ListServiceResponse{service = 1:
// ServiceResponse{name = 1}}).
std::set<std::string> ListedServices(const std::string& response) {
  std::set<std::string> names;
  for (const std::string& list : Fields(response, 6)) {
    for (const std::string& service : Fields(list, 1)) {
      for (const std::string& name : Fields(service, 1)) names.insert(name);
    }
  }
  return names;
}

// DescribedFiles returns the names of the files of a
// file_descriptor_response (field 4: FileDescriptorResponse{repeated bytes
// file_descriptor_proto = 1}), in order.
std::vector<std::string> DescribedFiles(const std::string& response) {
  std::vector<std::string> names;
  for (const std::string& files : Fields(response, 4)) {
    for (const std::string& bytes : Fields(files, 1)) {
      google::protobuf::FileDescriptorProto file;
      EXPECT_TRUE(file.ParseFromString(bytes));
      names.push_back(file.name());
    }
  }
  return names;
}

// Request bytes: list_services (field 7) and file_containing_symbol (field
// 4) of grpc.reflection.v1alpha.ServerReflectionRequest.
std::string ListServicesRequest() { return std::string("\x3a\x00", 2); }
std::string SymbolRequest(const std::string& symbol) {
  return std::string(1, '\x22') + static_cast<char>(symbol.size()) + symbol;
}

grpc::Status HealthCheck(const std::string& address, const std::string& token,
                         const std::string& service,
                         grpc::health::v1::HealthCheckResponse* response) {
  auto stub = grpc::health::v1::Health::NewStub(testing::Channel(address));
  grpc::ClientContext context;
  if (!token.empty()) context.AddMetadata("authorization", absl::StrCat("Bearer ", token));
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  return stub->Check(&context, request, response);
}

TEST_F(SecurityTest, WithoutAuthHealthHealthAndReflectionStayOpen) {
  const std::string tokens = File("open-tokens");
  WriteAll(tokens, absl::StrCat(kAliceToken, " alice\n"));
  ServerOptions o = testing::TestServerOptions(1, 2);
  o.auth_tokens_file = tokens;
  Start(o);
  grpc::health::v1::HealthCheckResponse health;
  grpc::Status s = HealthCheck(server_->address(), "", "", &health);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  const ReflectionReply listed = Reflect(server_->address(), "", ListServicesRequest());
  EXPECT_TRUE(listed.status.ok()) << listed.status.error_message();
  EXPECT_EQ(ListedServices(listed.response),
            (std::set<std::string>{"pocketing.v1.PocketingService", "grpc.health.v1.Health",
                                   "grpc.reflection.v1alpha.ServerReflection"}));
  // The pocketing service itself still asks for the token.
  auto none = Client(false);
  EXPECT_EQ(Info(*none).code, grpc::StatusCode::UNAUTHENTICATED);
}

TEST_F(SecurityTest, AuthHealthMakesHealthAndReflectionAskForAToken) {
  const std::string tokens = File("health-tokens");
  WriteAll(tokens, absl::StrCat(kAliceToken, " alice\n"));
  // What gRPC's own reflection answers (no --auth-health), to compare with.
  ServerOptions open = testing::TestServerOptions(1, 2);
  open.auth_tokens_file = tokens;
  Start(open);
  const ReflectionReply grpc_listed = Reflect(server_->address(), "", ListServicesRequest());
  const ReflectionReply grpc_file =
      Reflect(server_->address(), "", SymbolRequest("pocketing.v1.PocketingService"));
  ASSERT_TRUE(grpc_file.status.ok()) << grpc_file.status.error_message();
  server_->Drain(std::chrono::milliseconds(0));
  server_.reset();

  ServerOptions o = open;
  o.auth_health = true;
  Start(o);
  const std::string address = server_->address();

  // Health: no token, a malformed header and a wrong token are refused.
  grpc::health::v1::HealthCheckResponse health;
  grpc::Status s = HealthCheck(address, "", "", &health);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << s.error_message();
  EXPECT_NE(s.error_message().find("needs a token"), std::string::npos) << s.error_message();
  s = HealthCheck(address, "alice-0123456789abcdeX", "", &health);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << s.error_message();
  {
    auto stub = grpc::health::v1::Health::NewStub(testing::Channel(address));
    grpc::ClientContext context;
    context.AddMetadata("authorization", kAliceToken);  // no "Bearer "
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    s = stub->Check(&context, grpc::health::v1::HealthCheckRequest(), &health);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << s.error_message();
    EXPECT_NE(s.error_message().find("not `Bearer"), std::string::npos) << s.error_message();
  }
  // With the token: the statuses gRPC's own service gives.
  s = HealthCheck(address, kAliceToken, "", &health);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  s = HealthCheck(address, kAliceToken, "pocketing.v1.PocketingService", &health);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  s = HealthCheck(address, kAliceToken, "no.such.Service", &health);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message();

  // Watch: refused without a token; with one, the current status.
  {
    auto stub = grpc::health::v1::Health::NewStub(testing::Channel(address));
    for (const std::string& token : {std::string(), std::string(kAliceToken)}) {
      grpc::ClientContext context;
      if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
      auto reader = stub->Watch(&context, grpc::health::v1::HealthCheckRequest());
      grpc::health::v1::HealthCheckResponse update;
      const bool read = reader->Read(&update);
      if (token.empty()) {
        EXPECT_FALSE(read);
        EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
      } else {
        ASSERT_TRUE(read);
        EXPECT_EQ(update.status(), grpc::health::v1::HealthCheckResponse::SERVING);
        context.TryCancel();
        while (reader->Read(&update)) {
        }
        EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
      }
    }
  }

  // Reflection: refused without a token or with a wrong one.
  ReflectionReply r = Reflect(address, "", ListServicesRequest());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << r.status.error_message();
  EXPECT_TRUE(r.response.empty());
  r = Reflect(address, "alice-0123456789abcdeX", ListServicesRequest());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << r.status.error_message();
  // With the token: what gRPC's own service answered.
  r = Reflect(address, kAliceToken, ListServicesRequest());
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(ListedServices(r.response), ListedServices(grpc_listed.response));
  EXPECT_EQ(ListedServices(r.response).size(), 3u);
  r = Reflect(address, kAliceToken, SymbolRequest("pocketing.v1.PocketingService"));
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  const std::vector<std::string> files = DescribedFiles(r.response);
  ASSERT_FALSE(files.empty());
  EXPECT_EQ(files.front(), "pocketing/v1/pocketing.proto");
  const std::vector<std::string> grpc_files = DescribedFiles(grpc_file.response);
  EXPECT_EQ(std::set<std::string>(files.begin(), files.end()),
            std::set<std::string>(grpc_files.begin(), grpc_files.end()));
  r = Reflect(address, kAliceToken, SymbolRequest("no.such.Symbol"));
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_EQ(Fields(r.response, 7).size(), 1u);  // error_response
  EXPECT_NE(Fields(r.response, 7)[0].find("Symbol not found"), std::string::npos);

  // The service works with the token, and a drain makes health NOT_SERVING.
  auto alice = Client(false, "", "", kAliceToken);
  ClientStatus job = Job(*alice);
  EXPECT_TRUE(job.ok()) << job.ToString();
  // A drain makes health NOT_SERVING (gRPC sets it through the interface it
  // holds): a held job keeps the drain in its grace period meanwhile.
  auto slow = v1::PocketingService::NewStub(testing::SlowReaderChannel(address));
  HeldCall held(*slow, kAliceToken);
  ASSERT_TRUE(held.ReadAccepted());
  ASSERT_TRUE(WaitUntil([&] { return server_->pool().running() == 1; }, kWait));
  std::thread drainer([&] { server_->Drain(std::chrono::seconds(20)); });
  EXPECT_TRUE(WaitUntil(
      [&] {
        return HealthCheck(address, kAliceToken, "", &health).ok() &&
               health.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
      },
      kWait));
  held.Cancel();
  drainer.join();
  EXPECT_EQ(server_->service().stats().completed, 1u);

  // --auth-health without tokens is refused at start, naming the flag.
  ServerOptions bad = testing::TestServerOptions(1, 1);
  bad.auth_health = true;
  absl::StatusOr<std::unique_ptr<PocketingServer>> refused = PocketingServer::Start(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--auth-health"), absl::string_view::npos);
}

}  // namespace
}  // namespace pocketing::server
