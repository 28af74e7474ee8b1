#pragma once
// Exact volumes of spheres, and of the lens of two overlapping spheres, inside an axis-aligned box:
// the solid volume of the packing fraction (analysis/packing_fraction.hpp). Derivations:
// docs/analysis.md, section "Solid volume inside the box".
//
// Sphere ∩ box, closed form. With the ball (radius r) at the origin, the box indicator is
//   1_box = prod_k [H(x_k - lo_k) - H(x_k - hi_k)]
// = a signed sum of 8 "corner" indicators 1{x > a, y > b, z > c}, so
//   V(ball ∩ box) = sum_{s in {lo,hi}^3} (-1)^{#hi} F(a_s, b_s, c_s).
// Negative offsets reduce to non-negative ones by reflection (F(a,b,c) = Q(b,c) - F(-a,b,c), with
// Q the two-plane wedge and C the cap), and for a, b, c >= 0, a^2 + b^2 + c^2 < r^2:
//   F = Int_c^{zmax} A2(rho(z)) dz,  rho^2 = r^2 - z^2,  zmax^2 = r^2 - a^2 - b^2,
//   A2(rho) = rho^2/2 (acos(a/rho) + acos(b/rho) - pi/2) - a/2 sqrt(rho^2-a^2) - b/2
//   sqrt(rho^2-b^2) + ab
// (area of the disc in the quadrant x > a, y > b). Every term integrates in closed form; with
// k_q^2 = r^2 - q^2 and v(z) = r^2 z - z^3/3 (integration by parts of the acos terms):
//   Int rho^2 acos(q/rho) dz = v acos(q/rho) + q [ (k_q^2/2 asin(z/k_q) - z/2 sqrt(k_q^2-z^2))/3
//                              - 2r^2/3 asin(z/k_q) ] + 2r^3/3 atan(q z / (r sqrt(k_q^2 - z^2)))
//   Int sqrt(rho^2 - q^2) dz = (z sqrt(k_q^2 - z^2) + k_q^2 asin(z/k_q)) / 2.
// Exact up to rounding: the absolute error is a few ulp of r^3.
//
// Lens ∩ box. The lens B_i ∩ B_j (no third sphere involved) is exact where its axis-aligned
// bounding box lies inside the box (the whole lens, pi s^2 (r - s/3) per cap) or outside it (0).
// A lens straddling a box face is integrated in slices along a straddled axis: each slice of
// lens ∩ box is (disc ∩ half-plane ∩ rectangle) per cap, whose area is exact (Green's theorem on
// the disc ∩ convex-polygon boundary). lens ∩ box is convex, so by Brunn-Minkowski g = sqrt(A(t))
// is concave on its support; from samples g_k this gives RIGOROUS bounds: g >= the chord where both
// ends are in the support, g <= the extended chords of the neighbouring intervals and g <= the
// bounding-ball slice. The result is the mid-value of the bounds, with half their gap as a
// guaranteed error bound (up to rounding); samples are doubled until the gap meets the tolerance.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <grains/analysis/region.hpp>
#include <grains/core/message_number.hpp>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

/// A volume [m^3] with a guaranteed bound on its error [m^3] (0: exact up to rounding).
struct BoundedVolume {
  double value = 0.0;        ///< [m^3]
  double error_bound = 0.0;  ///< |value - exact| <= error_bound (+ rounding) [m^3]
};

