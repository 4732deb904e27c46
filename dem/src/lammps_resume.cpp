// Resuming a LAMMPS run of an export folder (chute/dem/lammps_bridge.hpp): what a previous run
// left, and the dumps cut back to a restart so that the resumed run appends what follows it.
#include <filesystem>
#include <fstream>
#include <string>
#ifndef TOML_ASSERT
#define TOML_ASSERT(expr) static_cast<void>(0)
#endif
#include <toml++/toml.h>

#include "chute/common/error.hpp"
#include "chute/dem/contact/coefficients.hpp"
#include "chute/dem/lammps_bridge.hpp"
#include "lammps_bridge_internal.hpp"

namespace chute::dem {

namespace fs = std::filesystem;

namespace lammps {

std::vector<DumpFrame> dump_frames(const std::string& path, std::uint64_t& end) {
  std::vector<DumpFrame> frames;
  end = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return frames;
  std::string line;
  std::uint64_t at = 0;
  // One line, whole: a kill may cut the last one short (no newline).
  auto next = [&] {
    if (!std::getline(in, line) || in.eof()) return false;
    at += line.size() + 1;
    return true;
  };
  auto number = [&](std::uint64_t& v) {
    try {
      v = std::stoull(line);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  };
  while (true) {
    const std::uint64_t start = at;
    if (!next() || line != "ITEM: TIMESTEP") break;
    std::uint64_t step = 0, rows = 0;
    bool whole = next() && number(step) && next() && line.rfind("ITEM: NUMBER OF", 0) == 0 &&
                 next() && number(rows);
    for (int k = 0; k < 4 && whole; ++k) whole = next(); // BOX BOUNDS and its three lines
    whole = whole && next() && line.rfind("ITEM: ", 0) == 0; // the column names
    for (std::uint64_t r = 0; r < rows && whole; ++r) whole = next();
    if (!whole) break;
    frames.push_back({step, start});
    end = at;
  }
  return frames;
}

} // namespace lammps

LammpsFolderState lammps_folder_state(const Scene& scene, const std::string& dir_name) {
  const fs::path dir(dir_name);
  LammpsFolderState st;
  std::ifstream scene_in(dir / lammps::kScene, std::ios::binary);
  if (!scene_in || !fs::exists(dir / lammps::kManifest) || !fs::exists(dir / lammps::kInput))
    return st;
  const std::string text((std::istreambuf_iterator<char>(scene_in)), {});
  toml::table m;
  try {
    m = toml::parse_file((dir / lammps::kManifest).string());
  } catch (const toml::parse_error&) {
    return st;
  }
  const DerivedContacts c = derive_contacts(scene);
  st.same_export = text == scene.toml_text &&
                   m.at_path("export.format").value_or(0LL) == lammps::kFormatVersion &&
                   m.at_path("schedule.dt").value_or(0.0) == c.dt;
  if (!st.same_export) return st;
  const lammps::Schedule sch = lammps::schedule_of(scene, c.dt);
  std::uint64_t end = 0;
  const auto grains = lammps::dump_frames((dir / lammps::kDump).string(), end);
  const std::uint64_t frames = m.at_path("schedule.frames").value_or(0ULL);
  const std::string pairs = m.at_path("files.pairs").value_or<std::string>("");
  st.finished = !grains.empty() && grains.back().step == sch.end_step && grains.size() == frames;
  if (st.finished && !pairs.empty()) {
    const auto p = lammps::dump_frames((dir / pairs).string(), end);
    st.finished = p.size() == frames && p.back().step == sch.end_step;
  }
  st.checkpoint_every = sch.checkpoint_every;
  if (sch.checkpoint_every && fs::exists(dir / lammps::kResumeInput))
    for (const char* r : lammps::kRestarts)
      if (fs::exists(dir / r)) st.restarts.push_back(r);
  return st;
}

bool lammps_prepare_resume(const Scene& scene, const std::string& dir_name, std::uint64_t step,
                           std::string& why) {
  const fs::path dir(dir_name);
  const DerivedContacts c = derive_contacts(scene);
  const lammps::Schedule sch = lammps::schedule_of(scene, c.dt);
  if (step >= sch.end_step) {
    why = "the restart is at the run's last step " + std::to_string(step);
    return false;
  }
  // The frames the run dumped up to the restart's step, in order: step 0, then every measured
  // step; the dumps are cut after the last of them (what follows, torn or not, is written again).
  std::vector<std::uint64_t> want{0};
  for (std::uint64_t k = 1; k <= step; ++k)
    if (sch.measures(k)) want.push_back(k);
  toml::table m = toml::parse_file((dir / lammps::kManifest).string());
  std::vector<fs::path> dumps{dir / lammps::kDump};
  if (const std::string p = m.at_path("files.pairs").value_or<std::string>(""); !p.empty())
    dumps.push_back(dir / p);
  std::vector<std::uint64_t> cut;
  for (const auto& d : dumps) {
    std::uint64_t end = 0;
    const auto frames = lammps::dump_frames(d.string(), end);
    if (frames.size() < want.size()) {
      why = d.filename().string() + " has " + std::to_string(frames.size()) +
            " whole frames, fewer than the " + std::to_string(want.size()) + " up to step " +
            std::to_string(step);
      return false;
    }
    for (std::size_t k = 0; k < want.size(); ++k)
      if (frames[k].step != want[k]) {
        why = d.filename().string() + ": frame " + std::to_string(k + 1) + " is step " +
              std::to_string(frames[k].step) + ", the schedule's is " + std::to_string(want[k]);
        return false;
      }
    cut.push_back(want.size() < frames.size() ? frames[want.size()].offset : end);
  }
  for (std::size_t k = 0; k < dumps.size(); ++k) fs::resize_file(dumps[k], cut[k]);
  return true;
}

} // namespace chute::dem
