// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "ddpd/output/output_directory.hpp"

namespace ddpd::io {
namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// A failure of the system while opening or reading path is no property of the input.
void ThrowIfSystemFailure(int error_number, const std::string& path, const std::string& what,
                          const char* doing) {
  if (IsSystemFailure(error_number))
    throw InputIoError(path + ": cannot " + doing + " the " + what + " (" +
                       std::strerror(error_number) +
                       "): the system failed, not the input; nothing was written");
}

}  // namespace

InputText ReadInputText(const std::string& path, const std::string& expected,
                        const std::string& what) {
  InputText result;
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked right after.
  const Fd file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (file.fd < 0) {
    ThrowIfSystemFailure(errno, path, what, "open");
    result.error = "cannot open the " + what + " (" + std::strerror(errno) + ")";
    return result;
  }
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) {
    ThrowIfSystemFailure(errno, path, what, "read");
    result.error = "cannot read the " + what + " (" + std::strerror(errno) + ")";
    return result;
  }
  if (!S_ISREG(info.st_mode)) {
    const std::string kind = KindOf(info.st_mode);
    result.error = (S_ISDIR(info.st_mode) ? "is " + kind : "is " + kind + ", not a regular file") +
                   "; expected " + expected;
    return result;
  }
  const auto too_big = [&](std::uintmax_t bytes) {
    return "is " + std::to_string(bytes) + " bytes long, more than the cap of " +
           std::to_string(kMaxInputFileBytes) + " bytes (256 MiB) on input files; expected " +
           expected;
  };
  if (static_cast<std::uintmax_t>(info.st_size) > kMaxInputFileBytes) {
    result.error = too_big(static_cast<std::uintmax_t>(info.st_size));
    return result;
  }
  // The size may change while reading (a file still being written): never read past the cap.
  result.text.reserve(static_cast<std::size_t>(info.st_size));
  char buffer[1 << 16];
  while (true) {
    const ssize_t got = ::read(file.fd, buffer, sizeof buffer);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      ThrowIfSystemFailure(errno, path, what, "read");
      result.text.clear();
      result.error = "error while reading the " + what + " (" + std::strerror(errno) + ")";
      return result;
    }
    if (got == 0) break;
    result.text.append(buffer, static_cast<std::size_t>(got));
    if (result.text.size() > kMaxInputFileBytes) {
      result.error = too_big(result.text.size());
      result.text.clear();
      return result;
    }
  }
  return result;
}

std::string ReadPrefix(const std::string& path, std::size_t limit, int* error) {
  if (error) *error = 0;
  const Fd file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  struct stat info {};
  if (file.fd < 0 || ::fstat(file.fd, &info) != 0) {
    if (error) *error = errno;
    return "";
  }
  if (!S_ISREG(info.st_mode)) return "";
  // Sized by the file, not by the limit: zero-filling a 1 MiB buffer for a 91-byte manifest
  // cost 2.4 ms of page faults, twice per solve that replaces its own result. One byte more
  // than the size shows a file that grew; the buffer then grows as it is filled.
  std::string text(std::min<std::size_t>(limit, static_cast<std::size_t>(info.st_size) + 1), '\0');
  std::size_t have = 0;
  while (have < limit) {
    if (have == text.size()) text.resize(std::min(limit, 2 * text.size() + 4096));
    const ssize_t got = ::read(file.fd, &text[have], text.size() - have);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0 && error) *error = errno;
    if (got <= 0) break;
    have += static_cast<std::size_t>(got);
  }
  text.resize(have);
  return text;
}

}  // namespace ddpd::io