namespace detail::sbv {

inline double clamp_unit(double v) noexcept { return std::clamp(v, -1.0, 1.0); }

inline double ball_volume(double r) noexcept { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

/// Ball (radius r, centre 0) ∩ {z > c}.
inline double cap(double r, double c) noexcept {
  if (c >= r) return 0.0;
  if (c <= -r) return ball_volume(r);
  if (c < 0.0) return ball_volume(r) - cap(r, -c);
  const double h = r - c;
  return std::numbers::pi * h * h * (r - h / 3.0);
}

/// r^2 - p^2 - q^2 with the products' rounding errors compensated (fma), so the square roots below
/// stay accurate where the result is small (a box face nearly tangent to the sphere).
inline double r2_minus(double r, double p, double q) noexcept {
  const double rr = r * r, pp = p * p, qq = q * q;
  const double err = std::fma(r, r, -rr) - std::fma(p, p, -pp) - std::fma(q, q, -qq);
  return std::max((rr - pp - qq) + err, 0.0);
}

/// Antiderivative in z of the quadrant area A2(rho(z)) for a, b >= 0 (see the header comment),
/// written with sq_q = sqrt(k_q^2 - z^2) passed in, because asin(z/k_q) = atan2(z, sq_q) and
/// acos(q/rho) = atan2(sq_q, q): every angle then follows from the same sq_q, and the end point
/// z = zmax, where sq_a = b and sq_b = a exactly, carries no rounding through a square root.
inline double corner_antiderivative(double r, double a, double b, double z, double sq_a,
                                    double sq_b) noexcept {
  const double r2 = r * r;
  const double v = r2 * z - z * z * z / 3.0;
  double total = -0.25 * std::numbers::pi * v + a * b * z;
  for (int side = 0; side < 2; ++side) {
    const double q = side == 0 ? a : b;
    const double sq = side == 0 ? sq_a : sq_b;
    const double kq2 = r2 - q * q;
    const double asn = std::atan2(z, sq);
    const double acs = q == 0.0 ? 0.5 * std::numbers::pi : std::atan2(sq, q);
    const double j = v * acs + q * ((0.5 * kq2 * asn - 0.5 * z * sq) / 3.0 - 2.0 * r2 / 3.0 * asn) +
                     2.0 * r2 * r / 3.0 * std::atan2(q * z, r * sq);
    const double p = 0.5 * (z * sq + kq2 * asn);
    total += 0.5 * j - 0.5 * q * p;
  }
  return total;
}

/// Ball ∩ {x > a, y > b, z > c} for a, b, c >= 0.
inline double corner_nonnegative(double r, double a, double b, double c) noexcept {
  if (a * a + b * b + c * c >= r * r) return 0.0;
  const double zmax = std::sqrt(r2_minus(r, a, b));
  const double upper = corner_antiderivative(r, a, b, zmax, b, a);
  const double lower =
      corner_antiderivative(r, a, b, c, std::sqrt(r2_minus(r, a, c)), std::sqrt(r2_minus(r, b, c)));
  return std::max(upper - lower, 0.0);
}

/// Ball ∩ {y > b, z > c}, any signs.
inline double wedge(double r, double b, double c) noexcept {
  if (b >= r || c >= r) return 0.0;
  if (b < 0.0) return cap(r, c) - wedge(r, -b, c);
  if (c < 0.0) return cap(r, b) - wedge(r, b, -c);
  return 2.0 * corner_nonnegative(r, 0.0, b, c);
}

/// Ball ∩ {x > a, y > b, z > c}, any signs.
inline double corner(double r, double a, double b, double c) noexcept {
  if (a >= r || b >= r || c >= r) return 0.0;
  if (a < 0.0) return wedge(r, b, c) - corner(r, -a, b, c);
  if (b < 0.0) return wedge(r, a, c) - corner(r, a, -b, c);
  if (c < 0.0) return wedge(r, a, b) - corner(r, a, b, -c);
  return corner_nonnegative(r, a, b, c);
}

struct Vec2 {
  double u, v;
};

/// Signed area of disc(0, R) ∩ triangle(0, p, q) (positive for counter-clockwise p -> q).
inline double disc_triangle_area(double R, Vec2 p, Vec2 q) noexcept {
  const double du = q.u - p.u, dv = q.v - p.v;
  const double a = du * du + dv * dv;
  if (a == 0.0) return 0.0;
  const double b = p.u * du + p.v * dv;
  const double c = p.u * p.u + p.v * p.v - R * R;
  std::array<double, 4> t{0.0, 1.0, 1.0, 1.0};
  int nt = 1;
  const double disc = b * b - a * c;
  if (disc > 0.0) {
    const double s = std::sqrt(disc);
    for (const double root : {(-b - s) / a, (-b + s) / a})
      if (root > 0.0 && root < 1.0) t[static_cast<std::size_t>(nt++)] = root;
  }
  t[static_cast<std::size_t>(nt++)] = 1.0;
  double area = 0.0;
  for (int k = 0; k + 1 < nt; ++k) {
    const double ta = t[static_cast<std::size_t>(k)], tb = t[static_cast<std::size_t>(k + 1)];
    const Vec2 x{p.u + ta * du, p.v + ta * dv}, y{p.u + tb * du, p.v + tb * dv};
    const double tm = 0.5 * (ta + tb);
    const double mu = p.u + tm * du, mv = p.v + tm * dv;
    const double cross = x.u * y.v - x.v * y.u;
    if (mu * mu + mv * mv < R * R)
      area += 0.5 * cross;
    else
      area += 0.5 * R * R * std::atan2(cross, x.u * y.u + x.v * y.v);
  }
  return area;
}

/// Area of disc(centre (cu, cv), R) ∩ {rectangle [u0,u1] x [v0,v1]} ∩ {alpha u + beta v <= gamma}.
inline double disc_rect_halfplane_area(double cu, double cv, double R, double u0, double u1,
                                       double v0, double v1, double alpha, double beta,
                                       double gamma) noexcept {
  if (R <= 0.0 || u1 <= u0 || v1 <= v0) return 0.0;
  std::array<Vec2, 4> rect{Vec2{u0, v0}, Vec2{u1, v0}, Vec2{u1, v1}, Vec2{u0, v1}};
  std::array<Vec2, 8> poly{};
  int n = 0;
  for (int k = 0; k < 4; ++k) {
    const Vec2 a = rect[static_cast<std::size_t>(k)],
               b = rect[static_cast<std::size_t>((k + 1) % 4)];
    const double fa = alpha * a.u + beta * a.v - gamma, fb = alpha * b.u + beta * b.v - gamma;
    if (fa <= 0.0) poly[static_cast<std::size_t>(n++)] = a;
    if ((fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0)) {
      const double t = fa / (fa - fb);
      poly[static_cast<std::size_t>(n++)] = Vec2{a.u + t * (b.u - a.u), a.v + t * (b.v - a.v)};
    }
  }
  if (n < 3) return 0.0;
  double area = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2 a = poly[static_cast<std::size_t>(k)],
               b = poly[static_cast<std::size_t>((k + 1) % n)];
    area += disc_triangle_area(R, Vec2{a.u - cu, a.v - cv}, Vec2{b.u - cu, b.v - cv});
  }
  return std::max(area, 0.0);
}

/// Integral over [u, v] of max(0, min over lines (c0 + c1 (x - x0)), cap)^2 — the squared upper
/// envelope bound on sqrt(A) over one sampling interval; exact for piecewise-linear integrands.
struct Line {
  double x0, value, slope;
  double at(double x) const noexcept { return value + slope * (x - x0); }
};
inline double squared_envelope_integral(double u, double v, const Line* lines, int nl) noexcept {
  std::array<double, 16> br{};
  int nb = 0;
  br[static_cast<std::size_t>(nb++)] = u;
  const auto add = [&](double x) {
    if (x > u && x < v && nb < 15) br[static_cast<std::size_t>(nb++)] = x;
  };
  for (int i = 0; i < nl; ++i) {
    const Line& a = lines[i];
    if (a.slope != 0.0) add(a.x0 - a.value / a.slope);
    for (int j = i + 1; j < nl; ++j) {
      const Line& b = lines[j];
      if (a.slope != b.slope) add((b.at(0.0) - a.at(0.0)) / (a.slope - b.slope));
    }
  }
  br[static_cast<std::size_t>(nb++)] = v;
  std::sort(br.begin(), br.begin() + nb);
  double total = 0.0;
  for (int k = 0; k + 1 < nb; ++k) {
    const double a = br[static_cast<std::size_t>(k)], b = br[static_cast<std::size_t>(k + 1)];
    if (b <= a) continue;
    const double m = 0.5 * (a + b);
    int best = 0;
    for (int i = 1; i < nl; ++i)
      if (lines[i].at(m) < lines[best].at(m)) best = i;
    const double fa = lines[best].at(a), fb = lines[best].at(b);
    if (lines[best].at(m) <= 0.0) continue;
    const double ga = std::max(fa, 0.0), gb = std::max(fb, 0.0);
    total += (b - a) * (ga * ga + ga * gb + gb * gb) / 3.0;
  }
  return total;
}

}  // namespace detail::sbv

