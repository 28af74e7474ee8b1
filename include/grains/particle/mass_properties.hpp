#pragma once
// Mass properties (volume, mass, centre of mass, inertia tensor) of the UNION of overlapping
// spheres, overlap counted once. Derivations, error bounds and validation: docs/mass-properties.md.
//
// Exact method (MassMethod::exact_pairwise), used when no point lies inside three spheres:
//   vol(U) = sum_i vol(B_i) - sum_{i<j} vol(B_i ∩ B_j),
// and the same inclusion-exclusion for the first and second moments. Each lens B_i ∩ B_j is cut
// by the radical plane into two spherical caps. For a ball of radius r, a cap of height s on the
// +n side, written about the ball centre with t = (x - c).n and the cap's discs of radius
// rho^2(t) = r^2 - t^2 for t in [r - s, r], direct integration of discs (sigma = r - t) gives
//   V      = pi Int (r^2 - t^2) dt         = pi s^2 (r - s/3)
//   M1     = pi Int t (r^2 - t^2) dt       = pi (s (2r - s))^2 / 4                  (along n)
//   S_ax   = pi Int t^2 (r^2 - t^2) dt     = pi s^2 (r^3 - 5 r^2 s/3 + r s^2 - s^3/5)
//   S_tr   = pi/4 Int (r^2 - t^2)^2 dt     = pi s^3 (4 r^2/3 - r s + s^2/5) / 4
// (S_tr: a disc of radius rho has Int u^2 dA = pi rho^4 / 4 about a diameter), so that
//   Int (x-c)(x-c)^T dV = S_ax n n^T + S_tr (Id - n n^T).
// Caps with s > r are taken as ball minus the complementary cap (less cancellation). Heights of
// the two caps of a lens, centre distance D, written without cancellation:
//   s_i = (r_i + r_j - D)(r_j - r_i + D) / (2D),  s_j = (r_i + r_j - D)(r_i - r_j + D) / (2D).
// Spheres lying inside another sphere are dropped first (they add nothing to the union).
//
// Numerical method (MassMethod::numerical), used when three spheres share interior points:
// slices z = const. Each slice of the union is a union of discs whose area and first and second
// moments follow EXACTLY from Green's theorem on the uncovered circular arcs. The slice moments are
// piecewise analytic in z; the breakpoints (sphere poles, z-extremes of every pairwise
// intersection circle, z of every triple surface point) are found analytically, every piece is
// mapped by z = a + (b - a)(3u^2 - 2u^3), which turns the square-root behaviour at tangency events
// into analytic behaviour, and integrated by adaptive Gauss-Legendre (8 vs 16 nodes). The
// reported relative_error_bound is the propagated sum of |Q16 - Q8| over the pieces: an
// a-posteriori estimate, not a proof (checked against a reference over random clusters:
// docs/mass-properties.md).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <grains/particle/mass_record.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <iomanip>
#include <limits>
#include <numbers>
#include <queue>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains {

/// Options of mass_properties(); fill with designated initialisers.
struct MassPropertiesOptions {
  /// Target for MassProperties::relative_error_bound of the numerical method [-]. Finite and > 0;
  /// values below ~1e-13 sit under the rounding floor and end at `max_pieces`.
  double relative_tolerance = 1e-10;
  /// Cap on the adaptive z-pieces of the numerical method [-] (each costs 24 slices).
  std::size_t max_pieces = 4096;
  /// Use the numerical method even where the exact one applies (cross-validation).
  bool force_numerical = false;
};

