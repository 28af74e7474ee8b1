#pragma once
// The packing example's structure measures (docs/analysis.md): φ and z in the virtual box, g(r)
// and G6 in the bulk, the lateral gaps to the side walls. Shared by triplet_packing and
// analyze_packing, so that a packing analysed afterwards gives the numbers the run gave; the flags
// that choose between the paper's possible definitions (add_measure_flags) are shared too.
#include <algorithm>
#include <filesystem>
#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/lateral_gap.hpp>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/analysis/radial_distribution.hpp>
#include <grains/analysis/region.hpp>
#include <grains/io/analysis_csv.hpp>
#include <grains/io/csv.hpp>
#include <grains/state/body_arrays.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../common/command_line.hpp"

namespace packing {

inline constexpr double effective_radius =
    3.15e-7;  ///< R_eff of Eq. 9, also G6's bond length / 2 [m]
inline constexpr double phi_wall_inset = 0.30e-6;    ///< virtual box of φ and z [m]
inline constexpr double bulk_inset = 1.0e-6;         ///< bulk region of g(r) and G6 [m]
inline constexpr double contact_offset = 0.15e-6;    ///< z's touching gap [m]
inline constexpr double g6_sphere_cutoff = 0.45e-6;  ///< ψ6 bonds between sphere centres [m]

inline constexpr double table_contact_offset =
    0.05e-6;                                         ///< the fixed alternative z_offset_0.05 [m]
inline constexpr double table_contact_ratio = 1.15;  ///< the fixed alternative z_ratio_1.15 [-]

/// Which φ is "the" φ of a summary (both are always measured).
enum class PhiDefinition {
  exact,         ///< solid volume in the virtual box / its volume
  whole_bodies,  ///< bodies whose centre of mass is in the box x their union volume / its volume
};

/// How φ and z are counted (docs/analysis.md); the defaults are the measures as they were before
/// the options existed: exact φ, offset 0.15 µm, walls no partners, partners anywhere.
struct MeasureOptions {
  PhiDefinition phi_definition = PhiDefinition::exact;  ///< which φ PhiZ::phi_selected is
  double contact_offset = packing::contact_offset;      ///< z: d < r_i + r_j + offset [m] (>= 0)
  std::optional<double> contact_ratio =
      std::nullopt;            ///< z: d < ratio (r_i + r_j) instead [-] (> 0)
  bool wall_partners = false;  ///< the container's walls count as partners (d_wall < r + offset)
  bool partners_in_box =
      false;  ///< only partners whose centre of mass lies in the virtual box count
};

/// φ (both definitions, and the virtual box they used), z (as chosen and under the two fixed
/// alternatives of the project's table) and the lateral gaps of a packing in the container `box`.
struct PhiZ {
  double phi = 0.0;                  ///< exact solid-volume φ [-]
  double z = 0.0;                    ///< z by the chosen rule [-] (NaN: no centre in the box)
  grains::analysis::AxisBox region;  ///< the virtual box [m]
  double phi_whole_bodies = 0.0;     ///< whole-bodies φ [-]
  double phi_selected =
      0.0;  ///< phi or phi_whole_bodies, as MeasureOptions::phi_definition says [-]
  double z_offset_0_05 = 0.0;  ///< z with offset 0.05 µm, walls and partners as chosen [-]
  double z_ratio_1_15 = 0.0;   ///< z with d < 1.15 (r_i + r_j), walls and partners as chosen [-]
  double box_top = 0.0;        ///< the virtual box's top height, region.hi.z() [m]
  grains::analysis::LateralGaps gaps;  ///< side walls to the nearest sphere surface [m]
};

/// z over every body in one pass: split(n, part) returns part(0, n) (phi_and_z's default).
struct WholeZ {
  template <class Part>
  grains::analysis::CoordinationResult operator()(std::size_t n, Part&& part) const {
    return part(0, n);
  }
};

/// z of `spheres` in `region` by `o`'s wall and partner choices, with the touching rule given;
/// split(n, part) adds up part(first, last), the result of the bodies [first, last)
/// (grains::analysis::mean_coordination_of), over consecutive ranges covering the n bodies.
template <class Split = WholeZ>
double coordination(const grains::SphereArrays& spheres, const grains::BodyArrays& bodies,
                    const grains::analysis::AxisBox& region, const grains::analysis::AxisBox& box,
                    const MeasureOptions& o, double offset, std::optional<double> ratio,
                    Split&& split = {}) {
  const grains::analysis::CoordinationOptions c{
      .contact_offset = offset,
      .contact_ratio = ratio,
      .walls = o.wall_partners ? std::optional<grains::analysis::AxisBox>(box) : std::nullopt,
      .partners_in_region = o.partners_in_box};
  return split(bodies.size(),
               [&](std::size_t first, std::size_t last) {
                 return grains::analysis::mean_coordination_of(spheres, bodies, region, c, first,
                                                               last);
               })
      .mean;
}

/// Everything of PhiZ in one call: one packing_fraction (both φ; its bodies' volumes through
/// `map`, grains::analysis::InOrder), three mean_coordination passes (each split by `split`,
/// WholeZ: one pass) and one pass for the gaps, O(N) (its cost: docs/analysis.md).
template <class Map = grains::analysis::InOrder, class Split = WholeZ>
PhiZ phi_and_z(const grains::SphereArrays& spheres, const grains::BodyArrays& bodies,
               const grains::analysis::AxisBox& box, const MeasureOptions& o = {}, Map&& map = {},
               Split&& split = {}) {
  const auto pf = grains::analysis::packing_fraction(
      spheres, bodies, box, {.wall_inset = phi_wall_inset}, std::forward<Map>(map));
  PhiZ r;
  r.phi = pf.phi;
  r.phi_whole_bodies = pf.phi_whole_bodies;
  r.phi_selected = o.phi_definition == PhiDefinition::whole_bodies ? r.phi_whole_bodies : r.phi;
  r.region = pf.region;
  r.box_top = pf.region.hi.z();
  r.z = coordination(spheres, bodies, pf.region, box, o, o.contact_offset, o.contact_ratio, split);
  r.z_offset_0_05 =
      coordination(spheres, bodies, pf.region, box, o, table_contact_offset, std::nullopt, split);
  r.z_ratio_1_15 =
      coordination(spheres, bodies, pf.region, box, o, 0.0, table_contact_ratio, split);
  r.gaps = grains::analysis::lateral_gaps(spheres, box);
  return r;
}

/// The command-line form of MeasureOptions: a member of a tool's options, registered by
/// add_measure_flags, turned into MeasureOptions by options().
struct MeasureFlags {
  std::string phi_definition = "exact";
  double contact_offset = packing::contact_offset;  ///< [m]
  std::optional<double> contact_ratio;              ///< [-]
  std::string wall_partners = "out";
  std::string partners = "anywhere";

