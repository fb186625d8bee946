// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/time_grid.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>  // llabs
#include <string>

namespace ddpd::io {

double TimeAt(long long i, double dt) {
  const double plain = static_cast<double>(i) * dt;
  if (!std::isfinite(dt) || dt == 0 || i == 0) return plain;
  char text[40];
  const auto printed = std::to_chars(text, text + sizeof text, dt, std::chars_format::scientific);
  if (printed.ec != std::errc()) return plain;
  // "-1.5e-01": the significand's digits form D, the exponent is shifted by the digits after '.'.
  long long digits = 0;
  int exponent = 0, after_point = 0;
  bool negative = false, point = false;
  const char* c = text;
  for (; c < printed.ptr && *c != 'e'; ++c) {
    if (*c == '-')
      negative = true;
    else if (*c == '.')
      point = true;
    else {
      digits = digits * 10 + (*c - '0');  // at most 17 digits: fits in 64 bits
      if (point) ++after_point;
    }
  }
  // The exponent is read inside the printed range: to_chars writes no terminating NUL, and a
  // C-string parse (atoi, as here before) read on into whatever the stack held after it.
  if (c < printed.ptr) {
    const char* e = c + 1;
    if (e < printed.ptr && *e == '+') ++e;  // from_chars takes '-' but not '+'
    if (std::from_chars(e, printed.ptr, exponent).ec != std::errc()) return plain;
  }
  exponent -= after_point;
  constexpr long long kExact = 1LL << 53;  // integers up to 2^53 are exact doubles
  if (digits >= kExact || std::llabs(i) >= kExact / digits) return plain;
  if (exponent < -22 || exponent > 22) return plain;  // 10^22 is the largest exact power of ten
  const double count = static_cast<double>(i * digits) * (negative ? -1.0 : 1.0);
  double power = 1;
  for (int p = 0; p < std::abs(exponent); ++p) power *= 10;  // exact up to 10^22
  return exponent >= 0 ? count * power : count / power;
}

}  // namespace ddpd::io
