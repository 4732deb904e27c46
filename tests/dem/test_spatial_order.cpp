// The engine renumbers the grains by position (spatial_order.hpp). A renumbering must be a pure
// relabelling: every grain keeps its data, every contact keeps its spring (seen from whichever
// grain now owns it), and the run goes on as it would have, up to summation order.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <tuple>

#include "chute/common/error.hpp"
#include "chute/dem/io/checkpoint.hpp"
#include "chute/dem/io/h5.hpp"
#include "chute/dem/spatial_order.hpp"
#include "test_helpers.hpp"

using namespace chute;

namespace {

// 2200 grains (above kSpatialOrderMinGrains), walls, flowing: springs on pairs and walls.
dem::Scene bed(int threads = 1) {
  return test::scene({"geometry.length=12", "geometry.width=32", "geometry.holdup=3",
                      "geometry.angle_deg=25", "initial.speed=0.5", "contact.stiffness=2e4",
                      "run.threads=" + std::to_string(threads)});
}

dem::Simulation make(const dem::Scene& s) {
  return dem::Simulation(s, dem::derive_contacts(s), dem::make_initial_packing(s));
}

using PairKey = std::tuple<std::int64_t, std::int64_t, std::int32_t, std::int32_t>;

/// Every listed pair by the ids of its grains (lower id first, images and spring seen from it).
std::map<PairKey, dem::Vec3> springs(const dem::EngineState& s) {
  std::map<PairKey, dem::Vec3> out;
  const auto& p = s.particles;
  const auto& nl = s.list;
  for (std::size_t i = 0; i + 1 < nl.offsets.size(); ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      const auto& en = nl.entries[e];
      const dem::Vec3 h = nl.history[e];
      if (p.id[i] < p.id[en.j])
        out[{p.id[i], p.id[en.j], en.kx, en.ky}] = h;
      else
        out[{p.id[en.j], p.id[i], -en.kx, -en.ky}] = -h;
    }
  return out;
}

bool same_bits(const std::vector<dem::Vec3>& a, const std::vector<dem::Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(dem::Vec3)) == 0;
}

std::map<std::int64_t, std::size_t> index_of(const dem::Particles& p) {
  std::map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < p.size(); ++i) m[p.id[i]] = i;
  return m;
}

} // namespace

TEST_CASE("a fresh bed of more than 2048 grains is numbered by position, a small one is not",
          "[dem][order]") {
  const dem::Scene s = bed();
  const dem::Particles raw = dem::make_initial_packing(s);
  REQUIRE(raw.size() >= dem::kSpatialOrderMinGrains);
  // The packing as made: layer by layer, so a grain's upper neighbours are a layer apart.
  dem::Particles q = raw;
  dem::NeighbourList layered;
  const dem::Periodicity box{s.length, s.width, s.periodic_y};
  layered.rebuild(q, box, s.skin, true);
  const double slab = dem::slab_grains(raw.size(), box, 1.0 + s.skin);
  CHECK(dem::mean_partner_distance(layered) > slab);
  auto sim = make(s);
  const double sorted = dem::mean_partner_distance(sim.neighbour_list());
  INFO("mean partner distance: layered " << dem::mean_partner_distance(layered) << ", by position "
                                         << sorted << ", slab " << slab);
  CHECK(sorted < 0.5 * slab);
  CHECK(sim.particles().id != raw.id); // renumbered ...
  auto ids = sim.particles().id;
  std::sort(ids.begin(), ids.end());
  CHECK(ids == raw.id); // ... a permutation of the same grains

  // Renumbering is due on a decayed order and not right after one.
  CHECK_FALSE(dem::spatial_order_due(sim.save_state(), box, s.skin));
  dem::EngineState decayed = sim.save_state();
  decayed.list = layered;
  decayed.particles = q;
  CHECK(dem::spatial_order_due(decayed, box, s.skin));

  const dem::Scene small = test::scene(test::small_box(6, 3.0, 0));
  const dem::Particles few = dem::make_initial_packing(small);
  REQUIRE(few.size() < dem::kSpatialOrderMinGrains);
  auto sim_small = make(small);
  CHECK(sim_small.particles().id == few.id);
}

