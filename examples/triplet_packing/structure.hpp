#pragma once
// The packing example's structure measures (docs/analysis.md): φ and z in the virtual box, g(r)
// and G6 in the bulk. Shared by triplet_packing and analyze_packing, so that a packing analysed
// afterwards gives the numbers the run gave.
#include <algorithm>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>

#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/analysis/radial_distribution.hpp>
#include <grains/analysis/region.hpp>
#include <grains/io/analysis_csv.hpp>
#include <grains/io/csv.hpp>
#include <grains/state/body_arrays.hpp>

namespace packing {

inline constexpr double effective_radius = 3.15e-7;  ///< R_eff of Eq. 9, also G6's bond length / 2 [m]
inline constexpr double phi_wall_inset = 0.30e-6;    ///< virtual box of φ and z [m]
inline constexpr double bulk_inset = 1.0e-6;         ///< bulk region of g(r) and G6 [m]
inline constexpr double contact_offset = 0.15e-6;    ///< z's touching gap [m]
inline constexpr double g6_sphere_cutoff = 0.45e-6;  ///< ψ6 bonds between sphere centres [m]

/// φ (and the virtual box it used) and z of a packing in the container `box`.
struct PhiZ {
  double phi = 0.0;                  ///< [-]
  double z = 0.0;                    ///< [-]
  grains::analysis::AxisBox region;  ///< the virtual box [m]
};
inline PhiZ phi_and_z(const grains::SphereArrays& spheres, const grains::BodyArrays& bodies,
                      const grains::analysis::AxisBox& box) {
  const auto pf = grains::analysis::packing_fraction(spheres, bodies, box, {.wall_inset = phi_wall_inset});
  return {pf.phi,
          grains::analysis::mean_coordination(spheres, bodies, pf.region, {.contact_offset = contact_offset}).mean,
          pf.region};
}

/// rdf.csv, g6.csv (body centres, bonds < 2 R_eff) and g6_spheres.csv (sphere centres, bonds <
/// 0.45 µm, the first minimum of g(r) after the b-b peak) over the bulk: 1 µm in from the walls
/// and from the top of φ's box (the mean top-layer height), or φ's box where the scene is too
/// small for that. Returns the note on the bulk for run.txt.
inline std::string write_structure(const std::filesystem::path& dir, const grains::SphereArrays& S,
                                   const grains::BodyArrays& B, const grains::analysis::AxisBox& box,
                                   const grains::analysis::AxisBox& phi_region) {
  grains::analysis::AxisBox bulk = box.shrunk(bulk_inset);
  bulk.hi.z() = std::min(bulk.hi.z(), phi_region.hi.z() - bulk_inset);
  bool bulk_ok = true;
  for (int a = 0; a < 3; ++a) bulk_ok = bulk_ok && bulk.lo[a] < bulk.hi[a];
  std::string note = "bulk region 1 µm in from the walls and the top layer";
  if (!bulk_ok) {
    bulk = phi_region;  // scene too small for the paper's bulk: φ's box (edge effects)
    note = "scene too small for the 1 µm bulk: g(r) and G6 use the 0.3 µm virtual box (edge "
           "effects lower g at large r)";
  }
  const std::size_t nb = B.size();
  try {
    grains::io::write_rdf(dir / "rdf.csv", grains::analysis::radial_distribution(S, bulk, {}));
  } catch (const std::invalid_argument& e) {
    grains::io::write_columns(dir / "rdf.csv", {"r", "g", "pairs"}, {{}, {}, {}});
    note += std::string("; g(r) skipped: ") + e.what();
  }
  {
    const std::span x(B.x.data(), nb), y(B.y.data(), nb), z(B.z.data(), nb);
    const auto order =
        grains::analysis::bond_order(x, y, z, {}, {.l = 6, .neighbor_cutoff = 2.0 * effective_radius});
    grains::io::write_bond_correlation(dir / "g6.csv", grains::analysis::bond_correlation(x, y, z, order, bulk, {}));
  }
  {
    const std::span x(S.x.data(), S.size()), y(S.y.data(), S.size()), z(S.z.data(), S.size());
    const auto order = grains::analysis::bond_order(S, {.l = 6, .neighbor_cutoff = g6_sphere_cutoff});
    grains::io::write_bond_correlation(dir / "g6_spheres.csv",
                                       grains::analysis::bond_correlation(x, y, z, order, bulk, {}));
  }
  return note;
}

}  // namespace packing
