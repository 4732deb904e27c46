// The run index (chute/sweep/index.hpp): columns, RFC 4180 CSV, and the HDF5 form.
#include "chute/sweep/index.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "chute/common/error.hpp"
#include "chute/common/version.hpp"
#include "chute/dem/io/h5.hpp"

namespace chute::sweep {
namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string number_cell(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? std::string() : (v > 0 ? "inf" : "-inf");
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

IndexColumn text_column(const std::string& name, std::size_t rows) {
  IndexColumn c;
  c.name = name;
  c.texts.assign(rows, "");
  return c;
}

IndexColumn number_column(const std::string& name, std::size_t rows) {
  IndexColumn c;
  c.name = name;
  c.numeric = true;
  c.numbers.assign(rows, kNaN);
  return c;
}

// A variable-length UTF-8 string type (h5py reads it as str).
h5::Handle vlen_utf8() {
  h5::Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.id(), H5T_VARIABLE);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  return t;
}

void write_strings(hid_t parent, const std::string& name, const std::vector<std::string>& v) {
  h5::Handle t = vlen_utf8();
  hsize_t n = v.size();
  h5::Handle s(H5Screate_simple(1, &n, nullptr), H5Sclose);
  h5::Handle d(
      H5Dcreate2(parent, name.c_str(), t.id(), s.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!d) throw RunError("cannot create HDF5 dataset '" + name + "'");
  std::vector<const char*> p;
  for (const auto& x : v) p.push_back(x.c_str());
  if (n && H5Dwrite(d.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0)
    throw RunError("cannot write HDF5 dataset '" + name + "' (disk full?)");
}

void write_string_list_attr(hid_t obj, const char* name, const std::vector<std::string>& v) {
  h5::Handle t = vlen_utf8();
  hsize_t n = v.size();
  h5::Handle s(H5Screate_simple(1, &n, nullptr), H5Sclose);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  h5::Handle a(H5Acreate2(obj, name, t.id(), s.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a) throw RunError(std::string("cannot create HDF5 attribute '") + name + "'");
  std::vector<const char*> p;
  for (const auto& x : v) p.push_back(x.c_str());
  if (n) H5Awrite(a.id(), t.id(), p.data());
}

// Reads a 1-D string array (dataset or attribute) whatever its string flavour.
std::vector<std::string> read_strings(hid_t obj, hid_t space, hid_t file_type, bool attribute) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<std::string> out;
  if (n <= 0) return out;
  // Each variable-length string takes at least one byte of the file, a fixed one its size.
  const bool vlen = H5Tis_variable_str(file_type) > 0;
  h5::check_fits_in_file(obj, static_cast<hsize_t>(n), vlen ? 1 : H5Tget_size(file_type),
                         "a string array of " + std::to_string(n) + " elements");
  if (vlen) {
    h5::Handle mt = vlen_utf8();
    std::vector<char*> p(static_cast<std::size_t>(n), nullptr);
    const herr_t rc = attribute ? H5Aread(obj, mt.id(), p.data())
                                : H5Dread(obj, mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
    if (rc < 0) throw InputError("cannot read a string array (damaged file)");
    for (char* s : p) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(mt.id(), space, H5P_DEFAULT, p.data());
    return out;
  }
  const std::size_t len = H5Tget_size(file_type);
  h5::Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt.id(), len);
  std::vector<char> buf(len * static_cast<std::size_t>(n) + 1, '\0');
  const herr_t rc = attribute ? H5Aread(obj, mt.id(), buf.data())
                              : H5Dread(obj, mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  if (rc < 0) throw InputError("cannot read a string array (damaged file)");
  for (hssize_t i = 0; i < n; ++i) {
    const char* b = buf.data() + i * len;
    out.emplace_back(b, strnlen(b, len));
  }
  return out;
}

void replace_file(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw RunError("cannot rename '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
}

} // namespace

const IndexColumn* IndexTable::find(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

const std::vector<std::string>& fixed_summary_columns() {
  static const std::vector<std::string> c = {
      "state",     "steady", "steady_since", "regime",         "duration",      "holdup",
      "angle_deg", "length", "width",        "grain_friction", "wall_friction", "stiffness"};
  return c;
}

IndexTable build_index(const std::vector<std::string>& vary_keys,
                       const std::vector<IndexEntry>& entries) {
  const std::size_t n = entries.size();
  IndexTable t;
  t.rows = n;
  IndexColumn run = text_column("run", n), file = text_column("file", n),
              status = text_column("status", n);
  for (std::size_t i = 0; i < n; ++i) {
    run.texts[i] = entries[i].run;
    file.texts[i] = entries[i].file;
    status.texts[i] = entries[i].status;
  }
  t.columns = {std::move(run), std::move(file), std::move(status)};

  // Varied keys: numbers when every value is a number (booleans as 0/1), text otherwise.
  for (std::size_t k = 0; k < vary_keys.size(); ++k) {
    bool numeric = true;
    for (const auto& e : entries)
      if (k >= e.vary.size() || !e.vary[k].numeric) numeric = false;
    IndexColumn c = numeric ? number_column(vary_keys[k], n) : text_column(vary_keys[k], n);
    for (std::size_t i = 0; i < n; ++i) {
      if (k >= entries[i].vary.size()) continue;
      if (numeric)
        c.numbers[i] = entries[i].vary[k].number;
      else
        c.texts[i] = entries[i].vary[k].text;
    }
    t.columns.push_back(std::move(c));
  }

  IndexColumn state = text_column("state", n), regime = text_column("regime", n);
  IndexColumn steady = number_column("steady", n);
  const char* const numbers[] = {"steady_since",   "duration",      "holdup",
                                 "angle_deg",      "length",        "width",
                                 "grain_friction", "wall_friction", "stiffness"};
  std::vector<IndexColumn> fixed;
  for (const char* name : numbers) fixed.push_back(number_column(name, n));
  std::set<std::string> scalar_keys;
  for (std::size_t i = 0; i < n; ++i) {
    if (!entries[i].summary) continue;
    const runfile::RunSummary& s = *entries[i].summary;
    state.texts[i] = s.state;
    regime.texts[i] = s.regime;
    steady.numbers[i] = s.steady ? 1.0 : 0.0;
    const double v[] = {s.steady_since, s.duration,       s.holdup,        s.angle_deg, s.length,
                        s.width,        s.grain_friction, s.wall_friction, s.stiffness};
    for (std::size_t k = 0; k < std::size(v); ++k) fixed[k].numbers[i] = v[k];
    for (const auto& [key, _] : s.scalars) scalar_keys.insert(key);
  }
  t.columns.push_back(std::move(state));
  t.columns.push_back(std::move(steady));
  t.columns.push_back(std::move(fixed[0]));
  t.columns.push_back(std::move(regime));
  for (std::size_t k = 1; k < fixed.size(); ++k) t.columns.push_back(std::move(fixed[k]));

  for (const std::string& key : scalar_keys) {
    if (t.find(key) || t.find(key + "_stderr")) continue; // a name the fixed columns already use
    IndexColumn v = number_column(key, n), e = number_column(key + "_stderr", n);
    for (std::size_t i = 0; i < n; ++i) {
      if (!entries[i].summary) continue;
      auto it = entries[i].summary->scalars.find(key);
      if (it == entries[i].summary->scalars.end()) continue;
      v.numbers[i] = it->second.value;
      e.numbers[i] = it->second.stderr_;
    }
    t.columns.push_back(std::move(v));
    t.columns.push_back(std::move(e));
  }
  return t;
}

std::string to_csv(const IndexTable& t) {
  std::string out;
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    if (c) out += ',';
    out += csv_field(t.columns[c].name);
  }
  out += "\r\n";
  for (std::size_t i = 0; i < t.rows; ++i) {
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      const IndexColumn& col = t.columns[c];
      if (c) out += ',';
      out += col.numeric ? number_cell(col.numbers[i]) : csv_field(col.texts[i]);
    }
    out += "\r\n";
  }
  return out;
}

std::string to_markdown(const IndexTable& t) {
  auto g4 = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return std::string(buf);
  };
  struct Col {
    std::string head;
    const IndexColumn* value;
    const IndexColumn* err;
  };
  std::vector<Col> cols;
  const std::pair<const char*, const char*> plain[] = {
      {"run", "run"},           {"H", "holdup"},
      {"θ (°)", "angle_deg"},   {"k_n", "stiffness"},
      {"state", "state"},       {"regime", "regime"},
      {"duration", "duration"}, {"steady since", "steady_since"}};
  for (const auto& [head, name] : plain)
    if (const IndexColumn* c = t.find(name)) cols.push_back({head, c, nullptr});
  for (const char* name :
       {"V_L", "V_b", "V_w", "mu_b", "mu_w", "lambda", "balance_residual", "final_acceleration"})
    if (const IndexColumn* c = t.find(name))
      cols.push_back({name, c, t.find(std::string(name) + "_stderr")});
  std::string out = "|";
  for (const Col& c : cols) out += " " + c.head + " |";
  out += "\n|";
  for (std::size_t k = 0; k < cols.size(); ++k) out += "---|";
  out += "\n";
  for (std::size_t i = 0; i < t.rows; ++i) {
    out += "|";
    for (const Col& c : cols) {
      std::string cell;
      if (!c.value->numeric) {
        cell = c.value->texts[i];
      } else if (std::isfinite(c.value->numbers[i])) {
        cell = g4(c.value->numbers[i]);
        if (c.err && std::isfinite(c.err->numbers[i])) cell += " ± " + g4(c.err->numbers[i]);
      }
      for (char& ch : cell)
        if (ch == '|') ch = '/';
      out += " " + cell + " |";
    }
    out += "\n";
  }
  return out;
}

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, field_started = false;
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      if (field_started && !field.empty())
        throw InputError("CSV line " + std::to_string(line) + ": a quote inside an unquoted field");
      quoted = true;
      field_started = true;
    } else if (c == ',') {
      row.push_back(std::move(field));
      field.clear();
      field_started = false;
    } else if (c == '\r' || c == '\n') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      row.push_back(std::move(field));
      field.clear();
      field_started = false;
      rows.push_back(std::move(row));
      row.clear();
      ++line;
    } else {
      field += c;
      field_started = true;
    }
  }
  if (quoted) throw InputError("CSV: a quoted field is not closed at the end of the text");
  if (field_started || !row.empty()) {
    row.push_back(std::move(field));
    rows.push_back(std::move(row));
  }
  return rows;
}

