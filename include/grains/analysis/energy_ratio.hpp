#pragma once
// Energies of the bodies and the relaxation indicator K/U (Ferraz, "Random packing dynamics of
// Σ2v(2π/3)-triplets", Fig. 5: the bed is relaxed once K/U is flat and small):
//   K = sum_i [ m_i |v_i|^2 / 2 + (I_x w_x^2 + I_y w_y^2 + I_z w_z^2) / 2 ]   (body frame =
//   principal axes), U = sum_i m_i g (z_i - z_floor),
// U being the gravitational potential energy of the centres of mass measured from the floor
// plane (the paper's "potential energy" of a bed settling under gravity; the elastic and
// long-range energies are reported apart by the caller if wanted, so U stays a fixed, positive
// reference that K is compared with).
#include <cmath>
#include <cstddef>
#include <grains/analysis/array_lengths.hpp>
#include <grains/core/message_number.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <stdexcept>
#include <string>

namespace grains::analysis {

/// Energies summed over bodies [J].
struct EnergySummary {
  double kinetic_translational = 0.0;  ///< [J]
  double kinetic_rotational = 0.0;     ///< [J]
  double potential = 0.0;              ///< U = sum m g (z - z_floor) [J]
  double kinetic() const noexcept { return kinetic_translational + kinetic_rotational; }  ///< K [J]
  /// K/U [-]; NaN when U = 0 (every centre on the floor plane: no reference energy).
  double k_over_u() const noexcept {
    return potential != 0.0 ? kinetic() / potential : std::numeric_limits<double>::quiet_NaN();
  }
};

/// K and U of all bodies for gravity g [m/s^2] (> 0) and the floor at z_floor [m]. Throws
/// std::invalid_argument on bad g or z_floor, or when a centre of mass lies below the floor
/// (U would lose its meaning as a positive reference).
inline EnergySummary energies(const BodyArrays& bodies, double g, double z_floor) {
  constexpr const char* who = "grains::analysis::energies";
  if (!(std::isfinite(g) && g > 0.0))
    throw std::invalid_argument(std::string(who) + ": g = " + message_number(g) +
                                " m/s^2; it must be finite and > 0");
  if (!std::isfinite(z_floor))
    throw std::invalid_argument(std::string(who) + ": z_floor must be finite");
  require_lengths(who, "BodyArrays", bodies.size(),
                  {{"z", bodies.z.size()},
                   {"mass", bodies.mass.size()},
                   {"vx", bodies.vx.size()},
                   {"vy", bodies.vy.size()},
                   {"vz", bodies.vz.size()},
                   {"wx", bodies.wx.size()},
                   {"wy", bodies.wy.size()},
                   {"wz", bodies.wz.size()},
                   {"ix", bodies.ix.size()},
                   {"iy", bodies.iy.size()},
                   {"iz", bodies.iz.size()}});
  EnergySummary e;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const double m = bodies.mass[i];
    if (bodies.z[i] < z_floor)
      throw std::invalid_argument(std::string(who) + ": body " + std::to_string(i) +
                                  " has its centre of mass below z_floor; pass the floor height");
    e.kinetic_translational +=
        0.5 * m *
        (bodies.vx[i] * bodies.vx[i] + bodies.vy[i] * bodies.vy[i] + bodies.vz[i] * bodies.vz[i]);
    e.kinetic_rotational += 0.5 * (bodies.ix[i] * bodies.wx[i] * bodies.wx[i] +
                                   bodies.iy[i] * bodies.wy[i] * bodies.wy[i] +
                                   bodies.iz[i] * bodies.wz[i] * bodies.wz[i]);
    e.potential += m * g * (bodies.z[i] - z_floor);
  }
  return e;
}

}  // namespace grains::analysis