namespace detail::mass {

inline std::string format_sphere(std::size_t i, const PrimarySphere& s) {
  std::ostringstream os;
  os << std::setprecision(9) << "sphere " << i << " (centre (" << s.center.x() << ", "
     << s.center.y() << ", " << s.center.z() << ") m, radius " << s.radius << " m)";
  return os.str();
}

/// Int 1, Int x, Int x x^T over a region, coordinates relative to a reference point.
struct VolumeMoments {
  double volume = 0.0;                               ///< [m^3]
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   ///< [m^4]
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  ///< [m^5]
};

/// Moments of a spherical cap about its ball centre (see the file header for the formulas).
struct CapMoments {
  double volume;      ///< [m^3]
  double first;       ///< Int t dV along the cap axis [m^4]
  double axial;       ///< Int t^2 dV [m^5]
  double transverse;  ///< Int u^2 dV, u one coordinate normal to the axis [m^5]
};

inline CapMoments ball_moments(double r) noexcept {
  constexpr double pi = std::numbers::pi;
  const double r2 = r * r;
  const double s = 4.0 * pi * r2 * r2 * r / 15.0;
  return {4.0 * pi * r2 * r / 3.0, 0.0, s, s};
}

/// Cap of height s in [0, 2r] on the +n side of a ball of radius r.
inline CapMoments cap_moments(double r, double s) noexcept {
  constexpr double pi = std::numbers::pi;
  s = std::clamp(s, 0.0, 2.0 * r);
  if (s > r) {
    const CapMoments c = cap_moments(r, 2.0 * r - s);
    const CapMoments b = ball_moments(r);
    // The complement lies on the -n side, so its first moment along +n is -c.first and the cap's
    // is 0 - (-c.first); M1 is symmetric under s -> 2r - s anyway.
    return {b.volume - c.volume, c.first, b.axial - c.axial, b.transverse - c.transverse};
  }
  const double s2 = s * s;
  const double q = s * (2.0 * r - s);
  return {pi * s2 * (r - s / 3.0), 0.25 * pi * q * q,
          pi * s2 * (r * r * r + s * (-5.0 / 3.0 * r * r + s * (r - 0.2 * s))),
          0.25 * pi * s2 * s * (4.0 / 3.0 * r * r + s * (-r + 0.2 * s))};
}

/// Adds sign * (moments of an axisymmetric piece about its ball centre p, axis n) to `acc`,
/// shifting them to the reference point: Int (x)(x)^T = S_c + p M1^T + M1 p^T + V p p^T.
inline void add_piece(VolumeMoments& acc, double sign, const Eigen::Vector3d& p,
                      const Eigen::Vector3d& n, const CapMoments& c) noexcept {
  const Eigen::Vector3d m1 = c.first * n;
  Eigen::Matrix3d s = (c.axial - c.transverse) * (n * n.transpose());
  s.diagonal().array() += c.transverse;
  s += p * m1.transpose() + m1 * p.transpose() + c.volume * (p * p.transpose());
  acc.volume += sign * c.volume;
  acc.first += sign * (m1 + c.volume * p);
  acc.second += sign * s;
}

/// Heights of the two caps of the lens of balls (r_i, r_j) at centre distance D, assuming
/// |r_i - r_j| < D < r_i + r_j.
inline std::pair<double, double> lens_cap_heights(double ri, double rj, double D) noexcept {
  const double overlap = ri + rj - D;
  return {overlap * (rj - ri + D) / (2.0 * D), overlap * (ri - rj + D) / (2.0 * D)};
}

/// Euclidean distance from p to the closed lens A ∩ B; requires |c_A - c_B| < r_A + r_B.
/// The lens is convex, so its nearest point is p itself, the radial projection of p onto one
/// sphere lying inside the other ball, or on the intersection circle; every candidate below is a
/// point of the lens, so the minimum over them is the distance.
inline double distance_to_lens(const Eigen::Vector3d& p, const PrimarySphere& a,
                               const PrimarySphere& b) noexcept {
  const Eigen::Vector3d pa = p - a.center;
  const Eigen::Vector3d pb = p - b.center;
  const double da = pa.norm();
  const double db = pb.norm();
  if (da <= a.radius && db <= b.radius) return 0.0;
  const Eigen::Vector3d ab = b.center - a.center;
  const double D = ab.norm();
  if (D <= std::abs(a.radius - b.radius)) {
    const PrimarySphere& small = a.radius <= b.radius ? a : b;
    return std::max(0.0, (p - small.center).norm() - small.radius);
  }
  double best = std::numeric_limits<double>::infinity();
  if (da > a.radius) {
    const Eigen::Vector3d q = a.center + (a.radius / da) * pa;
    if ((q - b.center).norm() <= b.radius) best = std::min(best, da - a.radius);
  }
  if (db > b.radius) {
    const Eigen::Vector3d q = b.center + (b.radius / db) * pb;
    if ((q - a.center).norm() <= a.radius) best = std::min(best, db - b.radius);
  }
  const Eigen::Vector3d n = ab / D;
  const double sa = lens_cap_heights(a.radius, b.radius, D).first;
  const double rho = std::sqrt(std::max(0.0, sa * (2.0 * a.radius - sa)));
  const Eigen::Vector3d w = p - (a.center + (a.radius - sa) * n);
  const double axial = w.dot(n);
  const double radial = (w - axial * n).norm();
  return std::min(best, std::hypot(axial, radial - rho));
}

/// True when the balls overlap with positive volume (tangency does not count).
inline bool overlap(const PrimarySphere& a, const PrimarySphere& b) noexcept {
  return (a.center - b.center).norm() < a.radius + b.radius;
}

/// True when some point lies in the interior of all three balls. A point of the closed lens
/// A ∩ B (which has interior) strictly inside C has interior neighbours in all three.
inline bool three_balls_share_interior(const PrimarySphere& a, const PrimarySphere& b,
                                       const PrimarySphere& c) noexcept {
  if (!overlap(a, b) || !overlap(a, c) || !overlap(b, c)) return false;
  return distance_to_lens(c.center, a, b) < c.radius;
}

inline void validate(std::span<const PrimarySphere> spheres, double density,
                     const MassPropertiesOptions& options) {
  const std::string where = "grains::mass_properties: ";
  if (spheres.empty())
    throw std::invalid_argument(where + "no spheres given; pass at least one PrimarySphere");
  if (!(std::isfinite(density) && density > 0.0))
    throw std::invalid_argument(where + "density " + format_value(density) +
                                " kg/m^3 is invalid; it must be finite and > 0");
  if (!(std::isfinite(options.relative_tolerance) && options.relative_tolerance > 0.0))
    throw std::invalid_argument(where + "options.relative_tolerance " +
                                format_value(options.relative_tolerance) +
                                " is invalid; it must be finite and > 0 (e.g. 1e-10)");
  if (options.max_pieces == 0)
    throw std::invalid_argument(where + "options.max_pieces is 0; it must be at least 1");
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const PrimarySphere& s = spheres[i];
    if (!(std::isfinite(s.radius) && s.radius > 0.0))
      throw std::invalid_argument(where + "sphere " + std::to_string(i) + " has radius " +
                                  format_value(s.radius) +
                                  " m; every radius must be finite and > 0");
    if (!s.center.allFinite())
      throw std::invalid_argument(where + format_sphere(i, s) +
                                  " has a non-finite centre; give finite coordinates in metres");
  }
  // One rigid body: the overlap graph (touching counts, with a few ulps of slack so that tangent
  // spheres survive a rotation of the input) must be connected.
  constexpr double slack = 1.0 + 8.0 * std::numeric_limits<double>::epsilon();
  std::vector<char> reached(spheres.size(), 0);
  std::vector<std::size_t> stack{0};
  reached[0] = 1;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::size_t j = 0; j < spheres.size(); ++j) {
      if (reached[j]) continue;
      const double D = (spheres[i].center - spheres[j].center).norm();
      if (D <= (spheres[i].radius + spheres[j].radius) * slack) {
        reached[j] = 1;
        stack.push_back(j);
      }
    }
  }
  for (std::size_t j = 0; j < spheres.size(); ++j) {
    if (!reached[j])
      throw std::invalid_argument(
          where + format_sphere(j, spheres[j]) +
          " is detached: it neither overlaps nor touches the body formed by sphere 0 and the "
          "spheres connected to it. A rigid particle must be one connected body; move it into "
          "contact or make it a separate particle");
  }
}

