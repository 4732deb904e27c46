// Reading a sweep directory back: `chute sweep status` and `chute sweep index`.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0) // see dem/src/scene.cpp
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/common/json.hpp"
#include "chute/common/provenance.hpp"
#include "chute/sweep/sweep.hpp"
#include "sweep_internal.hpp"

namespace chute::sweep {
namespace fs = std::filesystem;

namespace detail {

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError("cannot open '" + p.string() + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void read_run(const fs::path& path, RunFileState& f, std::optional<runfile::RunSummary>& s) {
  f = RunFileState{};
  s.reset();
  std::error_code ec;
  f.exists = fs::exists(path, ec);
  if (!f.exists) return;
  try {
    s = runfile::read_run_summary(path.string());
    f.readable = true;
    f.state = s->state;
    fill_trip_facts(path, *s, f);
  } catch (const std::exception& e) {
    f.error = e.what();
  }
}

std::string relative_to(const fs::path& file, const fs::path& dir) {
  std::error_code ec;
  const fs::path rel = fs::relative(fs::absolute(file), fs::absolute(dir), ec);
  return ec || rel.empty() ? fs::absolute(file).string() : rel.generic_string();
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

SweepMeta read_meta(const fs::path& dir) {
  SweepMeta m;
  const fs::path p = dir / "sweep.toml";
  if (!fs::exists(p)) return m;
  try {
    const toml::table t = toml::parse(read_file(p), p.string());
    m.name = t["name"].value_or<std::string>("");
    m.grid = t["grid"].value_or<std::string>("");
    m.created = t["created"].value_or<std::string>("");
  } catch (const std::exception&) {
  }
  return m;
}

} // namespace detail

bool is_sweep_dir(const fs::path& dir) {
  return fs::is_directory(dir) && fs::is_regular_file(dir / "grid.toml") &&
         fs::is_directory(dir / "runs");
}

std::vector<std::string> vary_keys(const Grid& grid) {
  std::vector<std::string> k;
  for (const auto& a : grid.axes) k.push_back(a.key);
  return k;
}

SweepView inspect_sweep(const fs::path& dir) {
  if (!is_sweep_dir(dir))
    throw InputError("'" + dir.string() +
                     "' is not a sweep directory (it needs grid.toml and runs/, as "
                     "chute sweep run makes)");
  SweepView v;
  v.paths.dir = dir;
  const detail::SweepMeta meta = detail::read_meta(dir);
  v.grid_source = meta.grid;
  const std::string text = detail::read_file(v.paths.grid());
  v.grid = parse_grid(text, meta.grid.empty() ? v.paths.grid().string() : meta.grid, false);
  if (!meta.name.empty()) v.grid.name = meta.name;
  for (const Combination& c : combinations(v.grid)) {
    RunView r;
    r.combination = c;
    r.record = read_record(v.paths.record(c.id));
    RunFileState f;
    detail::read_run(v.paths.run_file(c.id), f, r.summary);
    r.status = current_status(f, r.record, lock_held(v.paths.run_lock(c.id)));
    v.runs.push_back(std::move(r));
  }
  return v;
}

std::vector<IndexEntry> sweep_entries(const SweepView& v, const fs::path& index_dir) {
  std::vector<IndexEntry> out;
  for (const RunView& r : v.runs) {
    IndexEntry e;
    e.run = r.combination.id;
    e.file = detail::relative_to(v.paths.run_file(r.combination.id), index_dir);
    e.status = status_name(r.status);
    for (std::size_t k = 0; k < v.grid.axes.size(); ++k)
      e.vary.push_back(v.grid.axes[k].values[r.combination.choice[k]]);
    e.summary = r.summary;
    out.push_back(std::move(e));
  }
  return out;
}

namespace {

std::map<RunStatus, std::size_t> count(const SweepView& v) {
  std::map<RunStatus, std::size_t> n;
  for (RunStatus s : {RunStatus::Done, RunStatus::Running, RunStatus::Failed,
                      RunStatus::Interrupted, RunStatus::Pending})
    n[s] = 0;
  for (const auto& r : v.runs) ++n[r.status];
  return n;
}

std::string fmt(double x, int digits = 5) {
  if (!std::isfinite(x)) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

std::string labels_of(const std::string& key) {
  return key.substr(key.rfind('.') + 1);
}

} // namespace

std::string status_text(const SweepView& v) {
  const auto n = count(v);
  std::ostringstream os;
  os << "sweep \"" << v.grid.name << "\" in " << v.paths.dir.string();
  if (!v.grid_source.empty()) os << " (grid " << v.grid_source << ")";
  os << ": " << v.runs.size() << " runs: " << n.at(RunStatus::Done) << " done, "
     << n.at(RunStatus::Running) << " running, " << n.at(RunStatus::Failed) << " failed, "
     << n.at(RunStatus::Interrupted) << " interrupted, " << n.at(RunStatus::Pending)
     << " pending\n";
  std::vector<std::string> head = {"run"};
  for (const auto& a : v.grid.axes) head.push_back(labels_of(a.key));
  for (const char* h : {"status", "rank", "time", "steady", "V_L"}) head.push_back(h);
  std::vector<std::vector<std::string>> rows;
  for (const auto& r : v.runs) {
    std::vector<std::string> row = {r.combination.id};
    for (std::size_t k = 0; k < v.grid.axes.size(); ++k)
      row.push_back(v.grid.axes[k].values[r.combination.choice[k]].text);
    row.push_back(status_name(r.status));
    row.push_back(r.record && r.record->rank >= 0 ? std::to_string(r.record->rank) : "-");
    if (r.summary) {
      row.push_back(fmt(r.summary->duration));
      row.push_back(r.summary->steady ? "yes" : "no");
      auto it = r.summary->scalars.find("V_L");
      std::string vl = it == r.summary->scalars.end() ? "-" : fmt(it->second.value);
      if (it != r.summary->scalars.end() && std::isfinite(it->second.stderr_))
        vl += " +- " + fmt(it->second.stderr_, 2);
      row.push_back(vl);
    } else {
      row.insert(row.end(), {"-", "-", "-"});
    }
    rows.push_back(std::move(row));
  }
  std::vector<std::size_t> w(head.size());
  for (std::size_t c = 0; c < head.size(); ++c) {
    w[c] = head[c].size();
    for (const auto& r : rows) w[c] = std::max(w[c], r[c].size());
  }
  auto line = [&](const std::vector<std::string>& r) {
    for (std::size_t c = 0; c < r.size(); ++c)
      os << (c ? "  " : "") << std::left << std::setw(int(c + 1 == r.size() ? 0 : w[c])) << r[c];
    os << "\n";
  };
  line(head);
  for (const auto& r : rows) line(r);
  for (const auto& r : v.runs)
    if (r.status == RunStatus::Failed && r.record && !r.record->message.empty())
      os << "  " << r.combination.id << ": " << r.record->message << "\n";
  return os.str();
}

std::string status_json(const SweepView& v) {
  const auto n = count(v);
  std::ostringstream os;
  os << "{\"name\": " << json_string(v.grid.name)
     << ", \"dir\": " << json_string(v.paths.dir.string())
     << ", \"grid\": " << json_string(v.grid_source) << ", \"runs_total\": " << v.runs.size()
     << ", \"counts\": {";
  bool first = true;
  for (const auto& [s, k] : n) {
    os << (first ? "" : ", ") << json_string(status_name(s)) << ": " << k;
    first = false;
  }
  os << "}, \"runs\": [";
  for (std::size_t i = 0; i < v.runs.size(); ++i) {
    const RunView& r = v.runs[i];
    os << (i ? ", " : "") << "{\"run\": " << json_string(r.combination.id)
       << ", \"file\": " << json_string(v.paths.run_file(r.combination.id).string())
       << ", \"vary\": {";
    for (std::size_t k = 0; k < v.grid.axes.size(); ++k) {
      const VaryValue& x = v.grid.axes[k].values[r.combination.choice[k]];
      os << (k ? ", " : "") << json_string(v.grid.axes[k].key) << ": "
         << (x.numeric ? json_number(x.number) : json_string(x.text));
    }
    os << "}, \"status\": " << json_string(status_name(r.status))
       << ", \"rank\": " << (r.record ? r.record->rank : -1)
       << ", \"exit_code\": " << (r.record ? r.record->exit_code : -1)
       << ", \"message\": " << json_string(r.record ? r.record->message : "");
    if (r.summary) {
      const auto it = r.summary->scalars.find("V_L");
      const bool has = it != r.summary->scalars.end();
      os << ", \"state\": " << json_string(r.summary->state)
         << ", \"time\": " << json_number(r.summary->duration)
         << ", \"steady\": " << (r.summary->steady ? "true" : "false")
         << ", \"V_L\": " << json_number(has ? it->second.value : NAN)
         << ", \"V_L_stderr\": " << json_number(has ? it->second.stderr_ : NAN);
    } else {
      os << ", \"state\": null, \"time\": null, \"steady\": null, \"V_L\": null, "
            "\"V_L_stderr\": null";
    }
    os << "}";
  }
  os << "]}\n";
  return os.str();
}

std::size_t write_index_for(const std::vector<std::string>& paths, const std::string& out_dir,
                            fs::path* written_dir, const std::string& markdown) {
  if (paths.empty()) throw InputError("chute sweep index: give a sweep directory or run files");
  IndexMeta meta;
  meta.command = command_line();
  meta.created = utc_now_iso();
  fs::path out = out_dir;
  std::vector<IndexEntry> entries;
  std::vector<std::string> keys;
  if (paths.size() == 1 && is_sweep_dir(paths[0])) {
    const SweepView v = inspect_sweep(paths[0]);
    if (out.empty()) out = paths[0];
    fs::create_directories(out);
    entries = sweep_entries(v, out);
    keys = vary_keys(v.grid);
    meta.grid_toml = v.grid.text;
  } else {
    if (out.empty())
      out =
          paths.size() == 1 && fs::is_directory(paths[0]) ? fs::path(paths[0]) : fs::current_path();
    fs::create_directories(out);
    std::vector<std::pair<fs::path, bool>> files; // path, named explicitly
    for (const std::string& p : paths) {
      if (fs::is_directory(p)) {
        std::vector<fs::path> found;
        for (const auto& e : fs::recursive_directory_iterator(p))
          if (e.is_regular_file() && e.path().extension() == ".h5" &&
              e.path().filename() != "index.h5")
            found.push_back(e.path());
        std::sort(found.begin(), found.end());
        for (const auto& f : found) files.push_back({f, false});
      } else if (fs::exists(p)) {
        files.push_back({p, true});
      } else {
        throw InputError("chute sweep index: '" + p + "' does not exist");
      }
    }
    for (const auto& [f, explicit_] : files) {
      IndexEntry e;
      RunFileState st;
      detail::read_run(f, st, e.summary);
      if (!st.readable) {
        if (explicit_)
          throw InputError("chute sweep index: '" + f.string() +
                           "' is not a readable chute run "
                           "file: " +
                           st.error);
        std::cerr << "chute sweep index: skipping " << f.string() << " (" << st.error << ")\n";
        continue;
      }
      e.run = f.stem().string();
      e.file = detail::relative_to(f, out);
      const std::string& s = st.state;
      e.status = (s == "finished" || s == "steady") ? "done"
                 : s == "running"                   ? "interrupted"
                                                    : "failed";
      entries.push_back(std::move(e));
    }
  }
  const IndexTable t = build_index(keys, entries);
  write_index_csv(out / "index.csv", t);
  write_index_h5(out / "index.h5", t, meta);
  if (!markdown.empty()) {
    std::ofstream md(markdown, std::ios::binary | std::ios::trunc);
    md << to_markdown(t);
    if (!md) throw RunError("cannot write '" + markdown + "'");
  }
  if (written_dir) *written_dir = out;
  return t.rows;
}

} // namespace chute::sweep
