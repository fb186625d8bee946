#include "ddpd/io/result_writer.hpp"

#include <cmath>
#include <stdexcept>

#include "ddpd/io/json_layout.hpp"
#include "ddpd/io/number_format.hpp"
#include "ddpd/io/output_directory.hpp"
#include "ddpd/io/time_grid.hpp"

namespace ddpd::io {
namespace {

nlohmann::json Rows(const Matrix& columns) {  // one JSON row per column
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index c = 0; c < columns.cols(); ++c)
    rows.push_back(std::vector<double>(columns.col(c).data(), columns.col(c).data() + columns.rows()));
  return rows;
}

nlohmann::json MatrixRows(const Matrix& m) { return Rows(m.transpose()); }

// A wall-clock value, or null when timings are off (the file is then the same on every run).
nlohmann::json Seconds(double seconds, bool timings) { return timings ? nlohmann::json(seconds) : nlohmann::json(); }

nlohmann::json IterationJson(const IterationRecord& r, bool timings) {
  return {{"iteration", r.iteration}, {"cost", r.cost}, {"expected_reduction", r.expected_reduction},
          {"actual_reduction", r.actual_reduction}, {"alpha", r.alpha}, {"mu", r.mu},
          {"step_norm", r.step_norm}, {"time_s", Seconds(r.time_s, timings)},
          {"derivatives_s", Seconds(r.derivatives_s, timings)}, {"backward_s", Seconds(r.backward_s, timings)},
          {"line_search_s", Seconds(r.line_search_s, timings)}, {"accepted", r.accepted},
          {"backward_passes", r.backward_passes}, {"line_search_trials", r.line_search_trials}};
}

std::string ResultJson(const SolveOutput& o) {
  const Problem& p = o.problem;
  const int n = p.state_dim(), k = p.num_delays(), N = p.horizon;
  nlohmann::json iterations = nlohmann::json::array();
  for (const auto& r : o.summary.history) iterations.push_back(IterationJson(r, o.config.output.timings));
  std::vector<double> t(N + 1), history_t(k + 1);
  for (int i = 0; i <= N; ++i) t[i] = TimeAt(i, p.time_step);
  for (int j = 0; j <= k; ++j) history_t[j] = TimeAt(j - k, p.time_step);
  nlohmann::json gains = nlohmann::json::array();
  for (int i = 0; i < N; ++i) {
    nlohmann::json blocks = nlohmann::json::array();
    for (int j = 0; j <= k; ++j) blocks.push_back(MatrixRows(o.policy.gains[i].middleCols(j * n, n)));
    gains.push_back(blocks);
  }
  const Trajectory& x = o.trajectory;
  nlohmann::json result = {
      {"ddpd_version", o.version},
      {"summary",
       {{"status", ToString(o.summary.status)},
        {"termination_reason", ToString(o.summary.reason)},
        {"message", o.summary.Message()},
        {"initial_cost", o.summary.initial_cost},
        {"final_cost", o.summary.final_cost},
        {"iterations", o.summary.iterations},
        {"solve_time_s", Seconds(o.summary.solve_time_s, o.config.output.timings)},
        {"policy_at_final_trajectory", o.policy_matches_trajectory}}},
      {"problem",
       {{"state_dim", n}, {"control_dim", p.control_dim()}, {"delay_steps", k}, {"horizon", N},
        {"dt", p.time_step}, {"active_blocks", p.dynamics->active_blocks()}}},
      {"iterations", iterations},
      {"config", ToJson(o.config)},
      {"history", {{"t", history_t}, {"x", Rows(x.states.leftCols(k + 1))}}},
      {"trajectory", {{"t", t}, {"x", Rows(x.states.rightCols(N + 1))}, {"u", Rows(x.controls)}}},
      {"policy",
       {{"feedforward", Rows(o.policy.feedforward)},
        {"gains", gains},
        {"gains_layout", "gains[i][j] is K_j(i), m x n rows: u_i += K_j(i) (x_{i-j} - xbar_{i-j})"}}},
  };
  if (p.control_bounds.active()) {  // only then: unconstrained results keep their bytes
    result["summary"]["active_bounds"] = o.summary.active_bounds;
    result["summary"]["kkt_residual"] = o.summary.kkt_residual;
  }
  if (o.summary.gauss_newton_fallback) {
    result["summary"]["gauss_newton_passes"] = o.summary.gauss_newton_passes;
  }
  return DumpIndented(result) + "\n";
}

std::string TrajectoryCsv(const SolveOutput& o) {
  const int n = o.problem.state_dim(), m = o.problem.control_dim(), N = o.problem.horizon;
  std::string out = "i,t";
  for (int r = 1; r <= n; ++r) out += ",x" + std::to_string(r);
  for (int r = 1; r <= m; ++r) out += ",u" + std::to_string(r);
  out += "\n";
  for (int i = 0; i <= N; ++i) {
    out += std::to_string(i) + ",";
    AppendNumber(out, TimeAt(i, o.problem.time_step));
    for (int r = 0; r < n; ++r) out += ",", AppendNumber(out, o.trajectory.state(i)[r]);
    for (int r = 0; r < m; ++r) {
      out += ",";
      if (i < N) AppendNumber(out, o.trajectory.controls(r, i));  // no control at i = N
    }
    out += "\n";
  }
  return out;
}

std::string IterationsCsv(const SolveOutput& o) {
  std::string out =
      "iteration,cost,expected_reduction,actual_reduction,alpha,mu,step_norm,time_s,accepted,"
      "backward_passes,line_search_trials\n";
  for (const auto& r : o.summary.history) {
    out += std::to_string(r.iteration);
    for (double v : {r.cost, r.expected_reduction, r.actual_reduction, r.alpha, r.mu, r.step_norm})
      out += ",", AppendNumber(out, v);
    out += ",";  // time_s: an empty cell when timings are off
    if (o.config.output.timings) AppendNumber(out, r.time_s);
    out += "," + std::to_string(r.accepted ? 1 : 0) + "," + std::to_string(r.backward_passes) + "," +
           std::to_string(r.line_search_trials) + "\n";
  }
  return out;
}

std::string FeedforwardCsv(const SolveOutput& o) {
  const int m = o.problem.control_dim();
  std::string out = "i";
  for (int r = 1; r <= m; ++r) out += ",d" + std::to_string(r);
  out += "\n";
  for (int i = 0; i < o.problem.horizon; ++i) {
    out += std::to_string(i);
    for (int r = 0; r < m; ++r) out += ",", AppendNumber(out, o.policy.feedforward(r, i));
    out += "\n";
  }
  return out;
}

std::string GainsCsv(const SolveOutput& o) {
  const int n = o.problem.state_dim(), m = o.problem.control_dim(), k = o.problem.num_delays();
  std::string out = "i,j,row,col,value\n";
  out.reserve(static_cast<size_t>(o.problem.horizon) * (k + 1) * n * m * 24);
  for (int i = 0; i < o.problem.horizon; ++i)
    for (int j = 0; j <= k; ++j)
      for (int r = 0; r < m; ++r)
        for (int c = 0; c < n; ++c) {
          out += std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(r + 1) + "," +
                 std::to_string(c + 1) + ",";
          AppendNumber(out, o.policy.gains[i](r, j * n + c));
          out += "\n";
        }
  return out;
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
  return true;
}

}  // namespace

WriteReport WriteSolveOutput(const SolveOutput& output, const std::string& directory,
                      const std::string& format) {
  if (!AllFinite(output)) throw std::runtime_error("refusing to write non-finite results");
  std::vector<std::pair<std::string, std::string>> files;
  if (format != "csv") files.emplace_back("result.json", ResultJson(output));
  if (format != "json") {
    files.emplace_back("trajectory.csv", TrajectoryCsv(output));
    files.emplace_back("iterations.csv", IterationsCsv(output));
    files.emplace_back("feedforward.csv", FeedforwardCsv(output));
    files.emplace_back("gains.csv", GainsCsv(output));
  }
  return WriteFilesAtomically(directory, files);
}

}  // namespace ddpd::io
