// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Input errors: every problem found in a config, each naming where it is (file:line:column,
// or the --set option it came from), the key path, what was expected and what was found.

#include <stdexcept>
#include <string>
#include <vector>

namespace ddpd::io {

struct ConfigIssue {
  std::string location;      // "configs/a.yaml:12:5", or "--set solver.method=x"
  std::string key;           // "solver.method"
  std::string message;       // "expected one of ddp, ilqr; found 'dpp'"
  int line = 0, column = 0;  // 1-based position in the file (0: none), for ordering
  std::string ToString() const;
};

// Thrown after a whole config has been read, with every issue found.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<ConfigIssue> issues);
  const std::vector<ConfigIssue>& issues() const { return issues_; }

 private:
  std::vector<ConfigIssue> issues_;
};

// Closest candidate by edit distance, or "" if none is close enough to suggest.
std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace ddpd::io
