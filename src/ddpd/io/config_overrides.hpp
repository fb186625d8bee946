#pragma once
// Command-line overrides of config keys, `--set a.b.c=value`, shared by every subcommand: the
// value is read as YAML (numbers, lists, mappings), missing mappings on the way are created
// and a scalar on the way is replaced by a mapping (--set initial_controls.file=x.csv over
// "zeros"). Issues are reported against the option text, not a file position.

#include <yaml-cpp/yaml.h>

#include <string>

#include "ddpd/io/yaml_reader.hpp"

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

}  // namespace ddpd::io
