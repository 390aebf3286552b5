// Scenario files, the run loop, and bad input: each bad value stops with a message naming it.
#include <dem/geometry.hpp>
#include <dem/simulation.hpp>

#include "dem_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

namespace {
// the shared short straw (dem_support.hpp), on two threads, cut through
const std::string kBase = dem_test::short_straw("2", "4.5");

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    const dem::Scenario s = dem::parse_scenario(text, "test.toml", sets);
    (void)dem::run(s);
  } catch (const dem::InputError& e) {
    return e.what();
  } catch (const dem::BlowUpError& e) {
    return std::string("BLOWUP ") + e.what();
  }
  return "";
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("straw shear: the force rises, peaks and falls after the cut, identical twice") {
  const dem::Scenario s = dem::parse_scenario(kBase, "test.toml");
  const dem::Result a = dem::run(s);
  const dem::Result b = dem::run(s);
  const dem::Curve& c = a.curve;
  REQUIRE(c.size() > 10);
  CHECK(a.summary.bonds > 0);
  CHECK(a.summary.broken_bonds > 0);
  CHECK(a.summary.peak_force_N > 0.1);
  CHECK(c.force_N[c.size() / 20] < c.force_N[c.peak_index()]);   // rises
  CHECK(c.force_N.back() < 0.5 * a.summary.peak_force_N);        // falls after the cut
  CHECK(a.summary.displacement_at_peak_mm < c.displacement_mm.back());
  CHECK(a.summary.energy_to_peak_J > 0);
  CHECK(a.summary.initial_slope_N_per_mm > 0);
  // bit-identical for the same input and thread count
  CHECK(a.curve.force_N == b.curve.force_N);
  CHECK(a.summary.broken_bonds == b.summary.broken_bonds);
  CHECK(a.summary.dt_mode == "bond_bending");
}

TEST_CASE("the same run on 1 thread gives the same curve (fixed-order gathers)") {
  const dem::Scenario s1 = dem::parse_scenario(kBase, "test.toml", {"simulation.threads=1", "stop.travel_mm=1.0"});
  const dem::Scenario s2 = dem::parse_scenario(kBase, "test.toml", {"simulation.threads=2", "stop.travel_mm=1.0"});
  CHECK(dem::run(s1).curve.force_N == dem::run(s2).curve.force_N);
}

TEST_CASE("unknown keys and syntax errors name the key and the line") {
  const std::string e = error_of(kBase + "\n[extra]\nfoo = 1\n");
  CHECK(contains(e, "unknown table 'extra'"));
  const auto line_of = [](const std::string& text, const std::string& what) {
    return 1 + std::count(text.begin(), text.begin() + static_cast<long>(text.find(what)), '\n');
  };
  const std::string with_extra = kBase + "\n[extra]\nfoo = 1\n";
  CHECK(contains(e, "test.toml:" + std::to_string(line_of(with_extra, "[extra]"))));
  std::string t = kBase;
  t.replace(t.find("length_mm = 6"), 13, "lenght_mm = 6");
  const std::string e2 = error_of(t);
  CHECK(contains(e2, "unknown key 'particles.lenght_mm'"));
  CHECK(contains(e2, "test.toml:" + std::to_string(line_of(t, "lenght_mm"))));
  CHECK(contains(error_of("[simulation\n"), "test.toml:1: TOML syntax error"));
  CHECK(contains(error_of(kBase, {"particles.radius_mmm=0.3"}), "unknown key 'particles.radius_mmm'"));
}

TEST_CASE("bad values stop with a message naming the cause") {
  CHECK(contains(error_of(kBase, {"particles.radius_mm=-0.35"}), "particles.radius_mm"));
  CHECK(contains(error_of(kBase, {"particles.radius_mm=0"}), "must be > 0"));
  CHECK(contains(error_of(kBase, {"materials.straw.density_kg_m3=0"}), "materials[0].density_kg_m3"));
  CHECK(contains(error_of(kBase, {"materials.steel.shear_modulus_Pa=-1"}), "shear_modulus_Pa"));
  CHECK(contains(error_of(kBase, {"materials.straw.poisson_ratio=0.5"}), "poisson_ratio"));
  CHECK(contains(error_of(kBase, {"materials.straw.poisson_ratio=-1.0"}), "(-1, 0.5)"));
  CHECK(contains(error_of(kBase, {"pairs.0.restitution=0"}), "restitution"));
  CHECK(contains(error_of(kBase, {"pairs.0.restitution=1.2"}), "(0, 1]"));
  CHECK(contains(error_of(kBase, {"bonds.normal_stiffness_N_m3=0"}), "bonds.normal_stiffness_N_m3"));
  CHECK(contains(error_of(kBase, {"bonds.tangential_stiffness_N_m3=-3e10"}), "bonds.tangential_stiffness_N_m3"));
}

