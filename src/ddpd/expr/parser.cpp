// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/parser.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "ddpd/core/delay_steps.hpp"
#include "ddpd/core/read_number.hpp"

namespace ddpd::expr {
namespace {

struct Function {
  const char* name;
  Op op;
  int arity;
};
constexpr Function kFunctions[] = {
    {"sin", Op::kSin, 1},   {"cos", Op::kCos, 1},     {"tan", Op::kTan, 1},
    {"exp", Op::kExp, 1},   {"log", Op::kLog, 1},     {"sqrt", Op::kSqrt, 1},
    {"tanh", Op::kTanh, 1}, {"sinh", Op::kSinh, 1},   {"cosh", Op::kCosh, 1},
    {"atan", Op::kAtan, 1}, {"atan2", Op::kAtan2, 2}, {"pow", Op::kPow, 2},
};

const Function* FindFunction(const std::string& name) {
  for (const Function& f : kFunctions)
    if (name == f.name) return &f;
  return nullptr;
}

std::string Number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.12g", v);
  return buffer;
}

// Thrown inside the parser only; ParseExpression turns it into an issue.
struct Failure {
  size_t position;  // 0-based
  std::string expected, found, hint;
};

enum class Tok {
  kNumber,
  kName,
  kPlus,
  kMinus,
  kStar,
  kSlash,
  kCaret,
  kLParen,
  kRParen,
  kComma,
  kEnd
};

struct Token {
  Tok kind = Tok::kEnd;
  size_t begin = 0, end = 0;
  double value = 0;
};

class Parser {
 public:
  Parser(const std::string& text, const NameSpace& names, Graph& graph, SymbolTable& symbols)
      : text_(text), names_(names), graph_(graph), symbols_(symbols) {
    Advance();
  }

  int Parse() {
    if (token_.kind == Tok::kEnd)
      throw Failure{token_.begin, "an expression",
                    text_.empty() ? "an empty string" : "only spaces", ""};
    const int root = Expression();
    if (token_.kind != Tok::kEnd)
      throw Failure{token_.begin, "an operator or the end of the expression", Describe(token_), ""};
    return root;
  }

 private:
  std::string Text(const Token& t) const { return text_.substr(t.begin, t.end - t.begin); }
  std::string Describe(const Token& t) const {
    return t.kind == Tok::kEnd ? "the end of the expression" : "'" + Text(t) + "'";
  }

