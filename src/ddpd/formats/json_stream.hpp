// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writes a JSON document piece by piece into a TextSink with exactly the layout of
// json_layout.hpp (DumpIndented): small values go through a nlohmann document, large numeric
// arrays (trajectories, gains) are written number by number, never built as a document.
// The caller writes an object's keys in nlohmann's order (sorted), as the document would.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/output/text_sink.hpp"

namespace ddpd::io {

class JsonStream {
 public:
  explicit JsonStream(TextSink& sink, int indent = 2) : sink_(sink), indent_(indent) {}

  // The key of the next value (inside an object only).
  JsonStream& Key(const std::string& key);
  void BeginObject() { Open(true); }
  void BeginArray() { Open(false); }
  void End();
  // A value built as a document (laid out as DumpIndented would at this depth).
  void Value(const nlohmann::json& value);
  // A flat array of count numbers data[0], data[stride], ...
  void Numbers(const double* data, std::ptrdiff_t count, std::ptrdiff_t stride = 1);

 private:
  struct Frame {
    bool object;
    bool empty;
  };
  void Open(bool object);
  void Prefix();  // separator, indentation and key of the next value
  int depth() const { return static_cast<int>(frames_.size()); }

  TextSink& sink_;
  int indent_;
  std::vector<Frame> frames_;
  std::string key_;
};

}  // namespace ddpd::io
