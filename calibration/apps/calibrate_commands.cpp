// `chute calibrate ...`: thin commands over the calibration library. Parse, read inputs, fit,
// print the report (text, or --json on stdout), write the requested file, and map the outcome
// to exit codes: 0 usable fits, 1 (RunError) a fit that did not converge or is not
// identifiable (after printing the report), 2 (InputError) bad input or usage.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "chute/calibration/data.hpp"
#include "chute/calibration/fits.hpp"
#include "chute/calibration/output.hpp"
#include "chute/cli/registry.hpp"
#include "chute/common/error.hpp"

namespace chute::cli {
namespace {

using namespace chute::calibration;

struct CommonArgs {
  std::vector<std::string> inputs;
  bool json = false;
  std::string output;
  std::string method = "lm_accel";
  bool include_unsteady = false;
};

struct FrictionArgs : CommonArgs {
  std::string mu_sat; // "" = default, "free", or a number
  std::string boundary = "both";
  std::vector<double> start;
};

struct ScalingArgs : CommonArgs {
  std::string alpha = "free";
};

struct ClosureArgs : FrictionArgs {
  bool allow_partial = false;
  double slip_min_fr = 2.0;
  std::string wall_load = "direct";
  std::string wall_velocity = "linear";
};

/// A constant as the reports print it (the stream's default format).
std::string text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double parse_number(const std::string& key, const std::string& text, const std::string& allowed) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0' || !std::isfinite(v))
    throw InputError(out_of_range_message(key, "'" + text + "'", allowed));
  return v;
}

FitOptions fit_options(const CommonArgs& a) {
  FitOptions o;
  o.method = a.method == "lm" ? Method::lm : Method::lm_accel;
  return o;
}

// mu_sat: explicit value, free, or the runs' wall friction (else the paper's mu_sat).
std::optional<double> resolve_mu_sat(const FrictionArgs& a, const InputSet& in,
                                     std::string& source) {
  if (a.mu_sat == "free") {
    source = "free";
    return std::nullopt;
  }
  if (!a.mu_sat.empty()) {
    const double v = parse_number("--mu-sat", a.mu_sat, "free or a number in (0, 2]");
    if (!(v > 0.0 && v <= 2.0))
      throw InputError(out_of_range_message("--mu-sat", a.mu_sat, "free or a number in (0, 2]"));
    source = "fixed by --mu-sat";
    return v;
  }
  const double wf = common_wall_friction(in.runs);
  if (std::isfinite(wf)) {
    source = "fixed at the runs' wall_friction";
    return wf;
  }
  source =
      "fixed at the paper's wall friction " + text(paper::mu_sat) + " (the inputs record none)";
  return paper::mu_sat;
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << text << "\n";
  if (!out) throw InputError("cannot write '" + path + "'");
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

/// The basal-vs-wall collapse test of the friction law, as one JSON object.
void collapse_json(Json& j, const CollapseTest& t) {
  j.begin_object("collapse")
      .number("chi2", t.chi2)
      .integer("dof", (long long)t.dof)
      .number("p_value", t.p_value)
      .string("summary", t.summary)
      .end_object();
}

void skipped_json(Json& j, const std::vector<SkippedInput>& skipped) {
  j.begin_array("skipped");
  for (const auto& s : skipped)
    j.begin_object().string("source", s.source).string("reason", s.reason).end_object();
  j.end_array();
}

PaperValues paper_line(double slope, double intercept) {
  return {{"slope", slope}, {"intercept", intercept}};
}
PaperValues paper_wall_load() {
  const laws::WallLoad hydrostatic; // the paper gives none: its defaults
  return {{"c0", hydrostatic.c0}, {"c1", hydrostatic.c1}, {"phi", hydrostatic.phi}};
}

void note_unsteady(const InputSet& in) {
  for (const auto& p : in.unsteady_included)
    std::cerr << "chute: note: " << p << " is not steady; used as quasi-steady data\n";
}

[[noreturn]] void fail(const FitResult& r) {
  std::string why;
  for (const auto& p : r.problems) why += (why.empty() ? "" : "; ") + p;
  throw RunError(r.model + " is " + status_word(r) + ": " + (why.empty() ? r.reason : why));
}

// ---------------------------------------------------------------- friction
void run_friction(const FrictionArgs& a) {
  InputSet in = read_inputs(a.inputs, a.include_unsteady);
  note_unsteady(in);
  std::vector<FrictionPoint> pts = friction_points_from_runs(in.runs, in.skipped);
  pts.insert(pts.end(), in.friction_points.begin(), in.friction_points.end());
  if (!in.scaling_points.empty())
    throw InputError(in.scaling_tables.front() +
                     " is a scaling table (H,theta_deg,V_L,sigma); "
                     "calibrate friction needs run files, runs tables or Fr,mu,sigma tables");
  std::string mu_sat_source;
  FrictionOptions opt;
  opt.mu_sat = resolve_mu_sat(a, in, mu_sat_source);
  opt.fit = fit_options(a);
  if (!a.start.empty()) opt.start = a.start;

  std::vector<FrictionPoint> basal, wall, selected;
  for (const auto& p : pts) {
    if (p.boundary == Boundary::basal) basal.push_back(p);
    if (p.boundary == Boundary::wall) wall.push_back(p);
  }
  std::string name = "friction (basal + wall)";
  if (a.boundary == "basal") {
    selected = basal;
    name = "friction (basal)";
  } else if (a.boundary == "wall") {
    selected = wall;
    name = "friction (wall)";
  } else {
    selected = pts;
  }
  if (selected.empty())
    throw InputError(
        "no " + (a.boundary == "both" ? std::string("friction") : a.boundary) +
        " points in the inputs" +
        (a.boundary != "both" && !in.friction_tables.empty()
             ? " (points of a friction table without a 'boundary' column are unspecified)"
             : ""));

  Closures c; // friction part only, for -o
  c.skipped = in.skipped;
  c.friction = fit_friction(selected, opt, name);
  if (a.boundary == "both") {
    const std::size_t np = opt.mu_sat ? 2 : 3;
    FrictionOptions o = opt;
    o.start.reset();
    if (basal.size() > np) c.friction_basal = fit_friction(basal, o, "friction (basal)");
    if (wall.size() > np) c.friction_wall = fit_friction(wall, o, "friction (wall)");
    if (c.friction_basal && c.friction_wall && c.friction_basal->ok() && c.friction_wall->ok())
      c.collapse = collapse_test(*c.friction_basal, *c.friction_wall);
  }
  const FitResult& main = *c.friction;

  Json j;
  j.begin_object();
  fit_to_json(j, main, paper_friction());
  j.string("boundary", a.boundary).string("mu_sat_source", mu_sat_source);
  if (c.friction_basal) {
    j.begin_object("basal");
    fit_to_json(j, *c.friction_basal, paper_friction());
    j.end_object();
  }
  if (c.friction_wall) {
    j.begin_object("wall");
    fit_to_json(j, *c.friction_wall, paper_friction());
    j.end_object();
  }
  if (c.collapse) collapse_json(j, *c.collapse);
  j.strings("inputs", a.inputs);
  skipped_json(j, in.skipped);
  j.end_object();

  if (a.json) {
    std::cout << j.str() << "\n";
  } else {
    std::cout << "mu(Fr) = mu_min + (mu_sat - mu_min) / (1 + Fr0/Fr); mu_sat " << mu_sat_source
              << "\n";
    print_fit(std::cout, main, paper_friction());
    if (c.friction_basal) print_fit(std::cout, *c.friction_basal, paper_friction());
    if (c.friction_wall) print_fit(std::cout, *c.friction_wall, paper_friction());
    if (c.collapse) std::cout << c.collapse->summary << "\n";
    print_skipped(std::cout, in.skipped);
  }
  if (!main.ok()) {
    if (!a.output.empty()) std::cerr << "chute: " << a.output << " not written\n";
    fail(main);
  }
  if (!a.output.empty()) {
    if (ends_with(a.output, ".json"))
      write_text_file(a.output, j.str());
    else
      write_calibration_file(a.output, c, Provenance::current(a.inputs));
    if (!a.json) std::cout << "wrote " << a.output << "\n";
  }
}

// ---------------------------------------------------------------- scaling
void run_scaling(const ScalingArgs& a) {
  InputSet in = read_inputs(a.inputs, a.include_unsteady);
  note_unsteady(in);
  if (!in.friction_points.empty())
    throw InputError(in.friction_tables.front() +
                     " is a friction table (Fr,mu,sigma); calibrate "
                     "scaling needs run files, runs tables or H,theta_deg,V_L,sigma tables");
  std::vector<ScalingPoint> pts = scaling_points_from_runs(in.runs, in.skipped);
  pts.insert(pts.end(), in.scaling_points.begin(), in.scaling_points.end());
  if (pts.empty()) throw InputError("no scaling points (V_L with V_L_stderr) in the inputs");
  ScalingOptions opt;
  opt.fit = fit_options(a);
  if (a.alpha != "free") opt.alpha = parse_number("--alpha", a.alpha, "free or a number");
  Closures c;
  c.scaling = fit_scaling(pts, opt);
  const FitResult& r = *c.scaling;
  Json j;
  j.begin_object();
  fit_to_json(j, r, paper_scaling());
  j.strings("inputs", a.inputs);
  skipped_json(j, in.skipped);
  j.end_object();
  if (a.json) {
    std::cout << j.str() << "\n";
  } else {
    std::cout << "V_L = H^alpha (a + b sin theta)  (paper: A = " << paper::printed_a
              << ", B = " << paper::printed_b << " as printed; taken swapped, a = " << paper::a
              << ", b = " << paper::b << ")\n";
    print_fit(std::cout, r, paper_scaling());
    print_skipped(std::cout, in.skipped);
  }
  if (!r.ok()) fail(r);
  if (!a.output.empty()) {
    if (ends_with(a.output, ".json"))
      write_text_file(a.output, j.str());
    else
      write_calibration_file(a.output, c, Provenance::current(a.inputs));
  }
}

// ---------------------------------------------------------------- closures
void run_closures(const ClosureArgs& a) {
  InputSet in = read_inputs(a.inputs, a.include_unsteady);
  note_unsteady(in);
  std::string mu_sat_source;
  ClosureOptions opt;
  opt.friction.mu_sat = resolve_mu_sat(a, in, mu_sat_source);
  opt.friction.fit = fit_options(a);
  if (!a.start.empty()) opt.friction.start = a.start;
  opt.slip_min_fr = a.slip_min_fr;
  opt.wall_load.fit = fit_options(a);
  opt.wall_load.route = a.wall_load;
  opt.wall_velocity = a.wall_velocity;
  Closures c = fit_closures(in, opt);

  struct Item {
    const char* key;
    const std::optional<FitResult>* fit;
    PaperValues paper;
  };
  const Item items[] = {
      {"friction", &c.friction, paper_friction()},
      {"friction_basal", &c.friction_basal, paper_friction()},
      {"friction_wall", &c.friction_wall, paper_friction()},
      {"scaling", &c.scaling, paper_scaling()},
      {"boundary_velocity_basal", &c.boundary_basal,
       paper_line(paper::boundary_slope, paper::boundary_intercept)},
      {"boundary_velocity_wall", &c.boundary_wall,
       paper_line(paper::boundary_slope, paper::boundary_intercept)},
      {"wall_velocity", &c.wall_velocity, {}}, // (V1); the paper's V_w is the line above
      {"slip", &c.slip, paper_line(paper::slip_slope, paper::slip_intercept)},
      {"wall_load", &c.wall_load, paper_wall_load()},
      {"transverse_stress", &c.transverse_viscosity, {}}, // the paper has no transverse closure
  };
  std::vector<std::string> failed;
  for (const auto& it : items)
    if (*it.fit && !(*it.fit)->ok()) failed.push_back(it.key);
  const bool core_failed = !c.friction->ok();
  const bool write = !core_failed && (failed.empty() || a.allow_partial);

  Json j;
  j.begin_object();
  for (const auto& it : items) {
    if (!*it.fit) continue;
    j.begin_object(it.key);
    fit_to_json(j, **it.fit, it.paper);
    j.end_object();
  }
  if (c.collapse) collapse_json(j, *c.collapse);
  j.number("alpha_used", c.alpha_used).string("mu_sat_source", mu_sat_source);
  j.strings("notes", c.notes).strings("failed", failed).strings("inputs", a.inputs);
  skipped_json(j, c.skipped);
  j.string("output", a.output).boolean("written", write);
  j.end_object();

  if (a.json) {
    std::cout << j.str() << "\n";
  } else {
    std::cout << "closures of the reduced model; mu_sat " << mu_sat_source << "\n";
    for (const auto& it : items)
      if (*it.fit) print_fit(std::cout, **it.fit, it.paper);
    if (c.collapse) std::cout << c.collapse->summary << "\n";
    for (const auto& n : c.notes) std::cout << "note: " << n << "\n";
    print_skipped(std::cout, c.skipped);
  }
  if (write) {
    write_calibration_file(a.output, c, Provenance::current(a.inputs));
    if (!a.json)
      std::cout << "wrote " << a.output << (failed.empty() ? "" : " (failed fits omitted)") << "\n";
  }
  if (core_failed) {
    std::cerr << "chute: " << a.output << " not written\n";
    fail(*c.friction);
  }
  if (!failed.empty() && !a.allow_partial) {
    std::string list;
    for (const auto& f : failed) list += (list.empty() ? "" : ", ") + f;
    throw RunError("fits not usable: " + list + "; " + a.output +
                   " not written (--allow-partial writes the file without them)");
  }
}

void add_common(CLI::App* cmd, CommonArgs& a) {
  cmd->add_flag("--include-unsteady", a.include_unsteady,
                "also use finished runs that never became steady (quasi-steady data; the report "
                "and the calibration file list them)");
  cmd->add_option("INPUT", a.inputs, "run files (.h5) and/or CSV tables (see docs/calibration.md)")
      ->required();
  cmd->add_flag("--json", a.json, "print the report as JSON on stdout");
  cmd->add_option("--method", a.method,
                  "trust-region method: lm or lm_accel (geodesic acceleration)")
      ->check(CLI::IsMember({"lm", "lm_accel"}))
      ->capture_default_str();
}

} // namespace

void add_calibrate_rheology(CLI::App& calibrate); // rheology_commands.cpp

void add_calibrate_commands(CLI::App& app) {
  auto* cal = app.add_subcommand("calibrate", "Fit the closure laws (mu(Fr), V_L scaling, boundary "
                                              "velocities, slip, wall load) and the local mu(I) "
                                              "to DEM runs");
  cal->require_subcommand(1);

  auto fa = std::make_shared<FrictionArgs>();
  auto* fr = cal->add_subcommand("friction", "Fit mu(Fr) = mu_min + (mu_sat - mu_min)/(1 + Fr0/Fr) "
                                             "to basal and side-wall friction");
  add_common(fr, *fa);
  fr->add_option("--mu-sat", fa->mu_sat,
                 "free, or a fixed value (default: the runs' wall_friction, else " +
                     text(paper::mu_sat) + ")");
  fr->add_option("--boundary", fa->boundary, "both, basal or wall")
      ->check(CLI::IsMember({"both", "basal", "wall"}))
      ->capture_default_str();
  fr->add_option("--start", fa->start, "starting values mu_min,fr0[,mu_sat] (default: grid search)")
      ->delimiter(',');
  fr->add_option("-o,--output", fa->output,
                 "write the fit: a calibration TOML file, or JSON if FILE ends in .json");
  fr->callback([fa] { run_friction(*fa); });

  auto sa = std::make_shared<ScalingArgs>();
  auto* sc = cal->add_subcommand("scaling", "Fit V_L = H^alpha (a + b sin theta)");
  add_common(sc, *sa);
  sc->add_option("--alpha", sa->alpha, "free, or a fixed exponent")->capture_default_str();
  sc->add_option("-o,--output", sa->output,
                 "write the fit: a calibration TOML file, or JSON if FILE ends in .json");
  sc->callback([sa] { run_scaling(*sa); });

  auto ca = std::make_shared<ClosureArgs>();
  auto* cl = cal->add_subcommand("closures", "Fit every closure the reduced model needs and write "
                                             "the calibration file");
  add_common(cl, *ca);
  cl->add_option("-o,--output", ca->output, "calibration file to write (TOML)")->required();
  cl->add_option("--mu-sat", ca->mu_sat,
                 "free, or a fixed value (default: the runs' wall_friction, else " +
                     text(paper::mu_sat) + ")");
  cl->add_option("--start", ca->start, "friction starting values mu_min,fr0[,mu_sat]")
      ->delimiter(',');
  cl->add_option("--slip-min-fr", ca->slip_min_fr,
                 "leave runs with Fr_b below this out of the slip fit")
      ->capture_default_str();
  cl->add_option("--wall-load", ca->wall_load,
                 "direct: fit lambda/lambda_h = c0 + c1 Fr^p to lambda; moment: K from "
                 "lambda = 2 K z_cm/W and the expansion from z_cm; expansion: K as moment, "
                 "z_cm = H/(2 phi) + a V_L^2/(g cos theta) (docs/calibration.md)")
      ->check(CLI::IsMember({"direct", "moment", "expansion"}))
      ->capture_default_str();
  cl->add_option("--wall-velocity", ca->wall_velocity,
                 "linear: V_w from the [boundary_velocity] line; saturating: also fit "
                 "Fr_w = Fr_L (r0 + (1 - r0) Fr_L^2/(Fr_L^2 + F1^2)) and write it as "
                 "[wall_velocity], which the model then uses (docs/calibration.md, eq. (V1))")
      ->check(CLI::IsMember({"linear", "saturating"}))
      ->capture_default_str();
  cl->add_flag("--allow-partial", ca->allow_partial,
               "write the file even if some fits (not mu(Fr)) are unusable, without them");
  cl->callback([ca] { run_closures(*ca); });

  add_calibrate_rheology(*cal);
}

} // namespace chute::cli
