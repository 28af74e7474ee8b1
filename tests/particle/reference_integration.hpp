#pragma once
// Independent reference integration of the union of balls for the particle tests. It shares no
// formula with grains::mass_properties: no caps, no lenses, no Green's theorem. Instead
//   y: each ball's chord [cy - h, cy + h] on the line (x, ., z); the union of chords is formed
//      by sorting, and Int 1, y, y^2 dy over it are exact;
//   x: Gauss-Legendre (Golub-Welsch nodes), adaptive bisection, on pieces between silhouette
//      edges and crossings of the slice circles (where the chord union is analytic);
//   z: the same adaptive rule on pieces between poles, the z-extremes of the pairwise
//      intersection circles and the common surface points of sphere triples (kinks that a
//      bisection error estimate can miss: it once hid a 1e-11 error behind a 2e-15 estimate).
// Each piece is mapped by t = a + (b - a)(3u^2 - 2u^3) to tame square-root ends. Accuracy is
// measured in test "reference integration converges" (refined vs default).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <grains/particle/primary_sphere.hpp>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

namespace grains_test {

struct ReferenceMoments {
  double volume = 0;                                 ///< [m^3]
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   ///< Int x dV about `origin` [m^4]
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  ///< Int x x^T dV about `origin` [m^5]
  double error_estimate = 0;  ///< [-] sum of |bisection differences|, relative
  Eigen::Vector3d center_of_mass(const Eigen::Vector3d& origin) const {
    return origin + first / volume;
  }
  /// Inertia about the COM [kg m^2].
  Eigen::Matrix3d inertia(double density) const {
    const Eigen::Vector3d g = first / volume;
    const Eigen::Matrix3d J = second - volume * g * g.transpose();
    return density * (J.trace() * Eigen::Matrix3d::Identity() - J);
  }
};

class ReferenceIntegrator {
 public:
  using Vec = std::array<double, 10>;  // V, x, y, z, xx, yy, zz, xy, xz, yz

  /// `tolerance`: absolute bisection tolerance in units of the largest radius.
  ReferenceIntegrator(std::span<const grains::PrimarySphere> spheres, const Eigen::Vector3d& origin,
                      double tolerance = 1e-14, int nodes = 10)
      : tol_(tolerance) {
    for (const auto& s : spheres) scale_ = std::max(scale_, s.radius);
    for (const auto& s : spheres)
      balls_.push_back({(s.center - origin) / scale_, s.radius / scale_});
    // Golub-Welsch: nodes are eigenvalues of the Jacobi matrix of the Legendre recurrence.
    // Gauss-Legendre nodes by Newton on P_n, with P_n' carried by its own recurrence
    // P_k' = P_{k-2}' + (2k - 1) P_{k-1} (the library uses the closed-form derivative instead).
    constexpr double pi = std::numbers::pi;
    for (int i = 0; i < nodes; ++i) {
      double t = -std::cos(pi * (i + 0.75) / (nodes + 0.5));
      double dp = 1;
      for (int it = 0; it < 60; ++it) {
        double p0 = 1, p1 = t, d0 = 0, d1 = 1;
        for (int k = 2; k <= nodes; ++k) {
          const double p2 = ((2.0 * k - 1) * t * p1 - (k - 1.0) * p0) / k;
          const double d2 = d0 + (2.0 * k - 1) * p1;
          p0 = p1, p1 = p2, d0 = d1, d1 = d2;
        }
        dp = d1;
        const double step = p1 / dp;
        t -= step;
        if (std::abs(step) < 1e-17) break;
      }
      x_.push_back(t);
      w_.push_back(2.0 / ((1 - t * t) * dp * dp));
    }
  }

  /// Largest error of the rule on the monomials it must integrate exactly (x^0 ... x^{2n-1}).
  double rule_defect() const {
    double worst = 0;
    for (std::size_t k = 0; k < 2 * x_.size(); ++k) {
      double q = 0;
      for (std::size_t i = 0; i < x_.size(); ++i)
        q += w_[i] * std::pow(x_[i], static_cast<double>(k));
      worst = std::max(worst, std::abs(q - (k % 2 ? 0.0 : 2.0 / (k + 1.0))));
    }
    return worst;
  }

