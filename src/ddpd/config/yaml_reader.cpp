// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/yaml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include "ddpd/config/memory_estimate.hpp"

namespace ddpd::io {
namespace {

// Well-formed UTF-8 (RFC 3629: no overlong forms, surrogates or code points past U+10FFFF)?
bool IsUtf8(const std::string& text) {
  const auto byte = [&](size_t i) {
    return i < text.size() ? static_cast<unsigned char>(text[i]) : 0u;
  };
  for (size_t i = 0; i < text.size();) {
    const unsigned lead = byte(i);
    size_t length = 1;
    unsigned low = 0x80, high = 0xBF;  // range of the second byte
    if (lead < 0x80) {
      ++i;
      continue;
    } else if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      if (lead == 0xE0) low = 0xA0;
      if (lead == 0xED) high = 0x9F;
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      if (lead == 0xF0) low = 0x90;
      if (lead == 0xF4) high = 0x8F;
    } else {
      return false;
    }
    for (size_t k = 1; k < length; ++k) {
      const unsigned b = byte(i + k);  // 0 past the end: truncated
      if (b < (k == 1 ? low : 0x80) || b > (k == 1 ? high : 0xBF)) return false;
    }
    i += length;
  }
  return true;
}

}  // namespace

std::string IssueLog::Location(const YAML::Node& node, const std::string& key,
                               bool file_position) const {
  // A key at, below or above an overridden path got its value from the command line (the
  // longest such path wins); "above" covers a scalar that an override turned into a mapping.
  std::string best;
  for (const auto& [path, option] : overrides_) {
    if (file_position) break;
    const bool below = key.rfind(path + ".", 0) == 0 || key.rfind(path + "[", 0) == 0;
    const bool above = path.rfind(key + ".", 0) == 0;
    if ((key == path || below || above) && path.size() >= best.size()) best = path;
  }
  if (!best.empty()) return overrides_.at(best);
  const YAML::Mark mark = node.IsDefined() ? node.Mark() : YAML::Mark::null_mark();
  if (mark.is_null()) return file_;
  return file_ + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

void IssueLog::Add(const YAML::Node& node, const std::string& key, const std::string& message,
                   bool file_position) {
  const YAML::Mark mark = node.IsDefined() ? node.Mark() : YAML::Mark::null_mark();
  ConfigIssue issue{Location(node, key, file_position), key, message, mark.line + 1,
                    mark.column + 1};
  // The same mapping may be wrapped by more than one reader; report each problem once.
  for (const auto& existing : issues_)
    if (existing.location == issue.location && existing.key == issue.key &&
        existing.message == issue.message)
      return;
  // Keep the list in file order (command-line overrides, which have no position, first).
  const auto after =
      std::upper_bound(issues_.begin(), issues_.end(), issue, [](const auto& a, const auto& b) {
        return std::tie(a.line, a.column) < std::tie(b.line, b.column);
      });
  issues_.insert(after, issue);
}

std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsScalar()) {
    // A text file that is not YAML is one big scalar: quote its start only, escaped, so that a
    // large (or private) file is never echoed whole and no control character reaches the terminal.
    return Quoted(node.Scalar());
  }
  if (node.IsSequence())
    return "a list of " + std::to_string(node.size()) + (node.size() == 1 ? " entry" : " entries");
  return "a mapping";
}

MapReader::MapReader(IssueLog& log, const YAML::Node& node, std::string path)
    : log_(log), node_(node), path_(std::move(path)), valid_(node.IsMap()) {
  if (!valid_ && node.IsDefined() && !node.IsNull())
    log_.Add(node, path_, "expected a mapping (key: value lines), found " + Describe(node));
  if (!valid_) return;
  // yaml-cpp keeps every entry of a mapping with a repeated key, but operator[] finds only the
  // first one: the later value would be silently ignored. Report the second (and later)
  // occurrence at its own position, which is in the file even when --set changed the value.
  std::map<std::string, YAML::Mark> first;
  for (const auto& entry : node_) {
    if (!entry.first.IsScalar()) continue;
    const auto [at, inserted] = first.emplace(entry.first.Scalar(), entry.first.Mark());
    if (inserted) continue;
    const std::string where = at->second.is_null()
                                  ? std::string("elsewhere")
                                  : "at line " + std::to_string(at->second.line + 1);
    log_.Add(entry.first, PathOf(Excerpt(entry.first.Scalar())),
             "duplicate key (first " + where + ")", true);
  }
}

