// SPDX-License-Identifier: BSD-3-Clause
// The models of the pendulum experiment (paper Section V) against central differences and the
// solver:
//  - DelayedRnnDynamics: Next against the formula written out here, the Jacobian per lag block
//    and u, and lambda . f_zz (as the Jacobian of z -> f_z(z)^T lambda), at random weights;
//  - PendulumDynamics: the RK4 map's Jacobian and contraction, substeps 1 and 3, and each
//    component's Hessian;
//  - PendulumAngleCost, both angle sources, around hanging (theta = 0) and upright (theta = pi),
//    the |v| = 0 guard, and zero derivatives for hidden states;
//  - the network inside the Solver (ddp and ilqr) and the true pendulum swing-up;
//  - no heap allocation in any of these evaluations.
//
// This executable counts heap allocations like tests/unit/test_no_allocation.cpp (the same glibc
// interposition, repeated here because that file has no header to share it from).

#include <errno.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstdlib>

#include "ddpd/models/cartpole_dynamics.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/models/pendulum_angle_cost.hpp"
#include "ddpd/models/pendulum_dynamics.hpp"
#include "ddpd/plants/cartpole_observation.hpp"
#include "ddpd/solver/solver.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "malloc_counter.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// Builders

// A random network with O(1) pre-activations: |W_j x| <~ 0.5 n |x| / 2, so the tanh layers
// work in their curved range (neither linear nor saturated) and every derivative term matters.

// Evaluations of a model at the stacked z = (x^{a_0}, ..., x^{a_{A-1}}, u), the other blocks
// taken from `window` (every block is active for both models here).
struct StackedModel {
  const DelayedDynamics& f;
  WindowBuffer window;
  std::unique_ptr<ModelScratch> scratch = f.CreateScratch();

  int n() const { return f.state_dim(); }
  int m() const { return f.control_dim(); }
  WindowBuffer Load(const Vector& z) const {
    WindowBuffer w = window;
    for (int a = 0; a < f.num_active(); ++a)
      w.block(f.active_blocks()[a]) = z.segment(a * n(), n());
    return w;
  }
  Vector Next(const Vector& z) const {
    const WindowBuffer w = Load(z);
    Vector out(n());
    f.Next(w.view(), z.tail(m()), out, scratch.get());
    return out;
  }
  Matrix Jacobian(const Vector& z) const {
    const WindowBuffer w = Load(z);
    Matrix J(n(), f.stacked_dim());
    J.setConstant(NAN);  // every entry must be written
    f.Jacobian(w.view(), z.tail(m()), J, scratch.get());
    return J;
  }
  Matrix Contraction(const Vector& z, const Vector& lambda) const {
    const WindowBuffer w = Load(z);
    Matrix H(f.stacked_dim(), f.stacked_dim());
    H.setConstant(NAN);  // every entry must be written
    f.HessianContraction(w.view(), z.tail(m()), lambda, H, scratch.get());
    return H;
  }
};

// ---------------------------------------------------------------------------------------------
// DelayedRnnDynamics

TEST_CASE(
    "DelayedRnnDynamics: Next, Jacobian per block and Hessian contraction vs central differences",
    "[model][rnn]") {
  const int n = 6, visible = 2, k = 3, m = 1, blocks = k + 1, size = blocks * n + m;
  std::mt19937 rng(31415);
  const RnnWeights weights = RandomRnn(rng, n, visible, k, m);
  const DelayedRnnDynamics f(weights);
  REQUIRE(f.num_delays() == k);
  REQUIRE(f.active_blocks() == std::vector<int>{0, 1, 2, 3});
  REQUIRE(f.stacked_dim() == size);
  CHECK(f.visible_dim() == visible);
  CHECK(f.weights().lag_weights[2] == weights.lag_weights[2]);

  for (int sample = 0; sample < 6; ++sample) {
    StackedModel model{f, WindowBuffer(n, k)};
    const Vector z = RandomVector(rng, size, -0.9, 0.9);  // states inside tanh's range
    Vector z_large = z;
    z_large.tail(m).setConstant(sample % 2 ? 2.5 : -2.5);  // a large input saturates y partly
    const Vector& point = sample < 3 ? z : z_large;
    const Vector lambda = RandomVector(rng, n, -2.0, 2.0);
    INFO("sample " << sample << ", z = " << point.transpose());

    // Next against eq:nn written out with std::tanh, block by block.
    {
      Vector s = weights.input_weight * point.tail(m) + weights.input_bias;
      for (int j = 0; j < blocks; ++j) {
        const Vector pre = weights.lag_weights[j] * point.segment(j * n, n) + weights.lag_biases[j];
        for (int r = 0; r < n; ++r) s[r] += std::tanh(pre[r]);
      }
      Vector expected(n);
      for (int r = 0; r < n; ++r) expected[r] = std::tanh(s[r]);
      // Same sums in a possibly different order (Eigen's GEMV blocking): a few eps of O(1).
      CHECK((model.Next(point) - expected).cwiseAbs().maxCoeff() < 1e-14);
    }

    // |f| <= 1 and each derivative brings a factor |W| <~ 0.6 n, so |f'''| <~ 50: at h = 1e-6 the
    // central difference errs by h^2/6 |f'''| + eps |f| / h <~ 1e-10 absolute. Bound: 1e-8
    // relative to the largest entry (measured <= 3.4e-10 for the Jacobian, 8.1e-10 for the
    // contraction, which is one derivative further from f).
    const double h = 1e-6, tolerance = 1e-8;
    const Matrix J = model.Jacobian(point);
    const DerivativeError ej =
        CheckJacobian([&](const Vector& y) { return model.Next(y); }, point, J, h);
    INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                              << ej.max_rel);
    CHECK(ej.max_rel < tolerance);
    // Per block, not only overall: each lag block and u on its own scale.
    for (int j = 0; j <= blocks; ++j) {
      const int cols = j < blocks ? n : m;
      const Matrix numeric = ej.numeric.middleCols(j * n, cols);
      const double scale = numeric.cwiseAbs().maxCoeff();
      INFO("block " << j << " (" << (j < blocks ? "x^j" : "u") << "), scale " << scale);
      CHECK(scale > 1e-3);  // every block really contributes at these weights
      CHECK((J.middleCols(j * n, cols) - numeric).cwiseAbs().maxCoeff() < tolerance * scale);
    }

    const Matrix H = model.Contraction(point, lambda);
    const DerivativeError eh = CheckJacobian(
        [&](const Vector& y) { return Vector(model.Jacobian(y).transpose() * lambda); }, point, H,
        h);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), max_rel "
                             << eh.max_rel);
    CHECK(eh.max_rel < tolerance);
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);  // symmetrised exactly
    // Different lag blocks couple only through the output tanh (the G^T C G term): those blocks
    // are nonzero, and so is the u-u corner.
    // (1e-6: far above rounding, far below the O(0.01 .. 1) entries at these weights.)
    CHECK(H.block(0, 3 * n, n, n).cwiseAbs().maxCoeff() > 1e-6);
    CHECK(std::abs(H(size - 1, size - 1)) > 1e-6);
  }
}

