#include "ddpd/io/json_layout.hpp"

namespace ddpd::io {
namespace {

bool IsFlatArray(const nlohmann::json& value) {
  for (const auto& element : value)
    if (element.is_structured()) return false;
  return true;
}

// in_array: value is an element of an array (a matrix row), which stays on one line however
// long; a long list under a key (the times t, the line-search alphas) goes one entry per line.
void Append(std::string& out, const nlohmann::json& value, int indent, int depth, bool in_array) {
  constexpr size_t kLongList = 8;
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
    Append(out, *it, indent, depth + 1, !object);
  }
  out += '\n' + std::string(static_cast<size_t>(indent) * depth, ' ') + (object ? '}' : ']');
}

}  // namespace

std::string DumpIndented(const nlohmann::json& value, int indent) {
  std::string out;
  Append(out, value, indent, 0, false);
  return out;
}

}  // namespace ddpd::io
