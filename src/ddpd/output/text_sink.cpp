// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/text_sink.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ddpd::io {

TextSink::TextSink(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  buffer_.reserve(2 * kChunkBytes);
}

TextSink::~TextSink() {
  if (fd_ >= 0) ::close(fd_);
}

void TextSink::Flush() {
  const char* p = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t written = ::write(fd_, p, left);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0)
      throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    p += written;
    left -= static_cast<std::size_t>(written);
  }
  buffer_.clear();
}

void TextSink::Close() {
  Flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0)
    throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
}

}  // namespace ddpd::io
