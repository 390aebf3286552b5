// A jittered bonded lattice at rest must stay at rest (examples/soil_aggregate's packing:
// particles.jitter_fraction = 0.05, hcp of touching spheres). The jitter makes about half of the
// bonded pairs overlap (3063 of 6305 in the soil aggregate, up to 60 um on r = 0.5 mm); bonds form
// unloaded, so the Hertz repulsion of those overlaps pulled them apart: 137 bonds broke in the
// first 10 steps with no platen touching. The contact of a pair bonded while overlapping counts
// its overlap from the formation distance; the box generator keeps jittered spheres in its box
// (they reached 24 um into the platen at box_min_mm).
#include <dem/geometry.hpp>
#include <dem/scenario.hpp>
#include <dem/simulation.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using dem::Vec3;

namespace {
constexpr double r = 0.5e-3;  // m, examples/soil_aggregate/compression.toml
// Rest tolerance: with nothing loading the specimen the forces are exactly zero, so nothing
// moves (measured: 0 m); the old engine broke 351 bonds and threw particles 5.8 mm in these 2000
// steps. 1e-9 m (2e-6 r) is far above round-off and far below that motion.
constexpr double kRestTolerance = 1e-9;  // m
}  // namespace

namespace {
// The jittered lattice of the first case, bonded with compression.toml's bonds; `locked_in`: the
// bonds' initial_overlap (false: unloaded, the default). Returns the simulation after `steps`, and
// the largest displacement of a particle in `moved` (m).
dem::Simulation jittered_at_rest(bool locked_in, int steps, double& moved, int& overlapping) {
  std::vector<Vec3> c = dem::lattice_fill({-2e-3, -2e-3, -2e-3}, {2e-3, 2e-3, 2e-3}, 2 * r,
                                          dem::Lattice::hexagonal_close_packed, [](const Vec3&) { return true; });
  dem::jitter_sites(c, 0.05 * r, 1);
  dem::SimulationOptions o;
  o.time_step_safety = 0.8;
  o.local_damping = 0.2;
  dem::Simulation sim(o);
  const int soil = sim.add_material({"soil", 1600, 1e7, 0.3});  // compression.toml's soil
  sim.set_pair(soil, soil, {0.3, 0.3, 0.0});
  for (const Vec3& q : c) sim.add_particle(q, r, 0.6e-3, soil);
  dem::BondParameters b;  // compression.toml's bonds
  b.normal_stiffness = 5e9;
  b.tangential_stiffness = 5e9;
  b.critical_normal_stress = 3e4;
  b.critical_tangential_stress = 3e4;
  b.radius = 0.4e-3;
  b.locked_in_overlap = locked_in;
  sim.set_bonds(b);
  sim.time_step();
  REQUIRE(sim.bond_count() > 0);
  overlapping = 0;  // the premise: bonded pairs that overlap at formation
  for (std::size_t k = 0; k < sim.bond_count(); ++k) {
    const auto [i, j] = sim.bond_ends(static_cast<int>(k));
    const Vec3 d = sim.position(j) - sim.position(i);
    if (std::sqrt(dot(d, d)) < 2 * r * (1 - 1e-3)) ++overlapping;
  }
  std::vector<Vec3> x0;
  for (std::size_t i = 0; i < sim.particle_count(); ++i) x0.push_back(sim.position(static_cast<int>(i)));
  sim.run(steps);
  moved = 0;
  for (std::size_t i = 0; i < sim.particle_count(); ++i) {
    const Vec3 d = sim.position(static_cast<int>(i)) - x0[i];
    moved = std::max(moved, std::sqrt(dot(d, d)));
  }
  return sim;
}
}  // namespace

TEST_CASE("a jittered bonded lattice with no load keeps every bond and does not move") {
  double moved = 0;
  int overlapping = 0;
  const dem::Simulation sim = jittered_at_rest(false, 2000, moved, overlapping);
  REQUIRE(overlapping > 0);
  CHECK(sim.broken_bond_count() == 0);
  CHECK(moved <= kRestTolerance);
}