bool MapReader::Has(const std::string& key) {
  known_.insert(key);
  if (!valid_) return false;
  const YAML::Node value = static_cast<const YAML::Node&>(node_)[key];  // const: never inserts
  return value.IsDefined() && !value.IsNull();
}

YAML::Node MapReader::Get(const std::string& key) {
  known_.insert(key);
  if (!valid_) return YAML::Node(YAML::NodeType::Undefined);
  // A missing key yields a yaml-cpp "zombie" node that throws on everything but IsDefined();
  // hand out a real undefined node instead.
  const YAML::Node value = static_cast<const YAML::Node&>(node_)[key];  // const: never inserts
  if (!value.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
  log_.Remember(value, PathOf(key));
  return value;
}

void MapReader::Missing(const std::string& key, const std::string& expected) {
  log_.Add(node_, PathOf(key), "missing required key (expected " + expected + ")");
}

std::optional<double> MapReader::Number(const std::string& key, bool required) {
  if (!Has(key)) {
    if (required) Missing(key, "a number");
    return std::nullopt;
  }
  return ReadNumber(log_, Get(key), PathOf(key));
}

std::optional<long long> MapReader::Integer(const std::string& key, bool required) {
  if (!Has(key)) {
    if (required) Missing(key, "an integer");
    return std::nullopt;
  }
  const YAML::Node value = Get(key);
  long long result = 0;
  if (!value.IsScalar() || !YAML::convert<long long>::decode(value, result)) {
    log_.Add(value, PathOf(key), "expected an integer, found " + Describe(value));
    return std::nullopt;
  }
  return result;
}

std::optional<std::string> MapReader::String(const std::string& key, bool required) {
  if (!Has(key)) {
    if (required) Missing(key, "a string");
    return std::nullopt;
  }
  const YAML::Node value = Get(key);
  if (!value.IsScalar()) {
    log_.Add(value, PathOf(key), "expected a string, found " + Describe(value));
    return std::nullopt;
  }
  // Strings (paths) are recorded in result.json and the weights file, whose JSON writer cannot
  // hold text that is not UTF-8: such a config used to fail with exit 1 after the whole run.
  // yaml-cpp passes such bytes through as they are.
  if (!IsUtf8(value.Scalar())) {
    log_.Add(value, PathOf(key), "expected UTF-8 text, found a string that is not valid UTF-8");
    return std::nullopt;
  }
  return value.Scalar();
}

std::optional<std::string> MapReader::Choice(const std::string& key,
                                             const std::vector<std::string>& choices,
                                             bool required) {
  std::string expected = "one of ";
  for (size_t c = 0; c < choices.size(); ++c) expected += (c ? ", " : "") + choices[c];
  if (!Has(key)) {
    if (required) Missing(key, expected);
    return std::nullopt;
  }
  const YAML::Node value = Get(key);
  if (value.IsScalar())
    for (const auto& choice : choices)
      if (value.Scalar() == choice) return choice;
  std::string message = "expected " + expected + "; found " + Describe(value);
  if (value.IsScalar()) {
    const std::string close = ClosestMatch(value.Scalar(), choices);
    if (!close.empty()) message += " (did you mean '" + close + "'?)";
  }
  log_.Add(value, PathOf(key), message);
  return std::nullopt;
}

double MapReader::ByteSize(const std::string& key) {
  if (!Has(key)) return 0;
  const YAML::Node value = Get(key);
  const double bytes = value.IsScalar() ? ParseByteSize(value.Scalar()) : -1;
  if (bytes > 0) return bytes;
  log_.Add(value, PathOf(key),
           "expected a memory size such as 8G, 512M or 1000000 (bytes), found " + Describe(value));
  return 0;
}

MapReader MapReader::Map(const std::string& key) { return MapReader(log_, Get(key), PathOf(key)); }

void MapReader::Finish() {
  if (!valid_) return;
  const std::vector<std::string> known(known_.begin(), known_.end());
  for (const auto& entry : node_) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
    if (known_.count(key)) continue;
    std::string message = "unknown key";
    const std::string close = ClosestMatch(key, known);
    if (!close.empty()) message += "; did you mean '" + close + "'?";
    std::string valid;
    for (const auto& k : known) valid += (valid.empty() ? "" : ", ") + k;
    message += " (valid keys here: " + valid + ")";
    log_.Add(entry.first, PathOf(Excerpt(key)), message);  // a key name may be huge
  }
}

