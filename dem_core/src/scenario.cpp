// TOML scenario reader: every key is read through a Reader that remembers what it used, so an
// unknown key is an error that names it and its line. Every key read must be in the reference
// (dem/scenario_keys.hpp) with the kind it is read as: a key read but not documented is a
// programming error (std::logic_error), so the reference cannot drift from the reader.
#include <dem/scenario.hpp>
#include <dem/scenario_keys.hpp>

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace dem {
namespace {

// A value given over the file has no line: it is named by who gave it (`by`: "--set" for the
// command line, "set by the config" where a calibration config's factor or [fixed] value is tried).
std::string where(const std::string& src, const toml::node* n, const std::string& by) {
  if (n && n->source().begin.line > 0) return fmt::format("{}:{}", src, n->source().begin.line);
  return fmt::format("{} ({})", src, by);
}

class Reader {
 public:
  Reader(const toml::table& t, std::string path, const std::string& src, const std::string& by)
      : t_(t), path_(std::move(path)), src_(src), by_(by) {}

  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    throw InputError(fmt::format("{}: key '{}': {}", where(src_, t_.get(key) ? t_.get(key) : &t_, by_), full(key), msg));
  }
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const toml::node* get(const std::string& key, KeyKind kind) {
    documented(key, &kind);
    used_.insert(key);
    return t_.get(key);
  }
  bool has(const std::string& key) const {
    documented(key, nullptr);
    return t_.contains(key);
  }
  double num(const std::string& key, double def) {
    const toml::node* n = get(key, KeyKind::number);
    if (!n) return def;
    if (auto v = n->value<double>()) return *v;
    fail(key, "expected a number");
  }
  // a number that must be > 0 (or >= 0)
  double positive(const std::string& key, double def, bool allow_zero = false) {
    const double v = num(key, def);
    if (allow_zero ? !(v >= 0) : !(v > 0)) fail(key, fmt::format("must be {} 0 (got {})", allow_zero ? ">=" : ">", v));
    return v;
  }
  long integer(const std::string& key, long def) {
    const toml::node* n = get(key, KeyKind::integer);
    if (!n) return def;
    if (auto v = n->value<int64_t>()) return static_cast<long>(*v);
    fail(key, "expected an integer");
  }
  bool boolean(const std::string& key, bool def) {
    const toml::node* n = get(key, KeyKind::boolean);
    if (!n) return def;
    if (auto v = n->value<bool>()) return *v;
    fail(key, "expected true or false");
  }
  std::string str(const std::string& key, const std::string& def) {
    const toml::node* n = get(key, KeyKind::string);
    if (!n) return def;
    if (auto v = n->value<std::string>()) return *v;
    fail(key, "expected a string");
  }
  Vec3 vec3(const std::string& key, Vec3 def, double scale = 1.0) {
    const toml::node* n = get(key, KeyKind::vec3);
    if (!n) return def;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(key, "expected an array of 3 numbers");
    double v[3];
    for (int k = 0; k < 3; ++k) {
      auto x = (*a)[k].value<double>();
      if (!x) fail(key, "expected an array of 3 numbers");
      v[k] = *x * scale;
    }
    return {v[0], v[1], v[2]};
  }
  const toml::table* table(const std::string& key) {
    const toml::node* n = get(key, KeyKind::table);
    if (!n) return nullptr;
    if (!n->as_table()) fail(key, "expected a table");
    return n->as_table();
  }
  const toml::array* array_of_tables(const std::string& key) {
    const toml::node* n = get(key, KeyKind::table_array);
    if (!n) return nullptr;
    const toml::array* a = n->as_array();
    if (!a) fail(key, fmt::format("expected an array of tables ([[{}]])", key));
    for (const auto& e : *a)
      if (!e.as_table()) fail(key, fmt::format("expected an array of tables ([[{}]])", key));
    return a;
  }
  void finish() const {
    for (auto&& [k, v] : t_) {
      const std::string key(k.str());
      if (!used_.count(key))
        throw InputError(fmt::format("{}: unknown key '{}'", where(src_, &v, by_), full(key)));
    }
  }
  const std::string& src() const { return src_; }

 private:
  // the reference's entry for key in this reader's table ("walls[3]" -> "walls[]"), of that kind
  void documented(const std::string& key, const KeyKind* kind) const {
    const std::string table = scenario_table_of(path_);
    const std::string shown = table.empty() ? key : table + "." + key;
    const ScenarioKey* k = find_scenario_key(table, key);
    if (!k)
      throw std::logic_error(fmt::format("scenario key '{}' is read but not in the reference dem::scenario_keys() "
                                         "(dem_core/src/scenario_keys.cpp)",
                                         shown));
    if (kind && k->kind != *kind)
      throw std::logic_error(fmt::format("scenario key '{}' is read as {} but documented as {} in dem::scenario_keys()", shown,
                                         key_kind_name(*kind), key_kind_name(k->kind)));
  }

  const toml::table& t_;
  std::string path_;
  const std::string& src_;
  const std::string& by_;
  std::set<std::string> used_;
};

void apply_override(toml::table& root, const std::string& ov, const std::string& by) {
  const auto eq = ov.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError(fmt::format("'{}' ({}): expected key=value", ov, by));
  const std::string key = ov.substr(0, eq), value = ov.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};  // a bare word: a string
  }
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  toml::node* cur = &root;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const std::string& p = parts[k];
    const bool last = k + 1 == parts.size();
    if (toml::table* t = cur->as_table()) {
      if (last) {
        t->insert_or_assign(p, *parsed.get("v"));
        return;
      }
      if (!t->contains(p)) t->insert(p, toml::table{});
      cur = t->get(p);
    } else if (toml::array* a = cur->as_array()) {
      toml::node* next = nullptr;
      bool digits = !p.empty() && p.find_first_not_of("0123456789") == std::string::npos;
      if (digits && std::stoul(p) < a->size()) next = a->get(std::stoul(p));
      for (auto& e : *a)
        if (!next && e.as_table() && e.as_table()->get("name") && e.as_table()->get("name")->value<std::string>() == p) next = &e;
      if (!next || last) throw InputError(fmt::format("'{}' ({}): no entry '{}' in that array", ov, by, p));
      cur = next;
    } else {
      throw InputError(fmt::format("'{}' ({}): '{}' is not a table", ov, by, p));
    }
  }
}

