#pragma once
// Process-wide provenance recorded in every output file (command line, host, time).
#include <chrono>
#include <ctime>
#include <string>
#include <unistd.h>

namespace chute {

/// The command line that started this process; set once by main.
inline std::string& command_line() {
  static std::string line;
  return line;
}

inline std::string host_name() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/// ISO-8601 UTC timestamp, e.g. 2026-12-13T19:17:13Z.
inline std::string utc_now_iso() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

} // namespace chute
