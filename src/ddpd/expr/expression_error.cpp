// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/expression_error.hpp"

#include <algorithm>

namespace ddpd::expr {
namespace {

std::string PartText(const ExpressionIssue& issue) {
  const std::string index = issue.index >= 0 ? "[" + std::to_string(issue.index) + "]" : "";
  switch (issue.part) {
    case Part::kEquation:
      return "equation '" + issue.name + "'";
    case Part::kStateName:
      return "states" + index;
    case Part::kControlName:
      return "controls" + index;
    case Part::kParameterName:
      return "parameters" + index;
    case Part::kStageCost:
      return "stage cost";
    case Part::kTerminalCost:
      return "terminal cost";
    case Part::kModel:
      return "model";
  }
  return "model";
}

std::string Join(const std::vector<ExpressionIssue>& issues) {
  std::string text;
  for (const ExpressionIssue& issue : issues) {
    if (!text.empty()) text += '\n';
    text += issue.ToString();
  }
  return text;
}

}  // namespace

std::string ExpressionIssue::ToString() const {
  std::string text = PartText(*this);
  if (column > 0) text += ", column " + std::to_string(column);
  text += ": expected " + expected + ", found " + found;
  if (!hint.empty()) text += "; " + hint;
  return text;
}

ExpressionError::ExpressionError(std::vector<ExpressionIssue> issues)
    : std::runtime_error(Join(issues)), issues_(std::move(issues)) {}

std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = 3;  // suggest at most 2 edits away
  std::vector<size_t> row, previous;
  for (const std::string& c : candidates) {
    // Levenshtein distance, two rows.
    previous.resize(c.size() + 1);
    row.resize(c.size() + 1);
    for (size_t j = 0; j <= c.size(); ++j) previous[j] = j;
    for (size_t i = 1; i <= word.size(); ++i) {
      row[0] = i;
      for (size_t j = 1; j <= c.size(); ++j)
        row[j] = std::min(
            {previous[j] + 1, row[j - 1] + 1, previous[j - 1] + (word[i - 1] == c[j - 1] ? 0 : 1)});
      std::swap(row, previous);
    }
    const size_t distance = previous[c.size()];
    if (distance < best_distance && distance < word.size()) {
      best_distance = distance;
      best = c;
    }
  }
  return best;
}

}  // namespace ddpd::expr