void write_index_csv(const fs::path& path, const IndexTable& t) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RunError("cannot write '" + tmp.string() + "'");
    out << to_csv(t);
    if (!out) throw RunError("cannot write '" + tmp.string() + "' (disk full?)");
  }
  replace_file(tmp, path);
}

void write_index_h5(const fs::path& path, const IndexTable& t, const IndexMeta& meta) {
  const fs::path tmp = path.string() + ".tmp";
  {
    h5::Quiet quiet;
    h5::Handle f = h5::create_file(tmp.string());
    h5::attr(f.id(), "chute_format", kIndexFormatName);
    h5::attr(f.id(), "chute_format_version", kIndexFormatVersion);
    h5::attr(f.id(), "code_version", std::string(kVersion) + " (" + kGitVersion + ")");
    h5::attr(f.id(), "command", meta.command);
    h5::attr(f.id(), "created", meta.created);
    if (!meta.grid_toml.empty()) h5::attr(f.id(), "grid_toml", meta.grid_toml);
    h5::Handle g = h5::create_group(f.id(), "runs");
    std::vector<std::string> names;
    for (const auto& c : t.columns) {
      names.push_back(c.name);
      if (c.numeric)
        h5::write(g.id(), c.name, c.numbers);
      else
        write_strings(g.id(), c.name, c.texts);
    }
    write_string_list_attr(g.id(), "columns", names);
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0)
      throw RunError("cannot write '" + tmp.string() + "' (disk full?)");
  }
  replace_file(tmp, path);
}

