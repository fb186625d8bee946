// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/number_format.hpp"

#include <charconv>

namespace ddpd::io {

void AppendNumber(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

std::string FormatNumber(double value) {
  std::string out;
  AppendNumber(out, value);
  return out;
}

}  // namespace ddpd::io
