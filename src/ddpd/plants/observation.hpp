// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a controller or a learned model sees of a plant: y = h(x) for the plant state x.
// A network trained on a plant's observations has the observation as its visible states, so a
// policy solved on the network acts on (h(x_plant) - ybar); a plant without an observation is
// seen whole (IdentityObservation).
//
// Notation: x in R^n_plant (plant state), y in R^dim (observed), H = dh/dx (dim x n_plant).

#include <memory>
#include <string>
#include <utility>

#include "ddpd/core/window.hpp"

namespace ddpd {

// Per-caller scratch an observation may need to evaluate without allocating (one per thread),
// as ModelScratch is for the dynamics.
class ObservationScratch {
 public:
  virtual ~ObservationScratch() = default;
};

class Observation {
 public:
  virtual ~Observation() = default;
  virtual std::string name() const = 0;
  virtual int plant_state_dim() const = 0;
  virtual int dim() const = 0;

  virtual std::unique_ptr<ObservationScratch> CreateScratch() const { return nullptr; }

  // scratch: null, or what this observation's CreateScratch() returned. Every observation
  // accepts null: one that needs scratch then makes a temporary one, which allocates, so the
  // simulator's and the data generator's loops pass their own.

  // y = h(x). x has plant_state_dim() entries, y dim() entries (preallocated).
  virtual void Map(ConstVectorRef x, VectorRef y, ObservationScratch* scratch) const = 0;
  // H = dh/dx, dim() x plant_state_dim() (preallocated).
  virtual void Jacobian(ConstVectorRef x, MatrixRef jacobian,
                        ObservationScratch* scratch) const = 0;
  // h at the plant's rest state: what a network sees before any input.
  virtual Vector RestValue() const = 0;
};

// y = x: the plant's state is the controller's state.
class IdentityObservation final : public Observation {
 public:
  explicit IdentityObservation(int state_dim, Vector rest_state)
      : state_dim_(state_dim), rest_(std::move(rest_state)) {}
  std::string name() const override { return "identity"; }
  int plant_state_dim() const override { return state_dim_; }
  int dim() const override { return state_dim_; }
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch*) const override { y = x; }
  void Jacobian(ConstVectorRef, MatrixRef jacobian, ObservationScratch*) const override {
    jacobian.setIdentity();
  }
  Vector RestValue() const override { return rest_; }

 private:
  int state_dim_;
  Vector rest_;
};

}  // namespace ddpd
