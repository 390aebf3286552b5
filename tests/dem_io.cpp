// The quasi-static check, VTK output (particles, bonds, walls, collections), STL walls and the curve's sensor.
#include <dem/geometry.hpp>
#include <dem/simulation.hpp>

#include "dem_support.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

using dem::Vec3;

namespace {
// the shared short straw (dem_support.hpp) on one thread, with the quasi-static check's settings
const std::string kStraw = dem_test::short_straw("1", "2.0") + R"(
[quasi_static]
max_kinetic_to_elastic = 0.1
check_speed_factor = 0.5
tolerance = 0.05
)";

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
long count_of(const std::string& s, const std::string& what) {
  long n = 0;
  for (std::size_t k = s.find(what); k != std::string::npos; k = s.find(what, k + what.size())) ++n;
  return n;
}
// Structural check of a VTK XML file: the declaration first, every element opened is closed (or
// self-closed) in order; and xmllint's verdict where it is installed (not a dependency).
void check_well_formed(const std::string& t, const std::filesystem::path& file) {
  CHECK(t.rfind("<?xml version=\"1.0\"?>\n", 0) == 0);
  std::vector<std::string> open;
  bool ok = true;
  for (std::size_t k = t.find('<'); k != std::string::npos && ok; k = t.find('<', k + 1)) {
    if (t.compare(k, 4, "<!--") == 0) {  // a comment: to its end
      k = t.find("-->", k);
      REQUIRE(k != std::string::npos);
      continue;
    }
    const std::size_t e = t.find('>', k);
    REQUIRE(e != std::string::npos);
    const std::string tag = t.substr(k + 1, e - k - 1);
    if (tag[0] == '?') continue;  // the declaration
    const std::string name = tag.substr(tag[0] == '/', tag.find_first_of(" /", 1) - (tag[0] == '/'));
    if (tag[0] == '/') {
      ok = !open.empty() && open.back() == name;
      CHECK_MESSAGE(ok, "</" << name << "> closes " << (open.empty() ? std::string("nothing") : open.back()));
      if (ok) open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(name);
    }
  }
  CHECK_MESSAGE(open.empty(), open.size() << " elements left open");
  if (std::system("command -v xmllint > /dev/null 2>&1") == 0)
    CHECK_MESSAGE(std::system(("xmllint --noout '" + file.string() + "'").c_str()) == 0, "xmllint rejects " << file);
}
// The numbers of the DataArray named `name` (empty if there is none).
std::vector<double> array_of(const std::string& t, const std::string& name) {
  const std::size_t a = t.find("Name=\"" + name + "\"");
  if (a == std::string::npos) return {};
  const std::size_t b = t.find('>', a) + 1;
  std::istringstream in(t.substr(b, t.find("</DataArray>", b) - b));
  std::vector<double> r;
  for (double v; in >> v;) r.push_back(v);
  return r;
}
// The value of attribute `key` in the first element that has it (-1 if none).
long attribute(const std::string& t, const std::string& key) {
  const std::size_t a = t.find(key + "=\"");
  return a == std::string::npos ? -1 : std::stol(t.substr(a + key.size() + 2));
}
// The timestep of each DataSet of a .pvd collection, in file order, with its file name checked
// to be the NNNNNN-th snapshot.
std::vector<double> pvd_times(const std::string& t) {
  std::vector<double> r;
  for (std::size_t k = t.find("<DataSet "); k != std::string::npos; k = t.find("<DataSet ", k + 1)) {
    const std::size_t a = t.find("timestep=\"", k) + 10;
    r.push_back(std::stod(t.substr(a, t.find('"', a) - a)));
    const std::size_t f = t.find("file=\"", k) + 6;
    CHECK(t.substr(t.find('_', f) + 1, 11) == fmt::format("{:06d}.vtp\"", r.size() - 1));
  }
  return r;
}
std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("demcal_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}
}  // namespace

TEST_CASE("quasi_static.check_travel_factor below 1 (before the peak) is refused, naming the key") {
  CHECK_THROWS_WITH_AS(dem::parse_scenario(kStraw, "test.toml", {"quasi_static.check_travel_factor=0.5"}),
                       doctest::Contains("quasi_static.check_travel_factor"), dem::InputError);
  CHECK_NOTHROW(dem::parse_scenario(kStraw, "test.toml", {"quasi_static.check_travel_factor=0"}));
}

