#pragma once
// grains::ExactSum: the sum of a set of doubles, exact until one final rounding to nearest (ties
// to even), so that its value depends only on the set of terms: not on the order they come in,
// nor on how they are split among threads or ranks whose partial sums are merged. It is the
// reduction a decomposition must not change (docs/design.md, "Threads").
//
// The running sum is a nonoverlapping expansion: partials p_0, p_1, ... of increasing magnitude
// whose exact sum is the exact sum of the terms (Shewchuk, "Adaptive precision floating-point
// arithmetic and fast robust geometric predicates", Discrete Comput. Geom. 18, 305 (1997),
// Grow-Expansion with zero elimination). Adding x runs x through the partials: with |a| >= |b|,
// hi = fl(a + b) and lo = b - (hi - a) are exact (Dekker's Fast-Two-Sum: a + b = hi + lo), lo is
// kept where it is not zero and hi carried on. A merge adds the other sum's partials. value()
// rounds the expansion once: the largest partials are summed from the top while that is exact,
// and where the remainder is exactly half an ulp of the result, a next partial of the same sign
// means the exact sum lies beyond the half-way point, so the result is rounded away from it.
//
// Valid for finite terms whose partial sums do not overflow (|sum| < DBL_MAX at every carry, else
// std::overflow_error; SI energies of a DEM scene, near 1e-15 J, are far from it), under IEEE 754
// binary64 arithmetic with round to nearest: not under -ffast-math or x87 extended precision, which
// break Fast-Two-Sum. Non-finite terms are summed apart (an infinity, or NaN from opposite
// infinities or a NaN term) and then are the value. An empty sum, and one whose terms cancel
// exactly, is +0.0. The expansion's length does not grow with the number of terms: at most one
// partial per bit of the binary64 range, in practice a few (tests/core/test_exact_sum.cpp).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

namespace grains {

class ExactSum {
 public:
  ExactSum() = default;

  /// Adds one term.
  void add(double x) {
    if (!std::isfinite(x)) {
      special_ += x;
      return;
    }
    std::size_t kept = 0;
    for (double y : partials_) {
      if (std::abs(x) < std::abs(y)) std::swap(x, y);
      const double hi = x + y;
      if (!std::isfinite(hi))
        throw std::overflow_error(
            "grains::ExactSum: a partial sum overflowed (|sum| > DBL_MAX); scale the terms");
      const double lo = y - (hi - x);
      if (lo != 0.0) partials_[kept++] = lo;
      x = hi;
    }
    partials_.resize(kept);
    if (x != 0.0) partials_.push_back(x);
  }
  ExactSum& operator+=(double x) {
    add(x);
    return *this;
  }
  /// Adds every term of `other` (its exact sum): the merge of two threads' or ranks' sums.
  void merge(const ExactSum& other) {
    for (double p : other.partials_) add(p);
    special_ += other.special_;
  }
  ExactSum& operator+=(const ExactSum& other) {
    merge(other);
    return *this;
  }

  /// The exact sum rounded to the nearest double (ties to even).
  double value() const {
    if (special_ != 0.0) return special_;  // also NaN
    std::size_t n = partials_.size();
    if (n == 0) return 0.0;
    double hi = partials_[--n];
    double lo = 0.0;
    while (n > 0) {
      const double x = hi;
      const double y = partials_[--n];
      hi = x + y;
      lo = y - (hi - x);
      if (lo != 0.0) break;
    }
    // hi + lo is exact and the partials below index n are smaller than half an ulp of lo. Where
    // lo is exactly half an ulp of hi, x + y rounded to even; a further partial of lo's sign
    // makes the exact sum larger in magnitude than the half-way point: round away from hi.
    if (n > 0 && ((lo < 0.0 && partials_[n - 1] < 0.0) || (lo > 0.0 && partials_[n - 1] > 0.0))) {
      const double y = 2.0 * lo;
      const double x = hi + y;
      if (y == x - hi) hi = x;
    }
    return hi;
  }

  /// The expansion (increasing magnitude, nonoverlapping, no zero) and the non-finite part: what
  /// a rank sends for a merge elsewhere (from_parts rebuilds the sum).
  std::span<const double> partials() const noexcept { return partials_; }
  double non_finite() const noexcept { return special_; }
  /// A sum from another's partials() and non_finite(), e.g. received from another rank.
  static ExactSum from_parts(std::span<const double> partials, double non_finite = 0.0) {
    ExactSum s = from_terms(partials);
    s.special_ = non_finite;
    return s;
  }