TEST_CASE("DelayedRnnDynamics::Next and the trainer's rollout share one forward pass (same bits)",
          "[model][rnn][train]") {
  // Both go through rnn_forward.hpp: with the trainer's tanh the model's Next, stepped from the
  // rest window, gives training's rollout (train::RolloutNetwork) exactly; with std::tanh (the
  // model's default, used by ddpd solve) it differs only by the two tanh forms' rounding.
  std::mt19937 rng(11);
  for (int k : {0, 2, 3}) {
    for (int n : {4, 10, 32}) {  // short and long (blocked-product) inner sizes
      INFO("k = " << k << ", n = " << n);
      const RnnWeights w = RandomRnn(rng, n, 2, k, 1);
      const Vector rest = RandomVector(rng, 2, -0.9, 0.9);
      const int steps = 25;
      const Matrix u = RandomMatrix(rng, 1, steps, -2.0, 2.0);
      const Matrix trained = train::RolloutNetwork(w, rest, u);  // n x T, x_1..x_T
      for (RnnTanh tanh : {RnnTanh::kFast, RnnTanh::kStd}) {
        const DelayedRnnDynamics model(w, tanh);
        auto scratch = model.CreateScratch();
        // Columns oldest first, as a Trajectory stores them: x_{-k}..x_0, then x_1..x_T.
        const Matrix history = RnnRestHistory(w, rest);
        Matrix states(n, k + 1 + steps);
        for (int j = 0; j <= k; ++j) states.col(k - j) = history.col(j);
        for (int i = 0; i < steps; ++i)
          model.Next(WindowView(states.data() + (k + i) * n, n, k), u.col(i), states.col(k + i + 1),
                     scratch.get());
        const Matrix stepped = states.rightCols(steps);
        if (tanh == RnnTanh::kFast) {
#ifndef __FMA__
          CHECK(stepped == trained);  // exact: the same operations in the same order
#else
          // With FMA (DDPD_NATIVE) Eigen's matrix-vector kernels fuse the multiply-adds of
          // full vector registers but not of a short remainder, and the model's n-row products
          // and the trainer's (k+1)n-row one put a row in different parts: a few ulp per step,
          // bounded here as for std::tanh below.
          CHECK((stepped - trained).cwiseAbs().maxCoeff() <= 1e-12);
#endif
        } else {
          // The two tanh forms differ by ~1e-16 per evaluation; 25 steps through a contraction
          // of at most |W| (the random weights keep the rollout bounded) stay far below 1e-12.
          CHECK((stepped - trained).cwiseAbs().maxCoeff() <= 1e-12);
        }
      }
    }
  }
}

TEST_CASE("RnnFastTanh is within kFastTanhMaxError of tanh, relative, on a dense grid",
          "[model][rnn][train]") {
  // Reference: tanhl in x87 extended precision (64-bit mantissa; glibc's error there is a few
  // of its ulp, ~1e-19, far below the 1e-15 being checked). Grid: every 2^-20 on [0, 1/4]
  // (where the polynomial alone is used and relative error is the hard part), every 2^-14 on
  // [1/4, 24] (past the cap at 20), and both signs; plus tiny and huge magnitudes.
  double worst = 0, worst_x = 0;
  auto check = [&](double x) {
    const long double reference = tanhl(static_cast<long double>(x));
    const double fast = RnnFastTanh(x);
    const double error = reference == 0
                             ? std::fabs(fast)
                             : static_cast<double>(std::fabs((fast - reference) / reference));
    if (error > worst) worst = error, worst_x = x;
    const double mirrored = RnnFastTanh(-x);
    if (mirrored != -fast) worst = 1, worst_x = -x;  // odd, exactly
  };
  for (double x = 0; x <= 0.25; x += 0x1p-20) check(x);
  for (double x = 0.25; x <= 24.0; x += 0x1p-14) check(x);
  for (double x : {1e-300, 1e-30, 1e-10, 1e-5, 19.0, 19.5, 20.0, 20.5, 1e3, 1e300}) check(x);
  INFO("worst relative error " << worst << " at x = " << worst_x);
  CHECK(worst <= kFastTanhMaxError);
  CHECK(RnnFastTanh(0.0) == 0.0);
  CHECK(RnnFastTanh(INFINITY) == 1.0);
  CHECK(RnnFastTanh(-INFINITY) == -1.0);
  CHECK(std::isnan(RnnFastTanh(NAN)));
  // The in-place loop (vectorised) gives the same bits as the function, also in a remainder.
  std::mt19937 rng(3);
  Matrix values = RandomMatrix(rng, 13, 3, -6.0, 6.0), expected = values;
  for (Eigen::Index i = 0; i < expected.size(); ++i) expected(i) = RnnFastTanh(expected(i));
  RnnTanhInPlace(RnnTanh::kFast, values);
  CHECK(values == expected);
}

