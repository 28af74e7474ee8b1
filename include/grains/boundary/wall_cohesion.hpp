#pragma once
// grains::WallCohesion: Eq. 9's coarse Lennard-Jones attraction (grains::CoarseLennardJones,
// C. H. A. Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets", Eq. 9) between each body and
// the planes of a box's walls, a Field policy.
//
// The paper applies Eq. 9 between particle centres of mass and does not say whether the walls
// feel it; this field is the variant in which they do. A flat wall of the particles' own kind acts
// on a body as the body's mirror image behind it: the pair force of Eq. 9 at the distance between
// the body's centre of mass and its image, r = 2 h (h the centre's distance to the wall plane),
// along the wall's normal:
//
//   F = F_9(2 h) n,   V = V_9(2 h) / 2,
//
// F_9 and V_9 Eq. 9's force and energy for a pair of m-sphere particles (CoarseLennardJones::force
// and ::energy: the window 2 R_eff < r < 3 R_eff, so R_eff < h < 1.5 R_eff, and V continuous), n
// the wall's inward normal (F_9 > 0 pushes the body off the wall, F_9 < 0 draws it to the wall).
// The energy is half the pair's: the image is no body, and F = -dV/dh needs V(h) = V_9(2 h) / 2
// (dV_9(2 h)/dh = 2 V_9'(2 h)).
// Summed over the six walls of the box; each body's force is its own, so the field adds to any
// share of the bodies alone.
//
// Step: the image moves with the body, so the pair's stiffness d F_9 / d r acts on h twice
// (dF/dh = 2 dF_9/dr) against the body's whole mass: ω² = 2 k / m, the same as a pair of bodies
// of mass m (reduced mass m / 2). The simulation's CoarseLennardJones with the same parameters
// states that step; this field adds no limit of its own and is meant to come with it.
//
// Validity: that of Eq. 9 (a phenomenological cohesion of bodies of one size R_eff), with a wall
// taken as a body's image; not a wall's integrated Lennard-Jones (which would fall as h^-3).
#include <Eigen/Core>
#include <cmath>
#include <grains/core/exact_sum.hpp>
#include <grains/core/message_number.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/state/body_arrays.hpp>
#include <stdexcept>
#include <string>

namespace grains {

struct WallCohesion {
  CoarseLennardJones potential{};  ///< Eq. 9's ε [J] and R_eff [m]
  double spheres_per_body = 3.0;   ///< m of Eq. 9 [-] (3 for a triplet)
  Eigen::Vector3d lower =
      Eigen::Vector3d::Zero();  ///< the box's lower corner: walls x, y, z = lower [m]
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();  ///< its upper corner [m]

  void validate() const {
    potential.validate();
    if (!(spheres_per_body > 0.0) || !std::isfinite(spheres_per_body))
      throw std::invalid_argument(
          "grains::WallCohesion: spheres_per_body must be finite and > 0, got " +
          message_number(spheres_per_body));
    if (!lower.allFinite() || !upper.allFinite() || !(upper.array() > lower.array()).all())
      throw std::invalid_argument(
          "grains::WallCohesion: the box needs finite corners with upper > lower on every axis");
  }
  /// Its parameters (compared on load), for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    potential.checkpoint(a);
    a.param("wall_cohesion_spheres_per_body", spheres_per_body);
    a.param("wall_cohesion_lower", lower);
    a.param("wall_cohesion_upper", upper);
  }

  void add_forces(BodyArrays& b) const { add_forces(b, 0, b.size()); }
  /// The force on bodies [first, last) alone.
  void add_forces(BodyArrays& b, std::size_t first, std::size_t last) const {
    if (!(potential.epsilon > 0.0)) return;
    const double m = spheres_per_body;
    double* f[3] = {b.fx.data(), b.fy.data(), b.fz.data()};
    const double* x[3] = {b.x.data(), b.y.data(), b.z.data()};
    for (std::size_t i = first; i < last; ++i)
      for (int k = 0; k < 3; ++k)
        f[k][i] += potential.force(2.0 * (x[k][i] - lower[k]), m) -
                   potential.force(2.0 * (upper[k] - x[k][i]), m);
  }

  /// V_9(2 h) / 2 of bodies [first, last) and each wall, one term per body and wall, into `sum`
  /// [J] (ExactFieldEnergy).
  void add_potential_energy(const BodyArrays& b, ExactSum& sum, std::size_t first,
                            std::size_t last) const {
    if (!(potential.epsilon > 0.0)) return;
    const double* x[3] = {b.x.data(), b.y.data(), b.z.data()};
    for (std::size_t i = first; i < last; ++i)
      for (int k = 0; k < 3; ++k) {
        sum.add(0.5 * potential.energy(2.0 * (x[k][i] - lower[k]), spheres_per_body));
        sum.add(0.5 * potential.energy(2.0 * (upper[k] - x[k][i]), spheres_per_body));
      }
  }
  /// Σ over bodies and walls of V_9(2 h) / 2, the exact sum rounded once [J].
  double potential_energy(const BodyArrays& b) const {
    ExactSum u;
    add_potential_energy(b, u, 0, b.size());
    return u.value();
  }
};

}  // namespace grains
