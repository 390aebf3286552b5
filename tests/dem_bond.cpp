// Parallel bond (Potyondy & Cundall 2004; EDEM "Hertz-Mindlin with bonding") breakage, energy
// conservation and momentum balance.
#include <dem/simulation.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>
#include <random>

using dem::Vec3;

namespace {
constexpr double R = 1e-3, RB = 0.5e-3;
const double A = std::numbers::pi * RB * RB;
dem::BondParameters bond(double sn, double st, double sigma, double tau) {
  dem::BondParameters b;
  b.normal_stiffness = sn;
  b.tangential_stiffness = st;
  b.critical_normal_stress = sigma;
  b.critical_tangential_stress = tau;
  b.radius = RB;
  return b;
}
// particle 0 clamped, particle 1 moved at a prescribed velocity
struct Pair {
  dem::Simulation sim;
  explicit Pair(Vec3 v1, double sigma = 1e6, double tau = 1e6) : Pair(v1, bond(1e10, 1e10, sigma, tau)) {}
  Pair(Vec3 v1, const dem::BondParameters& b, dem::SimulationOptions o = {}) : sim(o) {
    const int m = sim.add_material({"m", 1000, 1e6, 0.3});
    sim.add_particle({0, 0, 0}, R, 1.2 * R, m);
    sim.add_particle({2 * R, 0, 0}, R, 1.2 * R, m, v1);
    sim.fix(0);
    sim.fix(1);
    sim.set_bonds(b);
  }
  // pull until the bond breaks; the largest transmitted tensile force
  double pull_to_break(long max_steps = 200000) {
    sim.time_step();
    double fmax = 0;
    for (long k = 0; k < max_steps && sim.broken_bond_count() == 0; ++k) {
      fmax = std::max(fmax, -sim.bond_normal_force(0));
      sim.step();
    }
    return fmax;
  }
};
}  // namespace

TEST_CASE("a bond pulled apart breaks in tension at its critical normal stress (1%)") {
  const double v = 1e-3;
  Pair p({v, 0, 0});
  REQUIRE(p.sim.bond_count() == 0);  // bonds form at the formation time (0): on the first step
  p.sim.time_step();
  REQUIRE(p.sim.bond_count() == 1);
  double fmax = 0;
  for (int k = 0; k < 100000 && p.sim.broken_bond_count() == 0; ++k) {
    fmax = std::max(fmax, -p.sim.bond_normal_force(0));
    p.sim.step();
  }
  REQUIRE(p.sim.broken_bond_count() == 1);
  // sigma = -F_n/A reaches sigma_c = 1e6 Pa: F = sigma_c A (EDEM bond breakage criterion)
  CHECK(fmax == doctest::Approx(1e6 * A).epsilon(0.01).scale(0));
  const dem::BondBreak& b = p.sim.breaks().at(0);
  CHECK(b.mode == dem::BreakMode::tensile);
  // elongation at break sigma_c / S_n = 1e-4 m, reached at t = 1e-4 / v (1%)
  CHECK(b.time == doctest::Approx(1e-4 / v).epsilon(0.01).scale(0));
  CHECK(b.position.x == doctest::Approx(R + 0.5e-4).epsilon(0.01).scale(0));  // midpoint, stretched by 0.1 mm
  // a broken bond carries nothing: the particles separate freely
  p.sim.run(100);
  CHECK(p.sim.force(1).x == 0.0);
}

TEST_CASE("a bond in compression never breaks, far beyond its critical stress") {
  Pair p({-1e-3, 0, 0});
  p.sim.time_step();
  // compress by 0.5 mm: |F_n|/A = S_n * 5e-4 = 5e6 Pa, five times sigma_c
  const long n = static_cast<long>(5e-4 / 1e-3 / p.sim.time_step().dt);
  p.sim.run(n);
  CHECK(p.sim.bond_normal_force(0) / A > 4.5e6);  // S_n * travel, the bond is loaded (theory 5e6 Pa)
  CHECK(p.sim.broken_bond_count() == 0);
}

