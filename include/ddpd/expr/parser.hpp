// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Parser of the expression language into a Graph.
//
//   expression := term (('+' | '-') term)*
//   term       := unary (('*' | '/') unary)*
//   unary      := ('-' | '+') unary | power
//   power      := primary ('^' unary)?          right-associative, binds tighter than unary
//                                                minus: -x^2 = -(x^2), 2^-1 = 0.5
//   primary    := number | name | function '(' expression (',' expression)* ')'
//               | 'lag' '(' name ',' steps ')' | 'delay' '(' name ',' seconds ')'
//                                                name: a state or a control
//               | '(' expression ')'
// Numbers are C's: 1, 1.5, .5, 1., 1e-3, 2.5E+4. Names: [A-Za-z_][A-Za-z0-9_]*. Built in:
// pi, t, and the functions sin cos tan exp log sqrt tanh sinh cosh atan (one argument),
// atan2 pow (two). Parameters are replaced by their values while parsing, so everything that
// depends only on numbers and parameters is folded into one constant.
// Columns in errors are 1-based byte offsets into the expression string.

#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ddpd/expr/expression_error.hpp"
#include "ddpd/expr/graph.hpp"

namespace ddpd::expr {

// What a variable symbol of the graph stands for.
struct Symbol {
  enum class Kind { kState, kControl, kTime, kAuxiliary };
  Kind kind;
  int index;    // state, control or auxiliary index
  int lag = 0;  // states and controls: steps back (0 = current)
};

class SymbolTable {
 public:
  // Each lookup is one hash probe, so a model of 10^5 states is parsed in linear time.
  int State(int index, int lag) { return Find(Symbol{Symbol::Kind::kState, index, lag}); }
  int Control(int index, int lag = 0) { return Find(Symbol{Symbol::Kind::kControl, index, lag}); }
  int Time() { return Find(Symbol{Symbol::Kind::kTime, 0, 0}); }
  int Auxiliary(int index) { return Find(Symbol{Symbol::Kind::kAuxiliary, index, 0}); }
  const Symbol& operator[](int symbol) const { return symbols_[symbol]; }
  int size() const { return static_cast<int>(symbols_.size()); }

 private:
  int Find(const Symbol& s);
  std::vector<Symbol> symbols_;
  std::unordered_map<std::uint64_t, int> index_;  // (kind, index, lag) -> symbol
};

struct NamedValue {
  std::string name;
  double value = 0;
};

// The names an expression may use and what is allowed in it.
struct NameSpace {
  std::vector<std::string> states, controls;
  std::vector<NamedValue> parameters;
  bool controls_allowed = true;  // false in a terminal cost
  bool lag_allowed = true;       // false in a cost (it acts on the current state only)
  double dt = 0;                 // > 0: delay(name, seconds) is allowed, lag = seconds / dt
  // Why lag()/delay()/a control are not allowed, for the message ("a cost ...").
  std::string context;

  // What a name is: a state (index into states), a control or a parameter; kind kNone when
  // it is none of them. States shadow controls and controls parameters (names declared twice
  // are reported by CheckNames). One hash lookup: the index is built on the first call, so the
  // lists must not change after it.
  struct Declared {
    enum class Kind { kNone, kState, kControl, kParameter };
    Kind kind = Kind::kNone;
    int index = -1;
  };
  Declared Find(const std::string& name) const;
  // Whether an unknown name may still get a did-you-mean hint (each costs a pass over every
  // declared name; only the first kMaxHints get one, so a file of 10^5 mistakes stays linear).
  bool TakeHint() const { return hints_given_++ < kMaxHints; }
  static constexpr int kMaxHints = 100;

 private:
  mutable std::unordered_map<std::string, Declared> index_;
  mutable bool indexed_ = false;
  mutable int hints_given_ = 0;
};

// The reserved words: the functions, lag, delay, t and pi.
const std::vector<std::string>& ReservedNames();

// Parses text into graph (variables from symbols). On an error, appends one issue (a copy of
// where with column, expected, found and hint filled in) and returns -1.
int ParseExpression(const std::string& text, const NameSpace& names, Graph& graph,
                    SymbolTable& symbols, const ExpressionIssue& where,
                    std::vector<ExpressionIssue>& issues);

// Checks the declared names: identifiers ([A-Za-z_][A-Za-z0-9_]*), none reserved, none
// declared twice across states, controls and parameters, parameter values finite, at least
// one state. Appends one issue per problem. Linear in the number of names (a hash set).
void CheckNames(const std::vector<std::string>& states, const std::vector<std::string>& controls,
                const std::vector<NamedValue>& parameters, std::vector<ExpressionIssue>& issues);

// Largest lag (in steps) an expression may use: bounds the window the caller allocates.
constexpr int kMaxLag = 1000000;
// Deepest nesting of parentheses, function calls and unary signs.
constexpr int kMaxNesting = 256;

}  // namespace ddpd::expr