TEST_CASE("DelayedRnnDynamics: invalid weights are rejected, and the rest window", "[model][rnn]") {
  std::mt19937 rng(7);
  RnnWeights weights = RandomRnn(rng, 4, 2, 1, 1);
  weights.lag_weights[1](2, 3) = NAN;
  CHECK_THROWS_AS(DelayedRnnDynamics(weights), std::invalid_argument);
  weights = RandomRnn(rng, 4, 2, 1, 1);
  weights.lag_biases.pop_back();  // k+1 = 2 blocks declared, one bias
  CHECK_THROWS_AS(DelayedRnnDynamics(weights), std::invalid_argument);

  weights = RandomRnn(rng, 4, 2, 2, 1);
  const Matrix rest = RnnRestHistory(weights, PendulumObservation(PendulumParameters{}, 0.0));
  REQUIRE(rest.rows() == 4);
  REQUIRE(rest.cols() == 3);
  for (int j = 0; j < 3; ++j) {
    CHECK(rest(0, j) == Approx(0.0).margin(1e-16));  // 0.9 sin 0, up to the sign of zero
    CHECK(rest(1, j) == -0.9);                       // -0.9 cos 0: hanging
    CHECK(rest(2, j) == 0.0);                        // hidden units at 0
    CHECK(rest(3, j) == 0.0);
  }
  CHECK_THROWS_AS(RnnRestHistory(weights, Vector::Zero(3)), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// PendulumDynamics

TEST_CASE("PendulumDynamics: exact derivatives of the RK4 map vs central differences",
          "[model][pendulum]") {
  const int substeps = GENERATE(1, 3);
  PendulumParameters p;
  p.substeps = substeps;
  const PendulumDynamics f(p);
  INFO("substeps " << substeps);
  REQUIRE(f.state_dim() == 2);
  REQUIRE(f.control_dim() == 1);
  REQUIRE(f.num_delays() == 0);
  REQUIRE(f.stacked_dim() == 3);
  std::mt19937 rng(2718 + substeps);
  std::uniform_real_distribution<double> angle(-4.0, 4.0), rate(-12.0, 12.0), input(-60.0, 60.0);

  for (int sample = 0; sample < 8; ++sample) {
    Vector z(3);
    z << angle(rng), rate(rng), input(rng);
    if (sample == 0) z << 0.0, 0.0, 0.0;  // hanging at rest
    if (sample == 1) z << kPi, 0.0, 0.0;  // upright at rest
    const Vector lambda = RandomVector(rng, 2, -3.0, 3.0);
    INFO("sample " << sample << ", z = " << z.transpose());
    StackedModel model{f, WindowBuffer(2, 0)};

    // Next is PendulumStep, and the derivative propagation runs the same arithmetic.
    const Eigen::Vector2d step = PendulumStep(p, z.head(2), z[2]);
    CHECK(model.Next(z) == Vector(step));  // bit-identical: Next calls PendulumStep
    Eigen::Matrix<double, 2, 3> first;
    std::array<Eigen::Matrix3d, 2> second;
    const Eigen::Vector2d propagated = PendulumStepDerivatives(p, z.head(2), z[2], first, &second);
    // Same operations in the same order; allow one rounding of |x| <~ 10.
    CHECK((propagated - step).cwiseAbs().maxCoeff() <= 1e-14);

    // Scales: |f| <~ 15, |f_z| <~ 1.3, |f_zz| <~ 0.2 (g/l dt^2 ~ 4e-3 and the u, theta_dot
    // couplings). At h = 1e-5 the error is eps |f| / h ~ 3e-10 (rounding; the truncation
    // h^2/6 |f'''| ~ 1e-12 is smaller), relative to the largest Jacobian entry (~1): bound 1e-8
    // (measured <= 9.6e-11).
    const double h = 1e-5;
    const Matrix J = model.Jacobian(z);
    const DerivativeError ej =
        CheckJacobian([&](const Vector& y) { return model.Next(y); }, z, J, h);
    INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                              << ej.max_rel);
    CHECK(ej.max_rel < 1e-8);
    CHECK(J == Matrix(first));

    // The contraction differentiates f_z^T lambda (entries ~ |lambda| ~ 3): rounding error
    // eps * 3 / h ~ 1e-10 absolute, against contraction entries of ~1e-2 .. 1e-1. Bound: 1e-8
    // relative to the largest entry (measured <= 8.7e-10). At rest hanging or upright
    // (samples 0, 1) the contraction vanishes (sin theta = 0, theta_dot = 0), so the scale is
    // floored at 1e-2: at least 1e-10 absolute, 5x the rounding eps |f_z| / h ~ 2e-11.
    const Matrix H = model.Contraction(z, lambda);
    const DerivativeError eh = CheckJacobian(
        [&](const Vector& y) { return Vector(model.Jacobian(y).transpose() * lambda); }, z, H, h);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), scale "
                             << eh.scale);
    CHECK(eh.max_abs < 1e-8 * std::max(eh.scale, 1e-2));
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);  // exactly symmetric
    if (sample >= 2)
      CHECK(eh.scale > 1e-4);  // away from rest the contraction is not trivially zero

    // Each component's Hessian on its own (lambda = e_r).
    for (int r = 0; r < 2; ++r) {
      const DerivativeError er = CheckJacobian(
          [&](const Vector& y) { return Vector(model.Jacobian(y).row(r).transpose()); }, z,
          second[r], h);
      INFO("component " << r << ": max_abs " << er.max_abs << ", scale " << er.scale);
      // As above with |lambda| = 1; theta's own Hessian is only ~1e-3, so the floor matters.
      CHECK(er.max_abs < 1e-8 * std::max(er.scale, 1e-2));
    }
  }
}

