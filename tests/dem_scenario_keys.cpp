// The scenario reference (dem/scenario_keys.hpp) against the reader, the repository's scenarios,
// docs/SCENARIO.md and `calibrate simulate --list-keys`: a key the reader reads but the reference
// lacks is a std::logic_error, a key the reference lists but the reader refuses fails here, and so
// does a literal default the reader does not use or a doc that differs from the generated table.
#include <dem/scenario.hpp>
#include <dem/scenario_keys.hpp>
#include <dem/simulation.hpp>

#include "dem_support.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSource = DEMCAL_SOURCE_DIR;
const fs::path kCube = fs::path(DEMCAL_TEST_DATA) / "dem_cube.stl";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  REQUIRE_MESSAGE(in.good(), p.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// "" when the scenario reads, else "LOGIC: ..." (a key read but not in the reference) or the
// reader's message
std::string read_error(const std::string& text, const std::vector<std::string>& sets = {}, const fs::path& base_dir = {}) {
  try {
    (void)dem::parse_scenario(text, "test.toml", sets, base_dir);
  } catch (const std::logic_error& e) {
    return std::string("LOGIC: ") + e.what();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// a TOML value as text (strings quoted, arrays bracketed), for a --set override
std::string toml_text(const toml::node& n) {
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

// The dotted keys of a parameter set (bonds.radius_mm = 0.5 -> "bonds.radius_mm=0.5").
void flatten(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (auto&& [k, v] : t) {
    const std::string key = prefix + std::string(k.str());
    if (const toml::table* sub = v.as_table()) flatten(*sub, key + ".", out);
    else out.push_back(key + "=" + toml_text(v));
  }
}

// A straw with one wall of each type (the blade a box, a plane floor, a mesh) and every table.
std::string all_walls_straw() {
  return dem_test::short_straw("1", "0.5") + fmt::format(R"(
[[walls]]
name = "floor"
type = "plane"
material = "steel"
point_mm = [0.0, -5.0, 0.0]
normal = [0.0, 1.0, 0.0]

[[walls]]
name = "mesh"
type = "stl"
material = "steel"
stl = "{}"

[quasi_static]
tolerance = 0.05
)",
                                                          kCube.string());
}

// The --set path of a key: materials[] -> materials.0, walls[] -> the wall of that key's type.
std::string set_path(const dem::ScenarioKey& k, const std::string& plane, const std::string& box, const std::string& mesh) {
  if (k.table == "materials[]") return "materials.0." + k.key;
  if (k.table == "pairs[]") return "pairs.0." + k.key;
  if (k.table == "walls[]") {
    const std::string w = (k.key == "point_mm" || k.key == "normal" || k.key == "type") ? plane
                          : k.key == "stl"                                            ? mesh
                                                                                       : box;
    return "walls." + w + "." + k.key;
  }
  return k.table + "." + k.key;
}

// The default as a TOML value where it is one (0.3, 1e10, true, hcp, [0, 0, 1]); not for
// "required", "radius_mm", "the first material", ...
std::optional<std::string> literal_default(const dem::ScenarioKey& k) {
  const std::string& d = k.default_value;
  if (d.empty()) return std::nullopt;
  char* end = nullptr;
  switch (k.kind) {
    case dem::KeyKind::number:
      std::strtod(d.c_str(), &end);
      return *end == '\0' ? std::optional(d) : std::nullopt;
    case dem::KeyKind::integer:
      std::strtol(d.c_str(), &end, 10);
      return *end == '\0' ? std::optional(d) : std::nullopt;
    case dem::KeyKind::boolean: return d == "true" || d == "false" ? std::optional(d) : std::nullopt;
    case dem::KeyKind::vec3: return d.front() == '[' ? std::optional(d) : std::nullopt;
    case dem::KeyKind::string:
      if (d == "required" || d == "none" || d.find_first_not_of("abcdefghijklmnopqrstuvwxyz_") != std::string::npos) return std::nullopt;
      return "\"" + d + "\"";
    default: return std::nullopt;
  }
}

std::string v3(const dem::Vec3& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }

// Every value a scenario holds, as text: two scenarios that read the same describe the same.
std::string describe(const dem::Scenario& s) {
  std::string o;
  const auto& m = s.sim;
  o += fmt::format("sim {} {} {} {} {} {} {} {} {}\n", m.time_step, m.time_step_safety, m.allow_unstable_time_step, m.local_damping,
                   v3(m.gravity), m.speed_scale, m.mass_scale, m.threads, m.skin);
  for (const auto& x : s.materials) o += fmt::format("material {} {} {} {}\n", x.name, x.density, x.shear_modulus, x.poisson_ratio);
  for (const auto& p : s.pairs)
    o += fmt::format("pair {} {} {} {} {}\n", p.a, p.b, p.props.restitution, p.props.static_friction, p.props.rolling_friction);
  const auto& p = s.particles;
  o += fmt::format("particles {} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {}\n", p.generator, p.packing, p.material, p.radius,
                   p.contact_radius, p.spacing, p.outer_diameter, p.inner_diameter, p.length, v3(p.box_min), v3(p.box_max),
                   p.stl.string(), p.count, p.seed, p.jitter_fraction, p.mass_per_length);
  const auto& b = s.bonds.params;
  o += fmt::format("bonds {} {} {} {} {} {} {} {} {} {} {} {} {}\n", s.bonds.enabled, s.bonds.formation_time, b.normal_stiffness,
                   b.tangential_stiffness, b.critical_normal_stress, b.critical_tangential_stress, b.radius,
                   b.strength_weibull_modulus, b.strength_seed, b.softening_ratio, b.rate_sensitivity, b.reference_rate,
                   b.rate_filter_time);
  o += fmt::format("clamps {} {}\n", s.clamps.axis, s.clamps.length);
  for (const auto& w : s.walls)
    o += fmt::format("wall {} {} {} {} {} {} {} {} {} {} {} {}\n", w.spec.name, static_cast<int>(w.spec.kind), w.material,
                     v3(w.spec.point), v3(w.spec.normal), v3(w.spec.center), v3(w.spec.half_extents), w.stl.string(),
                     v3(w.spec.velocity), w.spec.start_time, w.measure, w.touch_particles);
  o += fmt::format("stop {} {} {} {} {}\n", s.stop.travel, s.stop.force_drop_fraction, s.stop.min_peak_force, s.stop.max_steps,
                   s.stop.max_estimated_steps);
  o += fmt::format("output {} {}\n", s.output.curve_every, s.output.vtk_every);
  const auto& q = s.quasi_static;
  o += fmt::format("quasi_static {} {} {} {}\n", q.max_kinetic_to_elastic, q.check_speed_factor, q.check_travel_factor, q.tolerance);
  return o;
}

struct Outcome {
  int exit_code = 0;
  std::string out, err;
};
Outcome cli(const std::string& args) {
  static int n = 0;
  const fs::path base = fs::temp_directory_path() / fmt::format("demcal_keys_{}_{}", ::getpid(), ++n);
  const std::string cmd = fmt::format("\"{}\" {} >\"{}.o\" 2>\"{}.e\" </dev/null", DEMCAL_CLI, args, base.string(), base.string());
  const int status = std::system(cmd.c_str());
  Outcome o{WEXITSTATUS(status), slurp(base.string() + ".o"), slurp(base.string() + ".e")};
  fs::remove(base.string() + ".o");
  fs::remove(base.string() + ".e");
  return o;
}

}  // namespace

TEST_CASE("the scenario reference: each key once, every table listed at the top level, array paths mapped") {
  std::set<std::pair<std::string, std::string>> seen;
  std::set<std::string> tables, top;
  for (const dem::ScenarioKey& k : dem::scenario_keys()) {
    CAPTURE(k.table);
    CAPTURE(k.key);
    CHECK(seen.insert({k.table, k.key}).second);
    CHECK_FALSE(k.unit.empty());
    CHECK_FALSE(k.default_value.empty());
    CHECK_FALSE(k.meaning.empty());
    CHECK(k.meaning.find('\n') == std::string::npos);
    if (k.table.empty()) {
      CHECK((k.kind == dem::KeyKind::table || k.kind == dem::KeyKind::table_array));
      top.insert(k.kind == dem::KeyKind::table_array ? k.key + "[]" : k.key);
    } else {
      tables.insert(k.table);
    }
  }
  CHECK(tables == top);  // every table has keys, and every table with keys is a top-level entry
  CHECK(dem::scenario_table_of("walls[3]") == "walls[]");
  CHECK(dem::scenario_table_of("materials[0]") == "materials[]");
  CHECK(dem::scenario_table_of("bonds") == "bonds");
  CHECK(dem::scenario_table_of("") == "");
  REQUIRE(dem::find_scenario_key("walls[12]", "half_extents_mm") != nullptr);
  CHECK(dem::find_scenario_key("walls[12]", "half_extents_mm")->unit == "mm");
  CHECK(dem::find_scenario_key("particles", "radius_m") == nullptr);
}

TEST_CASE("every scenario, calibration config and parameter set in the repository reads with its keys in the reference") {
  std::vector<fs::path> files;
  for (const fs::path& dir : {kSource / "examples", fs::path(DEMCAL_TEST_DATA)})
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<fs::path> scenarios, parameter_sets;
  int configs = 0;
  for (const fs::path& f : files) {
    CAPTURE(f.string());
    const toml::table t = toml::parse_file(f.string());
    if (t.contains("calibration")) {
      // what `calibrate run` puts to the scenario of a DEM evaluator: [fixed], each factor at its
      // low level and the noise seed key
      if (t["evaluator"]["kind"].value_or(std::string()) != "dem") continue;
      std::vector<std::string> sets;
      if (const toml::table* fixed = t["fixed"].as_table())
        for (auto&& [k, v] : *fixed) sets.push_back(std::string(k.str()) + "=" + toml_text(v));
      if (const toml::array* factors = t["factor"].as_array())
        for (const auto& fac : *factors)
          sets.push_back(fac.as_table()->get("key")->value<std::string>().value() + "=" + toml_text(*fac.as_table()->get("low")));
      if (auto seed_key = t["noise"]["seed_key"].value<std::string>()) sets.push_back(*seed_key + "=1");
      const fs::path scenario = f.parent_path() / *t["calibration"]["scenario"].value<std::string>();
      CAPTURE(scenario.string());
      CHECK(read_error(slurp(scenario), sets, scenario.parent_path()) == "");
      ++configs;
    } else if (t.contains("materials")) {
      CHECK(read_error(slurp(f), {}, f.parent_path()) == "");
      scenarios.push_back(f);
    } else {
      parameter_sets.push_back(f);
    }
  }
  CHECK(scenarios.size() >= 2);  // rice_straw/shear.toml, soil_aggregate/compression.toml
  CHECK(configs >= 3);           // rice_straw calibration and quick, soil_aggregate calibration
  CHECK(parameter_sets.size() >= 2);
  for (const fs::path& p : parameter_sets) {
    std::vector<std::string> sets;
    flatten(toml::parse_file(p.string()), "", sets);
    for (const fs::path& s : scenarios) {
      CAPTURE(p.string());
      CAPTURE(s.string());
      CHECK(read_error(slurp(s), sets, s.parent_path()) == "");
    }
  }
  // the scenarios of the tests' own sources (dem_support.hpp; dem_io.cpp adds [quasi_static])
  CHECK(read_error(dem_test::short_straw("2", "4.5")) == "");
  CHECK(read_error(dem_test::short_straw("1", "2.0") + "\n[quasi_static]\nmax_kinetic_to_elastic = 0.1\ncheck_speed_factor = 0.5\n"
                                                        "tolerance = 0.05\n") == "");
}

TEST_CASE("each wall type and particle generator reads its own keys, and the scenario builds") {
  const std::string straw = all_walls_straw();
  REQUIRE(read_error(straw) == "");
  const dem::Scenario s = dem::parse_scenario(straw, "test.toml");
  REQUIRE(s.walls.size() == 3);
  CHECK(s.walls[0].spec.kind == dem::WallKind::box);
  CHECK(s.walls[1].spec.kind == dem::WallKind::plane);
  CHECK(s.walls[1].spec.point.y == doctest::Approx(-5e-3));
  CHECK(s.walls[2].spec.kind == dem::WallKind::mesh);
  CHECK(dem::build_simulation(s).particle_count() > 0);
  // a key of another wall type is refused as unknown for this one
  CHECK(contains(read_error(straw, {"walls.floor.center_mm=[0,0,0]"}), "unknown key 'walls[1].center_mm'"));
  CHECK(contains(read_error(straw, {"walls.blade.normal=[0,0,1]"}), "unknown key 'walls[0].normal'"));
  CHECK(contains(read_error(straw, {"walls.mesh.point_mm=[0,0,0]"}), "unknown key 'walls[2].point_mm'"));
  // the particle generators: hollow cylinder (the straw), box, closed STL surface; lattices and a random packing
  const std::vector<std::vector<std::string>> generators = {
      {},
      {"particles.packing=\"random\"", "particles.count=50", "particles.seed=3"},
      {"particles.generator=\"box\"", "particles.box_min_mm=[-2.0,-2.0,0.0]", "particles.box_max_mm=[2.0,2.0,6.0]",
       "particles.packing=\"hcp\""},
      {"particles.generator=\"stl\"", "particles.stl=\"" + kCube.string() + "\"", "particles.radius_mm=0.5",
       "particles.contact_radius_mm=0.6", "particles.spacing_mm=1.0", "particles.jitter_fraction=0.01"},
  };
  for (const auto& sets : generators) {
    CAPTURE(sets.empty() ? std::string("hollow_cylinder") : sets.front());
    REQUIRE(read_error(straw, sets) == "");
    const dem::Scenario g = dem::parse_scenario(straw, "test.toml", sets);
    CHECK(dem::build_simulation(g).particle_count() > 0);
  }
  CHECK(contains(read_error(straw, {"particles.generator=\"stl\""}), "needs stl"));
}

TEST_CASE("every key of the reference is accepted by the reader") {
  const std::string straw = all_walls_straw();
  REQUIRE(read_error(straw) == "");
  // where the default is no valid value here (required, derived, or 0 where the scenario needs one)
  const std::map<std::string, std::string> value = {
      {"materials[].name", "\"straw\""},
      {"materials[].density_kg_m3", "227"},
      {"materials[].shear_modulus_Pa", "1e6"},
      {"pairs[].materials", "[\"straw\", \"steel\"]"},
      {"particles.material", "\"straw\""},
      {"particles.contact_radius_mm", "0.42"},
      {"particles.stl", "\"" + kCube.string() + "\""},
      {"walls[].name", "\"blade\""},
      {"walls[].material", "\"steel\""},
      {"walls[].half_extents_mm", "[2.0, 4.0, 0.5]"},
      {"walls[].stl", "\"" + kCube.string() + "\""},
      {"stop.travel_mm", "0.5"},
  };
  int checked = 0;
  for (const dem::ScenarioKey& k : dem::scenario_keys()) {
    if (k.kind == dem::KeyKind::table || k.kind == dem::KeyKind::table_array) continue;
    const std::string id = k.table + "." + k.key;
    const auto v = value.count(id) ? std::optional(value.at(id)) : literal_default(k);
    CAPTURE(id);
    REQUIRE_MESSAGE(v.has_value(), "no valid value for this key: add one to the test's map");
    const std::string set = set_path(k, "floor", "blade", "mesh") + "=" + *v;
    CAPTURE(set);
    const std::string e = read_error(straw, {set});
    CHECK(e == "");
    CHECK_FALSE(contains(e, "unknown key"));
    ++checked;
  }
  CHECK(checked > 60);
  // and a key that is not in the reference is refused, naming it
  CHECK(contains(read_error(straw, {"bonds.radius_m=0.5"}), "unknown key 'bonds.radius_m'"));
  CHECK(contains(read_error(straw, {"walls.floor.velocity_m_s=[0,0,1]"}), "unknown key 'walls[1].velocity_m_s'"));
}

TEST_CASE("the reference's literal defaults are what the reader takes without the key") {
  // every optional table there with only what is required, so that a key can be added to it
  const std::string bare = R"([simulation]
[[materials]]
name = "a"
density_kg_m3 = 1000
shear_modulus_Pa = 1e6
[[pairs]]
materials = ["a", "a"]
[particles]
[bonds]
[clamps]
[[walls]]
name = "p"
[[walls]]
name = "b"
type = "box"
half_extents_mm = [1.0, 1.0, 1.0]
[stop]
max_steps = 1
[output]
[quasi_static]
)";
  REQUIRE(read_error(bare) == "");
  const std::string without = describe(dem::parse_scenario(bare, "test.toml"));
  const std::set<std::string> set_in_bare = {"stop.max_steps"};
  int checked = 0;
  for (const dem::ScenarioKey& k : dem::scenario_keys()) {
    const std::string id = k.table + "." + k.key;
    const auto d = literal_default(k);
    if (!d || set_in_bare.count(id)) continue;
    const std::string set = set_path(k, "p", "b", "") + "=" + *d;
    CAPTURE(set);
    REQUIRE(read_error(bare, {set}) == "");
    CHECK(describe(dem::parse_scenario(bare, "test.toml", {set})) == without);
    ++checked;
  }
  CHECK(checked > 50);
}

TEST_CASE("docs/SCENARIO.md holds the generated key table") {
  const std::string doc = slurp(kSource / "docs" / "SCENARIO.md");
  const std::string begin = "<!-- BEGIN calibrate simulate --list-keys -->\n", end = "<!-- END calibrate simulate --list-keys -->";
  const auto b = doc.find(begin), e = doc.find(end);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  REQUIRE(b < e);
  const std::string table = doc.substr(b + begin.size(), e - b - begin.size());
  // the block is pasted from `calibrate simulate --list-keys > ...`: regenerate it where this fails
  CHECK(table == dem::scenario_keys_markdown());
  // every key appears once as a row of its table
  for (const dem::ScenarioKey& k : dem::scenario_keys()) {
    CAPTURE(k.key);
    CHECK(contains(table, "| `" + k.key + "` | " + dem::key_kind_name(k.kind) + " |"));
  }
}

TEST_CASE("calibrate simulate --list-keys prints the reference without a scenario, other errors unchanged") {
  const Outcome o = cli("simulate --list-keys");
  CHECK(o.exit_code == 0);
  CHECK(o.err == "");
  CHECK(o.out == dem::scenario_keys_markdown());
  const Outcome no_scenario = cli("simulate --out /tmp/x");
  CHECK(no_scenario.exit_code != 0);
  CHECK(contains(no_scenario.err, "scenario is required"));
  const Outcome no_out = cli("simulate \"" + (kSource / "examples" / "rice_straw" / "shear.toml").string() + "\"");
  CHECK(no_out.exit_code != 0);
  CHECK(contains(no_out.err, "--out is required"));
  CHECK(contains(cli("simulate --help").out, "--list-keys"));
}
