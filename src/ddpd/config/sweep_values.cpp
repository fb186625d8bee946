#include "ddpd/config/sweep_values.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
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

std::vector<std::string> Range(const std::string& text) {
  const size_t a = text.find(':'), b = text.find(':', a + 1);
  if (b == std::string::npos || text.find(':', b + 1) != std::string::npos)
    Fail(text, "expected START:STEP:STOP (three numbers), e.g. 0:0.05:1");
  double start, step, stop;
  if (!ReadNumber(text.substr(0, a), start) || !ReadNumber(text.substr(a + 1, b - a - 1), step) ||
      !ReadNumber(text.substr(b + 1), stop))
    Fail(text, "expected START:STEP:STOP with three finite numbers, e.g. 0:0.05:1");
  if (step == 0) Fail(text, "the step is 0");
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