  ReferenceMoments integrate() {
    std::vector<double> zb;
    for (const auto& b : balls_) {
      zb.push_back(b.c.z() - b.r);
      zb.push_back(b.c.z() + b.r);
    }
    for (std::size_t i = 0; i < balls_.size(); ++i)
      for (std::size_t j = i + 1; j < balls_.size(); ++j) {
        const Eigen::Vector3d e = balls_[j].c - balls_[i].c;
        const double D = e.norm();
        const double ri = balls_[i].r, rj = balls_[j].r;
        if (D >= ri + rj || D <= std::abs(ri - rj)) continue;
        const double a = (D * D + ri * ri - rj * rj) / (2 * D);
        const double h = std::sqrt(std::max(0.0, ri * ri - a * a));
        const double mz = balls_[i].c.z() + a * e.z() / D;
        const double k = std::sqrt(std::max(0.0, 1 - e.z() * e.z() / (D * D)));
        zb.push_back(mz - h * k);
        zb.push_back(mz + h * k);
      }
    // Common surface points of three spheres (kinks of the slice moments): the two radical
    // planes A y = beta (y = x - c_i) solved by least norm, y0 = A^T (A A^T)^-1 beta, then
    // |y0 + s w|^2 = r_i^2 along w, the null direction of A.
    for (std::size_t i = 0; i < balls_.size(); ++i)
      for (std::size_t j = i + 1; j < balls_.size(); ++j)
        for (std::size_t k = j + 1; k < balls_.size(); ++k) {
          Eigen::Matrix<double, 2, 3> A;
          A.row(0) = (balls_[j].c - balls_[i].c).transpose();
          A.row(1) = (balls_[k].c - balls_[i].c).transpose();
          const double ri = balls_[i].r, rj = balls_[j].r, rk = balls_[k].r;
          const Eigen::Vector2d beta(0.5 * (A.row(0).squaredNorm() + ri * ri - rj * rj),
                                     0.5 * (A.row(1).squaredNorm() + ri * ri - rk * rk));
          const Eigen::Matrix2d G = A * A.transpose();
          if (!(std::abs(G.determinant()) > 1e-12 * G.squaredNorm())) continue;
          const Eigen::Vector3d y0 = A.transpose() * G.inverse() * beta;
          Eigen::Vector3d w =
              Eigen::Vector3d(A.row(0).transpose()).cross(Eigen::Vector3d(A.row(1).transpose()));
          w.normalize();
          const double disc = ri * ri - y0.squaredNorm() + (y0.dot(w)) * (y0.dot(w));
          if (disc < 0) continue;
          for (const double sgn : {-1.0, 1.0}) {
            const double s = -y0.dot(w) + sgn * std::sqrt(disc);
            zb.push_back(balls_[i].c.z() + y0.z() + s * w.z());
          }
        }
    const auto [zlo, zhi] = std::minmax_element(zb.begin(), zb.end());
    const double z0 = *zlo, z1 = *zhi;
    for (double& z : zb) z = std::clamp(z, z0, z1);
    std::sort(zb.begin(), zb.end());
    zb.erase(std::unique(zb.begin(), zb.end()), zb.end());
    Vec total{};
    double err = 0;
    for (std::size_t i = 0; i + 1 < zb.size(); ++i) {
      const Vec q = piece(
          zb[i], zb[i + 1], [this](double z) { return slice(z); }, 40, err);
      for (int c = 0; c < 10; ++c) total[c] += q[c];
    }
    ReferenceMoments m;
    const double s3 = scale_ * scale_ * scale_;
    m.volume = total[0] * s3;
    m.first = Eigen::Vector3d(total[1], total[2], total[3]) * s3 * scale_;
    m.second << total[4], total[7], total[8], total[7], total[5], total[9], total[8], total[9],
        total[6];
    m.second *= s3 * scale_ * scale_;
    m.error_estimate = err / total[0];
    return m;
  }

 private:
  struct Ball {
    Eigen::Vector3d c;
    double r;
  };

  template <class F>
  Vec gl(double a, double b, double u0, double u1, const F& f) const {
    Vec q{};
    const double half = 0.5 * (u1 - u0), mid = 0.5 * (u1 + u0);
    for (std::size_t i = 0; i < x_.size(); ++i) {
      const double u = mid + half * x_[i];
      const double t = a + (b - a) * u * u * (3 - 2 * u);
      const double w = w_[i] * half * (b - a) * 6 * u * (1 - u);
      const Vec v = f(t);
      for (int c = 0; c < 10; ++c) q[c] += w * v[c];
    }
    return q;
  }

  static double diff(const Vec& p, const Vec& q) {
    double d = 0;
    for (int c = 0; c < 10; ++c) d = std::max(d, std::abs(p[c] - q[c]));
    return d;
  }