TEST_CASE("--check-quasi-static: the rerun runs at the reduced speed and the verdict follows its definition") {
  const dem::Scenario s = dem::parse_scenario(kStraw, "test.toml");
  dem::RunOptions ro;
  ro.check_quasi_static = true;
  const dem::Result r = dem::run(s, ro);
  const dem::QuasiStaticResult& q = r.summary.quasi_static;
  CHECK(q.rerun);
  CHECK(q.rerun_speed_scale == doctest::Approx(500.0).epsilon(1e-12));  // 1000 x check_speed_factor 0.5
  CHECK(q.tolerance == 0.05);
  CHECK(q.threshold == 0.1);
  REQUIRE(q.rerun_peak_force_N > 0);
  // the rerun is an independent run of the same scenario at half the speed: same as running it directly
  // stopped at check_travel_factor (default 1.25) x the main run's travel at peak, when that is short of the travel
  const double past_peak_mm = 1.25 * r.summary.displacement_at_peak_mm;
  CHECK(q.rerun_travel_mm == doctest::Approx(std::min(2.0, past_peak_mm)).epsilon(1e-12));
  const dem::Scenario slow = dem::parse_scenario(kStraw, "test.toml",
                                                 {"simulation.speed_scale=500", fmt::format("stop.travel_mm={:.17g}", q.rerun_travel_mm)});
  const dem::Result rs = dem::run(slow);
  CHECK(q.rerun_peak_force_N == rs.summary.peak_force_N);  // bit-identical (same input, same thread count)
  CHECK(rs.summary.displacement_at_peak_mm < q.rerun_travel_mm);  // the rerun passed its peak
  // relative difference and verdict by their definitions
  const double rel = std::abs(r.summary.peak_force_N - q.rerun_peak_force_N) / q.rerun_peak_force_N;
  CHECK(q.relative_difference == doctest::Approx(rel).epsilon(1e-12));
  CHECK(q.passed == (q.kinetic_to_elastic <= q.threshold && q.relative_difference <= q.tolerance));
  // without the check: no rerun, the verdict is the energy criterion alone
  const dem::Result r1 = dem::run(s);
  CHECK_FALSE(r1.summary.quasi_static.rerun);
  CHECK(r1.summary.quasi_static.kinetic_to_elastic == r.summary.quasi_static.kinetic_to_elastic);
  CHECK(r1.summary.quasi_static.passed == (r1.summary.quasi_static.kinetic_to_elastic <= 0.1));
  // a tolerance below the measured difference fails; an absurdly loose one passes the force criterion
  REQUIRE(q.relative_difference > 0);
  const std::string tight = "quasi_static.tolerance=" + std::to_string(0.5 * q.relative_difference);
  const dem::Scenario strict = dem::parse_scenario(kStraw, "test.toml", {tight, "quasi_static.max_kinetic_to_elastic=1e9"});
  const dem::Scenario loose = dem::parse_scenario(kStraw, "test.toml", {"quasi_static.tolerance=1e9", "quasi_static.max_kinetic_to_elastic=1e9"});
  CHECK_FALSE(dem::run(strict, ro).summary.quasi_static.passed);
  CHECK(dem::run(loose, ro).summary.quasi_static.passed);
  // summary.json carries the rerun fields
  const auto dir = temp_dir("qs");
  dem::write_result(r, dir);
  const std::string js = slurp(dir / "summary.json");
  for (const char* key : {"\"rerun\": true", "\"rerun_speed_scale\"", "\"rerun_peak_force_N\"", "\"relative_difference\"", "\"tolerance\""})
    CHECK_MESSAGE(js.find(key) != std::string::npos, key);
  std::filesystem::remove_all(dir);
}

