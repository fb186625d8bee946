// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A config document as every subcommand reads it: the file's text, parsed into a top-level
// mapping, with command-line overrides `--set a.b.c=value` applied. An override's value is read
// as YAML (numbers, lists, mappings), missing mappings on the way are created and a scalar on
// the way is replaced by a mapping (--set initial_controls.file=x.csv over "zeros"). Issues
// are reported against the option text, not a file position.

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "ddpd/config/yaml_reader.hpp"

namespace ddpd::io {

struct Override {
  std::string text;  // as given
  std::string path;
  std::string value;
};

// Throws ConfigError if text has no '=' or a malformed key path.
Override ParseOverride(const std::string& text);

// Sets override_.path in root; problems go to log.
void ApplyOverride(YAML::Node& root, const Override& override_, IssueLog& log);

// The whole file; throws ConfigError naming it if it cannot be read.
std::string ReadConfigText(const std::string& path);

// The most nodes a config document may expand to (aliases counted at every use).
inline constexpr std::size_t kMaxYamlNodes = 4'000'000;

// Nodes of the tree under root with aliases expanded, counting stops past limit.
std::size_t CountNodes(const YAML::Node& root, std::size_t limit);

// The most levels a config document may nest lists and mappings (the top-level mapping is level
// 1), as for JSON inputs (formats/json_reader.hpp, kMaxJsonDepth): no config needs more than 10.
inline constexpr std::size_t kMaxYamlDepth = 256;

// A list or mapping of the tree under root at level limit + 1 (root is level 1; aliases
// expanded), or an undefined node when it nests at most limit levels. Linear in the nodes.
YAML::Node NodeDeeperThan(const YAML::Node& root, std::size_t limit);

// YAML text -> top-level mapping with the overrides applied (and registered in log, so that
// their issues name the option). Throws ConfigError for a syntax error, a document that is not
// a mapping, or an empty one when empty_message is not empty (else empty = all defaults), or
// one that expands to more than kMaxYamlNodes nodes or nests deeper than kMaxYamlDepth levels
// (also when --set made it so).
YAML::Node ParseDocument(const std::string& text, const std::string& source,
                         const std::vector<Override>& overrides, IssueLog& log,
                         const std::string& empty_message);

}  // namespace ddpd::io
