// SPDX-License-Identifier: BSD-3-Clause
// `ddpd check` through the binary: every shipped problem config passes (exit 0) with its table,
// and bad input is exit 2.

#include <catch2/catch.hpp>
#include <filesystem>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

TEST_CASE("ddpd check passes on every shipped problem config") {
  for (const auto& entry : fs::directory_iterator(cli::kSource + "/configs")) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".yaml" || name.rfind("train_", 0) == 0) continue;
    INFO(name);
    // From the source directory: configs name data/... relative to it, as the README's tour runs
    // them.
    const std::string command = "cd '" + cli::kSource + "' && " + DDPD_BINARY + " check " +
                                entry.path().string() + " --points 1 -q > /dev/null";
    CHECK(std::system(command.c_str()) == 0);
  }
}

TEST_CASE("ddpd check prints a table and a verdict; a bad config is exit 2") {
  cli::TempDir dir;
  const fs::path out = dir.path / "out.txt";
  const std::string command =
      std::string(DDPD_BINARY) + " check " + cli::Config("cstr_paper.yaml") + " > " + out.string();
  REQUIRE(std::system(command.c_str()) == 0);
  const std::string text = cli::Read(out);
  for (const char* block : {"f_x[j=0]", "f_x[j=10]", "f_u", "lambda.f_zz", "L_x", "L_uu", "L_N,xx"})
    CHECK(text.find(block) != std::string::npos);
  CHECK(text.find("all 11 blocks agree") != std::string::npos);
  CHECK(cli::Run("check " + cli::Config("cstr_paper.yaml") + " --set model.type=nope") == 2);
}
