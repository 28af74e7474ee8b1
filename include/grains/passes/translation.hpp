#pragma once
// The translation half of a step (kick-drift-kick, docs/design.md "One step"), on a range of
// bodies, with the run-time check of every step riding in the same loop: a kick reads the forces
// anyway, a drift the velocities (docs/reliability.md: measured free). grains::Simulation calls
// them on each thread's share and stops the step on a flag.
//
// Own functions with restrict-qualified locals, a 64-bit flag and an OpenMP simd reduction of it,
// so that the checks vectorise with the update (GCC 12 left a first version scalar, which slowed
// the dilute step: docs/history/performance.md).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/core/vectorize.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <sstream>
#include <string>

namespace grains::detail {

/// 1 when v is NaN or infinite (a sum of finite values overflows only past 1e308, far beyond any
/// SI state), else 0.
inline std::uint64_t non_finite(double v) noexcept {
  return static_cast<std::uint64_t>(!(std::abs(v) <= std::numeric_limits<double>::max()));
}

/// v += h F / m on bodies [b, e); 1 when a velocity, force or torque there is not finite.
[[gnu::noinline]] inline unsigned char kick_range(BodyArrays& B, std::size_t b, std::size_t e,
                                                  double h) {
  const double* __restrict im = B.inv_mass.data();
  const double* __restrict fx = B.fx.data();
  const double* __restrict fy = B.fy.data();
  const double* __restrict fz = B.fz.data();
  const double* __restrict tx = B.tx.data();
  const double* __restrict ty = B.ty.data();
  const double* __restrict tz = B.tz.data();
  double* __restrict vx = B.vx.data();
  double* __restrict vy = B.vy.data();
  double* __restrict vz = B.vz.data();
  std::uint64_t any = 0;
  GRAINS_SIMD_OR(any)
  for (std::size_t i = b; i < e; ++i) {
    const double ux = vx[i] + h * im[i] * fx[i], uy = vy[i] + h * im[i] * fy[i],
                 uz = vz[i] + h * im[i] * fz[i];
    vx[i] = ux;
    vy[i] = uy;
    vz[i] = uz;
    any |= non_finite((ux + uy + uz) + (fx[i] + fy[i] + fz[i]) + (tx[i] + ty[i] + tz[i]));
  }
  return static_cast<unsigned char>(any != 0);
}

/// x += h v on bodies [b, e); bit 0 when a position there is not finite, bit 1 when a body moves
/// faster than sqrt(fast2) [m/s] (the tunnelling bound).
[[gnu::noinline]] inline unsigned char drift_range(BodyArrays& B, std::size_t b, std::size_t e,
                                                   double h, double fast2) {
  double* __restrict x = B.x.data();
  double* __restrict y = B.y.data();
  double* __restrict z = B.z.data();
  const double* __restrict vx = B.vx.data();
  const double* __restrict vy = B.vy.data();
  const double* __restrict vz = B.vz.data();
  std::uint64_t any = 0, fast = 0;
  GRAINS_SIMD_OR(any, fast)
  for (std::size_t i = b; i < e; ++i) {
    const double px = x[i] + h * vx[i], py = y[i] + h * vy[i], pz = z[i] + h * vz[i];
    x[i] = px;
    y[i] = py;
    z[i] = pz;
    any |= non_finite(px + py + pz);
    fast |= static_cast<std::uint64_t>(vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i] > fast2);
  }
  return static_cast<unsigned char>((any != 0) | ((fast != 0) << 1));
}

/// The first body whose force, torque, velocity, position or angular velocity is not finite,
/// named (as user_body(i) numbers it) with the quantity, the step and the time; empty when none is.
template <class UserBody>
[[gnu::cold]] std::string non_finite_message(const BodyArrays& B, UserBody&& user_body,
                                             std::size_t step, double t, double dt) {
  struct Quantity {
    const char* name;
    const char* unit;
    const AlignedVector<double>*x, *y, *z;
  };
  const Quantity q[] = {{"force", "N", &B.fx, &B.fy, &B.fz},
                        {"torque", "N m", &B.tx, &B.ty, &B.tz},
                        {"velocity", "m/s", &B.vx, &B.vy, &B.vz},
                        {"position", "m", &B.x, &B.y, &B.z},
                        {"angular velocity", "rad/s", &B.wx, &B.wy, &B.wz}};
  for (std::size_t i = 0; i < B.size(); ++i)
    for (const Quantity& k : q)
      if (non_finite((*k.x)[i]) || non_finite((*k.y)[i]) || non_finite((*k.z)[i])) {
        std::ostringstream os;
        os.precision(6);
        os << "grains::Simulation: the " << k.name << " of particle " << user_body(i)
           << " is not finite at step " << step << " (t = " << t << " s to " << t + dt << " s): ("
           << (*k.x)[i] << ", " << (*k.y)[i] << ", " << (*k.z)[i] << ") " << k.unit
           << ". It came from this step's forces (a field, a contact law or the long-range "
              "potential) or from a "
              "value written into the state; the run stopped before using it";
        return os.str();
      }
  return {};
}

/// Primary-sphere world positions of bodies [first, last) from their (x, q), N spheres a body.
/// Where path is not null, each sphere's path[s] also grows by the L1 norm of its move,
/// |dx| + |dy| + |dz| >= its length [m] (the contact pass's touch bound, ContactPass::touch_test).
template <std::size_t N>
void place_spheres(const BodyArrays& B, SphereArrays& spheres, std::size_t first, std::size_t last,
                   double* __restrict path = nullptr) {
  const double *q0 = B.q0.data(), *q1 = B.q1.data(), *q2 = B.q2.data(), *q3 = B.q3.data();
  const double *x = B.x.data(), *y = B.y.data(), *z = B.z.data();
  const double *bx = spheres.bx.data(), *by = spheres.by.data(), *bz = spheres.bz.data();
  double *sx = spheres.x.data(), *sy = spheres.y.data(), *sz = spheres.z.data();
  const auto place = [&]<bool Path>() {
    GRAINS_VECTORIZE_LOOP
    for (std::size_t b = first; b < last; ++b) {
      const rot::Quat q{q0[b], q1[b], q2[b], q3[b]};
      for (std::size_t k = 0; k < N; ++k) {
        const std::size_t s = b * N + k;
        const rot::Vec3 p = rot::rotate(q, {bx[s], by[s], bz[s]});
        const double nx = x[b] + p.x, ny = y[b] + p.y, nz = z[b] + p.z;
        if constexpr (Path)
          path[s] += std::abs(nx - sx[s]) + std::abs(ny - sy[s]) + std::abs(nz - sz[s]);
        sx[s] = nx;
        sy[s] = ny;
        sz[s] = nz;
      }
    }
  };
  if (path != nullptr)
    place.template operator()<true>();
  else
    place.template operator()<false>();
}

/// The fastest body (the first of equals) and its squared speed [m^2/s^2].
struct Fastest {
  std::size_t body = 0;
  double speed2 = -1.0;
};
inline Fastest fastest_body(const BodyArrays& B) {
  Fastest f;
  for (std::size_t i = 0; i < B.size(); ++i) {
    const double w = B.vx[i] * B.vx[i] + B.vy[i] * B.vy[i] + B.vz[i] * B.vz[i];
    if (w > f.speed2) f = {i, w};
  }
  return f;
}

}  // namespace grains::detail
