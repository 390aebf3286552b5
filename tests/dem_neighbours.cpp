// Verlet neighbour lists: a lone particle (no listed partner, no intact bond) carries its own gap,
// so debris thrown off at speed does not rebuild the lists every few steps, and a lone particle
// that comes back still meets what it flies into.
#include <dem/simulation.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>

using dem::Vec3;

namespace {
constexpr double kR = 1e-3, kRho = 2500, kG = 1e9, kNu = 0.25;

dem::Simulation one_thread() {
  dem::SimulationOptions o;  // the time step from the stiffest mode
  o.threads = 1;
  return dem::Simulation(o);
}
// a cube of side x side x side particles bonded to their neighbours, from the origin
void bonded_cube(dem::Simulation& sim, int mat, int side, double critical_stress) {
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k) sim.add_particle({2 * kR * i, 2 * kR * j, 2 * kR * k}, kR, 1.05 * kR, mat);
  dem::BondParameters b;
  b.normal_stiffness = 1e13;
  b.tangential_stiffness = 5e12;
  b.radius = 0.5 * kR;
  b.critical_normal_stress = critical_stress;
  b.critical_tangential_stress = critical_stress;
  sim.set_bonds(b, 0.0);
}
}  // namespace

TEST_CASE("a particle thrown off a bonded body rebuilds the lists a few times, not every few steps") {
  // a 4 x 4 x 4 bonded cube at rest, and one free particle 3 radii off its face leaving at 20 m/s
  dem::Simulation sim = one_thread();
  const int mat = sim.add_material({"m", kRho, kG, kNu});
  sim.set_pair(mat, mat, {0.5, 0.5, 0.0});
  bonded_cube(sim, mat, 4, 1e12);
  const int debris = sim.add_particle({-5 * kR, 3 * kR, 3 * kR}, kR, kR, mat, {-20.0, 0, 0});
  const double dt = sim.time_step().dt;
  const long steps = static_cast<long>(std::ceil(8e-3 / (20.0 * dt)));  // 8 mm of flight
  sim.run(steps);
  CHECK(sim.position(debris).x == doctest::Approx(-5 * kR - 20.0 * steps * dt).epsilon(1e-9).scale(0));
  // Without its own gap: one rebuild per half skin (0.15 mm) of flight, 53 in all. With it the gap
  // grows by half at each rebuild: from 2 mm to 10 mm in about 4.
  CHECK(8e-3 / (0.5 * 0.3 * kR) > 50);
  CHECK(sim.neighbour_rebuilds() <= 8);
}

TEST_CASE("a lone particle flying back from far away still collides: equal spheres exchange their velocities") {
  // Head-on elastic impact (restitution 1) of equal spheres, the projectile starting 50 diameters
  // off: momentum and energy give the exchange of velocities (Newton's cradle); a contact the
  // lists missed would let it pass through.
  const double v0 = 2.0;
  dem::Simulation sim = one_thread();
  const int mat = sim.add_material({"m", kRho, kG, kNu});
  sim.set_pair(mat, mat, {1.0, 0.0, 0.0});
  const int target = sim.add_particle({0, 0, 0}, kR, kR, mat);
  const int projectile = sim.add_particle({-100 * kR, 0, 0}, kR, kR, mat, {v0, 0, 0});
  // a third, far-off particle at rest, so that the two are not the whole system
  sim.add_particle({0, 0, 200 * kR}, kR, kR, mat);
  const double flight = (98 * kR) / v0;  // to contact
  sim.run(static_cast<long>(1.2 * flight / sim.time_step().dt));
  CHECK(sim.velocity(target).x == doctest::Approx(v0).epsilon(0.01).scale(0));
  CHECK(std::abs(sim.velocity(projectile).x) < 0.01 * v0);
  // one rebuild per half skin of flight would be 98 mm / 0.15 mm = 650
  CHECK(sim.neighbour_rebuilds() < 40);
}

TEST_CASE("a lone particle flying at a bonded body hits it and bounces back") {
  const double v0 = 2.0;
  dem::Simulation sim = one_thread();
  const int mat = sim.add_material({"m", kRho, kG, kNu});
  sim.set_pair(mat, mat, {1.0, 0.0, 0.0});
  bonded_cube(sim, mat, 3, 1e15);
  const int projectile = sim.add_particle({-60 * kR, 2 * kR, 2 * kR}, kR, kR, mat, {v0, 0, 0});
  const double flight = (58 * kR) / v0;
  sim.run(static_cast<long>(1.3 * flight / sim.time_step().dt));
  // it hit the body's face (x = -R) and came back; the body was pushed forward
  CHECK(sim.velocity(projectile).x < -0.1 * v0);
  CHECK(sim.linear_momentum().x == doctest::Approx(sim.mass(projectile) * v0).epsilon(1e-6).scale(0));
}

TEST_CASE("non-finite positions at a rebuild stop the run with the blow-up message, naming the time step") {
  // A NaN velocity makes the drift's displacement NaN, which no skin holds: the rebuild is where
  // it is caught (the cell grid cannot index a NaN). Particles 4 radii apart are lone (each with
  // its own gap); 2.1 radii apart, their pair is listed (regular).
  for (const double apart : {4.0, 2.1}) {
    CAPTURE(apart);
    dem::Simulation sim = one_thread();
    const int mat = sim.add_material({"m", kRho, kG, kNu});
    sim.set_pair(mat, mat, {0.5, 0.5, 0.0});
    sim.add_particle({0, 0, 0}, kR, kR, mat, {std::nan(""), 0, 0});
    sim.add_particle({apart * kR, 0, 0}, kR, kR, mat);
    std::string message;
    try {
      sim.run(10);  // the periodic energy check comes at step 100
    } catch (const dem::BlowUpError& e) {
      message = e.what();
    }
    CHECK(message.find("non-finite positions") != std::string::npos);
    CHECK(message.find("time step dt = ") != std::string::npos);
  }
}
