#pragma once
// Bond-orientational order (Steinhardt, Nelson & Ronchetti, Phys. Rev. B 28, 784 (1983),
// doi:10.1103/PhysRevB.28.784) and its pair correlation G_l(r), l = 6 in Ferraz, "Random packing
// dynamics of Σ2v(2π/3)-triplets". Definitions (docs/analysis.md):
//   neighbours of i: every other point j with |x_j - x_i| < neighbor_cutoff (optionally not of
//     the same body), N_b(i) of them; r̂_ij = (x_j - x_i) / |x_j - x_i|;
//   q_lm(i) = (1/N_b(i)) sum_j Y_l^m(r̂_ij),  m = -l .. l;
//   local Steinhardt order q_l(i) = sqrt(4π/(2l+1) sum_m |q_lm(i)|^2);
//   global Q_l = sqrt(4π/(2l+1) sum_m |Q_lm|^2), Q_lm = sum_i sum_j Y_l^m(r̂_ij) / sum_i N_b(i);
//   ψ_i = q_l(i) / |q_l(i)|, the (2l+1)-vector normalised to |ψ_i|^2 = sum_m |q_lm(i)|^2 / |.|^2 =
//   1; G_l(r_k) = < Re sum_m ψ_i,m conj(ψ_j,m) > over ordered pairs (i, j), i a reference point (in
//     `reference_region`), j != i any point, k δr <= |x_i - x_j| < (k+1) δr, both with N_b > 0.
// With this normalisation G_l = 1 for identical environments (a perfect crystal) and G_l -> 0 for
// uncorrelated ones; G_l is NaN in a shell with no pair. Points without neighbours have no ψ.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <grains/analysis/radius_query.hpp>
#include <grains/analysis/region.hpp>
#include <grains/analysis/spherical_harmonics.hpp>
#include <grains/core/message_number.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

/// Options of bond_order(); fill with designated initialisers.
struct BondOrderOptions {
  int l = 6;                       ///< degree [-], 0 .. max_harmonic_degree
  double neighbor_cutoff = 0.0;    ///< bond length limit [m] (> 0, required: no universal default)
  bool include_intra_body = true;  ///< bonds between points of the same body count (needs owner)
};

/// q_lm of every point.
struct BondOrder {
  int l = 6;                              ///< degree [-]
  std::vector<std::complex<double>> qlm;  ///< q_lm(i) at [i (2l+1) + m + l] [-]
  std::vector<std::uint32_t> neighbors;   ///< N_b(i) [-]
  std::vector<double> q_local;            ///< Steinhardt q_l(i) [-]; 0 without neighbours
  double global_q = 0.0;                  ///< Q_l [-]; NaN without any bond
  std::size_t stride() const noexcept { return static_cast<std::size_t>(2 * l + 1); }
};

/// q_lm(i) for points (x, y, z) [m]; `owner` (empty or one body index per point) is needed only
/// when intra-body bonds are excluded. O(N) with linked cells of edge neighbor_cutoff.
inline BondOrder bond_order(std::span<const double> x, std::span<const double> y,
                            std::span<const double> z, std::span<const std::uint32_t> owner,
                            const BondOrderOptions& options) {
  constexpr const char* who = "grains::analysis::bond_order";
  if (options.l < 0 || options.l > max_harmonic_degree)
    throw std::invalid_argument(std::string(who) + ": l = " + std::to_string(options.l) +
                                "; supported degrees are 0 .. " +
                                std::to_string(max_harmonic_degree));
  if (!(std::isfinite(options.neighbor_cutoff) && options.neighbor_cutoff > 0.0))
    throw std::invalid_argument(
        std::string(who) + ": neighbor_cutoff = " + message_number(options.neighbor_cutoff) +
        " m; set it (> 0), e.g. between the first and second neighbour shells");
  if (!options.include_intra_body && owner.size() != x.size())
    throw std::invalid_argument(std::string(who) +
                                ": include_intra_body = false needs one owner index per point");
  const std::size_t n = x.size();
  const int l = options.l;
  BondOrder out;
  out.l = l;
  const std::size_t stride = out.stride();
  out.qlm.assign(n * stride, {0.0, 0.0});
  out.neighbors.assign(n, 0);
  out.q_local.assign(n, 0.0);
  const RadiusQuery cells(x, y, z, options.neighbor_cutoff);
  std::array<std::complex<double>, 2 * max_harmonic_degree + 1> ylm{};
  std::vector<std::complex<double>> total(stride, {0.0, 0.0});
  std::size_t bonds = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::complex<double>* q = out.qlm.data() + i * stride;
    cells.for_each_within(
        x[i], y[i], z[i], [&](std::size_t j, double dx, double dy, double dz, double r2) {
          if (j == i || r2 == 0.0 || (!options.include_intra_body && owner[j] == owner[i])) return;
          const double inv = 1.0 / std::sqrt(r2);
          spherical_harmonics(l, dx * inv, dy * inv, dz * inv, ylm.data());
          for (std::size_t m = 0; m < stride; ++m) q[m] += ylm[m];
          ++out.neighbors[i];
        });
    if (out.neighbors[i] == 0) continue;
    bonds += out.neighbors[i];
    double norm2 = 0.0;
    for (std::size_t m = 0; m < stride; ++m) {
      total[m] += q[m];
      q[m] /= static_cast<double>(out.neighbors[i]);
      norm2 += std::norm(q[m]);
    }
    out.q_local[i] = std::sqrt(4.0 * std::numbers::pi / (2.0 * l + 1.0) * norm2);
  }
  if (bonds == 0) {
    out.global_q = std::numeric_limits<double>::quiet_NaN();
  } else {
    double norm2 = 0.0;
    for (const auto& t : total) norm2 += std::norm(t / static_cast<double>(bonds));
    out.global_q = std::sqrt(4.0 * std::numbers::pi / (2.0 * l + 1.0) * norm2);
  }
  return out;
}

