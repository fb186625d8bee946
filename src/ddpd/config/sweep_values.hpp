// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The values of `ddpd sweep --values`: a comma-separated list (0.1,0.2,0.5 or ddp,ilqr) or a
// range START:STEP:STOP (0:0.05:1, STOP included when it lies on the grid). A range of plain
// decimals is computed exactly in decimal (0.5:-0.05:0 gives 0.5, 0.45, ..., 0.05, 0, never
// -2.8e-17), so that each value's text, read by the config as YAML, is the decimal the user
// meant; numbers of more than 18 digits fall back to binary arithmetic (12 significant digits,
// STOP on the grid to 1e-9 steps).

#include <string>
#include <vector>

namespace ddpd::io {

// The most values one sweep may have (a typo in a range step must not start a million solves).
inline constexpr int kMaxSweepValues = 10000;

// The value texts in order. Throws ConfigError (naming the option) for an empty list or value,
// a malformed or empty range, a zero or non-finite step, more than kMaxSweepValues values, a
// value that cannot name a directory (anything but letters, digits and . _ + -), or a value given
// twice.
std::vector<std::string> ParseSweepValues(const std::string& text);

// The result directory name of a value: the last part of the key and the value, "delay_0.5".
std::string SweepDirectoryName(const std::string& key, const std::string& value);

}  // namespace ddpd::io
