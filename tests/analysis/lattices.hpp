#pragma once
// Test geometries with known answers.
#include <Eigen/Core>
#include <cstdint>
#include <grains/state/body_arrays.hpp>
#include <vector>

namespace grains_test {

/// Sites of an n x n x n block of FCC cubic cells, lattice constant A [m], from the origin.
inline std::vector<Eigen::Vector3d> fcc_sites(int n, double A) {
  const Eigen::Vector3d basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) p.push_back(A * (Eigen::Vector3d(i, j, k) + b));
  return p;
}

/// One single-sphere body of radius r at every point (mass 1 kg, for completeness).
inline void single_sphere_bodies(const std::vector<Eigen::Vector3d>& p, double r,
                                 grains::SphereArrays& s, grains::BodyArrays& b) {
  s.resize(p.size());
  b.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    s.x[i] = p[i].x();
    s.y[i] = p[i].y();
    s.z[i] = p[i].z();
    s.radius[i] = r;
    s.owner[i] = static_cast<std::uint32_t>(i);
    b.set_position(i, p[i]);
    b.mass[i] = 1.0;
  }
}

}  // namespace grains_test
