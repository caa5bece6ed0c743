// Staggered first-derivative stencils of order 2, 4 and 6 (docs/physics.md
// section 2): on a grid where u lives at the points x +- (j - 1/2) h,
//
//   du/dx(x) ~ (1/h) sum_{j=1..G} w_j [u(x + (j - 1/2) h) - u(x - (j - 1/2) h)]
//
// with G = order / 2 and the weights (1), (9/8, -1/24), (75/64, -25/384,
// 3/640). They are exact for polynomials of degree <= order and their
// truncation error is h^order u^(order+1) times a constant.
//
// Fourier view (what the stability limit is built on): for u = exp(i k x)
// the stencil returns i kappa(theta) / h u with theta = k h and the
// modified wavenumber
//
//   kappa(theta) = 2 sum_j w_j sin((j - 1/2) theta),
//
// which grows monotonically on [0, pi] for these three stencils, so its
// largest value is kappa(pi) = 2 sum_j |w_j|: 2, 7/3 and 2.48333.
#pragma once

#include <array>

namespace sonodem::acoustic {

template <int Order>
struct StaggeredStencil;

template <>
struct StaggeredStencil<2> {
  static constexpr int half_width = 1;
  static constexpr std::array<double, 1> weights{1.0};
};

template <>
struct StaggeredStencil<4> {
  static constexpr int half_width = 2;
  static constexpr std::array<double, 2> weights{9.0 / 8.0, -1.0 / 24.0};
};

template <>
struct StaggeredStencil<6> {
  static constexpr int half_width = 3;
  static constexpr std::array<double, 3> weights{75.0 / 64.0, -25.0 / 384.0, 3.0 / 640.0};
};

// The widest stencil's half width: every field array carries this many
// ghost layers, whatever the order, so the layout does not depend on it.
inline constexpr int kMaxHalfWidth = 3;

}  // namespace sonodem::acoustic
