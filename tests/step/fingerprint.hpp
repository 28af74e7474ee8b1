#pragma once
// What a run shows, as bytes, for tests that compare two runs to the bit (thread counts,
// checkpoints).
#include <cstdint>
#include <grains/simulation.hpp>
#include <set>
#include <utility>
#include <vector>

namespace grains::test {

/// The trajectory, as bytes: every body array but the energy ledgers (with_ledgers: those too),
/// every sphere array and every contact as for_each_contact gives it.
template <class Sim>
std::vector<unsigned char> trajectory(const Sim& s, bool with_ledgers = false) {
  std::vector<unsigned char> out;
  auto put = [&](const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    out.insert(out.end(), c, c + n);
  };
  const auto& B = s.bodies();
  for (const auto* a : B.arrays())
    if (with_ledgers ||
        (a != &B.contact_elastic && a != &B.contact_damping && a != &B.contact_friction))
      put(a->data(), a->size() * sizeof(double));
  for (const auto* a : s.spheres().double_arrays()) put(a->data(), a->size() * sizeof(double));
  s.for_each_contact([&](const grains::ContactView& c) {
    put(&c.body_i, sizeof c.body_i);
    put(&c.body_j, sizeof c.body_j);
    put(&c.sphere_i, sizeof c.sphere_i);
    put(&c.sphere_j, sizeof c.sphere_j);
    put(c.force.data(), 3 * sizeof(double));
    put(c.point.data(), 3 * sizeof(double));
    put(&c.overlap, sizeof c.overlap);
  });
  return out;
}

/// Everything a run shows, as bytes: its trajectory with the energy ledgers, the energy report,
/// the contact counts and the rotation report.
template <class Sim>
std::vector<unsigned char> fingerprint(const Sim& s) {
  std::vector<unsigned char> out = trajectory(s, true);
  auto put = [&](const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    out.insert(out.end(), c, c + n);
  };
  const grains::EnergyReport e = s.energy();
  for (const double v :
       {e.kinetic_translation, e.kinetic_rotation, e.field_potential, e.elastic, e.long_range,
        e.dissipated_damping, e.dissipated_friction, e.long_range_jumps})
    put(&v, sizeof v);
  for (const std::size_t v :
       {s.contact_count(), s.wall_contact_count(), s.rebuild_count(),
        s.last_rotation_report().max_iterations, s.last_rotation_report().not_converged})
    put(&v, sizeof v);
  put(&s.last_rotation_report().mean_iterations, sizeof(double));
  return out;
}

/// The sphere pairs (and sphere-wall pairs) in contact.
template <class Sim>
std::set<std::pair<std::uint32_t, std::uint32_t>> touching(const Sim& s) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> t;
  s.for_each_contact([&](const grains::ContactView& c) {
    t.insert({c.sphere_i, c.wall() ? ~c.sphere_j : c.sphere_j});
  });
  return t;
}

}  // namespace grains::test
