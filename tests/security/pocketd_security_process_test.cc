// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The real pocketd and pocket binaries with TLS and tokens (what issue 25's
// "done when" asks): `pocket generate --server HOST:PORT --tls-ca ca.pem
// --token-file t` against a pocketd started with --tls-cert, --tls-key and
// --auth-tokens; a token revoked by SIGHUP; the plaintext warning. Every
// wait is bounded, every child reaped, the temporary directory removed.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "tests/integration/process_util.h"

#ifndef POCKETD_PATH
#error "POCKETD_PATH must name the pocketd binary"
#endif
#ifndef POCKET_PATH
#error "POCKET_PATH must name the pocket binary"
#endif

namespace pocketing::integration {
namespace {

using std::chrono::milliseconds;

constexpr char kToken[] = "frontend-token-0123456789";
constexpr char kOtherToken[] = "other-token-0123456789ab";

// WaitFor polls `condition` every 20 ms for at most `timeout`.
template <typename F>
bool WaitFor(F condition, milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return true;
}

class SecurityProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("pocketd-security-");
    const RunResult certs =
        RunCommand({"/bin/sh", MAKE_TEST_CERTS, dir_}, dir_, "certs", milliseconds(30000));
    ASSERT_TRUE(certs.exit.exited && certs.exit.code == 0) << certs.exit.Describe() << certs.err;
  }

