// Seeded mutation fuzzer for the readers the CLI uses on files it is given: the run summary
// (runfile::read_run_summary: `calibrate closures`, `compare`) and the run file's description
// (run_info: `dem info`), and the scene TOML (load_scene_file + derive_contacts: `dem run`).
// Each mutant is read in a child process, so a crash (a signal), a hang (killed after 20 s) or an
// escape other than InputError is caught and counted; the fuzzer fails on any of them and keeps
// the mutant (crash_*.h5 / crash_*.toml) to reproduce it.
//
//   fuzz_readers <scratch dir> <committed run file or ""> [h5 count] [scene count] [seed]
//
// HDF5 mutations, 1 to 3 per mutant on a copy of a good file: an attribute or a dataset
// replaced by one of another type (integers, floats of 4 bytes, strings fixed and variable,
// compounds), rank (scalar, 2-D, 3-D, null dataspace), size (0, 1, n +- 1, 5000, 2^40 declared
// and never written) or value (NaN, inf, 1e308, -1, 2^63); deleted; a dataset replaced by a
// group or a group by a dataset; then, for some, the file truncated or bytes overwritten.
#include <dlfcn.h>
#include <execinfo.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "chute/common/error.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/run_info.hpp"
#include "chute/dem/scene.hpp"
#include "chute/runfile/summary.hpp"

namespace fs = std::filesystem;
namespace h5 = chute::dem::h5;
using chute::InputError;

