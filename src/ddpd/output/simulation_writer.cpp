// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/output/simulation_writer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "ddpd/formats/column_names.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/formats/time_grid.hpp"
#include "ddpd/output/output_directory.hpp"

namespace ddpd::io {

std::string SamplesCsv(const Problem& plant, size_t count,
                       const std::function<const SampleOutcome&(size_t)>& at,
                       const std::vector<Vector>* violations) {
  // The model's own states: past controls carried in the state are the u columns' earlier rows.
  const int n = plant.dynamics->model_state_dim(), m = plant.control_dim(), N = plant.horizon;
  const ColumnNames names = NamesOf(plant);
  std::string out = "sample,i,t";
  for (const std::string& name : names.states) out += "," + name;
  for (const std::string& name : names.controls) out += "," + name;
  out += violations ? ",violation\n" : "\n";
  for (size_t s = 0; s < count; ++s) {
    const SampleOutcome& sample = at(s);
    for (int i = 0; i <= sample.steps_completed; ++i) {
      out += std::to_string(s) + "," + std::to_string(i) + ",";
      AppendNumber(out, TimeAt(i, plant.time_step));
      // A diverged sample's last state may be huge or non-finite: it is not written.
      const bool finite = sample.states.col(i).head(n).allFinite();
      for (int r = 0; r < n; ++r) {
        out += ",";
        if (finite) AppendNumber(out, sample.states(r, i));
      }
      for (int r = 0; r < m; ++r) {
        out += ",";
        // Nor a control that stopped being finite as the sample diverged: no NaN is written.
        if (i < sample.steps_completed && i < N && std::isfinite(sample.controls(r, i)))
          AppendNumber(out, sample.controls(r, i));
      }
      if (violations) {
        out += ",";
        const Vector& v = (*violations)[s];
        if (i < v.size()) AppendNumber(out, v[i]);
      }
      out += "\n";
    }
  }
  return out;
}

namespace {

std::string StatsCsv(const SimulationOutput& o, const StateStatistics& stats) {
  const int n = o.plant.dynamics->model_state_dim();
  const ColumnNames names = NamesOf(o.plant);
  std::string out = "i,t,count";
  for (const char* what : {"nominal", "mean", "std", "se"})
    for (const std::string& name : names.states) out += std::string(",") + what + "_" + name;
  out += "\n";
  for (int i = 0; i <= o.plant.horizon; ++i) {
    out += std::to_string(i) + ",";
    AppendNumber(out, TimeAt(i, o.plant.time_step));
    out += "," + std::to_string(stats.count);
    // With an observation map the policy's states are not the plant's: no nominal column.
    for (int r = 0; r < n; ++r) {
      out += ",";
      if (o.observation.dim() == 0) AppendNumber(out, o.policy.nominal_states(r, i));
    }
    for (const Matrix* m : {&stats.mean, &stats.std_dev, &stats.std_error})
      for (int r = 0; r < n; ++r) {
        out += ",";
        if (stats.count > 0) AppendNumber(out, (*m)(r, i));
      }
    out += "\n";
  }
  return out;
}

nlohmann::json MeanStd(const std::vector<double>& values) {
  if (values.empty()) return {{"mean", nullptr}, {"std", nullptr}};
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double sum = 0;
  for (double v : values) sum += (v - mean) * (v - mean);
  const double std_dev = values.size() > 1 ? std::sqrt(sum / (values.size() - 1)) : 0.0;
  return {{"mean", mean}, {"std", std_dev}};
}

}  // namespace

nlohmann::json ConstraintViolationSummary(const std::vector<Vector>& violations, double tolerance) {
  std::vector<double> worst;
  nlohmann::json per_sample = nlohmann::json::array();
  int violated = 0;
  for (const Vector& v : violations) {
    if (v.size() == 0) {
      per_sample.push_back(nullptr);
      continue;
    }
    worst.push_back(v.maxCoeff());
    per_sample.push_back(worst.back());
    violated += worst.back() > tolerance;
  }
  nlohmann::json summary = MeanStd(worst);
  summary["max"] = worst.empty() ? nlohmann::json(nullptr)
                                 : nlohmann::json(*std::max_element(worst.begin(), worst.end()));
  summary["tolerance"] = tolerance;
  summary["violated_samples"] = violated;
  summary["per_sample"] = per_sample;
  return summary;
}

nlohmann::json SimulationSummary(const SimulationOutput& o) {
  std::vector<double> costs, errors;
  nlohmann::json per_sample = nlohmann::json::array();
  int diverged = 0;
  const int N = o.plant.horizon;
  for (const auto& s : o.samples) {
    if (s.diverged) {
      ++diverged;
      per_sample.push_back(nullptr);
      continue;
    }
    costs.push_back(s.cost);
    per_sample.push_back(s.cost);
    if (o.observation.dim() > 0) {  // distance in the observed coordinates
      Vector observed(o.observation.dim());
      o.observation.map->Map(s.states.col(N), observed, nullptr);
      errors.push_back(
          (observed - o.policy.nominal_states.col(N).head(o.observation.dim())).norm());
    } else {
      const int n = o.plant.dynamics->model_state_dim();  // not the carried past controls
      errors.push_back((s.states.col(N).head(n) - o.policy.nominal_states.col(N).head(n)).norm());
    }
  }
  nlohmann::json cost = MeanStd(costs);
  cost["median"] = costs.empty() ? nlohmann::json(nullptr) : nlohmann::json(Percentile(costs, 50));
  cost["p05"] = costs.empty() ? nlohmann::json(nullptr) : nlohmann::json(Percentile(costs, 5));
  cost["p95"] = costs.empty() ? nlohmann::json(nullptr) : nlohmann::json(Percentile(costs, 95));
  cost["per_sample"] = per_sample;
  nlohmann::json final_error = MeanStd(errors);
  final_error["max"] = errors.empty()
                           ? nlohmann::json(nullptr)
                           : nlohmann::json(*std::max_element(errors.begin(), errors.end()));
  nlohmann::json summary = {
      {"samples", o.samples.size()},      {"diverged", diverged},   {"cost", cost},
      {"final_state_error", final_error}, {"feedback", o.feedback}, {"noise", o.noise}};
  if (!o.constraint_violations.empty())
    summary["constraint_violation"] =
        ConstraintViolationSummary(o.constraint_violations, o.constraint_tolerance);
  summary.update(o.extra);
  return summary;
}

WriteReport WriteSimulationOutput(const SimulationOutput& output, const std::string& directory) {
  const StateStatistics stats = ComputeStatistics(output.samples);
  const auto at = [&](size_t s) -> const SampleOutcome& { return output.samples[s]; };
  return WriteFilesAtomically(
      directory,
      {{"samples.csv",
        SamplesCsv(output.plant, output.samples.size(), at,
                   output.constraint_violations.empty() ? nullptr : &output.constraint_violations)},
       {"stats.csv", StatsCsv(output, stats)},
       {"summary.json", SimulationSummary(output).dump(2) + "\n"}});
}

}  // namespace ddpd::io