/// Volume [m^3] of the ball (centre [m], radius r [m]) inside `box`, in closed form (exact up to
/// rounding). r must be finite and >= 0.
inline double sphere_box_volume(const Eigen::Vector3d& centre, double r, const AxisBox& box) {
  if (!(std::isfinite(r) && r >= 0.0))
    throw std::invalid_argument("grains::analysis::sphere_box_volume: radius = " +
                                message_number(r) + " m; it must be finite and >= 0");
  if (r == 0.0) return 0.0;
  bool inside = true;
  double dist2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    inside = inside && centre[k] - r >= box.lo[k] && centre[k] + r <= box.hi[k];
    const double d = std::max({box.lo[k] - centre[k], 0.0, centre[k] - box.hi[k]});
    dist2 += d * d;
  }
  if (inside) return detail::sbv::ball_volume(r);
  if (dist2 >= r * r) return 0.0;
  double total = 0.0;
  for (int s = 0; s < 8; ++s) {
    const double a = ((s & 1) ? box.hi.x() : box.lo.x()) - centre.x();
    const double b = ((s & 2) ? box.hi.y() : box.lo.y()) - centre.y();
    const double c = ((s & 4) ? box.hi.z() : box.lo.z()) - centre.z();
    const int sign = ((s & 1) + ((s >> 1) & 1) + ((s >> 2) & 1)) % 2 ? -1 : 1;
    total += sign * detail::sbv::corner(r, a, b, c);
  }
  return std::clamp(total, 0.0, detail::sbv::ball_volume(r));
}

