// SPDX-License-Identifier: BSD-3-Clause
// samples.csv of simulate and mpc (output/simulation_writer.hpp) never holds NaN or infinity.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/output/simulation_writer.hpp"

namespace ddpd::io {
namespace {

TEST_CASE("samples.csv: a diverged sample's non-finite state and control are empty cells",
          "[output]") {
  expr::ModelSpec spec;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.equations = {{"x", "x + u"}};
  Problem plant;
  plant.dynamics = expr::CompileModel(spec);
  plant.horizon = 2;
  plant.time_step = 0.5;
  SampleOutcome sample;
  sample.states = Matrix::Zero(1, 3);
  sample.controls = Matrix::Zero(1, 2);
  sample.controls(0, 1) = -std::numeric_limits<double>::quiet_NaN();
  sample.states(0, 2) = std::numeric_limits<double>::infinity();
  sample.steps_completed = 2;
  sample.diverged = true;
  const std::string csv =
      SamplesCsv(plant, 1, [&](size_t) -> const SampleOutcome& { return sample; });
  CHECK(csv == "sample,i,t,x1,u1\n0,0,0,0,0\n0,1,0.5,0,\n0,2,1,,\n");
}

}  // namespace
}  // namespace ddpd::io
