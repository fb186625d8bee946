// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A number carried with its exact gradient and Hessian in N variables (forward-mode automatic
// differentiation of second order). Evaluating a function templated on its scalar type with
// Dual2<N> gives the function's value and its first and second derivatives, exact up to the
// rounding of the same operations; fixed-size Eigen storage, so no heap allocation.
//
// Rules (v value, g gradient, H Hessian):
//   a b:   g = b_v a_g + a_v b_g,          H = b_v a_H + a_v b_H + (a_g b_g^T + b_g a_g^T)
//   a / b: q = a_v / b_v, g = (a_g - q b_g) / b_v, H = (a_H - q b_H - (g b_g^T + b_g g^T)) / b_v
//   f(a):  g = f'(a_v) a_g,                H = f'(a_v) a_H + f''(a_v) a_g a_g^T
// Each Hessian term is symmetric (x_i y_j + y_i x_j is the same sum either way round), up to a
// compiler's fusing of a product and a sum into one fma: a caller that needs exact symmetry
// averages H with its transpose. The value of every
// operation is the plain double operation, so a function's value is bit-identical to its
// double instantiation.

#include <Eigen/Core>
#include <cmath>

namespace ddpd {

template <int N>
struct Dual2 {
  using Gradient = Eigen::Matrix<double, N, 1>;
  using Hessian = Eigen::Matrix<double, N, N>;
  double v = 0;
  Gradient g = Gradient::Zero();
  Hessian h = Hessian::Zero();

  Dual2() = default;
  Dual2(double value) : v(value) {}  // NOLINT: a constant converts implicitly
  // The variable number `index` of N, at value.
  static Dual2 Variable(double value, int index) {
    Dual2 d(value);
    d.g[index] = 1.0;
    return d;
  }
};

template <int N>
Dual2<N> operator+(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v + b.v;
  r.g = a.g + b.g;
  r.h = a.h + b.h;
  return r;
}
template <int N>
Dual2<N> operator-(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v - b.v;
  r.g = a.g - b.g;
  r.h = a.h - b.h;
  return r;
}
template <int N>
Dual2<N> operator-(const Dual2<N>& a) {
  Dual2<N> r;
  r.v = -a.v;
  r.g = -a.g;
  r.h = -a.h;
  return r;
}
template <int N>
Dual2<N> operator*(double c, const Dual2<N>& a) {
  Dual2<N> r;
  r.v = c * a.v;
  r.g = c * a.g;
  r.h = c * a.h;
  return r;
}
template <int N>
Dual2<N> operator*(const Dual2<N>& a, double c) {
  Dual2<N> r;
  r.v = a.v * c;
  r.g = a.g * c;
  r.h = a.h * c;
  return r;
}
template <int N>
Dual2<N> operator*(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v * b.v;
  r.g = b.v * a.g + a.v * b.g;
  r.h = b.v * a.h + a.v * b.h + (a.g * b.g.transpose() + b.g * a.g.transpose());
  return r;
}
template <int N>
Dual2<N> operator/(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v / b.v;
  r.g = (a.g - r.v * b.g) / b.v;
  r.h = (a.h - r.v * b.h - (r.g * b.g.transpose() + b.g * r.g.transpose())) / b.v;
  return r;
}
template <int N>
Dual2<N> operator/(const Dual2<N>& a, double c) {
  Dual2<N> r;
  r.v = a.v / c;
  r.g = a.g / c;
  r.h = a.h / c;
  return r;
}

template <int N>
Dual2<N> operator+(double c, const Dual2<N>& a) {
  Dual2<N> r = a;
  r.v = c + a.v;
  return r;
}
template <int N>
Dual2<N> operator+(const Dual2<N>& a, double c) {
  Dual2<N> r = a;
  r.v = a.v + c;
  return r;
}
template <int N>
Dual2<N> operator-(double c, const Dual2<N>& a) {
  return c + (-a);
}
template <int N>
Dual2<N> operator-(const Dual2<N>& a, double c) {
  Dual2<N> r = a;
  r.v = a.v - c;
  return r;
}

// f(a) with f' = d1, f'' = d2 at a.v.
template <int N>
Dual2<N> Chain(const Dual2<N>& a, double value, double d1, double d2) {
  Dual2<N> r;
  r.v = value;
  r.g = d1 * a.g;
  r.h = d1 * a.h + d2 * (a.g * a.g.transpose());
  return r;
}
template <int N>
Dual2<N> sin(const Dual2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return Chain(a, s, c, -s);
}
template <int N>
Dual2<N> cos(const Dual2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return Chain(a, c, -s, -c);
}

}  // namespace ddpd
