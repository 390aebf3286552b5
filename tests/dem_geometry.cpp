// dem/geometry.hpp: the distance to a triangle mesh and the STL fill, which keeps whole spheres
// inside the surface (particles.generator = "stl"). The shape is a regular octahedron,
// |x| + |y| + |z| <= R, whose distance from an interior point to its surface is analytic:
// (R - |x| - |y| - |z|) / sqrt(3), the distance to the nearest face plane (a convex solid).
#include <dem/geometry.hpp>
#include <dem/scenario.hpp>

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using dem::Vec3;
namespace fs = std::filesystem;

namespace {

// The octahedron of half-diagonal R (mm) as an ASCII STL, one triangle per octant.
std::string octahedron_stl(double R) {
  std::string s = "solid octahedron\n";
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1})
        s += fmt::format("facet normal {0} {1} {2}\nouter loop\nvertex {3} 0 0\nvertex 0 {4} 0\nvertex 0 0 {5}\nendloop\nendfacet\n",
                         sx, sy, sz, sx * R, sy * R, sz * R);
  return s + "endsolid octahedron\n";
}

double analytic_clearance(const Vec3& q, double R) {  // m, for q inside
  return (R - std::abs(q.x) - std::abs(q.y) - std::abs(q.z)) / std::sqrt(3.0);
}

constexpr double R_mm = 3.6, r_mm = 0.5, a_mm = 1.0;

struct Filled {
  fs::path dir;
  dem::Scenario scenario;
  std::vector<Vec3> centres;
};

// The octahedron filled by the scenario reader and builder, as `calibrate simulate` fills it; with
// `wall`, the same STL stands as a wall around the spheres.
Filled fill(const std::string& packing, double jitter, bool wall = false) {
  static int n = 0;
  Filled f;
  f.dir = fs::temp_directory_path() / fmt::format("demcal_geometry_{}_{}", ::getpid(), ++n);
  fs::create_directories(f.dir);
  std::ofstream(f.dir / "octahedron.stl") << octahedron_stl(R_mm);
  std::string text = fmt::format(R"([simulation]
threads = 1

[[materials]]
name = "grain"
density_kg_m3 = 1300
shear_modulus_Pa = 1e7
poisson_ratio = 0.3

[[materials]]
name = "steel"
density_kg_m3 = 7800
shear_modulus_Pa = 7.9e10
poisson_ratio = 0.3

[particles]
generator = "stl"
stl = "octahedron.stl"
packing = "{}"
material = "grain"
radius_mm = {}
spacing_mm = {}
jitter_fraction = {}
seed = 7

[stop]
travel_mm = 1.0
)",
                                 packing, r_mm, a_mm, jitter);
  if (wall)
    text += R"(
[[walls]]
name = "shell"
type = "stl"
stl = "octahedron.stl"
material = "steel"
measure = true
)";
  std::ofstream(f.dir / "scenario.toml") << text;
  f.scenario = dem::load_scenario(f.dir / "scenario.toml");
  const dem::Simulation sim = dem::build_simulation(f.scenario);
  for (std::size_t i = 0; i < sim.particle_count(); ++i) f.centres.push_back(sim.position(static_cast<int>(i)));
  return f;
}

// The simple cubic sites the fill starts from (lattice_fill from the bounds' corner plus a radius,
// in steps of the spacing) with the analytic clearance of a radius: an independent count.
int analytic_sc_count() {
  const double R = R_mm * 1e-3, r = r_mm * 1e-3, a = a_mm * 1e-3;
  int count = 0;
  for (int k = 0; -R + r + k * a <= R - r + 1e-12; ++k)
    for (int j = 0; -R + r + j * a <= R - r + 1e-12; ++j)
      for (int i = 0; -R + r + i * a <= R - r + 1e-12; ++i) {
        const Vec3 q{-R + r + i * a, -R + r + j * a, -R + r + k * a};
        if (std::abs(q.x) + std::abs(q.y) + std::abs(q.z) < R && analytic_clearance(q, R) >= r) ++count;
      }
  return count;
}

}  // namespace

