#pragma once
// JSON scalars for `--json` outputs, written by hand (the project has no JSON library). NaN and
// inf print as null, so "absent" reads the same in every part.
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

namespace chute {

/// A number with `digits` significant digits (%.{digits}g), or null when not finite.
inline std::string json_number(double v, int digits = 12) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// A quoted, escaped string.
inline std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
    case '"': out += "\\\""; break;
    case '\\': out += "\\\\"; break;
    case '\n': out += "\\n"; break;
    case '\t': out += "\\t"; break;
    case '\r': out += "\\r"; break;
    default:
      if (c < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", c);
        out += buf;
      } else {
        out += static_cast<char>(c);
      }
    }
  }
  return out + "\"";
}

} // namespace chute