  MeasureOptions options() const {
    return {.phi_definition = phi_definition == "whole-bodies" ? PhiDefinition::whole_bodies
                                                               : PhiDefinition::exact,
            .contact_offset = contact_offset,
            .contact_ratio = contact_ratio,
            .wall_partners = wall_partners == "in",
            .partners_in_box = partners == "in-box"};
  }
};

inline constexpr double max_contact_ratio = 2.0;  ///< --contact-ratio's upper bound [-]

/// Registers --phi-definition, --contact-offset, --contact-ratio (exclusive with it),
/// --wall-partners and --partners on `cli`, stored in `f` (which must outlive the parse).
inline void add_measure_flags(grains_tools::CommandLine& cli, MeasureFlags& f) {
  using namespace grains_tools;
  cli.text("--phi-definition", f.phi_definition,
           "which packing fraction is the phi of the summaries: exact (solid volume inside the "
           "virtual box; the "
           "default) or whole-bodies (bodies whose centre of mass is in the box x their volume). "
           "Both are written "
           "(phi, phi_whole_bodies) either way",
           "DEF")
      ->check(CLI::IsMember({"exact", "whole-bodies"}));
  auto* offset =
      cli.number("--contact-offset", f.contact_offset,
                 "z: two bodies touch when two of their spheres are closer than r_i + r_j + X [m] "
                 "(default 1.5e-7, the paper's; at most one largest sphere diameter)",
                 non_negative());
  auto* ratio = cli.number(
      "--contact-ratio", f.contact_ratio,
      "z: the relative rule instead, closer than R (r_i + r_j) [-] (1: overlapping pairs only)",
      in_range(1.0, max_contact_ratio, "in [1, 2]"));
  offset->excludes(ratio);
  cli.text("--wall-partners", f.wall_partners,
           "z: whether a wall a body's sphere reaches by the same rule counts as a partner: out "
           "(the default) or in",
           "WALLS")
      ->check(CLI::IsMember({"in", "out"}));
  cli.text("--partners", f.partners,
           "z: which partner bodies count: anywhere (the default) or in-box (only those whose "
           "centre of mass is in "
           "the virtual box too)",
           "WHERE")
      ->check(CLI::IsMember({"anywhere", "in-box"}));
}

/// The flags of add_measure_flags as config.toml entries (--contact-ratio only when given).
inline std::vector<std::pair<std::string, std::string>> measure_config(const MeasureFlags& f) {
  using namespace grains_tools;
  std::vector<std::pair<std::string, std::string>> e;
  e.emplace_back("phi-definition", toml_string(f.phi_definition));
  if (f.contact_ratio)
    e.emplace_back("contact-ratio", toml_number(*f.contact_ratio));
  else
    e.emplace_back("contact-offset", toml_number(f.contact_offset));
  e.emplace_back("wall-partners", toml_string(f.wall_partners));
  e.emplace_back("partners", toml_string(f.partners));
  return e;
}

/// Throws std::invalid_argument naming --contact-offset when it exceeds the largest sphere diameter
/// of `spheres` (a gap that reaches past the nearest neighbours, and a slow count).
inline void check_contact_offset(const MeasureFlags& f, const grains::SphereArrays& spheres) {
  if (f.contact_ratio || spheres.size() == 0) return;
  const double d = 2.0 * *std::max_element(spheres.radius.begin(), spheres.radius.end());
  if (f.contact_offset > d)
    throw std::invalid_argument("--contact-offset = " + grains_tools::num(f.contact_offset) +
                                " m is more than the largest sphere diameter, " +
                                grains_tools::num(d) + " m; give a gap in metres below it");
}

/// rdf.csv, g6.csv (body centres, bonds < 2 R_eff) and g6_spheres.csv (sphere centres, bonds <
/// 0.45 µm, the first minimum of g(r) after the b-b peak) over the bulk: 1 µm in from the walls
/// and from the top of φ's box (the mean top-layer height), or φ's box where the scene is too
/// small for that. Returns the note on the bulk for run.txt.
inline std::string write_structure(const std::filesystem::path& dir, const grains::SphereArrays& S,
                                   const grains::BodyArrays& B,
                                   const grains::analysis::AxisBox& box,
                                   const grains::analysis::AxisBox& phi_region) {
  grains::analysis::AxisBox bulk = box.shrunk(bulk_inset);
  bulk.hi.z() = std::min(bulk.hi.z(), phi_region.hi.z() - bulk_inset);
  bool bulk_ok = true;
  for (int a = 0; a < 3; ++a) bulk_ok = bulk_ok && bulk.lo[a] < bulk.hi[a];
  std::string note = "bulk region 1 µm in from the walls and the top layer";
  if (!bulk_ok) {
    bulk = phi_region;  // scene too small for the paper's bulk: φ's box (edge effects)
    note =
        "scene too small for the 1 µm bulk: g(r) and G6 use the 0.3 µm virtual box (edge "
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
    const auto order = grains::analysis::bond_order(
        x, y, z, {}, {.l = 6, .neighbor_cutoff = 2.0 * effective_radius});
    grains::io::write_bond_correlation(
        dir / "g6.csv", grains::analysis::bond_correlation(x, y, z, order, bulk, {}));
  }
  {
    const std::span x(S.x.data(), S.size()), y(S.y.data(), S.size()), z(S.z.data(), S.size());
    const auto order =
        grains::analysis::bond_order(S, {.l = 6, .neighbor_cutoff = g6_sphere_cutoff});
    grains::io::write_bond_correlation(
        dir / "g6_spheres.csv", grains::analysis::bond_correlation(x, y, z, order, bulk, {}));
  }
  return note;
}

}  // namespace packing