  void Advance() {
    size_t p = token_.end;
    while (p < text_.size() && std::isspace(static_cast<unsigned char>(text_[p]))) ++p;
    token_ = Token{Tok::kEnd, p, p, 0};
    if (p >= text_.size()) return;
    const char c = text_[p];
    const auto single = [&](Tok kind) { token_ = Token{kind, p, p + 1, 0}; };
    switch (c) {
      case '+':
        return single(Tok::kPlus);
      case '-':
        return single(Tok::kMinus);
      case '*':
        return single(Tok::kStar);
      case '/':
        return single(Tok::kSlash);
      case '^':
        return single(Tok::kCaret);
      case '(':
        return single(Tok::kLParen);
      case ')':
        return single(Tok::kRParen);
      case ',':
        return single(Tok::kComma);
      default:
        break;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return LexNumber(p);
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      size_t e = p;
      while (e < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[e])) || text_[e] == '_'))
        ++e;
      token_ = Token{Tok::kName, p, e, 0};
      return;
    }
    // One UTF-8 character (lead byte and continuation bytes) for the message.
    size_t e = p + 1;
    while (e < text_.size() && (static_cast<unsigned char>(text_[e]) & 0xC0) == 0x80) ++e;
    throw Failure{p, "a number, a name, an operator (+ - * / ^), '(', ')' or ','",
                  "'" + text_.substr(p, e - p) + "'", ""};
  }

  void LexNumber(size_t p) {
    const auto digits = [&](size_t q) {
      while (q < text_.size() && std::isdigit(static_cast<unsigned char>(text_[q]))) ++q;
      return q;
    };
    size_t e = digits(p);
    bool any = e > p;
    if (e < text_.size() && text_[e] == '.') {
      const size_t f = digits(e + 1);
      any = any || f > e + 1;
      e = f;
    }
    if (!any) throw Failure{p, "a digit before or after '.'", "'.'", ""};
    if (e < text_.size() && (text_[e] == 'e' || text_[e] == 'E')) {
      size_t q = e + 1;
      if (q < text_.size() && (text_[q] == '+' || text_[q] == '-')) ++q;
      const size_t f = digits(q);
      if (f == q)
        throw Failure{
            e, "digits after the exponent '" + std::string(1, text_[e]) + "'",
            q < text_.size() ? "'" + text_.substr(q, 1) + "'" : "the end of the expression", ""};
      e = f;
    }
    double value = 0;
    if (!ReadFiniteNumber(text_.data() + p, text_.data() + e, value))
      throw Failure{p, "a finite number", "'" + text_.substr(p, e - p) + "'", ""};
    token_ = Token{Tok::kNumber, p, e, value};
  }

  void Enter(const Token& at) {
    if (++depth_ > kMaxNesting)
      throw Failure{at.begin, "at most " + std::to_string(kMaxNesting) + " nested levels",
                    "deeper nesting", ""};
  }

  int Checked(int id, size_t position) {
    if (graph_.IsConstant(id) && !std::isfinite(graph_.node(id).c))
      throw Failure{position, "a finite value",
                    Number(graph_.node(id).c) + " (a constant subexpression)", ""};
    return id;
  }

  int Expression() {
    Enter(token_);
    int left = Term();
    while (token_.kind == Tok::kPlus || token_.kind == Tok::kMinus) {
      const Token op = token_;
      Advance();
      const int right = Term();
      left = Checked(op.kind == Tok::kPlus ? graph_.Add(left, right) : graph_.Sub(left, right),
                     op.begin);
    }
    --depth_;
    return left;
  }

  int Term() {
    int left = Unary();
    while (token_.kind == Tok::kStar || token_.kind == Tok::kSlash) {
      const Token op = token_;
      Advance();
      const int right = Unary();
      left = Checked(op.kind == Tok::kStar ? graph_.Mul(left, right) : graph_.Div(left, right),
                     op.begin);
    }
    return left;
  }

  int Unary() {
    if (token_.kind == Tok::kMinus || token_.kind == Tok::kPlus) {
      const Token op = token_;
      Enter(op);
      Advance();
      const int operand = Unary();
      --depth_;
      return op.kind == Tok::kMinus ? graph_.Neg(operand) : operand;
    }
    return Power();
  }

  int Power() {
    const int base = Primary();
    if (token_.kind != Tok::kCaret) return base;
    const Token op = token_;
    Enter(op);
    Advance();
    const int exponent = Unary();
    --depth_;
    return Checked(graph_.Make(Op::kPow, base, exponent), op.begin);
  }

  int Primary() {
    const Token t = token_;
    switch (t.kind) {
      case Tok::kNumber:
        Advance();
        return graph_.Constant(t.value);
      case Tok::kLParen: {
        Advance();
        const int inner = Expression();
        Expect(Tok::kRParen, "')' to close the '(' at column " + std::to_string(t.begin + 1));
        return inner;
      }
      case Tok::kName:
        return Name();
      default:
        throw Failure{t.begin, "a number, a name or '('", Describe(t), ""};
    }
  }

  void Expect(Tok kind, const std::string& what) {
    if (token_.kind != kind) throw Failure{token_.begin, what, Describe(token_), ""};
    Advance();
  }

  std::vector<std::string> Candidates(bool with_functions) const {
    std::vector<std::string> c;
    for (const auto& s : names_.states) c.push_back(s);
    if (names_.controls_allowed)
      for (const auto& s : names_.controls) c.push_back(s);
    for (const auto& p : names_.parameters) c.push_back(p.name);
    c.push_back("t");
    c.push_back("pi");
    if (with_functions) {
      for (const Function& f : kFunctions) c.push_back(f.name);
      if (names_.lag_allowed) {
        c.push_back("lag");
        if (names_.dt > 0) c.push_back("delay");
      }
    }
    return c;
  }

  int IndexOf(NameSpace::Declared::Kind kind, const std::string& name) const {
    const NameSpace::Declared d = names_.Find(name);
    return d.kind == kind ? d.index : -1;
  }
  std::string Closest(const std::string& name, bool with_functions) const {
    return names_.TakeHint() ? ClosestName(name, Candidates(with_functions)) : "";
  }

  int Name() {
    const Token t = token_;
    const std::string name = Text(t);
    Advance();
    const bool call = token_.kind == Tok::kLParen;
    if (name == "lag" || name == "delay") {
      if (!call) throw Failure{token_.begin, "'(' after '" + name + "'", Describe(token_), ""};
      return Delayed(t, name == "delay");
    }
    if (const Function* f = FindFunction(name)) {
      if (!call)
        throw Failure{token_.begin, "'(' after the function '" + name + "'", Describe(token_), ""};
      return Call(t, *f);
    }
    if (call) {
      const std::string close = Closest(name, true);
      throw Failure{t.begin, "a function name before '('", "'" + name + "'",
                    FindFunction(close) ? "did you mean '" + close + "'?" : ""};
    }
    return Variable(t, name);
  }

  int Variable(const Token& t, const std::string& name) {
    using Kind = NameSpace::Declared::Kind;
    const NameSpace::Declared d = names_.Find(name);
    if (d.kind == Kind::kState) return graph_.Variable(symbols_.State(d.index, 0));
    if (d.kind == Kind::kControl) {
      if (!names_.controls_allowed)
        throw Failure{t.begin, "no control in " + names_.context, "the control '" + name + "'", ""};
      return graph_.Variable(symbols_.Control(d.index));
    }
    if (d.kind == Kind::kParameter) return graph_.Constant(names_.parameters[d.index].value);
    if (name == "t") return graph_.Variable(symbols_.Time());
    if (name == "pi") return graph_.Constant(3.141592653589793238462643383279502884);
    const std::string close = Closest(name, true);
    throw Failure{t.begin, "a state, control, parameter, t or pi",
                  "the unknown name '" + name + "'",
                  close.empty() ? "" : "did you mean '" + close + "'?"};
  }

  // Arguments of a call, after the '(' (current token); returns (node, start) per argument.
  std::vector<std::pair<int, size_t>> Arguments(const Token open) {
    Enter(open);
    std::vector<std::pair<int, size_t>> args;
    Advance();  // '('
    if (token_.kind == Tok::kRParen) {
      Advance();
      --depth_;
      return args;
    }
    for (;;) {
      const size_t start = token_.begin;
      args.emplace_back(Expression(), start);
      if (token_.kind == Tok::kComma) {
        Advance();
        continue;
      }
      Expect(Tok::kRParen,
             "',' or ')' to close the '(' at column " + std::to_string(open.begin + 1));
      break;
    }
    --depth_;
    return args;
  }

  static std::string Count(size_t n) {
    return std::to_string(n) + (n == 1 ? " argument" : " arguments");
  }

  int Call(const Token& t, const Function& f) {
    const auto args = Arguments(token_);
    if (static_cast<int>(args.size()) != f.arity)
      throw Failure{t.begin, std::string(f.name) + "() with " + Count(f.arity), Count(args.size()),
                    ""};
    const int node = graph_.Make(f.op, args[0].first, f.arity == 2 ? args[1].first : -1);
    return Checked(node, t.begin);
  }

  int Delayed(const Token& t, bool seconds) {
    const std::string fn = seconds ? "delay" : "lag";
    if (!names_.lag_allowed)
      throw Failure{t.begin, "no " + fn + "() in " + names_.context, "'" + fn + "('", ""};
    if (seconds && !(names_.dt > 0))
      throw Failure{
          t.begin, "lag(name, steps) (delay(name, seconds) needs an ode model with a time step dt)",
          "'delay('", ""};
    const Token open = token_;
    Enter(open);
    Advance();
    const Token name_token = token_;
    if (name_token.kind != Tok::kName)
      throw Failure{name_token.begin,
                    "a state or a control name as the first argument of " + fn + "()",
                    Describe(name_token), ""};
    const std::string name = Text(name_token);
    using Kind = NameSpace::Declared::Kind;
    const NameSpace::Declared declared = names_.Find(name);
    if (declared.kind != Kind::kState && declared.kind != Kind::kControl) {
      std::vector<std::string> candidates = names_.states;
      if (names_.controls_allowed)
        candidates.insert(candidates.end(), names_.controls.begin(), names_.controls.end());
      const std::string close = names_.TakeHint() ? ClosestName(name, candidates) : "";
      std::string hint = close.empty() ? "" : "did you mean '" + close + "'?";
      // The likely mistake: dead time on an input the model forgot to declare.
      if (names_.controls.empty() && names_.controls_allowed && declared.kind == Kind::kNone)
        hint += std::string(hint.empty() ? "" : " ") +
                "the model declares no controls: a delayed control must be listed under "
                "controls";
      throw Failure{name_token.begin, "a state or a control as the first argument of " + fn + "()",
                    declared.kind == Kind::kParameter ? "the parameter '" + name + "'"
                                                      : "the unknown name '" + name + "'",
                    hint};
    }
    if (declared.kind == Kind::kControl && !names_.controls_allowed)
      throw Failure{name_token.begin, "no control in " + names_.context,
                    "the control '" + name + "'", ""};
    const bool control = declared.kind == Kind::kControl;
    Advance();
    Expect(Tok::kComma,
           "',' and the " + std::string(seconds ? "delay in seconds" : "number of steps"));
    const size_t amount_at = token_.begin;
    const int amount = Expression();
    Expect(Tok::kRParen, "')' to close the '(' at column " + std::to_string(open.begin + 1));
    --depth_;
    if (!graph_.IsConstant(amount))
      throw Failure{
          amount_at,
          std::string("a constant ") + (seconds ? "delay (numbers and parameters only)"
                                                : "number of steps (numbers and parameters only)"),
          "an expression of states, controls or t", ""};
    const double value = graph_.node(amount).c;
    double steps = value;
    if (seconds) {
      if (!(value >= 0)) throw Failure{amount_at, "a delay >= 0 (seconds)", Number(value), ""};
      if (!std::isfinite(value))
        throw Failure{amount_at, "a finite delay (seconds)", Number(value), ""};
      steps = value / names_.dt;
      const std::optional<double> whole = WholeDelaySteps(steps);
      if (!whole)
        throw Failure{amount_at,
                      "a whole multiple of dt = " + Number(names_.dt) + " (within 1e-9 steps)",
                      Number(value) + " s = " + Number(steps) + " steps", ""};
      steps = *whole;
    } else {
      if (!(value >= 0) || value != std::floor(value))
        throw Failure{amount_at, "a non-negative whole number of steps", Number(value), ""};
    }
    if (steps > kMaxLag)
      throw Failure{amount_at, "at most " + std::to_string(kMaxLag) + " steps",
                    Number(steps) + " steps", ""};
    const int lag = static_cast<int>(steps);
    return graph_.Variable(control ? symbols_.Control(declared.index, lag)
                                   : symbols_.State(declared.index, lag));
  }

  const std::string& text_;
  const NameSpace& names_;
  Graph& graph_;
  SymbolTable& symbols_;
  Token token_;
  int depth_ = 0;
};

}  // namespace

