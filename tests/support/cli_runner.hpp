// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared helpers of the CLI tests: a scratch directory per test, running the ddpd binary
// (DDPD_BINARY, defined by tests/CMakeLists.txt) through the shell, and reading files back.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cli {

namespace fs = std::filesystem;

inline const std::string kSource = DDPD_SOURCE_DIR;

inline std::string Config(const std::string& name) { return kSource + "/configs/" + name; }

// A fresh directory under the system temp dir, removed with everything in it at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("ddpd_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  static inline int counter = 0;
};

// `ddpd ARGS`, output discarded (or stderr to stderr_file); the exit code, -1 if it did not exit.
inline int Run(const std::string& args, const std::string& stderr_file = "") {
  const std::string err = stderr_file.empty() ? "/dev/null" : "'" + stderr_file + "'";
  const std::string command = std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>" + err;
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void Write(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace cli
