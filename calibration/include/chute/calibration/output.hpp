#pragma once
// Reports of the calibration: human-readable text (with the paper's values alongside), JSON for
// scripts, and the TOML calibration file read by the reduced model (format in
// docs/calibration.md, "The calibration file").
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "chute/calibration/fits.hpp"

namespace chute::calibration {

/// Minimal JSON writer: objects, arrays, strings (escaped), numbers (17 significant digits;
/// non-finite numbers are written as null because JSON has no inf/NaN).
class Json {
public:
  Json& begin_object(const std::string& key = "");
  Json& end_object();
  Json& begin_array(const std::string& key = "");
  Json& end_array();
  Json& number(const std::string& key, double v);
  Json& integer(const std::string& key, long long v);
  Json& boolean(const std::string& key, bool v);
  Json& string(const std::string& key, const std::string& v);
  Json& numbers(const std::string& key, const std::vector<double>& v);
  Json& strings(const std::string& key, const std::vector<std::string>& v);
  Json& raw(const std::string& key, const std::string& json);
  std::string str() const { return out_; }
  static std::string quote(const std::string& s);
  static std::string num(double v);

private:
  void sep(const std::string& key);
  std::string out_;
  std::vector<bool> first_{true};
};

/// "ok", "not converged" or "not identifiable".
std::string status_word(const FitResult& r);

/// Paper values per parameter name for one fit (empty when the paper gives none).
using PaperValues = std::map<std::string, double>;
PaperValues paper_friction();
PaperValues paper_scaling();

/// Writes the fields of a fit into an open JSON object: <name>, <name>_stderr, <name>_fixed
/// for each parameter, chi2, chi2_dof, n_points, dof, status, gsl_status, reason, method,
/// iterations, condition_number, parameter_order, covariance (nested rows), residuals,
/// normalized_residuals, warnings, problems, paper.
void fit_to_json(Json& j, const FitResult& r, const PaperValues& paper);

/// Text report of one fit with the paper's values alongside.
void print_fit(std::ostream& os, const FitResult& r, const PaperValues& paper);
void print_skipped(std::ostream& os, const std::vector<SkippedInput>& skipped);

/// Provenance written into the calibration file.
struct Provenance {
  std::string code_version;
  std::string created;
  std::string command;
  std::vector<std::string> runs;
  static Provenance current(const std::vector<std::string>& inputs);
};

/// The TOML calibration file. Only usable fits (ok()) are written; the rest are listed in
/// comments so a reader falls back to its documented default. Returns the TOML text.
std::string calibration_toml(const Closures& c, const Provenance& prov);
/// Writes calibration_toml to path (atomically: a temporary file renamed into place). Throws
/// InputError when the file cannot be written.
void write_calibration_file(const std::string& path, const Closures& c, const Provenance& prov);
/// Writes a calibration file's text to path atomically (a temporary file renamed into place).
/// Throws InputError when it cannot be written.
void write_calibration_text(const std::string& path, const std::string& text);

} // namespace chute::calibration
