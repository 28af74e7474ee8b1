#pragma once
// Spherical harmonics Y_l^m(θ, φ) from their definition, for the bond-orientational order:
//   Y_l^m = N_lm P_l^m(cos θ) e^{i m φ},  N_lm = sqrt((2l+1)/(4π) (l-m)!/(l+m)!),
//   Y_l^{-m} = (-1)^m conj(Y_l^m),
// P_l^m the associated Legendre functions WITH the Condon-Shortley phase (-1)^m (the convention of
// Steinhardt, Nelson & Ronchetti, Phys. Rev. B 28, 784 (1983), doi:10.1103/PhysRevB.28.784).
// Written in Cartesian form so no trigonometric call is needed: with P_l^m = sin^m θ R_l^m(cos θ)
// and sin θ e^{iφ} = x + i y on the unit sphere,
//   Y_l^m = N_lm R_l^m(z) (x + i y)^m,
// where R obeys the standard recurrences of P (the sin^m factor is common to all three):
//   R_m^m = (-1)^m (2m-1)!!,  R_{m+1}^m = (2m+1) z R_m^m,
//   (l-m) R_l^m = (2l-1) z R_{l-1}^m - (l+m-1) R_{l-2}^m.
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>

namespace grains::analysis {

/// Largest degree l supported by spherical_harmonics() (buffers are fixed-size).
inline constexpr int max_harmonic_degree = 16;

/// Y_l^m(r̂) for m = -l .. l into out[m + l] (out has >= 2l+1 elements); (x, y, z) must be a unit
/// vector (not checked in this inner-loop routine; callers normalise). 0 <= l <=
/// max_harmonic_degree.
inline void spherical_harmonics(int l, double x, double y, double z, std::complex<double>* out) {
  if (l < 0 || l > max_harmonic_degree)
    throw std::invalid_argument("grains::analysis::spherical_harmonics: l = " + std::to_string(l) +
                                "; supported degrees are 0 .. " +
                                std::to_string(max_harmonic_degree));
  std::complex<double> power(1.0, 0.0);  // (x + i y)^m
  const std::complex<double> w(x, y);
  double rmm = 1.0;  // R_m^m
  for (int m = 0; m <= l; ++m) {
    if (m > 0) {
      rmm *= -(2.0 * m - 1.0);
      power *= w;
    }
    // R_l^m by upward recurrence in degree from R_m^m.
    double r_prev = 0.0, r_cur = rmm;
    for (int d = m + 1; d <= l; ++d) {
      const double r_next = d == m + 1
                                ? (2.0 * m + 1.0) * z * rmm
                                : ((2.0 * d - 1.0) * z * r_cur - (d + m - 1.0) * r_prev) / (d - m);
      r_prev = r_cur;
      r_cur = r_next;
    }
    double ratio = 1.0;  // (l-m)!/(l+m)!
    for (int k = l - m + 1; k <= l + m; ++k) ratio /= k;
    const double norm = std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * ratio);
    const std::complex<double> ylm = norm * r_cur * power;
    out[l + m] = ylm;
    if (m > 0) out[l - m] = (m % 2 ? -1.0 : 1.0) * std::conj(ylm);
  }
}

}  // namespace grains::analysis