TEST_CASE("a test too long for its step names the bonds' radius and stiffness where a bond mode sets the step") {
  // helper-51's walk-through: a bond radius ten times its range (2.333 mm on 0.3 mm spheres, within
  // the unit check's 0.01-100 x) set a step of 6.5e-9 s, blamed on a length in m alone
  const std::string big = error_of(kBase, {"bonds.radius_mm=2.8", "stop.max_estimated_steps=20000"});
  CHECK(contains(big, "the test needs about "));
  CHECK(contains(big, " mode of the bonds sets the step: bonds.radius_mm = 2.8 mm, 8 x particles.radius_mm; bonds.normal_stiffness_N_m3 = "));
  CHECK(contains(big, "): a bond radius 8 times the particles' (a slip of the decimal point?), or a length in m where mm is meant?"));
  // the particles' contact setting it (no bonds formed): the length alone is suspected
  const std::string contact = error_of(kBase, {"bonds.enabled=false", "stop.max_estimated_steps=100"});
  CHECK(contains(contact, "speed_scale 1000): a length in m where mm is meant?"));
  CHECK_FALSE(contains(contact, "mode of the bonds sets the step"));
}

TEST_CASE("a straw length or a bond radius in m (or µm) where mm is meant is refused, naming the key") {
  // kBase: 0.35 mm spheres. 0.016 for 16 mm gave one ring of spheres and, in the shear fixture,
  // "touch_particles: no particle lies in its path"; a bond radius of 0.35e-3 mm ran and broke
  // 1931 of 2469 bonds in 10 steps
  std::string e = error_of(kBase, {"particles.length_mm=0.016"});
  CHECK(contains(e, "key 'particles.length_mm': 0.016 mm is shorter than one particle radius (0.35 mm), which leaves one ring of spheres: "
                    "a length in m where mm is meant?"));
  e = error_of(kBase, {"bonds.radius_mm=0.35e-3"});
  CHECK(contains(e, "key 'bonds.radius_mm': 0.00035 mm is 0.001 x particles.radius_mm (0.35 mm)"));
  CHECK(contains(e, "a length in m where mm is meant?"));
  CHECK(contains(error_of(kBase, {"bonds.radius_mm=350"}), "a length in µm where mm is meant?"));
  // at the limits: a straw one particle radius long, bonds of 0.01 and 100 particle radii (35 / 0.35
  // is 100.00000000000001 in doubles) are read
  for (const char* set : {"particles.length_mm=0.35", "bonds.radius_mm=0.0035", "bonds.radius_mm=35"}) {
    CAPTURE(set);
    CHECK_NOTHROW(dem::parse_scenario(kBase, "test.toml", {set}));
  }
  // a radius the scenario does not give (the 0.5 mm default), or bonds that do not form, is not
  // checked: 60 mm spheres (100 mm contact radius) are read without [bonds] radius_mm, or with
  // enabled = false
  const std::string big = "particles.radius_mm=60", contact = "particles.contact_radius_mm=100";
  std::string no_radius = kBase;
  const std::string line = "radius_mm = 0.4\n";
  const auto bonds = no_radius.find("[bonds]");
  REQUIRE(bonds != std::string::npos);
  REQUIRE(no_radius.find(line, bonds) != std::string::npos);
  no_radius.erase(no_radius.find(line, bonds), line.size());
  CHECK_NOTHROW(dem::parse_scenario(no_radius, "test.toml", {big, contact, "particles.length_mm=600"}));
  CHECK_NOTHROW(dem::parse_scenario(kBase, "test.toml", {big, contact, "particles.length_mm=600", "bonds.enabled=false"}));
  CHECK_THROWS_WITH_AS(dem::parse_scenario(kBase, "test.toml", {big, contact, "particles.length_mm=600"}),
                       doctest::Contains("key 'bonds.radius_mm': 0.4 mm is 0.00667 x particles.radius_mm (60 mm)"), dem::InputError);
}

TEST_CASE("a time step override above the stable limit is refused, naming the limit and its mode") {
  const std::string e = error_of(kBase, {"simulation.time_step_s=1e-5"});
  CHECK(contains(e, "above the stable limit"));
  CHECK(contains(e, "bond_bending"));
}

TEST_CASE("a run that blows up stops naming the time step and its mode, with no result") {
  // unbreakable bonds, so that the instability cannot spend itself in breaking them
  const std::string e = error_of(kBase, {"simulation.time_step_s=2e-6", "simulation.allow_unstable_time_step=true",
                                         "bonds.critical_normal_stress_Pa=1e15", "bonds.critical_tangential_stress_Pa=1e15"});
  CHECK(contains(e, "BLOWUP"));
  CHECK(contains(e, "dt = 2e-06 s"));
  CHECK(contains(e, "bond_bending"));
}

