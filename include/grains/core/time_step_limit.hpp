#pragma once
// What a policy tolerates as a time step, and the error the simulation raises when it is exceeded.
#include <grains/core/message_number.hpp>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace grains {

/// The largest time step one physical term tolerates, with the term named for error messages.
struct TimeStepLimit {
  std::string term;                                         ///< e.g. "Hertz contact duration / 20"
  double max_dt = std::numeric_limits<double>::infinity();  ///< [s] largest safe step
  std::string detail;  ///< the values that set it, for the message
};

/// Thrown when a time step exceeds what some policy tolerates; names the limiting term.
class UnsafeTimeStep : public std::runtime_error {
 public:
  UnsafeTimeStep(double dt, const TimeStepLimit& limit)
      : std::runtime_error(make_message(dt, limit)), dt_(dt), limit_(limit) {}
  double dt() const noexcept { return dt_; }  ///< [s] the refused step
  const TimeStepLimit& limit() const noexcept { return limit_; }

 private:
  [[gnu::cold]] static std::string make_message(double dt, const TimeStepLimit& limit) {
    std::ostringstream os;
    os.precision(4);
    os << "unsafe time step dt = " << dt << " s: limited by " << limit.term << " (" << limit.detail
       << "); use dt <= " << limit.max_dt << " s";
    return os.str();
  }
  double dt_;
  TimeStepLimit limit_;
};

/// Thrown when an impact lies outside what a contact law models (no time step cures it): names
/// the quantity, its value and the law's limit.
class ImpactBeyondModel : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The tighter of two limits. A limit that is not a number (parameters that overflow) wins, so
/// that it is reported rather than skipped by the comparison.
inline const TimeStepLimit& tighter(const TimeStepLimit& a, const TimeStepLimit& b) noexcept {
  if (a.max_dt != a.max_dt) return a;
  return !(b.max_dt >= a.max_dt) ? b : a;
}

/// Throws std::invalid_argument when `limit` is not a positive step: the parameters behind its
/// term are outside what double precision resolves (an overflow gives NaN, an underflow 0).
inline void require_resolvable(const TimeStepLimit& limit, const std::string& who) {
  if (!(limit.max_dt > 0.0))
    throw std::invalid_argument(
        who + ": the largest safe step, set by " + limit.term + " (" + limit.detail + "), is " +
        message_number(limit.max_dt) +
        " s: no double-precision step resolves it; change the parameters that set it");
}

}  // namespace grains
