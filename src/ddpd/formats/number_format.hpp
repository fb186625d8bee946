// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shortest text that reads back to the same double (std::to_chars): CSV and JSON numbers
// round-trip exactly.

#include <string>

namespace ddpd::io {

void AppendNumber(std::string& out, double value);
std::string FormatNumber(double value);

}  // namespace ddpd::io