int SymbolTable::Find(const Symbol& s) {
  // index < 2^31 and lag <= kMaxLag < 2^30 (parser), kind < 4: one 64-bit key.
  const std::uint64_t key =
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(s.index)) << 32) |
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(s.lag)) << 2) |
      static_cast<std::uint64_t>(s.kind);
  const auto [it, inserted] = index_.emplace(key, size());
  if (inserted) symbols_.push_back(s);
  return it->second;
}

NameSpace::Declared NameSpace::Find(const std::string& name) const {
  if (!indexed_) {
    index_.reserve(states.size() + controls.size() + parameters.size());
    using Kind = Declared::Kind;
    for (size_t i = 0; i < states.size(); ++i)
      index_.emplace(states[i], Declared{Kind::kState, static_cast<int>(i)});
    for (size_t i = 0; i < controls.size(); ++i)
      index_.emplace(controls[i], Declared{Kind::kControl, static_cast<int>(i)});
    for (size_t i = 0; i < parameters.size(); ++i)
      index_.emplace(parameters[i].name, Declared{Kind::kParameter, static_cast<int>(i)});
    indexed_ = true;
  }
  const auto it = index_.find(name);
  return it == index_.end() ? Declared{} : it->second;
}

const std::vector<std::string>& ReservedNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Function& f : kFunctions) n.push_back(f.name);
    n.insert(n.end(), {"lag", "delay", "t", "pi"});
    return n;
  }();
  return names;
}