/// Indices of the spheres not contained in another sphere (of identical spheres, the first).
inline std::vector<std::size_t> uncontained(std::span<const PrimarySphere> spheres) {
  std::vector<std::size_t> kept;
  kept.reserve(spheres.size());
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    bool inside = false;
    for (std::size_t j = 0; j < spheres.size() && !inside; ++j) {
      if (j == i) continue;
      const double D = (spheres[i].center - spheres[j].center).norm();
      const double ri = spheres[i].radius;
      const double rj = spheres[j].radius;
      inside = D + ri <= rj && (ri < rj || D > 0.0 || j < i);
    }
    if (!inside) kept.push_back(i);
  }
  return kept;
}

inline VolumeMoments exact_pairwise(std::span<const PrimarySphere> spheres,
                                    std::span<const std::size_t> kept,
                                    const Eigen::Vector3d& ref) noexcept {
  VolumeMoments acc;
  const Eigen::Vector3d any_axis = Eigen::Vector3d::UnitX();
  for (const std::size_t i : kept)
    add_piece(acc, 1.0, spheres[i].center - ref, any_axis, ball_moments(spheres[i].radius));
  for (std::size_t a = 0; a < kept.size(); ++a) {
    for (std::size_t b = a + 1; b < kept.size(); ++b) {
      const PrimarySphere& si = spheres[kept[a]];
      const PrimarySphere& sj = spheres[kept[b]];
      const Eigen::Vector3d ij = sj.center - si.center;
      const double D = ij.norm();
      if (D >= si.radius + sj.radius) continue;
      if (D <= std::abs(si.radius - sj.radius)) {
        const PrimarySphere& small = si.radius <= sj.radius ? si : sj;
        add_piece(acc, -1.0, small.center - ref, any_axis, ball_moments(small.radius));
        continue;
      }
      const Eigen::Vector3d n = ij / D;
      const auto [hi, hj] = lens_cap_heights(si.radius, sj.radius, D);
      add_piece(acc, -1.0, si.center - ref, n, cap_moments(si.radius, hi));
      add_piece(acc, -1.0, sj.center - ref, -n, cap_moments(sj.radius, hj));
    }
  }
  return acc;
}