TEST_CASE("a bond sheared breaks at its critical tangential stress (1%)") {
  const double v = 1e-3;
  Pair p({0, v, 0}, 1e9, 1e6);
  p.sim.time_step();
  for (int k = 0; k < 100000 && p.sim.broken_bond_count() == 0; ++k) p.sim.step();
  REQUIRE(p.sim.broken_bond_count() == 1);
  const dem::BondBreak& b = p.sim.breaks().at(0);
  CHECK(b.mode == dem::BreakMode::shear);
  // tau = |F_t|/A = S_t * v t reaches tau_c = 1e6 Pa at t = tau_c / (S_t v) = 0.1 s
  CHECK(b.time == doctest::Approx(1e6 / (1e10 * v)).epsilon(0.01).scale(0));
}

TEST_CASE("undamped bonded cluster: energy drift below 1e-6 over 1e5 steps, momenta conserved") {
  dem::SimulationOptions o;
  o.time_step_safety = 0.01;
  dem::Simulation sim(o);
  const int m = sim.add_material({"m", 1000, 1e6, 0.3});
  // 3x3x3 simple cubic block, 0.05 mm gaps (no Hertz contact), bonded through the contact radius
  const double a = 2.05e-3;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) sim.add_particle({i * a, j * a, k * a}, R, 1.2 * R, m);
  sim.set_bonds(bond(1e10, 5e9, 1e15, 1e15));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 27; ++i) {
    sim.set_velocity(i, {1e-3 * g(rng), 1e-3 * g(rng), 1e-3 * g(rng)});
    sim.set_angular_velocity(i, {1.0 * g(rng), 1.0 * g(rng), 1.0 * g(rng)});
  }
  sim.time_step();
  REQUIRE(sim.bond_count() == 54);
  const Vec3 p0 = sim.linear_momentum(), l0 = sim.angular_momentum();
  const long n = 100000, window = 20000;
  double e_first = 0, e_last = 0;
  for (long k = 0; k < n; ++k) {
    sim.step();
    const double e = sim.energy().total();
    if (k < window) e_first += e / window;
    if (k >= n - window) e_last += e / window;
  }
  CHECK(sim.contact_count() == 0);
  CHECK(sim.energy().elastic() > 0.1 * sim.energy().total());  // the bonds do work
  // velocity Verlet is symplectic: no secular drift (window means remove the O(dt^2) oscillation)
  CHECK(std::abs(e_last - e_first) / e_first < 1e-6);
  const Vec3 p1 = sim.linear_momentum(), l1 = sim.angular_momentum();
  const double pscale = 27 * sim.mass(0) * 1e-3, lscale = 27 * 0.4 * sim.mass(0) * R * R * 1.0 + pscale * 3 * a;
  CHECK(dem::norm(p1 - p0) < 1e-12 * pscale);
  CHECK(dem::norm(l1 - l0) < 1e-12 * lscale);
}

TEST_CASE("bonded pairs computed in SIMD packs and one at a time agree bit for bit (brittle and extended)") {
  // The bond kernel runs consecutive bonds in the lanes of a SIMD pack and the last few (fewer
  // than a pack) one at a time. Independent dimers, 10 mm apart: the first three alone are all in
  // that tail; with nine more they share packs with others. Their spheres touch (Hertz-Mindlin,
  // sliding and rolling friction), they are shaken at random (the same for dimer k in both runs),
  // and some bonds break: each lane must compute exactly what the scalar code computes.
  auto run = [](int n, const dem::BondParameters& b) {
    dem::SimulationOptions o;
    o.local_damping = 0.05;
    o.time_step = 5e-6;  // the automatic one sees every dimer (their lengths round differently)
    dem::Simulation sim(o);
    const int m = sim.add_material({"m", 1000, 1e6, 0.3});
    for (int k = 0; k < n; ++k) {
      sim.add_particle({10e-3 * k, 0, 0}, R, 1.2 * R, m);
      sim.add_particle({10e-3 * k + 1.99 * R, 0, 0}, R, 1.2 * R, m);
    }
    sim.set_bonds(b);
    for (int k = 0; k < n; ++k) {
      std::mt19937_64 rng(100 + k);
      std::normal_distribution<double> g(0.0, 1.0);
      for (int i = 2 * k; i < 2 * k + 2; ++i) {
        sim.set_velocity(i, {0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng)});
        sim.set_angular_velocity(i, {50.0 * g(rng), 50.0 * g(rng), 50.0 * g(rng)});
      }
    }
    sim.run(3000);
    return sim;
  };
  dem::BondParameters brittle = bond(1e10, 5e9, 3e4, 3e4);
  dem::BondParameters extended = brittle;
  extended.softening_ratio = 1;
  extended.strength_weibull_modulus = 3;
  for (const dem::BondParameters& b : {brittle, extended}) {
    const dem::Simulation alone = run(3, b), packed = run(12, b);
    REQUIRE(alone.bond_count() == 3);
    REQUIRE(packed.bond_count() == 12);
    bool same = true;
    for (int i = 0; i < 6; ++i) {
      const Vec3 p[3] = {alone.position(i), alone.velocity(i), alone.angular_velocity(i)};
      const Vec3 q[3] = {packed.position(i), packed.velocity(i), packed.angular_velocity(i)};
      for (int k = 0; k < 3; ++k) same = same && p[k].x == q[k].x && p[k].y == q[k].y && p[k].z == q[k].z;
    }
    CHECK(same);
    int broken = 0;
    for (int k = 0; k < 3; ++k) {
      CHECK(alone.bond_broken(k) == packed.bond_broken(k));
      broken += alone.bond_broken(k);
    }
    CHECK(packed.broken_bond_count() > 0);  // the packs saw broken bonds
    CHECK(packed.broken_bond_count() < 12);  // and intact ones
    CHECK(packed.contact_count() > 0);       // and touching spheres
    MESSAGE("broken: " << broken << " of the first 3, " << packed.broken_bond_count() << " of 12; touching "
                       << packed.contact_count());
  }
}