std::optional<double> ReadNumber(IssueLog& log, const YAML::Node& node, const std::string& key) {
  double value = 0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
    log.Add(node, key, "expected a number, found " + Describe(node));
    return std::nullopt;
  }
  if (!std::isfinite(value)) {
    log.Add(node, key, "expected a finite number, found " + Describe(node));
    return std::nullopt;
  }
  return value;
}

std::optional<Vector> ReadVector(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int expected_size) {
  if (!node.IsSequence()) {
    log.Add(node, key, "expected a list of numbers, found " + Describe(node));
    return std::nullopt;
  }
  if (expected_size >= 0 && static_cast<int>(node.size()) != expected_size) {
    log.Add(node, key,
            "expected a list of " + std::to_string(expected_size) + " numbers, found " +
                std::to_string(node.size()));
    return std::nullopt;
  }
  Vector result(static_cast<Eigen::Index>(node.size()));
  bool ok = true;
  for (size_t e = 0; e < node.size(); ++e) {
    const auto value = ReadNumber(log, node[e], key + "[" + std::to_string(e) + "]");
    ok = ok && value.has_value();
    if (value) result[static_cast<Eigen::Index>(e)] = *value;
  }
  if (!ok) return std::nullopt;
  return result;
}

std::optional<Matrix> ReadMatrix(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int rows, int cols) {
  const std::string shape =
      (rows >= 0 ? std::to_string(rows) : "r") + " x " + (cols >= 0 ? std::to_string(cols) : "c");
  if (!node.IsSequence() || node.size() == 0 || !node[0].IsSequence()) {
    log.Add(node, key,
            "expected a " + shape + " matrix as a list of rows, found " + Describe(node));
    return std::nullopt;
  }
  if (rows >= 0 && static_cast<int>(node.size()) != rows) {
    log.Add(node, key,
            "expected a " + shape + " matrix, found " + std::to_string(node.size()) + " rows");
    return std::nullopt;
  }
  const int width = cols >= 0 ? cols : static_cast<int>(node[0].size());
  Matrix result(static_cast<Eigen::Index>(node.size()), width);
  bool ok = true;
  for (size_t r = 0; r < node.size(); ++r) {
    const auto row = ReadVector(log, node[r], key + "[" + std::to_string(r) + "]", width);
    ok = ok && row.has_value();
    if (row) result.row(static_cast<Eigen::Index>(r)) = row->transpose();
  }
  if (!ok) return std::nullopt;
  return result;
}

std::string DescribeNumber(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

double NumberIn(MapReader& map, const std::string& key, double fallback, double lo, bool lo_open,
                double hi, bool hi_open) {
  const auto value = map.Number(key, false);
  if (!value) return fallback;
  const bool low_ok = lo_open ? *value > lo : *value >= lo;
  const bool high_ok = std::isinf(hi) || (hi_open ? *value < hi : *value <= hi);
  if (low_ok && high_ok) return *value;
  std::string range;
  if (std::isinf(hi))
    range = std::string(lo_open ? "> " : ">= ") + DescribeNumber(lo);
  else
    range = std::string("in ") + (lo_open ? "(" : "[") + DescribeNumber(lo) + ", " +
            DescribeNumber(hi) + (hi_open ? ")" : "]");
  map.log().Add(map.Get(key), map.PathOf(key),
                "expected a number " + range + ", found " + DescribeNumber(*value));
  return fallback;
}

long long IntegerIn(MapReader& map, const std::string& key, long long fallback, long long lo,
                    long long hi, const std::string& note) {
  const auto value = map.Integer(key, false);
  if (!value) return fallback;
  if (*value >= lo && *value <= hi) return *value;
  map.log().Add(map.Get(key), map.PathOf(key),
                "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + note +
                    ", found " + std::to_string(*value));
  return fallback;
}

}  // namespace ddpd::io
