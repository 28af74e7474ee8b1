#pragma once
// grains::detail::LongRangePass: the long-range pass of a step — pair forces between body centres
// from a LongRangePotential over the body-pair list, and what the energy bookkeeping needs of
// them. grains::Simulation owns one when its pack names a potential, hands it the pair list and
// the bodies, and runs its parts in the order of the step (run_on_share, then gather_on_share):
//
//   prepare (serial) -> evaluate_blocks (each thread its bodies' blocks) -> sum_energy (serial,
//   block order) -> gather (each thread its bodies) -> add_work_half (serial).
//
// Deterministic by construction: each listed pair writes its own force; each body sums its pairs
// in list order (as i, then as j); the energy and the work are exact sums (ExactSum) of the pairs'
// and bodies' terms, whose value does not depend on which block, thread or rank formed them. The
// result is the same to the bit for any number of threads (and of ranks).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/exact_sum.hpp>
#include <grains/core/share_plan.hpp>
#include <grains/core/vectorize.hpp>
#include <grains/passes/groups.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <utility>
#include <vector>

namespace grains::detail {

template <class Potential>
class LongRangePass {
 public:
  static constexpr std::size_t block = 256;  ///< listed pairs per block

  /// At initialize(): no forces yet; without a neighbour search's body list, every pair of the
  /// bodies is listed once (i < j, ascending).
  void start(std::size_t bodies, bool list_all_pairs) {
    fx_.assign(bodies, 0.0);
    fy_.assign(bodies, 0.0);
    fz_.assign(bodies, 0.0);
    if (list_all_pairs) {
      own_pairs_.clear();
      for (std::size_t i = 0; i < bodies; ++i)
        for (std::size_t j = i + 1; j < bodies; ++j)
          own_pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
    groups_stale_ = true;
  }
  /// The pair list changed (a rebuild, a load): regroup at the next prepare().
  void list_changed() { groups_stale_ = true; }
  /// The all-pairs list of a scene without a body list (start).
  std::span<const BodyIndexPair> own_pairs() const { return own_pairs_; }

  /// Serial, before the blocks: each body's pairs grouped when the list changed, and the per-pair
  /// arrays sized.
  template <class Pairs>
  void prepare(const Pairs& pairs, std::size_t bodies) {
    const std::size_t np = pairs.size();
    if (groups_stale_) {
      runs_of(
          np, bodies, [&](std::size_t p) { return pairs[p].i; }, i_first_);
      group_by(
          np, bodies, [&](std::size_t p) { return pairs[p].j; }, j_first_, j_pairs_, j_fill_);
      groups_stale_ = false;
    }
    for (auto* a : {&gx_, &gy_, &gz_}) a->resize(np);
    block_energy_.resize((np + block - 1) / block);
    counted_ = {};
  }
  /// The first block of body b's pairs (a block belongs to the body of its first pair; the list is
  /// sorted by body i), for the Simulation's shares.
  std::size_t first_block(std::size_t b) const { return (i_first_[b] + block - 1) / block; }
  /// Listed pairs of body b as i, for the share plans' cost model (0 before the first prepare).
  std::uint64_t pairs_of(std::size_t b, std::size_t bodies) const {
    return i_first_.size() == bodies + 1 ? i_first_[b + 1] - i_first_[b] : 0;
  }
  /// The blocks on this thread's share of a step's team (a block belongs to the body of its first
  /// pair), through potential `pot` with m spheres a particle.
  template <class Schedule, class Pairs>
  void run_on_share(Schedule& schedule, const Pairs& pairs, const Potential& pot, double m,
                    const BodyArrays& B) {
    schedule.for_owned(
        B.size(), [&](std::size_t b) { return first_block(b); },
        [&](std::size_t k0, std::size_t k1, int) { evaluate_blocks(k0, k1, pairs, pot, m, B); });
  }
  /// Each body of this thread's share sums its pairs; in a step then the work of the second half.
  template <class Schedule>
  void gather_on_share(Schedule& schedule, BodyArrays& B, bool in_step, double dt) {
    schedule.for_shares(B.size(), [&](std::size_t b0, std::size_t b1, int) { gather(b0, b1, B); });
    if (in_step) {
      schedule.sync();
      schedule.once([&] { add_work_half(B, dt); });
    }
  }

  /// The pairs each body owns as body i, for the share plans.
  void owned_load(std::span<parallel::BodyLoad> load) const {
    for (std::size_t b = 0; b < load.size(); ++b) load[b].long_range += pairs_of(b, load.size());
  }

  /// [body] whether the pairs of which it is body i, and its own work, count in the energies;
  /// empty (what prepare() leaves): all do. A rank of grains::mpi::DistributedSimulation counts
  /// its owned bodies', so that a pair evaluated on two ranks is counted once. Set after prepare().
  void count_bodies(std::span<const std::uint8_t> counted) noexcept { counted_ = counted; }

  /// Blocks [k0, k1) of the listed pairs through the pair law: each pair's force on its body i
  /// and each block's energy (an exact sum, ExactSum::add_terms; a pair beyond the cut-off adds
  /// its zero, which changes no sum). A potential that offers pair_kernel(m) is evaluated from
  /// r^2 (no square root, no branch, no call: the loop vectorises).
  template <class Pairs>
  void evaluate_blocks(std::size_t k0, std::size_t k1, const Pairs& pairs, const Potential& pot,
                       double m, const BodyArrays& B) {
    const double rc = pot.cutoff(), rc2 = rc * rc;
    const std::size_t np = pairs.size();
    const auto kernel = [&] {
      if constexpr (requires { pot.pair_kernel(m).pair_r2(1.0); })
        return pot.pair_kernel(m);
      else
        return 0;
    }();
    const double* __restrict x = B.x.data();
    const double* __restrict y = B.y.data();
    const double* __restrict z = B.z.data();
    double* __restrict gx = gx_.data();
    double* __restrict gy = gy_.data();
    double* __restrict gz = gz_.data();
    for (std::size_t bi = k0; bi < k1; ++bi) {
      const std::size_t p0 = bi * block, n = std::min(block, np - p0);
      const auto* __restrict pr = pairs.data() + p0;
      alignas(64) double en[block];
      if constexpr (requires { kernel.pair_r2(1.0); }) {
        GRAINS_VECTORIZE_LOOP
        for (std::size_t k = 0; k < n; ++k) {
          const std::uint32_t i = pr[k].i, j = pr[k].j;
          const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
          const LongRangePair lp =
              kernel.pair_r2(dx * dx + dy * dy + dz * dz);  // 0 beyond the cut-off
          gx[p0 + k] = lp.force_over_r * dx;
          gy[p0 + k] = lp.force_over_r * dy;
          gz[p0 + k] = lp.force_over_r * dz;
          en[k] = lp.energy;
        }
      } else {
        for (std::size_t k = 0; k < n; ++k) {
          const std::uint32_t i = pr[k].i, j = pr[k].j;
          const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
          const double r2 = dx * dx + dy * dy + dz * dz;
          const LongRangePair lp =
              r2 >= rc2 || r2 == 0.0 ? LongRangePair{} : pot.pair(std::sqrt(r2), m);
          gx[p0 + k] = lp.force_over_r * dx;
          gy[p0 + k] = lp.force_over_r * dy;
          gz[p0 + k] = lp.force_over_r * dz;
          en[k] = lp.energy;
        }
      }
      if (!counted_.empty())
        for (std::size_t k = 0; k < n; ++k)
          if (counted_[pr[k].i] == 0) en[k] = 0.0;  // a zero changes no sum
      ExactSum& e = block_energy_[bi];
      e.clear();
      e.add_terms(std::span<double>(en, n));
    }
  }

  /// Serial, after the blocks: V, the blocks' exact sums merged.
  void sum_energy() {
    energy_.clear();
    for (const ExactSum& b : block_energy_) energy_.merge(b);
  }

  /// Bodies [b0, b1) sum their pairs (as i, then as j, in list order) into their force.
  void gather(std::size_t b0, std::size_t b1, BodyArrays& B) {
    const double* __restrict gx = gx_.data();
    const double* __restrict gy = gy_.data();
    const double* __restrict gz = gz_.data();
    const std::uint32_t* __restrict ifirst = i_first_.data();
    const std::uint32_t* __restrict jfirst = j_first_.data();
    const std::uint32_t* __restrict jpairs = j_pairs_.data();
    for (std::size_t i = b0; i < b1; ++i) {
      double ax = 0.0, ay = 0.0, az = 0.0;
      for (std::uint32_t p = ifirst[i]; p < ifirst[i + 1]; ++p) {
        ax += gx[p];
        ay += gy[p];
        az += gz[p];
      }
      for (std::uint32_t q = jfirst[i]; q < jfirst[i + 1]; ++q) {
        const std::uint32_t p = jpairs[q];
        ax -= gx[p];
        ay -= gy[p];
        az -= gz[p];
      }
      fx_[i] = ax;
      fy_[i] = ay;
      fz_[i] = az;
      B.fx[i] += ax;
      B.fy[i] += ay;
      B.fz[i] += az;
    }
  }

  /// Half of the trapezoid W += dt/2 (F(t) + F(t+dt)) . v(t+dt/2), called with the force before
  /// and after the evaluation (v is the kicked half-step velocity at both calls): each body's
  /// term dt/2 F . v added to the exact sum of the work (the counted bodies' alone where
  /// count_bodies named them), a block of bodies at a time (ExactSum::add_terms).
  void add_work_half(const BodyArrays& B, double dt) {
    const double h = 0.5 * dt;
    alignas(64) double w[block];
    for (std::size_t i0 = 0; i0 < B.size(); i0 += block) {
      const std::size_t m = std::min(block, B.size() - i0);
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i = i0 + k;
        w[k] = h * (fx_[i] * B.vx[i] + fy_[i] * B.vy[i] + fz_[i] * B.vz[i]);
      }
      if (!counted_.empty())
        for (std::size_t k = 0; k < m; ++k)
          if (counted_[i0 + k] == 0) w[k] = 0.0;  // a zero changes no sum
      work_.add_terms(std::span<double>(w, m));
    }
  }

