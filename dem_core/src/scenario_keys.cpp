// The scenario reference (dem/scenario_keys.hpp). Units, defaults and limits are those of the
// reader in scenario.cpp; the reader checks every key it reads against this table, and the tests
// (tests/dem_scenario_keys.cpp) set every key here, check the literal defaults against what the
// reader does without the key, and compare docs/SCENARIO.md with scenario_keys_markdown().
// This file is left out of the engine's fingerprint (cmake/engine_fingerprint.cmake): nothing a
// simulation computes may depend on it. Keep it to the table and its look-ups, which only accept or
// refuse a key; a default, a limit or a law that changes a result belongs in scenario.cpp.
#include <dem/scenario_keys.hpp>

#include <fmt/format.h>

namespace dem {

const std::vector<ScenarioKey>& scenario_keys() {
  using K = KeyKind;
  static const std::vector<ScenarioKey> keys = {
      // the top level: the tables (the order is that of the "known:" list of an unknown table)
      {"", "simulation", K::table, "-", "optional", "time step, damping, gravity, speed and mass scaling, threads"},
      {"", "materials", K::table_array, "-", "required", "one entry per material (at least one)"},
      {"", "pairs", K::table_array, "-", "none",
       "interaction properties of a material pair; a pair not listed has restitution 0.5, static_friction 0.5, "
       "rolling_friction 0"},
      {"", "particles", K::table, "-", "required", "the particles: region, lattice or random packing, radii"},
      {"", "bonds", K::table, "-", "none (no bonds)", "the parallel bonds (Potyondy & Cundall 2004; EDEM's bonding model)"},
      {"", "clamps", K::table, "-", "none (nothing fixed)", "particles fixed at both ends of the specimen"},
      {"", "walls", K::table_array, "-", "none", "one entry per wall: plane, box or STL surface, with its motion"},
      {"", "stop", K::table, "-", "required", "when the run stops: travel_mm, force_drop_fraction or max_steps (at least one)"},
      {"", "output", K::table, "-", "optional", "how often curve.csv rows and VTK snapshots are taken"},
      {"", "quasi_static", K::table, "-", "optional", "the quasi-static criteria and `--check-quasi-static`'s rerun"},

      {"simulation", "time_step_s", K::number, "s", "0",
       "time step; 0: automatic (time_step_safety × the stable limit); one above the stable limit is refused"},
      {"simulation", "time_step_safety", K::number, "-", "0.3", "fraction of the stable limit the automatic step takes, in (0, 1]"},
      {"simulation", "allow_unstable_time_step", K::boolean, "-", "false", "diagnosis only: accept a time_step_s above the stable limit"},
      {"simulation", "local_damping", K::number, "-", "0", "Cundall's local (non-viscous) damping coefficient, in [0, 1)"},
      {"simulation", "gravity_m_s2", K::vec3, "m/s^2", "[0, 0, 0]", "gravitational acceleration"},
      {"simulation", "speed_scale", K::number, "-", "1",
       "> 0: walls move this many times their nominal velocity (quasi-static acceleration); viscous terms see the rates "
       "divided by it; the outputs' times are nominal (simulated time × speed_scale)"},
      {"simulation", "mass_scale", K::number, "-", "1", "> 0: inertial masses are this many times the physical ones"},
      {"simulation", "threads", K::integer, "-", "0", "OpenMP threads, >= 0; 0: OpenMP's default (`--threads` overrides)"},
      {"simulation", "skin_mm", K::number, "mm", "0", "Verlet skin of the neighbour lists, >= 0; 0: 0.3 × the smallest radius"},

      {"materials[]", "name", K::string, "-", "required", "the name pairs, particles and walls refer to"},
      {"materials[]", "density_kg_m3", K::number, "kg/m^3", "required",
       "> 0: particle density (for the particles' material replaced by the one particles.mass_per_length_g_mm gives)"},
      {"materials[]", "shear_modulus_Pa", K::number, "Pa", "required", "> 0: shear modulus G (Hertz-Mindlin contact)"},
      {"materials[]", "poisson_ratio", K::number, "-", "0.3", "Poisson's ratio, in (-1, 0.5)"},

      {"pairs[]", "materials", K::string_pair, "-", "required", "the two material names, e.g. [\"straw\", \"steel\"] (either order)"},
      {"pairs[]", "restitution", K::number, "-", "0.5", "coefficient of restitution, in (0, 1] (EDEM/Tsuji damping)"},
      {"pairs[]", "static_friction", K::number, "-", "0.5", "Coulomb friction coefficient, >= 0"},
      {"pairs[]", "rolling_friction", K::number, "-", "0", "rolling friction coefficient (constant directional torque), >= 0"},

      {"particles", "generator", K::string, "-", "hollow_cylinder",
       "the region filled: hollow_cylinder (axis z, from z = 0; the sphere centres lie in it), box or stl (whole spheres "
       "inside)"},
      {"particles", "packing", K::string, "-", "hcp", "hcp or sc (a lattice), or random (seeded random packing)"},
      {"particles", "material", K::string, "-", "the first material", "name of the particles' `[[materials]]` entry"},
      {"particles", "radius_mm", K::number, "mm", "0.35", "> 0: particle radius (mass, contacts)"},
      {"particles", "contact_radius_mm", K::number, "mm", "radius_mm",
       ">= radius_mm: bonds form between particles whose contact spheres (this radius) overlap"},
      {"particles", "spacing_mm", K::number, "mm", "0", "lattice spacing (centre distance), >= 2 × radius_mm; 0: 2 × radius_mm"},
      {"particles", "outer_diameter_mm", K::number, "mm", "3.98", "hollow_cylinder: outer diameter, > 0, of the lattice's sphere centres (the spheres reach a radius beyond)"},
      {"particles", "inner_diameter_mm", K::number, "mm", "1.98", "hollow_cylinder: inner diameter, >= 0 and below outer_diameter_mm, of the lattice's sphere centres"},
      {"particles", "length_mm", K::number, "mm", "80", "hollow_cylinder: length along z, at least one particle radius; the lattice's sphere centres run from z = 0 to the layer nearest it (sc: up to half a spacing beyond) or the last layer below it (hcp), so a wall at z = 0 cuts the first layer"},
      {"particles", "box_min_mm", K::vec3, "mm", "[0, 0, 0]", "box: lower corner (box_max_mm must exceed it on every axis)"},
      {"particles", "box_max_mm", K::vec3, "mm", "[0, 0, 0]", "box: upper corner"},
      {"particles", "stl", K::string, "-", "required for stl",
       "stl: the closed surface to fill, an STL file in mm, ASCII or binary (relative to the scenario's folder, checked when "
       "the scenario is read); each sphere lies wholly inside it, and one that the jitter would push through it keeps its "
       "lattice site, so the specimen is smaller than the surface by up to a lattice spacing each side (a 6.5 mm sphere "
       "filled with 0.3 mm spheres on hcp spans 6.0 mm): `calibrate simulate` prints the extent, to scale the surface or "
       "place the walls by"},
      {"particles", "count", K::integer, "-", "0", "random: number of spheres; 0: as many as fit"},
      {"particles", "seed", K::integer, "-", "1", "seed of the random packing and of the lattice jitter"},
      {"particles", "jitter_fraction", K::number, "-", "0",
       "lattice only: each site moved uniformly by up to this × radius_mm per axis (seeded), in [0, 0.5)"},
      {"particles", "mass_per_length_g_mm", K::number, "g/mm", "0",
       ">= 0: the particles' density is set so that they weigh this per length along z (length_mm for a hollow "
       "cylinder, else their extent in z); 0: density_kg_m3 as given"},

      {"bonds", "enabled", K::boolean, "-", "true", "false: no bonds although the table is there"},
      {"bonds", "formation_time_s", K::number, "s", "0", ">= 0: simulated time at which the bonds form"},
      {"bonds", "normal_stiffness_N_m3", K::number, "N/m^3", "1e10", "> 0: normal stiffness per unit area"},
      {"bonds", "tangential_stiffness_N_m3", K::number, "N/m^3", "1e10", "> 0: tangential (shear) stiffness per unit area"},
      {"bonds", "critical_normal_stress_Pa", K::number, "Pa", "1e12",
       "> 0: normal (tensile) strength; tension and bending stress above it break the bond"},
      {"bonds", "critical_tangential_stress_Pa", K::number, "Pa", "1e12",
       "> 0: tangential (shear) strength; shear and twisting stress above it break the bond"},
      {"bonds", "radius_mm", K::number, "mm", "0.5", "radius of the bonded disk (area, moments of inertia); where given, 0.01 to 100 x particles.radius_mm"},
      {"bonds", "strength_weibull_modulus", K::number, "-", "0",
       ">= 0: Weibull modulus of per-bond strength factors of mean 1; 0: all bonds equally strong"},
      {"bonds", "strength_seed", K::integer, "-", "1", ">= 0: seed of the strength factors"},
      {"bonds", "softening_ratio", K::number, "-", "0",
       ">= 0: linear softening past the strength until the elastic stress ratio reaches 1 + this; 0: brittle"},
      {"bonds", "rate_sensitivity", K::number, "-", "0",
       ">= 0: strength gain per decade of deformation rate above reference_rate_per_s; 0: off"},
      {"bonds", "reference_rate_per_s", K::number, "1/s", "1e-3", "> 0: the (physical) rate below which the strength is the static one"},
      {"bonds", "rate_filter_time_s", K::number, "s", "0.005", ">= 0: physical time constant of each bond's rate filter; 0: no filter"},
      {"bonds", "initial_overlap", K::string, "-", "unloaded",
       "a pair bonded in the generated packing while its spheres overlap: unloaded (at rest, its contact counted from there) or "
       "locked_in (the overlap's contact force acts from the start, held by the bond); bonds formed after the first step keep their "
       "pairs' contact force either way"},

      {"clamps", "axis", K::string, "-", "z", "x, y or z: the axis along which the ends lie"},
      {"clamps", "length_mm", K::number, "mm", "0",
       ">= 0: particles whose centres lie within this of either end are fixed; 0: none"},

      {"walls[]", "name", K::string, "-", "wall0, wall1, … (by position)", "for messages and `--set walls.NAME.key=value`"},
      {"walls[]", "type", K::string, "-", "plane", "plane, box (axis-aligned) or stl (a triangle mesh)"},
      {"walls[]", "material", K::string, "-", "the last material", "name of the wall's `[[materials]]` entry"},
      {"walls[]", "point_mm", K::vec3, "mm", "[0, 0, 0]", "plane: a point on the plane"},
      {"walls[]", "normal", K::vec3, "-", "[0, 0, 1]", "plane: its normal, towards the particles (non-zero, any length)"},
      {"walls[]", "center_mm", K::vec3, "mm", "[0, 0, 0]", "box: its centre"},
      {"walls[]", "half_extents_mm", K::vec3, "mm", "required for box", "box: half its size along x, y, z, each > 0"},
      {"walls[]", "stl", K::string, "-", "required for stl", "stl: the surface, an STL file in mm (relative to the scenario's folder)"},
      {"walls[]", "velocity_mm_min", K::vec3, "mm/min", "[0, 0, 0]",
       "nominal translation velocity (the test's speed; the simulation moves it speed_scale × faster)"},
      {"walls[]", "start_time_s", K::number, "s", "0", ">= 0: simulated time before which the wall is at rest"},
      {"walls[]", "measure", K::boolean, "-", "false", "the force sensor of curve.csv (one wall at most; if none is, the first moving wall); a sensor that stands "
       "still reads the reaction along the first moving wall's motion, and the curve's travel is that wall's"},
      {"walls[]", "touch_particles", K::boolean, "-", "false",
       "before the run, move the wall along its velocity until it just touches the particles (needs a velocity)"},

      {"stop", "travel_mm", K::number, "mm", "0", ">= 0: stop when the curve's travel (the measured wall's, or the first moving wall's where it stands) reaches this; 0: no limit"},
      {"stop", "force_drop_fraction", K::number, "-", "0",
       "stop past the peak once the force falls below this fraction of it, in [0, 1); 0: off"},
      {"stop", "min_peak_force_N", K::number, "N", "0", ">= 0: the drop rule applies only once the peak exceeds this"},
      {"stop", "max_steps", K::integer, "steps", "0", "stop after this many steps; 0: no limit"},
      {"stop", "max_estimated_steps", K::number, "steps", "2e6",
       ">= 0: refuse a test estimated to need more steps (a length in m where mm is meant); 0: no limit"},

      {"output", "curve_every_steps", K::integer, "steps", "50", ">= 1: steps between the rows of curve.csv"},
      {"output", "vtk_every_steps", K::integer, "steps", "0",
       ">= 0: with `--vtk`, steps between snapshots besides the first and the last; 0: those two only"},

      {"quasi_static", "max_kinetic_to_elastic", K::number, "-", "0.1",
       "> 0: largest kinetic / elastic energy, summed from half the peak's travel to the peak, of a quasi-static run"},
      {"quasi_static", "check_speed_factor", K::number, "-", "0.5", "in (0, 1): `--check-quasi-static` reruns at this × speed_scale"},
      {"quasi_static", "check_travel_factor", K::number, "-", "1.25",
       ">= 1: the rerun stops at this × the main run's displacement at peak; 0: the full travel"},
      {"quasi_static", "tolerance", K::number, "-", "0.05", "> 0: largest relative difference of the two runs' peak forces"},
  };
  return keys;
}

std::string scenario_table_of(const std::string& reader_path) {
  const auto open = reader_path.find('[');
  if (open == std::string::npos || reader_path.back() != ']') return reader_path;
  return reader_path.substr(0, open) + "[]";
}

const ScenarioKey* find_scenario_key(const std::string& table, const std::string& key) {
  const std::string t = scenario_table_of(table);
  for (const ScenarioKey& k : scenario_keys())
    if (k.table == t && k.key == key) return &k;
  return nullptr;
}

const char* key_kind_name(KeyKind kind) {
  switch (kind) {
    case KeyKind::number: return "number";
    case KeyKind::integer: return "integer";
    case KeyKind::boolean: return "bool";
    case KeyKind::string: return "string";
    case KeyKind::vec3: return "3-vector";
    case KeyKind::string_pair: return "2 strings";
    case KeyKind::table: return "table";
    case KeyKind::table_array: return "array of tables";
  }
  return "?";
}

namespace {
std::string cell(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '|') o += '\\';
    o += c;
  }
  return o;
}
std::string heading(const std::string& table) {
  if (table.empty()) return "Top level";
  if (table.size() > 2 && table.compare(table.size() - 2, 2, "[]") == 0)
    return fmt::format("`[[{}]]` (each entry)", table.substr(0, table.size() - 2));
  return fmt::format("`[{}]`", table);
}
}  // namespace

std::string scenario_keys_markdown() {
  std::string s;
  const std::string* group = nullptr;
  for (const ScenarioKey& k : scenario_keys()) {
    if (!group || *group != k.table) {
      group = &k.table;
      s += fmt::format("{}### {}\n\n| key | kind | unit | default | meaning |\n|---|---|---|---|---|\n", s.empty() ? "" : "\n",
                       heading(k.table));
    }
    s += fmt::format("| `{}` | {} | {} | {} | {} |\n", k.key, key_kind_name(k.kind), cell(k.unit), cell(k.default_value),
                     cell(k.meaning));
  }
  return s;
}

}  // namespace dem