TEST_CASE("a blow-up that reaches a neighbour rebuild before the periodic check stops with the same message") {
  // The example straw at 20x its stable time step: positions go non-finite within the 100 steps
  // between energy checks and move past the Verlet skin; the rebuild used to index outside its
  // cell grid with them (a segmentation fault).
  std::ifstream in(std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/shear.toml");
  REQUIRE(in.good());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string e = error_of(text, {"simulation.time_step_s=2e-6", "simulation.allow_unstable_time_step=true",
                                        "bonds.critical_normal_stress_Pa=1e15", "bonds.critical_tangential_stress_Pa=1e15",
                                        "simulation.threads=1"});
  CHECK(contains(e, "BLOWUP"));
  CHECK(contains(e, "dt = 2e-06 s"));
}

TEST_CASE("particles that do not fit are an error") {
  std::string e = error_of(kBase, {"particles.packing=\"random\"", "particles.count=100000"});
  CHECK(contains(e, "particles do not fit"));
  e = error_of(kBase, {"particles.outer_diameter_mm=0.5", "particles.inner_diameter_mm=0.4"});
  CHECK(contains(e, "particles do not fit"));
}

TEST_CASE("STL input: empty or open surfaces are refused, a closed cube is filled") {
  const std::filesystem::path dir = DEMCAL_TEST_DATA;
  CHECK_THROWS_WITH_AS(dem::read_stl(dir / "dem_empty.stl", 1e-3, true), doctest::Contains("no triangles"), dem::InputError);
  CHECK_THROWS_WITH_AS(dem::read_stl(dir / "dem_open.stl", 1e-3, true), doctest::Contains("not closed"), dem::InputError);
  const auto cube = dem::read_stl(dir / "dem_cube.stl", 1e-3, true);
  CHECK(cube.size() == 12);
  CHECK(dem::inside_mesh(cube, {2e-3, 2e-3, 2e-3}));
  CHECK_FALSE(dem::inside_mesh(cube, {5e-3, 2e-3, 2e-3}));
  // simple cubic fill of a 4 mm cube with r = 0.5 mm at 1 mm spacing: 4^3 sites (centres 0.5..3.5 mm)
  std::string t = kBase;
  const std::string e = error_of(t, {"particles.generator=\"stl\"", "particles.stl=\"" + (dir / "dem_cube.stl").string() + "\"",
                                     "particles.radius_mm=0.5", "particles.contact_radius_mm=0.6", "particles.spacing_mm=1.0",
                                     "stop.travel_mm=0.01", "clamps.length_mm=0"});
  CHECK(e.empty());
  const dem::Scenario s = dem::parse_scenario(t, "test.toml",
                                              {"particles.generator=\"stl\"", "particles.stl=\"" + (dir / "dem_cube.stl").string() + "\"",
                                               "particles.radius_mm=0.5", "particles.contact_radius_mm=0.6",
                                               "particles.spacing_mm=1.0", "stop.travel_mm=0.01"});
  const dem::Simulation sim = dem::build_simulation(s);
  CHECK(sim.particle_count() == 64);
}

TEST_CASE("STL input: a surface file that is not there is refused when the scenario is read, naming the key and its line") {
  // a misspelt name used to pass the reading and fail every run of a calibration, by its path alone
  // the generator and its file written in the scenario, as a user's would be
  std::string t = kBase;
  const std::string generator = "generator = \"hollow_cylinder\"";
  REQUIRE(t.find(generator) != std::string::npos);
  t.replace(t.find(generator), generator.size(), "generator = \"stl\"\nstl = \"sead.stl\"");
  std::string e;
  try {
    (void)dem::parse_scenario(t, "seed.toml", {}, DEMCAL_TEST_DATA);
  } catch (const dem::InputError& x) {
    e = x.what();
  }
  const int line = 1 + static_cast<int>(std::count(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.find("stl = ")), '\n'));
  CHECK(contains(e, fmt::format("seed.toml:{}: key 'particles.stl': no such file: ", line)));
  CHECK(contains(e, (std::filesystem::path(DEMCAL_TEST_DATA) / "sead.stl").string()));
  CHECK(contains(e, "relative path is taken from the scenario file's folder"));
  // the file that is there passes the reading (the cube of the test above)
  t.replace(t.find("sead.stl"), 8, "dem_cube.stl");
  CHECK_NOTHROW((void)dem::parse_scenario(t, "seed.toml", {"particles.radius_mm=0.5", "particles.contact_radius_mm=0.6"}, DEMCAL_TEST_DATA));
}

TEST_CASE("curve responses follow their definitions") {
  dem::Curve c;
  // F = 10 d up to d = 1 mm, then falls: peak 10 N at 1 mm, slope 10 N/mm, energy 0.5*10*1 N mm = 5e-3 J
  for (int k = 0; k <= 10; ++k) c.add(k, 0.1 * k, 1.0 * k);
  c.add(11, 1.1, 2.0);
  CHECK(c.peak_force_N() == 10.0);
  CHECK(c.displacement_at_peak_mm() == doctest::Approx(1.0).epsilon(1e-12).scale(0));
  CHECK(c.initial_slope_N_per_mm() == doctest::Approx(10.0).epsilon(1e-9).scale(0));
  CHECK(c.energy_to_peak_J() == doctest::Approx(5e-3).epsilon(1e-9).scale(0));
}

