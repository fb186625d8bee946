// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/sweep_values.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <set>

#include "ddpd/config/config_error.hpp"

namespace ddpd::io {
namespace {

[[noreturn]] void Fail(const std::string& text, const std::string& message) {
  throw ConfigError({{"--values " + text, "--values", message}});
}

bool ReadNumber(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(value);
}

std::string Decimal(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.12g", value);
  const std::string text = buffer;
  return text == "-0" ? "0" : text;
}

// A decimal number as mantissa * 10^exponent, exactly; nullopt for text that is not a plain
// decimal (optional sign, digits with at most one point, optional exponent) or whose digits do not
// fit 18 decimal places.
struct ExactDecimal {
  std::int64_t mantissa = 0;
  int exponent = 0;
};
std::optional<ExactDecimal> ReadExactDecimal(const std::string& text) {
  size_t i = 0;
  const bool negative = i < text.size() && text[i] == '-';
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  ExactDecimal d;
  int digits = 0, after_point = 0;
  bool point = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '.' && !point) {
      point = true;
    } else if (c >= '0' && c <= '9') {
      if (d.mantissa == 0 && c == '0' && !point) continue;  // leading zeros
      if (++digits > 18) return std::nullopt;
      d.mantissa = d.mantissa * 10 + (c - '0');
      if (point) ++after_point;
    } else if (c == 'e' || c == 'E') {
      break;
    } else {
      return std::nullopt;
    }
  }
  int exponent = 0;
  if (i < text.size()) {  // the exponent
    char* end = nullptr;
    const long e = std::strtol(text.c_str() + i + 1, &end, 10);
    if (end != text.c_str() + text.size() || i + 1 == text.size() || e < -300 || e > 300)
      return std::nullopt;
    exponent = static_cast<int>(e);
  }
  d.exponent = exponent - after_point;
  if (negative) d.mantissa = -d.mantissa;
  return d;
}

// mantissa * 10^(from - to) for to <= from, if it fits.
std::optional<std::int64_t> Rescale(ExactDecimal d, int to) {
  std::int64_t m = d.mantissa;
  for (int e = d.exponent; e > to; --e) {
    if (m > std::numeric_limits<std::int64_t>::max() / 10 ||
        m < std::numeric_limits<std::int64_t>::min() / 10)
      return std::nullopt;
    m *= 10;
  }
  return m;
}

// value * 10^exponent written out in plain decimal, without trailing zeros ("0.45", "-3", "0").
std::string WriteExactDecimal(std::int64_t value, int exponent) {
  if (value == 0) return "0";
  const bool negative = value < 0;
  std::string digits = std::to_string(value);
  if (negative) digits.erase(0, 1);
  if (exponent >= 0) {
    digits.append(static_cast<size_t>(exponent), '0');
  } else {
    const size_t places = static_cast<size_t>(-exponent);
    if (digits.size() <= places) digits.insert(0, places - digits.size() + 1, '0');
    digits.insert(digits.size() - places, ".");
    while (digits.back() == '0') digits.pop_back();
    if (digits.back() == '.') digits.pop_back();
  }
  return negative ? "-" + digits : digits;
}

// The range computed in decimal, exactly (0.5:-0.05:0 ends at 0, not at -2.8e-17), when START,
// STEP and STOP are plain decimals of at most 18 digits on a common scale; nullopt otherwise.
std::optional<std::vector<std::string>> ExactRange(const std::string& text,
                                                   const std::string& start_text,
                                                   const std::string& step_text,
                                                   const std::string& stop_text) {
  const auto start = ReadExactDecimal(start_text), step = ReadExactDecimal(step_text),
             stop = ReadExactDecimal(stop_text);
  if (!start || !step || !stop || step->mantissa == 0) return std::nullopt;
  const int scale = std::min({start->exponent, step->exponent, stop->exponent});
  const auto a = Rescale(*start, scale), s = Rescale(*step, scale), b = Rescale(*stop, scale);
  if (!a || !s || !b) return std::nullopt;
  // |a|, |b| < 10^18 < 2^62, so b - a cannot overflow.
  const std::int64_t span = *b - *a;
  if ((span > 0 && *s < 0) || (span < 0 && *s > 0))
    Fail(text, "the step goes away from STOP: no value lies in the range");
  const std::int64_t count = span / *s + 1;
  if (count > kMaxSweepValues)
    Fail(text, "more than " + std::to_string(kMaxSweepValues) + " values");
  std::vector<std::string> values;
  for (std::int64_t i = 0; i < count; ++i) values.push_back(WriteExactDecimal(*a + i * *s, scale));
  return values;
}

std::vector<std::string> Range(const std::string& text) {
  const size_t a = text.find(':'), b = text.find(':', a + 1);
  if (b == std::string::npos || text.find(':', b + 1) != std::string::npos)
    Fail(text, "expected START:STEP:STOP (three numbers), e.g. 0:0.05:1");
  double start, step, stop;
  if (!ReadNumber(text.substr(0, a), start) || !ReadNumber(text.substr(a + 1, b - a - 1), step) ||
      !ReadNumber(text.substr(b + 1), stop))
    Fail(text, "expected START:STEP:STOP with three finite numbers, e.g. 0:0.05:1");
  if (step == 0) Fail(text, "the step is 0");
  if (auto exact =
          ExactRange(text, text.substr(0, a), text.substr(a + 1, b - a - 1), text.substr(b + 1)))
    return *exact;
  // Numbers beyond 18 digits: in binary floating point, to 1e-9 steps.
  const double steps = (stop - start) / step;
  if (steps < -1e-9) Fail(text, "the step goes away from STOP: no value lies in the range");
  if (steps + 1 > kMaxSweepValues)
    Fail(text, "more than " + std::to_string(kMaxSweepValues) + " values");
  const long count = static_cast<long>(std::floor(steps + 1e-9)) + 1;
  std::vector<std::string> values;
  for (long i = 0; i < count; ++i) values.push_back(Decimal(start + static_cast<double>(i) * step));
  return values;
}

}  // namespace

std::vector<std::string> ParseSweepValues(const std::string& text) {
  std::vector<std::string> values;
  if (text.find(':') != std::string::npos) {
    values = Range(text);
  } else {
    for (size_t begin = 0;;) {
      const size_t comma = text.find(',', begin);
      values.push_back(
          text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
    if (values.size() > static_cast<size_t>(kMaxSweepValues))
      Fail(text, "more than " + std::to_string(kMaxSweepValues) + " values");
  }
  std::set<std::string> seen;
  for (const auto& value : values) {
    if (value.empty()) Fail(text, "an empty value (expected LIST like 0.1,0.2 or START:STEP:STOP)");
    if (value.find_first_not_of(
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._+-") !=
            std::string::npos ||
        value == "." || value == "..")
      Fail(text, "the value '" + value +
                     "' cannot name a result directory (letters, digits and . _ + - only)");
    if (!seen.insert(value).second) Fail(text, "the value '" + value + "' is given twice");
  }
  return values;
}

std::string SweepDirectoryName(const std::string& key, const std::string& value) {
  const size_t dot = key.rfind('.');
  return (dot == std::string::npos ? key : key.substr(dot + 1)) + "_" + value;
}

}  // namespace ddpd::io