TEST_CASE("VTK snapshots of a run: the first and the last state always, the stride between") {
  const auto dir = temp_dir("vtk_run");
  auto files = [&](const std::filesystem::path& d) {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(d)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  dem::RunOptions ro;
  ro.vtk_dir = dir / "none";
  // no stride (0): the first and the last state
  const dem::Result r = dem::run(dem::parse_scenario(kStraw, "test.toml", {"output.vtk_every_steps=0"}), ro);
  CHECK(files(ro.vtk_dir) == std::vector<std::string>{"particles.pvd", "particles_000000.vtp", "particles_000001.vtp",
                                                      "walls.pvd", "walls_000000.vtp", "walls_000001.vtp"});
  // the collection's last time is the final state's, the nominal test time of curve.csv's last row
  const std::vector<double> times = pvd_times(slurp(ro.vtk_dir / "particles.pvd"));
  REQUIRE(times.size() == 2);
  CHECK(times.front() == 0);
  CHECK(times.back() == doctest::Approx(r.curve.time_s.back()).epsilon(1e-12));
  // the last is the final state: as many points as particles, as many lines as intact bonds
  const std::string last = slurp(ro.vtk_dir / "particles_000001.vtp");
  CHECK(last.find(fmt::format("NumberOfPoints=\"{}\"", r.summary.particles)) != std::string::npos);
  CHECK(last.find(fmt::format("NumberOfLines=\"{}\"", r.summary.bonds - r.summary.broken_bonds)) != std::string::npos);
  // a stride: step 0, every stride-th step, and the last step unless it falls on the stride
  const long stride = r.summary.steps / 3 + 1;  // 3 snapshots on the stride at most, the last not on it
  ro.vtk_dir = dir / "stride";
  const dem::Result rs = dem::run(dem::parse_scenario(kStraw, "test.toml", {fmt::format("output.vtk_every_steps={}", stride)}), ro);
  REQUIRE(rs.summary.steps == r.summary.steps);
  const long on_stride = rs.summary.steps / stride;
  const long snapshots = 1 + on_stride + (rs.summary.steps % stride != 0 ? 1 : 0);
  CHECK(static_cast<long>(files(ro.vtk_dir).size()) == 2 * snapshots + 2);  // particles, walls; two collections
  CHECK(static_cast<long>(pvd_times(slurp(ro.vtk_dir / "walls.pvd")).size()) == snapshots);
  // without a directory, nothing is written
  CHECK(dem::run(dem::parse_scenario(kStraw, "test.toml")).summary.steps == r.summary.steps);
  std::filesystem::remove_all(dir);
}

TEST_CASE("VTK output: a valid PolyData file with one point per particle and one line per intact bond") {
  const dem::Scenario s = dem::parse_scenario(kStraw, "test.toml");
  dem::Simulation sim = dem::build_simulation(s);
  sim.run(10);
  const auto dir = temp_dir("vtk");
  const auto file = dir / "p.vtp";
  dem::write_vtp(sim, file);
  const std::string t = slurp(file);
  const std::size_t n = sim.particle_count();
  std::size_t intact = 0;
  for (std::size_t b = 0; b < sim.bond_count(); ++b) intact += !sim.bond_broken(static_cast<int>(b));
  REQUIRE(n > 0);
  CHECK(t.rfind("<?xml version=\"1.0\"?>", 0) == 0);
  CHECK(t.find("<VTKFile type=\"PolyData\"") != std::string::npos);
  CHECK(t.find("NumberOfPoints=\"" + std::to_string(n) + "\"") != std::string::npos);
  CHECK(t.find("NumberOfLines=\"" + std::to_string(intact) + "\"") != std::string::npos);
  // well formed: every element opened is closed
  check_well_formed(t, file);
  // point data: radius, velocity, angular velocity, force, fixed, intact bonds; cell data: bond id,
  // normal and shear force, utilisation; points; verts and lines: connectivity, offsets
  CHECK(count_of(t, "<DataArray") == 15);
  // the Points array holds n lines of three coordinates, equal to the particle positions (9 digits)
  const std::size_t a = t.find("<Points>");
  const std::size_t b0 = t.find('\n', t.find("<DataArray", a)) + 1;
  std::istringstream pts(t.substr(b0, t.find("</DataArray>", b0) - b0));
  std::size_t rows = 0;
  double px, py, pz;
  while (pts >> px >> py >> pz) {
    const Vec3 q = sim.position(static_cast<int>(rows));
    CHECK(std::abs(px - q.x) <= 1e-8 * std::abs(q.x) + 1e-15);
    CHECK(std::abs(pz - q.z) <= 1e-8 * std::abs(q.z) + 1e-15);
    ++rows;
  }
  CHECK(rows == n);
  std::filesystem::remove_all(dir);
}

namespace {
// A tiny simulation for the VTK tests (no gravity, no damping): particles 0 and 1, bonded along x,
// pulled apart at prescribed speeds (fixed); particle 2 pressed 2 um into the plane wall z = 0,
// particle 3 2 um into the +y face of a box wall that moves up; particles 4 and 5, bonded along x,
// sheared (5 moves along y; both fixed); a mesh wall of two triangles far off.
constexpr double kR = 0.5e-3, kGap = 1.1e-3, kPull = 0.5, kDt = 1e-8;  // m, m, m/s, s
dem::BondParameters tiny_bonds() {
  dem::BondParameters b;
  b.normal_stiffness = 2e10;          // N/m^3
  b.tangential_stiffness = 1e10;      // N/m^3
  b.radius = 0.3e-3;                  // m
  b.critical_normal_stress = 1e6;     // Pa: utilisation ~1e-3 here, no break
  b.critical_tangential_stress = 2e6;  // Pa: not sigma_c, so that one is not taken for the other
  return b;
}
dem::Simulation tiny_simulation(const dem::BondParameters& bonds = tiny_bonds()) {
  dem::SimulationOptions o;
  o.time_step = kDt;
  dem::Simulation sim(o);
  const int g = sim.add_material({"grain", 1000, 1e8, 0.3});
  const int st = sim.add_material({"steel", 7800, 7.9e10, 0.3});
  sim.set_pair(g, g, {0.5, 0.5, 0.0});
  sim.set_pair(g, st, {0.5, 0.5, 0.0});
  sim.add_particle({0, 0, 5e-3}, kR, 0.6e-3, g, {-kPull, 0, 0});
  sim.add_particle({kGap, 0, 5e-3}, kR, 0.6e-3, g, {kPull, 0, 0});
  sim.fix(0);
  sim.fix(1);
  sim.add_particle({0, 5e-3, kR - 2e-6}, kR, 0.6e-3, g);
  sim.add_particle({-5e-3, -8e-3 + kR - 2e-6, 5e-3}, kR, 0.6e-3, g);
  sim.add_particle({5e-3, 0, 5e-3}, kR, 0.6e-3, g);
  sim.add_particle({5e-3 + kGap, 0, 5e-3}, kR, 0.6e-3, g, {0, kPull, 0});
  sim.fix(4);
  sim.fix(5);
  dem::WallSpec plane;
  plane.name = "floor";
  plane.material = st;
  sim.add_wall(plane);  // z = 0, normal +z
  dem::WallSpec box;
  box.name = "block--moving";  // "--" may not stand in an XML comment
  box.kind = dem::WallKind::box;
  box.material = st;
  box.center = {-5e-3, -10e-3, 5e-3};
  box.half_extents = {2e-3, 2e-3, 2e-3};
  box.velocity = {0, 0, 0.2};
  sim.add_wall(box);
  dem::WallSpec mesh;
  mesh.name = "screen";
  mesh.kind = dem::WallKind::mesh;
  mesh.material = st;
  mesh.triangles = {{{20e-3, -5e-3, 0}, {20e-3, 5e-3, 0}, {20e-3, 5e-3, 10e-3}}, {{20e-3, -5e-3, 0}, {20e-3, 5e-3, 10e-3}, {20e-3, -5e-3, 10e-3}}};
  sim.add_wall(mesh);
  sim.set_bonds(bonds, 0);
  return sim;
}
// |a - b| within `rel` of |b| (exactly equal for b = 0)
bool close(double a, double b, double rel) { return std::abs(a - b) <= rel * std::abs(b); }
}  // namespace

TEST_CASE("VTK particles: force, angular velocity and bond counts per particle, bond forces as cell data") {
  dem::Simulation sim = tiny_simulation();
  sim.run(20);
  REQUIRE(sim.bond_count() == 2);
  REQUIRE(sim.bond_ends(0) == std::pair<int, int>{0, 1});
  REQUIRE(sim.bond_ends(1) == std::pair<int, int>{4, 5});
  const auto dir = temp_dir("vtk_tiny");
  const auto file = dir / "p.vtp";
  dem::write_vtp(sim, file);
  const std::string t = slurp(file);
  check_well_formed(t, file);
  CHECK(attribute(t, "NumberOfPoints") == 6);
  CHECK(attribute(t, "NumberOfVerts") == 6);
  CHECK(attribute(t, "NumberOfLines") == 2);
  // the resultant force of each particle as the Simulation reports it (source: Simulation::force),
  // 1e-9 relative; the two in contact with a wall and the bonded ones all carry one
  const std::vector<double> f = array_of(t, "force_N");
  REQUIRE(f.size() == 18);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    const Vec3 fi = sim.force(i);
    REQUIRE(norm(fi) > 0);
    CHECK(close(f[3 * i], fi.x, 1e-9));
    CHECK(close(f[3 * i + 1], fi.y, 1e-9));
    CHECK(close(f[3 * i + 2], fi.z, 1e-9));
  }
  const std::vector<double> w = array_of(t, "angular_velocity_rad_per_s"), v = array_of(t, "velocity_m_per_s");
  REQUIRE(w.size() == 18);
  REQUIRE(v.size() == 18);
  CHECK(norm(sim.angular_velocity(3)) > 0);  // the box slides past particle 3 and spins it
  for (int i = 0; i < 6; ++i) {
    CHECK(close(w[3 * i + 0], sim.angular_velocity(i).x, 1e-9));
    CHECK(close(w[3 * i + 2], sim.angular_velocity(i).z, 1e-9));
    CHECK(close(v[3 * i + 0], sim.velocity(i).x, 1e-9));
  }
  CHECK(array_of(t, "radius_m") == std::vector<double>(6, kR));
  CHECK(array_of(t, "fixed") == std::vector<double>{1, 1, 0, 0, 1, 1});
  CHECK(array_of(t, "intact_bonds") == std::vector<double>{1, 1, 0, 0, 1, 1});
  // cells: 6 particle vertices, then the bonds' lines
  CHECK(array_of(t, "bond_id") == std::vector<double>{-1, -1, -1, -1, -1, -1, 0, 1});
  // the stretched bond: tension positive, the bond law's k_n A delta (delta from the positions)
  const dem::BondParameters bp = tiny_bonds();
  const double area = std::numbers::pi * bp.radius * bp.radius;
  const double delta = (sim.position(1).x - sim.position(0).x) - kGap;
  REQUIRE(delta == doctest::Approx(2 * kPull * 20 * kDt).epsilon(1e-9));
  const std::vector<double> fn = array_of(t, "bond_normal_force_N");
  REQUIRE(fn.size() == 8);
  CHECK(fn[6] > 0);
  CHECK(close(fn[6], bp.normal_stiffness * area * delta, 1e-9));
  CHECK(close(fn[6], -sim.bond_normal_force(0), 1e-9));
  CHECK(std::vector<double>(fn.begin(), fn.begin() + 6) == std::vector<double>(6, 0.0));
  // bond 0 sees no shear motion: no shear force; its utilisation is the tensile stress over the
  // strength, S_n delta / sigma_c
  const std::vector<double> fs = array_of(t, "bond_shear_force_N"), u = array_of(t, "bond_utilisation");
  REQUIRE(fs.size() == 8);
  REQUIRE(u.size() == 8);
  CHECK(fs[6] == 0);
  CHECK(close(u[6], bp.normal_stiffness * delta / bp.critical_normal_stress, 1e-9));
  // bond 1, sheared by s: k_t A s (the bond turns by s / L = 1e-4 rad: second order, 1e-8), utilisation S_t s / tau_c
  const double shear = sim.position(5).y - sim.position(4).y;
  REQUIRE(shear == doctest::Approx(kPull * 20 * kDt).epsilon(1e-9));
  CHECK(close(fs[7], bp.tangential_stiffness * area * shear, 1e-6));
  CHECK(close(u[7], bp.tangential_stiffness * shear / bp.critical_tangential_stress, 1e-6));
  CHECK(std::abs(fn[7]) < 1e-3 * fs[7]);
  // with a Weibull strength factor w_b the utilisation is over that bond's strength, w_b sigma_c
  dem::BondParameters scattered = tiny_bonds();
  scattered.strength_weibull_modulus = 3;
  dem::Simulation sw = tiny_simulation(scattered);
  sw.run(20);
  REQUIRE(std::abs(sw.bond_strength_factor(0) - 1) > 1e-3);
  CHECK(close(sw.bond_utilisation(0), u[6] / sw.bond_strength_factor(0), 1e-9));
  // the bonded ends are held by the bond alone: their forces are the bond's, +x on 0, -x on 1
  CHECK(close(f[0], fn[6], 1e-9));
  CHECK(close(f[3], -fn[6], 1e-9));
  // a simulation not yet prepared is written too (no forces yet)
  const auto fresh = dir / "fresh.vtp";
  CHECK_NOTHROW(dem::write_vtp(tiny_simulation(), fresh));
  CHECK(array_of(slurp(fresh), "force_N") == std::vector<double>(18, 0.0));
  std::filesystem::remove_all(dir);
}