TEST_CASE("contact after the peak: a cut-through loses it once, fragments are lost and met again") {
  // 1 mm rise to 10 N, then 1 mm after the peak in steps of 0.01 mm (100 cells)
  const auto after_peak = [](const std::function<double(int)>& force) {
    dem::Curve c;
    for (int k = 0; k <= 10; ++k) c.add(k, 0.1 * k, 1.0 * k);
    for (int k = 1; k <= 100; ++k) c.add(10 + k, 1.0 + 0.01 * k, force(k));
    return dem::contact_after_peak(c);
  };
  // cut through at 1.5 mm: 0 N over the last 50 cells, regained never
  const auto cut = after_peak([](int k) { return k <= 50 ? 5.0 : 0.0; });
  CHECK(cut.regained == 0);
  CHECK(cut.share_at_zero == doctest::Approx(0.5).epsilon(1e-9));
  CHECK_FALSE(cut.broke_apart());
  // fragments: every third cell at 0 N (k = 3 .. 99), contact regained after each
  const auto fragments = after_peak([](int k) { return k % 3 == 0 ? 0.0 : 0.5; });
  CHECK(fragments.regained == 33);
  CHECK(fragments.share_at_zero == doctest::Approx(0.33).epsilon(1e-9));
  CHECK(fragments.broke_apart());
  // a noisy tail that touches 0 N four times, contact regained each time: 4 % at 0 N
  const auto noisy = after_peak([](int k) { return k % 25 == 0 ? -1e-12 : 1.0; });
  CHECK(noisy.regained == 3);  // the last zero (k = 100) ends the curve
  CHECK_FALSE(noisy.broke_apart());
}

TEST_CASE("curve.csv writes a negative zero as 0 (a wall just out of contact), other values as they are") {
  dem::Curve c;
  c.extra_names = {"force_x_N"};
  c.add(0.0, -0.0, -0.0, {-0.0});
  c.add(0.5, 0.25, -1.5e-3, {1.5e-3});
  CHECK(c.to_csv() == "time_s,displacement_mm,force_N,force_x_N\n0,0,0,0\n0.5,0.25,-0.0015,0.0015\n");
}

TEST_CASE("particles.jitter_fraction: a seeded perturbation of the lattice, 0 = the exact lattice") {
  // The lattice sites must stay put at jitter 0 whatever the seed (bit-identical to the unperturbed
  // scenario), move by at most jitter x radius per axis otherwise, reproducibly per seed.
  const std::vector<std::string> short_run = {"stop.travel_mm=1.5", "simulation.threads=1"};
  auto with = [&](std::vector<std::string> sets) {
    sets.insert(sets.end(), short_run.begin(), short_run.end());
    return dem::parse_scenario(kBase, "test.toml", sets);
  };
  const dem::Simulation lattice = dem::build_simulation(with({}));
  const dem::Simulation zero = dem::build_simulation(with({"particles.seed=99", "particles.jitter_fraction=0"}));
  const dem::Simulation j7 = dem::build_simulation(with({"particles.seed=7", "particles.jitter_fraction=0.05"}));
  const dem::Simulation j7b = dem::build_simulation(with({"particles.seed=7", "particles.jitter_fraction=0.05"}));
  REQUIRE(lattice.particle_count() == j7.particle_count());
  const double r = 0.35e-3, bound = 0.05 * r;
  double largest = 0;
  bool same_zero = true, same_seed = true;
  for (int i = 0; i < static_cast<int>(lattice.particle_count()); ++i) {
    const dem::Vec3 a = lattice.position(i), z = zero.position(i), b = j7.position(i), c = j7b.position(i);
    same_zero = same_zero && a.x == z.x && a.y == z.y && a.z == z.z;
    same_seed = same_seed && b.x == c.x && b.y == c.y && b.z == c.z;
    largest = std::max({largest, std::abs(b.x - a.x), std::abs(b.y - a.y), std::abs(b.z - a.z)});
  }
  CHECK(same_zero);
  CHECK(same_seed);
  CHECK(largest <= bound);
  CHECK(largest > 0.5 * bound);  // uniform offsets over hundreds of sites reach near the bound
  // Neighbours stay at 2r +- 2 x 0.05 r (< the 0.84 mm contact-radius sum), the next shell beyond it:
  // the bond topology is the lattice's, the peak force scatters with the seed.
  const dem::Result ra = dem::run(with({"particles.seed=7", "particles.jitter_fraction=0.05"}));
  const dem::Result rb = dem::run(with({"particles.seed=8", "particles.jitter_fraction=0.05"}));
  const dem::Result rl = dem::run(with({}));
  CHECK(ra.summary.bonds == rl.summary.bonds);
  CHECK(rb.summary.bonds == rl.summary.bonds);
  CHECK(ra.summary.peak_force_N != rb.summary.peak_force_N);
  CHECK(std::abs(ra.summary.peak_force_N - rl.summary.peak_force_N) < 0.3 * rl.summary.peak_force_N);
  CHECK(contains(error_of(kBase, {"particles.jitter_fraction=0.6"}), "jitter_fraction"));
  // A negative packing seed is refused, not wrapped to 2^64 - 3.
  CHECK(contains(error_of(kBase, {"particles.seed=-3"}), "key 'particles.seed': must be >= 0 (got -3)"));
  CHECK(contains(error_of(kBase, {"particles.packing=\"random\"", "particles.jitter_fraction=0.1"}), "not a random packing"));
}

