// Continuation from another run's checkpoint (chute/dem/run_continuation.hpp).
#include "chute/dem/run_continuation.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem {
namespace fs = std::filesystem;

namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

double scene_attr(hid_t sg, const char* name, const std::string& path) {
  double v = 0;
  if (!h5::read_attr(sg, name, v))
    throw InputError("initial.run_file = \"" + path + "\": /scene has no attribute '" + name +
                     "' (not a chute run file, or a damaged one)");
  return v;
}

} // namespace

EngineState load_continuation(const Scene& scene, double dt, ContinuationSource& src) {
  const std::string& given = scene.run_file;
  std::error_code ec;
  if (!fs::is_regular_file(given, ec))
    throw InputError("initial.run_file = \"" + given + "\": no such file");
  src = {};
  src.path = fs::absolute(given).lexically_normal().string();
  const std::string where = "initial.run_file = \"" + given + "\"";
  // The summary reader gives clear errors for a file that is not a chute run file.
  const runfile::RunSummary sum = runfile::read_run_summary(src.path);
  src.state = sum.state;
  h5::Quiet quiet;
  h5::Handle f = h5::open_file(src.path, false);
  if (!h5::exists(f.id(), "checkpoint"))
    throw InputError(where + " has no /checkpoint (a summary export keeps none; continue from "
                             "the run file itself)");
  {
    h5::Handle sg = h5::open_group(f.id(), "scene");
    src.scene_toml = h5::read_text(sg.id(), "toml");
    src.stiffness = scene_attr(sg.id(), "stiffness", given);
    src.angle_deg = scene_attr(sg.id(), "angle_deg", given);
    const double L = scene_attr(sg.id(), "length", given);
    const double W = scene_attr(sg.id(), "width", given);
    long long periodic = 0;
    h5::read_attr(sg.id(), "periodic_y", periodic);
    if (L != scene.length || W != scene.width || (periodic != 0) != scene.periodic_y)
      throw InputError(
          where + " is a channel of length " + num(L) + ", width " +
          (periodic ? "periodic (y period " + num(W) + ")" : num(W)) + "; this scene's is length " +
          num(scene.length) + ", width " +
          (scene.periodic_y ? "periodic (y period " + num(scene.width) + ")" : num(scene.width)) +
          ": a continuation keeps the channel");
  }
  if (h5::exists(f.id(), "provenance")) {
    h5::Handle pg = h5::open_group(f.id(), "provenance");
    h5::read_attr(pg.id(), "code_version", src.code_version);
  }
  if (h5::exists(f.id(), "tripwire")) {
    h5::Handle tg = h5::open_group(f.id(), "tripwire");
    h5::read_attr(tg.id(), "reason", src.trip_reason);
  }
  if (auto before = read_continuation(f.id())) src.time_offset = before->time_offset;
  h5::Handle cg = h5::open_group(f.id(), "checkpoint");
  EngineState st;
  try {
    st = io::load_engine_state(cg.id());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  if (st.particles.size() != scene.grain_count())
    throw InputError(where + " holds " + std::to_string(st.particles.size()) +
                     " grains; this scene's holdup " + num(scene.holdup) + " makes " +
                     std::to_string(scene.grain_count()) + ": a continuation keeps the grains");
  // A list made for another skin is stale: without its build positions the first step
  // rebuilds it for this scene's skin (NeighbourList::needs_rebuild), carrying the springs.
  if (st.list.skin != scene.skin) st.list.x_at_rebuild.clear();
  src.time = st.time;
  src.step = static_cast<long long>(st.step);
  src.time_offset += st.time;
  // Two collision times of the new law, in steps.
  src.overlap_grace_steps = static_cast<long long>(std::ceil(2.0 * scene.steps_per_collision));
  if (!(dt > 0)) src.overlap_grace_steps = 0;
  st.step = 0;
  st.time = 0.0;
  return st;
}

void write_continuation(hid_t file, const ContinuationSource& s) {
  h5::Handle g = h5::create_group(file, "initial");
  h5::attr(g.id(), "run_file", s.path);
  h5::attr(g.id(), "state", s.state);
  h5::attr(g.id(), "code_version", s.code_version);
  h5::attr(g.id(), "trip_reason", s.trip_reason);
  h5::attr(g.id(), "time", s.time);
  h5::attr(g.id(), "step", s.step);
  h5::attr(g.id(), "stiffness", s.stiffness);
  h5::attr(g.id(), "angle_deg", s.angle_deg);
  h5::attr(g.id(), "time_offset", s.time_offset);
  h5::attr(g.id(), "overlap_grace_steps", s.overlap_grace_steps);
  h5::write_text(g.id(), "scene_toml", s.scene_toml);
}

std::optional<ContinuationSource> read_continuation(hid_t file) {
  if (!h5::exists(file, "initial")) return std::nullopt;
  h5::Handle g = h5::open_group(file, "initial");
  ContinuationSource s;
  if (!h5::read_attr(g.id(), "run_file", s.path) || !h5::read_attr(g.id(), "time", s.time) ||
      !h5::read_attr(g.id(), "time_offset", s.time_offset))
    throw InputError("/initial has no run_file, time or time_offset (damaged run file)");
  h5::read_attr(g.id(), "state", s.state);
  h5::read_attr(g.id(), "code_version", s.code_version);
  h5::read_attr(g.id(), "trip_reason", s.trip_reason);
  h5::read_attr(g.id(), "step", s.step);
  h5::read_attr(g.id(), "stiffness", s.stiffness);
  h5::read_attr(g.id(), "angle_deg", s.angle_deg);
  h5::read_attr(g.id(), "overlap_grace_steps", s.overlap_grace_steps);
  if (h5::exists(g.id(), "scene_toml")) s.scene_toml = h5::read_text(g.id(), "scene_toml");
  return s;
}

} // namespace chute::dem
