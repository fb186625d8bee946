// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/result_writer.hpp"

#include <charconv>
#include <cmath>
#include <map>
#include <stdexcept>

#include "ddpd/formats/column_names.hpp"
#include "ddpd/formats/csv_field.hpp"
#include "ddpd/formats/json_layout.hpp"
#include "ddpd/formats/json_stream.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/formats/policy_file.hpp"
#include "ddpd/formats/time_grid.hpp"
#include "ddpd/output/output_directory.hpp"

namespace ddpd::io {
namespace {

// A wall-clock value, or null when timings are off (the file is then the same on every run).
nlohmann::json Seconds(double seconds, bool timings) {
  return timings ? nlohmann::json(seconds) : nlohmann::json();
}

nlohmann::json IterationJson(const IterationRecord& r, bool timings, bool constrained) {
  nlohmann::json record = {{"iteration", r.iteration},
                           {"cost", r.cost},
                           {"expected_reduction", r.expected_reduction},
                           {"actual_reduction", r.actual_reduction},
                           {"alpha", r.alpha},
                           {"mu", r.mu},
                           {"step_norm", r.step_norm},
                           {"time_s", Seconds(r.time_s, timings)},
                           {"derivatives_s", Seconds(r.derivatives_s, timings)},
                           {"backward_s", Seconds(r.backward_s, timings)},
                           {"line_search_s", Seconds(r.line_search_s, timings)},
                           {"accepted", r.accepted},
                           {"backward_passes", r.backward_passes},
                           {"line_search_trials", r.line_search_trials}};
  if (constrained) {  // only then: the records of unconstrained problems keep their bytes
    record["outer_iteration"] = r.outer_iteration;
    record["constraint_violation"] = r.constraint_violation;
    record["penalty"] = r.penalty;
  }
  return record;
}

// The constraints written beside the trajectory: the solver's table at it (values, multipliers).
const ConstraintTable* Constraints(const SolveOutput& o) {
  return o.problem.constraints.empty() ? nullptr : o.constraints;
}

bool Active(const SolveOutput& o, int i, int c) {
  return ConstraintActive(o.problem, *o.constraints, o.config.solver.constraints.tolerance, i, c);
}

int ActiveCount(const SolveOutput& o) {
  return CountActiveConstraints(o.problem, *o.constraints, o.config.solver.constraints.tolerance);
}

const char* TypeText(const Constraint& c) {
  if (c.type == ConstraintType::kEquality) return "==";
  return c.sign < 0 ? ">=" : "<=";
}

const char* StepsText(ConstraintSteps steps) {
  switch (steps) {
    case ConstraintSteps::kStates:
      return "states";
    case ConstraintSteps::kControls:
      return "controls";
    case ConstraintSteps::kTerminal:
      return "terminal";
  }
  return "";
}

// result.json's "constraints": per constraint, the steps where it is imposed with g, the
// multiplier and whether it is active there (the rows of constraints.csv).
nlohmann::json ConstraintsJson(const SolveOutput& o) {
  const ConstraintTable& table = *o.constraints;
  nlohmann::json list = nlohmann::json::array();
  for (int c = 0; c < table.num_constraints(); ++c) {
    const Constraint& constraint = o.problem.constraints[c];
    nlohmann::json steps = nlohmann::json::array(), t = nlohmann::json::array(),
                   value = nlohmann::json::array(), multiplier = nlohmann::json::array(),
                   active = nlohmann::json::array();
    for (int i = 0; i < table.value.rows(); ++i) {
      if (!table.imposed(i, c)) continue;
      steps.push_back(i);
      t.push_back(TimeAt(i, o.problem.time_step));
      value.push_back(table.value(i, c));
      multiplier.push_back(table.multiplier(i, c));
      active.push_back(Active(o, i, c));
    }
    nlohmann::json entry = {{"name", constraint.name},
                            {"type", TypeText(constraint)},
                            {"steps", StepsText(constraint.steps)},
                            {"soft", constraint.hard() ? nlohmann::json(nullptr)
                                                       : nlohmann::json(constraint.soft_weight)},
                            {"i", steps},
                            {"t", t},
                            {"value", value},
                            {"multiplier", multiplier},
                            {"active", active}};
    list.push_back(entry);
  }
  return {{"tolerance", o.config.solver.constraints.tolerance},
          {"active", ActiveCount(o)},
          {"list", list}};
}

// One JSON row per column of a column-major block.
template <class Block>
void Rows(JsonStream& json, const Block& columns) {
  json.BeginArray();
  for (Eigen::Index c = 0; c < columns.cols(); ++c)
    json.Numbers(columns.col(c).data(), columns.rows());
  json.End();
}

// The parts of result.json that are small: built as a document (its keys sorted, as nlohmann
// keeps them). The large arrays (history, trajectory, policy) are streamed by ResultJson.
// directory: where result.json goes (its config's input paths are recorded relative to it).
nlohmann::json SmallParts(const SolveOutput& o, const std::string& directory) {
  const Problem& p = o.problem;
  nlohmann::json iterations = nlohmann::json::array();
  const bool constrained = !p.constraints.empty();
  for (const auto& r : o.summary.history)
    iterations.push_back(IterationJson(r, o.config.output.timings, constrained));
  nlohmann::json small = {
      {"ddpd_version", o.version},
      {"summary",
       {{"status", ToString(o.summary.status)},
        {"termination_reason", ToString(o.summary.reason)},
        {"message", o.summary.Message()},
        {"initial_cost", o.summary.initial_cost},
        {"final_cost", o.summary.final_cost},
        {"iterations", o.summary.iterations},
        {"solve_time_s", Seconds(o.summary.solve_time_s, o.config.output.timings)},
        {"policy_at_final_trajectory", o.policy_matches_trajectory},
        {"policy_regularization", o.summary.policy_regularization},
        {"stationarity", o.summary.stationarity},
        {"kkt_residual", o.summary.kkt_residual},
        {"warnings", o.summary.Warnings()}}},
      {"problem",
       {{"state_dim", p.state_dim()},
        {"control_dim", p.control_dim()},
        {"delay_steps", p.num_delays()},
        {"horizon", p.horizon},
        {"dt", p.time_step},
        {"active_blocks", p.dynamics->active_blocks()}}},
      {"iterations", iterations},
      {"config", ToJson(o.config, directory)},
  };
  small["problem"].update(ProblemJson(o.config));  // what the config derives (k, a network's map)
  // Past controls carried in the state are not the model's states (policy.past_controls).
  if (p.dynamics->control_history()) small["problem"]["state_dim"] = p.dynamics->model_state_dim();
  if (const ColumnNames names = NamesOf(p); names.own) {  // built-in models keep their bytes
    small["problem"]["state_names"] = names.states;
    small["problem"]["control_names"] = names.controls;
  }
  if (p.control_bounds.active()) {  // only then: unconstrained results keep their bytes
    small["summary"]["active_bounds"] = o.summary.active_bounds;
  }
  if (o.summary.gauss_newton_fallback)
    small["summary"]["gauss_newton_passes"] = o.summary.gauss_newton_passes;
  if (constrained) {  // only then, as active_bounds
    nlohmann::json& summary = small["summary"];
    const int worst = o.summary.worst_constraint;
    summary["constraint_violation"] = o.summary.constraint_violation;
    summary["outer_iterations"] = o.summary.outer_iterations;
    summary["worst_constraint"] = worst >= 0 && worst < static_cast<int>(p.constraints.size())
                                      ? nlohmann::json(p.constraints[worst].name)
                                      : nlohmann::json(nullptr);
    summary["worst_constraint_step"] =
        worst >= 0 ? nlohmann::json(o.summary.worst_constraint_step) : nlohmann::json(nullptr);
    if (Constraints(o)) {
      summary["active_constraints"] = ActiveCount(o);
      small["constraints"] = ConstraintsJson(o);
    }
  }
  return small;
}

// gains[i][j]: for each step i and window block j, the m rows of the `count` columns of K_j(i)
// from column `first` of the block (n columns per block).
void GainBlocks(JsonStream& json, const Policy& policy, int k, int n, int first, int count) {
  json.BeginArray();
  for (const Matrix& K : policy.gains) {
    json.BeginArray();
    for (int j = 0; j <= k; ++j) {
      json.BeginArray();
      for (Eigen::Index r = 0; r < K.rows(); ++r)
        json.Numbers(K.data() + r + K.rows() * (static_cast<Eigen::Index>(j) * n + first), count,
                     K.rows());
      json.End();
    }
    json.End();
  }
  json.End();
}

void StreamLargePart(JsonStream& json, const std::string& key, const SolveOutput& o) {
  const Problem& p = o.problem;
  const int n = p.state_dim(), n_x = p.dynamics->model_state_dim(), k = p.num_delays(),
            N = p.horizon;
  const ControlHistory* carried = p.dynamics->control_history();
  const Trajectory& x = o.trajectory;
  json.Key(key).BeginObject();
  if (key == "history") {
    std::vector<double> history_t(k + 1);
    for (int j = 0; j <= k; ++j) history_t[j] = TimeAt(j - k, p.time_step);
    json.Key("t").Numbers(history_t.data(), k + 1);
    Rows(json.Key("x"), x.states.leftCols(k + 1).topRows(n_x));
  } else if (key == "policy") {
    Rows(json.Key("feedforward"), o.policy.feedforward);
    GainBlocks(json.Key("gains"), o.policy, k, n, 0, n_x);  // gains[i][j] = rows of K_j(i)
    json.Key("gains_layout")
        .Value("gains[i][j] is K_j(i), m x n rows: u_i += K_j(i) (x_{i-j} - xbar_{i-j})");
    // The model the policy belongs to (formats/policy_file.hpp): simulate refuses it on another.
    json.Key("model").Value(ModelFingerprint(o.config.model));
    if (carried) {
      // Version 2 (formats/policy_file.hpp): the gains on past controls as their own blocks.
      const int H = static_cast<int>(carried->controls.size());
      GainBlocks(json.Key("past_control_gains"), o.policy, k, n, n_x, H);
      const ColumnNames names = NamesOf(p);
      std::vector<std::string> carried_names;
      std::vector<double> before_start(H);
      for (int h = 0; h < H; ++h) {
        carried_names.push_back(names.controls[carried->controls[h]]);
        before_start[h] = x.states(n_x + h, k);  // p_0 = u_{-1}
      }
      json.Key("past_controls").BeginObject();
      json.Key("controls").Value(nlohmann::json(carried->controls));
      json.Key("last_before_start").Numbers(before_start.data(), H);
      json.Key("longest_lag").Value(nlohmann::json(carried->longest_lag));
      json.Key("names").Value(nlohmann::json(carried_names));
      json.End();
      json.Key("version").Value(nlohmann::json(kPolicyFormatVersion));
    }
  } else {  // trajectory
    std::vector<double> t(N + 1);
    for (int i = 0; i <= N; ++i) t[i] = TimeAt(i, p.time_step);
    json.Key("t").Numbers(t.data(), N + 1);
    Rows(json.Key("u"), x.controls);
    Rows(json.Key("x"), x.states.rightCols(N + 1).topRows(n_x));
  }
  json.End();
}

// result.json: the layout of DumpIndented (json_layout.hpp) over the whole document, the
// members in nlohmann's (sorted) key order, written as it is produced.
void ResultJson(const SolveOutput& o, const std::string& directory, TextSink& sink) {
  const nlohmann::json small = SmallParts(o, directory);
  std::map<std::string, const nlohmann::json*> members;  // sorted as nlohmann sorts its keys
  for (auto it = small.begin(); it != small.end(); ++it) members[it.key()] = &it.value();
  for (const char* large : {"history", "trajectory", "policy"}) members[large] = nullptr;
  JsonStream json(sink);
  json.BeginObject();
  for (const auto& [key, value] : members) {
    if (value)
      json.Key(key).Value(*value);
    else
      StreamLargePart(json, key, o);
  }
  json.End();
  sink.text() += '\n';
}

// Integers of the CSV files without a temporary string each.
void AppendInt(std::string& out, long value) {
  char buffer[24];
  out.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr);
}

void TrajectoryCsv(const SolveOutput& o, TextSink& sink) {
  const int n = o.problem.dynamics->model_state_dim(), m = o.problem.control_dim(),
            N = o.problem.horizon;
  const ColumnNames names = NamesOf(o.problem);
  std::string& out = sink.text();
  out += "i,t";
  for (const std::string& name : names.states) out += "," + name;
  for (const std::string& name : names.controls) out += "," + name;
  out += "\n";
  for (int i = 0; i <= N; ++i) {
    AppendInt(out, i);
    out += ',';
    AppendNumber(out, TimeAt(i, o.problem.time_step));
    for (int r = 0; r < n; ++r) out += ',', AppendNumber(out, o.trajectory.state(i)[r]);
    for (int r = 0; r < m; ++r) {
      out += ',';
      if (i < N) AppendNumber(out, o.trajectory.controls(r, i));  // no control at i = N
    }
    out += '\n';
    sink.Chunk();
  }
}

void IterationsCsv(const SolveOutput& o, TextSink& sink) {
  std::string& out = sink.text();
  const bool constrained = !o.problem.constraints.empty();
  out +=
      "iteration,cost,expected_reduction,actual_reduction,alpha,mu,step_norm,time_s,accepted,"
      "backward_passes,line_search_trials";
  out += constrained ? ",outer,violation,penalty\n" : "\n";
  for (const auto& r : o.summary.history) {
    out += std::to_string(r.iteration);
    for (double v : {r.cost, r.expected_reduction, r.actual_reduction, r.alpha, r.mu, r.step_norm})
      out += ",", AppendNumber(out, v);
    out += ",";  // time_s: an empty cell when timings are off
    if (o.config.output.timings) AppendNumber(out, r.time_s);
    out += "," + std::to_string(r.accepted ? 1 : 0) + "," + std::to_string(r.backward_passes) +
           "," + std::to_string(r.line_search_trials);
    if (constrained) {
      out += "," + std::to_string(r.outer_iteration) + ",";
      AppendNumber(out, r.constraint_violation);
      out += ",";
      AppendNumber(out, r.penalty);
    }
    out += '\n';
    sink.Chunk();
  }
}

void FeedforwardCsv(const SolveOutput& o, TextSink& sink) {
  const int m = o.problem.control_dim();
  std::string& out = sink.text();
  // The feedforward d_i of each control: under the control's own name, else d1..dm.
  const ColumnNames names = NamesOf(o.problem);
  out += "i";
  for (int r = 0; r < m; ++r)
    out += "," + (names.own ? names.controls[r] : "d" + std::to_string(r + 1));
  out += "\n";
  for (int i = 0; i < o.problem.horizon; ++i) {
    AppendInt(out, i);
    for (int r = 0; r < m; ++r) out += ',', AppendNumber(out, o.policy.feedforward(r, i));
    out += '\n';
    sink.Chunk();
  }
}

// The entries of every K_j(i) in columns first..first+count-1 of each block, one line each:
// "i,J,row,col,value" (J = j + j_offset, col = cols[c]), then ",ROW_NAME,COLUMN_NAME" when
// row_names is given (the m rows' names; column_name(j, c) the column's).
template <class ColumnName>
void GainLines(const SolveOutput& o, TextSink& sink, int j_offset, int first, int count,
               const std::vector<int>& cols, const std::vector<std::string>* row_names,
               const ColumnName& column_name) {
  const int n = o.problem.state_dim(), m = o.problem.control_dim(), k = o.problem.num_delays();
  std::string& out = sink.text();
  // Each line is assembled in a small buffer and appended once (1.6 M lines on a fine grid):
  // "i,j,row," once per gain row, then "col,value\n". 32 bytes hold any int or double's text.
  const auto put = [](char* p, auto value) { return std::to_chars(p, p + 32, value).ptr; };
  char line[4 * 32 + 8];
  for (int i = 0; i < o.problem.horizon; ++i)
    for (int j = 0; j <= k; ++j) {
      for (int r = 0; r < m; ++r) {
        char* prefix = put(line, i);
        *prefix++ = ',';
        prefix = put(prefix, j + j_offset);
        *prefix++ = ',';
        prefix = put(prefix, r + 1);
        *prefix++ = ',';
        for (int c = 0; c < count; ++c) {
          char* p = put(prefix, cols[c]);
          *p++ = ',';
          p = put(p, o.policy.gains[i](r, j * n + first + c));  // the text of AppendNumber
          if (!row_names) {
            *p++ = '\n';
            out.append(line, static_cast<std::size_t>(p - line));
            continue;
          }
          out.append(line, static_cast<std::size_t>(p - line));
          out += ',';
          out += (*row_names)[r];
          out += ',';
          out += column_name(j, c);
          out += '\n';
        }
      }
      sink.Chunk();
    }
}

void GainsCsv(const SolveOutput& o, TextSink& sink) {
  const int n_x = o.problem.dynamics->model_state_dim();
  const ColumnNames names = NamesOf(o.problem);
  // A named model's rows also name the control and the state (the columns before stay).
  sink.text() += names.own ? "i,j,row,col,value,control,state\n" : "i,j,row,col,value\n";
  std::vector<int> cols(n_x);
  for (int c = 0; c < n_x; ++c) cols[c] = c + 1;
  GainLines(o, sink, 0, 0, n_x, cols, names.own ? &names.controls : nullptr,
            [&names](int, int c) -> const std::string& { return names.states[c]; });
}

// The gains on past controls u_{i-lag}[c] (carried in the state at window block lag - 1):
// col is the 1-based number of the past control among the m controls.
void PastControlGainsCsv(const SolveOutput& o, TextSink& sink) {
  const ControlHistory& carried = *o.problem.dynamics->control_history();
  const int H = static_cast<int>(carried.controls.size());
  const ColumnNames names = NamesOf(o.problem);
  sink.text() += "i,lag,row,col,value,control,past_control\n";
  std::vector<int> cols(H);
  for (int h = 0; h < H; ++h) cols[h] = carried.controls[h] + 1;
  std::string past;  // "v[-3]" for u_{i-3}[v], window block j = 2
  GainLines(o, sink, 1, o.problem.dynamics->model_state_dim(), H, cols, &names.controls,
            [&](int j, int h) -> const std::string& {
              return past = PastControlName(names.controls[carried.controls[h]], j + 1);
            });
}

// Long format: one row per step and imposed constraint, i,t,constraint,value,multiplier,active.
void ConstraintsCsv(const SolveOutput& o, TextSink& sink) {
  const ConstraintTable& table = *o.constraints;
  std::string& out = sink.text();
  out += "i,t,constraint,value,multiplier,active\n";
  std::vector<std::string> names;
  for (const Constraint& c : o.problem.constraints) names.push_back(CsvField(c.name));
  for (int i = 0; i < table.value.rows(); ++i) {
    for (int c = 0; c < table.num_constraints(); ++c) {
      if (!table.imposed(i, c)) continue;
      AppendInt(out, i);
      out += ',';
      AppendNumber(out, TimeAt(i, o.problem.time_step));
      out += ',';
      out += names[c];
      out += ',';
      AppendNumber(out, table.value(i, c));
      out += ',';
      AppendNumber(out, table.multiplier(i, c));
      out += Active(o, i, c) ? ",1\n" : ",0\n";
    }
    sink.Chunk();
  }
}

bool AllFinite(const SolveOutput& o) {
  if (!o.trajectory.states.allFinite() || !o.trajectory.controls.allFinite() ||
      !o.policy.feedforward.allFinite())
    return false;
  for (const auto& g : o.policy.gains)
    if (!g.allFinite()) return false;
  for (const auto& r : o.summary.history)
    if (!std::isfinite(r.cost) || !std::isfinite(r.expected_reduction) || !std::isfinite(r.mu))
      return false;
  if (const ConstraintTable* table = Constraints(o))
    if (!table->value.allFinite() || !table->multiplier.allFinite()) return false;
  return true;
}

}  // namespace

