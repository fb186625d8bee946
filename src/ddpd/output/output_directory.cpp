// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/output_directory.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>  // renameat2
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "ddpd/formats/input_file.hpp"
#include "ddpd/output/deferred_signals.hpp"

namespace ddpd::io {
namespace fs = std::filesystem;
namespace {

// The first line of every manifest; a file without it is not a manifest.
constexpr const char* kManifestHeader = "ddpd output manifest 1";
constexpr std::uintmax_t kMaxManifestBytes = 1 << 20;

// Every name ddpd itself writes into a result or staging directory.
const std::set<std::string>& OwnFiles() {
  static const std::set<std::string> files{
      "result.json", "trajectory.csv", "iterations.csv", "feedforward.csv", "gains.csv",  // solve
      "past_gains.csv",   // solve, a model with past controls in its state (at most 15 bytes,
                          // as the longest name, so the path length limits stay)
      "constraints.csv",  // solve, a problem with constraints (15 bytes)
      "samples.csv", "stats.csv", "summary.json", kManifestName};  // simulate
  return files;
}

// The longest of them: a staged directory must have room for it.
std::string LongestOwnFile() {
  std::string longest;
  for (const std::string& name : OwnFiles())
    if (name.size() > longest.size()) longest = name;
  return longest;
}

bool PlainName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

// lstat's view: links are not followed (a link to a file is not a regular file here).
fs::file_status Status(const fs::path& path) {
  std::error_code ignored;
  return fs::symlink_status(path, ignored);
}

[[noreturn]] void ThrowSystemFailure(const std::string& what, int error_number) {
  throw OutputIoError(what + ": " + std::strerror(error_number));
}

// The names on dir's manifest, or false if it has none (or not a readable one). Throws
// OutputIoError if the system fails to read it: a result whose manifest cannot be opened for
// want of a descriptor is still a result.
bool ReadManifest(const fs::path& dir, std::set<std::string>& names) {
  const fs::path manifest = dir / kManifestName;
  std::error_code error;
  if (!fs::is_regular_file(Status(manifest))) return false;
  if (fs::file_size(manifest, error) > kMaxManifestBytes || error) return false;
  int read_error = 0;
  std::istringstream in(ReadPrefix(manifest.string(), kMaxManifestBytes, &read_error));
  if (IsSystemFailure(read_error))
    ThrowSystemFailure("cannot read " + manifest.string(), read_error);
  std::string line;
  if (!std::getline(in, line) || line != kManifestHeader) return false;
  while (std::getline(in, line))
    if (PlainName(line)) names.insert(line);
  names.insert(kManifestName);
  return true;
}

std::string Refusal(const fs::path& dir, const std::string& what) {
  return dir.string() + " " + what +
         "; ddpd replaces a directory as a whole, and only an empty one or one holding nothing but "
         "the files "
         "on its " +
         kManifestName + " (a ddpd result), so choose another one (-o DIR) or remove it";
}

// "" if dir may be replaced: it does not exist, is empty (unless require_result), or is a ddpd
// result (every entry a regular file named on its manifest).
std::string WhyNotReplaceable(const fs::path& dir, bool require_result) {
  const fs::file_status status = Status(dir);
  if (!fs::exists(status)) return "";
  if (fs::is_symlink(status))
    return dir.string() + " is a symbolic link that leads nowhere; refusing to write there";
  if (!fs::is_directory(status)) return dir.string() + " exists and is not a directory";
  std::error_code error;
  std::set<std::string> listed;
  const bool has_manifest = ReadManifest(dir, listed);
  bool empty = true;
  for (fs::directory_iterator entry(dir, error), end; !error && entry != end;
       entry.increment(error)) {
    empty = false;
    const std::string name = entry->path().filename().string();
    const fs::file_status s = Status(entry->path());
    if (!has_manifest)
      return Refusal(dir, "holds '" + name + "' and no " + std::string(kManifestName) +
                              " (not a ddpd result)");
    if (fs::is_directory(s)) return Refusal(dir, "holds the directory '" + name + "'");
    if (!fs::is_regular_file(s))
      return Refusal(dir, "holds '" + name + "', which is not a regular file");
    if (!listed.count(name))
      return Refusal(dir, "holds '" + name + "', which ddpd did not write (not on its manifest)");
  }
  if (error && IsSystemFailure(error.value()))
    ThrowSystemFailure("cannot read " + dir.string(), error.value());
  if (error) return "cannot read " + dir.string() + ": " + error.message();
  if (empty && require_result)
    return Refusal(dir, "is the current directory and not a ddpd result");
  return "";
}

bool IsCurrentDirectory(const fs::path& dir) {
  std::error_code error;
  const fs::path here = fs::canonical(fs::current_path(error), error);
  return !error && here == dir;
}

std::string WhyNotTarget(const fs::path& target) {
  if (target == target.root_path() || !target.has_filename())
    return target.string() + " is the root directory";
  return WhyNotReplaceable(target, IsCurrentDirectory(target));
}

void WriteFile(const fs::path& path, const FileProducer& produce) {
  TextSink sink(path.string());
  produce(sink);
  sink.Close();
}

// Removes a result directory, its manifest last: if this stops half way, what is left is still
// recognisable as ddpd's and the next run removes it.
std::string RemoveResultDirectory(const fs::path& dir) {
  std::error_code error;
  std::vector<fs::path> entries;
  for (fs::directory_iterator entry(dir, error), end; !error && entry != end;
       entry.increment(error))
    if (entry->path().filename() != kManifestName) entries.push_back(entry->path());
  if (error) return error.message();
  for (const auto& path : entries)
    if (!fs::remove(path, error) && error) return path.string() + ": " + error.message();
  if (!fs::remove(dir / kManifestName, error) && error) return error.message();
  if (!fs::remove(dir, error) && error) return error.message();
  return "";
}

bool ProcessExists(long pid) {
  return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

// Digits of the largest process id (Linux's PID_MAX_LIMIT is 2^22 = 4194304): the staging
// names end in the writer's pid, so their length is judged for the longest one, not this run's.
constexpr std::size_t kMaxPidDigits = 7;

// The longest name a file on the file system holding path (or its nearest existing ancestor)
// may have.
std::size_t NameMax(fs::path path) {
  std::error_code error;
  while (!path.empty() && !fs::exists(path, error) && path != path.parent_path())
    path = path.parent_path();
  const long limit = path.empty() ? -1 : ::pathconf(path.c_str(), _PC_NAME_MAX);
  return limit > 0 ? static_cast<std::size_t>(limit) : NAME_MAX;
}

// Swaps the directories at a and b in one step (Linux's renameat2 RENAME_EXCHANGE), so that
// neither path is ever missing; false, with nothing changed, where the system or the file system
// does not support it (the caller then renames in two steps). Throws on any other failure.
bool ExchangePaths(const fs::path& a, const fs::path& b) {
#if defined(__linux__) && defined(RENAME_EXCHANGE)
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return true;
  const int error = errno;
  if (error == EINVAL || error == ENOSYS || error == ENOTSUP || error == EOPNOTSUPP) return false;
  throw fs::filesystem_error("cannot exchange " + a.string() + " and " + b.string(), a, b,
                             std::error_code(error, std::generic_category()));
#else
  (void)a;
  (void)b;
  return false;
#endif
}

}  // namespace

bool IsSystemFailure(int error_number) {
  switch (error_number) {
    case EMFILE:
    case ENFILE:
    case ENOSPC:
    case EDQUOT:
    case EIO:
    case ENOMEM:
    case ENOBUFS:
    case EFBIG:
    case ENOLCK:
    case EAGAIN:
    case ESTALE:
      return true;
    default:
      return false;
  }
}

std::string CheckOutputNameLengths(const fs::path& target, const std::string& staging_suffix,
                                   const std::string& inner) {
  const std::size_t name_max = NameMax(target);
  for (const auto& part : target.relative_path()) {
    if (part.string().size() > name_max)
      return target.string() + ": the name '" + part.string() + "' is " +
             std::to_string(part.string().size()) +
             " bytes long; expected at most the file system's " + std::to_string(name_max) +
             " bytes per name; choose a shorter output path";
  }
  const std::string name = target.filename().string();
  const std::size_t staged_name = 1 + name.size() + staging_suffix.size() + kMaxPidDigits;
  if (staged_name > name_max)
    return target.string() + ": its last name is " + std::to_string(name.size()) +
           " bytes long; ddpd writes beside it as .NAME" + staging_suffix +
           "PID and renames that into place, which needs a NAME of at most " +
           std::to_string(name_max - (staged_name - name.size())) +
           " bytes (the file system's limit is " + std::to_string(name_max) +
           " per name); choose a shorter output name";
  const std::size_t staged_path = target.parent_path().string().size() + 1 + staged_name +
                                  (inner.empty() ? 0 : 1 + inner.size());
  if (staged_path > PATH_MAX - 1)
    return target.string() + ": the path is " + std::to_string(target.string().size()) +
           " bytes long; with ddpd's staging name beside it" +
           (inner.empty() ? "" : " and the files inside") +
           " it would exceed the system's limit of " + std::to_string(PATH_MAX - 1) +
           " bytes per path; choose a shorter output path";
  return "";
}

fs::path ResolveOutputPath(const std::string& path) {
  if (path.empty()) throw OutputRefused("the output path is empty");
  std::error_code error;
  const fs::path absolute = fs::absolute(path, error);
  if (error) throw OutputRefused("cannot resolve the output path " + path + ": " + error.message());
  fs::path cleaned;
  for (const auto& part : absolute)
    if (!part.empty() && part != ".") cleaned /= part;
  // The longest existing prefix is resolved by the system's rules (links, then '..'), the
  // rest lexically: exactly where the files will land.
  fs::path resolved = fs::weakly_canonical(cleaned, error);
  if (error) resolved = cleaned;
  resolved = resolved.lexically_normal();
  if (!resolved.has_filename() && resolved != resolved.root_path())
    resolved = resolved.parent_path();
  return resolved;
}

std::string CheckOutputDirectory(const std::string& directory,
                                 const std::vector<InputFile>& inputs) {
  try {
    if (std::string why = CheckOutputSparesInputs(directory, inputs); !why.empty()) return why;
    const fs::path target = ResolveOutputPath(directory);
    if (std::string why = CheckOutputNameLengths(target, ".partial-", LongestOwnFile());
        !why.empty())
      return why;
    // Under the writers' lock: a concurrent writer swaps the target in two renames, and between
    // them the target is missing (a listing taken before and a manifest read after would
    // disagree). Without a parent there is nothing to swap; one we cannot open fails the write.
    std::error_code error;
    if (fs::is_directory(target.parent_path(), error)) try {
        const DirectoryLock lock(target.parent_path());
        return WhyNotTarget(target);
      } catch (const std::runtime_error&) {
      }
    return WhyNotTarget(target);
  } catch (const OutputRefused& e) {
    return e.what();
  }
}

std::string CheckOutputSparesInputs(const std::string& output,
                                    const std::vector<InputFile>& inputs) {
  fs::path target;
  try {
    target = ResolveOutputPath(output);
  } catch (const OutputRefused& e) {
    return e.what();
  }
  for (const auto& [kind, path] : inputs) {
    if (path.empty()) continue;
    std::error_code error;
    const fs::path input = fs::weakly_canonical(fs::absolute(path, error), error);
    if (error) continue;
    // The input is the output, or inside the directory the output replaces.
    const auto [t, i] = std::mismatch(target.begin(), target.end(), input.begin(), input.end());
    if (t == target.end())
      return output + " would replace the " + kind + " " + path +
             " (an input of this run); choose another output";
  }
  return "";
}

DirectoryLock::DirectoryLock(const fs::path& directory) {
  fd_ = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0)
    throw std::runtime_error("cannot open " + directory.string() +
                             " to lock it: " + std::strerror(errno));
  while (::flock(fd_, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("cannot lock " + directory.string() + ": " + why);
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

SweepLock::SweepLock(const fs::path& directory) : path_(directory / kSweepLockName) {
  // Opened, locked and written under the writers' lock, and removed under it too: a second run
  // either finds the file held or makes its own, never an unlinked one.
  const DirectoryLock lock(directory);
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int error = errno;
    if (IsSystemFailure(error)) ThrowSystemFailure("cannot open " + path_.string(), error);
    throw OutputRefused(path_.string() + " cannot be opened as the sweep's lock file (" +
                        std::strerror(error) + "); remove it or choose another -o DIR");
  }
  struct stat status {};
  if (::fstat(fd_, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw OutputRefused(path_.string() +
                        " is not a regular file; it cannot be the sweep's lock file (remove it "
                        "or choose another -o DIR)");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char holder[32] = {};
    const ssize_t got = ::pread(fd_, holder, sizeof holder - 1, 0);
    std::string pid = got > 0 ? std::string(holder, static_cast<size_t>(got)) : "";
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) pid = "unknown";
    ::close(fd_);
    fd_ = -1;
    if (error != EWOULDBLOCK) ThrowSystemFailure("cannot lock " + path_.string(), error);
    throw OutputRefused(directory.string() + " is in use by another ddpd sweep (pid " + pid +
                        ", holding " + path_.string() +
                        "); wait for it to finish or choose another -o DIR");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::unlink(path_.c_str());
    ::close(fd_);
    fd_ = -1;
    ThrowSystemFailure("cannot write " + path_.string(), error);
  }
}

SweepLock::~SweepLock() {
  if (fd_ < 0) return;
  try {
    const DirectoryLock lock(path_.parent_path());
    ::unlink(path_.c_str());
  } catch (const std::exception&) {
    // Without the writers' lock the file stays: the next sweep takes it over.
  }
  ::close(fd_);
}

void RemoveStaleStaging(const fs::path& target, const std::vector<std::string>& suffixes) {
  const fs::path parent = target.parent_path();
  const std::string prefix = "." + target.filename().string();
  std::error_code error;
  std::vector<fs::path> stale;
  for (fs::directory_iterator entry(parent, error), end; !error && entry != end;
       entry.increment(error)) {
    const std::string name = entry->path().filename().string();
    for (const auto& suffix : suffixes) {
      const std::string head = prefix + suffix;
      if (name.size() <= head.size() || name.compare(0, head.size(), head) != 0) continue;
      const std::string digits = name.substr(head.size());
      if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
        continue;
      const long pid = std::stol(digits);
      if (pid != ::getpid() && !ProcessExists(pid)) stale.push_back(entry->path());
    }
  }
  for (const auto& path : stale) {
    const fs::file_status status = Status(path);
    if (fs::is_regular_file(status)) {
      fs::remove(path, error);
      continue;
    }
    if (!fs::is_directory(status)) continue;
    // Only what ddpd put there: regular files with ddpd's names or on the manifest.
    std::set<std::string> allowed = OwnFiles();
    ReadManifest(path, allowed);
    bool ours = true;
    for (fs::directory_iterator entry(path, error), end; !error && entry != end;
         entry.increment(error))
      ours = ours && fs::is_regular_file(Status(entry->path())) &&
             allowed.count(entry->path().filename().string());
    if (ours && !error) RemoveResultDirectory(path);
  }
}

WriteReport WriteFilesAtomically(const std::string& directory,
                                 const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::pair<std::string, FileProducer>> producers;
  for (const auto& [file, text] : files)
    producers.emplace_back(file, [&text = text](TextSink& sink) { sink.text() += text; });
  return WriteFilesAtomically(directory, producers);
}

WriteReport WriteFilesAtomically(const std::string& directory,
                                 const std::vector<std::pair<std::string, FileProducer>>& files) {
  // From here until the function returns (or throws, after cleaning up), an interrupt waits.
  const DeferredSignals deferred;
  const fs::path target = ResolveOutputPath(directory);
  const fs::path parent = target.parent_path();
  const std::string name = target.filename().string();
  const std::string tag = std::to_string(::getpid());
  const fs::path stage = parent / ("." + name + ".partial-" + tag);
  const fs::path old = parent / ("." + name + ".old-" + tag);
  fs::create_directories(parent);
  std::string manifest = std::string(kManifestHeader) + "\n";
  for (const auto& [file, produce] : files) {
    if (!PlainName(file) || file == kManifestName)
      throw std::logic_error("not an output file name: " + file);
    manifest += file + "\n";
  }
  std::error_code ignored;
  fs::remove_all(stage, ignored);  // our own pid's: from a dead process that had this pid
  try {
    fs::create_directory(stage);
    // first: whatever a kill leaves is recognisable
    WriteFile(stage / kManifestName, [&](TextSink& sink) { sink.text() += manifest; });
    // The files on two threads when there are two cores: result.json and gains.csv of a fine
    // grid are tens of MB of text each. The helper is started while the signals are held
    // (DeferredSignals above), so it inherits that mask and an interrupt still waits for the
    // main thread. Which file a failure names, if two fail, is not determined.
    std::atomic<size_t> next{0};
    std::mutex mutex;
    std::exception_ptr failure;
    const auto work = [&] {
      for (size_t i; (i = next++) < files.size();) try {
          WriteFile(stage / files[i].first, files[i].second);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(mutex);
          if (!failure) failure = std::current_exception();
        }
    };
    std::thread helper;
    if (files.size() > 1 && std::thread::hardware_concurrency() > 1) helper = std::thread(work);
    work();
    if (helper.joinable()) helper.join();
    if (failure) std::rethrow_exception(failure);
  } catch (...) {
    RemoveResultDirectory(stage);
    throw;
  }

  WriteReport report;
  std::optional<DirectoryLock> lock(std::in_place,
                                    parent);  // one writer at a time replaces anything in parent
  RemoveStaleStaging(target, {".partial-", ".old-"});
  // The commands checked the target before their run, but it may have changed since (a file
  // added, another run's result): decide now, under the lock, and keep the new result rather
  // than delete anything.
  std::string why;
  try {
    why = WhyNotTarget(target);
  } catch (const OutputIoError&) {
    // The lock's descriptor may be the one the removal needs; the stage is ours alone.
    lock.reset();
    RemoveResultDirectory(stage);  // if that fails too, the next run writing here removes it
    throw;
  }
  if (!why.empty()) {
    const fs::path kept = parent / (name + ".new-" + tag);
    std::error_code error;
    const bool moved = !fs::exists(Status(kept)) && (fs::rename(stage, kept, error), !error);
    throw OutputRefused(why + " (it changed during the run); the new result is kept in " +
                        (moved ? kept : stage).string());
  }
  const bool replacing = fs::exists(Status(target));
  // Where the previous result ends up, to be removed.
  fs::path previous = old;
  try {
    if (replacing && ExchangePaths(stage, target)) {
      // One step: the new result is in place and the old one at the staging name, so a reader
      // of the target never finds it missing. Moved aside to its usual name for the removal
      // (if that rename fails, it is removed from the staging name).
      std::error_code error;
      fs::rename(stage, old, error);
      if (error) previous = stage;
    } else {
      // Where the file system cannot exchange: two renames, the target missing in between.
      if (replacing) fs::rename(target, old);
      fs::rename(stage, target);
    }
  } catch (...) {
    if (replacing && !fs::exists(Status(target)) && fs::exists(Status(old)))
      fs::rename(old, target, ignored);
    RemoveResultDirectory(stage);
    throw;
  }
  if (replacing)
    if (const std::string why = RemoveResultDirectory(previous); !why.empty())
      report.warning = "the new result is in " + target.string() +
                       ", but the previous one could not be removed "
                       "completely (" +
                       why + "); what is left of it is in " + previous.string() +
                       " (the next run writing here removes it)";
  return report;
}

}  // namespace ddpd::io
