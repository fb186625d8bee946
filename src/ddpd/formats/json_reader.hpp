// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Strict parsing of ddpd's JSON inputs (the weights file of an rnn, the result.json read by
// `ddpd simulate --policy`), with positions.
//
// nlohmann::json keeps the last of two members with the same key without a word, reports a
// syntax error only as a byte offset, and keeps no positions at all. ParseJsonDocument
// parses through a SAX handler that builds the same DOM while
//   - rejecting a repeated key in any object (at the repeat, with the line of the first),
//   - turning the offset of a syntax error into line:column and the key path being read,
//   - recording where the value of every object member starts, so that errors found after
//     parsing can name FILE:LINE:COLUMN (list elements are located on demand by parsing the
//     text again, which only happens on the error path and costs nothing otherwise),
//   - refusing nesting deeper than kMaxJsonDepth while parsing: nlohmann copies, compares,
//     dumps and destroys values recursively (a 10^6-deep list crashed the copy of a weights
//     file's training record), and the key path of each member grows with the depth (a
//     30,000-deep object cost 1 GB of paths).
// Lines and columns are 1-based; columns count bytes (as yaml-cpp's marks do for ASCII).

#include <cstddef>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace ddpd::io {

// Levels of nested lists and objects a JSON input may have (the root object is level 1). ddpd's
// own files nest fewer than 10 levels; yaml-cpp, through which a weights file's recorded plant
// is read back, refuses documents deeper than 500.
inline constexpr std::size_t kMaxJsonDepth = 256;

struct JsonDocument {
  std::string file;  // the name used in messages
  std::string text;
  nlohmann::json root;
  // Byte offset of the value of every object member, by key path ("observation.scale",
  // "iterations[3].cost"); list elements are not recorded (see Locate).
  std::map<std::string, std::size_t> member_offsets;

  // "FILE:LINE:COLUMN" of the value at key path (e.g. "lag_weights[2][5]"); for a path that is
  // not in the document (a missing key, an index past the end) the position of its nearest
  // enclosing value; FILE alone for the empty path.
  std::string Locate(const std::string& path) const;
};

// Throws ConfigError (config/config_error.hpp) with one issue, located FILE:LINE:COLUMN, for a
// syntax error (key = the path being read), a number that overflows a double, or a duplicate
// key (key = its path, message "duplicate key (first at line L)"), or nesting deeper than
// kMaxJsonDepth (at the list or object that opens level kMaxJsonDepth + 1).
JsonDocument ParseJsonDocument(std::string text, const std::string& file);

// "LINE:COLUMN" (1-based) of byte offset in text; an offset past the end is the end.
std::string JsonLineColumn(const std::string& text, std::size_t offset);

}  // namespace ddpd::io