TEST_CASE("distance_to_mesh: the octahedron's analytic distances") {
  std::vector<dem::Triangle> mesh;
  {
    const fs::path file = fs::temp_directory_path() / fmt::format("demcal_octahedron_{}.stl", ::getpid());
    std::ofstream(file) << octahedron_stl(4.0);
    mesh = dem::read_stl(file, 1e-3, true);
    fs::remove(file);
  }
  const double R = 4e-3;
  // interior points: the nearest face plane; outside beyond a vertex: the vertex (1e-12 relative:
  // round-off of the closest-point arithmetic)
  for (const Vec3 q : {Vec3{0, 0, 0}, Vec3{1e-3, 0.5e-3, 0.25e-3}, Vec3{-2e-3, 1e-3, -0.5e-3}}) {
    CAPTURE(q.x);
    CHECK(dem::distance_to_mesh(mesh, q) == doctest::Approx(analytic_clearance(q, R)).epsilon(1e-12));
    CHECK(dem::inside_mesh(mesh, q));
  }
  CHECK(dem::distance_to_mesh(mesh, {5e-3, 0, 0}) == doctest::Approx(1e-3).epsilon(1e-12));
  CHECK_FALSE(dem::inside_mesh(mesh, {5e-3, 0, 0}));
  CHECK(dem::sphere_inside_mesh(mesh, {1e-3, 0, 0}, 1e-3));         // clearance 3/sqrt(3) = 1.73 mm
  CHECK_FALSE(dem::sphere_inside_mesh(mesh, {1e-3, 0, 0}, 1.8e-3));  // the centre inside, the sphere not
}

TEST_CASE("the STL fill keeps whole spheres inside the surface") {
  const double R = R_mm * 1e-3, r = r_mm * 1e-3;
  SUBCASE("a simple cubic lattice: the sites with a radius of clearance, counted independently") {
    const Filled f = fill("sc", 0.0);
    // 26 sites; the fill before 2026-12-24 kept every site whose centre was inside: 63 here, the
    // worst reaching 0.33 mm out of the surface
    CHECK(static_cast<int>(f.centres.size()) == analytic_sc_count());
    REQUIRE(!f.centres.empty());
    for (const Vec3& q : f.centres) CHECK(analytic_clearance(q, R) >= r * (1 - 1e-9));
    fs::remove_all(f.dir);
  }
  SUBCASE("a jittered lattice: a sphere the jitter would push through the surface keeps its site") {
    const Filled sites = fill("sc", 0.0), f = fill("sc", 0.45);
    REQUIRE(f.centres.size() == sites.centres.size());  // the jitter moves spheres, it adds or drops none
    int moved = 0, kept = 0;
    for (std::size_t k = 0; k < f.centres.size(); ++k) {
      CHECK(analytic_clearance(f.centres[k], R) >= r * (1 - 1e-9));
      const Vec3 d = f.centres[k] - sites.centres[k];
      (dot(d, d) == 0 ? kept : moved) += 1;
    }
    // the premise that both branches ran: most spheres jittered, some held on their sites (here 24
    // and 2; the fill before jittered all 63, the worst reaching 0.62 mm out)
    CHECK(moved > kept);
    CHECK(kept > 0);
    fs::remove_all(sites.dir);
    fs::remove_all(f.dir);
  }
  SUBCASE("a random packing") {
    const Filled f = fill("random", 0.0);
    REQUIRE(f.centres.size() > 20);  // premise: the packing placed spheres
    for (const Vec3& q : f.centres) CHECK(analytic_clearance(q, R) >= r * (1 - 1e-9));
    fs::remove_all(f.dir);
  }
}

TEST_CASE("spheres filled into an STL surface that is also a wall start clear of it") {
  // an STL container filled with its own shape: no sphere may start pressed into the wall (with the
  // fill before 2026-12-24 the shell carried 5.9 N at the first step)
  Filled f = fill("hcp", 0.3, true);
  dem::Simulation sim = dem::build_simulation(f.scenario);
  REQUIRE(sim.particle_count() > 20);
  sim.run(1);
  CHECK(sim.wall_state(0).force.x == 0.0);
  CHECK(sim.wall_state(0).force.y == 0.0);
  CHECK(sim.wall_state(0).force.z == 0.0);
  fs::remove_all(f.dir);
}