// ---------------------------------------------------------------------------------------------
// Bond extensions: Weibull strength factors, softening, rate-dependent strength.

namespace {
// n independent bonded pairs, 10 mm apart (no pair sees another)
dem::Simulation pairs(int n, const dem::BondParameters& b, int threads = 1) {
  dem::SimulationOptions o;
  o.threads = threads;
  dem::Simulation sim(o);
  const int m = sim.add_material({"m", 1000, 1e6, 0.3});
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int k = 0; k < n; ++k) {
    const double x = 10e-3 * (k % side), y = 10e-3 * (k / side);
    sim.add_particle({x, y, 0}, R, 1.2 * R, m);
    sim.add_particle({x + 2 * R, y, 0}, R, 1.2 * R, m);
  }
  sim.set_bonds(b);
  sim.time_step();
  return sim;
}
}  // namespace

TEST_CASE("Weibull strength factors: mean 1 (3%), the Weibull CV (5%) for m = 3, seeded, thread-independent") {
  dem::BondParameters b = bond(1e10, 1e10, 1e6, 1e6);
  b.strength_weibull_modulus = 3;
  b.strength_seed = 42;
  const int n = 2000;
  const dem::Simulation sim = pairs(n, b);
  REQUIRE(sim.bond_count() == static_cast<std::size_t>(n));
  double s1 = 0, s2 = 0, smallest = 1;
  for (int k = 0; k < n; ++k) {
    const double w = sim.bond_strength_factor(k);
    smallest = std::min(smallest, w);
    s1 += w;
    s2 += w * w;
  }
  const double mean = s1 / n, sd = std::sqrt((s2 - n * mean * mean) / (n - 1));
  const double g1 = std::tgamma(1 + 1.0 / 3), g2 = std::tgamma(1 + 2.0 / 3);
  const double cv_weibull = std::sqrt(g2 / (g1 * g1) - 1);  // 0.3634 for m = 3
  CHECK(smallest > 0);
  CHECK(mean == doctest::Approx(1.0).epsilon(0.03).scale(0));
  CHECK(sd / mean == doctest::Approx(cv_weibull).epsilon(0.05).scale(0));
  // the same seed gives the same factors on 2 threads; another seed other factors
  const dem::Simulation again = pairs(n, b, 2);
  b.strength_seed = 43;
  const dem::Simulation other = pairs(n, b);
  bool same = true, differs = false;
  for (int k = 0; k < n; ++k) {
    same = same && again.bond_strength_factor(k) == sim.bond_strength_factor(k);
    differs = differs || other.bond_strength_factor(k) != sim.bond_strength_factor(k);
  }
  CHECK(same);
  CHECK(differs);
  // off: every factor is 1
  CHECK(pairs(4, bond(1e10, 1e10, 1e6, 1e6)).bond_strength_factor(3) == 1.0);
}

