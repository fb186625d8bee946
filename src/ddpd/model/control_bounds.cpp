// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/model/control_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ddpd {

std::string ControlBounds::Validate(int m) const {
  if (!active()) return "";
  std::ostringstream why;
  if (lower.size() != m || upper.size() != m) {
    why << "control bounds must have " << m << " entries, got " << lower.size() << " and "
        << upper.size() << ". ";
    return why.str();
  }
  for (int c = 0; c < m; ++c) {
    if (std::isnan(lower[c]) || std::isnan(upper[c]))
      why << "control bound " << c + 1 << " is NaN. ";
    else if (lower[c] > upper[c])
      why << "control bound " << c + 1 << ": lower " << lower[c] << " > upper " << upper[c] << ". ";
  }
  return why.str();
}

int ControlBounds::Clip(Matrix& controls) const {
  if (!active()) return 0;
  int moved = 0;
  for (Eigen::Index i = 0; i < controls.cols(); ++i)
    for (Eigen::Index c = 0; c < controls.rows(); ++c) {
      const double u = controls(c, i), clipped = std::min(std::max(u, lower[c]), upper[c]);
      if (clipped != u) ++moved;
      controls(c, i) = clipped;
    }
  return moved;
}

int ControlBounds::CountActive(const Matrix& controls) const {
  if (!active()) return 0;
  int count = 0;
  for (Eigen::Index i = 0; i < controls.cols(); ++i)
    for (Eigen::Index c = 0; c < controls.rows(); ++c)
      if (controls(c, i) == lower[c] || controls(c, i) == upper[c]) ++count;
  return count;
}

double ControlBounds::KktResidual(const Matrix& controls, const Matrix& gradient) const {
  double worst = 0, scale = 1;
  for (Eigen::Index i = 0; i < controls.cols(); ++i)
    for (Eigen::Index c = 0; c < controls.rows(); ++c) {
      double g = gradient(c, i);
      scale = std::max(scale, std::abs(g));
      if (active() && controls(c, i) == lower[c] && controls(c, i) == upper[c])
        g = 0;
      else if (active() && controls(c, i) == lower[c])
        g = std::min(g, 0.0);
      else if (active() && controls(c, i) == upper[c])
        g = std::max(g, 0.0);
      worst = std::max(worst, std::abs(g));
    }
  return worst / scale;
}

}  // namespace ddpd
