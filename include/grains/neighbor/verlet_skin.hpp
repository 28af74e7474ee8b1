#pragma once
// The Verlet-skin bookkeeping shared by grains' neighbour searches.
//
// A list built with margin `skin` stays complete for the bare reach as long as no point has moved
// more than skin/2 since the build: two points then approached by at most skin, so a pair that was
// not listed (distance >= reach + skin at the build) is still at distance >= reach.
// (Verlet, Phys. Rev. 159, 98 (1967), doi:10.1103/PhysRev.159.98; Allen & Tildesley, Computer
// Simulation of Liquids, the Verlet neighbour list.)
#include <cmath>
#include <cstddef>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/message_number.hpp>
#include <optional>
#include <stdexcept>
#include <string>

namespace grains {

/// How large the Verlet skins are. Either an explicit value, or a fraction of the natural length
/// (the largest sphere radius for the sphere list, half the cut-off for the body list), fixed at
/// each rebuild (radii and cut-off do not change during a run, so neither does the skin).
struct VerletSkin {
  std::optional<double> skin{};  ///< sphere-list skin [m]; default skin_fraction × largest radius
  std::optional<double> body_skin{};  ///< body-list skin [m]; default skin_fraction × cut-off / 2
  double skin_fraction = 0.1;         ///< [1] see docs/neighbor-search.md for how it was chosen

  void validate(const char* who) const {
    auto check = [&](const std::optional<double>& v, const char* name) {
      if (v && (!(*v >= 0.0) || !std::isfinite(*v)))
        throw std::invalid_argument(std::string(who) + ": " + name +
                                    " must be finite and >= 0 [m], got " + message_number(*v));
    };
    check(skin, "skin");
    check(body_skin, "body_skin");
    if (!(skin_fraction > 0.0) || !std::isfinite(skin_fraction))
      throw std::invalid_argument(std::string(who) +
                                  ": skin_fraction must be finite and > 0, got " +
                                  message_number(skin_fraction) + " (typical 0.1 to 0.5)");
  }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.param("skin", skin);
    a.param("body_skin", body_skin);
    a.param("skin_fraction", skin_fraction);
  }
};

/// Positions at the last build and the half-skin displacement test.
class VerletAnchor {
 public:
  void record(const double* x, const double* y, const double* z, std::size_t n, double skin) {
    x0_.assign(x, x + n);
    y0_.assign(y, y + n);
    z0_.assign(z, z + n);
    half_skin_sq_ = 0.25 * skin * skin;
    built_ = true;
  }

  /// True before the first build, when n changed, or when some point moved more than skin/2.
  /// A branch-free OR over all points (vectorises); NaN counts as moved.
  bool moved(const double* x, const double* y, const double* z, std::size_t n) const {
    return moved(x, y, z, n, 0, n);
  }
  /// The same test for points [first, last) of n (each thread its own share).
  bool moved(const double* x, const double* y, const double* z, std::size_t n, std::size_t first,
             std::size_t last) const {
    if (!built_ || n != x0_.size()) return true;
    const double* __restrict a = x0_.data();
    const double* __restrict b = y0_.data();
    const double* __restrict c = z0_.data();
    const double lim = half_skin_sq_;
    unsigned any = 0;
    for (std::size_t i = first; i < last; ++i) {
      const double dx = x[i] - a[i], dy = y[i] - b[i], dz = z[i] - c[i];
      any |= static_cast<unsigned>(!(dx * dx + dy * dy + dz * dz <= lim));
    }
    return any != 0;
  }

  void reset() noexcept { built_ = false; }
  double skin() const noexcept { return 2.0 * std::sqrt(half_skin_sq_); }
  /// The positions of the last build (state, for checkpoints).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.state("x0", x0_);
    a.state("y0", y0_);
    a.state("z0", z0_);
    a.state("half_skin_sq", half_skin_sq_);
    a.state("built", built_);
  }

 private:
  AlignedVector<double> x0_, y0_, z0_;
  double half_skin_sq_ = 0.0;
  bool built_ = false;
};

}  // namespace grains