TEST_CASE("VTK walls: a plane as a square patch, a box as 6 outward faces, a mesh as its triangles, at their current positions") {
  dem::Simulation sim = tiny_simulation();
  sim.run(20);
  const auto dir = temp_dir("vtk_walls");
  const auto file = dir / "w.vtp";
  dem::write_walls_vtp(sim, file, 1);
  const std::string t = slurp(file);
  check_well_formed(t, file);
  CHECK(t.find("1 block- -moving box") != std::string::npos);  // the names, in a comment
  CHECK(attribute(t, "NumberOfPolys") == 1 + 6 + 2);
  CHECK(attribute(t, "NumberOfPoints") == 4 + 8 + 6);
  CHECK(array_of(t, "wall_id") == std::vector<double>{0, 1, 1, 1, 1, 1, 1, 2, 2});
  CHECK(array_of(t, "measured") == std::vector<double>{0, 1, 1, 1, 1, 1, 1, 0, 0});
  // the force on each wall, as the Simulation reports it, on each of its cells
  const std::vector<double> fw = array_of(t, "force_on_wall_N");
  REQUIRE(fw.size() == 27);
  REQUIRE(norm(sim.wall_state(0).force) > 0);
  REQUIRE(norm(sim.wall_state(1).force) > 0);
  const int wall_of[] = {0, 1, 1, 1, 1, 1, 1, 2, 2};
  for (int c = 0; c < 9; ++c) {
    const Vec3 ws = sim.wall_state(wall_of[c]).force;
    CHECK(close(fw[3 * c], ws.x, 1e-9));
    CHECK(close(fw[3 * c + 1], ws.y, 1e-9));
    CHECK(close(fw[3 * c + 2], ws.z, 1e-9));
  }
  // the points; the polygons' connectivity and offsets
  const std::size_t pa = t.find("<Points>");
  std::istringstream pin(t.substr(t.find('>', t.find("<DataArray", pa)) + 1));
  std::vector<Vec3> p(18);
  for (auto& q : p) pin >> q.x >> q.y >> q.z;
  REQUIRE(pin);
  const std::vector<double> conn = array_of(t, "connectivity"), offs = array_of(t, "offsets");
  CHECK(offs == std::vector<double>{4, 8, 12, 16, 20, 24, 28, 31, 34});
  REQUIRE(conn.size() == 34);
  // point k of cell c: cells 0-6 (the plane, the box) have 4 points, 7 and 8 (the triangles) 3
  auto corner = [&](int c, int k) {
    const int first = c <= 7 ? 4 * c : 28 + 3 * (c - 7);
    return p.at(static_cast<std::size_t>(conn.at(static_cast<std::size_t>(first + k))));
  };
  // plane: in z = 0, facing +z, around the particles (spanning their x and y)
  for (int k = 0; k < 4; ++k) CHECK(corner(0, k).z == 0);
  const Vec3 pn = cross(corner(0, 1) - corner(0, 0), corner(0, 2) - corner(0, 1));
  CHECK(pn.z > 0);
  for (int i = 0; i < static_cast<int>(sim.particle_count()); ++i) {
    CHECK(std::min(corner(0, 0).x, corner(0, 2).x) < sim.position(i).x);
    CHECK(std::max(corner(0, 0).x, corner(0, 2).x) > sim.position(i).x);
    CHECK(std::min(corner(0, 0).y, corner(0, 2).y) < sim.position(i).y);
    CHECK(std::max(corner(0, 0).y, corner(0, 2).y) > sim.position(i).y);
  }
  // box: moved with the wall (source: the wall's displacement), faces on its 6 sides facing out
  const dem::WallSpec& box = sim.wall_spec(1);
  const Vec3 centre = box.center + sim.wall_state(1).displacement;
  REQUIRE(sim.wall_state(1).displacement.z == doctest::Approx(20 * kDt * 0.2).epsilon(1e-9));
  std::vector<int> sides;
  for (int c = 1; c <= 6; ++c) {
    Vec3 mid;
    for (int k = 0; k < 4; ++k) mid += 0.25 * corner(c, k);
    const Vec3 out = mid - centre;  // from the centre to the face: half extent along one axis
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(out[a]) > std::abs(out[axis])) axis = a;
    CHECK(std::abs(out[axis]) == doctest::Approx(box.half_extents[axis]).epsilon(1e-9));
    sides.push_back(2 * axis + (out[axis] > 0));
    const Vec3 fnrm = cross(corner(c, 1) - corner(c, 0), corner(c, 2) - corner(c, 1));
    CHECK(dot(fnrm, out) > 0);
  }
  std::sort(sides.begin(), sides.end());
  CHECK(sides == std::vector<int>{0, 1, 2, 3, 4, 5});
  // mesh: its triangles as given (it does not move)
  CHECK(corner(7, 2).z == 10e-3);
  CHECK(corner(8, 0).x == 20e-3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("VTK series: particles.pvd and walls.pvd list every snapshot written so far with increasing times") {
  dem::Simulation sim = tiny_simulation();
  const auto dir = temp_dir("vtk_series");
  sim.time_step();  // prepared, as run() does: the first snapshot has the initial state's forces
  dem::VtkSeries series(dir, 1000.0, 1);  // nominal time = simulated time x 1000 (a speed scale)
  std::vector<double> expected;
  for (int k = 0; k < 3; ++k) {
    if (k > 0) sim.run(5 * k);
    series.write(sim);
    expected.push_back(sim.time() * 1000.0);
    // after each snapshot both collections are complete and valid (an interrupted run leaves them so)
    for (const char* stem : {"particles", "walls"}) {
      CAPTURE(stem);
      const auto pvd = dir / (std::string(stem) + ".pvd");
      const std::string t = slurp(pvd);
      check_well_formed(t, pvd);
      CHECK(t.find("<VTKFile type=\"Collection\"") != std::string::npos);
      const std::vector<double> times = pvd_times(t);
      REQUIRE(times.size() == expected.size());
      for (std::size_t q = 0; q < times.size(); ++q) {
        CHECK(close(times[q], expected[q], 1e-12));
        if (q > 0) CHECK(times[q] > times[q - 1]);
        CHECK(std::filesystem::exists(dir / fmt::format("{}_{:06d}.vtp", stem, q)));
      }
    }
  }
  CHECK(series.size() == 3);
  CHECK(expected.back() == doctest::Approx(15 * kDt * 1000.0).epsilon(1e-12));
  std::filesystem::remove_all(dir);
}

namespace {
struct Bounce {
  double v_out = 0, tc = 0, fmax = 0;
};
// an aluminium sphere (Chung & Ooi 2011 Test 2 material) dropped on z = 0: a plane or an STL square
Bounce drop(bool stl, const std::filesystem::path& stl_file) {
  const double nu = 0.33, G = 7.0e10 / (2 * (1 + nu)), rho = 2700, R = 0.01, v = 0.5;
  dem::SimulationOptions o;
  o.time_step = 2e-7;
  dem::Simulation sim(o);
  const int s = sim.add_material({"sphere", rho, G, nu});
  const int w = sim.add_material({"steel", 7800, 7.9e10, 0.3});
  sim.set_pair(s, w, {0.5, 0.3, 0.0});
  sim.add_particle({1e-3, 2e-3, R + 1e-6}, R, R, s, {0, 0, -v});
  dem::WallSpec wall;
  wall.material = w;
  if (stl) {
    wall.kind = dem::WallKind::mesh;
    wall.triangles = dem::read_stl(stl_file, 1e-3, false);
  } else {
    wall.kind = dem::WallKind::plane;
    wall.normal = {0, 0, 1};
  }
  sim.add_wall(wall);
  Bounce r;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const double overlap = R - sim.position(0).z;
    if (overlap > 0) r.tc += o.time_step;
    r.fmax = std::max(r.fmax, std::abs(sim.wall_state(0).force.z));
    if (overlap < 0 && sim.velocity(0).z > 0) break;
  }
  r.v_out = sim.velocity(0).z;
  return r;
}
}  // namespace

