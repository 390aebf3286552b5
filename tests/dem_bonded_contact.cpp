// The Hertz-Mindlin contact of a bonded pair whose spheres overlapped when the bond formed
// (bonds.initial_overlap = "unloaded", dem_core/README.md): its reach, its lever arms, and bonds
// formed after the packing has moved. Two spheres of examples/soil_aggregate's soil (r = 0.5 mm,
// G = 10 MPa, nu = 0.3) and its bonds, checked against Hertz's elastic energy and the conservation
// of angular momentum.
#include <dem/simulation.hpp>

#include <doctest/doctest.h>

#include <cmath>

using dem::Vec3;

namespace {
constexpr double r = 0.5e-3;     // m
constexpr double G = 1e7;        // Pa
constexpr double nu = 0.3;
constexpr double overlap0 = 20e-6;  // m: the overlap at formation (a 5 % jitter gives up to 60 um)

// Hertz's elastic energy of two equal spheres at overlap d (Johnson, Contact Mechanics, eq. 4.23
// integrated): (8/15) E* sqrt(R*) d^(5/2), R* = r / 2, E* = E / (2 (1 - nu^2)), E = 2 G (1 + nu).
double hertz_energy(double d) {
  const double e_star = 2 * G * (1 + nu) / (2 * (1 - nu * nu));
  return d > 0 ? 8.0 / 15.0 * e_star * std::sqrt(r / 2) * std::pow(d, 2.5) : 0.0;
}

dem::BondParameters soil_bonds() {  // examples/soil_aggregate/compression.toml
  dem::BondParameters b;
  b.normal_stiffness = 5e9;
  b.tangential_stiffness = 5e9;
  b.critical_normal_stress = 3e4;
  b.critical_tangential_stress = 3e4;
  b.radius = 0.4e-3;
  return b;
}

// Two soil spheres on the x axis, centres `distance` apart (both fixed in translation where
// `fixed`, so that prescribed velocities move them).
dem::Simulation two_spheres(double distance, bool fixed, double local_damping = 0.2) {
  dem::SimulationOptions o;
  o.time_step_safety = 0.8;
  o.local_damping = local_damping;
  o.threads = 1;
  dem::Simulation sim(o);
  const int soil = sim.add_material({"soil", 1600, G, nu});
  sim.set_pair(soil, soil, {0.3, 0.3, 0.0});
  sim.add_particle({0, 0, 0}, r, 1.2 * r, soil);
  sim.add_particle({distance, 0, 0}, r, 1.2 * r, soil);
  if (fixed) {
    sim.fix(0, true, true);
    sim.fix(1, true, true);
  }
  return sim;
}

// Runs `steps` steps and returns the change of the angular momentum relative to its start,
// |L - L0| / |L0|; requires that the contact pressed at some step (the premise that it acted).
double angular_momentum_drift(dem::Simulation& sim, int steps) {
  sim.time_step();
  const Vec3 l0 = sim.angular_momentum();
  const double scale = std::sqrt(dot(l0, l0));
  REQUIRE(scale > 0);
  double pressed = 0;  // the largest contact energy seen
  for (int k = 0; k < steps; ++k) {
    sim.step();
    pressed = std::max(pressed, sim.energy().contact_elastic);
  }
  REQUIRE(pressed > 0);
  const Vec3 dl = sim.angular_momentum() - l0;
  return std::sqrt(dot(dl, dl)) / scale;
}

double separation(const dem::Simulation& sim) { return sim.position(1).x - sim.position(0).x; }

// Moves the two fixed spheres apart (speed > 0) or together at `speed` each until their
// separation passes `target`.
void move_until(dem::Simulation& sim, double speed, double target) {
  sim.set_velocity(0, {-speed, 0, 0});
  sim.set_velocity(1, {speed, 0, 0});
  for (int k = 0; k < 100000 && (speed > 0 ? separation(sim) < target : separation(sim) > target); ++k) sim.step();
  sim.set_velocity(0, {});
  sim.set_velocity(1, {});
}
}  // namespace

