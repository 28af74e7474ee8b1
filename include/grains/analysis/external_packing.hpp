#pragma once
// Spheres from another code (a LAMMPS dump, a CSV) grouped into the SphereArrays and BodyArrays
// the analysis functors read (docs/analysis.md, "What each functor reads"): spheres by body id,
// and each body's centre of mass from one of two rules:
//  * a known rigid shape (exact): the union's centre of mass is an affine combination of the
//    sphere centres, sum_k w_k c_k with sum_k w_k = 1; the weights w are those of the shape's
//    own frame (the union of spheres is symmetric about their centres' affine hull, so the centre
//    lies in it) and a rigid motion keeps them. Spheres are matched to the shape by radius;
//    spheres of equal radius must carry equal weights (true for a symmetric shape such as the
//    Σ2v triplet), else the shape is refused.
//  * per-sphere masses: the mass-weighted mean of the sphere centres (for overlapping spheres
//    this counts the overlaps twice, as per-atom masses do; the shape rule is exact).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/core/message_number.hpp>
#include <grains/particle/mass_properties.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <grains/state/body_arrays.hpp>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains::analysis {

/// The centre-of-mass weights of a shape's spheres: the minimum-norm w with sum_k w_k = 1 and
/// sum_k w_k c'_k = 0 (c'_k = c_k - COM, from the exact mass properties of the union at unit
/// density). Lagrange: w_k = l0 (1 - c'_k . M^+ s), s = sum_k c'_k, M = sum_k c'_k c'_k^T, and
/// l0 = 1 / (N - s . M^+ s); M^+ drops eigenvalues below 1e-12 of the largest (a flat or straight
/// shape has no extent across).
inline std::vector<double> centre_weights(std::span<const PrimarySphere> shape) {
  if (shape.empty())
    throw std::invalid_argument("grains::analysis::centre_weights: the shape has no sphere");
  const MassProperties mp = mass_properties(shape, 1.0);
  double scale = 0.0;
  for (const auto& sp : shape)
    scale = std::max(scale, (sp.center - mp.center_of_mass).norm() + sp.radius);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (const auto& sp : shape) {
    const Eigen::Vector3d c = (sp.center - mp.center_of_mass) / scale;  // order one
    sum += c;
    M += c * c.transpose();
  }
  Eigen::Vector3d Ms = Eigen::Vector3d::Zero();  // M^+ s
  if (M.norm() > 0.0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
    const double top = eig.eigenvalues().maxCoeff();
    for (int k = 0; k < 3; ++k)
      if (eig.eigenvalues()[k] > 1e-12 * top)
        Ms +=
            eig.eigenvectors().col(k) * (eig.eigenvectors().col(k).dot(sum) / eig.eigenvalues()[k]);
  }
  const double l0 = 1.0 / (static_cast<double>(shape.size()) - sum.dot(Ms));
  std::vector<double> w;
  Eigen::Vector3d back = Eigen::Vector3d::Zero();
  for (const auto& sp : shape) {
    const Eigen::Vector3d c = (sp.center - mp.center_of_mass) / scale;
    w.push_back(l0 * (1.0 - c.dot(Ms)));
    back += w.back() * c;
  }
  if (!(back.norm() <= 1e-12) || !std::isfinite(l0))
    throw std::invalid_argument(
        "grains::analysis::centre_weights: the union's centre of mass is not an affine "
        "combination of the sphere centres (check the shape)");
  return w;
}

/// Spheres and bodies ready for the functors, and each body's id in the input.
struct ExternalPacking {
  SphereArrays spheres;  ///< x, y, z, radius [m], owner (bodies in ascending id)
  BodyArrays bodies;     ///< x, y, z: centres of mass [m]; mass [kg] when masses were given
  std::vector<long long> body_id;  ///< the input's id of body b
};

