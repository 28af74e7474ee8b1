#pragma once
// Uniform-bin histogram for the force-ratio distributions (and any other sampled quantity).
// Bins [lo + k w, lo + (k+1) w), the last one closed at hi; values outside [lo, hi] are counted in
// underflow / overflow, never folded into the edge bins.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <grains/core/message_number.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

class Histogram {
 public:
  /// `bins` (> 0) uniform bins over [lo, hi] (finite, lo < hi), in the unit of the data.
  Histogram(double lo, double hi, std::size_t bins) : lo_(lo), hi_(hi), counts_(bins, 0.0) {
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
      throw std::invalid_argument("grains::analysis::Histogram: range [" + message_number(lo) +
                                  ", " + message_number(hi) +
                                  "] is invalid; it needs finite lo < hi");
    if (bins == 0)
      throw std::invalid_argument("grains::analysis::Histogram: bins = 0; ask for at least one");
    inv_width_ = static_cast<double>(bins) / (hi - lo);
  }

  /// Adds weight w at value v; throws std::invalid_argument on NaN (a NaN sample is a bug
  /// upstream).
  void add(double v, double w = 1.0) {
    if (std::isnan(v))
      throw std::invalid_argument("grains::analysis::Histogram::add: value is NaN");
    if (v < lo_) {
      underflow_ += w;
    } else if (v > hi_) {
      overflow_ += w;
    } else {
      const auto k = std::min(counts_.size() - 1, static_cast<std::size_t>((v - lo_) * inv_width_));
      counts_[k] += w;
    }
  }
  void add(std::span<const double> values) {
    for (const double v : values) add(v);
  }

  std::size_t bins() const noexcept { return counts_.size(); }
  double lo() const noexcept { return lo_; }
  double hi() const noexcept { return hi_; }
  double bin_width() const noexcept { return (hi_ - lo_) / static_cast<double>(counts_.size()); }
  double bin_lo(std::size_t k) const noexcept { return lo_ + static_cast<double>(k) * bin_width(); }
  double bin_center(std::size_t k) const noexcept { return bin_lo(k) + 0.5 * bin_width(); }
  const std::vector<double>& counts() const noexcept { return counts_; }
  double underflow() const noexcept { return underflow_; }
  double overflow() const noexcept { return overflow_; }
  /// Sum of the weights inside [lo, hi].
  double total() const noexcept {
    double t = 0.0;
    for (const double c : counts_) t += c;
    return t;
  }
  /// Probability density of bin k: count / (total in range x bin width) [1/unit]; 0 when empty.
  double density(std::size_t k) const noexcept {
    const double t = total();
    return t > 0.0 ? counts_[k] / (t * bin_width()) : 0.0;
  }

 private:
  double lo_, hi_, inv_width_ = 0.0;
  std::vector<double> counts_;
  double underflow_ = 0.0, overflow_ = 0.0;
};

/// Histogram of `values` over [0, max(values)] (the force ratios are >= 0), `bins` bins; a range
/// of [0, 1] when every value is 0 or there are none. Throws on a negative or NaN value.
inline Histogram histogram_from_zero(std::span<const double> values, std::size_t bins) {
  double hi = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!(values[i] >= 0.0) || !std::isfinite(values[i]))
      throw std::invalid_argument("grains::analysis::histogram_from_zero: value " +
                                  std::to_string(i) + " = " + message_number(values[i]) +
                                  " is not finite and >= 0");
    hi = std::max(hi, values[i]);
  }
  Histogram h(0.0, hi > 0.0 ? hi : 1.0, bins);
  h.add(values);
  return h;
}

}  // namespace grains::analysis
