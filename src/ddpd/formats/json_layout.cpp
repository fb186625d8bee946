// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/json_layout.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace ddpd::io {
namespace {

bool IsFlatArray(const nlohmann::json& value) {
  for (const auto& element : value)
    if (element.is_structured()) return false;
  return true;
}

// A scalar's dump() text; numbers and literals without dump()'s temporary serializer and string.
void AppendScalar(std::string& out, const nlohmann::json& value) {
  char buffer[kJsonNumberBytes];
  switch (value.type()) {
    case nlohmann::json::value_t::number_float:
      out.append(buffer,
                 static_cast<std::size_t>(WriteJsonNumber(buffer, value.get<double>()) - buffer));
      return;
    case nlohmann::json::value_t::number_integer:
      out.append(buffer,
                 std::to_chars(buffer, buffer + sizeof buffer, value.get<std::int64_t>()).ptr);
      return;
    case nlohmann::json::value_t::number_unsigned:
      out.append(buffer,
                 std::to_chars(buffer, buffer + sizeof buffer, value.get<std::uint64_t>()).ptr);
      return;
    case nlohmann::json::value_t::boolean:
      out += value.get<bool>() ? "true" : "false";
      return;
    case nlohmann::json::value_t::null:
      out += "null";
      return;
    default:
      out += value.dump();  // strings (escaping), empty containers, binary
  }
}

}  // namespace

// in_array: value is an element of an array (a matrix row), which stays on one line however
// long; a long list under a key (the times t, the line-search alphas) goes one entry per line.
void AppendIndented(std::string& out, const nlohmann::json& value, int indent, int depth,
                    bool in_array) {
  const bool object = value.is_object();
  if (!value.is_structured() || value.empty()) {
    AppendScalar(out, value);
    return;
  }
  if (!object && IsFlatArray(value) && (in_array || value.size() <= kLongList)) {
    out += '[';
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (it != value.begin()) out += ", ";
      AppendScalar(out, *it);
    }
    out += ']';
    return;
  }
  const std::string inner(static_cast<size_t>(indent) * (depth + 1), ' ');
  out += object ? "{\n" : "[\n";
  for (auto it = value.begin(); it != value.end(); ++it) {
    if (it != value.begin()) out += ",\n";
    out += inner;
    if (object) out += nlohmann::json(it.key()).dump() + ": ";
    AppendIndented(out, *it, indent, depth + 1, !object);
  }
  out += '\n' + std::string(static_cast<size_t>(indent) * depth, ' ') + (object ? '}' : ']');
}

std::string DumpIndented(const nlohmann::json& value, int indent) {
  std::string out;
  AppendIndented(out, value, indent, 0, false);
  return out;
}

char* WriteJsonNumber(char* first, double value) {
  if (!std::isfinite(value)) {  // as dump() writes it
    std::memcpy(first, "null", 4);
    return first + 4;
  }
  // The serializer's own conversion (nlohmann/detail/conversions/to_chars.hpp, Grisu2), so that
  // a streamed number has the bytes dump() gives it; test_io_json_stream checks that they agree.
  return nlohmann::detail::to_chars(first, first + kJsonNumberBytes, value);
}

void AppendJsonNumber(std::string& out, double value) {
  char buffer[kJsonNumberBytes];
  out.append(buffer, static_cast<std::size_t>(WriteJsonNumber(buffer, value) - buffer));
}

}  // namespace ddpd::io
