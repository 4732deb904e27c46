// `chute dem info` (chute/dem/run_info.hpp): the summary (read_run_summary, which refuses
// foreign files clearly) and the driver's groups, each read only when present.
#include "chute/dem/run_info.hpp"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "chute/common/json.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
} // namespace

std::string run_info(const std::string& path, bool json) {
  const runfile::RunSummary s = runfile::read_run_summary(path); // clear errors, never a crash
  h5::Quiet quiet;
  h5::Handle f = h5::open_file(path, false);
  std::string scene_text, origin, code_version, start, end, trip_msg, interrupted;
  std::string engine = "chute", engine_version, engine_ranks; // older files: chute stepped them
  double t_ckpt = kNaN, dt = kNaN;
  long long grains = -1, snaps = 0, series = 0;
  if (h5::exists(f.id(), "scene")) {
    h5::Handle g = h5::open_group(f.id(), "scene");
    if (h5::exists(g.id(), "toml")) scene_text = h5::read_text(g.id(), "toml");
    h5::read_attr(g.id(), "origin", origin);
    h5::read_attr(g.id(), "grains", grains);
  }
  if (h5::exists(f.id(), "provenance")) {
    h5::Handle g = h5::open_group(f.id(), "provenance");
    h5::read_attr(g.id(), "code_version", code_version);
    h5::read_attr(g.id(), "start_time", start);
    h5::read_attr(g.id(), "end_time", end);
    h5::read_attr(g.id(), "engine", engine);
    h5::read_attr(g.id(), "engine_version", engine_version);
    h5::read_attr(g.id(), "engine_ranks", engine_ranks);
  }
  if (!engine_version.empty()) engine += " " + engine_version;
  if (!engine_ranks.empty()) engine += ", " + engine_ranks + " ranks";
  if (h5::exists(f.id(), "parameters")) {
    h5::Handle g = h5::open_group(f.id(), "parameters");
    h5::read_attr(g.id(), "dt", dt);
  }
  if (h5::exists(f.id(), "checkpoint")) {
    h5::Handle g = h5::open_group(f.id(), "checkpoint");
    h5::read_attr(g.id(), "time", t_ckpt);
    if (h5::exists(g.id(), "driver")) {
      h5::Handle d = h5::open_group(g.id(), "driver");
      h5::read_attr(d.id(), "interrupted_by", interrupted);
    }
  }
  if (h5::exists(f.id(), "tripwire")) {
    h5::Handle g = h5::open_group(f.id(), "tripwire");
    h5::read_attr(g.id(), "message", trip_msg);
  }
  if (h5::exists(f.id(), "particles/all/position/time"))
    snaps = static_cast<long long>(h5::read<double>(f.id(), "particles/all/position/time").size());
  if (h5::exists(f.id(), "observables/V_L/time"))
    series = static_cast<long long>(h5::read<double>(f.id(), "observables/V_L/time").size());

  std::ostringstream os;
  if (json) {
    os << "{\"path\": " << json_string(path)
       << ", \"format\": \"chute-run\", \"state\": " << json_string(s.state)
       << ", \"steady\": " << (s.steady ? "true" : "false")
       << ", \"steady_since\": " << json_number(s.steady_since)
       << ", \"regime\": " << json_string(s.regime)
       << ", \"regime_at_run\": " << json_string(s.regime_at_run)
       << ", \"regime_classified_by\": " << json_string(s.regime_classified_by)
       << ", \"duration\": " << json_number(s.duration) << ", \"holdup\": " << json_number(s.holdup)
       << ", \"angle_deg\": " << json_number(s.angle_deg)
       << ", \"length\": " << json_number(s.length) << ", \"width\": " << json_number(s.width)
       << ", \"grain_friction\": " << json_number(s.grain_friction)
       << ", \"wall_friction\": " << json_number(s.wall_friction)
       << ", \"stiffness\": " << json_number(s.stiffness) << ", \"grains\": " << grains
       << ", \"dt\": " << json_number(dt) << ", \"checkpoint_time\": " << json_number(t_ckpt)
       << ", \"snapshots\": " << snaps << ", \"series_samples\": " << series
       << ", \"engine\": " << json_string(engine)
       << ", \"code_version\": " << json_string(code_version)
       << ", \"start_time\": " << json_string(start) << ", \"end_time\": " << json_string(end)
       << ", \"interrupted_by\": " << json_string(interrupted)
       << ", \"tripwire\": " << json_string(trip_msg);
    for (const auto& [k, v] : s.scalars)
      os << ", " << json_string(k) << ": " << json_number(v.value) << ", "
         << json_string(k + "_stderr") << ": " << json_number(v.stderr_);
    os << ", \"scene_origin\": " << json_string(origin)
       << ", \"scene\": " << json_string(scene_text) << "}\n";
    return os.str();
  }
  os << std::setprecision(6);
  os << path << ": chute run, state " << s.state;
  if (!interrupted.empty() && s.state == "running")
    os << " (interrupted by " << interrupted << "; resume with chute dem run --resume " << path
       << ")";
  os << "\n  duration     " << s.duration << " (checkpoint at t = " << t_ckpt << ", dt = " << dt
     << ")\n"
     << "  steady       "
     << (s.steady ? "yes, since t = " + std::to_string(s.steady_since)
                  : std::string("no (not steady)"))
     << "\n  regime       " << s.regime
     << (s.regime_at_run.empty()
             ? std::string()
             : " (classified again at export; the run wrote " + s.regime_at_run + ")")
     << "\n  grains       " << grains << "\n  geometry     H = " << s.holdup
     << ", theta = " << s.angle_deg << " deg, L = " << s.length
     << ", W = " << (std::isfinite(s.width) ? std::to_string(s.width) : std::string("periodic"))
     << "\n  friction     grain " << s.grain_friction << ", wall " << s.wall_friction
     << "; stiffness " << s.stiffness << "\n  output       " << series << " series samples, "
     << snaps << " snapshots\n  engine       " << engine << "\n  code         " << code_version
     << ", " << start << " .. " << end << "\n";
  if (!trip_msg.empty()) os << "  tripwire     " << trip_msg << "\n";
  os << "  summary:\n";
  for (const auto& [k, v] : s.scalars) {
    os << "    " << std::left << std::setw(16) << k << " " << v.value;
    if (std::isfinite(v.stderr_)) os << " +- " << v.stderr_;
    os << "\n";
  }
  os << "  scene (" << origin << "):\n";
  std::istringstream in(scene_text);
  for (std::string line; std::getline(in, line);) os << "    " << line << "\n";
  return os.str();
}

} // namespace chute::dem
