// Chung & Ooi (2011), "Benchmark tests for verifying discrete element modelling codes at particle
// impact level", Granular Matter 13:643-656: Tests 1-4 against Hertz theory / rigid-body impulse theory.
#include <dem/simulation.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

using dem::Vec3;

namespace {
// E* of two materials from G and v (Hertz): 1/E* = sum (1 - v^2)/E
double e_star(double g1, double v1, double g2, double v2) {
  return 1.0 / ((1 - v1 * v1) / (2 * g1 * (1 + v1)) + (1 - v2 * v2) / (2 * g2 * (1 + v2)));
}
// Hertz theory for a normal elastic impact at relative speed v (Johnson 1985, ch. 11):
//   d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5),  F_max = 4/3 E* sqrt(R*) d_max^1.5,
//   t_c = 2 (d_max / v) * Int_0^1 dx / sqrt(1 - x^2.5) = 2 (d_max/v) Gamma(2/5) Gamma(1/2) / (5/2 Gamma(9/10))
struct HertzTheory {
  double dmax, fmax, tc;
};
HertzTheory hertz(double mstar, double rstar, double estar, double v) {
  HertzTheory h;
  h.dmax = std::pow(15 * mstar * v * v / (16 * estar * std::sqrt(rstar)), 0.4);
  h.fmax = 4.0 / 3.0 * estar * std::sqrt(rstar) * std::pow(h.dmax, 1.5);
  const double integral = std::tgamma(0.4) * std::sqrt(std::numbers::pi) / (2.5 * std::tgamma(0.9));
  h.tc = 2 * h.dmax / v * integral;
  return h;
}
struct Impact {
  double tc = 0, dmax = 0, fmax = 0;
  Vec3 v_out, w_out;
};
}  // namespace

TEST_CASE("Chung & Ooi Test 1: elastic normal impact of two identical spheres matches Hertz theory within 1%") {
  // glass spheres (Chung & Ooi 2011, Table 1): E = 4.8e10 Pa, v = 0.20, rho = 2800, R = 10 mm, 5 m/s each
  const double G = 4.8e10 / (2 * 1.2), nu = 0.2, rho = 2800, R = 0.01, v = 5.0;
  const double m = rho * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const HertzTheory th = hertz(m / 2, R / 2, e_star(G, nu, G, nu), 2 * v);
  dem::SimulationOptions o;
  o.time_step = th.tc / 2000;
  dem::Simulation sim(o);
  const int glass = sim.add_material({"glass", rho, G, nu});
  sim.set_pair(glass, glass, {1.0, 0.0, 0.0});
  sim.add_particle({-R - 1e-5, 0, 0}, R, R, glass, {v, 0, 0});
  sim.add_particle({R + 1e-5, 0, 0}, R, R, glass, {-v, 0, 0});
  Impact r;
  for (int k = 0; k < 200000; ++k) {
    sim.step();
    const double overlap = 2 * R - (sim.position(1).x - sim.position(0).x);
    if (overlap > 0) r.tc += sim.time_step().dt;
    r.dmax = std::max(r.dmax, overlap);
    r.fmax = std::max(r.fmax, std::abs(sim.force(0).x));
    if (overlap < 0 && sim.velocity(0).x < 0) break;
  }
  CHECK(r.dmax == doctest::Approx(th.dmax).epsilon(0.01).scale(0));
  CHECK(r.fmax == doctest::Approx(th.fmax).epsilon(0.01).scale(0));
  CHECK(r.tc == doctest::Approx(th.tc).epsilon(0.01).scale(0));
  // elastic (e = 1): both rebound at the impact speed (energy conservation, 1%)
  CHECK(sim.velocity(0).x == doctest::Approx(-v).epsilon(0.01).scale(0));
  CHECK(sim.velocity(1).x == doctest::Approx(v).epsilon(0.01).scale(0));
}

