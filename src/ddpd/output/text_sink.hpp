// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A file written in chunks: a producer appends to text() and calls Chunk() between pieces
// (a row, an array); the buffer goes to the file once it is larger than a chunk. Large outputs
// (the gains of a fine grid: tens of MB of text) then never exist as one string.

#include <cstddef>
#include <functional>
#include <string>

namespace ddpd::io {

class TextSink {
 public:
  // 32 KB: the buffer (twice this) then comes from the heap, not a fresh mmap per file, and
  // the next file reuses its pages; every new page costs a page fault (tens of microseconds on
  // a virtual machine), more than the extra write calls of smaller chunks on a large output.
  static constexpr std::size_t kChunkBytes = 1 << 15;

  // Creates (or truncates) path; throws std::runtime_error naming it if it cannot.
  explicit TextSink(const std::string& path);
  ~TextSink();
  TextSink(const TextSink&) = delete;
  TextSink& operator=(const TextSink&) = delete;

  std::string& text() { return buffer_; }
  void Chunk() {
    if (buffer_.size() >= kChunkBytes) Flush();
  }
  // Writes what is buffered and closes the file; throws std::runtime_error on failure.
  void Close();

 private:
  void Flush();
  std::string path_;
  std::string buffer_;
  int fd_ = -1;
};

// Writes a file's contents into a sink.
using FileProducer = std::function<void(TextSink&)>;

}  // namespace ddpd::io