  void TearDown() override {
    if (pocketd_.Running()) {
      pocketd_.Signal(SIGTERM);
      pocketd_.Wait(milliseconds(20000));
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  std::string Log() const { return ReadFileOrEmpty(Path("pocketd.log")); }

  // StartPocketd starts pocketd with `flags` and waits (at most 20 s) for its
  // port file; returns the port.
  std::string StartPocketd(std::vector<std::string> flags) {
    const std::string port_file = Path("pocketd.port");
    std::vector<std::string> argv = {POCKETD_PATH, "--port-file=" + port_file, "--workers=2"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    EXPECT_TRUE(pocketd_.Start(argv, Path("pocketd.out"), Path("pocketd.log")));
    std::string port;
    EXPECT_TRUE(WaitFor(
        [&] {
          port = ReadFileOrEmpty(port_file);
          return !port.empty() || !pocketd_.Running();
        },
        milliseconds(20000)))
        << Log();
    if (!port.empty()) port.erase(port.find_last_not_of('\n') + 1);
    return port;
  }

  RunResult Pocket(const std::vector<std::string>& args, const std::string& tag) {
    std::vector<std::string> argv = {POCKET_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv, dir_, tag, milliseconds(60000));
  }

  std::string dir_;
  ChildProcess pocketd_;
};

TEST_F(SecurityProcessTest, PocketGeneratesOverTlsWithATokenAndSighupRevokesIt) {
  WriteTextFile(Path("tokens"), std::string(kToken) + " frontend max_running=2\n");
  WriteTextFile(Path("token"), std::string(kToken) + "\n");
  const std::string port =
      StartPocketd({"--listen=127.0.0.1:0", "--tls-cert=" + Path("server.pem"),
                    "--tls-key=" + Path("server.key"), "--auth-tokens=" + Path("tokens")});
  ASSERT_FALSE(port.empty()) << Log();
  const std::string server = "localhost:" + port;
  const std::vector<std::string> tls = {"--server",     server,      "--tls-ca",
                                        Path("ca.pem"), "--retries", "0"};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };

  const RunResult generate =
      Pocket(with({"generate", "--input",
                   std::string(POCKETING_SOURCE_DIR) + "/examples/fig10_two_islands.json",
                   "--output", Path("out.jsonl"), "--token-file", Path("token")},
                  tls),
             "generate");
  EXPECT_TRUE(generate.exit.exited && generate.exit.code == 0)
      << generate.exit.Describe() << generate.err;
  EXPECT_NE(ReadFileOrEmpty(Path("out.jsonl")).find("\"summary\""), std::string::npos);

  // The token from the environment.
  const RunResult env = RunCommand(
      with({"/usr/bin/env", std::string("POCKETING_TOKEN=") + kToken, POCKET_PATH, "info"}, tls),
      dir_, "env", milliseconds(30000));
  EXPECT_TRUE(env.exit.exited && env.exit.code == 0) << env.exit.Describe() << env.err;

  // No token: the message says it is the token.
  const RunResult none = Pocket(with({"info"}, tls), "none");
  EXPECT_EQ(none.exit.code, 1) << none.err;
  EXPECT_NE(none.err.find("token refused"), std::string::npos) << none.err;
  EXPECT_NE(none.err.find("UNAUTHENTICATED"), std::string::npos) << none.err;

  // No TLS: the message says to give --tls-ca.
  const RunResult plain = Pocket(
      {"info", "--server", server, "--token-file", Path("token"), "--retries", "0"}, "plain");
  EXPECT_EQ(plain.exit.code, 1) << plain.err;
  EXPECT_NE(plain.err.find("--tls-ca"), std::string::npos) << plain.err;

  // A CA file that is not one: a usage error naming the flag.
  const RunResult bad_ca =
      Pocket({"info", "--server", server, "--tls-ca", Path("token"), "--retries", "0"}, "bad_ca");
  EXPECT_EQ(bad_ca.exit.code, 2) << bad_ca.err;
  EXPECT_NE(bad_ca.err.find("--tls-ca="), std::string::npos) << bad_ca.err;

  // Revoked by SIGHUP.
  WriteTextFile(Path("tokens"), std::string(kOtherToken) + " other\n");
  ASSERT_TRUE(pocketd_.Signal(SIGHUP));
  ASSERT_TRUE(WaitFor([&] { return Log().find("SIGHUP: 1 tokens loaded") != std::string::npos; },
                      milliseconds(20000)))
      << Log();
  const RunResult revoked = Pocket(with({"info", "--token-file", Path("token")}, tls), "revoked");
  EXPECT_EQ(revoked.exit.code, 1) << revoked.err;
  EXPECT_NE(revoked.err.find("token refused"), std::string::npos) << revoked.err;

  // A bad file on SIGHUP keeps the tokens in use, and pocketd serves on.
  WriteTextFile(Path("tokens"), "oops\n");
  ASSERT_TRUE(pocketd_.Signal(SIGHUP));
  ASSERT_TRUE(WaitFor([&] { return Log().find("the tokens in use are kept") != std::string::npos; },
                      milliseconds(20000)))
      << Log();
  WriteTextFile(Path("other"), std::string(kOtherToken) + "\n");
  const RunResult other = Pocket(
      {"health", "--server", server, "--tls-ca", Path("ca.pem"), "--timeout", "20"}, "other");
  EXPECT_EQ(other.exit.code, 0) << other.err;
  const RunResult other_info = Pocket(with({"info", "--token-file", Path("other")}, tls), "oi");
  EXPECT_EQ(other_info.exit.code, 0) << other_info.err;

  const std::string log = Log();
  EXPECT_NE(log.find("client=frontend"), std::string::npos) << log;
  EXPECT_EQ(log.find(kToken), std::string::npos) << "the log holds a token";
  EXPECT_EQ(log.find(kOtherToken), std::string::npos) << "the log holds a token";
  EXPECT_EQ(log.find("plaintext"), std::string::npos) << log;

  ASSERT_TRUE(pocketd_.Signal(SIGTERM));
  const ExitReport exit = pocketd_.Wait(milliseconds(30000));
  EXPECT_TRUE(exit.exited && exit.code == 0) << exit.Describe();
}

TEST_F(SecurityProcessTest, PlaintextOffLoopbackWarnsAndBadFlagsAreRefused) {
  const std::string port = StartPocketd({"--listen=0.0.0.0:0"});
  ASSERT_FALSE(port.empty()) << Log();
  EXPECT_TRUE(
      WaitFor([&] { return Log().find("plaintext on") != std::string::npos; }, milliseconds(5000)))
      << Log();
  ASSERT_TRUE(pocketd_.Signal(SIGTERM));
  EXPECT_EQ(pocketd_.Wait(milliseconds(30000)).code, 0);

  WriteTextFile(Path("bad-tokens"), "0123456789abcdef0123 name/with/slash\n");
  for (const std::vector<std::string>& flags : std::vector<std::vector<std::string>>{
           {"--tls-cert=" + Path("server.pem")},
           {"--tls-cert=" + Path("server.pem"), "--tls-key=" + Path("nope.key")},
           {"--auth-tokens=" + Path("bad-tokens")},
       }) {
    std::vector<std::string> argv = {POCKETD_PATH, "--listen=127.0.0.1:0"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    const RunResult r = RunCommand(argv, dir_, "bad", milliseconds(20000));
    EXPECT_TRUE(r.exit.exited && r.exit.code == 1) << r.exit.Describe() << r.err;
    EXPECT_NE(r.err.find("cannot start: --"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("0123456789abcdef0123"), std::string::npos) << r.err;
  }
}

TEST_F(SecurityProcessTest, AuthHealthAsksPocketHealthForTheToken) {
  WriteTextFile(Path("tokens"), std::string(kToken) + " frontend\n");
  WriteTextFile(Path("token"), std::string(kToken) + "\n");
  // --auth-health alone, followed by another flag it must not swallow.
  const std::string port = StartPocketd({"--listen=127.0.0.1:0", "--auth-health",
                                         "--auth-tokens=" + Path("tokens"), "--log-format=json"});
  ASSERT_FALSE(port.empty()) << Log();
  const std::string server = "127.0.0.1:" + port;
  const RunResult none = Pocket({"health", "--server", server, "--timeout", "20"}, "none");
  EXPECT_EQ(none.exit.code, 1) << none.err;
  EXPECT_NE(none.err.find("UNAUTHENTICATED"), std::string::npos) << none.err;
  const RunResult with = Pocket(
      {"health", "--server", server, "--timeout", "20", "--token-file", Path("token")}, "with");
  EXPECT_EQ(with.exit.code, 0) << with.err;
  EXPECT_NE(with.out.find("SERVING"), std::string::npos) << with.out;
  const std::string log = Log();
  EXPECT_NE(log.find("health and reflection need one too"), std::string::npos) << log;
  EXPECT_EQ(log.find(kToken), std::string::npos) << "the log holds the token";
  ASSERT_TRUE(pocketd_.Signal(SIGTERM));
  EXPECT_EQ(pocketd_.Wait(milliseconds(30000)).code, 0);

  // Without --auth-tokens, and with bad values: refused, naming the flag.
  for (const auto& [flags, code, want] :
       std::vector<std::tuple<std::vector<std::string>, int, std::string>>{
           {{"--auth-health"}, 1, "--auth-health needs --auth-tokens"},
           {{"--auth-health=maybe"}, 2, "--auth-health=maybe"},
           {{"--log-format=xml"}, 2, "--log-format=xml"},
       }) {
    std::vector<std::string> argv = {POCKETD_PATH, "--listen=127.0.0.1:0"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    const RunResult r = RunCommand(argv, dir_, "bad", milliseconds(20000));
    EXPECT_TRUE(r.exit.exited && r.exit.code == code) << r.exit.Describe() << r.err;
    EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace pocketing::integration