/// Volume of the lens B_i ∩ B_j of two balls (exact, [m^3]); 0 when they do not overlap.
inline double lens_volume(const Eigen::Vector3d& ci, double ri, const Eigen::Vector3d& cj,
                          double rj) {
  const double dist = (cj - ci).norm();
  if (dist >= ri + rj) return 0.0;
  if (dist + std::min(ri, rj) <= std::max(ri, rj))
    return detail::sbv::ball_volume(std::min(ri, rj));
  const double overlap = ri + rj - dist;
  const double si = overlap * (rj - ri + dist) / (2.0 * dist);
  const double sj = overlap * (ri - rj + dist) / (2.0 * dist);
  return std::numbers::pi * (si * si * (ri - si / 3.0) + sj * sj * (rj - sj / 3.0));
}

/// Volume of the lens B_i ∩ B_j inside `box`, with a guaranteed error bound (see the header
/// comment): exact where the lens lies wholly inside or outside the box, else rigorously
/// bracketed to within relative_tolerance of the lens volume (or the sample cap of 2^14 slices,
/// whichever comes first; the bound reports what was reached). `scratch` is reused storage.
inline BoundedVolume lens_box_volume(const Eigen::Vector3d& ci, double ri,
                                     const Eigen::Vector3d& cj, double rj, const AxisBox& box,
                                     double relative_tolerance, std::vector<double>& scratch) {
  using namespace detail::sbv;
  const Eigen::Vector3d axis = cj - ci;
  const double dist = axis.norm();
  if (dist >= ri + rj) return {};
  if (dist + std::min(ri, rj) <= std::max(ri, rj))
    return {ri <= rj ? sphere_box_volume(ci, ri, box) : sphere_box_volume(cj, rj, box), 0.0};
  const Eigen::Vector3d n = axis / dist;
  const double overlap = ri + rj - dist;
  const double si = overlap * (rj - ri + dist) / (2.0 * dist);
  const double sj = overlap * (ri - rj + dist) / (2.0 * dist);
  const double lens = std::numbers::pi * (si * si * (ri - si / 3.0) + sj * sj * (rj - sj / 3.0));
  const Eigen::Vector3d c0 = ci + (ri - si) * n;
  const double rho_c = std::sqrt(std::max(si * (2.0 * ri - si), 0.0));

  // Exact axis-aligned bounding box of the lens: per direction the extreme point of one ball if
  // it lies in the other, else the extreme point of the intersection circle.
  Eigen::Vector3d lo, hi;
  for (int k = 0; k < 3; ++k) {
    for (const int dir : {1, -1}) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[k] = dir;
      double ext;
      if ((ci + ri * e - cj).squaredNorm() <= rj * rj)
        ext = ci[k] + dir * ri;
      else if ((cj + rj * e - ci).squaredNorm() <= ri * ri)
        ext = cj[k] + dir * rj;
      else
        ext = c0[k] + dir * rho_c * std::sqrt(std::max(1.0 - n[k] * n[k], 0.0));
      (dir > 0 ? hi[k] : lo[k]) = ext;
    }
  }
  bool inside = true, outside = false;
  int axis_k = -1;
  for (int k = 0; k < 3; ++k) {
    inside = inside && lo[k] >= box.lo[k] && hi[k] <= box.hi[k];
    outside = outside || hi[k] <= box.lo[k] || lo[k] >= box.hi[k];
    if (axis_k < 0 &&
        ((lo[k] < box.lo[k] && hi[k] > box.lo[k]) || (lo[k] < box.hi[k] && hi[k] > box.hi[k])))
      axis_k = k;
  }
  if (outside) return {};
  if (inside || axis_k < 0) return {lens, 0.0};

  const int k = axis_k, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
  const double t0 = std::max(lo[k], box.lo[k]), t1 = std::min(hi[k], box.hi[k]);
  const double bound_radius = std::max({rho_c, si, sj});
  const double g_cap = std::sqrt(std::numbers::pi) * bound_radius;
  const double plane = c0.dot(n);
  const double area_floor =
      64.0 * std::numeric_limits<double>::epsilon() * std::max(ri * ri, rj * rj);
  const auto slice_sqrt_area = [&](double t) {
    double area = 0.0;
    for (int side = 0; side < 2; ++side) {
      const Eigen::Vector3d& c = side == 0 ? ci : cj;
      const double r = side == 0 ? ri : rj;
      const double dz = t - c[k];
      const double rho2 = r * r - dz * dz;
      if (rho2 <= 0.0) continue;
      // cap i: (X - c0).n >= 0, i.e. -n.X <= -plane; cap j: n.X <= plane.
      const double sgn = side == 0 ? -1.0 : 1.0;
      area += disc_rect_halfplane_area(c[k1], c[k2], std::sqrt(rho2), box.lo[k1], box.hi[k1],
                                       box.lo[k2], box.hi[k2], sgn * n[k1], sgn * n[k2],
                                       sgn * (plane - n[k] * t));
    }
    // Areas are sums of signed terms of size ~r^2, so below this floor they are rounding noise;
    // taken as 0 so that a spurious positive sample cannot fake a support (the neglected volume
    // is at most floor x length, added to the bound below).
    return area > area_floor ? std::sqrt(area) : 0.0;
  };
  const double target = relative_tolerance * lens;
  BoundedVolume result{0.5 * lens, 0.5 * lens};
  for (std::size_t intervals = 32; intervals <= 16384; intervals *= 2) {
    const double h = (t1 - t0) / static_cast<double>(intervals);
    scratch.resize(intervals + 1);
    for (std::size_t s = 0; s <= intervals; ++s)
      scratch[s] = slice_sqrt_area(s == intervals ? t1 : t0 + h * static_cast<double>(s));
    // The support of g is an interval and g > 0 inside it, so once one sample is positive an
    // interval with two zero ends lies outside the support, up to the area floor (g <= its root
    // there by concavity); with no positive sample the support spans at most two intervals,
    // bounded by g_cap.
    bool any_positive = false;
    for (std::size_t s = 0; s <= intervals; ++s) any_positive = any_positive || scratch[s] > 0.0;
    double lower = 0.0;
    double upper = area_floor * (t1 - t0) + (any_positive ? 0.0 : 2.0 * g_cap * g_cap * h);
    for (std::size_t s = 0; any_positive && s < intervals; ++s) {
      const double ga = scratch[s], gb = scratch[s + 1];
      if (ga == 0.0 && gb == 0.0) continue;
      const double xa = t0 + h * static_cast<double>(s), xb = xa + h;
      if (ga > 0.0 && gb > 0.0) lower += h * (ga * ga + ga * gb + gb * gb) / 3.0;
      std::array<Line, 3> lines{};
      int nl = 0;
      lines[static_cast<std::size_t>(nl++)] = Line{xa, g_cap, 0.0};
      if (s >= 1 && scratch[s - 1] > 0.0 && ga > 0.0)
        lines[static_cast<std::size_t>(nl++)] = Line{xa, ga, (ga - scratch[s - 1]) / h};
      if (s + 2 <= intervals && gb > 0.0 && scratch[s + 2] > 0.0)
        lines[static_cast<std::size_t>(nl++)] = Line{xb, gb, (scratch[s + 2] - gb) / h};
      upper += squared_envelope_integral(xa, xb, lines.data(), nl);
    }
    upper = std::min(upper, lens);
    lower = std::min(lower, upper);
    result = {0.5 * (lower + upper), 0.5 * (upper - lower)};
    if (upper - lower <= target) break;
  }
  return result;
}

}  // namespace grains::analysis
