#pragma once
// Numbers in error messages.
#include <sstream>
#include <string>

namespace grains {

/// A value for a message: `digits` significant digits, %g style (never std::to_string's fixed six
/// decimals, which print -1e-9 as "-0.000000" and 1.5e-7 m as "0.000000"). Cold, as every
/// message builder: it runs on error paths and costs compile time, not run time.
[[gnu::cold]] inline std::string message_number(double v, int digits = 4) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace grains
