// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/cost_types/quadratic.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "ddpd/config/problem_config.hpp"

namespace ddpd::io {
namespace {

// The weights are stored as dense dim x dim matrices (as the cost evaluates them): a larger
// state or control vector is refused before anything of that size is allocated
// (docs/limitations.md).
constexpr int kMaxWeightDim = 2048;

// Full matrices up to this size are checked by their eigenvalues (the message names the
// smallest), larger ones by an LDLT factorisation (a third of the work, and no workspace
// beyond the factor).
constexpr int kMaxEigenCheckDim = 512;

bool IsNegative(double value, double scale) { return value < -1e-12 * scale; }

std::optional<Matrix> NotPsd(IssueLog& log, const YAML::Node& node, const std::string& key,
                             const std::string& found) {
  log.Add(node, key, "expected a positive semidefinite weight, found " + found);
  return std::nullopt;
}

// A weight: a scalar (s I), a diagonal list, or a full symmetric PSD matrix. A scalar or a
// diagonal is PSD when no entry is negative (no factorisation).
std::optional<Matrix> ReadWeight(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int dim) {
  Matrix weight;
  if (node.IsScalar()) {
    const auto s = ReadNumber(log, node, key);
    if (!s) return std::nullopt;
    if (dim > 0 && IsNegative(*s, std::max(1.0, std::abs(*s))))
      return NotPsd(log, node, key, "smallest eigenvalue " + DescribeNumber(*s));
    weight = *s * Matrix::Identity(dim, dim);
    return weight;
  } else if (node.IsSequence() && node.size() > 0 && node[0].IsSequence()) {
    const auto full = ReadMatrix(log, node, key, dim, dim);
    if (!full) return std::nullopt;
    weight = *full;
    const double scale = std::max(1.0, weight.cwiseAbs().maxCoeff());
    if (!weight.isApprox(weight.transpose(), 1e-12) &&
        (weight - weight.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
      // Name the worst pair, so the entry to fix can be found in a large matrix.
      Eigen::Index r = 0, c = 0;
      (weight - weight.transpose()).cwiseAbs().maxCoeff(&r, &c);
      log.Add(node, key,
              "expected a symmetric matrix, found " + key + "[" + std::to_string(r) + "][" +
                  std::to_string(c) + "] = " + DescribeNumber(weight(r, c)) + " but " + key + "[" +
                  std::to_string(c) + "][" + std::to_string(r) +
                  "] = " + DescribeNumber(weight(c, r)));
      return std::nullopt;
    }
    weight = 0.5 * (weight + weight.transpose());
  } else if (node.IsSequence()) {
    const auto diagonal = ReadVector(log, node, key, dim);
    if (!diagonal) return std::nullopt;
    if (dim > 0) {
      const double smallest = diagonal->minCoeff();
      if (IsNegative(smallest, std::max(1.0, diagonal->cwiseAbs().maxCoeff())))
        return NotPsd(log, node, key, "smallest eigenvalue " + DescribeNumber(smallest));
    }
    weight = diagonal->asDiagonal();
    return weight;
  } else {
    log.Add(node, key,
            "expected a scalar, a list of " + std::to_string(dim) + " diagonal entries or a " +
                std::to_string(dim) + " x " + std::to_string(dim) + " matrix, found " +
                Describe(node));
    return std::nullopt;
  }
  const double scale = std::max(1.0, weight.cwiseAbs().maxCoeff());
  if (dim > 0 && dim <= kMaxEigenCheckDim) {
    const double smallest = Eigen::SelfAdjointEigenSolver<Matrix>(weight, Eigen::EigenvaluesOnly)
                                .eigenvalues()
                                .minCoeff();
    if (IsNegative(smallest, scale))
      return NotPsd(log, node, key, "smallest eigenvalue " + DescribeNumber(smallest));
  } else if (dim > kMaxEigenCheckDim) {
    // Pivoted LDLT: a PSD matrix has D >= 0 (up to round-off); a negative pivot proves an
    // indefinite one.
    const Eigen::LDLT<Matrix> ldlt(weight);
    const double smallest = ldlt.vectorD().minCoeff();
    if (ldlt.info() != Eigen::Success || IsNegative(smallest, scale))
      return NotPsd(log, node, key,
                    "a negative pivot " + DescribeNumber(smallest) + " in its LDLT factorisation");
  }
  return weight;
}

std::shared_ptr<const CostSpec> Read(MapReader& cost, const ModelConfig& model, bool sized) {
  auto spec = std::make_shared<QuadraticCostSpec>();
  spec->window = cost.Choice("window", kCostWindowNames, false).value_or(CostWindow::kHistory);
  const int n = model.state_dim, m = model.control_dim;
  struct Weight {
    const char* key;
    int dim;
    Matrix* out;
  };
  for (const Weight& w : {Weight{"state_weight", n, &spec->state_weight},
                          Weight{"control_weight", m, &spec->control_weight},
                          Weight{"terminal_weight", n, &spec->terminal_weight}}) {
    if (!cost.Has(w.key)) {
      cost.log().Add(cost.node(), cost.PathOf(w.key),
                     "missing required key (expected a scalar, a diagonal list or a full matrix)");
      continue;
    }
    if (!sized) continue;
    if (w.dim > kMaxWeightDim) {
      cost.log().Add(cost.Get(w.key), cost.PathOf(w.key),
                     "expected a model of at most " + std::to_string(kMaxWeightDim) +
                         " states and controls for a quadratic cost (its weights are dense " +
                         "matrices), found " + std::to_string(w.dim));
      continue;
    }
    auto weight = ReadWeight(cost.log(), cost.Get(w.key), cost.PathOf(w.key), w.dim);
    if (weight) *w.out = *weight;
  }
  if (sized) spec->target = Vector::Zero(n);
  if (cost.Has("target") && sized) {
    auto target = ReadVector(cost.log(), cost.Get("target"), cost.PathOf("target"), n);
    if (target) spec->target = *target;
  }
  return spec;
}

// The state the cost sees: a model with dead time carries the past controls it reads as states
// after its own (ControlHistory); the weights give them none.
int WindowStateDim(const ModelConfig& model) {
  const auto dynamics = model.spec ? model.spec->BuildDynamics(model) : nullptr;
  return dynamics ? dynamics->state_dim() : model.state_dim;
}
Matrix Padded(const Matrix& weight, int n) {
  if (weight.rows() >= n) return weight;
  Matrix padded = Matrix::Zero(n, n);
  padded.topLeftCorner(weight.rows(), weight.cols()) = weight;
  return padded;
}
Vector Padded(const Vector& target, int n) {
  if (target.size() >= n) return target;
  Vector padded = Vector::Zero(n);
  padded.head(target.size()) = target;
  return padded;
}

}  // namespace

std::shared_ptr<const WindowCost> QuadraticCostSpec::BuildStage(const ModelConfig&,
                                                                const ModelConfig& model) const {
  const int n = WindowStateDim(model);
  return std::make_shared<QuadraticWindowCost>(Padded(state_weight, n), control_weight,
                                               Padded(target, n), window, model.delay_steps);
}

std::shared_ptr<const WindowCost> QuadraticCostSpec::BuildTerminal(const ModelConfig&,
                                                                   const ModelConfig& model) const {
  const int n = WindowStateDim(model);
  return std::make_shared<QuadraticWindowCost>(Padded(terminal_weight, n), Matrix(0, 0),
                                               Padded(target, n), window, model.delay_steps);
}

std::string QuadraticCostSpec::PlantIssue(const ProblemConfig& config,
                                          const ModelConfig& model) const {
  if (state_weight.rows() == model.state_dim && control_weight.rows() == model.control_dim)
    return "";
  return "expected a plant of the quadratic cost's sizes n = " +
         std::to_string(state_weight.rows()) + ", m = " + std::to_string(control_weight.rows()) +
         " (cost.state_weight at " + config.Where("cost.state_weight") +
         "), found n = " + std::to_string(model.state_dim) +
         ", m = " + std::to_string(model.control_dim) +
         "; give the plant a model of the same sizes or use cost.type pendulum_angle";
}

// The quadratic cost keeps the form result.json has always had (no "type" key).
nlohmann::json QuadraticCostSpec::ToJson(const ModelConfig&) const {
  return {{"state_weight", MatrixJson(state_weight)},
          {"control_weight", MatrixJson(control_weight)},
          {"terminal_weight", MatrixJson(terminal_weight)},
          {"target", std::vector<double>(target.data(), target.data() + target.size())},
          {"window", NameOf(kCostWindowNames, window)}};
}

const CostTypeEntry& QuadraticCostType() {
  static const CostTypeEntry entry{
      "quadratic",
      {"state_weight", "control_weight", "terminal_weight", "target", "window"},
      &Read};
  return entry;
}

}  // namespace ddpd::io