TEST_CASE("bonds.initial_overlap = locked_in keeps the overlaps' repulsion: the same lattice breaks bonds at rest") {
  // Potyondy & Cundall's locked-in forces, the engine before 2026-12-24 (examples/rice_straw's
  // figures): the run the first case's comment gives for the old engine, 351 bonds broken and
  // particles thrown 5.8 mm in 2000 steps, so at least one bond and more than the rest tolerance
  double moved = 0;
  int overlapping = 0;
  const dem::Simulation sim = jittered_at_rest(true, 2000, moved, overlapping);
  REQUIRE(overlapping > 0);
  CHECK(sim.broken_bond_count() > 0);
  CHECK(moved > 1e3 * kRestTolerance);
  // and the key reads as the field: a scenario's [bonds] initial_overlap, a bad value named
  const std::string base = "[[materials]]\nname = \"soil\"\ndensity_kg_m3 = 1600\nshear_modulus_Pa = 1e7\npoisson_ratio = 0.3\n"
                           "[particles]\nradius_mm = 0.5\n[bonds]\n";
  CHECK_FALSE(dem::parse_scenario(base + "[stop]\nmax_steps = 1\n", "a.toml").bonds.params.locked_in_overlap);
  CHECK(dem::parse_scenario(base + "initial_overlap = \"locked_in\"\n[stop]\nmax_steps = 1\n", "a.toml").bonds.params.locked_in_overlap);
  std::string e;
  try {
    (void)dem::parse_scenario(base + "initial_overlap = \"repel\"\n[stop]\nmax_steps = 1\n", "a.toml");
  } catch (const std::exception& x) {
    e = x.what();
  }
  CHECK(e.find("key 'bonds.initial_overlap': expected unloaded or locked_in (got 'repel')") != std::string::npos);
}

TEST_CASE("the box generator keeps jittered spheres in the box: a jittered specimen on its platen stays intact") {
  // compression.toml's specimen and lower platen (top face at box_min_mm z = 0), the upper platen
  // 3.3 mm above the specimen, so that nothing touches it in the steps run
  const std::string text = R"([simulation]
time_step_safety = 0.8
local_damping = 0.2
threads = 1

[[materials]]
name = "soil"
density_kg_m3 = 1600
shear_modulus_Pa = 1e7
poisson_ratio = 0.3

[[materials]]
name = "steel"
density_kg_m3 = 7800
shear_modulus_Pa = 7.9e10
poisson_ratio = 0.3

[[pairs]]
materials = ["soil", "soil"]
restitution = 0.3
static_friction = 0.3

[[pairs]]
materials = ["soil", "steel"]
restitution = 0.3
static_friction = 0.3

[particles]
generator = "box"
packing = "hcp"
material = "soil"
radius_mm = 0.5
contact_radius_mm = 0.6
box_min_mm = [-3.0, -3.0, 0.0]
box_max_mm = [3.0, 3.0, 6.0]
jitter_fraction = 0.05
seed = 1

[bonds]
normal_stiffness_N_m3 = 5e9
tangential_stiffness_N_m3 = 5e9
radius_mm = 0.4
critical_normal_stress_Pa = 2e4
critical_tangential_stress_Pa = 2e4

[[walls]]
name = "lower_platen"
type = "box"
material = "steel"
center_mm = [0.0, 0.0, -1.0]
half_extents_mm = [10.0, 10.0, 1.0]

[[walls]]
name = "upper_platen"
type = "box"
material = "steel"
center_mm = [0.0, 0.0, 10.3]
half_extents_mm = [10.0, 10.0, 1.0]
velocity_mm_min = [0.0, 0.0, -60.0]
measure = true

[stop]
travel_mm = 3.0
)";
  const dem::Scenario s = dem::parse_scenario(text, "jitter_rest.toml");
  dem::Simulation sim = dem::build_simulation(s);
  sim.time_step();
  REQUIRE(sim.bond_count() > 0);
  double outside = 0;  // how far a sphere reaches out of the box (m); 0 inside
  for (std::size_t i = 0; i < sim.particle_count(); ++i) {
    const Vec3 q = sim.position(static_cast<int>(i));
    outside = std::max({outside, -3e-3 - (q.x - r), -3e-3 - (q.y - r), 0.0 - (q.z - r), q.x + r - 3e-3, q.y + r - 3e-3,
                      q.z + r - 6e-3});
  }
  CHECK(outside <= 1e-12);  // round-off of the mm -> m conversion (the old generator: 24.6 um)
  sim.run(2000);  // about 7 ms: the platen (1 mm/s) comes 7 um of its 3.3 mm closer
  CHECK(sim.wall_state(1).force.z == 0.0);  // the upper platen never touched
  CHECK(sim.broken_bond_count() == 0);  // the old engine: 955 broken
}