TEST_CASE("a broken pair bonded while overlapping meets again with the full overlap once it has parted") {
  dem::Simulation sim = two_spheres(2 * r - overlap0, true);
  sim.set_bonds(soil_bonds());
  sim.time_step();
  REQUIRE(sim.bond_count() == 1);
  // at rest at its formation distance: no contact force, no contact energy (dem_jitter_rest.cpp)
  CHECK(sim.energy().contact_elastic == 0.0);
  // pulled 10 um past touching: the bond breaks in tension after 6 um of stretch from its
  // formation distance (sigma_c / k_n), still overlapped; the pull goes on so that the reach grows
  move_until(sim, 1e-3, 2 * r + 10e-6);
  REQUIRE(sim.broken_bond_count() == 1);
  // pushed back to half the formation overlap: the fragments press with Hertz's overlap from
  // r_i + r_j (the engine before d4ec153, 2026-12-24, kept the formation reach: no contact at all here)
  move_until(sim, -1e-3, 2 * r - overlap0 / 2);
  const double d = 2 * r - separation(sim);
  REQUIRE(d > 0.4 * overlap0);
  // tolerance: round-off of the energy sum (1e-9 relative); the old engine gives 0
  CHECK(sim.energy().contact_elastic == doctest::Approx(hertz_energy(d)).epsilon(1e-9));
}

TEST_CASE("a broken pair that never parts keeps its formation distance as its rest") {
  // broken by shear at its formation distance, it is not pushed apart: the fragments lie as the
  // packing made them (the reach grows only with the distance they part to)
  dem::Simulation sim = two_spheres(2 * r - overlap0, true);
  sim.set_bonds(soil_bonds());
  sim.time_step();
  sim.set_velocity(0, {0, -1e-3, 0});
  sim.set_velocity(1, {0, 1e-3, 0});
  for (int k = 0; k < 100000 && sim.broken_bond_count() == 0; ++k) sim.step();
  REQUIRE(sim.broken_bond_count() == 1);
  sim.set_velocity(0, {});
  sim.set_velocity(1, {});
  sim.run(10);  // the kernel sees the bond broken (the spheres are clamped: nothing moves)
  const Vec3 d = sim.position(1) - sim.position(0);
  const double dist = std::sqrt(dot(d, d));
  REQUIRE(dist < 2 * r - 0.9 * overlap0);  // still overlapping by about the formation overlap
  // the shear only moved the centres apart (sqrt(d0^2 + s^2)), and the reach followed: no
  // overlap, no contact energy, exactly (a reach set to r_i + r_j at the break would give
  // Hertz's energy at about overlap0, 2.2e-7 J)
  CHECK(sim.energy().contact_elastic == 0.0);
  CHECK(sim.contact_count() == 0);  // and no touch of zero force counted
}

TEST_CASE("a bonded pair in contact conserves angular momentum: the contact's lever arms add up to the centre distance") {
  // free spheres, no damping, no walls: the bond and the contact are internal forces, so the
  // angular momentum about the origin (spins included) is conserved if each force pair's lever
  // arms r_i + r_j equal the centre distance. The contact of a pair bonded while overlapping counts
  // its overlap from the formation distance; before d4ec153 (2026-12-24) its lever arms came from that
  // reduced overlap, r_i + r_j = dist + (r_i + r_j - formation distance): 20 um too long here.
  dem::Simulation sim = two_spheres(2 * r - overlap0, false, 0.0);
  sim.set_velocity(0, {0.01, 0.02, 0});  // approach (the contact presses) and shear (it slides)
  sim.set_velocity(1, {-0.01, -0.02, 0.005});
  dem::BondParameters b = soil_bonds();
  b.critical_normal_stress = b.critical_tangential_stress = 1e12;  // intact throughout
  sim.set_bonds(b);
  const double drift = angular_momentum_drift(sim, 4000);
  // tolerance 1e-10 of |L|, far above round-off (measured: 5e-15); the old lever arms changed it
  // by 0.24 of |L| in these steps (measured on the engine before the fix)
  CHECK(drift <= 1e-10);
}