/// Nodes and weights of n-point Gauss-Legendre on [-1, 1] (Newton on the three-term recurrence).
template <int N>
struct GaussLegendre {
  std::array<double, N> x{};
  std::array<double, N> w{};
  GaussLegendre() noexcept {
    for (int i = 0; i < N; ++i) {
      double z = std::cos(std::numbers::pi * (i + 0.75) / (N + 0.5));
      double dp = 1.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0;
        double p1 = z;
        for (int k = 2; k <= N; ++k) {
          const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = N * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) <= 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};

template <int N>
inline const GaussLegendre<N>& gauss_legendre() noexcept {
  static const GaussLegendre<N> rule;
  return rule;
}

/// Slice moments: [A, Mx, My, Mz, Sxx, Syy, Szz, Sxy, Sxz, Syz] per unit dz.
using SliceVector = std::array<double, 10>;

/// Exact moments of slices z = const of a union of balls (coordinates relative to a reference).
class UnionSlicer {
 public:
  struct Ball {
    double x, y, z, r;  ///< [m]
  };

  explicit UnionSlicer(std::vector<Ball> balls) : balls_(std::move(balls)) {
    discs_.reserve(balls_.size());
    covered_.reserve(4 * balls_.size());
  }

  const std::vector<Ball>& balls() const noexcept { return balls_; }

  SliceVector slice(double z) {
    discs_.clear();
    for (const Ball& b : balls_) {
      const double dz = z - b.z;
      if (std::abs(dz) < b.r) discs_.push_back({b.x, b.y, std::sqrt((b.r - dz) * (b.r + dz))});
    }
    Sums s;
    for (std::size_t k = 0; k < discs_.size(); ++k) add_disc_boundary(k, s);
    return {s.a, s.mx, s.my, z * s.a, s.sxx, s.syy, z * z * s.a, s.sxy, z * s.mx, z * s.my};
  }

 private:
  struct Disc {
    double x, y, rho;
  };
  struct Sums {
    double a = 0, mx = 0, my = 0, sxx = 0, sxy = 0, syy = 0;
  };

  // Green's theorem on the arcs of circle k not covered by other discs, counter-clockwise:
  //   A = ∮ x dy, Mx = ∮ x^2/2 dy, My = -∮ y^2/2 dx, Sxx = ∮ x^3/3 dy, Syy = -∮ y^3/3 dx,
  //   Sxy = ∮ x^2 y/2 dy, with x = X + rho cos(phi), y = Y + rho sin(phi).
  void add_disc_boundary(std::size_t k, Sums& s) {
    const Disc& d = discs_[k];
    covered_.clear();
    for (std::size_t j = 0; j < discs_.size(); ++j) {
      if (j == k) continue;
      const Disc& o = discs_[j];
      const double ex = o.x - d.x;
      const double ey = o.y - d.y;
      const double e = std::hypot(ex, ey);
      if (e >= d.rho + o.rho) continue;
      if (e + d.rho <= o.rho && (d.rho < o.rho || e > 0.0 || j < k)) return;  // k covered
      if (e + o.rho <= d.rho) continue;
      const double alpha = std::atan2(ey, ex);
      const double cb = (d.rho * d.rho + e * e - o.rho * o.rho) / (2.0 * d.rho * e);
      const double beta = std::acos(std::clamp(cb, -1.0, 1.0));
      double lo = alpha - beta;
      if (lo < 0.0) lo += two_pi;
      const double hi = lo + 2.0 * beta;
      if (hi > two_pi) {
        covered_.push_back({lo, two_pi});
        covered_.push_back({0.0, hi - two_pi});
      } else {
        covered_.push_back({lo, hi});
      }
    }
    if (covered_.empty()) {
      constexpr double pi = std::numbers::pi;
      const double r2 = d.rho * d.rho;
      const double a = pi * r2;
      s.a += a;
      s.mx += a * d.x;
      s.my += a * d.y;
      s.sxx += a * (d.x * d.x + 0.25 * r2);
      s.syy += a * (d.y * d.y + 0.25 * r2);
      s.sxy += a * d.x * d.y;
      return;
    }
    std::sort(covered_.begin(), covered_.end());
    double from = 0.0;
    for (const auto& [lo, hi] : covered_) {
      if (lo > from) add_arc(d, from, lo, s);
      from = std::max(from, hi);
    }
    if (from < two_pi) add_arc(d, from, two_pi, s);
  }

  static void add_arc(const Disc& d, double p1, double p2, Sums& s) noexcept {
    // T_mn = Int cos^m sin^n dphi over [p1, p2], from antiderivatives.
    struct Prim {
      double t10, t01, t20, t11, t02, t30, t21, t03, t40, t31, t04;
    };
    const auto prim = [](double p) noexcept {
      const double c = std::cos(p);
      const double sn = std::sin(p);
      const double sc = sn * c;
      const double c2 = c * c;
      const double s2 = sn * sn;
      const double q = sc * (c2 - s2) / 8.0;
      return Prim{sn,
                  -c,
                  0.5 * p + 0.5 * sc,
                  0.5 * s2,
                  0.5 * p - 0.5 * sc,
                  sn - sn * s2 / 3.0,
                  -c * c2 / 3.0,
                  -c + c * c2 / 3.0,
                  0.375 * p + 0.5 * sc + q,
                  -0.25 * c2 * c2,
                  0.375 * p - 0.5 * sc + q};
    };
    const Prim a = prim(p1);
    const Prim b = prim(p2);
    const double t10 = b.t10 - a.t10, t01 = b.t01 - a.t01, t20 = b.t20 - a.t20;
    const double t11 = b.t11 - a.t11, t02 = b.t02 - a.t02, t30 = b.t30 - a.t30;
    const double t21 = b.t21 - a.t21, t03 = b.t03 - a.t03, t40 = b.t40 - a.t40;
    const double t31 = b.t31 - a.t31, t04 = b.t04 - a.t04;
    const double X = d.x, Y = d.y, r = d.rho;
    s.a += r * (X * t10 + r * t20);
    s.mx += 0.5 * r * (X * X * t10 + 2.0 * X * r * t20 + r * r * t30);
    s.my += 0.5 * r * (Y * Y * t01 + 2.0 * Y * r * t02 + r * r * t03);
    s.sxx += r *
             (X * X * X * t10 + 3.0 * X * X * r * t20 + 3.0 * X * r * r * t30 + r * r * r * t40) /
             3.0;
    s.syy += r *
             (Y * Y * Y * t01 + 3.0 * Y * Y * r * t02 + 3.0 * Y * r * r * t03 + r * r * r * t04) /
             3.0;
    s.sxy += 0.5 * r *
             (X * X * Y * t10 + X * X * r * t11 + 2.0 * X * Y * r * t20 + 2.0 * X * r * r * t21 +
              Y * r * r * t30 + r * r * r * t31);
  }

  static constexpr double two_pi = 2.0 * std::numbers::pi;
  std::vector<Ball> balls_;
  std::vector<Disc> discs_;
  std::vector<std::pair<double, double>> covered_;
};

/// z of every point where the slice moments may fail to be analytic: poles, z-extremes of the
/// pairwise intersection circles, z of the (up to two) common surface points of each triple.
inline std::vector<double> slice_breakpoints(const std::vector<UnionSlicer::Ball>& balls) {
  std::vector<double> z;
  const std::size_t n = balls.size();
  z.reserve(2 * n + n * n + n * n * n / 3);
  const auto centre = [&](std::size_t i) {
    return Eigen::Vector3d(balls[i].x, balls[i].y, balls[i].z);
  };
  for (const auto& b : balls) {
    z.push_back(b.z - b.r);
    z.push_back(b.z + b.r);
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector3d e = centre(j) - centre(i);
      const double D = e.norm();
      const double ri = balls[i].r, rj = balls[j].r;
      if (D >= ri + rj || D <= std::abs(ri - rj)) continue;
      const double si = lens_cap_heights(ri, rj, D).first;
      const double rho = std::sqrt(std::max(0.0, si * (2.0 * ri - si)));
      const double mz = balls[i].z + (ri - si) * e.z() / D;
      const double tilt = std::hypot(e.x(), e.y()) / D;
      z.push_back(mz - rho * tilt);
      z.push_back(mz + rho * tilt);
      for (std::size_t k = j + 1; k < n; ++k) {
        // Relative to centre i: e_j.y = beta_j, e_k.y = beta_k, |y| = r_i.
        const Eigen::Vector3d ek = centre(k) - centre(i);
        const double rk = balls[k].r;
        const double bj = 0.5 * (e.squaredNorm() + ri * ri - rj * rj);
        const double bk = 0.5 * (ek.squaredNorm() + ri * ri - rk * rk);
        const Eigen::Vector3d w = e.cross(ek);
        const double w2 = w.squaredNorm();
        if (!(w2 > 0.0)) continue;
        const Eigen::Vector3d y0 = (bj * ek.cross(w) + bk * w.cross(e)) / w2;
        const double t2 = ri * ri - y0.squaredNorm();
        if (t2 < 0.0) continue;
        const double t = std::sqrt(t2) * w.z() / std::sqrt(w2);
        z.push_back(balls[i].z + y0.z() - t);
        z.push_back(balls[i].z + y0.z() + t);
      }
    }
  }
  return z;
}

/// Integrated moments of the union and their a-posteriori error estimates.
struct NumericalResult {
  VolumeMoments moments;
  double bound = 0.0;  ///< relative_error_bound as defined in MassProperties
};

/// Relative error bound of MassProperties from absolute errors of the raw moments (first order
/// propagation through COM = M1/V, J = S - V g g^T, I = tr(J) Id - J; see docs).
inline double propagate_bound(const VolumeMoments& m, double e_v, double e_m1, double e_s,
                              const std::vector<UnionSlicer::Ball>& balls) noexcept {
  const double V = m.volume;
  const Eigen::Vector3d g = m.first / V;
  const double gn = g.norm();
  double L = 0.0;
  for (const auto& b : balls) L = std::max(L, (Eigen::Vector3d(b.x, b.y, b.z) - g).norm() + b.r);
  const double e_g = (std::sqrt(3.0) * e_m1 + gn * e_v) / V;
  const double e_j = e_s + e_v * gn * gn + 2.0 * V * gn * e_g;
  const Eigen::Matrix3d J = m.second - V * (g * g.transpose());
  const double trace = J.trace();
  const double i_max = std::max({trace - J(0, 0), trace - J(1, 1), trace - J(2, 2)});
  constexpr double rounding = 256.0 * std::numeric_limits<double>::epsilon();
  return std::max({e_v / V, e_g / L, 4.0 * e_j / i_max}) + rounding;
}

inline NumericalResult numerical(std::vector<UnionSlicer::Ball> balls,
                                 const MassPropertiesOptions& options) {
  UnionSlicer slicer(std::move(balls));
  const auto& bs = slicer.balls();
  double zmin = std::numeric_limits<double>::infinity();
  double zmax = -zmin;
  double scale = 0.0;
  for (const auto& b : bs) {
    zmin = std::min(zmin, b.z - b.r);
    zmax = std::max(zmax, b.z + b.r);
    scale = std::max(scale, std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z) + b.r);
  }
  std::vector<double> z = slice_breakpoints(bs);
  for (double& v : z) v = std::clamp(v, zmin, zmax);
  std::sort(z.begin(), z.end());
  z.erase(std::unique(z.begin(), z.end()), z.end());

