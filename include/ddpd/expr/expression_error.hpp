// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Errors of the expression language (parse and compile), each naming which piece of the
// specification it is in, the 1-based column inside that expression string (0 when the issue
// is not inside an expression, e.g. a duplicate state name), what was expected and what was
// found. The YAML layer prefixes the file:line:column of the YAML value: for an issue inside an
// expression the file column of the character is the value's column plus column - 1 for a plain
// one-line scalar (quoted or block scalars need the reader's own offset).

#include <stdexcept>
#include <string>
#include <vector>

namespace ddpd::expr {

// Which part of a specification an issue is in.
enum class Part {
  kEquation,       // equations[index], the equation of the state called `name`
  kStateName,      // states[index]
  kControlName,    // controls[index]
  kParameterName,  // parameters[index] (name or value)
  kStageCost,      // the stage cost expression
  kTerminalCost,   // the terminal cost expression
  kModel,          // the model as a whole (e.g. dt)
};

struct ExpressionIssue {
  Part part = Part::kModel;
  int index = -1;    // position in its list (equations, states, ...), -1 if none
  std::string name;  // the equation's state, the offending name, or "" (cost, model)
  int column = 0;    // 1-based column inside the expression string, 0: not in an expression
  std::string expected;
  std::string found;
  std::string hint;  // e.g. "did you mean 'x1'?", may be empty
  // "equation 'x2', column 7: expected ..., found ...; did you mean 'x1'?"
  std::string ToString() const;
};

// Thrown by the compilers with every issue they found (at least one); what() joins them.
class ExpressionError : public std::runtime_error {
 public:
  explicit ExpressionError(std::vector<ExpressionIssue> issues);
  const std::vector<ExpressionIssue>& issues() const { return issues_; }

 private:
  std::vector<ExpressionIssue> issues_;
};

// The closest candidate by edit distance (at most 2 edits, and fewer than the word's length),
// or "" when none is close enough. Independent of the I/O layer's ClosestMatch on purpose: the
// engine depends on Eigen and the standard library only.
std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace ddpd::expr
