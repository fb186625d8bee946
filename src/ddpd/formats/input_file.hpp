// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reading a text input (a config, a --policy result.json, an initial controls CSV, a weights
// file) with bounds: it must be a regular file (a directory, FIFO or device is rejected by its
// type, so /dev/zero is never read until memory runs out and a FIFO never blocks), and at most
// kMaxInputFileBytes long (docs/outputs.md, "Resource limits").

#include <cstdint>
#include <stdexcept>
#include <string>

namespace ddpd::io {

inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{256} << 20;  // 256 MiB

struct InputText {
  std::string text;
  std::string error;  // "" when read; else what is wrong, e.g. "is a directory; expected ..."
};

// The input could not be read because the system failed, not because of the input: out of file
// descriptors (EMFILE, ENFILE) or memory, a device error (output/output_directory.hpp,
// IsSystemFailure). Not a ConfigError: the commands let it through to exit code 1, where a bad
// input is 2.
class InputIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// expected: what the file should be ("a YAML config file"), for the messages; what: its name in
// "cannot open the ..." ("config file"). A failure to open or read it that is the system's
// (IsSystemFailure) throws InputIoError naming path; any other problem is returned in error.
InputText ReadInputText(const std::string& path, const std::string& expected,
                        const std::string& what);

// The first bytes (at most limit) of a regular file, "" if it is not one or cannot be read:
// enough to recognise a file's kind without reading a large one whole. error (if given) is set
// to the errno of a failure to open or read it, else 0: "cannot be read" may be the system's
// failure (EMFILE), which is no sign of what the file holds.
std::string ReadPrefix(const std::string& path, std::size_t limit, int* error = nullptr);

}  // namespace ddpd::io