  struct Piece {
    double a, b, u0, u1;  // z = a + (b - a) (3u^2 - 2u^3), u in [u0, u1]
    SliceVector q, err;
    double score;
  };
  const auto integrate = [&](Piece& p) {
    SliceVector q8{}, q16{};
    const auto rule = [&](const auto& gl, SliceVector& q) {
      const double half = 0.5 * (p.u1 - p.u0);
      const double mid = 0.5 * (p.u1 + p.u0);
      for (std::size_t i = 0; i < gl.x.size(); ++i) {
        const double u = mid + half * gl.x[i];
        const double zz = p.a + (p.b - p.a) * u * u * (3.0 - 2.0 * u);
        const double w = gl.w[i] * half * (p.b - p.a) * 6.0 * u * (1.0 - u);
        const SliceVector v = slicer.slice(zz);
        for (std::size_t c = 0; c < q.size(); ++c) q[c] += w * v[c];
      }
    };
    rule(gauss_legendre<8>(), q8);
    rule(gauss_legendre<16>(), q16);
    p.q = q16;
    for (std::size_t c = 0; c < q16.size(); ++c) p.err[c] = std::abs(q16[c] - q8[c]);
  };

  std::vector<Piece> pieces;
  pieces.reserve(std::min<std::size_t>(options.max_pieces, 4 * z.size() + 64));
  for (std::size_t i = 0; i + 1 < z.size(); ++i) {
    if (!(z[i + 1] > z[i])) continue;
    Piece p{z[i], z[i + 1], 0.0, 1.0, {}, {}, 0.0};
    integrate(p);
    pieces.push_back(p);
  }
  double v0 = 0.0;
  for (const Piece& p : pieces) v0 += p.q[0];
  const auto score = [&](const Piece& p) {
    const double em = std::max({p.err[1], p.err[2], p.err[3]});
    const double es = *std::max_element(p.err.begin() + 4, p.err.end());
    return std::max({p.err[0] / v0, em / (v0 * scale), es / (v0 * scale * scale)});
  };
  const auto summarise = [&]() {
    NumericalResult r;
    SliceVector e{};
    SliceVector q{};
    for (const Piece& p : pieces)
      for (std::size_t c = 0; c < q.size(); ++c) {
        q[c] += p.q[c];
        e[c] += p.err[c];
      }
    r.moments.volume = q[0];
    r.moments.first = {q[1], q[2], q[3]};
    r.moments.second << q[4], q[7], q[8], q[7], q[5], q[9], q[8], q[9], q[6];
    const double e_m1 = std::max({e[1], e[2], e[3]});
    const double e_s = *std::max_element(e.begin() + 4, e.end());
    r.bound = propagate_bound(r.moments, e[0], e_m1, e_s, bs);
    return r;
  };
  const auto worse = [&](std::size_t i, std::size_t j) {
    return pieces[i].score < pieces[j].score;
  };
  std::priority_queue<std::size_t, std::vector<std::size_t>, decltype(worse)> queue(worse);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    pieces[i].score = score(pieces[i]);
    queue.push(i);
  }
  NumericalResult result = summarise();
  while (result.bound > options.relative_tolerance && pieces.size() < options.max_pieces) {
    // Bisect the worst pieces, a batch at a time so the O(P) summary stays cheap.
    const std::size_t batch = std::max<std::size_t>(1, pieces.size() / 8);
    for (std::size_t k = 0; k < batch && !queue.empty() && pieces.size() < options.max_pieces;
         ++k) {
      const std::size_t i = queue.top();
      queue.pop();
      Piece right = pieces[i];
      const double um = 0.5 * (pieces[i].u0 + pieces[i].u1);
      pieces[i].u1 = um;
      right.u0 = um;
      integrate(pieces[i]);
      integrate(right);
      pieces[i].score = score(pieces[i]);
      right.score = score(right);
      pieces.push_back(right);
      queue.push(i);
      queue.push(pieces.size() - 1);
    }
    result = summarise();
  }
  return result;
}

}  // namespace detail::mass