// An STL surface named by the scenario must be there when it is read, not when the first run
// builds the specimen: a misspelt name failed every evaluation of a calibration, named by its path
// alone (helper-51's walk-through).
void stl_readable(Reader& r, const std::filesystem::path& stl) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(stl, ec)) return;
  const bool relative = std::filesystem::path(r.str("stl", "")).is_relative();
  r.fail("stl", fmt::format("no such file: {}{}", stl.string(), relative ? " (a relative path is taken from the scenario file's folder)" : ""));
}

int axis_of(Reader& r, const std::string& key, const std::string& def) {
  const std::string a = r.str(key, def);
  if (a == "x") return 0;
  if (a == "y") return 1;
  if (a == "z") return 2;
  r.fail(key, fmt::format("expected x, y or z (got '{}')", a));
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& src, const std::vector<std::string>& overrides,
                        const std::filesystem::path& base_dir, const std::string& by) {
  toml::table root;
  try {
    root = toml::parse(text, src);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: TOML syntax error: {}", src, e.source().begin.line, e.description()));
  }
  for (const auto& ov : overrides) apply_override(root, ov, by);
  auto path_of = [&](const std::string& p) {
    std::filesystem::path q(p);
    return q.is_absolute() || base_dir.empty() ? q : base_dir / q;
  };

  Scenario s;
  s.source = src;
  // A calibration config given where a scenario is expected would otherwise fail on its first
  // missing scenario table ("no [[materials]] defined"), which does not say what the file is.
  for (const auto& [mark, shown] : {std::pair{"calibration", "[calibration]"}, std::pair{"factor", "[[factor]]"}})
    if (root.contains(mark))
      throw InputError(fmt::format("{} is a calibration config (it has {}); run it with `calibrate run`, or simulate its "
                                   "scenario (calibration.scenario = ...)",
                                   src, shown));
  // Unknown top-level names first: a misspelt table ([stopping], [[xmaterials]]) would otherwise be
  // reported by its consequence (a required table missing) instead of by its name and line.
  {
    std::string list;  // the top-level tables of the reference, in its order
    for (const ScenarioKey& k : scenario_keys())
      if (k.table.empty()) list += (list.empty() ? "" : ", ") + k.key;
    for (auto&& [k, v] : root) {
      const std::string key(k.str());
      if (!find_scenario_key("", key))
        throw InputError(fmt::format("{}: unknown {} '{}' (known: {})", where(src, &v, by), v.is_table() || v.is_array() ? "table" : "key",
                                     key, list));
    }
  }
  Reader top(root, "", src, by);
  if (const toml::table* t = top.table("simulation")) {
    Reader r(*t, "simulation", src, by);
    s.sim.time_step = r.positive("time_step_s", 0.0, true);
    // the stable limit is only known once the model is built (dem::run), whose refusal of an
    // override above it must still name the key and where its value came from
    if (r.has("time_step_s")) s.time_step_origin = where(src, t->get("time_step_s"), by);
    s.sim.time_step_safety = r.num("time_step_safety", s.sim.time_step_safety);
    if (!(s.sim.time_step_safety > 0 && s.sim.time_step_safety <= 1)) r.fail("time_step_safety", "must be in (0, 1]");
    s.sim.allow_unstable_time_step = r.boolean("allow_unstable_time_step", false);
    s.sim.local_damping = r.num("local_damping", 0.0);
    if (!(s.sim.local_damping >= 0 && s.sim.local_damping < 1)) r.fail("local_damping", "must be in [0, 1)");
    s.sim.gravity = r.vec3("gravity_m_s2", {});
    s.sim.speed_scale = r.positive("speed_scale", 1.0);
    s.sim.mass_scale = r.positive("mass_scale", 1.0);
    s.sim.threads = static_cast<int>(r.integer("threads", 0));
    if (s.sim.threads < 0) r.fail("threads", "must be >= 0");
    s.sim.skin = r.positive("skin_mm", 0.0, true) * 1e-3;
    r.finish();
  }
  if (const toml::array* a = top.array_of_tables("materials")) {
    for (std::size_t k = 0; k < a->size(); ++k) {
      Reader r(*a->get(k)->as_table(), fmt::format("materials[{}]", k), src, by);
      Material m;
      m.name = r.str("name", "");
      if (m.name.empty()) r.fail("name", "every material needs a name");
      m.density = r.positive("density_kg_m3", 0.0);
      m.shear_modulus = r.positive("shear_modulus_Pa", 0.0);
      m.poisson_ratio = r.num("poisson_ratio", 0.3);
      if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5)) r.fail("poisson_ratio", fmt::format("must be in (-1, 0.5) (got {})", m.poisson_ratio));
      r.finish();
      s.materials.push_back(m);
    }
  }
  if (s.materials.empty()) throw InputError(fmt::format("{}: no [[materials]] defined", src));
  auto known = [&](const std::string& nm) {
    for (const auto& m : s.materials)
      if (m.name == nm) return true;
    return false;
  };
  if (const toml::array* a = top.array_of_tables("pairs")) {
    for (std::size_t k = 0; k < a->size(); ++k) {
      Reader r(*a->get(k)->as_table(), fmt::format("pairs[{}]", k), src, by);
      PairSpec p;
      const toml::node* mn = r.get("materials", KeyKind::string_pair);
      const toml::array* ma = mn ? mn->as_array() : nullptr;
      if (!ma || ma->size() != 2 || !(*ma)[0].value<std::string>() || !(*ma)[1].value<std::string>())
        r.fail("materials", "expected two material names");
      p.a = *(*ma)[0].value<std::string>();
      p.b = *(*ma)[1].value<std::string>();
      if (!known(p.a) || !known(p.b)) r.fail("materials", fmt::format("unknown material in ['{}', '{}']", p.a, p.b));
      p.props.restitution = r.num("restitution", 0.5);
      if (!(p.props.restitution > 0 && p.props.restitution <= 1)) r.fail("restitution", fmt::format("must be in (0, 1] (got {})", p.props.restitution));
      p.props.static_friction = r.positive("static_friction", 0.5, true);
      p.props.rolling_friction = r.positive("rolling_friction", 0.0, true);
      r.finish();
      s.pairs.push_back(p);
    }
  }
  if (const toml::table* t = top.table("particles")) {
    Reader r(*t, "particles", src, by);
    ParticleSpec& p = s.particles;
    p.generator = r.str("generator", p.generator);
    if (p.generator != "hollow_cylinder" && p.generator != "box" && p.generator != "stl")
      r.fail("generator", fmt::format("expected hollow_cylinder, box or stl (got '{}')", p.generator));
    p.packing = r.str("packing", p.packing);
    if (p.packing != "hcp" && p.packing != "sc" && p.packing != "random")
      r.fail("packing", fmt::format("expected hcp, sc or random (got '{}')", p.packing));
    p.material = r.str("material", s.materials.front().name);
    if (!known(p.material)) r.fail("material", fmt::format("unknown material '{}'", p.material));
    p.radius = r.positive("radius_mm", p.radius * 1e3) * 1e-3;
    p.contact_radius = r.positive("contact_radius_mm", p.radius * 1e3) * 1e-3;
    if (p.contact_radius < p.radius) r.fail("contact_radius_mm", "must be >= radius_mm");
    p.spacing = r.positive("spacing_mm", 0.0, true) * 1e-3;
    p.outer_diameter = r.positive("outer_diameter_mm", p.outer_diameter * 1e3) * 1e-3;
    p.inner_diameter = r.positive("inner_diameter_mm", p.inner_diameter * 1e3, true) * 1e-3;
    if (p.inner_diameter >= p.outer_diameter) r.fail("inner_diameter_mm", "must be smaller than outer_diameter_mm");
    p.length = r.positive("length_mm", p.length * 1e3) * 1e-3;
    // a straw shorter than one particle radius is a length in m (0.016 for 16 mm): a lattice
    // gives it one ring of spheres (geometry.cpp: sc has round(L / 2r) = 0 layers above z = 0,
    // hcp int(L / 1.63 r) = 0) and the blade a path with none in it; a random packing, which
    // needs r <= z <= L - r, none at all. Only a length the scenario gives is checked.
    if (p.generator == "hollow_cylinder" && r.has("length_mm") && p.length < p.radius)
      r.fail("length_mm", fmt::format("{:g} mm is shorter than one particle radius ({:g} mm), which leaves one ring of spheres: a length "
                                      "in m where mm is meant?", p.length * 1e3, p.radius * 1e3));
    p.box_min = r.vec3("box_min_mm", {}, 1e-3);
    p.box_max = r.vec3("box_max_mm", {}, 1e-3);
    if (r.has("stl")) p.stl = path_of(r.str("stl", ""));
    if (p.generator == "stl" && p.stl.empty()) r.fail("stl", "generator = \"stl\" needs stl = \"file.stl\"");
    if (p.generator == "stl") stl_readable(r, p.stl);
    p.count = static_cast<std::size_t>(std::max(0L, r.integer("count", 0)));
    const long packing_seed = r.integer("seed", 1);
    if (packing_seed < 0) r.fail("seed", fmt::format("must be >= 0 (got {})", packing_seed));  // not wrapped to 2^64 - 1
    p.seed = static_cast<std::uint64_t>(packing_seed);
    p.jitter_fraction = r.positive("jitter_fraction", 0.0, true);
    if (p.jitter_fraction >= 0.5) r.fail("jitter_fraction", fmt::format("must be below 0.5 (got {})", p.jitter_fraction));
    if (p.jitter_fraction > 0 && p.packing == "random") r.fail("jitter_fraction", "perturbs a lattice (hcp or sc), not a random packing");
    p.mass_per_length = r.positive("mass_per_length_g_mm", 0.0, true);  // g/mm == kg/m
    r.finish();
  } else {
    throw InputError(fmt::format("{}: no [particles] table", src));
  }
  if (const toml::table* t = top.table("bonds")) {
    Reader r(*t, "bonds", src, by);
    BondSpec& b = s.bonds;
    b.enabled = r.boolean("enabled", true);
    b.formation_time = r.positive("formation_time_s", 0.0, true);
    b.params.normal_stiffness = r.positive("normal_stiffness_N_m3", b.params.normal_stiffness);
    b.params.tangential_stiffness = r.positive("tangential_stiffness_N_m3", b.params.tangential_stiffness);
    b.params.critical_normal_stress = r.positive("critical_normal_stress_Pa", b.params.critical_normal_stress);
    b.params.critical_tangential_stress = r.positive("critical_tangential_stress_Pa", b.params.critical_tangential_stress);
    b.params.radius = r.positive("radius_mm", b.params.radius * 1e3) * 1e-3;
    // EDEM's bonded disc radius lies near the particles' (0.35–0.70 mm on 0.35 mm spheres in
    // examples/rice_straw/quick.toml); a thousandth or a thousand times it is a unit slip, whose
    // bonds all break in the first steps (0.35e-3 mm: 1931 of 2469 in 10 steps) or never. Only a
    // radius the scenario gives, for bonds that form; the limits with a relative slack of 1e-9, so
    // that 35 mm on 0.35 mm spheres (100.00000000000001 in doubles) is within them.
    const double bond_to_particle = b.params.radius / s.particles.radius;
    if (b.enabled && r.has("radius_mm") && (bond_to_particle < 0.01 * (1 - 1e-9) || bond_to_particle > 100 * (1 + 1e-9)))
      r.fail("radius_mm", fmt::format("{:g} mm is {:.3g} x particles.radius_mm ({:g} mm), outside 0.01 to 100 x: a length in {} where mm is meant?",
                                      b.params.radius * 1e3, bond_to_particle, s.particles.radius * 1e3, bond_to_particle < 1 ? "m" : "µm"));
    // bond extensions, all off by default (dem_core/README.md, "Bond extensions")
    b.params.strength_weibull_modulus = r.positive("strength_weibull_modulus", 0.0, true);
    const long seed = r.integer("strength_seed", static_cast<long>(b.params.strength_seed));
    if (seed < 0) r.fail("strength_seed", fmt::format("must be >= 0 (got {})", seed));
    b.params.strength_seed = static_cast<std::uint64_t>(seed);
    b.params.softening_ratio = r.positive("softening_ratio", 0.0, true);
    b.params.rate_sensitivity = r.positive("rate_sensitivity", 0.0, true);
    b.params.reference_rate = r.positive("reference_rate_per_s", b.params.reference_rate);
    b.params.rate_filter_time = r.positive("rate_filter_time_s", b.params.rate_filter_time, true);
    const std::string overlap = r.str("initial_overlap", "unloaded");
    if (overlap != "unloaded" && overlap != "locked_in")
      r.fail("initial_overlap", fmt::format("expected unloaded or locked_in (got '{}')", overlap));
    b.params.locked_in_overlap = overlap == "locked_in";
    r.finish();
  }
  if (const toml::table* t = top.table("clamps")) {
    Reader r(*t, "clamps", src, by);
    s.clamps.axis = axis_of(r, "axis", "z");
    s.clamps.length = r.positive("length_mm", 0.0, true) * 1e-3;
    r.finish();
  }
  if (const toml::array* a = top.array_of_tables("walls")) {
    for (std::size_t k = 0; k < a->size(); ++k) {
      Reader r(*a->get(k)->as_table(), fmt::format("walls[{}]", k), src, by);
      WallEntry w;
      w.spec.name = r.str("name", fmt::format("wall{}", k));
      const std::string type = r.str("type", "plane");
      w.material = r.str("material", s.materials.back().name);
      if (!known(w.material)) r.fail("material", fmt::format("unknown material '{}'", w.material));
      if (type == "plane") {
        w.spec.kind = WallKind::plane;
        w.spec.point = r.vec3("point_mm", {}, 1e-3);
        w.spec.normal = r.vec3("normal", {0, 0, 1});
        if (norm(w.spec.normal) == 0) r.fail("normal", "must be non-zero");
      } else if (type == "box") {
        w.spec.kind = WallKind::box;
        w.spec.center = r.vec3("center_mm", {}, 1e-3);
        w.spec.half_extents = r.vec3("half_extents_mm", {}, 1e-3);
        if (!(w.spec.half_extents.x > 0 && w.spec.half_extents.y > 0 && w.spec.half_extents.z > 0))
          r.fail("half_extents_mm", "all three must be > 0");
      } else if (type == "stl") {
        w.spec.kind = WallKind::mesh;
        w.stl = path_of(r.str("stl", ""));
        if (w.stl.empty()) r.fail("stl", "type = \"stl\" needs stl = \"file.stl\"");
        stl_readable(r, w.stl);
      } else {
        r.fail("type", fmt::format("expected plane, box or stl (got '{}')", type));
      }
      w.spec.velocity = r.vec3("velocity_mm_min", {}, 1e-3 / 60.0);
      w.spec.start_time = r.positive("start_time_s", 0.0, true);
      w.measure = r.boolean("measure", false);
      w.touch_particles = r.boolean("touch_particles", false);
      r.finish();
      s.walls.push_back(w);
    }
  }
  if (const toml::table* t = top.table("stop")) {
    Reader r(*t, "stop", src, by);
    s.stop.travel = r.positive("travel_mm", 0.0, true) * 1e-3;
    s.stop.force_drop_fraction = r.num("force_drop_fraction", 0.0);
    if (!(s.stop.force_drop_fraction >= 0 && s.stop.force_drop_fraction < 1)) r.fail("force_drop_fraction", "must be in [0, 1)");
    s.stop.min_peak_force = r.positive("min_peak_force_N", 0.0, true);
    s.stop.max_steps = r.integer("max_steps", 0);
    s.stop.max_estimated_steps = r.positive("max_estimated_steps", s.stop.max_estimated_steps, true);
    r.finish();
  }
  if (s.stop.travel <= 0 && s.stop.force_drop_fraction <= 0 && s.stop.max_steps <= 0)
    throw InputError(fmt::format("{}: [stop] needs travel_mm, force_drop_fraction or max_steps", src));
  if (const toml::table* t = top.table("output")) {
    Reader r(*t, "output", src, by);
    s.output.curve_every = r.integer("curve_every_steps", s.output.curve_every);
    if (s.output.curve_every < 1) r.fail("curve_every_steps", "must be >= 1");
    s.output.vtk_every = r.integer("vtk_every_steps", 0);
    if (s.output.vtk_every < 0) r.fail("vtk_every_steps", "must be >= 0");
    r.finish();
  }
  if (const toml::table* t = top.table("quasi_static")) {
    Reader r(*t, "quasi_static", src, by);
    s.quasi_static.max_kinetic_to_elastic = r.positive("max_kinetic_to_elastic", s.quasi_static.max_kinetic_to_elastic);
    s.quasi_static.check_speed_factor = r.positive("check_speed_factor", s.quasi_static.check_speed_factor);
    if (s.quasi_static.check_speed_factor >= 1) r.fail("check_speed_factor", "must be < 1 (a lower speed)");
    s.quasi_static.check_travel_factor = r.positive("check_travel_factor", s.quasi_static.check_travel_factor, true);
    if (s.quasi_static.check_travel_factor > 0 && s.quasi_static.check_travel_factor < 1)
      r.fail("check_travel_factor", "must be >= 1 (past the main run's peak) or 0 (the full travel)");
    s.quasi_static.tolerance = r.positive("tolerance", s.quasi_static.tolerance);
    r.finish();
  }
  top.finish();
  return s;
}

Scenario load_scenario(const std::filesystem::path& path, const std::vector<std::string>& overrides, const std::string& by) {
  std::ifstream f(path);
  if (!f) throw InputError(fmt::format("{}: cannot open scenario file", path.string()));
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_scenario(ss.str(), path.string(), overrides, path.parent_path(), by);
}

}  // namespace dem
