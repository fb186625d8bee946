// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Box limits on the controls, lower <= u_i <= upper at every step. Empty vectors mean
// unconstrained; otherwise both hold m entries, lower <= upper, none NaN (+-inf allowed).

#include <string>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct ControlBounds {
  Vector lower, upper;  // m each, or both empty

  bool active() const { return lower.size() > 0 || upper.size() > 0; }
  // Empty string when consistent with m controls; otherwise what is wrong.
  std::string Validate(int m) const;
  // Clamps every column of controls (m x N) into the box; returns how many entries moved.
  int Clip(Matrix& controls) const;
  // The number of entries of controls (m x N) exactly at a bound.
  int CountActive(const Matrix& controls) const;
  // max_{i,c} |P(g)_{ic}| / max(1, max_{i,c} |g_{ic}|): the projected gradient of J with respect
  // to the controls, g = Q_u of the backward pass (m x N); P keeps g where u is strictly inside,
  // min(g, 0) at a lower bound and max(g, 0) at an upper bound (where only a step into the box
  // is allowed), so 0 means KKT: a free control has zero gradient, a clamped one a multiplier of
  // the right sign. Unconstrained: the same with every control free.
  double KktResidual(const Matrix& controls, const Matrix& gradient) const;
};

}  // namespace ddpd
