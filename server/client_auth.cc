// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/client_auth.h"

#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace pocketing::server {
namespace {

constexpr size_t kMinTokenBytes = 16;
constexpr size_t kMaxTokenBytes = 512;
constexpr size_t kMaxNameBytes = 64;

bool ValidToken(absl::string_view token) {
  if (token.size() < kMinTokenBytes || token.size() > kMaxTokenBytes) return false;
  for (char c : token) {
    if (c <= 0x20 || c >= 0x7f) return false;
  }
  return true;
}

bool ValidName(absl::string_view name) {
  if (name.empty() || name.size() > kMaxNameBytes) return false;
  for (char c : name) {
    if (!absl::ascii_isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') {
      return false;
    }
  }
  return true;
}

absl::Status LineError(size_t line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("token file line ", line, ": ", what));
}

}  // namespace

absl::StatusOr<std::vector<TokenEntry>> ParseTokenFile(absl::string_view text) {
  std::vector<TokenEntry> entries;
  size_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != absl::string_view::npos) {
      line = line.substr(0, hash);
    }
    std::vector<absl::string_view> words =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (words.empty()) continue;
    if (words.size() < 2) {
      return LineError(line_number, "expected TOKEN NAME [max_running=N] [max_queued=N]");
    }
    if (!ValidToken(words[0])) {
      return LineError(line_number,
                       absl::StrCat("the token must be ", kMinTokenBytes, " to ", kMaxTokenBytes,
                                    " printable ASCII characters without spaces"));
    }
    if (!ValidName(words[1])) {
      return LineError(line_number, absl::StrCat("the client name must be 1 to ", kMaxNameBytes,
                                                 " of [A-Za-z0-9._-]"));
    }
    TokenEntry entry;
    entry.token = std::string(words[0]);
    entry.client.name = std::string(words[1]);
    for (size_t i = 2; i < words.size(); ++i) {
      const absl::string_view word = words[i];
      const size_t eq = word.find('=');
      const absl::string_view key = word.substr(0, eq);
      uint32_t* target = nullptr;
      if (key == "max_running") target = &entry.client.limits.max_running;
      if (key == "max_queued") target = &entry.client.limits.max_queued;
      if (target == nullptr || eq == absl::string_view::npos) {
        // Not quoted: a misplaced token must not reach a log.
        return LineError(line_number, absl::StrCat("unknown option (word ", i + 1,
                                                   "; expected max_running=N or max_queued=N)"));
      }
      uint32_t value = 0;
      if (!absl::SimpleAtoi(word.substr(eq + 1), &value) || value > 1000000) {
        return LineError(line_number, absl::StrCat(key, " must be an integer in [0, 1000000]"));
      }
      *target = value;
    }
    for (const TokenEntry& other : entries) {
      if (ConstantTimeEquals(other.token, entry.token)) {
        return LineError(line_number, absl::StrCat("the token of client ", entry.client.name,
                                                   " is also the token of ", other.client.name));
      }
    }
    entries.push_back(std::move(entry));
  }
  if (entries.empty()) {
    return absl::InvalidArgumentError(
        "the token file holds no token (every call would be refused)");
  }
  return entries;
}

absl::StatusOr<std::vector<TokenEntry>> LoadTokenFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read the token file ", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read the token file ", path));
  absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(text.str());
  if (!entries.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", entries.status().message()));
  }
  return entries;
}

std::optional<std::string> ParseBearer(absl::string_view value) {
  constexpr absl::string_view kScheme = "bearer ";
  if (value.size() <= kScheme.size() ||
      !absl::EqualsIgnoreCase(value.substr(0, kScheme.size()), kScheme)) {
    return std::nullopt;
  }
  absl::string_view token = absl::StripAsciiWhitespace(value.substr(kScheme.size()));
  if (token.empty()) return std::nullopt;
  return std::string(token);
}

bool ConstantTimeEquals(absl::string_view a, absl::string_view b) {
  // Runs over the longer length whatever the contents; the lengths differing
  // is folded in, not returned early.
  const size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  // volatile: keep the compiler from turning the loop into an early exit.
  volatile unsigned char result = diff;
  return result == 0;
}

void TokenStore::Replace(std::vector<TokenEntry> entries) {
  auto next = std::make_shared<const std::vector<TokenEntry>>(std::move(entries));
  std::lock_guard<std::mutex> lock(mu_);
  entries_ = std::move(next);
}

std::optional<ClientIdentity> TokenStore::Lookup(absl::string_view token) const {
  std::shared_ptr<const std::vector<TokenEntry>> entries;
  {
    std::lock_guard<std::mutex> lock(mu_);
    entries = entries_;
  }
  const TokenEntry* found = nullptr;
  for (const TokenEntry& entry : *entries) {  // no early exit
    if (ConstantTimeEquals(entry.token, token)) found = &entry;
  }
  if (found == nullptr) return std::nullopt;
  return found->client;
}

size_t TokenStore::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_->size();
}

bool ClientLimiter::TryAdmit(const ClientIdentity& client, uint32_t* in_server) {
  const ClientLimits& limits = client.limits;
  std::lock_guard<std::mutex> lock(mu_);
  uint32_t& jobs = jobs_[client.name];
  if (limits.max_running != 0 || limits.max_queued != 0) {
    const uint64_t max = uint64_t{limits.max_running} + limits.max_queued;
    if (jobs >= max) {
      if (in_server != nullptr) *in_server = jobs;
      return false;
    }
  }
  ++jobs;
  return true;
}

void ClientLimiter::Release(const std::string& client_name) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(client_name);
  if (it == jobs_.end()) return;
  if (--it->second == 0) jobs_.erase(it);
}

uint32_t ClientLimiter::in_server(const std::string& client_name) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(client_name);
  return it == jobs_.end() ? 0 : it->second;
}

}  // namespace pocketing::server
