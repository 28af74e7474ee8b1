#pragma once
// How a step team splits the bodies among its threads (grains::parallel::Team, Simulation::step).
//
// Each thread owns one contiguous share of the bodies in every pass of a step (owner computes,
// docs/design.md "Threads"). Equal bodies are not equal work: the contact blocks dominate, bodies
// do not have equal contacts, and the same work costs more in some parts of the arrays than in
// others (measured: 50 % more per contact in the first half of a 30 000-triplet bed on the
// development machine, on whichever thread ran it; docs/performance.md). So the plan starts from
// a cost model (a weight per body) and corrects it by measurement: every few steps each thread's
// time for its share gives the cost per unit weight of that share, and the boundaries move so that
// the predicted costs are equal. Which thread runs which body never changes a result (the pieces
// of work do not depend on the split), so the measurement, noisy as it is, changes only speed.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace grains::parallel {

/// What one body owns of a step's work, for the weights of its shares: the sphere contacts
/// touching and the pairs listed with one of its spheres as sphere i, the long-range pairs listed
/// with it as body i.
struct BodyLoad {
  std::uint32_t touching = 0;
  std::uint64_t listed = 0;
  std::uint64_t long_range = 0;
};

class SharePlan {
 public:
  /// New weights (the lists changed): w(b) for bodies [0, n), in any unit.
  template <class Weight>
  void weigh(std::size_t n, Weight&& w) {
    cum_.assign(n + 1, 0);
    for (std::size_t b = 0; b < n; ++b) cum_[b + 1] = cum_[b] + static_cast<std::uint64_t>(w(b));
    if (!density_bounds_.empty() && density_bounds_.back() != n) forget();
  }
  std::size_t bodies() const noexcept { return cum_.empty() ? 0 : cum_.size() - 1; }

  /// Boundaries for `team` threads (bounds()[t] .. bounds()[t + 1] is thread t's share), on
  /// multiples of `align`, splitting the predicted cost evenly.
  void plan(int team, std::size_t align) {
    const std::size_t n = bodies(), T = static_cast<std::size_t>(team);
    bounds_.assign(T + 1, n);
    bounds_[0] = 0;
    const double total = cost(n);
    std::size_t b = 0;
    for (std::size_t t = 1; t < T; ++t) {
      const double target = total * static_cast<double>(t) / static_cast<double>(T);
      while (b < n && cost(std::min(n, b + align)) <= target) b += align;
      // The nearer of the two aligned boundaries around the target.
      const std::size_t next = std::min(n, b + align);
      if (b < n && next - b > 0 && cost(next) - target < target - cost(b)) b = next;
      bounds_[t] = std::min(n, b);
    }
  }
  const std::vector<std::size_t>& bounds() const noexcept { return bounds_; }

  /// The seconds each thread spent on its share since the last call, under bounds(): the cost
  /// per unit weight of each share for the next plan().
  void measured(const std::vector<double>& seconds) {
    if (bounds_.size() < 2 || seconds.size() + 1 < bounds_.size()) return;
    const std::size_t T = bounds_.size() - 1;
    double time = 0.0, weight = 0.0;
    for (std::size_t t = 0; t < T; ++t) {
      time += seconds[t];
      weight += static_cast<double>(cum_[bounds_[t + 1]] - cum_[bounds_[t]]);
    }
    if (!(time > 0.0) || !(weight > 0.0)) return;
    const double mean = time / weight;
    density_bounds_ = bounds_;
    density_.assign(T, mean);
    for (std::size_t t = 0; t < T; ++t) {
      const double w = static_cast<double>(cum_[bounds_[t + 1]] - cum_[bounds_[t]]);
      if (w > 0.0 && seconds[t] > 0.0) density_[t] = seconds[t] / w;
    }
  }
  /// Back to the weights alone.
  void forget() {
    density_.clear();
    density_bounds_.clear();
  }

 private:
  /// The predicted cost of bodies [0, b): weight times the measured cost per unit weight of the
  /// share each body was in when measured (the weight alone before any measurement).
  double cost(std::size_t b) const {
    if (density_.empty()) return static_cast<double>(cum_[b]);
    double c = 0.0;
    for (std::size_t s = 0; s < density_.size(); ++s) {
      const std::size_t lo = density_bounds_[s], hi = std::min(b, density_bounds_[s + 1]);
      if (hi > lo) c += density_[s] * static_cast<double>(cum_[hi] - cum_[lo]);
    }
    return c;
  }

  std::vector<std::uint64_t> cum_;           ///< [body + 1] the weights summed
  std::vector<std::size_t> bounds_;          ///< [thread + 1]
  std::vector<std::size_t> density_bounds_;  ///< the bounds the densities were measured under
  std::vector<double> density_;              ///< [share] measured seconds per unit weight
};

}  // namespace grains::parallel
