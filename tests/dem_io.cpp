// The quasi-static check, VTK output and STL walls.
#include <dem/geometry.hpp>
#include <dem/simulation.hpp>

#include "dem_support.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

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
std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("demcal_test_" + name);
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
  CHECK(files(ro.vtk_dir) == std::vector<std::string>{"particles_000000.vtp", "particles_000001.vtp"});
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
  CHECK(static_cast<long>(files(ro.vtk_dir).size()) == 1 + on_stride + (rs.summary.steps % stride != 0 ? 1 : 0));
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
  for (const char* tag : {"VTKFile", "PolyData", "Piece", "PointData", "Points", "Verts", "Lines", "DataArray"}) {
    CAPTURE(tag);
    CHECK(count_of(t, std::string("<") + tag + ">") + count_of(t, std::string("<") + tag + " ") ==
          count_of(t, std::string("</") + tag + ">"));
  }
  CHECK(count_of(t, "<DataArray") == 8);  // radius, velocity, fixed; points; verts and lines: connectivity, offsets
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
