// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/json_stream.hpp"

#include <stdexcept>

#include "ddpd/formats/json_layout.hpp"

namespace ddpd::io {

JsonStream& JsonStream::Key(const std::string& key) {
  if (frames_.empty() || !frames_.back().object)
    throw std::logic_error("JsonStream: a key outside an object");
  key_ = key;
  return *this;
}

void JsonStream::Prefix() {
  std::string& out = sink_.text();
  if (frames_.empty()) return;  // the document itself
  Frame& frame = frames_.back();
  out += frame.empty ? "\n" : ",\n";
  frame.empty = false;
  out.append(static_cast<std::size_t>(indent_) * depth(), ' ');
  if (frame.object) {
    out += nlohmann::json(key_).dump();
    out += ": ";
  }
}

void JsonStream::Open(bool object) {
  Prefix();
  sink_.text() += object ? '{' : '[';
  frames_.push_back({object, true});
}

void JsonStream::End() {
  if (frames_.empty()) throw std::logic_error("JsonStream: End without Begin");
  const Frame frame = frames_.back();
  frames_.pop_back();
  std::string& out = sink_.text();
  if (!frame.empty) {  // an empty container stays "{}" / "[]", as in DumpIndented
    out += '\n';
    out.append(static_cast<std::size_t>(indent_) * depth(), ' ');
  }
  out += frame.object ? '}' : ']';
  sink_.Chunk();
}

void JsonStream::Value(const nlohmann::json& value) {
  const bool in_array = !frames_.empty() && !frames_.back().object;
  Prefix();
  AppendIndented(sink_.text(), value, indent_, depth(), in_array);
  sink_.Chunk();
}

void JsonStream::Numbers(const double* data, std::ptrdiff_t count, std::ptrdiff_t stride) {
  const bool in_array = !frames_.empty() && !frames_.back().object;
  Prefix();
  std::string& out = sink_.text();
  if (count == 0) {
    out += "[]";
  } else if (in_array || static_cast<std::size_t>(count) <= kLongList) {  // one line
    // Written in place: room for every number, then cut to what was written.
    const std::size_t start = out.size();
    out.resize(start + 2 + static_cast<std::size_t>(count) * (kJsonNumberBytes + 2));
    char* p = &out[start];
    *p++ = '[';
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      if (i > 0) *p++ = ',', *p++ = ' ';
      p = WriteJsonNumber(p, data[i * stride]);
    }
    *p++ = ']';
    out.resize(static_cast<std::size_t>(p - out.data()));
  } else {  // a long list under a key: one value per line
    const std::string inner(static_cast<std::size_t>(indent_) * (depth() + 1), ' ');
    out += "[\n";
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      if (i > 0) out += ",\n";
      out += inner;
      AppendJsonNumber(out, data[i * stride]);
      sink_.Chunk();
    }
    out += '\n';
    out.append(static_cast<std::size_t>(indent_) * depth(), ' ');
    out += ']';
  }
  sink_.Chunk();
}

}  // namespace ddpd::io
