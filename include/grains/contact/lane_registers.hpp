#pragma once
// A lane kernel run over whole SIMD registers only: the contacts of ContactLanes in registers of
// simd::Double, the last contacts past a multiple of the width in one register padded with
// copies of the last contact, never one lane at a time. Every contact then goes through the same
// instructions wherever it sits in its block, so its force does not depend on its place: with
// FMA a compiler fuses a vector path and a scalar path differently, and a contact evaluated in a
// register and alone would differ in its last bits (a rank holds a contact at another place of
// its block than the serial run: docs/mpi.md, "Lanes"). The padded register works on copies, so
// it writes nothing past the lanes it was given (a sub-range of a block, an array of exactly n
// contacts).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/contact_law.hpp>
#include <grains/core/simd.hpp>

namespace grains::contact {

/// Lanes first ... c.size - 1 of c (fewer than a register) copied into one register's worth of
/// lanes, the missing lanes copies of the last, a null pointer of c null here too; write_back()
/// stores the real lanes' outputs and histories into c. Fields: the doubles of one History.
template <std::size_t Fields>
class PaddedLanes {
 public:
  static constexpr std::size_t width = simd::width<simd::Double>;

  PaddedLanes(const ContactLanes& c, std::size_t first) : first_(first), real_(c.size - first) {
    lanes_.size = width;
    lanes_.history_stride = width;
    std::size_t a = 0;
    for_inputs(c, [&](const double* from, const double*& to) {
      if (from == nullptr) return;
      for (std::size_t q = 0; q < width; ++q) in_[a][q] = from[source(q)];
      to = in_[a++].data();
    });
    a = 0;
    for_outputs(c, [&](double* from, double*& to) {
      if (from != nullptr) to = out_[a].data();
      ++a;
    });
    if (c.history != nullptr) {
      for (std::size_t f = 0; f < Fields; ++f)
        for (std::size_t q = 0; q < width; ++q)
          history_[f * width + q] = c.history[f * c.history_stride + source(q)];
      lanes_.history = history_.data();
    }
    if (c.pair != nullptr) {
      for (std::size_t q = 0; q < width; ++q) pair_[q] = c.pair[source(q)];
      lanes_.pair = pair_.data();
    }
  }

  const ContactLanes& lanes() const { return lanes_; }

  void write_back(const ContactLanes& c) const {
    std::size_t a = 0;
    for_outputs(c, [&](double* to, double* const&) {
      if (to != nullptr)
        for (std::size_t q = 0; q < real_; ++q) to[first_ + q] = out_[a][q];
      ++a;
    });
    if (c.history != nullptr)
      for (std::size_t f = 0; f < Fields; ++f)
        for (std::size_t q = 0; q < real_; ++q)
          c.history[f * c.history_stride + first_ + q] = history_[f * width + q];
  }

 private:
  static constexpr std::size_t inputs = 15, outputs = 9;

  std::size_t source(std::size_t q) const { return first_ + std::min(q, real_ - 1); }

  /// f(c's input array, this register's pointer to it) for each input of ContactLanes.
  template <class F>
  void for_inputs(const ContactLanes& c, F&& f) {
    f(c.nx, lanes_.nx), f(c.ny, lanes_.ny), f(c.nz, lanes_.nz), f(c.overlap, lanes_.overlap);
    f(c.effective_radius, lanes_.effective_radius), f(c.effective_mass, lanes_.effective_mass);
    f(c.vx, lanes_.vx), f(c.vy, lanes_.vy), f(c.vz, lanes_.vz);
    f(c.wix, lanes_.wix), f(c.wiy, lanes_.wiy), f(c.wiz, lanes_.wiz);
    f(c.wjx, lanes_.wjx), f(c.wjy, lanes_.wjy), f(c.wjz, lanes_.wjz);
  }
  /// f(c's output array, this register's pointer to it) for each output, in one fixed order.
  template <class Lanes, class F>
  static void for_outputs_of(const ContactLanes& c, Lanes& l, F&& f) {
    f(c.fx, l.fx), f(c.fy, l.fy), f(c.fz, l.fz);
    f(c.elastic_energy, l.elastic_energy), f(c.damping_dissipated, l.damping_dissipated);
    f(c.friction_dissipated, l.friction_dissipated);
    f(c.mx, l.mx), f(c.my, l.my), f(c.mz, l.mz);
  }
  template <class F>
  void for_outputs(const ContactLanes& c, F&& f) {
    for_outputs_of(c, lanes_, f);
  }
  template <class F>
  void for_outputs(const ContactLanes& c, F&& f) const {
    for_outputs_of(c, lanes_, f);
  }

  std::size_t first_, real_;
  ContactLanes lanes_{};
  alignas(64) std::array<std::array<double, width>, inputs> in_{};
  alignas(64) std::array<std::array<double, width>, outputs> out_{};
  alignas(64) std::array<double, Fields * width> history_{};
  std::array<std::uint32_t, width> pair_{};
};

/// f(lanes, k) for the registers of c: f(c, k) for k = 0, w, 2w, ... while a whole register of
/// w = simd::width<simd::Double> lanes fits, then, where contacts are left, f once on a
/// PaddedLanes register of them (k = 0) and its results stored back. f evaluates lanes k ...
/// k + w - 1 as V = simd::Double. Fields: the doubles of the kernel's History.
template <std::size_t Fields, class F>
[[gnu::always_inline]] inline void by_registers(const ContactLanes& c, F&& f) {
  constexpr std::size_t w = simd::width<simd::Double>;
  const std::size_t full = c.size / w * w;
  for (std::size_t k = 0; k < full; k += w) f(c, k);
  if (full == c.size) return;
  PaddedLanes<Fields> tail(c, full);  // not const: f writes its lanes
  f(tail.lanes(), 0);
  tail.write_back(c);
}

}  // namespace grains::contact
