// SPDX-License-Identifier: BSD-3-Clause
// The implicit integrators allocate nothing per Next, Jacobian and HessianContraction with the
// model's scratch (Newton's LU, the sensitivities and the Hessian terms live in it), whether
// the Newton step converges or fails (tests/support/malloc_counter.hpp counts every heap
// allocation of this executable).

#include <catch2/catch.hpp>

#include "expression_models.hpp"
#include "malloc_counter.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ModelSpec;

TEST_CASE("implicit models: no allocation per Next, Jacobian, HessianContraction",
          "[allocation][expr][implicit]") {
  std::mt19937 rng(3);
  for (auto method : {ModelSpec::Method::kImplicitEuler, ModelSpec::Method::kTrapezoidal}) {
    const auto f = expr::CompileModel(TwoDelaySpec(ModelSpec::Kind::kOde, method));
    const int n = f->state_dim(), size = f->stacked_dim();
    WindowBuffer w(n, f->num_delays());
    w.storage = RandomMatrix(rng, n, f->num_delays() + 1, -0.5, 0.5);
    const Vector u = RandomVector(rng, f->control_dim()), lambda = RandomVector(rng, n);
    Vector next(n);
    Matrix jac(n, size), hess(size, size);
    auto scratch = f->CreateScratch();
    const long before = g_allocations.load();
    for (int rep = 0; rep < 100; ++rep) {
      f->Next(w.view(), u, next, scratch.get());
      f->Jacobian(w.view(), u, jac, scratch.get());
      f->HessianContraction(w.view(), u, lambda, hess, scratch.get());
    }
    CHECK(g_allocations.load() == before);
    CHECK(next.allFinite());
    CHECK(hess.allFinite());
  }
  // A failing step (no real root: dx/dt = x^2 + u at x = 3, dt = 0.1) takes the same buffers.
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = ModelSpec::Method::kImplicitEuler;
  spec.dt = 0.1;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.equations = {{"x", "x^2 + u"}};
  const auto f = expr::CompileModel(spec);
  WindowBuffer w(1, 0);
  w.storage(0, 0) = 3.0;
  const Vector u = Vector::Zero(1), lambda = Vector::Ones(1);
  Vector next(1);
  Matrix jac(1, 2), hess(2, 2);
  auto scratch = f->CreateScratch();
  const long before = g_allocations.load();
  f->Next(w.view(), u, next, scratch.get());
  f->Jacobian(w.view(), u, jac, scratch.get());
  f->HessianContraction(w.view(), u, lambda, hess, scratch.get());
  CHECK(g_allocations.load() == before);
  CHECK(std::isnan(next[0]));
}

}  // namespace
}  // namespace test
}  // namespace ddpd
