// `chute sweep ...`: parse, call the sweep library, print. Exit codes: 0 every run done, 1 some
// run failed (listed), 2 bad input (nothing run), 130/143 stopped by SIGINT/SIGTERM.
#include <cstdlib>
#include <iostream>
#include <memory>

#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"
#include "chute/sweep/process.hpp"
#include "chute/sweep/sweep.hpp"

namespace chute::cli {
namespace {

void add_run_options(CLI::App* c, sweep::SweepOptions& o) {
  c->add_option("--out", o.out_dir,
                "sweep directory (default: <grid stem>.sweep next to the grid)");
  c->add_option("--workers", o.workers,
                "concurrent runs (per MPI rank under mpirun/srun), >= 1 (default 1)");
  c->add_option("--threads", o.threads,
                "OpenMP threads of each run, >= 0 (default 0: the scene's run.threads)");
  c->add_flag("--dry-run", o.dry_run, "validate the grid and print the plan; run nothing");
  c->add_flag("--retry-failed", o.retry_failed, "start failed runs again");
  c->add_option("--only", o.only,
                "run only these run ids (comma separated), in this order; the others are left "
                "as they are for a later start")
      ->delimiter(',');
  c->add_flag("--force", o.force,
              "accept a grid (or base scene) that changed since the sweep directory was made");
  c->add_option("--lock-wait", o.lock_wait_seconds,
                "seconds to wait for runs an earlier, killed sweep left running (default 600)");
}

void run(const sweep::SweepOptions& o) {
  const sweep::SweepResult r = sweep::run_sweep(o);
  if (!r.root) std::exit(r.exit_code); // MPI ranks > 0: rank 0 reports
  if (r.exit_code >= 128) {
    std::cerr << "chute sweep: stopped; rerun the same command to resume\n";
    std::exit(r.exit_code);
  }
  if (!r.failed.empty()) {
    std::string list;
    for (const auto& f : r.failed) list += "\n  " + f;
    throw RunError(std::to_string(r.failed.size()) + " run" + (r.failed.size() > 1 ? "s" : "") +
                   " failed (rerun with --retry-failed to try again):" + list);
  }
}

} // namespace

void add_sweep_commands(CLI::App& app) {
  auto* sw = app.add_subcommand(
      "sweep", "Parameter sweeps: a grid of DEM runs, locally or over MPI ranks, resumable "
               "(chute sweep GRID.toml is short for chute sweep run GRID.toml)");
  sw->require_subcommand(0, 1);

  // Shorthand: chute sweep GRID.toml [options]
  auto short_opts = std::make_shared<sweep::SweepOptions>();
  sw->add_option("grid", short_opts->grid_path, "grid file (TOML), as for `sweep run`");
  add_run_options(sw, *short_opts);

  auto o = std::make_shared<sweep::SweepOptions>();
  auto* r = sw->add_subcommand("run", "Run (or resume) every combination of a grid file; under "
                                      "mpirun/srun the runs are spread over the ranks");
  r->add_option("grid", o->grid_path, "grid file (TOML): base scene and [vary] lists")->required();
  add_run_options(r, *o);
  r->callback([o] { run(*o); });

  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto* st = sw->add_subcommand("status", "Show a sweep's runs: status, simulated time, V_L");
  st->add_option("dir", *dir, "sweep directory")->required();
  st->add_flag("--json", *json, "print JSON");
  st->callback([dir, json] {
    const sweep::SweepView v = sweep::inspect_sweep(*dir);
    std::cout << (*json ? sweep::status_json(v) : sweep::status_text(v));
  });

  auto paths = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto* ix = sw->add_subcommand(
      "index", "Write index.csv and index.h5 for a sweep directory or for any run files and "
               "directories of run files");
  ix->add_option("paths", *paths, "a sweep directory, or run files / directories")->required();
  ix->add_option("-o,--output", *out,
                 "directory for the index (default: the directory given, else the current one)");
  auto md = std::make_shared<std::string>();
  ix->add_option("--markdown", *md, "also write the index as a Markdown table to this file");
  ix->callback([paths, out, md] {
    std::filesystem::path where;
    const std::size_t n = sweep::write_index_for(*paths, *out, &where, *md);
    std::cout << "chute sweep index: " << n << " runs -> " << (where / "index.csv").string() << ", "
              << (where / "index.h5").string() << "\n";
  });

  // The child side of a run (hidden): parent-death signal, run lock, exec `chute dem run`.
  struct ExecOpts {
    long parent = 0;
    std::string lock;
    std::vector<std::string> args;
  };
  auto e = std::make_shared<ExecOpts>();
  auto* ex = sw->add_subcommand("_exec", "internal: start one run of a sweep");
  ex->group("");
  ex->add_option("parent", e->parent)->required();
  ex->add_option("lock", e->lock)->required();
  ex->add_option("args", e->args)->required();
  ex->callback([e] { std::exit(sweep::exec_child(e->parent, e->lock, e->args)); });

  sw->callback([sw, short_opts] {
    if (!sw->get_subcommands().empty()) return;
    if (short_opts->grid_path.empty())
      throw InputError("chute sweep: give a subcommand (run, status, index) or a grid file; see "
                       "chute sweep --help");
    run(*short_opts);
  });
}

} // namespace chute::cli
