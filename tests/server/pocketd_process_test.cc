// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The pocketd binary as an operator runs it: --help, a port file for port 0,
// a job, and SIGTERM draining to exit status 0 with the job finished.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/server_test_util.h"

#ifndef POCKETD_PATH
#error "POCKETD_PATH must name the pocketd binary"
#endif

namespace pocketing::server {
namespace {

using std::chrono::milliseconds;

struct Child {
  pid_t pid = -1;
};

// Spawn starts pocketd with `args`, its stderr to `log` and stdout to `out`.
Child Spawn(const std::vector<std::string>& args, const std::string& log, const std::string& out) {
  std::vector<std::string> argv_storage = {POCKETD_PATH};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  Child child;
  child.pid = fork();
  if (child.pid == 0) {
    const int err = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int std_out = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(err, 2);
    dup2(std_out, 1);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return child;
}

// WaitExit waits up to `timeout` for the child; returns its exit status or
// -1 (then kills it).
int WaitExit(Child& child, milliseconds timeout) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(child.pid, &status, WNOHANG);
    if (r == child.pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (std::chrono::steady_clock::now() > give_up) {
      kill(child.pid, SIGKILL);
      waitpid(child.pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// TempFileRemover removes, after each test, the files TempPath named for it.
class TempFileRemover : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo&) override {
    for (const std::string& path : paths_) std::remove(path.c_str());
    paths_.clear();
  }
  std::vector<std::string> paths_;
};

TempFileRemover& Remover() {
  static TempFileRemover* remover = [] {
    auto* r = new TempFileRemover;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(r);
    return r;
  }();
  return *remover;
}

// TempPath returns a path in the test temp dir for this process, removed
// when the test ends.
std::string TempPath(const std::string& name) {
  std::string path =
      ::testing::TempDir() + "pocketd_process_test_" + std::to_string(getpid()) + "_" + name;
  Remover().paths_.push_back(path);
  return path;
}

TEST(PocketdProcessTest, HelpDocumentsTheFlagsAndExitsZero) {
  const std::string out = TempPath("help.out"), log = TempPath("help.log");
  Child child = Spawn({"--help"}, log, out);
  ASSERT_EQ(WaitExit(child, milliseconds(10000)), 0);
  const std::string help = ReadFile(out);
  for (const char* flag :
       {"--listen", "--workers", "--queue", "--max-grid-nodes", "--grace", "--log-level"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
  }
}

TEST(PocketdProcessTest, BadFlagExitsTwo) {
  const std::string out = TempPath("bad.out"), log = TempPath("bad.log");
  Child child = Spawn({"--workers=lots"}, log, out);
  EXPECT_EQ(WaitExit(child, milliseconds(10000)), 2);
  EXPECT_NE(ReadFile(log).find("--workers"), std::string::npos);
}

TEST(PocketdProcessTest, ServesThenDrainsOnSigtermAndExitsZero) {
  const std::string port_file = TempPath("port"), log = TempPath("serve.log"),
                    out = TempPath("serve.out");
  unlink(port_file.c_str());
  Child child = Spawn({"--listen=127.0.0.1:0", "--workers=1", "--queue=2", "--grace=20",
                       "--port-file=" + port_file},
                      log, out);
  ASSERT_TRUE(testing::WaitUntil([&] { return !ReadFile(port_file).empty(); }, milliseconds(15000)))
      << ReadFile(log);
  const int port = std::stoi(ReadFile(port_file));
  ASSERT_GT(port, 0);
  const std::string address = "127.0.0.1:" + std::to_string(port);
  EXPECT_NE(ReadFile(log).find("listening on " + address), std::string::npos) << ReadFile(log);

  // A job that is still streaming when SIGTERM arrives finishes.
  auto stub = v1::PocketingService::NewStub(testing::SlowReaderChannel(address));
  v1::GenerateToolpathRequest request = testing::RectangleRequest(100, 20, 0.5, 0.5, 0.05);
  request.set_label("drained");
  testing::OpenStream stream(*stub, request);
  v1::GenerateToolpathResponse accepted;
  ASSERT_TRUE(stream.Read(&accepted));
  ASSERT_TRUE(accepted.has_accepted());
  ASSERT_EQ(kill(child.pid, SIGTERM), 0);
  ASSERT_TRUE(testing::WaitUntil(
      [&] { return ReadFile(log).find("draining") != std::string::npos; }, milliseconds(10000)));
  const testing::StreamResult rest = stream.ReadAll();
  EXPECT_TRUE(rest.status.ok()) << rest.status.error_message();
  ASSERT_FALSE(rest.events.empty());
  EXPECT_TRUE(rest.events.back().has_summary());
  EXPECT_EQ(WaitExit(child, milliseconds(20000)), 0);

  // One start and one end line for the job, with its id, label and status.
  const std::string text = ReadFile(log);
  const std::string id = accepted.accepted().job_id();
  EXPECT_NE(text.find("job " + id + " start client=- label=\"drained\""), std::string::npos)
      << text;
  EXPECT_NE(text.find("job " + id + " end status=OK client=- label=\"drained\""), std::string::npos)
      << text;
  unlink(port_file.c_str());
}

}  // namespace
}  // namespace pocketing::server
