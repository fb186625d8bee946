// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Input errors: every problem found in a config, each naming where it is (file:line:column,
// or the --set option it came from), the key path, what was expected and what was found.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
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

// User text as an error message quotes it: at most max_bytes of it (never cutting a UTF-8
// character), control characters and bytes that are not UTF-8 escaped (\0, \n, \x1b, ...),
// and when cut, "… (N bytes)" after it. Every message that echoes an input uses it, so that a
// 50 MB CSV cell or a key name with a NUL or a terminal escape never reaches the terminal whole.
inline constexpr std::size_t kMaxExcerptBytes = 80;
std::string Excerpt(std::string_view text, std::size_t max_bytes = kMaxExcerptBytes);
// The same in single quotes: 'text' or 'text…' (N bytes).
std::string Quoted(std::string_view text, std::size_t max_bytes = kMaxExcerptBytes);

// Closest candidate by edit distance, or "" if none is close enough to suggest.
std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace ddpd::io