TEST_CASE("PendulumDynamics: invalid parameters are rejected", "[model][pendulum]") {
  for (auto change : std::vector<std::function<void(PendulumParameters&)>>{
           [](PendulumParameters& p) { p.mass = 0; }, [](PendulumParameters& p) { p.length = -1; },
           [](PendulumParameters& p) { p.dt = NAN; }, [](PendulumParameters& p) { p.substeps = 0; },
           [](PendulumParameters& p) { p.damping = -0.1; },
           [](PendulumParameters& p) { p.gravity = INFINITY; },
           [](PendulumParameters& p) { p.observation_scale = 0; },
           // the training config's rules, now the one rule set (io/model_types/pendulum.cpp)
           [](PendulumParameters& p) { p.gravity = -9.8; },
           [](PendulumParameters& p) { p.observation_scale = 1; }}) {
    PendulumParameters p;
    change(p);
    CHECK(!ValidatePendulumParameters(p).empty());
    CHECK_THROWS_AS(PendulumDynamics(p), std::invalid_argument);
  }
  CHECK(ValidatePendulumParameters(PendulumParameters{}).empty());
}

// ---------------------------------------------------------------------------------------------
// PendulumAngleCost

// Gradient and Hessian of the cost over every block of the window and u, as the solver reads
// them (blocks without HasStateHessianBlock are zero).
struct StackedCost {
  const WindowCost& cost;
  int n, k, m;  // m = 0: terminal
  WindowBuffer Load(const Vector& z) const {
    WindowBuffer w(n, k);
    for (int j = 0; j <= k; ++j) w.block(j) = z.segment(j * n, n);
    return w;
  }
  double Value(const Vector& z) const { return cost.Value(Load(z).view(), z.tail(m), nullptr); }
  // The gradient; hessian (if given) receives the assembled Hessian.
  Vector Gradient(const Vector& z, Matrix* hessian = nullptr) const {
    CostDerivatives out;
    out.Resize(n, std::max(m, 1), k + 1);
    for (Matrix* a :
         {&out.state_gradient, &out.state_hessian, &out.cross_hessian, &out.control_hessian})
      a->setConstant(NAN);  // what is written must be everything the solver reads
    out.control_gradient.setConstant(NAN);
    cost.Derivatives(Load(z).view(), z.tail(m), out, nullptr);
    const int size = (k + 1) * n + m;
    Vector grad(size);
    for (int j = 0; j <= k; ++j) grad.segment(j * n, n) = out.state_gradient.col(j);
    grad.tail(m) = out.control_gradient.head(m);
    if (hessian) {
      *hessian = Matrix::Zero(size, size);
      for (int j = 0; j <= k; ++j)
        if (cost.HasStateHessianBlock(j))
          hessian->block(j * n, j * n, n, n) = out.state_hessian.middleCols(j * n, n);
      hessian->block(0, (k + 1) * n, n, m) = out.cross_hessian.leftCols(m);
      hessian->block((k + 1) * n, 0, m, n) = out.cross_hessian.leftCols(m).transpose();
      hessian->bottomRightCorner(m, m) = out.control_hessian.topLeftCorner(m, m);
    }
    return grad;
  }
};

