// `chute dem export-lammps` (chute/dem/lammps_bridge.hpp): a scene as a LAMMPS input folder.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/common/provenance.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/lammps_bridge.hpp"
#include "chute/dem/lammps_data.hpp"
#include "chute/dem/simulation.hpp"
#include "lammps_bridge_internal.hpp"
#include "run_driver.hpp"

namespace chute::dem {

namespace fs = std::filesystem;

std::vector<LammpsDifference> lammps_differences(const Scene& s) {
  std::vector<LammpsDifference> d;
  if (s.limit_damping)
    d.push_back({"wall_limit_damping", "contact.limit_damping",
                 "contact.limit_damping = true: LAMMPS " + std::string(kLammpsTarget) +
                     " has limit_damping for pair gran/hooke/history but not for fix wall/gran, "
                     "so at a wall contact's end its dashpot may pull the grain (F_n < 0), which "
                     "chute's does not; pairs are identical. Exact for every wall only with "
                     "contact.limit_damping = false",
                 true});
  if (s.mode != "duration")
    d.push_back({"mode", "run.mode",
                 "run.mode = \"" + s.mode +
                     "\": LAMMPS runs a fixed number of steps and cannot stop at chute's steady "
                     "state; allowed: \"duration\" (set run.duration)",
                 false});
  if (!s.run_file.empty())
    d.push_back({"continuation", "initial.run_file",
                 "initial.run_file = \"" + s.run_file +
                     "\": a continuation carries chute's contact springs, which a LAMMPS data "
                     "file cannot hold; allowed: unset (the scene's packing or "
                     "initial.lammps_data)",
                 false});
  if (s.wants("energy_ledger"))
    d.push_back({"energy_ledger", "output.diagnostics",
                 "output.diagnostics contains \"energy_ledger\": it needs the energy each step "
                 "dissipates, which LAMMPS does not dump; allowed: the list without it",
                 false});
  return d;
}

namespace {

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string toml_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out.flush()) throw InputError("export-lammps: cannot write '" + p.string() + "'");
}

} // namespace

namespace lammps {

Schedule schedule_of(const Scene& s, double dt) {
  Schedule c;
  c.dt = dt;
  c.end_step = static_cast<std::uint64_t>(std::llround(s.duration / dt));
  c.series_every = driver::steps_of(s.series_interval, dt);
  c.sample_every = driver::steps_of(s.sample_interval, dt);
  c.snapshot_every = driver::steps_of(s.snapshot_interval, dt);
  const std::uint64_t avg = driver::steps_of(s.average_window, dt);
  c.average_start = c.end_step > avg ? c.end_step - avg : 0;
  c.checkpoint_every = s.checkpoint_interval > 0 ? driver::steps_of(s.checkpoint_interval, dt) : 0;
  return c;
}

bool Schedule::measures(std::uint64_t k) const {
  return k == end_step || k % series_every == 0 ||
         (k > average_start && (k - average_start) % sample_every == 0) ||
         (snapshot_every && k % snapshot_every == 0);
}

} // namespace lammps

