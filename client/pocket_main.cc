// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocket: the command-line client. See client/pocket_cli.h and `pocket --help`.

#include <unistd.h>

#include <iostream>
#include <string>
#include <vector>

#include "client/pocket_cli.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  absl::StatusOr<pocketing::client::PocketInvocation> invocation =
      pocketing::client::ParsePocketArgs(args);
  if (!invocation.ok()) {
    std::cerr << "pocket: " << invocation.status().message() << "\n";
    return pocketing::client::kPocketExitUsage;
  }
  return pocketing::client::RunPocket(*invocation, std::cout, std::cerr, isatty(2) == 1);
}