TEST_CASE("STL wall: a sphere dropped on an STL square rebounds as on the equivalent plane wall") {
  const auto dir = temp_dir("stl");
  const auto file = dir / "square.stl";
  {  // 100 x 100 mm square at z = 0, normal +z, two triangles (ASCII STL, mm)
    std::ofstream f(file);
    f << "solid square\n"
         "facet normal 0 0 1\nouter loop\nvertex -50 -50 0\nvertex 50 -50 0\nvertex 50 50 0\nendloop\nendfacet\n"
         "facet normal 0 0 1\nouter loop\nvertex -50 -50 0\nvertex 50 50 0\nvertex -50 50 0\nendloop\nendfacet\n"
         "endsolid square\n";
  }
  const Bounce p = drop(false, file), m = drop(true, file);
  REQUIRE(p.v_out > 0);
  // the restitution (0.5) the plane gives: the EDEM damping law, 1 % (as Chung & Ooi Test 3)
  CHECK(p.v_out / 0.5 == doctest::Approx(0.5).epsilon(0.01).scale(0));
  // an interior point of a flat triangle has the plane's overlap and normal: same bounce to rounding (1e-9)
  CHECK(m.v_out == doctest::Approx(p.v_out).epsilon(1e-9).scale(0));
  CHECK(m.tc == doctest::Approx(p.tc).epsilon(1e-9).scale(0));
  CHECK(m.fmax == doctest::Approx(p.fmax).epsilon(1e-9).scale(0));
  std::filesystem::remove_all(dir);
}

