// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Output safety for single-file outputs (the weights file of `ddpd train`, the CSV of
// `ddpd bench`): the file is written beside its target (.NAME.tmp-PID) and renamed over it,
// under the same advisory lock on the parent directory as result directories
// (output_directory.hpp), after checking again that the target may be replaced. An existing
// target is replaced only if it is a regular file of the output's own kind, decided from a
// bounded prefix (never by reading a large file whole, never by opening a FIFO for reading).

#include <functional>
#include <string>
#include <vector>

#include "ddpd/output/output_directory.hpp"

namespace ddpd::io {

// Bytes of an existing file looked at to decide whether it is ours.
inline constexpr std::size_t kOutputPrefixBytes = 4096;

// "" if path may receive the file, else why not. is_ours(prefix) says whether an existing
// regular file with this prefix is of the output's kind (kind names it in the messages, e.g.
// "a ddpd weights file"). inputs: files of the run that the output must not replace. A link
// that leads nowhere is refused (never replaced by the file). Throws OutputIoError when the
// system fails while looking (output_directory.hpp).
std::string CheckOutputFile(const std::string& path,
                            const std::function<bool(const std::string&)>& is_ours,
                            const std::string& kind, const std::vector<InputFile>& inputs = {});

// Writes text to path atomically; check() ("" = may replace) runs again under the lock right
// before the rename. Throws OutputRefused (nothing changed) or std::runtime_error.
void WriteFileAtomically(const std::string& path, const std::string& text,
                         const std::function<std::string()>& check);

// Removes the file at path, if there is one, under the same lock after check() ("" = may
// replace) said again that it is of its kind: an output that describes others (ddpd sweep's
// table) is gone before they change. Throws OutputRefused (nothing removed) or OutputIoError.
void RemoveOutputFile(const std::string& path, const std::function<std::string()>& check);

}  // namespace ddpd::io
