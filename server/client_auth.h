// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// client_auth.h: bearer tokens and per-client job limits, independent of
// gRPC (the service calls them at the start of each call; see
// pocketing_service.cc).
//
// The token file (pocketd --auth-tokens FILE) holds one client per line:
//
//   # comment
//   TOKEN NAME [max_running=N] [max_queued=N]
//
// TOKEN is 16 to 512 printable ASCII characters without spaces, NAME the
// client's name in the logs (1 to 64 of [A-Za-z0-9._-]). Limits are
// optional (0 or absent: unlimited). Tokens are never logged nor put in an
// error message; a bad line is named by its number.

#ifndef POCKETING_SERVER_CLIENT_AUTH_H_
#define POCKETING_SERVER_CLIENT_AUTH_H_

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace pocketing::server {

// ClientLimits bound one client's jobs; 0 means no limit.
struct ClientLimits {
  // max_running + max_queued bounds the jobs of the client in the server
  // at once (being validated, queued or running: more are refused with
  // CLIENT_LIMIT); at most max_running of them run (the worker pool holds
  // the others back, letting other clients' jobs pass).
  uint32_t max_running = 0;
  uint32_t max_queued = 0;
};

// ClientIdentity is who a token belongs to.
struct ClientIdentity {
  std::string name;
  ClientLimits limits;
};

// TokenEntry is one line of a token file.
struct TokenEntry {
  std::string token;
  ClientIdentity client;
};

// ParseTokenFile parses a token file's text. Returns InvalidArgument naming
// the line and what is wrong (never quoting a token) for a malformed line, a
// duplicate token or an empty file.
absl::StatusOr<std::vector<TokenEntry>> ParseTokenFile(absl::string_view text);

// LoadTokenFile reads and parses `path` (errors name the path).
absl::StatusOr<std::vector<TokenEntry>> LoadTokenFile(const std::string& path);

// ParseBearer returns the token of an `authorization` metadata value
// "Bearer <token>" (the scheme case-insensitive), or nullopt.
std::optional<std::string> ParseBearer(absl::string_view value);

// ConstantTimeEquals compares two strings in time that depends only on
// their lengths, not on where they differ.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b);

// TokenStore is the current set of tokens. Thread-safe; Replace swaps the
// whole set at once (a reload), calls already admitted keep their identity.
class TokenStore {
 public:
  // Replace makes `entries` the tokens.
  void Replace(std::vector<TokenEntry> entries);

  // Lookup returns the client of `token`, or nullopt. Every token is
  // compared in constant time, so the time taken does not tell which bytes
  // of which token matched.
  std::optional<ClientIdentity> Lookup(absl::string_view token) const;

  // size returns the number of tokens.
  size_t size() const;

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const std::vector<TokenEntry>> entries_ =
      std::make_shared<const std::vector<TokenEntry>>();
};

// ClientLimiter counts each client's jobs in the server. Thread-safe.
class ClientLimiter {
 public:
  // TryAdmit counts one more job of `client` unless it already has
  // max_running + max_queued (when both are 0, always admits). On refusal
  // *in_server is the client's job count.
  bool TryAdmit(const ClientIdentity& client, uint32_t* in_server);

  // Release uncounts a job TryAdmit admitted.
  void Release(const std::string& client_name);

  // in_server returns the jobs of `client_name` counted now.
  uint32_t in_server(const std::string& client_name) const;

 private:
  mutable std::mutex mu_;
  std::map<std::string, uint32_t> jobs_;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_CLIENT_AUTH_H_