TEST_CASE("renumbering keeps every grain's data and every spring, and the run goes on the same",
          "[dem][order][sanitize]") {
  const dem::Scene s = bed();
  auto sim = make(s);
  sim.run(3000); // flowing: sliding and sticking contacts, grains on the base and the walls
  const dem::EngineState before = sim.save_state();
  dem::EngineState after = before;
  // Numbered along x instead of y (the order of a box three widths long): nearly every grain
  // and most pairs change hands, and for this box the order is decayed.
  dem::spatial_order(after, dem::Periodicity{3 * s.width, s.width, s.periodic_y}, s.skin);
  const dem::Periodicity box{s.length, s.width, s.periodic_y};
  REQUIRE(dem::spatial_order_due(after, box, s.skin));
  const auto &p0 = before.particles, &p1 = after.particles;
  REQUIRE(p0.size() == p1.size());
  const auto at = index_of(p1);
  std::size_t moved = 0, walls = 0;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    const std::size_t k = at.at(p0.id[i]);
    moved += k != i;
    CHECK(p1.x[k].x == p0.x[i].x);
    CHECK(p1.x[k].z == p0.x[i].z);
    CHECK(p1.v[k].y == p0.v[i].y);
    CHECK(p1.w[k].x == p0.w[i].x);
    CHECK(p1.f[k].z == p0.f[i].z);
    CHECK(p1.r[k] == p0.r[i]);
    CHECK(p1.inv_i[k] == p0.inv_i[i]);
    CHECK(p1.img_x[k] == p0.img_x[i]);
    CHECK(after.list.x_at_rebuild[k].y == before.list.x_at_rebuild[i].y);
    for (int w = 0; w < 3; ++w) { // listed before and after, with the same spring
      const dem::Vec3 *h0 = before.walls.find(w, std::uint32_t(i)),
                      *h1 = after.walls.find(w, std::uint32_t(k));
      REQUIRE((h0 == nullptr) == (h1 == nullptr));
      if (!h0) continue;
      CHECK(h1->x == h0->x);
      walls += norm2(*h0) > 0;
    }
  }
  CHECK(moved > p0.size() / 2);
  CHECK(walls > 20);
  // The same pairs with the same springs; many now owned by the other grain.
  const auto s0 = springs(before), s1 = springs(after);
  REQUIRE(s0.size() == before.list.entries.size()); // no pair listed twice
  CHECK(s1.size() == s0.size());
  std::size_t loaded = 0, same = 0;
  for (const auto& [key, h] : s0) {
    const auto it = s1.find(key);
    REQUIRE(it != s1.end());
    same += it->second.x == h.x && it->second.y == h.y && it->second.z == h.z;
    loaded += norm2(h) > 0;
  }
  CHECK(same == s0.size());
  CHECK(loaded > 50); // 107 when written: the bed is still settling into its flow
  // Each grain still lists partners below it, in the list's order.
  for (std::size_t i = 0; i + 1 < after.list.offsets.size(); ++i)
    for (std::uint32_t e = after.list.offsets[i]; e < after.list.offsets[i + 1]; ++e)
      REQUIRE(after.list.entries[e].j < i);

  // Both states step on alike: only the order of each force's sum differs (round-off), so
  // after 300 steps the grains agree far below any physical scale; a lost spring or a wrong
  // sign would show at 1e-4 and above. The decayed one is renumbered again at its first list
  // rebuild, inside a step (springs carried through the renumbering and the rebuild).
  auto a = make(s), b = make(s);
  a.load_state(before);
  b.load_state(after);
  const std::uint64_t rebuilds = after.list.rebuild_count;
  a.run(300);
  b.run(300);
  REQUIRE(b.neighbour_list().rebuild_count > rebuilds);
  CHECK(b.particles().id != after.particles.id);                    // renumbered mid-run ...
  CHECK_FALSE(dem::spatial_order_due(b.save_state(), box, s.skin)); // ... back in order
  const auto bi = index_of(b.particles());
  double worst = 0;
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    const std::size_t k = bi.at(a.particles().id[i]);
    worst = std::max({worst, norm(a.particles().x[i] - b.particles().x[k]),
                      norm(a.particles().v[i] - b.particles().v[k]),
                      norm(a.particles().w[i] - b.particles().w[k])});
  }
  INFO("largest difference after 300 steps: " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("a renumbered run repeats itself, resumed or not, on any number of threads",
          "[dem][order][determinism]") {
  auto straight = make(bed(1)), two = make(bed(2));
  straight.run(1200);
  two.run(1200);
  auto first = make(bed(1));
  first.run(500);
  auto resumed = make(bed(1));
  resumed.load_state(first.save_state());
  resumed.run(700);
  CHECK(same_bits(straight.particles().x, resumed.particles().x));
  CHECK(same_bits(straight.particles().w, resumed.particles().w));
  CHECK(same_bits(straight.particles().x, two.particles().x));
  CHECK(same_bits(straight.particles().v, two.particles().v));
}

TEST_CASE("a checkpoint whose list is owned by the lower grains loads as today's list",
          "[dem][order][checkpoint][sanitize]") {
  // Checkpoints written before the force loop ran up through memory list each pair by its
  // lower grain. Such a list, made here by turning today's round entry by entry, must load as
  // the very list it came from: same entries, same springs, bit for bit.
  auto sim = make(bed(1));
  sim.run(400);
  const dem::EngineState now = sim.save_state();
  dem::EngineState old = now;
  dem::NeighbourList& nl = old.list;
  const std::size_t n = old.particles.size();
  std::vector<std::uint32_t> owner(n + 1, 0);
  std::vector<std::pair<std::uint32_t, std::pair<dem::PairEntry, dem::Vec3>>> turned;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
      dem::PairEntry en = nl.entries[e];
      const std::uint32_t j = en.j;
      en.j = std::uint32_t(i);
      en.sx = std::int8_t(-en.sx), en.sy = std::int8_t(-en.sy);
      en.kx = -en.kx, en.ky = std::int16_t(-en.ky);
      turned.push_back({j, {en, -nl.history[e]}});
    }
  std::stable_sort(turned.begin(), turned.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : dem::entry_less(a.second.first, b.second.first);
  });
  for (const auto& t : turned) ++owner[t.first + 1];
  for (std::size_t i = 0; i < n; ++i) owner[i + 1] += owner[i];
  nl.offsets = owner;
  for (std::size_t e = 0; e < turned.size(); ++e) {
    nl.entries[e] = turned[e].second.first;
    nl.history[e] = turned[e].second.second;
  }
  REQUIRE(nl.entries.front().j > 0); // grain 0 lists partners above it: the old orientation

  const std::string path = "test_old_orientation.h5";
  {
    dem::h5::Handle f = dem::h5::create_file(path);
    dem::io::save_engine_state(f.id(), old);
  }
  dem::h5::Handle f = dem::h5::open_file(path, false);
  const dem::EngineState loaded = dem::io::load_engine_state(f.id());
  CHECK(loaded.list.offsets == now.list.offsets);
  REQUIRE(loaded.list.entries.size() == now.list.entries.size());
  std::size_t differ = 0;
  for (std::size_t e = 0; e < now.list.entries.size(); ++e) {
    const dem::PairEntry &a = loaded.list.entries[e], &b = now.list.entries[e];
    differ += a.j != b.j || a.kx != b.kx || a.ky != b.ky || a.sx != b.sx || a.sy != b.sy;
  }
  CHECK(differ == 0);
  CHECK(same_bits(loaded.list.history, now.list.history));
  std::remove(path.c_str());
}