// A compression between two planes: the lower plate stands, the upper one moves down. A load cell
// under the fixed plate (measure on the lower plane) reads the same curve as one on the crosshead,
// within the inertia of the column; before this was built it read 0 N (its own velocity, 0, gave
// no direction) and 0 mm of travel. At 20 x the nominal speed the column is quasi-static; at 1000 x
// (the other tests' speed) the two ends differ by 2.2 N of a 3.8 N peak, and this test fails.
TEST_CASE("a measured wall that stands still reads the reaction along the moving wall's motion, and that wall's travel") {
  const std::string base = dem_test::short_straw("1", "0.3");
  const auto without_walls = base.substr(0, base.find("[[walls]]"));
  const auto tail = base.substr(base.find("[stop]"));
  const auto scenario = [&](bool measure_lower, bool lower_moves) {
    return without_walls + fmt::format(R"([[walls]]
name = "lower"
type = "plane"
material = "steel"
point_mm = [0, 0, -0.2]
normal = [0, 0, 1]
velocity_mm_min = [0, 0, {}]
measure = {}

[[walls]]
name = "upper"
type = "plane"
material = "steel"
point_mm = [0, 0, 6.5]
normal = [0, 0, -1]
velocity_mm_min = [0, 0, -240]
touch_particles = true
measure = {}

)", lower_moves ? "0.001" : "0", measure_lower, !measure_lower) + tail;
  };
  const std::string clamps = "[clamps]";
  const auto parse = [&](std::string text) {
    // no clamps: the column stands on the lower plate
    const auto c = text.find(clamps);
    text.erase(c, text.find("[[walls]]") - c);
    return dem::parse_scenario(text, "test.toml", {"simulation.speed_scale=20"});
  };
  // the test's speed and travel are the upper plate's (index 1) wherever the load cell sits
  CHECK(dem::travel_wall(parse(scenario(false, false))) == 1);
  CHECK(dem::travel_wall(parse(scenario(true, false))) == 1);
  CHECK(dem::travel_wall(parse(scenario(true, true))) == 0);  // a measured wall that moves is its own
  // a standing sensor with two walls moving: which one it follows is not guessed
  CHECK_THROWS_WITH_AS(dem::travel_wall(parse(scenario(true, false) + "[[walls]]\nname = \"platen\"\ntype = \"plane\"\n"
                                                                       "point_mm = [9, 0, 0]\nnormal = [-1, 0, 0]\nvelocity_mm_min = [-1, 0, 0]\n")),
                       doctest::Contains("wall 'lower' has measure = true and stands still, and walls 'upper' and 'platen' both move"),
                       dem::InputError);
  const dem::Result crosshead = dem::run(parse(scenario(false, false)));
  const dem::Result base_cell = dem::run(parse(scenario(true, false)));
  REQUIRE(crosshead.curve.force_N.size() == base_cell.curve.force_N.size());
  REQUIRE(crosshead.summary.peak_force_N > 1);
  // the same run: the same travel, the upper plate's, to the last sample
  CHECK(base_cell.curve.displacement_mm == crosshead.curve.displacement_mm);
  CHECK(base_cell.curve.displacement_mm.back() >= 0.3);
  // the reaction at the base equals the crosshead's resistance in quasi-static equilibrium (Newton's
  // third law on the column, its momentum steady): within 2 % of the peak over the curve's second
  // half, past the seating (measured 0.0074 N of 3.69 N, 0.2 %)
  const std::size_t n = crosshead.curve.force_N.size();
  double worst = 0;
  for (std::size_t k = n / 2; k < n; ++k) worst = std::max(worst, std::abs(base_cell.curve.force_N[k] - crosshead.curve.force_N[k]));
  MESSAGE("largest difference over the second half: " << worst << " N of a peak " << crosshead.summary.peak_force_N << " N");
  CHECK(worst < 0.02 * crosshead.summary.peak_force_N);
  CHECK(base_cell.summary.peak_force_N == doctest::Approx(crosshead.summary.peak_force_N).epsilon(0.02));
}