/// bond_order() of the primary-sphere centres.
inline BondOrder bond_order(const SphereArrays& spheres, const BondOrderOptions& options) {
  return bond_order(spheres.x, spheres.y, spheres.z, spheres.owner, options);
}

/// Options of bond_correlation(); fill with designated initialisers.
struct BondCorrelationOptions {
  double shell_width = 0.01e-6;  ///< δr [m] (> 0)
  std::size_t shells = 100;      ///< number of shells [-] (> 0)
};

/// G_l(r) and its pair counts.
struct BondCorrelation {
  std::vector<double> r;      ///< shell centres (k + 1/2) δr [m]
  std::vector<double> G;      ///< G_l(r_k) [-]; NaN where no pair
  std::vector<double> pairs;  ///< ordered pairs in shell k [-]
};

/// G_l(r) (see the header) over reference points in `reference_region`; `order` must come from
/// bond_order() on the same points. O(N) with linked cells of edge shells δr.
inline BondCorrelation bond_correlation(std::span<const double> x, std::span<const double> y,
                                        std::span<const double> z, const BondOrder& order,
                                        const AxisBox& reference_region,
                                        const BondCorrelationOptions& options = {}) {
  constexpr const char* who = "grains::analysis::bond_correlation";
  reference_region.validate(std::string(who) + ": reference_region");
  if (!(std::isfinite(options.shell_width) && options.shell_width > 0.0) || options.shells == 0)
    throw std::invalid_argument(
        std::string(who) + ": shell_width = " + message_number(options.shell_width) +
        " m, shells = " + std::to_string(options.shells) + "; both must be > 0");
  if (order.neighbors.size() != x.size() || order.qlm.size() != x.size() * order.stride())
    throw std::invalid_argument(std::string(who) +
                                ": `order` was computed for a different number of points; call "
                                "bond_order() on the same points first");
  const std::size_t n = x.size(), stride = order.stride(), nk = options.shells;
  // ψ_i = q_l(i) / |q_l(i)|.
  std::vector<std::complex<double>> psi(order.qlm);
  for (std::size_t i = 0; i < n; ++i) {
    double norm2 = 0.0;
    for (std::size_t m = 0; m < stride; ++m) norm2 += std::norm(psi[i * stride + m]);
    const double inv = norm2 > 0.0 ? 1.0 / std::sqrt(norm2) : 0.0;
    for (std::size_t m = 0; m < stride; ++m) psi[i * stride + m] *= inv;
  }
  BondCorrelation out;
  out.r.resize(nk);
  out.G.assign(nk, 0.0);
  out.pairs.assign(nk, 0.0);
  const double dr = options.shell_width, inv_dr = 1.0 / dr;
  const RadiusQuery cells(x, y, z, dr * static_cast<double>(nk));
  for (std::size_t i = 0; i < n; ++i) {
    if (order.neighbors[i] == 0 || !reference_region.contains(x[i], y[i], z[i])) continue;
    const std::complex<double>* pi_ = psi.data() + i * stride;
    cells.for_each_within(x[i], y[i], z[i], [&](std::size_t j, double, double, double, double r2) {
      if (j == i || order.neighbors[j] == 0) return;
      const auto k = static_cast<std::size_t>(std::sqrt(r2) * inv_dr);
      if (k >= nk) return;
      const std::complex<double>* pj = psi.data() + j * stride;
      double dot = 0.0;
      for (std::size_t m = 0; m < stride; ++m) dot += (pi_[m] * std::conj(pj[m])).real();
      out.G[k] += dot;
      out.pairs[k] += 1.0;
    });
  }
  for (std::size_t k = 0; k < nk; ++k) {
    out.r[k] = (static_cast<double>(k) + 0.5) * dr;
    out.G[k] =
        out.pairs[k] > 0.0 ? out.G[k] / out.pairs[k] : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace grains::analysis