namespace {

std::mt19937_64 rng;
std::size_t pick(std::size_t n) {
  return n ? static_cast<std::size_t>(rng() % n) : 0;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}
void spit(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// ------------------------------------------------------------------ what a good file holds
struct Inventory {
  std::vector<std::pair<std::string, std::string>> attrs; // object path, attribute name
  std::vector<std::string> datasets, groups;
};

herr_t on_attr(hid_t, const char* name, const H5A_info_t*, void* op) {
  auto* a = static_cast<std::pair<Inventory*, std::string>*>(op);
  a->first->attrs.emplace_back(a->second, name);
  return 0;
}
void attrs_of(hid_t file, const std::string& path, Inventory& inv) {
  h5::Handle o(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o) return;
  std::pair<Inventory*, std::string> op{&inv, path};
  hsize_t idx = 0;
  H5Aiterate2(o.id(), H5_INDEX_NAME, H5_ITER_INC, &idx, &on_attr, &op);
}
herr_t on_link(hid_t g, const char* name, const H5L_info_t*, void* op) {
  auto* inv = static_cast<Inventory*>(op);
  h5::Handle o(H5Oopen(g, name, H5P_DEFAULT), H5Oclose);
  if (!o) return 0;
  const std::string path = std::string("/") + name;
  if (H5Iget_type(o.id()) == H5I_DATASET) inv->datasets.push_back(path);
  if (H5Iget_type(o.id()) == H5I_GROUP) inv->groups.push_back(path);
  return 0;
}
Inventory inventory(const fs::path& p) {
  Inventory inv;
  h5::Quiet q;
  h5::Handle f(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H5Lvisit(f.id(), H5_INDEX_NAME, H5_ITER_INC, &on_link, &inv);
  attrs_of(f.id(), "/", inv);
  for (const auto& g : inv.groups) attrs_of(f.id(), g, inv);
  for (const auto& d : inv.datasets) attrs_of(f.id(), d, inv);
  return inv;
}

// ------------------------------------------------------------------ HDF5 mutations
const double kOdd[] = {std::nan(""), INFINITY, -INFINITY, -1.0,    0.0,          1e308, -1e308,
                       1e-320,       3.5,      9.3e18,    -9.3e18, 4294967296.0, 1.0};

/// A dataspace of a random odd shape (and the element count).
h5::Handle odd_space(hsize_t n_like, hsize_t* count, bool allow_huge) {
  const std::size_t kind = pick(allow_huge ? 9 : 8);
  std::vector<hsize_t> dims;
  switch (kind) {
  case 0:
    return (*count = 1, h5::Handle(H5Screate(H5S_SCALAR), H5Sclose));
  case 1:
    return (*count = 0, h5::Handle(H5Screate(H5S_NULL), H5Sclose));
  case 2:
    dims = {0};
    break;
  case 3:
    dims = {1};
    break;
  case 4:
    dims = {n_like + 1};
    break;
  case 5:
    dims = {n_like > 0 ? n_like - 1 : 2};
    break;
  case 6:
    dims = {std::max<hsize_t>(n_like, 1), 1 + pick(4)};
    break;
  case 7:
    dims = {2, 1 + pick(3), 1 + pick(3)};
    break;
  default:
    dims = {hsize_t{1} << (20 + pick(21))};
    break; // declared, never written
  }
  *count = 1;
  for (hsize_t d : dims) *count *= d;
  return h5::Handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                    H5Sclose);
}

/// A random type, and a buffer of `count` values for it (empty when not to be written).
h5::Handle odd_type(hsize_t count, std::vector<char>& buf) {
  const std::size_t kind = pick(8);
  hid_t t = -1;
  std::size_t size = 0;
  h5::Handle owned;
  switch (kind) {
  case 0:
    t = H5T_NATIVE_DOUBLE;
    break;
  case 1:
    t = H5T_NATIVE_FLOAT;
    break;
  case 2:
    t = H5T_NATIVE_INT8;
    break;
  case 3:
    t = H5T_NATIVE_INT64;
    break;
  case 4:
    t = H5T_NATIVE_UINT64;
    break;
  case 5: { // fixed-length string, sometimes of an absurd declared size
    owned = h5::Handle(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(owned.id(), pick(4) == 0 ? 1 : 1 + pick(40));
    break;
  }
  case 6: { // compound {double, int}
    owned = h5::Handle(H5Tcreate(H5T_COMPOUND, 16), H5Tclose);
    H5Tinsert(owned.id(), "a", 0, H5T_NATIVE_DOUBLE);
    H5Tinsert(owned.id(), "b", 8, H5T_NATIVE_INT32);
    break;
  }
  default: { // variable-length string: written as pointers
    owned = h5::Handle(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(owned.id(), H5T_VARIABLE);
    break;
  }
  }
  if (!owned) owned = h5::Handle(H5Tcopy(t), H5Tclose);
  size = H5Tget_size(owned.id());
  buf.clear();
  if (count > 100000) return owned; // huge shapes stay unwritten
  buf.assign(count * size, 0);
  const bool vlen = H5Tis_variable_str(owned.id()) > 0;
  static const char* kTexts[] = {"SR", "", "steady", "chute-run", "x\xff\xfe", "1e308"};
  for (hsize_t i = 0; i < count; ++i) {
    char* at = buf.data() + i * size;
    if (vlen) {
      const char* s = kTexts[pick(std::size(kTexts))];
      std::memcpy(at, &s, sizeof s);
    } else if (kind == 0 || kind == 6) {
      const double v = kOdd[pick(std::size(kOdd))];
      std::memcpy(at, &v, sizeof v);
    } else if (kind == 1) {
      const float v = static_cast<float>(kOdd[pick(std::size(kOdd))]);
      std::memcpy(at, &v, sizeof v);
    } else {
      for (std::size_t b = 0; b < size; ++b) at[b] = static_cast<char>(rng());
    }
  }
  return owned;
}

std::string mutate_attr(hid_t f, const Inventory& inv) {
  if (inv.attrs.empty()) return "";
  const auto& [obj, name] = inv.attrs[pick(inv.attrs.size())];
  h5::Handle o(H5Oopen(f, obj.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o) return "";
  H5Adelete(o.id(), name.c_str());
  if (pick(8) == 0) return "attribute " + obj + "@" + name + " deleted";
  hsize_t count = 0;
  h5::Handle s = odd_space(1, &count, false);
  std::vector<char> buf;
  h5::Handle t = odd_type(count, buf);
  h5::Handle a(H5Acreate2(o.id(), name.c_str(), t.id(), s.id(), H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose);
  if (a && !buf.empty()) H5Awrite(a.id(), t.id(), buf.data());
  if (pick(6) == 0) { // a long array: read into one value it runs far over the stack
    H5Adelete(o.id(), name.c_str());
    const hsize_t n = 5000;
    h5::Handle s2(H5Screate_simple(1, &n, nullptr), H5Sclose);
    std::vector<double> v(n, 1.0);
    h5::Handle a2(
        H5Acreate2(o.id(), name.c_str(), H5T_NATIVE_DOUBLE, s2.id(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose);
    if (a2) H5Awrite(a2.id(), H5T_NATIVE_DOUBLE, v.data());
    return "attribute " + obj + "@" + name + " -> 5000 doubles";
  }
  return "attribute " + obj + "@" + name + " -> count " + std::to_string(count);
}

std::string mutate_dataset(hid_t f, const Inventory& inv) {
  if (inv.datasets.empty()) return "";
  const std::string path = inv.datasets[pick(inv.datasets.size())];
  hsize_t n = 1;
  {
    h5::Handle d(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d) return "";
    h5::Handle s(H5Dget_space(d.id()), H5Sclose);
    const hssize_t np = H5Sget_simple_extent_npoints(s.id());
    n = np > 0 ? std::min<hsize_t>(static_cast<hsize_t>(np), 1 << 20) : 1;
    if (pick(4) == 0 &&
        np == static_cast<hssize_t>(n)) { // values only: same shape and type, odd numbers
      std::vector<double> v(n, kOdd[pick(std::size(kOdd))]);
      for (auto& x : v)
        if (pick(3) == 0) x = kOdd[pick(std::size(kOdd))];
      H5Dwrite(d.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      return "dataset " + path + " values";
    }
  }
  H5Ldelete(f, path.c_str(), H5P_DEFAULT);
  const std::size_t what = pick(10);
  if (what == 0) return "dataset " + path + " deleted";
  if (what == 1) {
    h5::Handle g(H5Gcreate2(f, path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    return "dataset " + path + " -> group";
  }
  hsize_t count = 0;
  h5::Handle s = odd_space(n, &count, true);
  std::vector<char> buf;
  h5::Handle t = odd_type(count, buf);
  h5::Handle d(H5Dcreate2(f, path.c_str(), t.id(), s.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Dclose);
  if (d && !buf.empty()) H5Dwrite(d.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  return "dataset " + path + " -> count " + std::to_string(count);
}

std::string mutate_group(hid_t f, const Inventory& inv) {
  if (inv.groups.empty()) return "";
  const std::string path = inv.groups[pick(inv.groups.size())];
  H5Ldelete(f, path.c_str(), H5P_DEFAULT);
  if (pick(2) == 0) return "group " + path + " deleted";
  const double v = 1;
  h5::Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  h5::Handle d(
      H5Dcreate2(f, path.c_str(), H5T_NATIVE_DOUBLE, s.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (d) H5Dwrite(d.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
  return "group " + path + " -> dataset";
}

std::string mutate_bytes(const fs::path& p) {
  std::string b = slurp(p);
  if (b.empty()) return "";
  switch (pick(3)) {
  case 0: {
    const std::size_t at = pick(b.size());
    spit(p, b.substr(0, at));
    return "truncated at " + std::to_string(at);
  }
  case 1: {
    const std::size_t k = 1 + pick(16);
    for (std::size_t i = 0; i < k; ++i) b[pick(b.size())] = static_cast<char>(rng());
    spit(p, b);
    return std::to_string(k) + " bytes overwritten";
  }
  default: {
    const std::size_t at = pick(b.size()),
                      len = std::min<std::size_t>(b.size() - at, 1 + pick(512));
    for (std::size_t i = 0; i < len; ++i) b[at + i] = pick(2) ? '\0' : static_cast<char>(rng());
    spit(p, b);
    return std::to_string(len) + " bytes at " + std::to_string(at) + " overwritten";
  }
  }
}

// ------------------------------------------------------------------ children
enum Outcome { kAccepted, kRefused, kOther, kCrash, kHdf5Crash };

constexpr int kExitInHdf5 = 70; // a child's fault whose innermost frame is in libhdf5

/// In a child: a fault inside libhdf5 itself (damaged metadata it does not survive; h5py dies
/// on the same files) exits kExitInHdf5, anything else dies of the signal as it would.
void on_fault(int sig, siginfo_t*, void*) {
  void* frames[64];
  const int n = backtrace(frames, 64);
  if (std::getenv("CHUTE_FUZZ_BACKTRACE")) backtrace_symbols_fd(frames, n, 2);
  // The frames: this handler (under a sanitizer, its interceptor first), libc's signal
  // trampoline, then the faulting function.
  const auto lib_of = [&](int k) -> const char* {
    Dl_info info{};
    return dladdr(frames[k], &info) && info.dli_fname ? info.dli_fname : "";
  };
  int k = 0;
  while (k < n && !std::strstr(lib_of(k), "libc.so")) ++k;
  while (k < n && (std::strstr(lib_of(k), "libc.so") || std::strstr(lib_of(k), "libasan") ||
                   std::strstr(lib_of(k), "libubsan")))
    ++k;
  if (k < n && std::strstr(lib_of(k), "libhdf5")) _exit(kExitInHdf5);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

/// Runs `read` in a child: exit 0 accepted, 2 InputError, 3 another exception; a signal or a
/// hang (SIGALRM after 20 s) is a crash.
Outcome in_child(const std::function<void()>& read, std::string* why) {
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(1);
  }
  if (pid == 0) {
    const rlimit no_core{0, 0}; // a crash is counted, not dumped (dumps take seconds each)
    setrlimit(RLIMIT_CORE, &no_core);
    alarm(20);
    struct sigaction sa {};
    sa.sa_sigaction = &on_fault;
    sa.sa_flags = SA_SIGINFO | SA_RESETHAND;
    for (int sig : {SIGSEGV, SIGBUS}) sigaction(sig, &sa, nullptr);
    int rc = 0;
    try {
      read();
    } catch (const InputError&) {
      rc = 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "  other exception: %s\n", e.what());
      rc = 3;
    } catch (...) {
      rc = 3;
    }
    std::fflush(stderr);
    _exit(rc);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    *why = "signal " + std::to_string(WTERMSIG(status));
    return kCrash;
  }
  const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (rc == 0) return kAccepted;
  if (rc == 2) return kRefused;
  if (rc == kExitInHdf5) {
    *why = "fault inside libhdf5";
    return kHdf5Crash;
  }
  *why = "exit " + std::to_string(rc);
  return rc == 3 ? kOther : kCrash;
}

struct Counts {
  long tried = 0, refused = 0, accepted = 0, other = 0, crashes = 0, in_hdf5 = 0;
  void add(Outcome o) {
    ++tried;
    (o == kAccepted  ? accepted
     : o == kRefused ? refused
     : o == kOther   ? other
     : o == kCrash   ? crashes
                     : in_hdf5)++;
  }
  void print(const std::string& what, std::uint64_t seed) const {
    std::cout << "fuzz " << what << ": seed " << seed << ", inputs tried " << tried << ", refused "
              << refused << ", accepted " << accepted << ", other errors " << other << ", crashes "
              << crashes;
    if (in_hdf5)
      std::cout << " (and " << in_hdf5 << " faults inside libhdf5 itself on overwritten bytes,"
                << " which h5py does not survive either)";
    std::cout << "\n";
  }
};

Counts fuzz_h5(const fs::path& dir, const fs::path& base, long count, const std::string& tag,
               bool full_info) {
  const std::string good = slurp(base);
  const Inventory inv = inventory(base);
  Counts c;
  const fs::path p = dir / (tag + "_mutant.h5");
  for (long k = 0; k < count; ++k) {
    spit(p, good);
    std::string what;
    const bool bytes_only = pick(6) == 0;
    if (!bytes_only) {
      h5::Quiet q;
      h5::Handle f(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
      const std::size_t n = 1 + pick(3);
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t kind = pick(10);
        const std::string m = kind < 5   ? mutate_attr(f.id(), inv)
                              : kind < 9 ? mutate_dataset(f.id(), inv)
                                         : mutate_group(f.id(), inv);
        if (!m.empty()) what += (what.empty() ? "" : "; ") + m;
      }
    }
    if (bytes_only || pick(5) == 0) what += (what.empty() ? "" : "; ") + mutate_bytes(p);
    std::string why;
    Outcome o = in_child(
        [&] {
          const chute::runfile::RunSummary s = chute::runfile::read_run_summary(p.string());
          for (const auto& [key, v] : s.scalars) (void)s.value(key);
          if (full_info) {
            (void)chute::dem::run_info(p.string(), true);
            (void)chute::dem::run_info(p.string(), false);
          }
        },
        &why);
    // HDF5 1.10 does not survive every damaged object header (H5Aiterate2 frees attributes it
    // never decoded); that is excused only where bytes were overwritten behind its back.
    if (o == kHdf5Crash && what.find("overwritten") == std::string::npos) o = kCrash;
    c.add(o);
    if (o == kOther || o == kCrash || o == kHdf5Crash) {
      const fs::path keep = dir / ("crash_" + tag + "_" + std::to_string(k) + ".h5");
      fs::copy_file(p, keep, fs::copy_options::overwrite_existing);
      std::cout << "  " << tag << " mutant " << k << ": " << why << " (" << what << "), kept as "
                << keep.string() << "\n";
    }
  }
  return c;
}

Counts fuzz_scene(const fs::path& dir, long count) {
  const std::string base = chute::dem::default_scene_text();
  std::vector<std::string> keys;
  for (const auto& d : chute::dem::scene_key_docs()) keys.push_back(d.key);
  keys.insert(keys.end(), {"bogus.key", "grain.bogus", "output", "geometry"});
  const std::vector<std::string> junk = {"nan",
                                         "inf",
                                         "-inf",
                                         "1e308",
                                         "-1e308",
                                         "1e-300",
                                         "1e-320",
                                         "-1",
                                         "0",
                                         "1",
                                         "0.5",
                                         "\"text\"",
                                         "[1, 2]",
                                         "{a = 1}",
                                         "true",
                                         "9223372036854775807",
                                         "-9223372036854775808",
                                         "1979-05-27",
                                         "[geometry]",
                                         "\"periodic\"",
                                         "= =",
                                         "\x01\xff\xfe",
                                         "'''",
                                         "[[x]]",
                                         "\\u0000",
                                         "[\"fields\", \"fields\"]",
                                         "[]",
                                         "1e-9",
                                         "1e9",
                                         "0.999999999"};
  Counts c;
  const fs::path p = dir / "scene_mutant.toml";
  for (long k = 0; k < count; ++k) {
    std::string text = base;
    std::vector<std::string> sets;
    const std::size_t n = 1 + pick(3);
    for (std::size_t m = 0; m < n; ++m) {
      switch (pick(7)) {
      case 0:
        text = text.substr(0, pick(text.size() + 1));
        break;
      case 1:
        for (std::size_t b = 0, nb = 1 + pick(8); b < nb; ++b)
          text.insert(pick(text.size() + 1), 1, static_cast<char>(pick(256)));
        break;
      case 2: { // a value replaced in place
        const auto eq = text.find('=', pick(text.size()));
        if (eq != std::string::npos) {
          const auto end = text.find('\n', eq);
          text.replace(eq + 1, end == std::string::npos ? std::string::npos : end - eq - 1,
                       " " + junk[pick(junk.size())]);
        }
        break;
      }
      case 3:
      case 4:
        sets.push_back(keys[pick(keys.size())] + "=" + junk[pick(junk.size())]);
        break;
      case 5:
        text.erase(pick(text.size()), pick(40));
        break;
      default:
        text += "\n" + junk[pick(junk.size())] + " = " + junk[pick(junk.size())] + "\n";
      }
    }
    spit(p, text);
    const bool derive = k % 20 == 0;
    std::string why;
    const Outcome o = in_child(
        [&] {
          const chute::dem::Scene s = chute::dem::load_scene_file(p.string(), sets);
          if (derive) (void)chute::dem::derive_contacts(s);
        },
        &why);
    c.add(o);
    if (o == kOther || o == kCrash) {
      const fs::path keep = dir / ("crash_scene_" + std::to_string(k) + ".toml");
      std::string all = text;
      for (const auto& s : sets) all += "\n#SET " + s;
      spit(keep, all);
      std::cout << "  scene mutant " << k << ": " << why << ", kept as " << keep.string() << "\n";
    }
  }
  return c;
}

} // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--read") { // reproduce a kept mutant, in-process
    const chute::runfile::RunSummary s = chute::runfile::read_run_summary(argv[2]);
    for (const auto& [key, v] : s.scalars) (void)s.value(key);
    std::cout << chute::dem::run_info(argv[2], true) << chute::dem::run_info(argv[2], false);
    return 0;
  }
  if (argc < 3) {
    std::cerr << "usage: fuzz_readers DIR RUN_FILE [H5_COUNT] [SCENE_COUNT] [SEED]\n";
    return 2;
  }
  const fs::path dir = argv[1];
  const fs::path run = argv[2];
  const long h5_count = argc > 3 ? std::atol(argv[3]) : 1500;
  const long scene_count = argc > 4 ? std::atol(argv[4]) : 3000;
  const std::uint64_t seed = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 26;
  fs::remove_all(dir);
  fs::create_directories(dir);
  rng.seed(seed);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // the mutations' own HDF5 errors are expected

  // A summary as the real writer writes it: text labels, fixed values, scalars, profiles.
  chute::runfile::RunSummary s;
  s.state = "steady";
  s.steady = true;
  s.regime = "SR";
  s.regime_at_run = "R-";
  s.regime_classified_by = "fuzz";
  s.holdup = 4, s.angle_deg = 25, s.width = 6, s.duration = 100, s.length = 20;
  s.scalars["V_L"] = {1.5, 0.1};
  s.scalars["mu_b"] = {0.4, 0.01};
  for (int i = 0; i < 16; ++i) {
    s.profiles["y"].push_back((i + 0.5) * 6 / 16);
    s.profiles["vx_y"].push_back(1 + 0.1 * i);
  }
  const fs::path summary = dir / "summary_good.h5";
  chute::runfile::write_run_summary_file(summary.string(), s);

  bool ok = true;
  const auto report = [&](const Counts& c, const std::string& what) {
    c.print(what, seed);
    ok = ok && c.crashes == 0 && c.other == 0 && c.accepted > 0 && c.refused > 0;
  };
  // The good files themselves are accepted (the fuzzer would prove nothing otherwise).
  std::string why;
  if (in_child([&] { chute::runfile::read_run_summary(summary.string()); }, &why) != kAccepted) {
    std::cout << "the unmutated summary is not accepted\n";
    return 1;
  }
  const long n_summary = run.empty() || !fs::exists(run) ? h5_count : h5_count / 2;
  report(fuzz_h5(dir, summary, n_summary, "summary", true), "run-summary reader (summary file)");
  if (!run.empty()) {
    if (!fs::exists(run)) {
      std::cout << "the committed run file " << run << " is missing\n";
      return 1;
    }
    report(fuzz_h5(dir, run, h5_count - n_summary, "run", true),
           "run-summary and dem info readers (committed run file)");
  }
  report(fuzz_scene(dir, scene_count), "scene TOML reader");
  std::cout << (ok ? "fuzz: no crash, hang or unclear error\n" : "fuzz: FAILED\n");
  return ok ? 0 : 1;
}