TEST_CASE("with no wall moving, a measured plane reads the push along its normal, and a measured box is refused, naming it") {
  std::string text = dem_test::short_straw("1", "0.3");
  const std::string v = "velocity_mm_min = [-240.0, 0.0, 0.0]\ntouch_particles = true\n";
  REQUIRE(text.find(v) != std::string::npos);
  text.replace(text.find(v), v.size(), "");  // the blade stands: nothing moves
  const dem::Scenario box = dem::parse_scenario(text, "fixed.toml", {"stop.max_steps=10", "stop.travel_mm=0"});
  CHECK(dem::travel_wall(box) == -1);
  CHECK_THROWS_WITH_AS(dem::run(box), doctest::Contains("fixed.toml: wall 'blade' has measure = true, but no wall moves"),
                       dem::InputError);
  // a floor at z = 0, inside the contact spheres of the straw's first layer (the column starts there):
  // the particles push it along -z, its normal is +z, and the curve reads that push as positive
  const std::string m = "measure = true\n";
  text.replace(text.find(m), m.size(), "");
  text.insert(text.find("[stop]"), "[[walls]]\nname = \"floor\"\ntype = \"plane\"\nmaterial = \"steel\"\nmeasure = true\n\n");
  const dem::Result r = dem::run(dem::parse_scenario(text, "fixed.toml", {"stop.max_steps=10", "stop.travel_mm=0"}));
  const auto& names = r.curve.extra_names;
  const auto z = static_cast<std::size_t>(std::find(names.begin(), names.end(), "force_z_N") - names.begin());
  REQUIRE(z < names.size());
  REQUIRE(r.curve.force_N.size() >= 2);
  CHECK(r.curve.force_N[0] > 0);
  for (std::size_t k = 0; k < r.curve.force_N.size(); ++k) {
    CHECK(r.curve.force_N[k] == -r.curve.extra[z][k]);  // the definition: the push against the normal
    CHECK(r.curve.displacement_mm[k] == 0);
  }
}