IndexTable read_index_h5(const fs::path& path, IndexMeta* meta) {
  h5::Quiet quiet;
  h5::Handle f = h5::open_file(path.string(), false);
  std::string format;
  long long version = 0;
  h5::read_attr(f.id(), "chute_format", format);
  h5::read_attr(f.id(), "chute_format_version", version);
  if (format != kIndexFormatName)
    throw InputError("'" + path.string() + "' is not a chute sweep index (chute_format = \"" +
                     format + "\")");
  if (version > kIndexFormatVersion)
    throw InputError("'" + path.string() + "' is index format version " + std::to_string(version) +
                     "; this chute reads up to " + std::to_string(kIndexFormatVersion));
  if (meta) {
    h5::read_attr(f.id(), "command", meta->command);
    h5::read_attr(f.id(), "created", meta->created);
    h5::read_attr(f.id(), "grid_toml", meta->grid_toml);
  }
  h5::Handle g = h5::open_group(f.id(), "runs");
  if (H5Aexists(g.id(), "columns") <= 0)
    throw InputError("'" + path.string() + "': /runs has no 'columns' attribute");
  h5::Handle a(H5Aopen(g.id(), "columns", H5P_DEFAULT), H5Aclose);
  h5::Handle as(H5Aget_space(a.id()), H5Sclose);
  h5::Handle at(H5Aget_type(a.id()), H5Tclose);
  const std::vector<std::string> names = read_strings(a.id(), as.id(), at.id(), true);
  IndexTable t;
  for (const std::string& name : names) {
    h5::Handle d(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d) throw InputError("'" + path.string() + "': no dataset /runs/" + name);
    h5::Handle ds(H5Dget_space(d.id()), H5Sclose);
    h5::Handle dt(H5Dget_type(d.id()), H5Tclose);
    IndexColumn c;
    c.name = name;
    if (H5Tget_class(dt.id()) == H5T_STRING) {
      c.texts = read_strings(d.id(), ds.id(), dt.id(), false);
      t.rows = c.texts.size();
    } else {
      c.numeric = true;
      c.numbers = h5::read<double>(g.id(), name);
      t.rows = c.numbers.size();
    }
    t.columns.push_back(std::move(c));
  }
  return t;
}

} // namespace chute::sweep