TEST_CASE("bond extensions: bad values name the key and the line") {
  for (const std::string& set : {std::string("bonds.strength_weibull_modulus=-1"), std::string("bonds.strength_seed=-3"),
                                 std::string("bonds.softening_ratio=-1"), std::string("bonds.rate_sensitivity=-0.5"),
                                 std::string("bonds.reference_rate_per_s=0"), std::string("bonds.rate_filter_time_s=-1")}) {
    CAPTURE(set);
    const std::string e = error_of(kBase, {set});
    CHECK(contains(e, "key '" + set.substr(0, set.find('=')) + "'"));
    CHECK(contains(e, "must be"));
  }
  CHECK(contains(error_of(kBase, {"bonds.softening_ratio=-1"}), "must be >= 0 (got -1)"));
  CHECK(contains(error_of(kBase, {"bonds.reference_rate_per_s=0"}), "must be > 0 (got 0)"));
  CHECK(contains(error_of(kBase, {"bonds.softening_ratio=\"soft\""}), "expected a number"));
  // in the file: the line of the key
  std::string t = kBase;
  t.replace(t.find("\nradius_mm = 0.4\n"), 17, "\nradius_mm = 0.4\nsoftening_ratio = -1\n");  // in [bonds]
  const std::string e = error_of(t);
  const long line = 1 + std::count(t.begin(), t.begin() + static_cast<long>(t.find("softening_ratio")), '\n');
  CHECK(contains(e, "test.toml:" + std::to_string(line) + ": key 'bonds.softening_ratio': must be >= 0 (got -1)"));
  CHECK(contains(error_of(kBase, {"bonds.softening_ratio_x=1"}), "unknown key 'bonds.softening_ratio_x'"));
}

TEST_CASE("bond extensions through the scenario: read with their units, each changes the straw run, off by default") {
  const dem::Scenario s = dem::parse_scenario(kBase, "test.toml",
                                              {"bonds.strength_weibull_modulus=3", "bonds.strength_seed=5", "bonds.softening_ratio=1",
                                               "bonds.rate_sensitivity=0.1", "bonds.reference_rate_per_s=0.01",
                                               "bonds.rate_filter_time_s=0.002"});
  CHECK(s.bonds.params.strength_weibull_modulus == 3);
  CHECK(s.bonds.params.strength_seed == 5);
  CHECK(s.bonds.params.softening_ratio == 1);
  CHECK(s.bonds.params.rate_sensitivity == 0.1);
  CHECK(s.bonds.params.reference_rate == 0.01);
  CHECK(s.bonds.params.rate_filter_time == 0.002);
  const dem::BondParameters d = dem::parse_scenario(kBase, "test.toml").bonds.params;
  CHECK_FALSE(d.extended());
  CHECK(d.strength_seed == 1);
  CHECK(d.reference_rate == 1e-3);
  CHECK(d.rate_filter_time == 0.005);
  // each option on its own changes the (short) cut; the Weibull run is the same on 1 and 2 threads
  const std::vector<std::string> short_run = {"stop.travel_mm=2.0"};
  auto run_with = [&](std::vector<std::string> sets) {
    sets.insert(sets.end(), short_run.begin(), short_run.end());
    return dem::run(dem::parse_scenario(kBase, "test.toml", sets));
  };
  const dem::Result off = run_with({});
  const dem::Result weibull = run_with({"bonds.strength_weibull_modulus=3"});
  const dem::Result weibull1 = run_with({"bonds.strength_weibull_modulus=3", "simulation.threads=1"});
  const dem::Result soft = run_with({"bonds.softening_ratio=1"});
  const dem::Result rated = run_with({"bonds.rate_sensitivity=0.2"});
  CHECK(off.summary.broken_bonds > 0);
  CHECK(weibull.curve.force_N != off.curve.force_N);
  CHECK(weibull.curve.force_N == weibull1.curve.force_N);
  CHECK(soft.curve.force_N != off.curve.force_N);
  CHECK(rated.curve.force_N != off.curve.force_N);
  // here softening (fracture energy) and the rate gain (every bond at least as strong) raise the
  // peak; the weakest-link scatter of equal-mean strengths lowers it (1.88 N off; 1.93, 2.12, 1.25 N)
  CHECK(soft.summary.peak_force_N > off.summary.peak_force_N);
  CHECK(rated.summary.peak_force_N > off.summary.peak_force_N);
  CHECK(weibull.summary.peak_force_N < off.summary.peak_force_N);
}

TEST_CASE("a misspelt top-level table is named with its line and the known names, before the required-table checks") {
  const auto line_of = [](const std::string& text, const std::string& what) {
    return 1 + std::count(text.begin(), text.begin() + static_cast<long>(text.find(what)), '\n');
  };
  std::string t = kBase;
  t.replace(t.find("[stop]"), 6, "[stopping]");
  const std::string e = error_of(t);
  CHECK(contains(e, "test.toml:" + std::to_string(line_of(t, "[stopping]")) + ": unknown table 'stopping' (known: simulation, materials, "
                    "pairs, particles, bonds, clamps, walls, stop, output, quasi_static)"));
  CHECK_FALSE(contains(e, "[stop] needs"));
  std::string m = kBase;
  m.replace(m.find("[[materials]]"), 13, "[[xmaterials]]");
  const std::string em = error_of(m);
  CHECK(contains(em, "test.toml:" + std::to_string(line_of(m, "[[xmaterials]]")) + ": unknown table 'xmaterials' (known: "));
  CHECK_FALSE(contains(em, "unknown material"));
}