TEST_CASE("PendulumAngleCost: value, gradient and Hessian of both forms around hanging and upright",
          "[cost][pendulum]") {
  const AngleSource source = GENERATE(AngleSource::kVisible, AngleSource::kState);
  const bool terminal = GENERATE(false, true);
  const bool visible = source == AngleSource::kVisible;
  // visible: the network's window (2 visible + 4 hidden, k = 1); state: the pendulum's.
  const int n = visible ? 6 : 2, k = visible ? 1 : 0, m = terminal ? 0 : 1;
  const double weight = 1.7, control_weight = 0.0008, target = kPi;
  const PendulumAngleCost cost(source, weight, control_weight, target, n);
  INFO((visible ? "visible" : "state") << ", " << (terminal ? "terminal" : "stage"));
  CHECK(cost.HasStateHessianBlock(0));
  CHECK(!cost.HasStateHessianBlock(1));
  const StackedCost stacked{cost, n, k, m};
  std::mt19937 rng(99 + (visible ? 1 : 0) + (terminal ? 2 : 0));

  // Angles: exactly hanging and upright, just beside them on both sides, and generic ones.
  for (double theta : {0.0, 1e-3, -1e-3, kPi, kPi - 1e-3, kPi + 1e-3, 2.0, -2.5, 5.0}) {
    const double scale = visible ? (theta > 0 ? 0.9 : 0.3) : 1.0;  // "any scale"
    Vector z = RandomVector(rng, (k + 1) * n + m, -0.9, 0.9);      // hidden, older blocks, u
    if (visible) {
      z[0] = scale * std::sin(theta);
      z[1] = -scale * std::cos(theta);
    } else {
      z[0] = theta;
    }
    if (m) z[z.size() - 1] = 40.0 * z[z.size() - 1];  // inputs of the swing-up's size
    INFO("theta " << theta << ", scale " << scale);

    // The value is the angle error whichever form reads it. Visible: |v| is regularised by
    // eps = 1e-6, a relative change of eps^2 / (2 scale^2) <= 6e-12 of the angle term.
    const double u2 = m ? z.tail(1).squaredNorm() : 0.0;
    const double expected =
        weight * (1.0 - std::cos(theta - target)) + (m ? 0.5 * control_weight * u2 : 0.0);
    CHECK(stacked.Value(z) == Approx(expected).margin(1e-11));

    // The angle term is smooth with |d^3 L| <~ W / |v|^3 <~ 60 (scale 0.3): at h = 1e-6 the
    // central difference errs by <~ 1e-11 + eps |L| / h ~ 1e-10. Bound 1e-8 absolute.
    Matrix hessian;
    const Vector grad = stacked.Gradient(z, &hessian);
    const DerivativeError eg =
        CheckGradient([&](const Vector& y) { return stacked.Value(y); }, z, grad, 1e-6);
    INFO("gradient: max_abs " << eg.max_abs << " at " << eg.col);
    CHECK(eg.max_abs < 1e-8);
    // The gradient's derivative: eps |grad| / h ~ 1e-9 (|grad| <~ W / |v| ~ 6). Bound 1e-8
    // absolute (measured <= 4.5e-10; the gradient itself measured <= 1.8e-10).
    const DerivativeError eh =
        CheckJacobian([&](const Vector& y) { return stacked.Gradient(y); }, z, hessian, 1e-6);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << ")");
    CHECK(eh.max_abs < 1e-8);

    // Only the angle coordinates carry angle derivatives: hidden units, theta_dot and the
    // older blocks are exactly zero.
    const int angle_coordinates = visible ? 2 : 1;
    CHECK(grad.segment(angle_coordinates, (k + 1) * n - angle_coordinates).cwiseAbs().maxCoeff() ==
          0.0);
    CHECK(hessian.topLeftCorner(n, n).bottomRows(n - angle_coordinates).cwiseAbs().maxCoeff() ==
          0.0);
    CHECK(hessian.topLeftCorner(n, n).rightCols(n - angle_coordinates).cwiseAbs().maxCoeff() ==
          0.0);
    if (!visible) {
      // theta directly: gradient W sin(theta - target), curvature W cos(theta - target).
      // The same closed forms evaluated here: equal up to one rounding of an O(1) number.
      CHECK(grad[0] == Approx(weight * std::sin(theta - target)).margin(1e-15));
      CHECK(hessian(0, 0) == Approx(weight * std::cos(theta - target)).margin(1e-15));
    }
    if (m) {
      CHECK(grad[grad.size() - 1] == control_weight * z[z.size() - 1]);
      CHECK(hessian(hessian.rows() - 1, hessian.cols() - 1) == control_weight);
    }
  }
}