TEST_CASE("bonds formed after the packing has moved keep their pairs' contact force") {
  // A pair pressed together when a bond forms late (bonds.formation_time_s > 0: the packing
  // settled or was compacted) carries a contact load, which the bond forms on top of; under
  // "unloaded" only the generated packing's overlaps, at the first step, are taken as rest.
  // Two spheres clamped at overlap0: Hertz's energy before the bond and after it (the engine
  // before d4ec153, 2026-12-24, dropped it to 0 when the bond formed).
  for (const double formation : {0.0, 1e-4}) {
    CAPTURE(formation);
    dem::Simulation sim = two_spheres(2 * r - overlap0, true);
    sim.set_bonds(soil_bonds(), formation);
    sim.time_step();
    sim.run(static_cast<long>(std::ceil(2e-4 / sim.time_step().dt)));
    REQUIRE(sim.bond_count() == 1);
    REQUIRE(sim.broken_bond_count() == 0);
    // formed at the first step: at rest, no contact energy; later: Hertz's at overlap0 (1e-9 relative)
    if (formation == 0.0) CHECK(sim.energy().contact_elastic == 0.0);
    else CHECK(sim.energy().contact_elastic == doctest::Approx(hertz_energy(overlap0)).epsilon(1e-9));
  }
}

TEST_CASE("rolling friction between spheres of unequal radii is an internal couple: angular momentum is conserved") {
  // Two free spheres, r and 0.6 r, spinning about different axes and pressed together, with
  // rolling friction (mu_r 0.1) and no damping: the rolling torque must be +T on one and -T on the
  // other. The engine before 2026-12-24 used each sphere's own lever arm, r_i on i and r_j on j,
  // which left (r_i - r_j) mu_r F_n w_hat unbalanced. Checked on both paths that call the contact
  // law: a bonded pair (the bond kernel) and a pair without a bond that collides (the Verlet list).
  const double rj = 0.6 * r;
  for (const bool bonded : {true, false}) {
    CAPTURE(bonded);
    Vec3 w_end[2][2];  // final spins without and with rolling friction: the premise that it acts
    for (const double mu_r : {0.0, 0.1}) {
      CAPTURE(mu_r);
      dem::SimulationOptions o;
      o.time_step_safety = 0.8;
      o.threads = 1;  // no local damping: it is an external torque
      dem::Simulation sim(o);
      const int soil = sim.add_material({"soil", 1600, G, nu});
      sim.set_pair(soil, soil, {0.3, 0.3, mu_r});
      const double dist = r + rj - (bonded ? overlap0 : 1e-6);
      sim.add_particle({0, 0, 0}, r, 1.2 * r, soil, {0.01, 0.002, 0}, {0, 0, 200});
      sim.add_particle({dist, 0, 0}, rj, 1.2 * rj, soil, {-0.01, 0, 0.001}, {0, 100, -50});
      if (bonded) {
        dem::BondParameters b = soil_bonds();
        b.radius = 0.2e-3;
        b.critical_normal_stress = b.critical_tangential_stress = 1e12;  // intact throughout
        sim.set_bonds(b);
      }
      const double drift = angular_momentum_drift(sim, 3000);
      // tolerance 1e-10 of |L|, far above round-off (measured: 1e-15 bonded, 2e-14 colliding);
      // the unbalanced rolling torque of the engine before changed it by 2.4e-3 of |L| (bonded)
      // and 1.1e-2 (colliding), measured on that engine
      CHECK(drift <= 1e-10);
      w_end[mu_r > 0][0] = sim.angular_velocity(0);
      w_end[mu_r > 0][1] = sim.angular_velocity(1);
    }
    for (int i = 0; i < 2; ++i) {
      const Vec3 d = w_end[1][i] - w_end[0][i];
      CHECK(std::sqrt(dot(d, d)) > 1.0);  // rad/s: rolling friction changed the spins
    }
  }
}