TEST_CASE("a calibration config given as a scenario is named as one") {
  CHECK(contains(error_of("[calibration]\nname = \"x\"\n"),
                 "test.toml is a calibration config (it has [calibration]); run it with `calibrate run`, or simulate its scenario"));
  CHECK(contains(error_of("[[factor]]\nname = \"X1\"\n"), "test.toml is a calibration config (it has [[factor]])"));
}

TEST_CASE("a time step override above the stable limit names the key and where its value came from") {
  CHECK(contains(error_of(kBase, {"simulation.time_step_s=1e-5"}),
                 "test.toml (--set): key 'simulation.time_step_s': time step override 1e-05 s is above the stable limit"));
  std::string t = kBase;
  t.replace(t.find("time_step_safety = 0.5"), 22, "time_step_safety = 0.5\ntime_step_s = 1e-5");
  CHECK(contains(error_of(t), "test.toml:3: key 'simulation.time_step_s': time step override"));
}

TEST_CASE("a test estimated to need more steps than stop.max_estimated_steps is refused before stepping") {
  // the blade speed in m/min where mm/min is meant: 1000x the steps
  const std::vector<std::string> slow = {"walls.blade.velocity_mm_min=[-0.24,0.0,0.0]"};
  const std::string e = error_of(kBase, slow);
  INFO(e);
  CHECK(contains(e, "test.toml: the test needs about "));
  // the bonds' bending mode sets the short straw's step, at its radius 1.14 x the particles': named, not suspected
  CHECK(contains(e, " mm at 0.004 mm/s x speed_scale 1000) (the bending mode of the bonds sets the step: bonds.radius_mm = 0.4 mm, 1.14 x "
                    "particles.radius_mm; bonds.normal_stiffness_N_m3 = 3e+10): a length in m where mm is meant? (stop.max_estimated_steps = 2e6 "
                    "allows at most that"));
  // the key lowers the limit for a normal run
  CHECK(contains(error_of(kBase, {"stop.max_estimated_steps=100"}), "(stop.max_estimated_steps = 100 allows at most that"));
  CHECK(contains(error_of(kBase, {"stop.max_estimated_steps=-1"}), "stop.max_estimated_steps"));
  // max_steps below the limit bounds the run: no refusal
  std::vector<std::string> capped = slow;
  capped.push_back("stop.max_steps=40");
  CHECK(error_of(kBase, capped) == "");
}

TEST_CASE("particles that start inside a wall are named in the run's warnings, with their count and depth") {
  // A platen whose face is at z = 0 under the hollow cylinder, whose first layer of sphere centres
  // lies on z = 0: half of each of those spheres starts inside it (helper-44's pith cylinder
  // carried 25 N before the test began, and nothing said why)
  const auto platen = [](const std::string& top_mm) {
    return dem_test::short_straw("1", "0.01") + fmt::format(R"(
[[walls]]
name = "platen"
type = "box"
material = "steel"
center_mm = [0.0, 0.0, {}]
half_extents_mm = [5.0, 5.0, 1.0]
)",
                                                               std::stod(top_mm) - 1.0);
  };
  const dem::Scenario s = dem::parse_scenario(platen("0.0"), "test.toml");
  std::vector<std::string> warnings;
  const dem::Simulation sim = dem::build_simulation(s, nullptr, &warnings);
  std::size_t first_layer = 0;  // counted from the positions, independently of the check
  for (std::size_t i = 0; i < sim.particle_count(); ++i) first_layer += std::abs(sim.position(static_cast<int>(i)).z) < 1e-12;
  REQUIRE(first_layer > 0);
  REQUIRE(warnings.size() == 1);
  // depth: the radius, 0.35 mm (the centres on the face)
  CHECK(warnings[0] == fmt::format("test.toml: wall 'platen': {} particles start inside it, by up to 0.35 mm (100 % of radius_mm), "
                                   "and push it before the test begins: the hollow_cylinder's sphere centres lie on its nominal "
                                   "surfaces (z = 0 and length_mm, the diameters), so move the wall a radius clear of them",
                                   first_layer));
  // run() carries them into summary.json, before the run's own (this 0.01 mm run stops at its peak)
  const dem::Result r = dem::run(s);
  REQUIRE(r.summary.warnings.size() >= warnings.size());
  CHECK(std::equal(warnings.begin(), warnings.end(), r.summary.warnings.begin()));
  CHECK(r.summary.to_json().find("\"warnings\"") != std::string::npos);
  // a radius clear: none; nor for the straw as it is (its blade placed by touch_particles)
  warnings.clear();
  (void)dem::build_simulation(dem::parse_scenario(platen("-0.35"), "test.toml"), nullptr, &warnings);
  CHECK(warnings.empty());
  // a lattice jittered by 5 % of the radius (as the rice example's calibration packs it) meets a
  // wall a radius clear by up to sqrt(3) x 5 %: packing scatter, not a misplaced wall; the platen
  // at z = 0 is still named
  const std::vector<std::string> jitter = {"particles.jitter_fraction=0.05", "particles.seed=3"};
  (void)dem::build_simulation(dem::parse_scenario(platen("-0.35"), "test.toml", jitter), nullptr, &warnings);
  CHECK(warnings.empty());
  (void)dem::build_simulation(dem::parse_scenario(platen("-0.35"), "test.toml", {"particles.jitter_fraction=0.05", "particles.seed=3",
                                                                                 "walls.platen.center_mm=[0.0, 0.0, -0.96]"}),
                              nullptr, &warnings);
  CHECK(warnings.size() == 1);  // 0.04 mm in: 11 % of the radius, beyond the jitter's 8.7 %
  warnings.clear();
  (void)dem::build_simulation(dem::parse_scenario(platen("0.0"), "test.toml", jitter), nullptr, &warnings);
  CHECK(warnings.size() == 1);
  warnings.clear();
  (void)dem::build_simulation(dem::parse_scenario(dem_test::short_straw("1", "0.01"), "test.toml"), nullptr, &warnings);
  CHECK(warnings.empty());
}