  /// The long-range force on body b at the last evaluation [N].
  Eigen::Vector3d force(std::size_t b) const { return {fx_[b], fy_[b], fz_[b]}; }
  double energy() const { return energy_.value(); }  ///< V now [J]
  /// V - V(t0) + the work of the long-range forces on the bodies: the energy the cut-off's jumps
  /// made (0 for a potential continuous at its cut-off, to the integrator's accuracy) [J].
  double jumps() const { return jumps(energy(), work_.value()); }
  /// The same from V now and the work so far [J] (a decomposed run's, summed over its ranks).
  double jumps(double energy, double work) const { return energy - energy0_ + work; }
  /// At initialize(), after the first evaluation: V(t0) (this pass's, or `v0` [J]: the sum over
  /// the ranks of a decomposed run).
  void set_initial_energy() { energy0_ = energy(); }
  void set_initial_energy(double v0) { energy0_ = v0; }
  /// The counted pairs' V now and the counted bodies' work so far, as exact sums [J].
  const ExactSum& energy_sum() const noexcept { return energy_; }
  const ExactSum& work_sum() const noexcept { return work_; }
  double initial_energy() const noexcept { return energy0_; }  ///< V(t0) [J]
  /// A decomposed run's resume: V now and the work so far (a rank's share [J]), and body b's force
  /// at the last evaluation [N] (after start()).
  void restore_sums(ExactSum energy, ExactSum work) {
    energy_ = std::move(energy);
    work_ = std::move(work);
  }
  void set_force(std::size_t b, double x, double y, double z) {
    fx_[b] = x;
    fy_[b] = y;
    fz_[b] = z;
  }