/// Mass properties of the union of `spheres` (overlap counted once) at uniform `density`
/// [kg/m^3]. Exact (MassMethod::exact_pairwise) when no point lies inside three spheres,
/// numerical with relative_error_bound <= options.relative_tolerance otherwise.
/// Throws std::invalid_argument for an empty set, a radius or centre that is not finite or a
/// radius <= 0, a density that is not finite and > 0, or spheres that do not form one connected
/// body (the message names the sphere and the value).
inline MassProperties mass_properties(std::span<const PrimarySphere> spheres, double density,
                                      MassPropertiesOptions options = {}) {
  namespace dm = detail::mass;
  dm::validate(spheres, density, options);
  const std::vector<std::size_t> kept = dm::uncontained(spheres);

  // Work relative to the r^3-weighted mean of the centres: it lies inside the body, so no
  // moment is shifted across a distance larger than the body.
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (const std::size_t i : kept) {
    const double r = spheres[i].radius;
    ref += (r * r * r) * spheres[i].center;
    weight += r * r * r;
  }
  ref /= weight;

  bool pairwise = !options.force_numerical;
  for (std::size_t a = 0; a < kept.size() && pairwise; ++a)
    for (std::size_t b = a + 1; b < kept.size() && pairwise; ++b)
      for (std::size_t c = b + 1; c < kept.size() && pairwise; ++c)
        pairwise =
            !dm::three_balls_share_interior(spheres[kept[a]], spheres[kept[b]], spheres[kept[c]]);

  MassProperties out;
  dm::VolumeMoments m;
  if (pairwise) {
    m = dm::exact_pairwise(spheres, kept, ref);
    out.method = MassMethod::exact_pairwise;
    out.relative_error_bound = 0.0;
  } else {
    std::vector<dm::UnionSlicer::Ball> balls;
    balls.reserve(kept.size());
    for (const std::size_t i : kept) {
      const Eigen::Vector3d p = spheres[i].center - ref;
      balls.push_back({p.x(), p.y(), p.z(), spheres[i].radius});
    }
    const dm::NumericalResult r = dm::numerical(std::move(balls), options);
    m = r.moments;
    out.method = MassMethod::numerical;
    out.relative_error_bound = r.bound;
  }
  const Eigen::Vector3d g = m.first / m.volume;
  Eigen::Matrix3d J = m.second - m.volume * (g * g.transpose());
  J = 0.5 * (J + J.transpose()).eval();
  out.volume = m.volume;
  out.mass = density * m.volume;
  out.center_of_mass = ref + g;
  out.inertia = -density * J;
  out.inertia.diagonal().array() += density * J.trace();
  return out;
}

}  // namespace grains
