// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/mpc_writer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "ddpd/formats/csv_field.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/output/simulation_writer.hpp"

namespace ddpd::io {
namespace {

std::string StepsCsv(const MpcOutput& o) {
  std::string out = "sample,i,horizon,solve_time_s,solve_cpu_s,iterations,status,predicted_cost\n";
  for (size_t s = 0; s < o.result.samples.size(); ++s)
    for (const ResolveRecord& r : o.result.samples[s].resolves) {
      out +=
          std::to_string(s) + "," + std::to_string(r.step) + "," + std::to_string(r.horizon) + ",";
      if (o.timings) AppendNumber(out, r.solve_time_s);
      out += ",";
      if (o.timings) AppendNumber(out, r.solve_cpu_s);
      out += "," + std::to_string(r.iterations) + "," + CsvField(ToString(r.status)) + ",";
      if (r.status != SolverStatus::kNoFiniteSolution) AppendNumber(out, r.predicted_cost);
      out += "\n";
    }
  return out;
}

nlohmann::json Stats(const std::vector<double>& values, bool with_max) {
  using nlohmann::json;
  if (values.empty()) {
    json empty = {{"mean", nullptr}, {"std", nullptr}};
    if (with_max) empty["max"] = nullptr;
    return empty;
  }
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double sum = 0;
  for (double v : values) sum += (v - mean) * (v - mean);
  json stats = {{"mean", mean},
                {"std", values.size() > 1 ? std::sqrt(sum / (values.size() - 1)) : 0.0}};
  if (with_max) stats["max"] = *std::max_element(values.begin(), values.end());
  return stats;
}

nlohmann::json Times(const std::vector<double>& times, bool timings) {
  if (!timings || times.empty()) return {{"median", nullptr}, {"p95", nullptr}, {"max", nullptr}};
  return {{"median", Percentile(times, 50)},
          {"p95", Percentile(times, 95)},
          {"max", *std::max_element(times.begin(), times.end())}};
}

}  // namespace

nlohmann::json MpcSummary(const MpcOutput& o) {
  using nlohmann::json;
  const int steps = o.plant.horizon;
  const Matrix& plan = o.result.first_plan_states;
  // The reference of the final-state error: the first plan's state at time `steps` (the
  // open-loop optimum the controller starts with), when its horizon reaches that far.
  const bool has_reference = plan.cols() > steps;
  std::vector<double> costs, errors, angles, resolve_times, resolve_cpu, first_times;
  json per_sample = json::array();
  int diverged = 0;
  Vector observed(std::max(o.observation.dim(), 1));
  for (const MpcSampleOutcome& sample : o.result.samples) {
    for (const ResolveRecord& r : sample.resolves) {
      (r.step == 0 ? first_times : resolve_times).push_back(r.solve_time_s);
      if (r.step != 0) resolve_cpu.push_back(r.solve_cpu_s);
    }
    if (sample.run.diverged) {
      ++diverged;
      per_sample.push_back(nullptr);
      continue;
    }
    costs.push_back(sample.run.cost);
    per_sample.push_back(sample.run.cost);
    const auto final_state = sample.run.states.col(steps);
    if (has_reference) {
      if (o.observation.dim() > 0) {
        o.observation.map->Map(final_state, observed, nullptr);
        errors.push_back((observed - plan.col(steps).head(o.observation.dim())).norm());
      } else {
        const int n = o.plant.dynamics->model_state_dim();  // not the carried past controls
        errors.push_back((final_state.head(n) - plan.col(steps).head(n)).norm());
      }
    }
    if (o.upright_error_deg)
      if (const auto angle = o.upright_error_deg(final_state)) angles.push_back(*angle);
  }
  json cost = Stats(costs, false);
  for (const auto& [name, p] :
       {std::pair<const char*, double>{"median", 50}, {"p05", 5}, {"p95", 95}})
    cost[name] = costs.empty() ? json(nullptr) : json(Percentile(costs, p));
  cost["per_sample"] = per_sample;
  json summary = {{"samples", o.result.samples.size()},
                  {"diverged", diverged},
                  {"cost", cost},
                  {"final_state_error", Stats(errors, true)}};
  if (o.upright_error_deg && o.upright_error_deg(o.plant.initial_history.col(0)))
    summary["final_angle_error_deg"] = Stats(angles, true);
  summary["resolve_time_s"] = Times(resolve_times, o.timings);
  summary["resolve_cpu_time_s"] = Times(resolve_cpu, o.timings);
  summary["first_solve_time_s"] = Times(first_times, o.timings);
  const json& p95 = summary["resolve_time_s"]["p95"];
  summary["real_time_factor"] = p95.is_number() && p95.get<double>() > 0
                                    ? json(o.plant.time_step / p95.get<double>())
                                    : json(nullptr);
  if (!o.constraint_violations.empty())
    summary["constraint_violation"] =
        ConstraintViolationSummary(o.constraint_violations, o.constraint_tolerance);
  summary.update(o.extra);
  return summary;
}

WriteReport WriteMpcOutput(const MpcOutput& output, const std::string& directory) {
  const auto at = [&](size_t s) -> const SampleOutcome& { return output.result.samples[s].run; };
  return WriteFilesAtomically(
      directory,
      {{"samples.csv",
        SamplesCsv(output.plant, output.result.samples.size(), at,
                   output.constraint_violations.empty() ? nullptr : &output.constraint_violations)},
       {"steps.csv", StepsCsv(output)},
       {"summary.json", MpcSummary(output).dump(2) + "\n"}});
}

}  // namespace ddpd::io
