#pragma once
// The tools' --json output: a number as JSON writes it (null for a value that is not finite;
// 10 significant digits) and a quoted string.
#include <cmath>
#include <cstdio>
#include <string>

namespace grains::tools {

inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

inline std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace grains::tools