  template <class F>
  Vec adapt(double a, double b, double u0, double u1, const Vec& whole, const F& f, int depth,
            double& err) const {
    const double um = 0.5 * (u0 + u1);
    const Vec l = gl(a, b, u0, um, f), r = gl(a, b, um, u1, f);
    Vec sum{};
    for (int c = 0; c < 10; ++c) sum[c] = l[c] + r[c];
    const double d = diff(sum, whole);
    double size = 0;
    for (int c = 0; c < 10; ++c) size = std::max(size, std::abs(sum[c]));
    // Accept at the tolerance, or at the rounding floor of this piece (else bisection never ends).
    if (d <= tol_ * (u1 - u0) * std::max(1.0, b - a) || d <= 1e-15 * size || depth == 0) {
      err += d;
      return sum;
    }
    const Vec ql = adapt(a, b, u0, um, l, f, depth - 1, err);
    const Vec qr = adapt(a, b, um, u1, r, f, depth - 1, err);
    for (int c = 0; c < 10; ++c) sum[c] = ql[c] + qr[c];
    return sum;
  }

  template <class F>
  Vec piece(double a, double b, const F& f, int depth, double& err) const {
    if (!(b > a)) return Vec{};
    return adapt(a, b, 0.0, 1.0, gl(a, b, 0.0, 1.0, f), f, depth, err);
  }

  // Int over the slice z of {1, x, y, z, xx, yy, zz, xy, xz, yz} dA.
  Vec slice(double z) const {
    struct Disc {
      double x, y, rho;
    };
    std::vector<Disc> discs;
    for (const auto& b : balls_) {
      const double dz = z - b.c.z();
      if (std::abs(dz) < b.r)
        discs.push_back({b.c.x(), b.c.y(), std::sqrt((b.r - dz) * (b.r + dz))});
    }
    std::vector<double> xb;
    for (const auto& d : discs) {
      xb.push_back(d.x - d.rho);
      xb.push_back(d.x + d.rho);
    }
    for (std::size_t i = 0; i < discs.size(); ++i)
      for (std::size_t j = i + 1; j < discs.size(); ++j) {
        const double ex = discs[j].x - discs[i].x, ey = discs[j].y - discs[i].y;
        const double e = std::hypot(ex, ey);
        const double r1 = discs[i].rho, r2 = discs[j].rho;
        if (e >= r1 + r2 || e <= std::abs(r1 - r2)) continue;
        const double a = (e * e + r1 * r1 - r2 * r2) / (2 * e);
        const double h = std::sqrt(std::max(0.0, r1 * r1 - a * a));
        const double px = discs[i].x + a * ex / e;
        xb.push_back(px - h * ey / e);
        xb.push_back(px + h * ey / e);
      }
    if (xb.empty()) return Vec{};
    const double x0 = *std::min_element(xb.begin(), xb.end());
    const double x1 = *std::max_element(xb.begin(), xb.end());
    for (double& x : xb) x = std::clamp(x, x0, x1);
    std::sort(xb.begin(), xb.end());
    xb.erase(std::unique(xb.begin(), xb.end()), xb.end());
    std::vector<std::pair<double, double>> chords;
    const auto line = [&](double x) {
      chords.clear();
      for (const auto& d : discs) {
        const double dx = x - d.x;
        if (std::abs(dx) < d.rho) {
          const double h = std::sqrt((d.rho - dx) * (d.rho + dx));
          chords.push_back({d.y - h, d.y + h});
        }
      }
      std::sort(chords.begin(), chords.end());
      double len = 0, y1 = 0, y2 = 0;
      std::size_t k = 0;
      while (k < chords.size()) {
        double lo = chords[k].first, hi = chords[k].second;
        for (++k; k < chords.size() && chords[k].first <= hi; ++k)
          hi = std::max(hi, chords[k].second);
        len += hi - lo;
        y1 += 0.5 * (hi - lo) * (hi + lo);
        y2 += (hi - lo) * (hi * hi + hi * lo + lo * lo) / 3.0;
      }
      return Vec{len, x * len,     y1,     z * len,     x * x * len,
                 y2,  z * z * len, x * y1, x * z * len, z * y1};
    };
    Vec total{};
    double unused = 0;
    for (std::size_t i = 0; i + 1 < xb.size(); ++i) {
      const Vec q = piece(xb[i], xb[i + 1], line, 20, unused);
      for (int c = 0; c < 10; ++c) total[c] += q[c];
    }
    return total;
  }

  double tol_;
  double scale_ = 0;
  std::vector<Ball> balls_;
  std::vector<double> x_, w_;
};

/// Reference moments of the union of `spheres`, about `origin`.
inline ReferenceMoments reference_moments(std::span<const grains::PrimarySphere> spheres,
                                          const Eigen::Vector3d& origin, double tolerance = 1e-14,
                                          int nodes = 10) {
  return ReferenceIntegrator(spheres, origin, tolerance, nodes).integrate();
}

}  // namespace grains_test
