// `chute dem ...`: parse, validate, call the engine, print. No physics here; the process control
// of a run (signals, exit codes) is here, not in the engine.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/common/json.hpp"
#include "chute/dem/collide.hpp"
#include "chute/dem/io/export.hpp"
#include "chute/dem/lammps_bridge.hpp"
#include "chute/dem/run_info.hpp"
#include "chute/dem/run_session.hpp"
#include "chute/dem/scene.hpp"
#include "chute/dem/units.hpp"
#include "chute/process/child.hpp"
#include "chute/process/stop_signals.hpp"

namespace chute::cli {
namespace {

dem::Scene scene_from(const std::string& path, const std::vector<std::string>& sets) {
  return path.empty() ? dem::default_scene(sets) : dem::load_scene_file(path, sets);
}

void add_collide(CLI::App& dem) {
  struct Opts {
    std::string scene, pair = "grain-grain";
    std::vector<std::string> sets;
    double speed = 1.0, angle_deg = 0.0, phase = 0.5;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c =
      dem.add_subcommand("collide", "One isolated binary impact with the scene's coefficients, "
                                    "compared with Walton's three-parameter model");
  c->add_option("scene", o->scene, "scene file (default: the embedded default scene)");
  c->add_option("--pair", o->pair, "grain-grain or grain-wall")
      ->check(CLI::IsMember({"grain-grain", "grain-wall"}));
  c->add_option("--speed", o->speed, "relative impact speed [sqrt(gD)], > 0");
  c->add_option("--angle-deg", o->angle_deg,
                "angle between impact velocity and contact normal [deg], [0, 90)");
  c->add_option("--phase", o->phase, "where contact onset falls between steps, [0, 1)");
  c->add_option("--set", o->sets, "override a scene key: key=value (repeatable)");
  c->add_flag("--json", o->json, "print JSON");
  c->callback([o] {
    if (!(o->speed > 0) || !std::isfinite(o->speed))
      throw InputError(out_of_range_message("--speed", std::to_string(o->speed), "(0, inf)"));
    if (!(o->angle_deg >= 0 && o->angle_deg < 90))
      throw InputError(
          out_of_range_message("--angle-deg", std::to_string(o->angle_deg), "[0, 90)"));
    if (!(o->phase >= 0 && o->phase < 1))
      throw InputError(out_of_range_message("--phase", std::to_string(o->phase), "[0, 1)"));
    const dem::Scene s = scene_from(o->scene, o->sets);
    const dem::DerivedContacts d = dem::derive_contacts(s);
    const bool wall = o->pair == "grain-wall";
    const dem::ContactCoefficients& cc = wall ? d.wall : d.grain;
    const auto r =
        dem::simulate_impact(cc, wall ? dem::ContactType::GrainWall : dem::ContactType::GrainGrain,
                             o->speed, dem::deg_to_rad(o->angle_deg), d.dt, o->phase);
    if (o->json) {
      std::cout << "{\"pair\": \"" << o->pair << "\", \"speed\": " << json_number(o->speed)
                << ", \"angle_deg\": " << json_number(o->angle_deg)
                << ", \"psi\": " << json_number(r.psi)
                << ", \"restitution\": " << json_number(r.restitution)
                << ", \"target_restitution\": " << json_number(cc.e_target)
                << ", \"tangential_restitution\": " << json_number(r.tangential_restitution)
                << ", \"walton_tangential_restitution\": " << json_number(r.walton_beta)
                << ", \"walton_psi_star\": " << json_number(r.psi_star)
                << ", \"spin_i\": " << json_number(r.spin_i)
                << ", \"spin_j\": " << json_number(r.spin_j)
                << ", \"energy_in\": " << json_number(r.energy_in)
                << ", \"energy_out\": " << json_number(r.energy_out)
                << ", \"max_energy_ratio\": " << json_number(r.max_energy_ratio)
                << ", \"steps\": " << r.steps << ", \"dt\": " << json_number(d.dt)
                << ", \"kn\": " << json_number(cc.kn)
                << ", \"gamma_n\": " << json_number(cc.gamma_n)
                << ", \"kt\": " << json_number(cc.kt)
                << ", \"gamma_t\": " << json_number(cc.gamma_t)
                << ", \"mu\": " << json_number(cc.mu) << "}\n";
      return;
    }
    std::cout << std::setprecision(6) << o->pair << " impact at speed " << o->speed << ", angle "
              << o->angle_deg << " deg (psi = " << r.psi << "), dt = " << d.dt << ", " << r.steps
              << " steps\n"
              << "  normal restitution      " << r.restitution << "   (target " << cc.e_target
              << ")\n"
              << "  tangential restitution  " << r.tangential_restitution
              << "   (Walton: " << r.walton_beta << ", psi* = " << r.psi_star << ")\n"
              << "  spins after             " << r.spin_i << ", " << r.spin_j << "\n"
              << "  kinetic energy          " << r.energy_in << " -> " << r.energy_out << "\n";
  });
}

/// `chute dem run`: SIGINT and SIGTERM stop the run at a whole step with a checkpoint, from its
/// first step on; then the report, and exit 128 + signal when a signal stopped it.
void run(const dem::RunOptions& options, dem::RunControl control) {
  std::optional<process::StopSignals> signals;
  control.stop_request = process::StopSignals::flag();
  control.on_start = [&signals] { signals.emplace(); };
  const dem::RunOutcome r = dem::run_scene(options, control);
  signals.reset();
  std::ostringstream os;
  os << std::setprecision(6);
  if (r.interrupted_by) {
    os << "chute dem run: interrupted by " << dem::interruption_name(r.interrupted_by)
       << " at t = " << r.time << "; checkpoint written to " << r.path
       << " (continue with: chute dem run --resume " << r.path << ")\n";
    std::cout << os.str() << std::flush;
    if (r.interrupted_by > 0) std::exit(128 + r.interrupted_by);
    return;
  }
  os << "chute dem run: " << r.state << " at t = " << r.time << " (" << r.step << " steps)\n"
     << "  V_L = " << r.v_l;
  if (std::isfinite(r.v_l_stderr)) os << " +- " << r.v_l_stderr;
  os << "\n  steady: "
     << (r.steady ? "yes, since t = " + std::to_string(r.steady_since)
                  : std::string("no (marked \"not steady\")"))
     << "\n  file: " << r.path << " (" << r.last_file_bytes / 1e6 << " MB; " << r.checkpoints
     << " writes, " << r.checkpoint_seconds << " s writing)\n"
     << "  time: stepping " << r.stepping_seconds << " s, diagnostics " << r.diagnostics_seconds
     << " s (" << r.diagnostic_samples << " samples), output " << r.output_seconds
     << " s (series, snapshots, writes)\n"
     << "  lists: " << r.list_rebuilds << " rebuilds (" << r.wide_list_builds
     << " from a new wide list), " << r.near_list_builds << " near lists\n";
  std::cout << os.str();
}

void add_run(CLI::App& dem) {
  struct Opts {
    dem::RunOptions run;
    dem::RunControl control;
  };
  auto o = std::make_shared<Opts>();
  auto* c = dem.add_subcommand("run", "Run a chute scene (no SCENE: the embedded default, the "
                                      "paper's geometry at H = 6, theta = 27 deg)");
  c->add_option("scene", o->run.scene_path, "scene file (TOML)");
  c->add_option("-o,--output", o->run.output, "run file (HDF5)");
  c->add_option("--set", o->run.overrides, "override a scene key: key=value (repeatable)");
  c->add_option("--threads", o->run.threads, "OpenMP threads (overrides run.threads)");
  c->add_option("--resume", o->run.resume, "continue the run in this file");
  c->add_flag("--quiet", o->run.quiet, "no progress output");
  c->add_option("--progress-interval", o->control.progress_interval_s,
                "seconds between progress lines off a terminal (default: run.progress_interval)");
  c->add_flag("--overwrite", o->control.overwrite, "replace an existing output file");
  c->add_option(
      "--stop-after", o->control.stop_after_time,
      "checkpoint and stop at this simulated time, as on SIGTERM (testing, batch slices)");
  c->callback([o] { run(o->run, o->control); });
}

void add_info(CLI::App& dem) {
  struct Opts {
    std::string path;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c =
      dem.add_subcommand("info", "Describe a run file: scene, state, duration, summary numbers");
  c->add_option("run", o->path, "run file (HDF5)")->required();
  c->add_flag("--json", o->json, "print JSON");
  c->callback([o] { std::cout << dem::run_info(o->path, o->json); });
}

void add_export(CLI::App& dem) {
  auto* c = dem.add_subcommand(
      "export", "Copy a finished run file (or a summary) without its checkpoint (and snapshots), "
                "with the cross-section fields the project reads, cropped above the flow, "
                "compressed: the form data/ commits");
  auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  auto o = std::make_shared<dem::io::ExportOptions>();
  auto no_crop = std::make_shared<bool>(false);
  std::string defaults;
  for (const auto& n : dem::io::default_export_fields())
    defaults += (defaults.empty() ? "" : ",") + n;
  c->add_option("run", *in, "finished run file or summary (HDF5)")->required();
  c->add_option("-o,--output", *out, "summary file to write (HDF5)")->required();
  c->add_flag("--keep-particles", o->keep_particles, "keep the particle snapshots");
  c->add_flag("--overwrite", o->overwrite, "replace an existing output file");
  c->add_option("--deflate", o->deflate_level, "gzip level 0-9 (default 6)");
  auto* fields =
      c->add_option("--fields", o->fields,
                    "cross-section fields to keep, comma-separated (default: " + defaults + ")")
          ->delimiter(',');
  c->add_flag("--all-fields", o->all_fields, "keep every cross-section field (stresses too)")
      ->excludes(fields);
  c->add_flag("--no-crop", *no_crop,
              "keep the whole (y, z) grid, also the empty rows above the flow");
  c->add_option("--crop-margin", o->crop_margin,
                "rows kept above the last one with grains, in D (default 1)");
  c->add_flag("--float32-fields", o->float32_fields,
              "store the kept cross-section fields as 32-bit floats (half the bytes)");
  c->callback([in, out, o, no_crop] {
    o->crop = !*no_crop;
    const dem::io::ExportReport r = dem::io::export_run(*in, *out, *o);
    std::cout << "chute dem export: " << *in << " -> " << *out << " ("
              << std::filesystem::file_size(*out) << " bytes)\n";
    if (!r.regime.before.empty())
      std::cout << "  regime         " << r.regime.after
                << (r.regime.after != r.regime.before ? " (was " + r.regime.before + ")" : "")
                << ": " << r.regime.note << "\n";
    if (r.n_z_original == 0 && r.kept_fields.empty()) return; // no /fields
    auto list = [](const std::vector<std::string>& v) {
      std::string s;
      for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
      return s.empty() ? std::string("none") : s;
    };
    std::cout << "  fields kept    " << list(r.kept_fields) << "\n  fields dropped "
              << list(r.dropped_fields) << "\n  grid rows      " << r.n_z << " of "
              << r.n_z_original << " (z up to " << r.z_max << " of " << r.z_max_original << ")\n";
  });
}

void add_keys(CLI::App& dem) {
  auto* c = dem.add_subcommand("keys", "List every scene key with its type, default and range");
  auto markdown = std::make_shared<bool>(false);
  c->add_flag("--markdown", *markdown, "print a Markdown table (the one in docs/scenes.md)");
  c->callback([markdown] {
    if (*markdown) {
      std::cout << "| key | type | default | allowed | meaning |\n|---|---|---|---|---|\n";
      for (const auto& k : dem::scene_key_docs())
        std::cout << "| `" << k.key << "` | " << k.type << " | `" << k.default_value << "` | "
                  << k.range << " | " << k.doc << " |\n";
      return;
    }
    for (const auto& k : dem::scene_key_docs())
      std::cout << std::left << std::setw(34) << k.key << " " << std::setw(10) << k.type << " "
                << std::setw(14) << k.default_value << " " << k.range << "\n    " << k.doc << "\n";
  });
}

void add_export_lammps(CLI::App& dem) {
  struct Opts {
    std::string scene, dir;
    std::vector<std::string> sets;
    dem::LammpsExportOptions x;
  };
  auto o = std::make_shared<Opts>();
  auto* c = dem.add_subcommand("export-lammps",
                               std::string("Write a LAMMPS input folder (") + dem::kLammpsTarget +
                                   ") that runs the scene; import its dumps with import-lammps");
  c->add_option("scene", o->scene, "scene file (default: the embedded default scene)");
  c->add_option("-o,--output", o->dir, "folder to write")->required();
  c->add_option("--set", o->sets, "override a scene key: key=value (repeatable)");
  c->add_option("--accept", o->x.accept,
                "export despite this named difference (repeatable; the refusal names it)");
  c->add_flag("--overwrite", o->x.overwrite, "replace the export files in the folder");
  c->callback([o] {
    const dem::Scene s = scene_from(o->scene, o->sets);
    const dem::LammpsExportReport r = dem::export_lammps(s, o->dir, o->x);
    std::cout << "chute dem export-lammps: " << s.origin << " -> " << r.dir
              << "\n  N = " << r.grains << ", " << r.steps
              << " steps of dt = " << std::setprecision(10) << r.dt << ", " << r.frames
              << " dumped frames\n";
    for (const auto& a : r.accepted) std::cout << "  ACCEPTED DIFFERENCE " << a << "\n";
    std::cout << "  run:    cd " << r.dir << " && mpirun -np K lmp -in in.chute.lmp\n"
              << "  import: chute dem import-lammps " << r.dir << " -o RUN.h5\n";
  });
}

void add_import_lammps(CLI::App& dem) {
  struct Opts {
    std::string dir, out;
    dem::LammpsImportOptions x;
  };
  auto o = std::make_shared<Opts>();
  auto* c = dem.add_subcommand("import-lammps",
                               "Read the dumps of an export-lammps folder after LAMMPS ran in it "
                               "and write a chute run file");
  c->add_option("dir", o->dir, "the export folder")->required();
  c->add_option("-o,--output", o->out, "run file to write (HDF5)")->required();
  c->add_flag("--overwrite", o->x.overwrite, "replace an existing run file");
  c->add_flag("--quiet", o->x.quiet, "no progress output");
  c->callback([o] {
    const dem::RunOutcome r = dem::import_lammps(o->dir, o->out, o->x);
    std::cout << "chute dem import-lammps: " << r.state << " at t = " << r.time << " (" << r.step
              << " steps)\n  V_L = " << r.v_l;
    if (std::isfinite(r.v_l_stderr)) std::cout << " +- " << r.v_l_stderr;
    std::cout << "\n  steady: " << (r.steady ? "yes" : "no (marked \"not steady\")")
              << "\n  file: " << r.path << "\n";
  });
}

/// A program named without a '/' as the shell finds it on PATH; empty when it is not there.
std::string on_path(const std::string& program) {
  if (program.find('/') != std::string::npos) return program;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::string f = (d.empty() ? std::string(".") : d) + "/" + program;
    if (::access(f.c_str(), X_OK) == 0) return f;
  }
  return {};
}

/// `chute dem run-lammps`: export, LAMMPS in the export folder (mpirun -np K lmp), import: one
/// command per run, what a sweep point with engine = "lammps" runs. SIGINT/SIGTERM stop LAMMPS
/// and exit 128 + signal. Run again, it goes on from what the folder holds for the same scene:
/// a finished LAMMPS run is imported; an interrupted one resumes from its newest whole restart
/// (run.checkpoint_interval > 0), the dumps cut back to it; otherwise LAMMPS starts again.
void add_run_lammps(CLI::App& dem) {
  struct Opts {
    std::string scene, out, work, lmp = "lmp", mpirun = "mpirun";
    std::vector<std::string> sets;
    int ranks = 1, threads = 0;
    dem::LammpsExportOptions x;
    bool overwrite = false, quiet = false, fresh = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = dem.add_subcommand("run-lammps", "Run a scene in LAMMPS (export-lammps, mpirun -np K "
                                             "lmp, import-lammps): a chute run file made by "
                                             "LAMMPS");
  c->add_option("scene", o->scene, "scene file (default: the embedded default scene)");
  c->add_option("-o,--output", o->out, "run file to write (HDF5)")->required();
  c->add_option("--set", o->sets, "override a scene key: key=value (repeatable)");
  c->add_option("--ranks", o->ranks, "MPI ranks of LAMMPS (1: lmp alone, no mpirun)");
  c->add_option("--lmp", o->lmp, "the LAMMPS executable (default lmp)");
  c->add_option("--mpirun", o->mpirun, "the MPI launcher (default mpirun)");
  c->add_option("--work", o->work, "export folder (default: RUN.lammps next to RUN.h5)");
  c->add_option("--accept", o->x.accept, "export despite this named difference (repeatable)");
  c->add_option("--threads", o->threads, "ignored (a sweep passes it; LAMMPS runs its ranks)");
  c->add_flag("--overwrite", o->overwrite, "replace an existing run file");
  c->add_flag("--fresh", o->fresh,
              "start LAMMPS again even where the folder holds a run to resume or import");
  c->add_flag("--quiet", o->quiet, "no progress output");
  c->callback([o] {
    if (o->ranks < 1)
      throw InputError(out_of_range_message("--ranks", std::to_string(o->ranks), ">= 1"));
    // Under an MPI launcher (a rank of an MPI sweep): mpirun cannot be nested, and lmp would
    // take the job's variables for its own and try to join it. One rank runs lmp alone with the
    // job's variables removed (a singleton); more are refused.
    const std::string mpi = process::mpi_launch_variable();
    if (!mpi.empty() && o->ranks > 1)
      throw InputError("--ranks " + std::to_string(o->ranks) + ": this process runs under an MPI "
                       "launcher (" + mpi + ") and would start mpirun -np " +
                       std::to_string(o->ranks) + " inside that MPI job (nested mpirun), which "
                       "OpenMPI does not allow. Run it outside mpirun (a sweep: chute sweep run "
                       "GRID --workers N) or with --ranks 1 (lmp alone)");
    if (std::filesystem::exists(o->out) && !o->overwrite)
      throw InputError("output file '" + o->out + "' exists; replace it with --overwrite");
    const dem::Scene s = scene_from(o->scene, o->sets);
    const std::string work = o->work.empty() ? o->out + ".lammps" : o->work;
    const std::string lmp = on_path(o->lmp), mpirun = on_path(o->mpirun);
    if (lmp.empty())
      throw InputError("--lmp " + o->lmp + ": not found on PATH (Debian: apt-get install lammps)");
    if (o->ranks > 1 && mpirun.empty())
      throw InputError("--mpirun " + o->mpirun + ": not found on PATH");
    const std::vector<std::string> env =
        mpi.empty() ? process::environment() : process::without_mpi_job(process::environment());
    auto say = [&](const std::string& m) {
      if (!o->quiet) std::cerr << "chute dem run-lammps: " << m << "\n";
    };

    // What an earlier attempt left: import it, resume it, or start again.
    bool import_only = false;
    std::string restart; // resume from this file, with this segment
    std::uint64_t first_segment = 0;
    if (!o->fresh) {
      const dem::LammpsFolderState st = dem::lammps_folder_state(s, work);
      if (st.same_export && st.finished) {
        import_only = true;
        say(work + " holds this scene's finished LAMMPS run: importing it");
      } else if (st.same_export) {
        // The newest restart LAMMPS itself reads whole (a torn one, killed while written, fails).
        std::uint64_t best = 0;
        std::string notes;
        for (const auto& r : st.restarts) {
          process::Command probe;
          probe.program = lmp;
          probe.argv = {lmp, "-in", "in.probe.lmp", "-var", "restart", r, "-log", "none",
                        "-screen", "probe.out"};
          probe.env = env;
          probe.dir = work;
          probe.out = "probe.err";
          std::ofstream(work + "/in.probe.lmp")
              << "# chute dem run-lammps: the step of a restart file\n"
                 "read_restart ${restart}\nprint \"chute restart step $(step)\"\n";
          std::string why;
          const pid_t pid = process::spawn(probe, why);
          const int rc = pid < 0 ? -1 : process::wait_exit_code(pid);
          std::ifstream out(work + "/probe.out");
          std::uint64_t step = 0;
          for (std::string line; std::getline(out, line);)
            if (line.rfind("chute restart step ", 0) == 0) step = std::stoull(line.substr(19));
          if (rc != 0 || step == 0) {
            notes += "; " + r + " unreadable (torn?)";
            continue;
          }
          if (step > best) best = step, restart = r;
        }
        std::string why;
        if (!restart.empty() && !dem::lammps_prepare_resume(s, work, best, why))
          notes += "; " + restart + " at step " + std::to_string(best) + ": " + why,
              restart.clear();
        if (!restart.empty()) first_segment = best / st.checkpoint_every + 1;
        if (!restart.empty())
          say("resuming LAMMPS in " + work + " from " + restart + " (step " +
              std::to_string(best) + "), the dumps cut back to it" + notes);
        else
          say("nothing in " + work + " to resume" +
              (st.restarts.empty() ? std::string(" (no restart: run.checkpoint_interval = 0?)")
                                   : notes) +
              ": LAMMPS starts again");
      }
    }
    if (!import_only && restart.empty()) {
      o->x.overwrite = true; // the folder is this command's: LAMMPS starts again in it
      dem::export_lammps(s, work, o->x);
    }

    if (!import_only) {
      process::Command cmd;
      std::vector<std::string> lmp_args = {"-in", restart.empty() ? "in.chute.lmp" : "in.resume.lmp",
                                           "-log", "log.lammps", "-screen", "none"};
      if (!restart.empty()) {
        lmp_args.insert(lmp_args.end(), {"-var", "restart", restart, "-var", "first_segment",
                                         std::to_string(first_segment)});
        // The interrupted run's log is kept (its loop time counts: import-lammps adds them).
        int k = 1;
        while (std::filesystem::exists(work + "/log.lammps." + std::to_string(k))) ++k;
        std::error_code ec;
        std::filesystem::rename(work + "/log.lammps", work + "/log.lammps." + std::to_string(k),
                                ec);
      }
      if (o->ranks > 1) {
        cmd.program = mpirun;
        cmd.argv = {mpirun, "-np", std::to_string(o->ranks)};
        if (::geteuid() == 0) cmd.argv.push_back("--allow-run-as-root");
        cmd.argv.push_back(lmp);
      } else {
        cmd.program = lmp;
        cmd.argv = {lmp};
      }
      cmd.argv.insert(cmd.argv.end(), lmp_args.begin(), lmp_args.end());
      cmd.env = env;
      cmd.env.push_back("OMP_NUM_THREADS=1");
      cmd.dir = work;
      cmd.out = "lammps.out";
      cmd.append = !restart.empty();
      std::string shown;
      for (const auto& a : cmd.argv) shown += (shown.empty() ? "" : " ") + a;
      say("cd " + work + " && " + shown);
      std::optional<process::StopSignals> signals;
      signals.emplace();
      std::string why;
      const pid_t pid = process::spawn(cmd, why);
      if (pid < 0) throw RunError("cannot start " + cmd.program + ": " + why);
      std::optional<int> rc;
      bool forwarded = false;
      while (!(rc = process::poll_exit_code(pid))) {
        if (process::StopSignals::received() && !forwarded) {
          ::kill(pid, SIGTERM); // LAMMPS stops; its last restart is what a rerun resumes
          forwarded = true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      const int sig = process::StopSignals::received();
      signals.reset();
      const std::string again =
          s.checkpoint_interval > 0
              ? "run it again to resume from its last restart"
              : "run it again to start again (run.checkpoint_interval = 0: no restart)";
      if (sig) {
        std::cout << "chute dem run-lammps: stopped by signal " << sig << "; " << again << "\n";
        std::exit(128 + sig);
      }
      if (*rc != 0) {
        std::ifstream log(work + "/log.lammps");
        std::string line, last;
        while (std::getline(log, line))
          if (!line.empty()) last = line;
        throw RunError("LAMMPS (" + shown + ", in " + work + ") exited " + std::to_string(*rc) +
                       (last.empty() ? std::string() : "; its log ends: " + last) + "; see " +
                       work + "/lammps.out; " + again);
      }
    }
    dem::LammpsImportOptions io;
    io.overwrite = o->overwrite;
    io.quiet = o->quiet;
    const dem::RunOutcome r = dem::import_lammps(work, o->out, io);
    std::cout << "chute dem run-lammps: " << r.state << " at t = " << r.time << " (" << r.step
              << " steps, LAMMPS on " << o->ranks << " rank" << (o->ranks > 1 ? "s" : "")
              << (restart.empty() ? "" : ", resumed from " + restart) << ")\n  V_L = " << r.v_l
              << "\n  file: " << r.path << "\n";
  });
}

} // namespace

void add_dem_commands(CLI::App& app) {
  auto* dem = app.add_subcommand("dem", "The discrete element simulator of the confined chute");
  dem->require_subcommand(1);
  add_run(*dem);
  add_collide(*dem);
  add_keys(*dem);
  add_export(*dem);
  add_info(*dem);
  add_export_lammps(*dem);
  add_import_lammps(*dem);
  add_run_lammps(*dem);
}

} // namespace chute::cli