TEST_CASE("PendulumAngleCost: the visible form is finite at |v| = 0 and invariant to the scale",
          "[cost][pendulum]") {
  const PendulumAngleCost cost(AngleSource::kVisible, 1.0, 0.0008, kPi, 2);
  const StackedCost stacked{cost, 2, 0, 1};
  for (double radius : {0.0, 1e-12, 1e-7}) {
    Vector z(3);
    z << radius, 0.0, 1.0;
    Matrix hessian;
    const Vector grad = stacked.Gradient(z, &hessian);
    INFO("|v| = " << radius << ": L = " << stacked.Value(z) << ", grad " << grad.transpose());
    CHECK(std::isfinite(stacked.Value(z)));
    CHECK(grad.allFinite());
    CHECK(hessian.allFinite());
  }
  // At v = 0 exactly: the angle term is its mean, W; the gradient points along a / eps.
  Vector zero(3);
  zero << 0.0, 0.0, 0.0;
  CHECK(stacked.Value(zero) == 1.0);
  // The angle depends on the direction of v only: the same theta at scales 0.2 and 0.95 costs
  // the same up to the eps^2 / |v|^2 <= 3e-11 regularisation.
  for (double theta : {0.4, 2.9, -1.2}) {
    Vector a(3), b(3);
    a << 0.2 * std::sin(theta), -0.2 * std::cos(theta), 0.0;
    b << 0.95 * std::sin(theta), -0.95 * std::cos(theta), 0.0;
    CHECK(stacked.Value(a) == Approx(stacked.Value(b)).margin(1e-10));
  }
  CHECK_THROWS_AS(PendulumAngleCost(AngleSource::kVisible, 1.0, 0.0, kPi, 1),
                  std::invalid_argument);
  CHECK_THROWS_AS(PendulumAngleCost(AngleSource::kState, -1.0, 0.0, kPi, 2), std::invalid_argument);
  CHECK_THROWS_AS(PendulumAngleCost(AngleSource::kState, 1.0, NAN, kPi, 2), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Inside the solver

// Tracking on the network's visible coordinates toward a point it can reach: the visible state
// after 30 steps of u = 1 from the rest window. (A swing-up on a random network is a poor test:
// such a network usually cannot reach upright, and the tiny control weight then lets the
// optimum run off into saturated inputs where the solver crawls.)
Problem RnnTrackingProblem(const RnnWeights& weights, int horizon) {
  const int n = weights.state_dim, k = weights.delay_steps;
  Problem p;
  p.dynamics = std::make_shared<DelayedRnnDynamics>(weights);
  p.horizon = horizon;
  p.time_step = 0.02;
  p.initial_history = RnnRestHistory(weights, PendulumObservation(PendulumParameters{}, 0.0));
  Matrix visible = Matrix::Zero(n, n);
  visible(0, 0) = visible(1, 1) = 1.0;  // hidden units are free, as in the swing-up
  p.stage_cost = p.terminal_cost = std::make_shared<QuadraticWindowCost>(
      visible, Matrix(0, 0), Vector::Zero(n), CostWindow::kCurrent, k);  // for the rollout only
  const Trajectory reference = RolloutControls(p, Matrix::Constant(1, horizon, 1.0));
  Vector target = Vector::Zero(n);
  target.head(2) = reference.states.col(reference.states.cols() - 1).head(2);
  p.stage_cost = std::make_shared<QuadraticWindowCost>(visible, 0.01 * Matrix::Identity(1, 1),
                                                       target, CostWindow::kCurrent, k);
  p.terminal_cost = std::make_shared<QuadraticWindowCost>(10.0 * visible, Matrix(0, 0), target,
                                                          CostWindow::kCurrent, k);
  return p;
}

TEST_CASE("DelayedRnnDynamics inside the Solver: ddp and ilqr converge on a small random network",
          "[solver][rnn]") {
  std::mt19937 rng(1234);
  const RnnWeights weights = RandomRnn(rng, 6, 2, 3, 1);
  const Problem problem = RnnTrackingProblem(weights, 30);
  double final_cost[2] = {0, 0};
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    SolverOptions options;
    options.method = method;
    options.max_iterations = 300;
    Solver solver(problem, options);
    const SolveSummary summary = solver.Solve(Matrix::Constant(1, problem.horizon, 0.5));
    INFO(summary.Message() << ": J " << summary.initial_cost << " -> " << summary.final_cost
                           << " in " << summary.iterations << " iterations");
    CHECK(summary.status == SolverStatus::kConverged);
    CHECK(summary.final_cost < 0.2 * summary.initial_cost);  // measured 10.8 -> 1.23
    CHECK(solver.trajectory().states.allFinite());
    final_cost[method == Method::kDdp ? 0 : 1] = summary.final_cost;
  }
  // Both reach the same local minimum (measured: equal to 1e-12 relative); iLQR stops on its
  // slower linear convergence, so allow 1e-8.
  CHECK(final_cost[1] == Approx(final_cost[0]).epsilon(1e-8));
}

TEST_CASE("PendulumDynamics inside the Solver: classic DDP swings the true pendulum up",
          "[solver][pendulum]") {
  // The problem of configs/pendulum_swingup.yaml, built without the config layer.
  const PendulumParameters parameters;
  Problem problem;
  problem.dynamics = std::make_shared<PendulumDynamics>(parameters);
  problem.stage_cost =
      std::make_shared<PendulumAngleCost>(AngleSource::kState, 1.0, 0.0008, kPi, 2);
  problem.terminal_cost =
      std::make_shared<PendulumAngleCost>(AngleSource::kState, 10.0, 0.0, kPi, 2);
  problem.horizon = 50;
  problem.time_step = parameters.dt;
  problem.initial_history = Matrix::Zero(2, 1);
  SolverOptions options;
  options.max_iterations = 200;
  Solver solver(problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Constant(1, 50, 1.0));
  INFO(summary.Message() << ": J = " << summary.final_cost << " after " << summary.iterations);
  REQUIRE(summary.status == SolverStatus::kConverged);
  const double final_theta = solver.trajectory().states(0, problem.horizon);
  const double error = std::abs(std::remainder(final_theta - kPi, 2 * kPi));
  INFO("final theta " << final_theta << ", error " << error * 180 / kPi << " deg");
  CHECK(error < 5.0 * kPi / 180);  // measured 2.9 degrees; 5 leaves room for rounding drift
  // Measured J = 38.9633854241276; the optimum is a smooth function of the data, so 1e-6 relative
  // only fails if the problem or the solution changed.
  CHECK(summary.final_cost == Approx(38.9633854241276).epsilon(1e-6));

  // From u = 0 the hanging rest is a stationary point (zero gradient) and the solver stops there,
  // which is why the shipped config starts from u = 1. J is 2 per step plus 2 W_N, summed with
  // rounding only: Approx's default relative 1e-5 is ample.
  Solver from_rest(problem, options);
  const SolveSummary stuck = from_rest.Solve(Matrix::Zero(1, 50));
  CHECK(stuck.final_cost == Approx(2.0 * 50 + 10.0 * 2.0));
}

// ---------------------------------------------------------------------------------------------
// CartPoleDynamics

TEST_CASE("CartPoleRhs: the accelerations solve the Lagrange equations", "[model][cartpole]") {
  CartPoleParameters p;
  p.cart_mass = 1.3;
  p.pole_mass = 0.4;
  p.pole_length = 0.7;
  p.cart_friction = 0.2;
  p.pole_friction = 0.05;
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> angle(-4.0, 4.0), rate(-8.0, 8.0), input(-20.0, 20.0);
  for (int sample = 0; sample < 20; ++sample) {
    const CartPoleState<double> x{rate(rng), angle(rng), rate(rng), rate(rng)};
    const double u = input(rng);
    const CartPoleState<double> d = CartPoleRhs(p, x, u);
    const double M = p.cart_mass, m = p.pole_mass, l = p.pole_length, s = std::sin(x[1]),
                 c = std::cos(x[1]);
    CHECK(d[0] == x[2]);
    CHECK(d[1] == x[3]);
    // Residuals of the two equations of models/cartpole.hpp; terms are ~|u| + m l theta_dot^2 ~ 40,
    // so a few ulps of that (1e-12) is rounding, anything larger a wrong solve.
    const double cart =
        (M + m) * d[2] + m * l * c * d[3] - m * l * s * x[3] * x[3] - (u - p.cart_friction * x[2]);
    const double pole =
        m * l * c * d[2] + m * l * l * d[3] + m * p.gravity * l * s + p.pole_friction * x[3];
    CHECK(std::abs(cart) < 1e-12);
    CHECK(std::abs(pole) < 1e-12);
  }
  // Hanging and upright at rest are equilibria; near hanging the pole's stiffness is
  // g (M + m) / (M l) (the cart moves with it).
  CHECK(CartPoleRhs(p, CartPoleState<double>{0, 0, 0, 0}, 0.0)[3] == 0.0);
  CHECK(std::abs(CartPoleRhs(p, CartPoleState<double>{0, kPi, 0, 0}, 0.0)[3]) <
        1e-14);  // sin(pi) ~ 1e-16
  const double small = 1e-6;
  const double stiffness = -CartPoleRhs(p, CartPoleState<double>{0, small, 0, 0}, 0.0)[3] / small;
  // Linearization error is O(small^2) relative.
  CHECK(stiffness == Approx(p.gravity * (p.cart_mass + p.pole_mass) / (p.cart_mass * p.pole_length))
                         .epsilon(1e-9));
}

TEST_CASE("CartPoleDynamics: exact derivatives of the RK4 map vs central differences",
          "[model][cartpole]") {
  const int substeps = GENERATE(1, 3);
  CartPoleParameters p;
  p.substeps = substeps;
  const CartPoleDynamics f(p);
  INFO("substeps " << substeps);
  REQUIRE(f.stacked_dim() == 5);
  std::mt19937 rng(1618 + substeps);
  std::uniform_real_distribution<double> position(-2.0, 2.0), angle(-4.0, 4.0), rate(-8.0, 8.0),
      input(-20.0, 20.0);
  for (int sample = 0; sample < 8; ++sample) {
    Vector z(5);
    z << position(rng), angle(rng), rate(rng), rate(rng), input(rng);
    if (sample == 0) z << 0, 0, 0, 0, 0;    // hanging at rest
    if (sample == 1) z << 0, kPi, 0, 0, 0;  // upright at rest
    const Vector lambda = RandomVector(rng, 4, -3.0, 3.0);
    INFO("sample " << sample << ", z = " << z.transpose());
    StackedModel model{f, WindowBuffer(4, 0)};
    Eigen::Matrix<double, 4, 5> first;
    std::array<Eigen::Matrix<double, 5, 5>, 4> second;
    const Eigen::Vector4d propagated = CartPoleStepDerivatives(p, z.head(4), z[4], first, &second);
    // The Dual2 values are the double operations, so equal bits in a portable build; with FMA
    // (-march=native) the compiler contracts a*b+c differently in the two code paths: a few ulps.
    CHECK((model.Next(z) - Vector(propagated)).cwiseAbs().maxCoeff() <=
          1e-14 * (1 + propagated.cwiseAbs().maxCoeff()));

    // Scales: |f| <~ 10, |f_z| <~ 1.5, |f_zz| <~ 0.5. At h = 1e-5 the rounding error is
    // eps |f| / h ~ 2e-10 (the truncation, h^2/6 times the third derivative, is smaller),
    // relative to the largest Jacobian entry (~1): bound 1e-8.
    const double h = 1e-5;
    const Matrix J = model.Jacobian(z);
    const DerivativeError ej =
        CheckJacobian([&](const Vector& y) { return model.Next(y); }, z, J, h);
    INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                              << ej.max_rel);
    CHECK(ej.max_rel < 1e-8);
    CHECK(J == Matrix(first));

    // The contraction against the Jacobian of f_z^T lambda (entries ~ |lambda| ~ 3): rounding
    // eps 3 / h ~ 1e-10 absolute; bound 1e-8 of the largest entry, floored at 1e-2 for the rest
    // states where the contraction is small.
    const Matrix H = model.Contraction(z, lambda);
    const DerivativeError eh = CheckJacobian(
        [&](const Vector& y) { return Vector(model.Jacobian(y).transpose() * lambda); }, z, H, h);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), scale "
                             << eh.scale);
    CHECK(eh.max_abs < 1e-8 * std::max(eh.scale, 1e-2));
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);  // exactly symmetric
    if (sample >= 2)
      CHECK(eh.scale > 1e-4);  // away from rest the contraction is not trivially zero
    for (int r = 0; r < 4; ++r) {
      const DerivativeError er = CheckJacobian(
          [&](const Vector& y) { return Vector(model.Jacobian(y).row(r).transpose()); }, z,
          second[r], h);
      INFO("component " << r << ": max_abs " << er.max_abs << ", scale " << er.scale);
      CHECK(er.max_abs < 1e-8 * std::max(er.scale, 1e-2));
    }
  }
}

