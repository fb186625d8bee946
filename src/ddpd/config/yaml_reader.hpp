// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Strict, error-collecting access to a YAML document.
//
// A MapReader wraps one mapping. Every key the code asks for (present or not) becomes a
// known key; Finish() reports each present key that was never asked for as unknown, with a
// "did you mean" from the known ones. Getters never throw: a wrong value is recorded as an
// issue (location, key path, expected, found) and a default is returned, so one pass over
// a config reports all of its problems.

#include <yaml-cpp/yaml.h>

#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/core/enum_names.hpp"
#include "ddpd/core/window.hpp"

namespace ddpd::io {

class IssueLog {
 public:
  explicit IssueLog(std::string file) : file_(std::move(file)) {}
  // Key paths set from the command line, with the option text that set them.
  void AddOverride(const std::string& path, const std::string& option) {
    overrides_[path] = option;
  }

  // file_position: name the node's place in the file even if key was set from the command line.
  void Add(const YAML::Node& node, const std::string& key, const std::string& message,
           bool file_position = false);
  // An issue found outside the YAML (e.g. in a file a key names), already located.
  void AddIssue(ConfigIssue issue) { issues_.push_back(std::move(issue)); }
  bool empty() const { return issues_.empty(); }
  // Where the value at key is: "file:line:column", or the --set option that set it.
  std::string LocationOf(const YAML::Node& node, const std::string& key) const {
    return Location(node, key, false);
  }
  // Every key path a MapReader found in the document, with LocationOf its value: checks made
  // after the YAML is gone (sizes against a policy, a plant, a CSV file) still name the line.
  const std::map<std::string, std::string>& locations() const { return locations_; }
  void Remember(const YAML::Node& node, const std::string& key) {
    if (node.IsDefined()) locations_.emplace(key, Location(node, key, false));
  }
  const std::vector<ConfigIssue>& issues() const { return issues_; }
  const std::string& file() const { return file_; }

 private:
  std::string Location(const YAML::Node& node, const std::string& key, bool file_position) const;
  std::string file_;
  std::map<std::string, std::string> overrides_;
  std::map<std::string, std::string> locations_;
  std::vector<ConfigIssue> issues_;
};

// A number for messages: up to 12 significant digits.
std::string DescribeNumber(double value);

// Text of a node for "found ..." in messages: a scalar's value, or its kind.
std::string Describe(const YAML::Node& node);

class MapReader {
 public:
  // node must be a mapping (else an issue is logged and every getter returns defaults).
  MapReader(IssueLog& log, const YAML::Node& node, std::string path);

  bool Has(const std::string& key);
  YAML::Node Get(const std::string& key);  // marks known; null node if absent
  std::string PathOf(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const YAML::Node& node() const { return node_; }
  IssueLog& log() { return log_; }

  // Typed getters. 'required' logs a missing key; otherwise fallback is returned.
  std::optional<double> Number(const std::string& key, bool required);
  double Number(const std::string& key, double fallback) {
    return Number(key, false).value_or(fallback);
  }
  std::optional<long long> Integer(const std::string& key, bool required);
  std::optional<std::string> Choice(const std::string& key, const std::vector<std::string>& choices,
                                    bool required);
  std::optional<std::string> String(const std::string& key, bool required);
  MapReader Map(const std::string& key);  // absent: an empty reader
  // A word of an enum's name table (core/enum_names.hpp).
  template <class Enum, std::size_t N>
  std::optional<Enum> Choice(const std::string& key, const EnumName<Enum> (&names)[N],
                             bool required) {
    const auto word = Choice(key, NamesOf(names), required);
    return word ? ValueOf(names, *word) : std::nullopt;
  }
  // A memory size ("8G", "512M", "1.5GiB" or a number of bytes): bytes, 0 if absent.
  double ByteSize(const std::string& key);

  void Finish();  // logs unknown keys

 private:
  void Missing(const std::string& key, const std::string& expected);
  IssueLog& log_;
  YAML::Node node_;
  std::string path_;
  bool valid_;
  std::set<std::string> known_;
};

// Value conversions that log issues against (node, key path).
std::optional<double> ReadNumber(IssueLog& log, const YAML::Node& node, const std::string& key);
std::optional<Vector> ReadVector(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int expected_size /* -1: any */);
std::optional<Matrix> ReadMatrix(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int rows /* -1: any */, int cols /* -1: any */);

// An optional number with a range: logs against the key's node and returns fallback when absent
// or out of range. lo/hi bound the value (open when *_open); hi = inf for no upper bound.
double NumberIn(MapReader& map, const std::string& key, double fallback, double lo, bool lo_open,
                double hi = std::numeric_limits<double>::infinity(), bool hi_open = false);
// An optional integer in lo..hi; note is added to the expected range in the message.
long long IntegerIn(MapReader& map, const std::string& key, long long fallback, long long lo,
                    long long hi, const std::string& note = "");

}  // namespace ddpd::io
