#pragma once
// Error policy: exceptions only at setup and I/O; hot loops are noexcept.
// The CLI maps InputError -> exit 2 (bad usage or input), RunError -> exit 1 (a failed run).
#include <sstream>
#include <stdexcept>
#include <string>

namespace chute {

/// Bad input: a scene key, a file, a command-line value. Message names key, value, allowed range.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A run that started and failed (tripwire, solver failure, fit that did not converge).
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// "key = value is out of range; allowed: range" in one place so every message reads alike.
inline std::string out_of_range_message(const std::string& key, const std::string& value,
                                        const std::string& allowed) {
  std::ostringstream os;
  os << key << " = " << value << " is out of range; allowed: " << allowed;
  return os.str();
}

} // namespace chute