void CheckNames(const std::vector<std::string>& states, const std::vector<std::string>& controls,
                const std::vector<NamedValue>& parameters, std::vector<ExpressionIssue>& issues) {
  struct Declared {
    Part part;
    int index;
    const char* kind;
  };
  std::unordered_map<std::string, Declared> seen;
  seen.reserve(states.size() + controls.size() + parameters.size());
  const auto check = [&](const std::string& name, Part part, int index, const char* kind) {
    ExpressionIssue issue{part, index, name, 0, "", "", ""};
    bool identifier =
        !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_');
    for (char c : name)
      identifier = identifier && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
    if (!identifier) {
      issue.expected =
          std::string("a ") + kind + " name of letters, digits and '_', not starting with a digit";
      issue.found = "'" + name + "'";
      issues.push_back(issue);
      return;
    }
    static const std::unordered_set<std::string> reserved(ReservedNames().begin(),
                                                          ReservedNames().end());
    if (reserved.count(name)) {
      issue.expected =
          std::string("a ") + kind + " name that is not a function, lag, delay, t or pi";
      issue.found = "'" + name + "', which would shadow the built-in";
      issues.push_back(issue);
      return;
    }
    const auto [it, inserted] = seen.emplace(name, Declared{part, index, kind});
    if (!inserted) {
      const Declared& where = it->second;
      issue.expected = std::string("a ") + kind + " name used once";
      issue.found =
          "'" + name + "', already declared as " + where.kind + " " + std::to_string(where.index);
      issues.push_back(issue);
    }
  };
  if (states.empty())
    issues.push_back({Part::kStateName, -1, "", 0, "at least one state", "none", ""});
  for (size_t i = 0; i < states.size(); ++i)
    check(states[i], Part::kStateName, static_cast<int>(i), "state");
  for (size_t i = 0; i < controls.size(); ++i)
    check(controls[i], Part::kControlName, static_cast<int>(i), "control");
  for (size_t i = 0; i < parameters.size(); ++i) {
    check(parameters[i].name, Part::kParameterName, static_cast<int>(i), "parameter");
    if (!std::isfinite(parameters[i].value))
      issues.push_back({Part::kParameterName, static_cast<int>(i), parameters[i].name, 0,
                        "a finite value", Number(parameters[i].value), ""});
  }
}

int ParseExpression(const std::string& text, const NameSpace& names, Graph& graph,
                    SymbolTable& symbols, const ExpressionIssue& where,
                    std::vector<ExpressionIssue>& issues) {
  try {
    Parser parser(text, names, graph, symbols);
    return parser.Parse();
  } catch (const Failure& f) {
    ExpressionIssue issue = where;
    issue.column = static_cast<int>(f.position) + 1;
    issue.expected = f.expected;
    issue.found = f.found;
    issue.hint = f.hint;
    issues.push_back(std::move(issue));
    return -1;
  }
}

}  // namespace ddpd::expr