TEST_CASE("a checkpoint with one wall spring per grain loads and runs on as the walls' lists",
          "[dem][order][checkpoint][sanitize]") {
  // Checkpoints written before the walls had lists hold three dense arrays of springs, one per
  // grain and wall. Loaded, the grains with a spring are listed and the first evaluation lists
  // the rest: the run must go on bit for bit as from today's checkpoint.
  auto sim = make(bed(1));
  sim.run(400);
  const dem::EngineState now = sim.save_state();
  std::size_t springs_on_walls = 0;
  const std::string a = "test_walls_new.h5", b = "test_walls_old.h5";
  for (const std::string& path : {a, b}) {
    dem::h5::Handle f = dem::h5::create_file(path);
    dem::io::save_engine_state(f.id(), now);
    if (path == b)
      for (int w = 0; w < 3; ++w) {
        const std::string name = "wall_list_" + std::to_string(w);
        REQUIRE(H5Ldelete(f.id(), name.c_str(), H5P_DEFAULT) >= 0);
        std::vector<double> dense(3 * now.particles.size(), 0.0);
        for (std::size_t k = 0; k < now.walls.spring[w].size(); ++k) {
          const dem::Vec3 h = now.walls.spring[w][k];
          const std::size_t i = now.walls.grain[w][k];
          dense[3 * i] = h.x, dense[3 * i + 1] = h.y, dense[3 * i + 2] = h.z;
          springs_on_walls += norm2(h) > 0;
        }
        dem::h5::write(f.id(), "wall_history_" + std::to_string(w), dense.data(),
                       {hsize_t(now.particles.size()), 3});
      }
  }
  REQUIRE(springs_on_walls > 10); // 16 when written
  const auto load = [](const std::string& path) {
    dem::h5::Handle f = dem::h5::open_file(path, false);
    return dem::io::load_engine_state(f.id());
  };
  const dem::EngineState old = load(b);
  CHECK(old.walls.size() < now.walls.size()); // only the grains with a spring, so far
  auto x = make(bed(1)), y = make(bed(1));
  x.load_state(load(a));
  y.load_state(old);
  x.run(300);
  y.run(300);
  CHECK(same_bits(x.particles().x, y.particles().x));
  CHECK(same_bits(x.particles().w, y.particles().w));
  for (int w = 0; w < 3; ++w) CHECK(x.walls().grain[w] == y.walls().grain[w]);
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST_CASE("a checkpoint with neighbour-list offsets out of order is refused before they index",
          "[dem][order][checkpoint][sanitize]") {
  // The offsets were checked in the loop that walks the pairs they delimit: a rise past the
  // number of pairs at grain 0 was walked (out of bounds) before the fall at grain 1 was seen.
  auto sim = make(bed(1));
  sim.run(50);
  const dem::EngineState now = sim.save_state();
  REQUIRE(now.particles.size() > 3);
  const std::string path = "test_offsets_order.h5";
  const auto load_with = [&](std::size_t at, std::uint32_t value) -> std::string {
    {
      dem::h5::Handle f = dem::h5::create_file(path);
      dem::io::save_engine_state(f.id(), now);
      dem::h5::Handle lg = dem::h5::open_group(f.id(), "list");
      std::vector<std::uint32_t> offsets = now.list.offsets;
      offsets[at] = value;
      dem::h5::write(lg.id(), "offsets", offsets);
    }
    dem::h5::Handle f = dem::h5::open_file(path, false);
    try {
      dem::io::load_engine_state(f.id());
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(load_with(0, 0) == ""); // the control: unchanged offsets load
  const std::uint32_t big = 0xFFFFFFF0u;
  CHECK_THAT(load_with(1, big), Catch::Contains("offsets out of order") &&
                                    Catch::Contains("offsets[1] = 4294967280 > offsets[2] = " +
                                                    std::to_string(now.list.offsets[2])));
  CHECK_THAT(load_with(0, 7), Catch::Contains("offsets[0] = 7, expected 0"));
  std::remove(path.c_str());
}

TEST_CASE("a rebuild carries every surviving pair's spring and starts new pairs at zero, as the "
          "list grows or shrinks",
          "[dem][order][rebuild]") {
  // The history moves in place (NeighbourList::carry_history): springs going down the array in
  // one pass, up in another. Every slot gets a distinct value, touching or not, so a spring
  // read after being overwritten, or put in the wrong slot, shows.
  const dem::Scene s = bed();
  auto sim = make(s);
  sim.run(500);
  const dem::Periodicity box = sim.box();
  for (const double squeeze : {0.9, 1.0, 1.1}) {
    dem::EngineState st = sim.save_state();
    for (std::size_t e = 0; e < st.list.history.size(); ++e)
      st.list.history[e] = {1.0 + double(e), -double(e), 0.5 * double(e)};
    const auto old_springs = springs(st);
    // Squeezed or stretched across the channel, and sheared: pairs appear and vanish.
    for (std::size_t i = 0; i < st.particles.size(); ++i) {
      dem::Vec3& x = st.particles.x[i];
      x.z = 1.5 + squeeze * (x.z - 1.5);
      x.y = 0.5 * s.width + squeeze * (x.y - 0.5 * s.width);
      x.x += 0.02 * std::sin(3.0 * x.z + double(i));
    }
    const std::size_t before = st.list.entries.size();
    st.list.rebuild(st.particles, box, s.skin, true);
    const std::size_t after = st.list.entries.size();
    const auto new_springs = springs(st);
    std::size_t kept = 0, fresh = 0, wrong = 0;
    for (const auto& [key, h] : new_springs) {
      const auto it = old_springs.find(key);
      if (it == old_springs.end()) {
        ++fresh;
        wrong += norm2(h) != 0;
      } else {
        ++kept;
        wrong += !(h.x == it->second.x && h.y == it->second.y && h.z == it->second.z);
      }
    }
    INFO("squeeze " << squeeze << ": " << before << " -> " << after << " entries, " << kept
                    << " carried, " << fresh << " new");
    CHECK(wrong == 0);
    CHECK(kept > after / 2);
    if (squeeze < 1) CHECK(after > before);
    if (squeeze > 1) CHECK(after < before);
    CHECK(fresh > 0);
  }
}
