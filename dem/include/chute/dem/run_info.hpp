#pragma once
// `chute dem info`: what a run file holds, as text or JSON. Reads the file only (never a crash
// on a foreign or damaged one), so the reader fuzzer calls it in process.
#include <string>

namespace chute::dem {

/// The text or JSON description of a run file (throws InputError).
std::string run_info(const std::string& path, bool json);

} // namespace chute::dem