  /// Adds every one of `terms`, exactly, in a few passes over them instead of one carry through
  /// the expansion per term; the terms are its scratch and are left zero. Each pass takes
  /// sigma = 2^k >= 2 n max|t|: with Dekker's Fast-Two-Sum of sigma and t (|sigma| >= |t|),
  /// q = (sigma + t) - sigma and t - q are exact, every q is a multiple of ulp(sigma) / 2 of
  /// magnitude below sigma / (2 n) + ulp(sigma), so that their sum is exact in any order (below
  /// sigma: 53 bits of ulp(sigma) / 2), and is added as one term; the rests t - q are at most
  /// half an ulp of sigma: about 52 - log2(2n) bits less than the terms, so terms within a few
  /// binades of each other take one pass or two (Rump, Ogita and Oishi, "Accurate floating-point
  /// summation part I", SIAM J. Sci. Comput. 31, 189 (2008), ExtractVector). A pass's loop has no
  /// carried rounding and vectorises. Non-finite terms, terms so large that sigma would overflow
  /// and terms below 2^-959 are added one by one (add). The value is the one add() would give.
  void add_terms(std::span<double> terms) {
    const std::size_t n = terms.size();
    double* __restrict t = terms.data();
    constexpr std::size_t lanes = 8;  // independent sums of the q's (each exact)
    constexpr std::uint64_t magnitude = ~(std::uint64_t{1} << 63), infinite = 0x7ffULL << 52;
    int log_n = 0;  // ceil(log2 n)
    while ((std::size_t{1} << log_n) < n) ++log_n;
    for (;;) {
      // The largest |t| as its bits (they order as the magnitudes do; an exponent field of all
      // ones is an infinity or NaN).
      std::uint64_t most = 0;
      for (std::size_t i = 0; i < n; ++i)
        most = std::max(most, std::bit_cast<std::uint64_t>(t[i]) & magnitude);
      if (most == 0) return;
      const int e = std::max(1, static_cast<int>(most >> 52)) - 1022;  // max |t| < 2^e
      const int k = e + 1 + log_n;                                     // 2^k >= 2 n max |t|
      // One by one where a term is not finite, sigma would overflow, or the terms come near the
      // subnormal range (below 2^-959), where a pass could no longer shrink the rests.
      if (most >= infinite || k > 1000 || (most >> 52) < 64) {
        for (std::size_t i = 0; i < n; ++i) {
          add(t[i]);
          t[i] = 0.0;
        }
        return;
      }
      const double sigma = std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
      double tau[lanes] = {};
      const std::size_t whole = n / lanes * lanes;
      for (std::size_t i = 0; i < whole; i += lanes)
        for (std::size_t l = 0; l < lanes; ++l) {
          const double q = (sigma + t[i + l]) - sigma;
          t[i + l] -= q;
          tau[l] += q;
        }
      for (std::size_t i = whole; i < n; ++i) {
        const double q = (sigma + t[i]) - sigma;
        t[i] -= q;
        tau[0] += q;
      }
      double total = 0.0;
      for (const double q : tau) total += q;  // exact: every partial sum is below sigma
      add(total);
    }
  }

  /// Back to the empty sum (+0), keeping the room of the expansion.
  void clear() noexcept {
    partials_.clear();
    special_ = 0.0;
  }

  /// The exact sum as a canonical list of doubles, decreasing in magnitude: the sum rounded, then
  /// the rest rounded, and so on until nothing is left (an empty list for +0; the non-finite part
  /// alone where there is one). It depends only on the exact value, not on how the terms came in
  /// or were merged: what a checkpoint writes, so that its bytes are the same whichever rank count
  /// or thread count formed the sum. from_terms(canonical()) is the same exact sum.
  std::vector<double> canonical() const {
    if (special_ != 0.0) return {special_};  // also NaN
    std::vector<double> out;
    ExactSum rest = *this;
    for (double v = rest.value(); v != 0.0; v = rest.value()) {
      out.push_back(v);
      rest.add(-v);  // exact: the rest is the exact sum less v
    }
    return out;
  }
  /// The sum of `terms` (e.g. a canonical() list read back).
  static ExactSum from_terms(std::span<const double> terms) {
    ExactSum s;
    for (double x : terms) s.add(x);
    return s;
  }

 private:
  std::vector<double> partials_;  ///< the expansion, increasing magnitude [the terms' unit]
  double special_ = 0.0;          ///< the sum of the non-finite terms (0 when there are none)
};

/// The exact sum of `terms`, rounded once (ExactSum).
inline double exact_sum(std::span<const double> terms) {
  return ExactSum::from_terms(terms).value();
}

}  // namespace grains
