// The benchmarks' settled beds kept in a file: one layout of bodies (positions, velocities,
// orientations) and its box, read and written by bench_step (GRAINS_BENCH_BED) and read by
// bench_mpi, so that both time the same bed under the same law; larger beds are copies of one
// side by side.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <grains/contact/hertz_mindlin.hpp>
#include <string>
#include <vector>

namespace grains::bench {

/// Triplets in the bed that is settled once and kept in the file.
inline constexpr std::size_t bed_triplets = 3000;
/// The gravity the beds are packed and timed under [m/s^2]: it packs the bed in ~3e4 steps (the
/// per-step cost does not depend on g).
inline constexpr double bed_gravity = 2e5;
/// The impact speed the beds' steps are checked for [m/s].
inline constexpr double bed_impact_speed = 2.0;
/// The beds' law: the paper's material, e = 0.5. Packed under the strong gravity, impacts up to
/// bed_impact_speed reach overlap 0.2 R*, past Hertz's small-strain default, accepted explicitly.
inline const grains::HertzMindlin bed_law{.young_modulus = 1e8,
                                          .poisson_ratio = 0.3,
                                          .friction = 0.3,
                                          .restitution = 0.5,
                                          .max_overlap_ratio = 0.25};

/// Bodies' positions [m], velocities [m/s] and orientations, in the box [0, box] [m].
struct Layout {
  std::vector<Eigen::Vector3d> x, v;
  std::vector<Eigen::Quaterniond> q;
  Eigen::Vector3d box;
};

/// Layout L read from `file` where it holds n bodies (else false, L unusable). The file: the
/// count (uint64), the box, then per body x, v and q's coefficients (x, y, z, w), as doubles.
inline bool load_layout(const std::string& file, std::size_t n, Layout& L) {
  std::ifstream in(file, std::ios::binary);
  std::uint64_t stored = 0;
  if (!in.read(reinterpret_cast<char*>(&stored), sizeof stored) || stored != n) return false;
  L.x.resize(n);
  L.v.resize(n);
  L.q.resize(n);
  in.read(reinterpret_cast<char*>(L.box.data()), 3 * sizeof(double));
  for (std::size_t i = 0; i < n; ++i) {
    in.read(reinterpret_cast<char*>(L.x[i].data()), 3 * sizeof(double));
    in.read(reinterpret_cast<char*>(L.v[i].data()), 3 * sizeof(double));
    in.read(reinterpret_cast<char*>(L.q[i].coeffs().data()), 4 * sizeof(double));
  }
  return static_cast<bool>(in);
}

/// L written to `file` as load_layout reads it.
inline void save_layout(const std::string& file, const Layout& L) {
  std::ofstream out(file, std::ios::binary);
  const std::uint64_t n = L.x.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(reinterpret_cast<const char*>(L.box.data()), 3 * sizeof(double));
  for (std::size_t i = 0; i < n; ++i) {
    out.write(reinterpret_cast<const char*>(L.x[i].data()), 3 * sizeof(double));
    out.write(reinterpret_cast<const char*>(L.v[i].data()), 3 * sizeof(double));
    out.write(reinterpret_cast<const char*>(L.q[i].coeffs().data()), 4 * sizeof(double));
  }
}

/// `copies` copies of the bed `tile` side by side in x and y, tx by ty with tx the largest
/// divisor of `copies` not above its square root (the walls between copies removed: every
/// sphere of a settled bed is at least its radius from them, so copies do not overlap).
inline Layout side_by_side(const Layout& tile, std::size_t copies) {
  std::size_t tx = 1;
  while ((tx + 1) * (tx + 1) <= copies) ++tx;
  while (copies % tx != 0) --tx;
  const std::size_t ty = copies / tx, n = tile.x.size();
  Layout L;
  L.box = Eigen::Vector3d(tile.box.x() * static_cast<double>(tx),
                          tile.box.y() * static_cast<double>(ty), tile.box.z());
  for (std::size_t a = 0; a < tx; ++a)
    for (std::size_t b = 0; b < ty; ++b)
      for (std::size_t i = 0; i < n; ++i) {
        L.x.push_back(tile.x[i] + Eigen::Vector3d(tile.box.x() * static_cast<double>(a),
                                                  tile.box.y() * static_cast<double>(b), 0));
        L.q.push_back(tile.q[i]);
        L.v.push_back(tile.v[i]);
      }
  return L;
}

}  // namespace grains::bench
