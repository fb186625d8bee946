// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/config_document.hpp"

#include <yaml-cpp/depthguard.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ddpd/formats/input_file.hpp"

namespace ddpd::io {

// The option as messages name it: an excerpt (a value may be huge or hold control characters).
static std::string OptionText(const std::string& text) { return Excerpt("--set " + text, 120); }

Override ParseOverride(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError({{OptionText(text), "", "expected key.path=value"}});
  const std::string path = text.substr(0, eq);
  if (path.front() == '.' || path.back() == '.' || path.find("..") != std::string::npos)
    throw ConfigError({{OptionText(text), Excerpt(path), "malformed key path"}});
  // Each part is a level of mappings below the top-level one (ParseDocument bounds the depth).
  if (static_cast<std::size_t>(std::count(path.begin(), path.end(), '.')) + 1 >= kMaxYamlDepth)
    throw ConfigError(
        {{OptionText(text), Excerpt(path),
          "the key path has more than " + std::to_string(kMaxYamlDepth - 1) +
              " parts; a config nests at most " + std::to_string(kMaxYamlDepth) + " levels"}});
  return {text, path, text.substr(eq + 1)};
}

void ApplyOverride(YAML::Node& root, const Override& override_, IssueLog& log) {
  YAML::Node value;
  try {
    value = YAML::Load(override_.value);
  } catch (const YAML::Exception& e) {
    log.Add(YAML::Node(), override_.path, "value does not parse as YAML: " + e.msg);
    return;
  }
  std::vector<std::string> parts;
  std::stringstream split(override_.path);
  for (std::string part; std::getline(split, part, '.');) parts.push_back(part);
  YAML::Node current;
  current.reset(root);
  std::string walked;
  for (size_t p = 0; p + 1 < parts.size(); ++p) {
    walked += (walked.empty() ? "" : ".") + parts[p];
    YAML::Node next = current[parts[p]];
    // A scalar is replaced by a mapping: --set initial_controls.file=x.csv over "zeros".
    if (!next.IsDefined() || next.IsNull() || next.IsScalar()) {
      next = YAML::Node(YAML::NodeType::Map);
      current[parts[p]] = next;
      next.reset(current[parts[p]]);
    } else if (!next.IsMap()) {
      log.Add(YAML::Node(), override_.path,
              "cannot set a key below " + Quoted(walked) + ", which is a list, not a mapping");
      return;
    }
    current.reset(next);
  }
  current[parts.back()] = value;
}

std::string ReadConfigText(const std::string& path) {
  // A directory opens as a stream but reads as nothing: it would pass for an empty config
  // (all defaults for `train`); /dev/zero would be read until memory runs out.
  InputText input = ReadInputText(path, "a YAML config file", "config file");
  if (!input.error.empty()) throw ConfigError({{path, "", input.error}});
  return std::move(input.text);
}

std::size_t CountNodes(const YAML::Node& root, std::size_t limit) {
  // Counted when pushed, so the stack never holds more than limit nodes (&a [*a, *a, ...]
  // would otherwise grow it by the list's length at every step).
  std::size_t count = 1;
  std::vector<YAML::Node> pending{root};  // explicit stack: depth is no limit, cycles end at limit
  auto push = [&](const YAML::Node& node) {
    if (++count <= limit) pending.push_back(node);
  };
  while (!pending.empty() && count <= limit) {
    const YAML::Node node = pending.back();
    pending.pop_back();
    if (node.IsSequence()) {
      for (auto child = node.begin(); child != node.end() && count <= limit; ++child) push(*child);
    } else if (node.IsMap()) {
      for (auto entry = node.begin(); entry != node.end() && count <= limit; ++entry) {
        push(entry->first);
        push(entry->second);
      }
    }
  }
  return count;
}

YAML::Node NodeDeeperThan(const YAML::Node& root, std::size_t limit) {
  // An explicit stack of (node, level): the recursion of a reader would be as deep as the tree.
  std::vector<std::pair<YAML::Node, std::size_t>> pending{{root, 1}};
  while (!pending.empty()) {
    const auto [node, level] = pending.back();
    pending.pop_back();
    if (!node.IsSequence() && !node.IsMap()) continue;
    if (level > limit) return node;
    if (node.IsSequence())
      for (const auto& child : node) pending.emplace_back(child, level + 1);
    else
      for (const auto& entry : node) {
        pending.emplace_back(entry.first, level + 1);
        pending.emplace_back(entry.second, level + 1);
      }
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

namespace {

std::string TooDeep() {
  return "the document nests lists and mappings more than " + std::to_string(kMaxYamlDepth) +
         " levels deep (the top-level mapping is level 1); that is the limit on a config";
}

// YAML forbids tabs in indentation, and yaml-cpp then reports only a consequence ("illegal map
// value"), often on another line. The first tab in a line's leading whitespace, at or before the
// line of the error, is the likely cause: its 1-based line and column, or {0, 0}.
std::pair<int, int> IndentationTab(const std::string& text, int error_line) {
  int line = 1;
  for (size_t start = 0; start <= text.size() && (error_line <= 0 || line <= error_line + 1);
       ++line) {
    const size_t end = std::min(text.find('\n', start), text.size());
    for (size_t c = start; c < end && (text[c] == ' ' || text[c] == '\t'); ++c)
      if (text[c] == '\t') return {line, static_cast<int>(c - start) + 1};
    start = end + 1;
  }
  return {0, 0};
}

}  // namespace

YAML::Node ParseDocument(const std::string& text, const std::string& source,
                         const std::vector<Override>& overrides, IssueLog& log,
                         const std::string& empty_message) {
  YAML::Node document;
  try {
    document = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own bound on its recursion (about 500 levels), reported as the config's.
    const std::string where = e.mark.is_null() ? source
                                               : source + ":" + std::to_string(e.mark.line + 1) +
                                                     ":" + std::to_string(e.mark.column + 1);
    throw ConfigError({{where, "", TooDeep()}});
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null() ? source
                                               : source + ":" + std::to_string(e.mark.line + 1) +
                                                     ":" + std::to_string(e.mark.column + 1);
    const auto [tab_line, tab_column] =
        IndentationTab(text, e.mark.is_null() ? 0 : e.mark.line + 1);
    if (tab_line > 0)
      throw ConfigError(
          {{source + ":" + std::to_string(tab_line) + ":" + std::to_string(tab_column), "",
            "YAML syntax error: a tab in the indentation; YAML forbids tabs for indentation, "
            "indent with spaces (the parser reported: " +
                e.msg + ")"}});
    throw ConfigError({{where, "", "YAML syntax error: " + e.msg}});
  }
  if (!document.IsDefined() || document.IsNull()) {
    if (!empty_message.empty()) throw ConfigError({{source, "", empty_message}});
    document = YAML::Node(YAML::NodeType::Map);
  }
  if (!document.IsMap())
    throw ConfigError(
        {{source, "", "expected a mapping at the top level, found " + Describe(document)}});
  for (const auto& o : overrides) {
    log.AddOverride(o.path, OptionText(o.text));
    ApplyOverride(document, o, log);
  }
  // Aliases let a small file describe a huge tree (a 250 KB file, a 10000 x 10000 matrix) or
  // an endless one (&a [*a]); the readers would then expand it. Count first, with a bound.
  if (CountNodes(document, kMaxYamlNodes) > kMaxYamlNodes)
    throw ConfigError(
        {{source, "",
          "the document expands to more than " + std::to_string(kMaxYamlNodes) +
              " YAML nodes (values, lists and mappings, with every alias counted where it is "
              "used); that is the limit on a config"}});
  if (const YAML::Node deep = NodeDeeperThan(document, kMaxYamlDepth); deep.IsDefined()) {
    const YAML::Mark mark = deep.Mark();
    const std::string where = mark.is_null() ? source
                                             : source + ":" + std::to_string(mark.line + 1) + ":" +
                                                   std::to_string(mark.column + 1);
    throw ConfigError({{where, "", TooDeep()}});
  }
  return document;
}

}  // namespace ddpd::io
