#pragma once
// Particle generators and STL input. Lengths in metres.
#include <dem/simulation.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace dem {

enum class Lattice { simple_cubic, hexagonal_close_packed };
Lattice parse_lattice(const std::string& name);  // "sc" | "hcp"

// Sites of a lattice with the given spacing whose centres lie in the hollow cylinder
// inner_radius <= r <= outer_radius, 0 <= z <= length (axis z). The site order and offsets are
// those of shared/peers/yade_straw_bench.py, so both engines build the same straw.
std::vector<Vec3> hollow_cylinder_lattice(double outer_radius, double inner_radius, double length, double spacing,
                                          Lattice lattice);
// Lattice sites whose centres lie inside `inside`, within the box [lo, hi].
std::vector<Vec3> lattice_fill(const Vec3& lo, const Vec3& hi, double spacing, Lattice lattice,
                               const std::function<bool(const Vec3&)>& inside);
// Seeded random sequential addition of non-overlapping spheres of one radius whose centres lie
// inside `inside` (which is to keep them clear of the region's boundary: the callers' predicates
// test the whole sphere). Stops after `count` spheres (0: as many as fit) or after max_failures misses in a row.
std::vector<Vec3> random_packing(const Vec3& lo, const Vec3& hi, double radius, std::size_t count, std::uint64_t seed,
                                 const std::function<bool(const Vec3&)>& inside, std::size_t max_failures = 20000);

// Moves every site by an independent uniform offset in [-amplitude, amplitude] per axis, drawn from
// `seed` (a seeded perturbation of a lattice: packing scatter with the lattice's bond topology).
// amplitude 0 leaves the sites untouched.
void jitter_sites(std::vector<Vec3>& sites, double amplitude, std::uint64_t seed);

// ASCII or binary STL; `scale` converts file units to metres. Throws InputError for a file that
// is unreadable, empty, or not a closed (watertight) surface.
std::vector<Triangle> read_stl(const std::filesystem::path& path, double scale, bool require_closed);
bool inside_mesh(const std::vector<Triangle>& mesh, const Vec3& p);  // ray-parity test
// The distance from p to the nearest point of any triangle (Ericson's closest point, every triangle).
double distance_to_mesh(const std::vector<Triangle>& mesh, const Vec3& p);
// Whether a sphere of `radius` centred at p lies wholly inside the closed mesh: its centre inside,
// no triangle nearer than `radius`. The STL fill keeps its spheres so, as the box fill keeps them in
// the box (with the centre alone inside, tests/dem_geometry.cpp's octahedron took 63 spheres for 26,
// the worst reaching 0.33 mm out of the surface).
bool sphere_inside_mesh(const std::vector<Triangle>& mesh, const Vec3& p, double radius);
void mesh_bounds(const std::vector<Triangle>& mesh, Vec3& lo, Vec3& hi);

}  // namespace dem