TEST_CASE("a wall that stands still ahead of the specimen, clear of it, is named in the run's warnings with its gap") {
  // helper-51's soybean seed: its lowest sphere 0.49 mm above the fixed lower platen, the first
  // 0.45 mm of the platen's travel at 0 N, and no warning. The short straw unclamped, the blade
  // moving along -x, a support box on the -x side with its face `gap_mm` short of the straw.
  const dem::Simulation straw = dem::build_simulation(dem::parse_scenario(dem_test::short_straw("1", "0.01"), "test.toml", {"clamps.length_mm=0"}));
  double x_min = 1e9;  // the straw's extent from the positions, independently of the check
  for (std::size_t i = 0; i < straw.particle_count(); ++i) x_min = std::min(x_min, straw.position(static_cast<int>(i)).x - 0.35e-3);
  const auto support = [&](double gap_mm, double side = -1) {
    // the box's face gap_mm beyond the straw on the -x side (side -1), or as far beyond x = -x_min on the +x side
    const double face = side < 0 ? x_min * 1e3 - gap_mm : -x_min * 1e3 + gap_mm;
    return dem_test::short_straw("1", "0.01") + fmt::format(R"(
[[walls]]
name = "support"
type = "box"
material = "steel"
center_mm = [{}, 0.0, 3.0]
half_extents_mm = [1.0, 4.0, 0.5]
)", face + side * 1.0);
  };
  const auto warnings_of = [](const std::string& text, const std::vector<std::string>& sets) {
    std::vector<std::string> w;
    (void)dem::build_simulation(dem::parse_scenario(text, "test.toml", sets), nullptr, &w);
    return w;
  };
  auto w = warnings_of(support(0.2), {"clamps.length_mm=0"});
  REQUIRE(w.size() == 1);
  CHECK(w[0] == "test.toml: wall 'support' stands still ahead of the specimen along wall 'blade''s motion, but starts 0.2 mm (57 % of "
                "radius_mm) clear of its nearest particle: the specimen does not rest on it, and the test's first 0.2 mm carry no force; "
                "place it at the specimen's extent (calibrate simulate prints it)");
  CHECK(warnings_of(support(0.02), {"clamps.length_mm=0"}).empty());  // 6 % of the radius: no travel that matters
  CHECK(warnings_of(support(0.2), {}).empty());                      // clamped: the specimen needs no support
  CHECK(warnings_of(support(0.2, +1), {"clamps.length_mm=0"}).empty());  // behind the specimen, where the blade comes from
}