TEST_CASE("a pulled bond with a Weibull factor breaks at factor x sigma_c A (1%)") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    dem::BondParameters b = bond(1e10, 1e10, 1e6, 1e6);
    b.strength_weibull_modulus = 3;
    b.strength_seed = seed;
    Pair p({1e-3, 0, 0}, b);
    p.sim.time_step();
    const double w = p.sim.bond_strength_factor(0);
    CHECK(w != 1.0);
    const double fmax = p.pull_to_break();
    REQUIRE(p.sim.broken_bond_count() == 1);
    CHECK(p.sim.breaks().at(0).mode == dem::BreakMode::tensile);
    CHECK(fmax == doctest::Approx(w * 1e6 * A).epsilon(0.01).scale(0));
  }
}

namespace {
// A bond pulled in pure tension at constant speed v: the transmitted force against the extension.
struct TensionCurve {
  std::vector<double> d, f;  // m, N (tension positive), after each step
  double t_break = -1;
  dem::BreakMode mode = dem::BreakMode::shear;
  double peak() const { return *std::max_element(f.begin(), f.end()); }
  double d_at_peak() const { return d[std::max_element(f.begin(), f.end()) - f.begin()]; }
  double work() const {  // trapezoid of F d(delta), from 0
    double wsum = 0, dp = 0, fp = 0;
    for (std::size_t k = 0; k < d.size(); ++k) {
      wsum += 0.5 * (f[k] + fp) * (d[k] - dp);
      dp = d[k];
      fp = f[k];
    }
    return wsum;
  }
};
TensionCurve pull(Pair& p, long max_steps = 400000) {
  TensionCurve c;
  p.sim.time_step();
  for (long k = 0; k < max_steps && p.sim.broken_bond_count() == 0; ++k) {
    p.sim.step();
    c.d.push_back(p.sim.position(1).x - 2 * R);
    c.f.push_back(p.sim.bond_broken(0) ? 0.0 : -p.sim.bond_normal_force(0));
  }
  if (!p.sim.breaks().empty()) {
    c.t_break = p.sim.breaks()[0].time;
    c.mode = p.sim.breaks()[0].mode;
  }
  return c;
}
}  // namespace

TEST_CASE("softening: peak sigma_c A (1%), linear fall to zero at (1 + w) x the peak extension (2%), work 1/2 F d (1 + w) (2%)") {
  const double v = 1e-3, sn = 1e10, sigma = 1e6;
  for (double wr : {1.0, 3.0}) {
    CAPTURE(wr);
    dem::BondParameters b = bond(sn, 1e10, sigma, 1e9);
    b.softening_ratio = wr;
    Pair p({v, 0, 0}, b);
    const TensionCurve c = pull(p);
    REQUIRE(p.sim.broken_bond_count() == 1);
    const double fpk = c.peak(), dpk = c.d_at_peak();
    CHECK(fpk == doctest::Approx(sigma * A).epsilon(0.01).scale(0));
    CHECK(dpk == doctest::Approx(sigma / sn).epsilon(0.01).scale(0));  // elastic up to the strength
    // the break is recorded at full failure, extension (1 + w) d_peak, in tension
    CHECK(c.mode == dem::BreakMode::tensile);
    CHECK(v * c.t_break == doctest::Approx((1 + wr) * dpk).epsilon(0.02).scale(0));
    // linear fall: half the peak at d_peak (1 + w/2), a quarter at d_peak (1 + 3w/4)
    for (double frac : {0.5, 0.25}) {
      const double target = dpk * (1 + wr * (1 - frac));
      const auto it = std::lower_bound(c.d.begin(), c.d.end(), target);
      REQUIRE(it != c.d.end());
      CHECK(c.f[it - c.d.begin()] == doctest::Approx(frac * fpk).epsilon(0.02).scale(0));
    }
    // the work done against the bond: the area under the triangle-plus-softening curve
    CHECK(c.work() == doctest::Approx(0.5 * fpk * dpk * (1 + wr)).epsilon(0.02).scale(0));
  }
}