  /// V now (its value) and the work (its canonical list: the exact sum, whatever formed it); a
  /// save puts each back from what it wrote too (the same exact values).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.state("own_pairs", own_pairs_);
    for (auto* v : {&fx_, &fy_, &fz_}) a.state("force", *v);
    double v = energy();
    a.state("energy", v);
    energy_ = ExactSum::from_terms(std::span<const double>(&v, 1));
    std::vector<double> w = work_.canonical();
    a.state("work", w);
    work_ = ExactSum::from_terms(w);
    a.state("energy", energy0_);
  }

 private:
  std::vector<BodyIndexPair> own_pairs_;
  AlignedVector<double> fx_, fy_, fz_;     ///< on each body at the last evaluation [N]
  AlignedVector<double> gx_, gy_, gz_;     ///< on body i of each listed pair [N]
  std::vector<ExactSum> block_energy_;     ///< [J] per block of pairs
  std::span<const std::uint8_t> counted_;  ///< count_bodies
  std::vector<std::uint32_t> i_first_, j_first_, j_pairs_, j_fill_;  ///< the pairs of each body
  bool groups_stale_ = true;  ///< the pair list changed since i_first_ ... were built
  ExactSum energy_;           ///< V now [J]
  ExactSum work_;             ///< work of the long-range forces on the bodies so far [J]
  double energy0_ = 0.0;      ///< V at t0 [J]
};

}  // namespace grains::detail