namespace {
// a sphere hitting the plane z = 0 (rigid: G_wall = 1e20 Pa) with velocity vin and spin w0
Impact wall_impact(double G, double nu, double rho, double R, Vec3 vin, double restitution, double mu, double dt_fraction) {
  const double m = rho * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const HertzTheory th = hertz(m, R, e_star(G, nu, 1e20, 0.3), std::abs(vin.z));
  dem::SimulationOptions o;
  o.time_step = th.tc * dt_fraction;
  dem::Simulation sim(o);
  const int s = sim.add_material({"sphere", rho, G, nu});
  const int w = sim.add_material({"rigid", 7800, 1e20, 0.3});
  sim.set_pair(s, w, {restitution, mu, 0.0});
  sim.add_particle({0, 0, R + 1e-6}, R, R, s, vin);
  dem::WallSpec plane;
  plane.kind = dem::WallKind::plane;
  plane.material = w;
  plane.normal = {0, 0, 1};
  sim.add_wall(plane);
  Impact r;
  for (int k = 0; k < 1000000; ++k) {
    sim.step();
    const double overlap = R - sim.position(0).z;
    if (overlap > 0) r.tc += o.time_step;
    r.dmax = std::max(r.dmax, overlap);
    r.fmax = std::max(r.fmax, std::abs(sim.wall_state(0).force.z));
    if (overlap < 0 && sim.velocity(0).z > 0) break;
  }
  r.v_out = sim.velocity(0);
  r.w_out = sim.angular_velocity(0);
  return r;
}
}  // namespace

TEST_CASE("Chung & Ooi Test 2: elastic normal impact of a sphere on a rigid wall matches Hertz theory within 1%") {
  // aluminium alloy (Chung & Ooi 2011, Table 1): E = 7.0e10 Pa, v = 0.33, rho = 2700, R = 0.1 m, 0.2 m/s
  const double nu = 0.33, G = 7.0e10 / (2 * (1 + nu)), rho = 2700, R = 0.1, v = 0.2;
  const double m = rho * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const HertzTheory th = hertz(m, R, e_star(G, nu, 1e20, 0.3), v);
  const Impact r = wall_impact(G, nu, rho, R, {0, 0, -v}, 1.0, 0.0, 1.0 / 2000);
  CHECK(r.dmax == doctest::Approx(th.dmax).epsilon(0.01).scale(0));
  CHECK(r.fmax == doctest::Approx(th.fmax).epsilon(0.01).scale(0));
  CHECK(r.tc == doctest::Approx(th.tc).epsilon(0.01).scale(0));
  CHECK(r.v_out.z == doctest::Approx(v).epsilon(0.01).scale(0));
}

TEST_CASE("Chung & Ooi Test 3: the EDEM damping recovers the coefficient of restitution within 1% (e = 0.1..0.9)") {
  // Al alloy sphere on a rigid wall, 3.0 m/s; e_measured = v_out / v_in
  const double nu = 0.33, G = 7.0e10 / (2 * (1 + nu)), rho = 2700, R = 0.1, v = 3.0;
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    CAPTURE(e);
    const Impact r = wall_impact(G, nu, rho, R, {0, 0, -v}, e, 0.0, 1.0 / 1000);
    CHECK(r.v_out.z / v == doctest::Approx(e).epsilon(0.01).scale(0));
  }
}

TEST_CASE("Chung & Ooi Test 4: oblique impact, gross-sliding regime against impulse theory, and contact-point angular momentum at small angles") {
  // Al oxide sphere (Chung & Ooi 2011 Test 4): E = 3.8e11 Pa, v = 0.23, rho = 4000, R = 2.5 mm,
  // mu = 0.092, |v| = 3.9 m/s, elastic (e = 1).
  const double nu = 0.23, G = 3.8e11 / (2 * (1 + nu)), rho = 4000, R = 2.5e-3, mu = 0.092, speed = 3.9;
  for (double deg : {45.0, 60.0, 80.0}) {
    CAPTURE(deg);
    const double th = deg * std::numbers::pi / 180;
    const double vt = speed * std::sin(th), vn = speed * std::cos(th);
    // sliding throughout the contact when vt > 3.5 mu (1+e) vn (sphere, I = 2/5 m R^2), then
    //   v_t' = v_t - mu (1+e) v_n,   w' = 5 mu (1+e) v_n / (2R)   (Chung & Ooi Fig. 8-9, sliding branch)
    REQUIRE(vt > 3.5 * mu * 2 * vn);
    const Impact r = wall_impact(G, nu, rho, R, {vt, 0, -vn}, 1.0, mu, 1.0 / 1000);
    CHECK(r.v_out.x / vt == doctest::Approx(1 - mu * 2 * vn / vt).epsilon(0.01).scale(0));  // tangential restitution
    CHECK(r.w_out.y == doctest::Approx(5 * mu * 2 * vn / (2 * R)).epsilon(0.01).scale(0));
  }
  for (double deg : {2.0, 5.0, 10.0}) {
    // small incident angles (sticking / micro-slip): whatever the regime, friction and the normal
    // force act through the contact point, so the angular momentum about it is conserved:
    //   m R v_t = m R v_t' + I w'  with I = 2/5 m R^2   (Chung & Ooi 2011, Sect. 3.4)
    CAPTURE(deg);
    const double th = deg * std::numbers::pi / 180;
    const double vt = speed * std::sin(th), vn = speed * std::cos(th);
    const Impact r = wall_impact(G, nu, rho, R, {vt, 0, -vn}, 1.0, mu, 1.0 / 1000);
    CHECK(r.v_out.x + 0.4 * R * r.w_out.y == doctest::Approx(vt).epsilon(0.01).scale(0));
  }
}