TEST_CASE("softening: damage is irreversible, unloading follows the secant, the stored energy is the transmitted one") {
  const double v = 1e-3, sn = 1e10, sigma = 1e6, wr = 1.0;
  dem::BondParameters b = bond(sn, 1e10, sigma, 1e9);
  b.softening_ratio = wr;
  Pair p({v, 0, 0}, b);
  const double dt = p.sim.time_step().dt;
  // load to r_max = 1.5: D = 1 - (1 - 0.5) / 1.5 = 2/3, transmitted 0.5 sigma_c A
  p.sim.run(static_cast<long>(1.5 * sigma / sn / v / dt));
  const double d1 = p.sim.position(1).x - 2 * R, f1 = -p.sim.bond_normal_force(0), dmg = p.sim.bond_damage(0);
  CHECK(dmg == doctest::Approx(1 - (1 - (d1 * sn / sigma - 1) / wr) / (d1 * sn / sigma)).epsilon(1e-3).scale(0));
  CHECK(f1 == doctest::Approx(0.5 * sigma * A).epsilon(0.01).scale(0));
  CHECK(p.sim.energy().bond_elastic == doctest::Approx(0.5 * f1 * d1).epsilon(1e-3).scale(0));
  // unload halfway: the force halves (secant through the origin), the damage stays
  p.sim.set_velocity(1, {-v, 0, 0});
  p.sim.run(static_cast<long>(0.5 * d1 / v / dt));
  const double d2 = p.sim.position(1).x - 2 * R, f2 = -p.sim.bond_normal_force(0);
  CHECK(f2 / d2 == doctest::Approx(f1 / d1).epsilon(1e-3).scale(0));
  CHECK(p.sim.bond_damage(0) == dmg);
  // reloading is elastic on the secant until r_max is passed again, then softening resumes
  p.sim.set_velocity(1, {v, 0, 0});
  const TensionCurve c = pull(p);
  REQUIRE(p.sim.broken_bond_count() == 1);
  CHECK(c.peak() == doctest::Approx(f1).epsilon(0.01).scale(0));
  CHECK(p.sim.breaks().at(0).position.x == doctest::Approx(R + 0.5 * (1 + wr) * sigma / sn).epsilon(0.01).scale(0));
}

TEST_CASE("rate-dependent strength: breaks at sigma_c (1 + beta log10(rate / ref)) (2%), speed_scale-invariant (1%)") {
  const double beta = 0.1, ref = 1e-3, sigma = 1e6;
  auto run = [&](double v_phys, double speed_scale, double reference, bool fine = true) {
    dem::BondParameters b = bond(1e10, 1e10, sigma, 1e9);
    b.rate_sensitivity = beta;
    b.reference_rate = reference;
    dem::SimulationOptions o;
    o.speed_scale = speed_scale;
    // 30 nm of travel per step whatever the speed: the force at break is resolved to 0.03 %
    if (fine) o.time_step = 3e-8 / (v_phys * speed_scale);
    Pair p({v_phys * speed_scale, 0, 0}, b, o);  // prescribed speeds are speed_scale x the physical ones
    const double fmax = p.pull_to_break();
    REQUIRE(p.sim.broken_bond_count() == 1);
    CHECK(p.sim.breaks().at(0).mode == dem::BreakMode::tensile);
    // the filtered physical rate is v / L (L the current length), within the filter's lag
    // (1 - exp(-t/T) = 0.94 for the fast pull: 14 ms to break against T = 5 ms)
    const double length = p.sim.position(1).x - p.sim.position(0).x;
    CHECK(p.sim.bond_deformation_rate(0) == doctest::Approx(v_phys / length).epsilon(0.07).scale(0));
    return fmax / A;
  };
  for (double v : {1e-3, 1e-2}) {
    CAPTURE(v);
    const double rate = v / (2 * R);  // pull speed / bond length: 0.5 and 5 1/s
    const double s1 = run(v, 1, ref);
    CHECK(s1 == doctest::Approx(sigma * (1 + beta * std::log10(rate / ref))).epsilon(0.02).scale(0));
    const double s10 = run(v, 10, ref);  // same physical speed, 10x quasi-static acceleration
    CHECK(s10 == doctest::Approx(s1).epsilon(0.01).scale(0));
  }
  // the usual use: the automatic time step, so 10x fewer steps at speed_scale 10 (0.25 % of the
  // travel to break per step at 1 mm/s)
  CHECK(run(1e-3, 10, ref, false) == doctest::Approx(run(1e-3, 1, ref, false)).epsilon(0.01).scale(0));
  // below the reference rate: the static strength
  CHECK(run(1e-3, 1, 10.0) == doctest::Approx(sigma).epsilon(0.01).scale(0));
}

