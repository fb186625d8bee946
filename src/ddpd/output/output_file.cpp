// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/output_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "ddpd/formats/input_file.hpp"
#include "ddpd/output/deferred_signals.hpp"

namespace ddpd::io {
namespace fs = std::filesystem;

std::string CheckOutputFile(const std::string& path,
                            const std::function<bool(const std::string&)>& is_ours,
                            const std::string& kind, const std::vector<InputFile>& inputs) {
  if (path.empty()) return "the output path is empty";
  if (path.back() == '/' || path == "." || path == ".." ||
      (path.size() >= 2 && path.substr(path.size() - 2) == "/.") ||
      (path.size() >= 3 && path.substr(path.size() - 3) == "/.."))
    return path + " names a directory; give a file name (e.g. " +
           (path.back() == '/' ? path : path + "/") + "model.json)";
  fs::path target;
  try {
    target = ResolveOutputPath(path);
  } catch (const OutputRefused& e) {
    return e.what();
  }
  if (const std::string why = CheckOutputSparesInputs(path, inputs); !why.empty()) return why;
  if (const std::string why = CheckOutputNameLengths(target, ".tmp-"); !why.empty()) return why;
  std::error_code error;
  // A link that leads nowhere would be replaced by the file (rename replaces the link itself):
  // the user's link is kept, as for result directories.
  if (fs::is_symlink(fs::symlink_status(target, error)) && !fs::exists(fs::status(target, error)))
    return path +
           " is a symbolic link that leads nowhere; refusing to replace it (choose another output "
           "or "
           "remove the link)";
  const fs::file_status status = fs::status(target, error);  // a link is judged by what it leads to
  if (fs::exists(status)) {
    if (fs::is_directory(status))
      return path + " is a directory; give a file name (e.g. " + path + "/model.json)";
    if (!fs::is_regular_file(status))
      return path +
             " exists and is not a regular file (a FIFO, device or socket); refusing to write "
             "there";
    int read_error = 0;
    const std::string prefix = ReadPrefix(target.string(), kOutputPrefixBytes, &read_error);
    if (IsSystemFailure(read_error))
      throw OutputIoError("cannot read " + path + " to check that it is " + kind + ": " +
                          std::strerror(read_error));
    if (!is_ours(prefix))
      return path + " exists and is not " + kind +
             "; refusing to replace it (choose another output or remove it)";
  }
  for (fs::path parent = target.parent_path(); !parent.empty(); parent = parent.parent_path()) {
    if (fs::exists(parent, error)) {
      if (!fs::is_directory(parent, error)) return parent.string() + " is not a directory";
      break;
    }
    if (parent == parent.parent_path()) break;
  }
  return "";
}

void WriteFileAtomically(const std::string& path, const std::string& text,
                         const std::function<std::string()>& check) {
  const fs::path target = ResolveOutputPath(path);
  const fs::path temporary = target.parent_path() / ("." + target.filename().string() + ".tmp-" +
                                                     std::to_string(::getpid()));
  // An interrupt waits until the file is renamed into place or the temporary removed.
  const DeferredSignals deferred;
  std::error_code ignored;
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot create " + temporary.string());
    out << text;
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, ignored);
      throw std::runtime_error("error while writing " + temporary.string() +
                               " (the target is unchanged)");
    }
  }
  try {
    const DirectoryLock lock(target.parent_path());
    RemoveStaleStaging(target, {".tmp-"});
    // The target may have changed while the run worked (a user's file created at the path).
    if (const std::string why = check ? check() : ""; !why.empty()) throw OutputRefused(why);
    std::error_code error;
    fs::rename(temporary, target, error);
    if (error)
      throw std::runtime_error("cannot rename " + temporary.string() + " to " + path + ": " +
                               error.message());
  } catch (...) {
    fs::remove(temporary, ignored);
    throw;
  }
}

void RemoveOutputFile(const std::string& path, const std::function<std::string()>& check) {
  const fs::path target = ResolveOutputPath(path);
  std::error_code error;
  if (!fs::is_directory(target.parent_path(), error)) return;  // nothing there to remove
  const DirectoryLock lock(target.parent_path());
  if (!fs::exists(fs::symlink_status(target, error))) return;
  if (const std::string why = check ? check() : ""; !why.empty()) throw OutputRefused(why);
  if (::unlink(target.c_str()) != 0 && errno != ENOENT) {
    const int failure = errno;
    const std::string message = "cannot remove " + path + ": " + std::strerror(failure);
    if (IsSystemFailure(failure)) throw OutputIoError(message);
    throw std::runtime_error(message);
  }
}

}  // namespace ddpd::io
