// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// JSON text for people: objects and arrays of objects or arrays are indented one member per
// line (as summary.json, nlohmann's dump(2)), but an array of plain values (numbers, strings,
// booleans, null) inside an array, or of at most 8 values under a key, stays on one line: a
// state, a control or one row of a gain matrix is one line; a long list under a key (the
// times t) has one value per line. A parse error in result.json then points at a line a reader can
// find, and the file does not grow to a line per number. The numbers are nlohmann's (shortest
// round-trip) text, so the parsed content is exactly that of the compact dump.

#include <nlohmann/json.hpp>
#include <string>

namespace ddpd::io {

// A flat array under a key with more values than this has one value per line.
inline constexpr std::size_t kLongList = 8;

std::string DumpIndented(const nlohmann::json& value, int indent = 2);

// The same text appended to out for a value at depth (its lines indented indent * depth), as an
// element of an array (in_array) or under a key: lets json_stream.hpp write a document piece by
// piece with exactly this layout.
void AppendIndented(std::string& out, const nlohmann::json& value, int indent, int depth,
                    bool in_array);

// nlohmann's text for a finite double (what dump() writes for it): shortest round-trip digits,
// always with a '.' or an exponent ("1.0", "1e-05").
void AppendJsonNumber(std::string& out, double value);
// The same text written at first, which must have kJsonNumberBytes of room; returns its end.
inline constexpr std::size_t kJsonNumberBytes = 64;
char* WriteJsonNumber(char* first, double value);

}  // namespace ddpd::io