TEST_CASE("the extensions combine: Weibull factor x rate gain is the strength, softening to (1 + w) of it") {
  const double v = 1e-3, sn = 1e10, sigma = 1e6, beta = 0.2, wr = 0.5;
  dem::BondParameters b = bond(sn, 1e10, sigma, 1e9);
  b.strength_weibull_modulus = 5;
  b.strength_seed = 9;
  b.rate_sensitivity = beta;
  b.softening_ratio = wr;
  Pair p({v, 0, 0}, b);
  p.sim.time_step();
  const double strength = sigma * p.sim.bond_strength_factor(0) * (1 + beta * std::log10(v / (2 * R) / 1e-3));
  const TensionCurve c = pull(p);
  REQUIRE(p.sim.broken_bond_count() == 1);
  CHECK(c.peak() == doctest::Approx(strength * A).epsilon(0.02).scale(0));
  CHECK(v * c.t_break == doctest::Approx((1 + wr) * c.d_at_peak()).epsilon(0.02).scale(0));
  CHECK(c.work() == doctest::Approx(0.5 * c.peak() * c.d_at_peak() * (1 + wr)).epsilon(0.02).scale(0));
}

TEST_CASE("the extended kernel with neutral settings is bit-identical to the brittle bond (cluster, 2000 steps)") {
  // rate gain exactly 1 (reference rate far above any rate): the extended instantiation computes
  // the same numbers as the default one
  auto cluster = [](const dem::BondParameters& b) {
    dem::Simulation sim;
    const int m = sim.add_material({"m", 1000, 1e6, 0.3});
    const double a = 2.05e-3;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) sim.add_particle({i * a, j * a, k * a}, R, 1.2 * R, m);
    sim.set_bonds(b);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int i = 0; i < 27; ++i) {
      sim.set_velocity(i, {1e-2 * g(rng), 1e-2 * g(rng), 1e-2 * g(rng)});
      sim.set_angular_velocity(i, {10.0 * g(rng), 10.0 * g(rng), 10.0 * g(rng)});
    }
    sim.run(2000);
    return sim;
  };
  dem::BondParameters b = bond(1e10, 5e9, 3e5, 3e5);  // weak: some bonds break
  const dem::Simulation base = cluster(b);
  b.rate_sensitivity = 0.3;
  b.reference_rate = 1e30;
  const dem::Simulation neutral = cluster(b);
  CHECK(base.broken_bond_count() == neutral.broken_bond_count());
  bool same = true;
  for (int i = 0; i < 27; ++i) {
    const Vec3 a = base.position(i), c = neutral.position(i);
    same = same && a.x == c.x && a.y == c.y && a.z == c.z;
  }
  CHECK(same);
  CHECK(base.energy().total() == neutral.energy().total());
}

TEST_CASE("bad bond-extension values are refused, naming the field") {
  auto error_of = [](void (*edit)(dem::BondParameters&)) -> std::string {
    dem::BondParameters b = bond(1e10, 1e10, 1e6, 1e6);
    edit(b);
    try {
      b.validate();
    } catch (const dem::InputError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(error_of([](dem::BondParameters& b) { b.softening_ratio = -1; }) == "bond softening_ratio must be >= 0 (got -1)");
  CHECK(error_of([](dem::BondParameters& b) { b.strength_weibull_modulus = -2; }).find("strength_weibull_modulus") != std::string::npos);
  CHECK(error_of([](dem::BondParameters& b) { b.rate_sensitivity = -0.1; }).find("rate_sensitivity") != std::string::npos);
  CHECK(error_of([](dem::BondParameters& b) { b.reference_rate = 0; }).find("reference_rate") != std::string::npos);
  CHECK(error_of([](dem::BondParameters& b) { b.rate_filter_time = -1; }).find("rate_filter_time") != std::string::npos);
  CHECK(error_of([](dem::BondParameters&) {}).empty());
  dem::Simulation sim;
  dem::BondParameters b = bond(1e10, 1e10, 1e6, 1e6);
  b.softening_ratio = -1;
  CHECK_THROWS_WITH_AS(sim.set_bonds(b), "bond softening_ratio must be >= 0 (got -1)", dem::InputError);
}
