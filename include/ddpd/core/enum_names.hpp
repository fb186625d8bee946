// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One name table per enum, used both to print a value and to parse a config's word, so the two
// can never drift apart:
//   inline constexpr EnumName<Method> kMethodNames[] = {{Method::kDdp, "ddp"}, ...};

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace ddpd {

template <class Enum>
struct EnumName {
  Enum value;
  const char* name;
};

template <class Enum, std::size_t N>
const char* NameOf(const EnumName<Enum> (&table)[N], Enum value) {
  for (const auto& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

template <class Enum, std::size_t N>
std::optional<Enum> ValueOf(const EnumName<Enum> (&table)[N], const std::string& name) {
  for (const auto& entry : table)
    if (name == entry.name) return entry.value;
  return std::nullopt;
}

template <class Enum, std::size_t N>
std::vector<std::string> NamesOf(const EnumName<Enum> (&table)[N]) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.push_back(entry.name);
  return names;
}

}  // namespace ddpd
