#pragma once
// Reports of `chute calibrate rheology`: text, JSON, and the calibration file with the
// [rheology] table that the transverse model reads (continuum/src/calibration.cpp).
#include <ostream>
#include <string>

#include "chute/calibration/output.hpp"
#include "chute/calibration/rheology.hpp"

namespace chute::calibration {

/// The fit next to the transverse model's defaults (Jop et al. 2006), the phi(I) line, the
/// selection of cells, the per-region table and the skipped runs.
void print_rheology(std::ostream& os, const RheologyResult& r, const RheologyOptions& o);

/// The report as the fields of an open JSON object (per-cell residuals left out).
void rheology_to_json(Json& j, const RheologyResult& r, const RheologyOptions& o);

/// The calibration file: the header every calibration file has and [rheology] with mu_s, mu_2,
/// i0 (the only keys the reader accepts there); the errors, the phi(I) line and the regions as
/// comments. Throws InputError when r is not writable().
std::string rheology_toml(const RheologyResult& r, const Provenance& prov);
/// Writes rheology_toml atomically (a temporary file renamed into place).
void write_rheology_file(const std::string& path, const RheologyResult& r, const Provenance& prov);

} // namespace chute::calibration
