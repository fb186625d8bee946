#pragma once
// Reading a text input (a config, a --policy result.json, an initial controls CSV, a weights
// file) with bounds: it must be a regular file (a directory, FIFO or device is rejected by its
// type, so /dev/zero is never read until memory runs out and a FIFO never blocks), and at most
// kMaxInputFileBytes long (README "Outputs": the caps).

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
// enough to recognise a file's kind without reading a large one whole.
std::string ReadPrefix(const std::string& path, std::size_t limit);

}  // namespace ddpd::io