/// Groups spheres (x, y, z, r [m] and a body id each) into bodies. With a `shape` (its spheres in
/// its own frame), each body must have the shape's number of spheres with its radii (within 1e-9
/// relative) and gets the exact centre; else `mass` (one per sphere, > 0) gives the mass-weighted
/// centre. Throws std::invalid_argument naming the body and what is wrong.
inline ExternalPacking group_into_bodies(std::span<const double> x, std::span<const double> y,
                                         std::span<const double> z, std::span<const double> r,
                                         std::span<const long long> body,
                                         std::span<const double> mass,
                                         std::span<const PrimarySphere> shape) {
  constexpr const char* who = "grains::analysis::group_into_bodies";
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n || r.size() != n || body.size() != n ||
      (!mass.empty() && mass.size() != n))
    throw std::invalid_argument(std::string(who) + ": the per-sphere inputs differ in length");
  if (shape.empty() && mass.empty())
    throw std::invalid_argument(std::string(who) +
                                ": neither a shape nor per-sphere masses: the centres of mass "
                                "cannot be found; give the particle shape or dump the masses");
  for (std::size_t s = 0; s < n; ++s)
    if (!(std::isfinite(x[s]) && std::isfinite(y[s]) && std::isfinite(z[s]) &&
          std::isfinite(r[s]) && r[s] > 0.0) ||
        (!mass.empty() && !(std::isfinite(mass[s]) && mass[s] > 0.0)))
      throw std::invalid_argument(std::string(who) + ": sphere " + std::to_string(s) + " (body " +
                                  std::to_string(body[s]) +
                                  ") has a non-finite position or a radius or mass "
                                  "that is not positive");
  // Spheres ordered by body id, then input order (stable).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return body[a] < body[b]; });
  // Shape: weights per sphere, and the radii sorted with their weights for matching.
  std::vector<std::pair<double, double>> shape_rw;
  if (!shape.empty()) {
    const auto w = centre_weights(shape);
    for (std::size_t k = 0; k < shape.size(); ++k) shape_rw.emplace_back(shape[k].radius, w[k]);
    std::sort(shape_rw.begin(), shape_rw.end());
    for (std::size_t k = 1; k < shape_rw.size(); ++k)
      if (std::abs(shape_rw[k].first - shape_rw[k - 1].first) <= 1e-9 * shape_rw[k].first &&
          std::abs(shape_rw[k].second - shape_rw[k - 1].second) > 1e-9)
        throw std::invalid_argument(
            std::string(who) + ": the shape's spheres of radius " +
            message_number(shape_rw[k].first) +
            " m carry different centre weights, so "
            "they cannot be told apart by radius; give per-sphere masses instead");
  }
  ExternalPacking out;
  out.spheres.resize(n);
  std::size_t first = 0;
  std::vector<std::size_t> members;
  while (first < n) {
    std::size_t last = first;
    while (last < n && body[order[last]] == body[order[first]]) ++last;
    const auto b = static_cast<std::uint32_t>(out.body_id.size());
    out.body_id.push_back(body[order[first]]);
    members.assign(order.begin() + static_cast<std::ptrdiff_t>(first),
                   order.begin() + static_cast<std::ptrdiff_t>(last));
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    double m = 0.0;
    if (!shape.empty()) {
      if (members.size() != shape.size())
        throw std::invalid_argument(
            std::string(who) + ": body " + std::to_string(out.body_id.back()) + " has " +
            std::to_string(members.size()) + " spheres, the shape " + std::to_string(shape.size()));
      std::vector<std::size_t> by_radius = members;
      std::stable_sort(by_radius.begin(), by_radius.end(),
                       [&](std::size_t a, std::size_t q) { return r[a] < r[q]; });
      for (std::size_t k = 0; k < by_radius.size(); ++k) {
        const std::size_t s = by_radius[k];
        if (!(std::abs(r[s] - shape_rw[k].first) <= 1e-9 * shape_rw[k].first))
          throw std::invalid_argument(
              std::string(who) + ": body " + std::to_string(out.body_id.back()) +
              " has a sphere of radius " + message_number(r[s], 9) + " m where the shape has " +
              message_number(shape_rw[k].first, 9) +
              " m (sorted by radius); is it the shape of this packing, in these units?");
        c += shape_rw[k].second * Eigen::Vector3d(x[s], y[s], z[s]);
      }
    } else {
      for (const std::size_t s : members) {
        c += mass[s] * Eigen::Vector3d(x[s], y[s], z[s]);
        m += mass[s];
      }
      c /= m;
    }
    for (std::size_t k = first; k < last; ++k) {
      const std::size_t s = order[k];
      out.spheres.x[k] = x[s];
      out.spheres.y[k] = y[s];
      out.spheres.z[k] = z[s];
      out.spheres.radius[k] = r[s];
      out.spheres.owner[k] = b;
    }
    out.bodies.resize(b + 1);
    out.bodies.set_position(b, c);
    out.bodies.mass[b] = m;
    first = last;
  }
  return out;
}

}  // namespace grains::analysis
