// SPDX-License-Identifier: BSD-3-Clause
// The shipped stiff example (configs/stiff_reactor_implicit.yaml) run as a user runs it: with
// its implicit integrators it converges, and its J is the J that the true (finely integrated)
// dynamics give for the same controls; with explicit Euler at the same dt the solve fails.
// Also `ddpd check` on it and the bad inputs of the implicit integrators' keys.

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli_runner.hpp"
#include "ddpd/expr/expression_dynamics.hpp"

namespace {

using json = nlohmann::json;
using ddpd::expr::ModelSpec;

int Run(const std::string& args, const std::string& stderr_file) {
  const std::string command = "timeout 120 " + std::string(DDPD_BINARY) + " " + args +
                              " >/dev/null 2>'" + stderr_file + "'";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const std::string kConfig = cli::Config("stiff_reactor_implicit.yaml");

// The controls of trajectory.csv (the last column, rows 0..N-1).
std::vector<double> ReadControls(const cli::fs::path& csv) {
  std::istringstream in(cli::Read(csv));
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> u;
  while (std::getline(in, line)) {
    const auto comma = line.rfind(',');
    const std::string cell = line.substr(comma + 1);
    if (!cell.empty()) u.push_back(std::stod(cell));
  }
  return u;
}

// The config's model with its parameters (kept in step with the file by the J check below: a
// different model would not reproduce the solver's J to the tolerance).
ModelSpec ReactorSpec(double dt, ModelSpec::Method method) {
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = method;
  spec.dt = dt;
  spec.states = {"a", "b", "c"};
  spec.controls = {"u"};
  spec.parameters = {{"kf", 500}, {"kb", 100}, {"k2", 1}, {"D", 0.5}, {"r", 0.5}, {"tau", 0.5}};
  spec.equations = {{"a", "D*(u - a) + r*(delay(a, tau) - a) - 2*kf*a^2 + 2*kb*b"},
                    {"b", "kf*a^2 - (kb + k2 + D)*b"},
                    {"c", "k2*b - D*c"}};
  return spec;
}

// J of the config's cost for controls u (held over each step of dt) on the dynamics integrated
// by RK4 at dt / substeps, sampled at the grid points: the reference the solver's J is compared
// with.
double ReferenceCost(const std::vector<double>& u, double dt, int substeps) {
  const double h = dt / substeps;
  const auto f = ddpd::expr::CompileModel(ReactorSpec(h, ModelSpec::Method::kRk4));
  const int k = f->num_delays(), n = 3;
  const long steps = static_cast<long>(u.size()) * substeps;
  ddpd::Matrix states = ddpd::Matrix::Zero(n, k + 1 + steps);  // zero history and x0
  auto scratch = f->CreateScratch();
  ddpd::Vector control(1), next(n);
  double cost = 0;
  const auto stage = [](double c) { return 10 * (c - 0.3) * (c - 0.3); };
  for (long s = 0; s < steps; ++s) {
    const long i = s / substeps;
    control[0] = u[i];
    if (s % substeps == 0) cost += stage(states(2, k + s)) + 0.1 * (u[i] - 1) * (u[i] - 1);
    const ddpd::WindowView w(states.col(k + s).data(), n, k);
    f->Next(w, control, next, scratch.get());
    states.col(k + s + 1) = next;
  }
  return cost + stage(states(2, k + steps));
}

TEST_CASE("stiff reactor: implicit integrators converge to the J of the true dynamics",
          "[cli][implicit][stiff]") {
  // The reference: RK4 at dt/100 = 5e-4 s, where |h lambda| <= 0.2 for the fast mode (a few
  // hundred per second), far inside RK4's stability region. Its delayed argument is linearly
  // interpolated at the stages, so it converges at second order: doubling the substeps changes
  // J by 4.0e-9 relative (measured), so the reference is the continuous-time J to about 5e-9;
  // the check below keeps that under 1e-8.
  struct Case {
    const char* integrator;
    double tolerance;
  };
  // Tolerances against the reference: implicit Euler is first order, its error on the slow
  // dynamics (rates of about 1/s, dt = 0.05 s) a few parts in 10^3 of J: measured 1.7e-3, bound
  // 1e-2. The trapezoidal rule is second order: measured 2.6e-4, bound 1e-3. Explicit Euler
  // (the next case) does not get near: it stops at J = 100.9, its initial cost.
  for (const Case c : {Case{"implicit_euler", 1e-2}, Case{"trapezoidal", 1e-3}}) {
    INFO(c.integrator);
    cli::TempDir tmp;
    const auto out = tmp.path / "out";
    const auto err = tmp.path / "stderr.txt";
    const int code =
        Run("solve " + kConfig + " -q --no-timings --set model.integrator=" + c.integrator +
                " -o '" + out.string() + "'",
            err.string());
    INFO(cli::Read(err));
    REQUIRE(code == 0);
    const json result = json::parse(cli::Read(out / "result.json"));
    CHECK(result["summary"]["status"] == "converged");
    const double J = result["summary"]["final_cost"].get<double>();
    const std::vector<double> u = ReadControls(out / "trajectory.csv");
    REQUIRE(u.size() == 100);
    const double reference = ReferenceCost(u, 0.05, 100);
    const double finer = ReferenceCost(u, 0.05, 200);
    INFO("J = " << J << ", reference " << reference << ", at dt/200 " << finer
                << ", relative difference " << std::abs(J - reference) / reference);
    CHECK(std::abs(finer - reference) < 1e-8 * reference);
    CHECK(std::abs(J - reference) < c.tolerance * reference);
    CHECK(cli::Read(out / "trajectory.csv").find("nan") == std::string::npos);
  }
}

TEST_CASE("stiff reactor: explicit Euler at the same dt does not give a solution",
          "[cli][implicit][stiff]") {
  cli::TempDir tmp;
  const auto out = tmp.path / "out";
  const auto err = tmp.path / "stderr.txt";
  const int code = Run("solve " + kConfig + " -q --no-timings --set model.integrator=euler -o '" +
                           out.string() + "'",
                       err.string());
  INFO(cli::Read(err));
  // The Euler steps leave Euler's stability region: the solver stops and says so (exit 5),
  // never a converged solution.
  CHECK(code == 5);  // measured: stalled at its initial J = 100.9
  if (code == 5) {
    const json result = json::parse(cli::Read(out / "result.json"));
    INFO(result["summary"].dump());
    CHECK(result["summary"]["status"] != "converged");
    // The warning names the way out.
    CHECK(result["summary"]["warnings"].dump().find("integrator implicit_euler") !=
          std::string::npos);
  }
}

TEST_CASE("stiff reactor: ddpd check passes on the implicit model", "[cli][implicit][check]") {
  cli::TempDir tmp;
  const auto err = tmp.path / "stderr.txt";
  for (const char* integrator : {"implicit_euler", "trapezoidal"}) {
    INFO(integrator);
    CHECK(Run("check " + kConfig + " -q --set model.integrator=" + integrator, err.string()) == 0);
    INFO(cli::Read(err));
  }
}

TEST_CASE("implicit integrator keys: bad values are refused with their place in the file",
          "[cli][implicit][bad_input]") {
  struct Row {
    const char* name;
    std::string yaml;  // replaces the model's integrator lines
    const char* line_col;
    const char* message;
  };
  const std::string discrete =
      "model:\n  type: discrete\n  integrator: implicit_euler\n  states: [x]\n  controls: [u]\n"
      "  equations: {x: 0.9*x + u}\n";
  const std::string ode =
      "model:\n  type: ode\n  dt: 0.1\n  states: [x]\n  controls: [u]\n"
      "  equations: {x: -x + u}\n";
  const std::string rest =
      "initial_state: [1]\nhorizon: 10\ncost: {state_weight: [1], "
      "control_weight: [0.1], terminal_weight: [1]}\n";
  const Row rows[] = {
      {"integrator on a discrete model", discrete, ":3:15:",
       "model.integrator: expected no integrator (a discrete model gives x_{i+1} itself), found "
       "'implicit_euler'"},
      {"unknown integrator", ode + "  integrator: backward_euler\n", ":7:15:", "model.integrator"},
      {"tolerance 0", ode + "  integrator: trapezoidal\n  newton_tolerance: 0\n",
       ":8:21:", "model.newton_tolerance: expected a number > 0, found 0"},
      {"negative tolerance", ode + "  integrator: trapezoidal\n  newton_tolerance: -1e-8\n",
       ":8:21:", "model.newton_tolerance: expected a number > 0"},
      {"iteration limit 0", ode + "  integrator: implicit_euler\n  newton_max_iterations: 0\n",
       ":8:26:", "model.newton_max_iterations: expected an integer in 1..1000, found 0"},
  };
  for (const Row& row : rows) {
    INFO(row.name);
    cli::TempDir tmp;
    const auto file = tmp.path / "bad.yaml";
    cli::Write(file, row.yaml + rest);
    const auto err = tmp.path / "stderr.txt";
    const int code = Run("solve '" + file.string() + "' -q -o '" + (tmp.path / "o").string() + "'",
                         err.string());
    const std::string text = cli::Read(err);
    INFO(text);
    CHECK(code == 2);
    CHECK(text.find(file.string() + row.line_col) != std::string::npos);
    CHECK(text.find(row.message) != std::string::npos);
    CHECK(!cli::fs::exists(tmp.path / "o"));
  }
}

}  // namespace