namespace {
// Chung & Ooi (2011) Test 4, the figures of tangential restitution and rebound spin (the DEM codes and Maw, Barber & Fawcett's theory for
// Hertz-Mindlin no-slip with Coulomb friction): tangential coefficient of restitution v_t'/v_t and
// rebound angular velocity (rad/s, magnitude) against the incident angle, at 3.9 m/s, mu = 0.092,
// e = 0.98, R = 2.5 mm. Values read off the published figures (as tabulated in Kratos' DEM
// benchmark data, paper_data/benchmark4_graph1.dat and _graph2.dat): the reading adds about 0.005 to
// e_t and 4 rad/s to the spin.
struct PublishedPoint {
  double angle_deg, tangential_restitution, spin_rad_s;
};
constexpr PublishedPoint published_al_oxide[] = {
    {5.17, 0.948, 19.3},  {10.16, 0.687, 213.0}, {14.99, 0.624, 377.8}, {20.06, 0.616, 510.6},
    {25.05, 0.634, 599.4}, {30.12, 0.684, 616.5}, {35.03, 0.737, 582.3}, {40.02, 0.781, 544.8},
    {50.0, 0.845, 457.0},  {59.98, 0.893, 357.5}, {69.96, 0.932, 246.2}, {80.02, 0.966, 126.3},
};
constexpr PublishedPoint published_al_alloy[] = {
    {5.09, 0.899, 35.3},   {10.0, 0.671, 223.7},  {15.07, 0.613, 389.6}, {20.06, 0.609, 519.1},
    {24.97, 0.633, 599.4}, {30.04, 0.683, 617.6}, {35.03, 0.736, 582.3}, {40.02, 0.780, 544.8},
    {49.92, 0.844, 458.1}, {59.98, 0.891, 358.6}, {70.04, 0.932, 245.1}, {80.1, 0.966, 125.2},
};

void check_against_published(double G, double nu, double rho, std::span<const PublishedPoint> curve) {
  const double R = 2.5e-3, mu = 0.092, speed = 3.9, e = 0.98;
  for (const PublishedPoint& p : curve) {
    CAPTURE(p.angle_deg);
    const double th = p.angle_deg * std::numbers::pi / 180;
    const double vt = speed * std::sin(th), vn = speed * std::cos(th);
    const Impact r = wall_impact(G, nu, rho, R, {vt, 0, -vn}, e, mu, 1.0 / 2000);
    // 0.015 in e_t and 3 % (at least 5 rad/s) in spin: the figure reading plus the spread between the
    // codes in the micro-slip range (Chung & Ooi 2011, Sect. 4.4). Measured: e_t within 0.013 at every
    // angle, spin within 2.6 % (3.5 rad/s at 5 degrees)
    const double et = r.v_out.x / vt, spin = std::abs(r.w_out.y);
    CAPTURE(et);
    CAPTURE(spin);
    CHECK(std::abs(et - p.tangential_restitution) <= 0.015);
    CHECK(std::abs(spin - p.spin_rad_s) <= std::max(0.03 * p.spin_rad_s, 5.0));
  }
}
}  // namespace

TEST_CASE("Chung & Ooi Test 4: tangential restitution and rebound spin follow the published curves from 5 to 80 degrees") {
  SUBCASE("aluminium oxide: E = 3.8e11 Pa, v = 0.23, rho = 4000") {
    check_against_published(3.8e11 / (2 * 1.23), 0.23, 4000, published_al_oxide);
  }
  SUBCASE("aluminium alloy: E = 7.0e10 Pa, v = 0.33, rho = 2700") {
    check_against_published(7.0e10 / (2 * 1.33), 0.33, 2700, published_al_alloy);
  }
}
