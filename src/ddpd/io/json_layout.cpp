#include "ddpd/io/json_layout.hpp"

#include <cmath>
#include <cstring>

namespace ddpd::io {
namespace {

bool IsFlatArray(const nlohmann::json& value) {
  for (const auto& element : value)
    if (element.is_structured()) return false;
  return true;
}

}  // namespace

// in_array: value is an element of an array (a matrix row), which stays on one line however
// long; a long list under a key (the times t, the line-search alphas) goes one entry per line.
void AppendIndented(std::string& out, const nlohmann::json& value, int indent, int depth, bool in_array) {
  const bool object = value.is_object();
  if (!value.is_structured() || value.empty()) {
    out += value.dump();
    return;
  }
  if (!object && IsFlatArray(value) && (in_array || value.size() <= kLongList)) {
    out += '[';
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (it != value.begin()) out += ", ";
      out += it->dump();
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
