// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Output safety for the result directories of solve and simulate (docs/outputs.md, "Output
// safety").
//
// Files are written into a hidden staging directory beside the target (.NAME.partial-PID) and
// renamed into place at the end, so a failed or interrupted run leaves the previous result
// (or nothing) and never a partial one. A previous result is swapped with the new one in one
// step (renameat2 RENAME_EXCHANGE) where the file system supports it, so a reader of the target
// never finds it missing; elsewhere it is moved aside first. Every result directory holds a
// manifest
// (.ddpd-manifest) listing the files ddpd wrote into it (scripts/plot.py adds its figures).
// An existing directory is replaced only if it is empty or a ddpd result: every entry is a
// regular file named on its manifest (no subdirectory, no link, no other name). The rule is
// checked before the run and again at the moment of replacing, under an advisory lock
// (flock) on the parent directory that serialises every ddpd writer there; staging
// directories of ddpd processes that no longer exist are removed under the same lock.
//
// Paths are resolved once (absolute, trailing '/' and '.' dropped, symbolic links and '..'
// resolved as the system does) and the check and the writer use that same path.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ddpd/output/text_sink.hpp"

namespace ddpd::io {

inline constexpr const char* kManifestName = ".ddpd-manifest";

// The directory or file path as it will be written: absolute, normalised, links resolved.
// Throws OutputRefused for an empty path.
std::filesystem::path ResolveOutputPath(const std::string& path);

// The run may not write its result: refused before the run, or at the moment of replacing.
// The commands map it to exit code 2.
class OutputRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The output could not be judged or written because the system failed, not because something
// is in the way: out of file descriptors or memory, a full disk, a device error. The commands
// map it, as any std::runtime_error, to exit code 1, where OutputRefused is 2.
class OutputIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether errno value error_number is such a failure of the system (EMFILE, ENFILE, ENOSPC,
// EDQUOT, EIO, ENOMEM, ...) rather than a property of the path (ENOENT, EACCES, ENOTDIR, ...).
bool IsSystemFailure(int error_number);

// An input of the run (kind, path), e.g. ("policy", "out/a/result.json").
using InputFile = std::pair<std::string, std::string>;

// "" if writing output (a directory replaced as a whole, or a file) replaces or removes none of
// inputs, else why not.
std::string CheckOutputSparesInputs(const std::string& output,
                                    const std::vector<InputFile>& inputs);

// "" if the names a writer makes for target fit the system's limits, else why not: every
// component of target's path at most the file system's name limit (NAME_MAX, 255 bytes), the
// staging name "." + NAME + staging_suffix + PID too (PID: up to 7 digits, Linux's limit), and
// the staged path plus "/" + inner (the longest file written inside a staged directory; "" for
// a single file) at most PATH_MAX - 1. Checked before the run: the system refuses such a name
// only when it is created, which is after the solve.
std::string CheckOutputNameLengths(const std::filesystem::path& target,
                                   const std::string& staging_suffix,
                                   const std::string& inner = "");

// "" if directory may receive results (and spares inputs), else why not. Throws OutputIoError
// when the system fails while looking (IsSystemFailure): that is no reason to refuse.
std::string CheckOutputDirectory(const std::string& directory,
                                 const std::vector<InputFile>& inputs = {});

// What happened beyond success: e.g. the previous result could not be removed completely.
struct WriteReport {
  std::string warning;
};

// (file name, contents) pairs, plain names (no '/'). Throws OutputRefused if the target stopped
// being replaceable during the run (the new result is then kept beside it, and the message
// says where), std::runtime_error on an I/O failure (the target is left as it was).
WriteReport WriteFilesAtomically(const std::string& directory,
                                 const std::vector<std::pair<std::string, std::string>>& files);
// The same with each file's contents streamed by its producer into the staged file (a large
// result is never held as text in memory).
WriteReport WriteFilesAtomically(const std::string& directory,
                                 const std::vector<std::pair<std::string, FileProducer>>& files);

// Holds flock(LOCK_EX) on a directory for its lifetime (no lock file is left behind).
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::filesystem::path& directory);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// The lock of a run that fills one directory with several results for its whole length (ddpd
// sweep's -o DIR): the file DIR/.ddpd-sweep.lock, held with flock(LOCK_EX) and holding the
// holder's process id, created and removed under DirectoryLock(DIR). A second holder is refused
// at once: OutputRefused naming the holder's pid. A lock file left by a killed or interrupted
// holder is taken over (its flock ended with the process). Throws OutputIoError when the system
// fails, OutputRefused when the lock file's path is not a regular file.
inline constexpr const char* kSweepLockName = ".ddpd-sweep.lock";
class SweepLock {
 public:
  explicit SweepLock(const std::filesystem::path& directory);
  ~SweepLock();  // removes the lock file
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// Removes the hidden siblings of target whose names are "." + target name + one of suffixes +
// a process id, if that process no longer exists and the entry is what ddpd left there (a
// directory of regular files with ddpd's names, or a regular file). Call under DirectoryLock.
void RemoveStaleStaging(const std::filesystem::path& target,
                        const std::vector<std::string>& suffixes);

}  // namespace ddpd::io