LammpsExportReport export_lammps(const Scene& s, const std::string& dir_name,
                                 const LammpsExportOptions& o) {
  for (const auto& a : o.accept) {
    bool known = false;
    for (const auto& d : lammps_differences(s)) known = known || (d.name == a && d.acceptable);
    if (!known)
      throw InputError("--accept " + a +
                       ": not a difference of this scene; its acceptable ones: " + [&] {
                         std::string l;
                         for (const auto& d : lammps_differences(s))
                           if (d.acceptable) l += (l.empty() ? "" : ", ") + d.name;
                         return l.empty() ? std::string("none") : l;
                       }());
  }
  std::vector<std::string> accepted;
  for (const auto& d : lammps_differences(s)) {
    const bool ok =
        d.acceptable && std::find(o.accept.begin(), o.accept.end(), d.name) != o.accept.end();
    if (ok) {
      accepted.push_back(d.name + ": " + d.message);
      continue;
    }
    throw InputError(s.origin + ": " + d.key + ": not exported to LAMMPS. " + d.message +
                     (d.acceptable ? ". To export anyway with this difference: --accept " + d.name
                                   : std::string()));
  }
  const fs::path dir(dir_name);
  const char* names[] = {lammps::kInput,       lammps::kData,        lammps::kSteps,
                         lammps::kScene,       lammps::kManifest,    lammps::kDump,
                         lammps::kPairs,       lammps::kInfo,        lammps::kResumeInput,
                         lammps::kRestarts[0], lammps::kRestarts[1]};
  if (!o.overwrite)
    for (const char* n : names)
      if (fs::exists(dir / n))
        throw InputError("export-lammps: '" + (dir / n).string() +
                         "' exists; choose another folder or pass --overwrite");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError("export-lammps: cannot create '" + dir.string() + "': " + ec.message());
  for (const char* n : {lammps::kDump, lammps::kPairs, lammps::kInfo, "log.lammps",
                        lammps::kRestarts[0], lammps::kRestarts[1]})
    fs::remove(dir / n, ec); // a stale run's output
  for (int k = 1; fs::exists(dir / ("log.lammps." + std::to_string(k))); ++k)
    fs::remove(dir / ("log.lammps." + std::to_string(k)), ec);

  const DerivedContacts c = derive_contacts(s);
  Particles p = initial_particles(s);
  // LAMMPS atom ids start at 1, a generated packing's at 0: shifted here, back on import.
  std::int64_t id_offset = 0;
  for (std::int64_t id : p.id) id_offset = std::max(id_offset, 1 - id);
  for (std::int64_t& id : p.id) id += id_offset;
  const lammps::Schedule sch = lammps::schedule_of(s, c.dt);
  LammpsExportReport r;
  r.dir = dir.string();
  r.accepted = accepted;
  r.grains = p.size();
  r.steps = sch.end_step;
  r.dt = c.dt;

  // The packing: the box spans the channel; z is shrink-wrapped above the base (boundary m).
  double ztop = 1.0;
  for (std::size_t i = 0; i < p.size(); ++i) ztop = std::max(ztop, p.x[i].z + p.r[i]);
  LammpsBox box{0.0, s.length, 0.0, s.width, 0.0, ztop + 1.0};
  write_lammps_data((dir / lammps::kData).string(), p, box, "chute scene " + s.origin);

  // The steps to dump after step 0 (which `first yes` writes), then one past the end: LAMMPS
  // reads the next line after each dump and stops with an error at the end of the file.
  {
    std::ostringstream os;
    r.frames = 1;
    for (std::uint64_t k = 1; k <= sch.end_step; ++k)
      if (sch.measures(k)) {
        os << k << '\n';
        ++r.frames;
      }
    os << sch.end_step + 1 << '\n';
    write_text(dir / lammps::kSteps, os.str());
  }
  write_text(dir / lammps::kScene, s.toml_text);

  const ContactCoefficients& g = c.grain;
  const ContactCoefficients& w = c.wall;
  auto wall_fix = [&](const char* id, const std::string& plane) {
    return std::string("fix ") + id + " all wall/gran hooke/history " + num(w.kn) + " " +
           num(w.kt) + " " + num(w.gamma_n) + " " + num(w.gamma_t) + " " + num(w.mu) + " 1 " +
           plane + " contacts\n";
  };
  std::ostringstream in;
  in << "# chute scene " << s.origin << " for LAMMPS " << kLammpsTarget << ", written by chute "
     << kVersion << " (" << kGitVersion << ") `chute dem export-lammps`.\n"
     << "# Run in this folder: lmp -in " << lammps::kInput << "   or   mpirun -np K lmp -in "
     << lammps::kInput << "\n"
     << "# then: chute dem import-lammps . -o RUN.h5\n"
     << "# Contact constants are chute's derived ones (run file /parameters), in the conventions\n"
     << "# both codes share: F_n = k_n delta - m_eff gamma_n v_n, F_t = -k_t xi - m_eff gamma_t "
        "v_t,\n"
     << "# |F_t| <= mu F_n; m_eff = m_i m_j/(m_i + m_j) for pairs, m_i at a wall.\n"
     << "#   grain-grain: k_n " << num(g.kn) << ", k_t " << num(g.kt) << ", gamma_n "
     << num(g.gamma_n) << ", gamma_t " << num(g.gamma_t) << ", mu " << num(g.mu) << "\n"
     << "#   grain-wall:  k_n " << num(w.kn) << ", k_t " << num(w.kt) << ", gamma_n "
     << num(w.gamma_n) << ", gamma_t " << num(w.gamma_t) << ", mu " << num(w.mu) << "\n";
  for (const auto& a : accepted) in << "# ACCEPTED DIFFERENCE (--accept) " << a << "\n";
  // Ranks split the channel along x and y only: the grains lie stratified by gravity, so a
  // split in z (LAMMPS's choice once a dilute bed is taller than wide) leaves one rank almost
  // every grain (bench/results/2026-12-22-lammps-dilated.md: 2 ranks no faster than 1).
  static constexpr const char* kProcessors = "processors      * * 1\n";
  // The start: a fresh run reads the packing; a resumed one its restart, which holds the box,
  // the grains, the pair style with its springs and the walls' springs (restored when their
  // fixes are given again under the same ids), not the neighbour and comm settings.
  std::ostringstream resume;
  resume << in.str() << "# Resumes from a restart: lmp -in " << lammps::kResumeInput
         << " -var restart FILE -var first_segment K (chute dem run-lammps does this)\n"
         << "atom_modify     map array\n"
         << kProcessors
         << "read_restart    ${restart}\n"
         << "comm_modify     vel yes\n";
  in << "units           lj\n"
     << "atom_style      sphere\n"
     << "atom_modify     map array\n"
     << "boundary        p " << (s.periodic_y ? "p" : "f") << " m\n"
     << "comm_modify     vel yes\n"
     << kProcessors
     << "read_data       " << lammps::kData << "\n"
     << "pair_style      gran/hooke/history " << num(g.kn) << " " << num(g.kt) << " "
     << num(g.gamma_n) << " " << num(g.gamma_t) << " " << num(g.mu) << " 1"
     << (s.limit_damping ? " limit_damping" : "") << "\n"
     << "pair_coeff      * *\n";
  // The next step the schedule measures after `step` (Schedule::measures), in LAMMPS's
  // equal-style arithmetic, exact for steps below 2^53. This LAMMPS has no ternary() and its
  // min() reduces a vector: "c ? x : y" is c*x + (1-c)*y with a comparison c of 0 or 1.
  std::ostringstream frame_vars;
  {
    const auto S = std::to_string(sch.series_every), A = std::to_string(sch.average_start),
               m = std::to_string(sch.sample_every), E = std::to_string(sch.end_step);
    auto var = [&](const std::string& name, const std::string& formula) {
      frame_vars << "variable        " << name << " equal \"" << formula << "\"\n";
    };
    auto pick = [](const std::string& c, const std::string& x, const std::string& y) {
      return "(" + c + ")*(" + x + ")+(1-(" + c + "))*(" + y + ")";
    };
    auto min = [&](const std::string& a, const std::string& b) { return pick(a + "<" + b, a, b); };
    var("next_series", "(floor(step/" + S + ")+1)*" + S);
    var("next_sample",
        pick("step<" + A, A + "+" + m, A + "+(floor((step-" + A + ")/" + m + ")+1)*" + m));
    var("next_end", pick("step<" + E, E, E + "+1"));
    std::string next = min(min("v_next_series", "v_next_sample"), "v_next_end");
    if (sch.snapshot_every) {
      const auto P = std::to_string(sch.snapshot_every);
      var("next_snapshot", "(floor(step/" + P + ")+1)*" + P);
      next = min(next, "v_next_snapshot");
    }
    var("next_frame", next);
  }
  // The rest is the same for both but for the start and whether the dumps are appended to.
  auto rest = [&](std::ostringstream& os, bool resumed) {
    const char* first = resumed ? " first no append yes" : " first yes";
    os << "# One fix per wall: its own springs and its own force (chute keeps both per wall).\n"
       << wall_fix("base", "zplane 0.0 NULL");
    if (!s.periodic_y)
      os << wall_fix("wall_lo", "yplane 0.0 NULL")
         << wall_fix("wall_hi", "yplane NULL " + num(s.width));
    os << "fix             gravity all gravity 1.0 vector " << num(std::sin(s.angle)) << " 0.0 "
       << num(-std::cos(s.angle)) << "\n"
       << "fix             integrate all nve/sphere\n"
       << "timestep        " << num(c.dt) << "\n"
       << "neighbor        " << num(s.skin) << " bin\n"
       << "neigh_modify    delay 0 every 1 check yes\n"
       << "thermo_modify   lost error\n"
       << "info            configuration communication out overwrite " << lammps::kInfo << "\n"
       << "# Dumps on the steps chute measures (" << lammps::kSteps
       << "), computed from the step (a run in segments evaluates it again at each start): the\n"
       << "# next series step, diagnostic sample (after the averaging window opens at "
       << sch.average_start << "),\n# snapshot or the last step"
       << (resumed ? "; appended after the restart's step.\n" : ", step 0 included.\n")
       << frame_vars.str()
       << "dump            grains all custom 1 " << lammps::kDump
       << " id radius mass x y z vx vy vz omegax omegay omegaz ix iy";
    for (const char* wall : {"base", "wall_lo", "wall_hi"}) {
      if (s.periodic_y && std::string(wall) != "base") continue;
      for (int q = 1; q <= 7; ++q) os << " f_" << wall << "[" << q << "]";
    }
    os << "\n"
       << "dump_modify     grains every v_next_frame" << first << " sort id format float %.17g\n";
    if (s.wants("fields")) // the contact stress: every touching pair's force on its first grain
      os << "# Every touching pair (r < r_i + r_j): its grains and the force on the first, normal\n"
         << "# (fx fy fz) and tangential (p1 p2 p3, pair gran's single() extras). single() "
            "evaluates\n"
         << "# the dashpot with the end-of-step velocities, the step used the half-step ones: "
            "the\n"
         << "# dumped force differs from the applied one by O(gamma_n dt) of its dashpot part.\n"
         << "compute         contact_ids all property/local patom1 patom2 cutoff radius\n"
         << "compute         contact_forces all pair/local fx fy fz p1 p2 p3 cutoff radius\n"
         << "dump            pairs all local 1 " << lammps::kPairs
         << " c_contact_ids[1] c_contact_ids[2] c_contact_forces[1] c_contact_forces[2]"
            " c_contact_forces[3] c_contact_forces[4] c_contact_forces[5] c_contact_forces[6]\n"
         << "dump_modify     pairs every v_next_frame" << first << " format float %.17g\n";
    os << "thermo_style    custom step atoms ke cpu\n"
       << "thermo          " << sch.series_every << "\n";
    if (!sch.checkpoint_every) {
      os << "run             " << sch.end_step << "\n";
      return;
    }
    // Segments of run.checkpoint_interval, each ended by a restart, to the two files in turn
    // (one is whole while the other is written). A resumed run starts a segment as the
    // uninterrupted one does (a setup from the restart's state), so the two step alike.
    const std::uint64_t segments =
        (sch.end_step + sch.checkpoint_every - 1) / sch.checkpoint_every;
    os << "# Segments of " << sch.checkpoint_every << " steps (run.checkpoint_interval), a "
       << "restart after each, to " << lammps::kRestarts[0] << " and " << lammps::kRestarts[1]
       << " in turn.\n"
       << "variable        segment loop " << (resumed ? "${first_segment}" : "1") << " "
       << segments << "\n"
       << "label           segment_loop\n"
       << "variable        segment_end equal \"(v_segment*" << sch.checkpoint_every << "<"
       << sch.end_step << ")*v_segment*" << sch.checkpoint_every << "+(v_segment*"
       << sch.checkpoint_every << ">=" << sch.end_step << ")*" << sch.end_step << "\"\n"
       << "run             ${segment_end} upto\n"
       << "if              \"$(v_segment%2) == 1\" then \"write_restart " << lammps::kRestarts[0]
       << "\" else \"write_restart " << lammps::kRestarts[1] << "\"\n"
       << "next            segment\n"
       << "jump            SELF segment_loop\n";
  };
  rest(in, false);
  rest(resume, true);
  write_text(dir / lammps::kInput, in.str());
  if (sch.checkpoint_every) write_text(dir / lammps::kResumeInput, resume.str());

  std::ostringstream m;
  m << "# chute dem export-lammps: what chute dem import-lammps reads back with the dumps.\n"
    << "[export]\n"
    << "format = " << lammps::kFormatVersion << "\n"
    << "chute_version = " << toml_string(kVersion) << "\n"
    << "code_version = " << toml_string(kGitVersion) << "\n"
    << "command_line = " << toml_string(command_line()) << "\n"
    << "host = " << toml_string(host_name()) << "\n"
    << "time = " << toml_string(utc_now_iso()) << "\n"
    << "scene_origin = " << toml_string(s.origin) << "\n"
    << "lammps_target = " << toml_string(kLammpsTarget) << "\n"
    << "grains = " << p.size() << "\n"
    << "id_offset = " << id_offset << " # LAMMPS atom id = chute grain id + id_offset\n"
    << "accepted_differences = [";
  for (std::size_t i = 0; i < accepted.size(); ++i)
    m << (i ? ", " : "") << toml_string(accepted[i]);
  m << "]\n\n[schedule]\n"
    << "dt = " << num(c.dt) << "\n"
    << "end_step = " << sch.end_step << "\n"
    << "series_every = " << sch.series_every << "\n"
    << "sample_every = " << sch.sample_every << "\n"
    << "snapshot_every = " << sch.snapshot_every << "\n"
    << "average_start = " << sch.average_start << "\n"
    << "checkpoint_every = " << sch.checkpoint_every << " # LAMMPS restart steps; 0: none\n"
    << "frames = " << r.frames << "\n\n[files]\n"
    << "input = " << toml_string(lammps::kInput) << "\n"
    << "data = " << toml_string(lammps::kData) << "\n"
    << "steps = " << toml_string(lammps::kSteps) << "\n"
    << "scene = " << toml_string(lammps::kScene) << "\n"
    << "dump = " << toml_string(lammps::kDump) << "\n"
    << "pairs = " << toml_string(s.wants("fields") ? lammps::kPairs : "") << "\n"
    << "info = " << toml_string(lammps::kInfo) << "\n"
    << "resume_input = " << toml_string(sch.checkpoint_every ? lammps::kResumeInput : "") << "\n";
  for (const auto& [name, cc] : {std::pair{"grain_grain", &g}, std::pair{"grain_wall", &w}})
    m << "\n[contacts." << name << "]\nkn = " << num(cc->kn) << "\nkt = " << num(cc->kt)
      << "\ngamma_n = " << num(cc->gamma_n) << "\ngamma_t = " << num(cc->gamma_t)
      << "\nmu = " << num(cc->mu) << "\n";
  write_text(dir / lammps::kManifest, m.str());
  r.files = {lammps::kInput, lammps::kData, lammps::kSteps, lammps::kScene, lammps::kManifest};
  if (sch.checkpoint_every) r.files.push_back(lammps::kResumeInput);
  return r;
}

} // namespace chute::dem