TEST_CASE("CartPoleDynamics: invalid parameters are rejected; the position observation",
          "[model][cartpole]") {
  for (auto change : std::vector<std::function<void(CartPoleParameters&)>>{
           [](CartPoleParameters& p) { p.cart_mass = 0; },
           [](CartPoleParameters& p) { p.pole_mass = -1; },
           [](CartPoleParameters& p) { p.pole_length = NAN; },
           [](CartPoleParameters& p) { p.dt = 0; }, [](CartPoleParameters& p) { p.substeps = 0; },
           [](CartPoleParameters& p) { p.gravity = -1; },
           [](CartPoleParameters& p) { p.cart_friction = -0.1; },
           [](CartPoleParameters& p) { p.pole_friction = INFINITY; },
           [](CartPoleParameters& p) { p.observation_scale = 1; },
           [](CartPoleParameters& p) { p.position_scale = 0; }}) {
    CartPoleParameters p;
    change(p);
    CHECK(!ValidateCartPoleParameters(p).empty());
    CHECK_THROWS_AS(CartPoleDynamics(p), std::invalid_argument);
  }
  CHECK(ValidateCartPoleParameters(CartPoleParameters{}).empty());

  const CartPolePositionObservation h(0.5, 0.9);
  const Vector x = (Vector(4) << 0.4, 2.0, -1.0, 3.0).finished();
  Vector y(3);
  h.Map(x, y, nullptr);
  CHECK(y[0] == 0.5 * 0.4);
  CHECK(y[1] == 0.9 * std::sin(2.0));
  CHECK(y[2] == -0.9 * std::cos(2.0));
  Matrix H(3, 4);
  h.Jacobian(x, H, nullptr);
  // Central differences of smooth sin/cos at h = 1e-6: error ~ eps / h ~ 1e-10.
  const DerivativeError e = CheckJacobian(
      [&](const Vector& z) {
        Vector out(3);
        h.Map(z, out, nullptr);
        return out;
      },
      x, H, 1e-6);
  CHECK(e.max_abs < 1e-8);
  const Vector rest = (Vector(3) << 0.0, 0.0, -0.9).finished();
  CHECK(h.RestValue() == rest);
}

