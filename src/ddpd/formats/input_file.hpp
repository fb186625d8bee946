// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reading a text input (a config, a --policy result.json, an initial controls CSV, a weights
// file) with bounds: it must be a regular file (a directory, FIFO or device is rejected by its
// type, so /dev/zero is never read until memory runs out and a FIFO never blocks), and at most
// kMaxInputFileBytes long (docs/outputs.md, "Resource limits").

#include <cstdint>
#include <string>

namespace ddpd::io {

inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{256} << 20;  // 256 MiB

struct InputText {
  std::string text;
  std::string error;  // "" when read; else what is wrong, e.g. "is a directory; expected ..."
};

// expected: what the file should be ("a YAML config file"), for the messages; what: its name in
// "cannot open the ..." ("config file").
InputText ReadInputText(const std::string& path, const std::string& expected,
                        const std::string& what);

// The first bytes (at most limit) of a regular file, "" if it is not one or cannot be read:
// enough to recognise a file's kind without reading a large one whole. error (if given) is set
// to the errno of a failure to open or read it, else 0: "cannot be read" may be the system's
// failure (EMFILE), which is no sign of what the file holds.
std::string ReadPrefix(const std::string& path, std::size_t limit, int* error = nullptr);

}  // namespace ddpd::io
