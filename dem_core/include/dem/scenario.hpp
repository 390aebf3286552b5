#pragma once
// A scenario: everything one DEM test needs, read from TOML. Keys carry their units in their
// names (radius_mm, velocity_mm_min, normal_stiffness_N_m3, ...); the struct holds SI values.
#include <dem/parameters.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dem {

struct PairSpec {
  std::string a, b;  // material names
  PairProperties props;
};

struct ParticleSpec {
  std::string generator = "hollow_cylinder";  // hollow_cylinder | box | stl
  std::string packing = "hcp";                // hcp | sc | random
  std::string material;
  double radius = 0.35e-3, contact_radius = 0.42e-3;
  double spacing = 0;  // lattice spacing, m; 0: two radii
  double outer_diameter = 3.98e-3, inner_diameter = 1.98e-3, length = 80e-3;  // hollow cylinder, axis z
  Vec3 box_min, box_max;                        // box
  std::filesystem::path stl;                    // stl (file in mm)
  std::size_t count = 0;                        // random: number of spheres (0: as many as fit)
  std::uint64_t seed = 1;
  double jitter_fraction = 0;                   // lattice sites moved uniformly by up to this x radius per axis (seeded; box: kept in the box); 0: none
  double mass_per_length = 0;                   // kg/m; > 0 calibrates the density to it (axis z)
};

struct BondSpec {
  bool enabled = false;
  double formation_time = 0;  // s
  BondParameters params;
};

struct ClampSpec {
  int axis = 2;         // 0 x, 1 y, 2 z
  double length = 0;    // m; particles whose centres are within this of either end are fixed
};

struct WallEntry {
  WallSpec spec;                    // SI, velocity = nominal velocity (before speed scaling)
  std::string material;
  std::filesystem::path stl;        // type = "stl" (file in mm)
  bool measure = false;             // the force sensor of the curve
  bool touch_particles = false;     // move the wall along its velocity until it touches the particles
};

struct StopSpec {
  double travel = 0;               // m of the measured wall; 0: no travel limit
  double force_drop_fraction = 0;  // stop when the force falls below this fraction of its peak
  double min_peak_force = 0.0;     // N, a peak must exceed this before the drop rule applies
  long max_steps = 0;              // 0: no limit
  // dem::run refuses a test estimated to need more steps than this (travel / (speed x dt)): a
  // length in m where mm is meant makes the step ~1000x smaller and the run hours long (the rice
  // straw shear needs ~5e3 steps, with radius_mm in m ~5e6, so 5e7 would not catch it); 0: no limit
  double max_estimated_steps = 2e6;
};

struct OutputSpec {
  long curve_every = 50;  // steps between curve samples
  long vtk_every = 0;     // steps between VTK snapshots (0: none)
};

struct QuasiStaticSpec {
  double max_kinetic_to_elastic = 0.1;  // kinetic / stored elastic energy around the peak
  double check_speed_factor = 0.5;      // --check-quasi-static reruns at this fraction of the speed
  double check_travel_factor = 1.25;    // ... only up to this x the main run's travel at peak (the peak is all it
                                        // compares); 0: the full travel
  double tolerance = 0.05;              // relative difference of the peak forces allowed
};

struct Scenario {
  std::string source;  // file name, for messages
  std::string time_step_origin;  // "file:line" or "file (--set)" of simulation.time_step_s, for messages
  SimulationOptions sim;
  std::vector<Material> materials;
  std::vector<PairSpec> pairs;
  ParticleSpec particles;
  BondSpec bonds;
  ClampSpec clamps;
  std::vector<WallEntry> walls;
  StopSpec stop;
  OutputSpec output;
  QuasiStaticSpec quasi_static;
};

// Reads a scenario; overrides are "dotted.key=value" (value in TOML syntax; bare words are
// strings; arrays of tables by index or by name: walls.blade.velocity_mm_min=[0,0,-240]).
// Throws InputError naming file, line and key for a syntax error, an unknown key, a wrong type or
// an invalid value; an override's error is named by `by`, who gave it ("--set", or e.g. "set by
// the config").
Scenario load_scenario(const std::filesystem::path& path, const std::vector<std::string>& overrides = {},
                       const std::string& by = "--set");
Scenario parse_scenario(const std::string& toml_text, const std::string& source_name,
                        const std::vector<std::string>& overrides = {},
                        const std::filesystem::path& base_dir = {}, const std::string& by = "--set");

}  // namespace dem