// ---------------------------------------------------------------------------------------------
// No heap allocation

TEST_CASE("allocation counter of this executable sees allocations", "[allocation]") {
  const long before = g_allocations.load();
  Matrix* m = new Matrix(20, 20);
  g_sink = m->data();
  const long after = g_allocations.load();
  delete m;
  CHECK(after - before == 2);  // operator new and the matrix data
}

TEST_CASE("the pendulum models evaluate without heap allocation", "[allocation]") {
  std::mt19937 rng(5);
  const DelayedRnnDynamics rnn(RandomRnn(rng, 32, 2, 3, 1));  // the paper's size
  const PendulumDynamics pendulum(PendulumParameters{});
  const CartPoleDynamics cartpole(CartPoleParameters{});
  WindowBuffer cartpole_window(4, 0);
  cartpole_window.storage << 0.1, 2.0, -0.3, 1.0;
  Vector cartpole_next(4), cartpole_lambda = Vector::Constant(4, 0.5);
  Matrix cartpole_jacobian(4, 5), cartpole_hessian(5, 5);
  const PendulumAngleCost visible_cost(AngleSource::kVisible, 1.0, 0.0008, kPi, 32);
  const PendulumAngleCost state_cost(AngleSource::kState, 1.0, 0.0008, kPi, 2);

  // Everything the evaluations write into is sized before counting.
  WindowBuffer rnn_window(32, 3), pendulum_window(2, 0);
  rnn_window.storage = RandomMatrix(rng, 32, 4, -0.9, 0.9);
  pendulum_window.storage << 0.3, -1.0;
  const Vector u = Vector::Constant(1, 0.7), rnn_lambda = RandomVector(rng, 32),
               pendulum_lambda = RandomVector(rng, 2);
  Vector rnn_next(32), pendulum_next(2);
  Matrix rnn_jacobian(32, rnn.stacked_dim()), rnn_hessian(rnn.stacked_dim(), rnn.stacked_dim());
  Matrix pendulum_jacobian(2, 3), pendulum_hessian(3, 3);
  CostDerivatives rnn_cost, pendulum_cost;
  rnn_cost.Resize(32, 1, 4);
  pendulum_cost.Resize(2, 1, 1);
  const auto scratch = rnn.CreateScratch();
  double sink = 0;

  auto evaluate = [&] {
    rnn.Next(rnn_window.view(), u, rnn_next, scratch.get());
    rnn.Jacobian(rnn_window.view(), u, rnn_jacobian, scratch.get());
    rnn.HessianContraction(rnn_window.view(), u, rnn_lambda, rnn_hessian, scratch.get());
    pendulum.Next(pendulum_window.view(), u, pendulum_next, nullptr);
    pendulum.Jacobian(pendulum_window.view(), u, pendulum_jacobian, nullptr);
    pendulum.HessianContraction(pendulum_window.view(), u, pendulum_lambda, pendulum_hessian,
                                nullptr);
    cartpole.Next(cartpole_window.view(), u, cartpole_next, nullptr);
    cartpole.Jacobian(cartpole_window.view(), u, cartpole_jacobian, nullptr);
    cartpole.HessianContraction(cartpole_window.view(), u, cartpole_lambda, cartpole_hessian,
                                nullptr);
    sink += visible_cost.Value(rnn_window.view(), u, nullptr) +
            state_cost.Value(pendulum_window.view(), u, nullptr);
    visible_cost.Derivatives(rnn_window.view(), u, rnn_cost, nullptr);
    state_cost.Derivatives(pendulum_window.view(), u, pendulum_cost, nullptr);
  };
  evaluate();  // warm-up: lazily initialised library state is not an evaluation's allocation
  const long before = g_allocations.load();
  for (int repeat = 0; repeat < 10; ++repeat) evaluate();
  const long after = g_allocations.load();
  CHECK(after - before == 0);
  CHECK(std::isfinite(sink));
  CHECK(rnn_hessian.allFinite());
}

}  // namespace
}  // namespace test
}  // namespace ddpd
