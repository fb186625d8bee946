// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/config_error.hpp"

#include <algorithm>
#include <numeric>
#include <string_view>

namespace ddpd::io {
namespace {

std::string Join(const std::vector<ConfigIssue>& issues) {
  std::string text;
  for (const auto& issue : issues) text += (text.empty() ? "" : "\n") + issue.ToString();
  return text;
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), 0);
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The length of the well-formed UTF-8 character at text[i] (RFC 3629), 0 if there is none; its
// code point in code_point.
std::size_t Utf8Character(std::string_view text, std::size_t i, unsigned& code_point) {
  const auto byte = [&](std::size_t k) {
    return i + k < text.size() ? static_cast<unsigned char>(text[i + k]) : 0u;
  };
  const unsigned lead = byte(0);
  std::size_t length = 0;
  unsigned low = 0x80, high = 0xBF;
  if (lead < 0x80) {
    code_point = lead;
    return 1;
  } else if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2, code_point = lead & 0x1F;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3, code_point = lead & 0x0F;
    if (lead == 0xE0) low = 0xA0;
    if (lead == 0xED) high = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4, code_point = lead & 0x07;
    if (lead == 0xF0) low = 0x90;
    if (lead == 0xF4) high = 0x8F;
  } else {
    return 0;
  }
  for (std::size_t k = 1; k < length; ++k) {
    const unsigned b = byte(k);
    if (b < (k == 1 ? low : 0x80) || b > (k == 1 ? high : 0xBF)) return 0;
    code_point = (code_point << 6) | (b & 0x3F);
  }
  return length;
}

// text escaped, up to about max_bytes of output; *cut: not all of text fit.
std::string Escaped(std::string_view text, std::size_t max_bytes, bool& cut) {
  static const char* const kHex = "0123456789abcdef";
  std::string out;
  std::size_t i = 0;
  for (; i < text.size() && out.size() < max_bytes;) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    unsigned code_point = 0;
    const std::size_t length = Utf8Character(text, i, code_point);
    const auto hex = [&](unsigned value, const char* prefix) {
      out += prefix;
      out += kHex[(value >> 4) & 0xF];
      out += kHex[value & 0xF];
    };
    if (c == 0) {
      out += "\\0";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7F) {
      hex(c, "\\x");
    } else if (length == 0) {
      hex(c, "\\x");  // not UTF-8: the byte
    } else if (code_point >= 0x80 && code_point < 0xA0) {
      hex(code_point, "\\u00");  // a C1 control (CSI is U+009B)
      i += length;
      continue;
    } else {
      out.append(text.substr(i, length));
      i += length;
      continue;
    }
    ++i;
  }
  cut = i < text.size();
  return out;
}

}  // namespace

std::string Excerpt(std::string_view text, std::size_t max_bytes) {
  bool cut = false;
  std::string out = Escaped(text, max_bytes, cut);
  if (cut) out += "\u2026 (" + std::to_string(text.size()) + " bytes)";
  return out;
}

std::string Quoted(std::string_view text, std::size_t max_bytes) {
  bool cut = false;
  const std::string out = Escaped(text, max_bytes, cut);
  return "'" + out + (cut ? "\u2026' (" + std::to_string(text.size()) + " bytes)" : "'");
}

std::string ConfigIssue::ToString() const {
  // The sources quote user text with Excerpt; this bounds what any of them missed (a key path
  // holding a 20 MB key name) and keeps control characters off the terminal.
  // (A location holds a path, up to PATH_MAX; a message may chain a few paths, e.g. nested
  // weights files.)
  return Excerpt(location, 4200) + ": " + (key.empty() ? "" : Excerpt(key, 1024) + ": ") +
         Excerpt(message, 16384);
}

ConfigError::ConfigError(std::vector<ConfigIssue> issues)
    : std::runtime_error(Join(issues)), issues_(std::move(issues)) {}

std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& candidate : candidates) {
    // The distance is at least the difference in length: a 20 MB word is compared with nothing.
    const size_t gap = word.size() > candidate.size() ? word.size() - candidate.size()
                                                      : candidate.size() - word.size();
    if (gap >= best_distance) continue;
    const size_t distance = EditDistance(word, candidate);
    if (distance < best_distance) best_distance = distance, best = candidate;
  }
  return best;
}

}  // namespace ddpd::io