bool ConstraintActive(const Problem& problem, const ConstraintTable& table, double tolerance, int i,
                      int c) {
  if (!table.imposed(i, c)) return false;
  return problem.constraints[c].type == ConstraintType::kEquality ||
         table.value(i, c) >= -tolerance;
}

int CountActiveConstraints(const Problem& problem, const ConstraintTable& table, double tolerance) {
  int active = 0;
  for (int i = 0; i < table.value.rows(); ++i)
    for (int c = 0; c < table.num_constraints(); ++c)
      active += ConstraintActive(problem, table, tolerance, i, c);
  return active;
}

WriteReport WriteSolveOutput(const SolveOutput& output, const std::string& directory,
                             const std::string& format) {
  if (!AllFinite(output)) throw std::runtime_error("refusing to write non-finite results");
  // Each file is streamed into the staging directory as it is produced: the text of a fine
  // grid's gains (tens of MB) is never held in memory.
  std::vector<std::pair<std::string, FileProducer>> files;
  const auto from = [&output](void (*write)(const SolveOutput&, TextSink&)) {
    return [&output, write](TextSink& sink) { write(output, sink); };
  };
  if (format != "csv")
    files.emplace_back("result.json", [&output, &directory](TextSink& sink) {
      ResultJson(output, directory, sink);
    });
  if (format != "json") {
    files.emplace_back("trajectory.csv", from(TrajectoryCsv));
    files.emplace_back("iterations.csv", from(IterationsCsv));
    files.emplace_back("feedforward.csv", from(FeedforwardCsv));
    files.emplace_back("gains.csv", from(GainsCsv));
    if (output.problem.dynamics->control_history())
      files.emplace_back("past_gains.csv", from(PastControlGainsCsv));
    if (Constraints(output)) files.emplace_back("constraints.csv", from(ConstraintsCsv));
  }
  return WriteFilesAtomically(directory, files);
}

}  // namespace ddpd::io