TEST_CASE("a run whose peak is no failure says so: stopped at the peak, a wall that never met the particles, a drop before any break") {
  // helper-48's alfalfa stem: screening runs stopped at the travel with the force still rising, a
  // nose that moved away from the stem (peak -0.000 N), and a force_drop stop on the start-up
  // transient (0.55 N at 0.034 mm), each taken for a failure load without a word
  const auto has = [](const dem::Summary& m, const std::string& text) {
    return std::any_of(m.warnings.begin(), m.warnings.end(), [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  // 0.01 mm: the blade has only begun to load the straw, no bond breaks
  const dem::Result rising = dem::run(dem::parse_scenario(dem_test::short_straw("1", "0.01"), "test.toml"));
  REQUIRE(rising.summary.stop_reason == "travel");
  CHECK(rising.summary.broken_bonds == 0);
  CHECK(rising.summary.peak_at_stop);
  CHECK(has(rising.summary, "test.toml: the force was still at its peak when the travel stopped the test"));
  CHECK(has(rising.summary, "of stop.travel_mm = 0.01; 0 bonds broken): the specimen had not failed"));
  CHECK(rising.summary.to_json().find("\"peak_at_stop\": true") != std::string::npos);
  // the specimen's extent, sphere surfaces, from the simple cubic lattice of spacing a = 0.7 mm: its
  // centres at (i + 1/2) a within the nominal 3.98 mm diameter (the outermost at 1.75 mm, so 2.10 mm
  // with the radius) and its layers at k a, k = 0 .. lround(6 / 0.7) = 9 (6.30 mm, so 6.65 mm)
  CHECK(rising.summary.specimen_lo_mm.x == doctest::Approx(-2.10).epsilon(1e-9));
  CHECK(rising.summary.specimen_hi_mm.x == doctest::Approx(2.10).epsilon(1e-9));
  CHECK(rising.summary.specimen_lo_mm.z == doctest::Approx(-0.35).epsilon(1e-9));
  CHECK(rising.summary.specimen_hi_mm.z == doctest::Approx(6.65).epsilon(1e-9));
  CHECK(rising.summary.to_json().find("\"specimen_extent_mm\"") != std::string::npos);
  // 2 mm: the straw is cut through and the force falls long before the travel ends
  const dem::Result cut = dem::run(dem::parse_scenario(dem_test::short_straw("1", "2.0"), "test.toml"));
  CHECK(cut.summary.broken_bonds > 0);
  CHECK_FALSE(cut.summary.peak_at_stop);
  CHECK(cut.summary.warnings.empty());
  // the blade placed 5.65 mm clear of the straw, not moved up to it: it carries nothing over 0.01 mm
  const dem::Result away = dem::run(dem::parse_scenario(dem_test::short_straw("1", "0.01"), "test.toml",
                                                        {"walls.blade.touch_particles=false", "walls.blade.center_mm=[10.0, 0.0, 3.0]"}));
  CHECK_FALSE(away.summary.peak_force_N > 0);
  CHECK(has(away.summary, "test.toml: wall 'blade' carried no force in the direction of its motion"));
  CHECK(has(away.summary, "it never met the particles; check the sign of its velocity_mm_min"));
  CHECK_FALSE(away.summary.peak_at_stop);
  // bonds that cannot break, loaded 5000 times faster than the test: the force falls by a tenth as
  // the straw gives way dynamically, and force_drop stops the run with no bond broken (measured:
  // 3.54 N at 0.80 mm, stopped at 0.91 mm)
  const dem::Result dip = dem::run(dem::parse_scenario(
      dem_test::short_straw("1", "2.0"), "test.toml",
      {"stop.force_drop_fraction=0.9", "stop.min_peak_force_N=1e-9", "simulation.speed_scale=5000", "bonds.critical_normal_stress_Pa=1e12",
       "bonds.critical_tangential_stress_Pa=1e12"}));
  REQUIRE(dip.summary.stop_reason == "force_drop");
  REQUIRE(dip.summary.broken_bonds == 0);
  CHECK(has(dip.summary, "test.toml: stop.force_drop_fraction ended the test at"));
  CHECK(has(dip.summary, "with no bond broken"));
  // the same stop after bonds broke (the straw as it is, 99.99 % of the peak): no such warning
  const dem::Result broke = dem::run(dem::parse_scenario(dem_test::short_straw("1", "2.0"), "test.toml",
                                                         {"stop.force_drop_fraction=0.9999", "stop.min_peak_force_N=1e-9"}));
  REQUIRE(broke.summary.stop_reason == "force_drop");
  CHECK(broke.summary.broken_bonds > 0);  // measured: 26
  CHECK_FALSE(has(broke.summary, "stop.force_drop_fraction ended the test at"));
}

TEST_CASE("a platen that loses the specimen after its peak and meets fragments again is named in the run's warnings") {
  // helper-51's soybean seed: with little damping the rupture shattered the lattice and the platen
  // met fragments only now and then (0 N over half the travel after the peak), with no warning.
  // examples/soil_aggregate crushed on past its force-drop stop: undamped the aggregate flies apart
  // (measured: contact regained 24 times, 0 N over 69 % of the travel after the peak; at damping
  // 0.05, 36 times and 14 %), at its own 0.2 the fragments stay under the platen
  const auto has_lost = [](const dem::Summary& m) {
    return std::any_of(m.warnings.begin(), m.warnings.end(), [](const std::string& w) {
      return w.find("wall 'upper_platen' lost contact with the specimen after the peak and met it again") != std::string::npos &&
             w.find("so the specimen broke apart") != std::string::npos;
    });
  };
  const std::filesystem::path soil = std::filesystem::path(DEMCAL_SOURCE_DIR) / "examples/soil_aggregate/compression.toml";
  const std::vector<std::string> past_the_stop = {"stop.force_drop_fraction=0", "stop.travel_mm=1.0"};
  auto loose = past_the_stop;
  loose.push_back("simulation.local_damping=0");
  const dem::Result shattered = dem::run(dem::load_scenario(soil, loose));
  CHECK(has_lost(shattered.summary));
  const dem::Result held = dem::run(dem::load_scenario(soil, past_the_stop));
  CHECK(held.summary.broken_bonds > 0);
  CHECK_FALSE(has_lost(held.summary));
  // and a blade that cuts through loses contact once (the short straw over 2 mm, above): no warning
}
