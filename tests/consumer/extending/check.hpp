// A check for the examples: prints what was compared and counts failures.
#pragma once
#include <cmath>
#include <cstdio>

inline int failures = 0;

/// |got - want| <= rel |want|, printed.
inline void check_close(const char* what, double got, double want, double rel) {
  const bool ok = std::abs(got - want) <= rel * std::abs(want);
  std::printf("%s %s: %.9g, expected %.9g (within %g)\n", ok ? "ok  " : "FAIL", what, got, want,
              rel);
  if (!ok) ++failures;
}
