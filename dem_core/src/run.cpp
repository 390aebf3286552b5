// Scenario -> Simulation, the run loop with its sensors and stop rules, summary and outputs.
#include <dem/geometry.hpp>
#include <dem/simulation.hpp>

#include "laws.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <initializer_list>
#include <chrono>
#include <limits>
#include <omp.h>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <string_view>

namespace dem {
namespace {

int material_index(const Scenario& s, const std::string& name) {
  for (std::size_t k = 0; k < s.materials.size(); ++k)
    if (s.materials[k].name == name) return static_cast<int>(k);
  throw InputError(fmt::format("{}: unknown material '{}'", s.source, name));
}

std::vector<Vec3> generate(const Scenario& s) {
  const ParticleSpec& p = s.particles;
  const double r = p.radius;
  const double a = p.spacing > 0 ? p.spacing : 2 * r;
  if (p.packing != "random" && a < 2 * r * (1 - 1e-9))
    throw InputError(fmt::format("{}: particles.spacing_mm {} is below two radii: the lattice spheres would overlap",
                                 s.source, a * 1e3));
  std::vector<Vec3> c;
  std::string region;
  std::vector<Triangle> mesh;  // the STL fill's surface: whole spheres inside it, as the box fill keeps them in its box
  const auto inside_stl = [&](const Vec3& q) { return sphere_inside_mesh(mesh, q, r); };
  if (p.generator == "hollow_cylinder") {
    const double ro = p.outer_diameter / 2, ri = p.inner_diameter / 2;
    region = fmt::format("hollow cylinder (OD {} mm, ID {} mm, L {} mm)", p.outer_diameter * 1e3, p.inner_diameter * 1e3,
                         p.length * 1e3);
    if (p.packing == "random") {
      auto inside = [&](const Vec3& q) {
        const double rr = std::hypot(q.x, q.y);
        return rr >= ri + r && rr <= ro - r && q.z >= r && q.z <= p.length - r;
      };
      c = random_packing({-ro, -ro, 0}, {ro, ro, p.length}, r, p.count, p.seed, inside);
    } else {
      c = hollow_cylinder_lattice(ro, ri, p.length, a, parse_lattice(p.packing));
    }
  } else if (p.generator == "box") {
    const Vec3 lo = p.box_min, hi = p.box_max;
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z))
      throw InputError(fmt::format("{}: particles.box_max_mm must exceed box_min_mm on every axis", s.source));
    region = "box";
    if (p.packing == "random") {
      auto inside = [&](const Vec3& q) {
        return q.x >= lo.x + r && q.x <= hi.x - r && q.y >= lo.y + r && q.y <= hi.y - r && q.z >= lo.z + r && q.z <= hi.z - r;
      };
      c = random_packing(lo, hi, r, p.count, p.seed, inside);
    } else {
      const Vec3 off{r, r, r};
      c = lattice_fill(lo + off, hi - off, a, parse_lattice(p.packing), [](const Vec3&) { return true; });
    }
  } else {  // stl
    mesh = read_stl(p.stl, 1e-3, true);
    Vec3 lo, hi;
    mesh_bounds(mesh, lo, hi);
    region = fmt::format("STL surface {}", p.stl.string());
    if (p.packing == "random")
      c = random_packing(lo, hi, r, p.count, p.seed, inside_stl);
    else
      c = lattice_fill(lo + Vec3{r, r, r}, hi - Vec3{r, r, r}, a, parse_lattice(p.packing), inside_stl);
  }
  if (p.packing != "random" && p.jitter_fraction > 0) {  // 0: the exact lattice
    const std::vector<Vec3> sites = c;
    jitter_sites(c, p.jitter_fraction * r, p.seed);
    // A jittered sphere stays in its region as the fill placed it: in the box clamped (they reached
    // 24 um into a platen at box_min_mm), in an STL surface back on its site where the jitter pushed
    // it through. The hollow cylinder's surfaces are those of the sphere centres (scenario keys).
    if (p.generator == "box")
      for (auto& q : c) {
        q.x = std::clamp(q.x, p.box_min.x + r, p.box_max.x - r);
        q.y = std::clamp(q.y, p.box_min.y + r, p.box_max.y - r);
        q.z = std::clamp(q.z, p.box_min.z + r, p.box_max.z - r);
      }
    else if (p.generator == "stl")
      for (std::size_t k = 0; k < c.size(); ++k)
        if (!inside_stl(c[k])) c[k] = sites[k];
  }
  if (c.empty())
    throw InputError(fmt::format("{}: particles do not fit: the {} holds no sphere of radius {} mm", s.source, region, r * 1e3));
  if (p.packing == "random" && p.count > 0 && c.size() < p.count)
    throw InputError(fmt::format("{}: particles do not fit: only {} of the {} requested spheres of radius {} mm fit in the {}",
                                 s.source, c.size(), p.count, r * 1e3, region));
  return c;
}

void write_atomic(const std::filesystem::path& file, std::string_view text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
    f << text;
    if (!f) throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
  }
  std::filesystem::rename(tmp, file);
}

const char* mode_name(BreakMode m) { return m == BreakMode::tensile ? "tensile" : "shear"; }

}  // namespace

Simulation build_simulation(const Scenario& s, int* measured, std::vector<std::string>* warnings) {
  SimulationOptions o = s.sim;
  Simulation sim(o);
  std::vector<Material> mats = s.materials;
  const int pm = material_index(s, s.particles.material.empty() ? s.materials.front().name : s.particles.material);
  const std::vector<Vec3> c = generate(s);
  const double r = s.particles.radius;
  if (s.particles.mass_per_length > 0) {  // density from the measured mass per unit length (paper Eq. 2)
    double zlo = c[0][2], zhi = c[0][2];
    for (const auto& q : c) {
      zlo = std::min(zlo, q[2]);
      zhi = std::max(zhi, q[2]);
    }
    const double length = s.particles.generator == "hollow_cylinder" ? s.particles.length : (zhi - zlo + 2 * r);
    mats[pm].density = s.particles.mass_per_length * length / (c.size() * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  for (const auto& m : mats) sim.add_material(m);
  for (const auto& p : s.pairs) sim.set_pair(material_index(s, p.a), material_index(s, p.b), p.props);
  for (const auto& q : c) sim.add_particle(q, r, s.particles.contact_radius, pm);
  if (s.clamps.length > 0) {
    const int ax = s.clamps.axis;
    double lo = c[0][ax], hi = c[0][ax];
    for (const auto& q : c) {
      lo = std::min(lo, q[ax]);
      hi = std::max(hi, q[ax]);
    }
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c[i][ax] < lo + s.clamps.length || c[i][ax] > hi - s.clamps.length) sim.fix(static_cast<int>(i));
  }
  int meas = -1;
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    WallSpec w = s.walls[k].spec;
    w.material = material_index(s, s.walls[k].material);
    w.velocity = w.velocity * s.sim.speed_scale;
    if (w.kind == WallKind::mesh) w.triangles = read_stl(s.walls[k].stl, 1e-3, false);
    if (s.walls[k].touch_particles) {
      const double vn = norm(w.velocity);
      if (!(vn > 0)) throw InputError(fmt::format("{}: wall '{}': touch_particles needs a velocity", s.source, w.name));
      const Vec3 d = w.velocity * (1.0 / vn);
      for (int it = 0; it < 50; ++it) {  // translate along the motion until the gap closes
        double gap = std::numeric_limits<double>::max();
        for (const auto& q : c) {
          Vec3 qq = q;
          if (w.kind == WallKind::box) {  // only particles in the swept footprint
            const Vec3 e = q - w.center;
            const Vec3 perp = e - dot(e, d) * d;
            bool in = true;
            for (int ax = 0; ax < 3; ++ax)
              if (std::abs(perp[ax]) > w.half_extents[ax] + r && std::abs(d[ax]) < 0.5) in = false;
            if (!in) continue;
          }
          gap = std::min(gap, -laws::wall_hit(w, qq, r).overlap);
        }
        if (gap == std::numeric_limits<double>::max())
          throw InputError(fmt::format("{}: wall '{}': touch_particles: no particle lies in its path", s.source, w.name));
        if (std::abs(gap) < 1e-12) break;
        if (w.kind == WallKind::box) w.center += gap * d;
        else if (w.kind == WallKind::plane) w.point += gap * d;
        else
          for (auto& t : w.triangles) { t.a += gap * d; t.b += gap * d; t.c += gap * d; }
      }
    }
    if (warnings) {
      // Particles generated inside a wall push it with a force at the first step that is no part
      // of the test: a platen at z = 0 under a hollow cylinder, whose sphere centres lie on z = 0,
      // carried 25 N before it moved (helper-44's pith cylinder). Deeper than 1 % of the radius
      // (the generators and touch_particles leave round-off, 1e-15 m, where a wall is meant to
      // touch) plus the farthest a lattice's jitter moves a sphere (sqrt(3) x jitter_fraction x
      // radius): the rice example's supports, a radius clear of the lattice, meet its jittered
      // spheres by up to 7 um (2 % of the radius), which is packing scatter, not a misplaced wall.
      const double allowed =
          r * (0.01 + (s.particles.packing == "random" ? 0.0 : std::sqrt(3.0) * std::max(0.0, s.particles.jitter_fraction)));
      std::size_t inside = 0;
      double deepest = 0;
      for (const auto& q : c) {
        const double o = laws::wall_hit(w, q, r).overlap;
        if (o > allowed) ++inside, deepest = std::max(deepest, o);
      }
      if (inside > 0)
        warnings->push_back(fmt::format(
            "{}: wall '{}': {} particle{} inside it, by up to {:.3g} mm ({:.0f} % of radius_mm), and push it before the "
            "test begins{}{}",
            s.source, w.name, inside, inside == 1 ? " starts" : "s start", deepest * 1e3, 100 * deepest / r,
            s.particles.generator == "hollow_cylinder" && s.particles.packing != "random"
                ? ": the hollow_cylinder's sphere centres lie on its nominal surfaces (z = 0 and length_mm, the diameters), so "
                  "move the wall a radius clear of them"
                : ": move it clear of them",
            norm(w.velocity) > 0 ? ", or set touch_particles = true" : ""));
      // A wall that stands still ahead of the specimen along a moving wall's motion (a support,
      // a lower platen) but clear of every particle: the specimen does not rest on it, and the
      // test's first travel carries no force until it has been pushed that far (helper-51's seed,
      // its STL lattice's lowest sphere 0.49 mm above the lower platen: a peak "at 2.15 mm" with
      // the first 0.45 mm at 0 N, and no warning). Clear by more than the jitter's reach and 10 %
      // of the radius (the wheat example's supports stand 0.01 mm, 3 %, clear of its stem: no
      // travel that matters); a clamped specimen needs no support.
      const auto mover = std::find_if(s.walls.begin(), s.walls.end(), [](const WallEntry& e) { return norm(e.spec.velocity) > 0; });
      if (!(norm(w.velocity) > 0) && mover != s.walls.end() && s.clamps.length <= 0 && w.kind != WallKind::mesh && !c.empty()) {
        const Vec3 d = mover->spec.velocity * (1.0 / norm(mover->spec.velocity));
        Vec3 centroid{0, 0, 0};
        for (const auto& q : c) centroid += q * (1.0 / static_cast<double>(c.size()));
        const Vec3 at = w.kind == WallKind::plane ? w.point : w.center;
        double clear = std::numeric_limits<double>::max();
        for (const auto& q : c) clear = std::min(clear, -laws::wall_hit(w, q, r).overlap);
        if (dot(at - centroid, d) > 0 && clear > allowed + 0.09 * r)
          warnings->push_back(fmt::format(
              "{}: wall '{}' stands still ahead of the specimen along wall '{}''s motion, but starts {:.3g} mm ({:.0f} % of "
              "radius_mm) clear of its nearest particle: the specimen does not rest on it, and the test's first {:.3g} mm carry "
              "no force; place it at the specimen's extent (calibrate simulate prints it)",
              s.source, w.name, mover->spec.name, clear * 1e3, 100 * clear / r, clear * 1e3));
      }
    }
    const int id = sim.add_wall(w);
    if (s.walls[k].measure) {
      if (meas >= 0) throw InputError(fmt::format("{}: more than one wall has measure = true", s.source));
      meas = id;
    }
  }
  if (meas < 0)
    for (std::size_t k = 0; k < s.walls.size(); ++k)
      if (norm(s.walls[k].spec.velocity) > 0) {
        meas = static_cast<int>(k);
        break;
      }
  if (s.bonds.enabled) sim.set_bonds(s.bonds.params, s.bonds.formation_time);
  if (measured) *measured = meas;
  return sim;
}

int travel_wall(const Scenario& s) {
  const auto moves = [&](std::size_t k) { return norm(s.walls[k].spec.velocity) > 0; };
  std::vector<std::size_t> moving;
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    if (s.walls[k].measure && moves(k)) return static_cast<int>(k);
    if (moves(k)) moving.push_back(k);
  }
  if (moving.empty()) return -1;
  // A sensor that stands still with two walls moving (a direct shear box's normal platen and its
  // shear driver) would read along whichever is listed first: refused rather than guessed.
  const auto standing = std::find_if(s.walls.begin(), s.walls.end(), [](const WallEntry& w) { return w.measure; });
  if (standing != s.walls.end() && moving.size() > 1)
    throw InputError(fmt::format("{}: wall '{}' has measure = true and stands still, and walls '{}' and '{}' both move: which motion its "
                                 "force and the curve's travel follow is not clear; measure a moving wall instead",
                                 s.source, standing->spec.name, s.walls[moving[0]].spec.name, s.walls[moving[1]].spec.name));
  return static_cast<int>(moving.front());
}

namespace {
// What curve.csv reads: the force on the measured wall along a direction, and the travel of the
// wall that drives the test along it.
struct CurveAxes {
  int travel_wall = -1;  // the wall whose translation is the curve's displacement; -1: none
  Vec3 dir;              // unit vector of the test's motion
  double force_sign = -1;
};

// A measured wall that moves is a load cell on the crosshead: it reads the force against its own
// motion and its own travel. One that stands still (a load cell under the fixed support, a shear
// box's fixed half) reads the reaction along the driving wall's motion, and the curve's travel is
// the driver's: the specimen pushes (or pulls) the fixed wall the way the driver moves, and in
// quasi-static equilibrium that reaction equals the resistance the driver meets. With no wall
// moving, a fixed plane reads the particles' push along its normal, which points at them.
CurveAxes curve_axes(const Scenario& s, const Simulation& sim, int meas) {
  CurveAxes a;
  if (meas < 0) return a;
  const auto unit = [](Vec3 v) { return v * (1.0 / norm(v)); };
  a.travel_wall = travel_wall(s);
  if (a.travel_wall >= 0) {
    a.dir = unit(sim.wall_spec(a.travel_wall).velocity);
    if (a.travel_wall != meas) a.force_sign = 1;
    return a;
  }
  const WallSpec& w = sim.wall_spec(meas);
  if (w.kind != WallKind::plane)
    throw InputError(fmt::format("{}: wall '{}' has measure = true, but no wall moves and a {} has no one direction to "
                                 "read its force along: give a wall a velocity_mm_min, or measure a plane",
                                 s.source, w.name, w.kind == WallKind::box ? "box" : "mesh"));
  a.dir = unit(w.normal);
  return a;
}

Result run_once(const Scenario& s, const RunOptions& ro) {
  const auto t0 = std::chrono::steady_clock::now();
  int meas = -1;
  std::vector<std::string> warnings;
  Simulation sim = build_simulation(s, &meas, &warnings);
  TimeStepInfo ts;
  try {
    ts = sim.time_step();  // throws for an override above the stable limit
  } catch (const InputError& e) {
    // the engine knows the limit but not the scenario: name the key and where its value came from
    if (s.sim.time_step > 0 && !s.time_step_origin.empty())
      throw InputError(fmt::format("{}: key 'simulation.time_step_s': {} (lower it, or remove it for the automatic step)",
                                   s.time_step_origin, e.what()));
    throw;
  }
  // A length in m where mm is meant (radius_mm = 0.00035) makes the step a thousand times
  // smaller and the run hours long, silently with --quiet or no terminal: estimate the steps the
  // travel needs and refuse before stepping. The travel stop compares the curve's travel (the
  // driving wall's displacement) with stop.travel_mm; max_steps ends the run sooner where it is smaller.
  const CurveAxes axes = curve_axes(s, sim, meas);
  if (axes.travel_wall >= 0 && s.stop.travel > 0 && s.stop.max_estimated_steps > 0) {
    const WallSpec& w = sim.wall_spec(axes.travel_wall);  // velocity already times speed_scale
    const double v = norm(w.velocity);
    if (v > 0) {
      // 5.4e6, 2e6: a step count as people write it (fmt's {:g} gives 2e+06)
      const auto sci = [](double x) {
        if (x < 1e5) return fmt::format("{:.0f}", x);
        const int e = static_cast<int>(std::floor(std::log10(x)));
        return fmt::format("{:.2g}e{}", x / std::pow(10.0, e), e);
      };
      const double needed = (w.start_time + s.stop.travel / v) / ts.dt;
      const bool capped = s.stop.max_steps > 0 && static_cast<double>(s.stop.max_steps) <= s.stop.max_estimated_steps;
      if (needed > s.stop.max_estimated_steps && !capped) {
        // Where a bond mode sets the step, it is named with the bonds' radius and stiffness, and a
        // bond radius more than twice the particles' (the rice straw's range reaches 2 x) is
        // suspected beside the length: 2.333 mm for 0.2333 on 0.3 mm spheres (helper-51's
        // walk-through) lies within the unit check's 0.01-100 x, and the step it set was blamed on a
        // length in m alone.
        std::string bonds_set_it;
        if (ts.mode.rfind("bond_", 0) == 0) {
          const double ratio = s.bonds.params.radius / s.particles.radius;
          bonds_set_it = fmt::format(" (the {} mode of the bonds sets the step: bonds.radius_mm = {:g} mm, {:.3g} x particles.radius_mm; "
                                     "bonds.normal_stiffness_N_m3 = {:g})", ts.mode.substr(5), s.bonds.params.radius * 1e3, ratio,
                                     s.bonds.params.normal_stiffness);
          if (ratio > 2) bonds_set_it += fmt::format(": a bond radius {:.3g} times the particles' (a slip of the decimal point?), or", ratio);
          else bonds_set_it += ":";
        } else {
          bonds_set_it = ":";
        }
        throw InputError(fmt::format(
            "{}: the test needs about {} steps of {:.3g} s (travel {:g} mm at {:g} mm/s x speed_scale {:g}){} a length in m "
            "where mm is meant? (stop.max_estimated_steps = {} allows at most that; raise it, or 0 for no limit, if the run is meant)",
            s.source, sci(needed), ts.dt, s.stop.travel * 1e3, v * 1e3 / s.sim.speed_scale, s.sim.speed_scale, bonds_set_it,
            sci(s.stop.max_estimated_steps)));
      }
    }
  }
  Result res;
  Curve& cv = res.curve;
  cv.extra_names = {"force_x_N", "force_y_N", "force_z_N", "kinetic_energy_J", "elastic_energy_J", "broken_bonds"};
  const long every = s.output.curve_every;
  double peak = 0, dpeak = 0;
  std::string reason = "max_steps";
  // snapshots: the first and the last state always (a test shorter than the stride still shows
  // both), and every vtk_every_steps between
  // (particles_NNNNNN.vtp, walls_NNNNNN.vtp and the collections particles.pvd, walls.pvd, at the
  // nominal test time as in curve.csv and breaks.csv)
  long vtk_last_step = -1;
  const bool vtk = !ro.vtk_dir.empty();
  std::optional<VtkSeries> series;
  auto snapshot = [&](long n) {
    series->write(sim);
    vtk_last_step = n;
  };
  if (vtk) {
    series.emplace(ro.vtk_dir, s.sim.speed_scale, meas);
    snapshot(0);
  }
  auto sample = [&]() {
    const WallState ws = meas >= 0 ? sim.wall_state(meas) : WallState{};
    const Vec3 travel = axes.travel_wall >= 0 ? sim.wall_state(axes.travel_wall).displacement : Vec3{};
    const double d = dot(travel, axes.dir) * 1e3;
    const double f = axes.force_sign * dot(ws.force, axes.dir);
    const Energy e = sim.energy();
    cv.add(sim.time() * s.sim.speed_scale, d, f,
           {ws.force.x, ws.force.y, ws.force.z, e.kinetic(), e.elastic(), static_cast<double>(sim.broken_bond_count())});
    return std::pair{d, f};
  };
  sample();
  if (sim.particle_count() > 0) {
    Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (std::size_t i = 0; i < sim.particle_count(); ++i) {
      const Vec3 q = sim.position(static_cast<int>(i));
      const double r = sim.radius(static_cast<int>(i));
      lo = {std::min(lo.x, q.x - r), std::min(lo.y, q.y - r), std::min(lo.z, q.z - r)};
      hi = {std::max(hi.x, q.x + r), std::max(hi.y, q.y + r), std::max(hi.z, q.z + r)};
    }
    res.summary.specimen_lo_mm = lo * 1e3, res.summary.specimen_hi_mm = hi * 1e3;
  }
  auto last_progress = std::chrono::steady_clock::now();
  for (long n = 1;; ++n) {
    sim.step();
    if (vtk && s.output.vtk_every > 0 && n % s.output.vtk_every == 0) snapshot(n);
    if (n % every != 0 && !(s.stop.max_steps > 0 && n >= s.stop.max_steps)) continue;
    const auto [d, f] = sample();
    if (f > peak) {
      peak = f;
      dpeak = d;
    }
    if (ro.progress) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress > std::chrono::milliseconds(250)) {
        last_progress = now;
        Progress p;
        p.step = n;
        p.fraction = s.stop.travel > 0 ? std::min(1.0, d * 1e-3 / s.stop.travel) : 0.0;
        p.displacement_mm = d;
        p.force_N = f;
        p.peak_force_N = peak;
        p.broken_bonds = sim.broken_bond_count();
        ro.progress(p);
      }
    }
    if (s.stop.travel > 0 && d * 1e-3 >= s.stop.travel) {
      reason = "travel";
      break;
    }
    if (s.stop.force_drop_fraction > 0 && peak > s.stop.min_peak_force && peak > 0 && d > dpeak &&
        f < s.stop.force_drop_fraction * peak) {
      reason = "force_drop";
      break;
    }
    if (s.stop.max_steps > 0 && n >= s.stop.max_steps) break;
  }
  if (vtk && vtk_last_step != sim.steps()) snapshot(sim.steps());
  Summary& sm = res.summary;
  sm.warnings = warnings;
  sm.peak_force_N = cv.peak_force_N();
  sm.displacement_at_peak_mm = cv.displacement_at_peak_mm();
  sm.energy_to_peak_J = cv.energy_to_peak_J();
  sm.initial_slope_N_per_mm = cv.initial_slope_N_per_mm();
  sm.bonds = sim.bond_count();
  sm.broken_bonds = sim.broken_bond_count();
  sm.breaks = sim.breaks();
  for (const auto& b : sm.breaks) (b.mode == BreakMode::tensile ? sm.tensile_breaks : sm.shear_breaks)++;
  sm.particles = sim.particle_count();
  for (std::size_t i = 0; i < sim.particle_count(); ++i) sm.fixed_particles += sim.is_fixed(static_cast<int>(i));
  sm.steps = sim.steps();
  sm.neighbour_rebuilds = sim.neighbour_rebuilds();
  sm.dt_s = ts.dt;
  sm.dt_stable_limit_s = ts.stable_limit;
  sm.dt_mode = ts.mode;
  sm.simulated_time_s = sim.time();
  sm.speed_scale = s.sim.speed_scale;
  sm.mass_scale = s.sim.mass_scale;
  sm.threads = s.sim.threads > 0 ? s.sim.threads : omp_get_max_threads();
  sm.stop_reason = reason;
  // What the curve says about the test as set up, where a result would otherwise be taken as a
  // failure load: helper-48's alfalfa stem, whose screening runs stopped at the travel with the
  // force still rising ("peak" 70 N at 5.0002 mm, no bond broken), whose nose moved away from the
  // stem (peak -0.000 N, no warning), and whose force_drop stop ended the run on the start-up
  // transient (0.55 N at 0.034 mm).
  const double travelled_mm = cv.size() > 0 ? cv.displacement_mm.back() : 0.0;
  sm.peak_at_stop = reason == "travel" && sm.peak_force_N > 0 && sm.displacement_at_peak_mm >= 0.98 * travelled_mm;
  if (meas >= 0 && !(sm.peak_force_N > 0))
    sm.warnings.push_back(fmt::format("{}: wall '{}' carried no force in the direction of its motion (peak {:.3g} N over {:.3g} mm): it never "
                                      "met the particles; check the sign of its velocity_mm_min and where it starts",
                                      s.source, s.walls[static_cast<std::size_t>(meas)].spec.name, sm.peak_force_N, travelled_mm));
  else if (sm.peak_at_stop)
    sm.warnings.push_back(fmt::format("{}: the force was still at its peak when the travel stopped the test ({:.3g} N at {:.4g} mm of "
                                      "stop.travel_mm = {:.4g}; {} bonds broken): the specimen had not failed, so peak_force_N is the force at "
                                      "the stop; raise stop.travel_mm",
                                      s.source, sm.peak_force_N, sm.displacement_at_peak_mm, s.stop.travel * 1e3, sm.broken_bonds));
  // helper-51's soybean seed (local_damping 0.2): the rupture shattered the lattice, and the platen
  // met fragments only now and then, the force exactly 0 over half the travel after the peak, with
  // nothing said. A blade that has cut through loses contact once and for all, and a load that falls
  // away is no fault either: what marks fragments is contact lost and met again (ContactAfterPeak).
  // (an intact specimen that a lightly damped platen bounces on is not broken: bonds must have broken)
  if (const ContactAfterPeak contact = contact_after_peak(cv); meas >= 0 && sm.broken_bonds > 0 && contact.broke_apart())
    sm.warnings.push_back(fmt::format("{}: wall '{}' lost contact with the specimen after the peak and met it again {} times: the force is "
                                      "0 N over {:.0f} % of the travel from the peak ({:.4g} N at {:.4g} mm) to the end ({:.4g} mm), so the "
                                      "specimen broke apart and the curve after the peak is fragments met now and then; see it in ParaView "
                                      "(calibrate simulate --vtk)",
                                      s.source, s.walls[static_cast<std::size_t>(meas)].spec.name, contact.regained,
                                      100 * contact.share_at_zero, sm.peak_force_N, sm.displacement_at_peak_mm, travelled_mm));
  if (reason == "force_drop" && sm.broken_bonds == 0)
    sm.warnings.push_back(fmt::format("{}: stop.force_drop_fraction ended the test at {:.4g} mm with no bond broken (peak {:.3g} N): the drop "
                                      "is no failure (the start-up transient or the specimen settling); raise stop.min_peak_force_N above "
                                      "{:.3g} N",
                                      s.source, travelled_mm, sm.peak_force_N, sm.peak_force_N));
  // quasi-static: kinetic against stored elastic energy while loading up to the peak
  const std::size_t ip = cv.peak_index();
  double ke = 0, el = 0;
  for (std::size_t k = 0; k <= ip && k < cv.size(); ++k)
    if (cv.displacement_mm[k] >= 0.5 * cv.displacement_mm[ip]) {
      ke += cv.extra[3][k];
      el += cv.extra[4][k];
    }
  sm.quasi_static.kinetic_to_elastic = el > 0 ? ke / el : std::numeric_limits<double>::infinity();
  sm.quasi_static.threshold = s.quasi_static.max_kinetic_to_elastic;
  sm.quasi_static.tolerance = s.quasi_static.tolerance;
  sm.quasi_static.passed = sm.quasi_static.kinetic_to_elastic <= sm.quasi_static.threshold;
  sm.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}
}  // namespace

Result run(const Scenario& s, const RunOptions& ro) {
  const auto t0 = std::chrono::steady_clock::now();
  Result r = run_once(s, ro);
  if (ro.check_quasi_static) {
    Scenario slow = s;
    slow.sim.speed_scale = s.sim.speed_scale * s.quasi_static.check_speed_factor;
    // The rerun compares peaks only, so it stops a margin past the main run's peak: the slow run
    // costs 1/check_speed_factor x the steps per mm, and the post-peak tail is often half the travel.
    // A peak that moved beyond the margin shows as a rerun peak at its last sample and a difference.
    const double past_peak = s.quasi_static.check_travel_factor * r.summary.displacement_at_peak_mm * 1e-3;
    if (s.quasi_static.check_travel_factor > 0 && past_peak > 0 && (slow.stop.travel <= 0 || past_peak < slow.stop.travel))
      slow.stop.travel = past_peak;
    RunOptions quiet;
    quiet.progress = ro.progress;
    const Result rs = run_once(slow, quiet);
    QuasiStaticResult& q = r.summary.quasi_static;
    q.rerun = true;
    q.rerun_speed_scale = slow.sim.speed_scale;
    q.rerun_peak_force_N = rs.summary.peak_force_N;
    q.rerun_travel_mm = slow.stop.travel * 1e3;
    q.relative_difference = rs.summary.peak_force_N > 0
                                ? std::abs(r.summary.peak_force_N - rs.summary.peak_force_N) / rs.summary.peak_force_N
                                : std::numeric_limits<double>::infinity();
    q.passed = q.passed && q.relative_difference <= q.tolerance;
  }
  r.summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string Summary::to_json() const {
  nlohmann::json j;
  j["peak_force_N"] = peak_force_N;
  j["displacement_at_peak_mm"] = displacement_at_peak_mm;
  j["energy_to_peak_J"] = energy_to_peak_J;
  j["initial_slope_N_per_mm"] = initial_slope_N_per_mm;
  j["bonds"] = bonds;
  j["broken_bonds"] = broken_bonds;
  j["tensile_breaks"] = tensile_breaks;
  j["shear_breaks"] = shear_breaks;
  j["particles"] = particles;
  j["fixed_particles"] = fixed_particles;
  j["warnings"] = warnings;
  if (!command.empty()) j["command"] = command;
  j["steps"] = steps;
  j["neighbour_rebuilds"] = neighbour_rebuilds;
  j["dt_s"] = dt_s;
  j["dt_stable_limit_s"] = dt_stable_limit_s;
  j["dt_mode"] = dt_mode;
  j["simulated_time_s"] = simulated_time_s;
  j["wall_time_s"] = wall_time_s;
  j["speed_scale"] = speed_scale;
  j["mass_scale"] = mass_scale;
  j["threads"] = threads;
  j["stop_reason"] = stop_reason;
  j["peak_at_stop"] = peak_at_stop;
  j["specimen_extent_mm"] = {{"x", {specimen_lo_mm.x, specimen_hi_mm.x}}, {"y", {specimen_lo_mm.y, specimen_hi_mm.y}},
                             {"z", {specimen_lo_mm.z, specimen_hi_mm.z}}};
  nlohmann::json q;
  q["passed"] = quasi_static.passed;
  q["kinetic_to_elastic"] = std::isfinite(quasi_static.kinetic_to_elastic) ? nlohmann::json(quasi_static.kinetic_to_elastic) : nlohmann::json(nullptr);
  q["threshold"] = quasi_static.threshold;
  q["rerun"] = quasi_static.rerun;
  if (quasi_static.rerun) {
    q["rerun_speed_scale"] = quasi_static.rerun_speed_scale;
    q["rerun_peak_force_N"] = quasi_static.rerun_peak_force_N;
    q["rerun_travel_mm"] = quasi_static.rerun_travel_mm;
    q["relative_difference"] = quasi_static.relative_difference;
    q["tolerance"] = quasi_static.tolerance;
  }
  j["quasi_static"] = q;
  return j.dump(2) + "\n";
}

void write_result(const Result& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  write_atomic(dir / "curve.csv", r.curve.to_csv());
  std::string b = "time_s,x_mm,y_mm,z_mm,mode\n";
  for (const auto& e : r.summary.breaks)
    b += fmt::format("{:.9g},{:.6f},{:.6f},{:.6f},{}\n", e.time * r.summary.speed_scale, e.position.x * 1e3, e.position.y * 1e3,
                     e.position.z * 1e3, mode_name(e.mode));
  write_atomic(dir / "breaks.csv", b);
  write_atomic(dir / "summary.json", r.summary.to_json());  // last: its presence means a finished run
}

// --- VTK output (dem_core/README.md, "VTK output") ----------------------------------------------
namespace {
// The text of a file being written, in fmt's own buffer (fmt::format_to into a std::string goes
// through a small intermediate buffer and copies; the straw's particle file is 1.4 MB).
struct Text {
  fmt::memory_buffer b;
  Text& operator+=(std::string_view t) {
    b.append(t.data(), t.data() + t.size());
    return *this;
  }
  Text& operator+=(char c) {
    b.push_back(c);
    return *this;
  }
  template <class... A>
  void put(fmt::format_string<A...> f, A&&... a) {
    fmt::format_to(fmt::appender(b), f, std::forward<A>(a)...);
  }
  std::string_view view() const { return {b.data(), b.size()}; }
};
// One <DataArray> of `count` tuples, put(k) appending tuple k to s (ASCII; doubles to 10
// significant digits, 5e-11 relative: the shortest exact form is up to 17 and doubles the files).
// An empty name for the Points array.
template <class Put>
void data_array(Text& s, const char* type, std::string_view name, int components, std::size_t count, Put put) {
  s.put("<DataArray type=\"{}\"", type);
  if (!name.empty()) s.put(" Name=\"{}\"", name);
  if (components > 1) s.put(" NumberOfComponents=\"{}\"", components);
  s += " format=\"ascii\">\n";
  for (std::size_t k = 0; k < count; ++k) {
    put(k);
    s += '\n';
  }
  s += "</DataArray>\n";
}
void put_vec(Text& s, const Vec3& v) { s.put("{:.10g} {:.10g} {:.10g}", v.x, v.y, v.z); }
void put_num(Text& s, double v) { s.put("{:.10g}", v); }
void points(Text& s, const std::vector<Vec3>& p) {
  s += "<Points>\n";
  data_array(s, "Float64", "", 3, p.size(), [&](std::size_t k) { put_vec(s, p[k]); });
  s += "</Points>\n";
}
// Cells of one kind (Verts, Lines, Polys): cell c has the points conn[ends[c - 1]] .. conn[ends[c] - 1].
void cells(Text& s, const char* kind, const std::vector<std::size_t>& conn, const std::vector<std::size_t>& ends) {
  s.put("<{}>\n", kind);
  data_array(s, "Int64", "connectivity", 1, ends.size(), [&](std::size_t c) {
    const std::size_t first = c ? ends[c - 1] : 0;
    for (std::size_t q = first; q < ends[c]; ++q) {
      if (q > first) s += ' ';
      s.put("{}", conn[q]);
    }
  });
  data_array(s, "Int64", "offsets", 1, ends.size(), [&](std::size_t c) { s.put("{}", ends[c]); });
  s.put("</{}>\n", kind);
}
void piece_head(Text& s, std::size_t points, std::size_t verts, std::size_t lines, std::size_t polys) {
  s += "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n";
  s.put("<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n", points,
        verts, lines, polys);
}
const char* const kPieceTail = "</Piece>\n</PolyData>\n</VTKFile>\n";

// Text for an XML comment: no "--" inside and no '-' at the end.
std::string comment_safe(const std::string& t) {
  std::string r;
  for (char c : t) {
    if (c == '-' && !r.empty() && r.back() == '-') r += ' ';
    r += c;
  }
  if (!r.empty() && r.back() == '-') r += ' ';
  return r;
}
const char* wall_kind_name(WallKind k) { return k == WallKind::plane ? "plane" : (k == WallKind::box ? "box" : "stl"); }

// A plane wall is infinite; it is drawn as a square patch centred on the projection of the
// centre of the particles' bounding box (radii included), of half side 0.75 x that box's diagonal,
// so that it spans the shadow of every particle on it. Without particles: a 1 m patch.
std::vector<Vec3> plane_patch(const Simulation& sim, const Vec3& point, const Vec3& normal) {
  const std::size_t n = sim.particle_count();
  Vec3 lo, hi;
  double half = 0.5;
  if (n > 0) {
    const double inf = std::numeric_limits<double>::infinity();
    lo = {inf, inf, inf};
    hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 x = sim.position(static_cast<int>(i));
      const double r = sim.radius(static_cast<int>(i));
      lo = {std::min(lo.x, x.x - r), std::min(lo.y, x.y - r), std::min(lo.z, x.z - r)};
      hi = {std::max(hi.x, x.x + r), std::max(hi.y, x.y + r), std::max(hi.z, x.z + r)};
    }
    half = 0.75 * norm(hi - lo);
  }
  const Vec3 mid = 0.5 * (lo + hi);
  const Vec3 c = mid - dot(mid - point, normal) * normal;
  // u, v: an orthonormal pair in the plane with u x v = normal (the patch faces the particles)
  const Vec3 axis = std::abs(normal.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = cross(normal, axis);
  u = u * (1.0 / norm(u));
  const Vec3 v = cross(normal, u);
  return {c - half * u - half * v, c + half * u - half * v, c + half * u + half * v, c - half * u + half * v};
}
}  // namespace

void write_vtp(const Simulation& sim, const std::filesystem::path& file) {
  const std::size_t n = sim.particle_count();
  std::vector<int> lines;  // the intact bonds
  std::vector<int> bonds_of(n, 0);
  for (std::size_t b = 0; b < sim.bond_count(); ++b)
    if (!sim.bond_broken(static_cast<int>(b))) {
      lines.push_back(static_cast<int>(b));
      const auto [i, j] = sim.bond_ends(static_cast<int>(b));
      ++bonds_of[i];
      ++bonds_of[j];
    }
  const auto at = [](std::size_t k) { return static_cast<int>(k); };
  Text s;
  s.b.reserve(200 * n + 80 * lines.size() + 1024);  // about the file's size: no copies while it grows
  s += "<?xml version=\"1.0\"?>\n";
  piece_head(s, n, n, lines.size(), 0);
  s += "<PointData Scalars=\"radius_m\" Vectors=\"velocity_m_per_s\">\n";
  data_array(s, "Float64", "radius_m", 1, n, [&](std::size_t i) { put_num(s, sim.radius(at(i))); });
  data_array(s, "Float64", "velocity_m_per_s", 3, n, [&](std::size_t i) { put_vec(s, sim.velocity(at(i))); });
  data_array(s, "Float64", "angular_velocity_rad_per_s", 3, n, [&](std::size_t i) { put_vec(s, sim.angular_velocity(at(i))); });
  data_array(s, "Float64", "force_N", 3, n, [&](std::size_t i) { put_vec(s, sim.force(at(i))); });
  data_array(s, "Int32", "fixed", 1, n, [&](std::size_t i) { s += sim.is_fixed(at(i)) ? '1' : '0'; });
  data_array(s, "Int32", "intact_bonds", 1, n, [&](std::size_t i) { s.put("{}", bonds_of[i]); });
  // the cells are one vertex per particle, then one line per intact bond: the bond arrays hold 0
  // (bond_id -1) on the vertex cells
  const std::size_t cells_n = n + lines.size();
  auto bond_value = [&](std::size_t k, auto of) {
    if (k < n) s += '0';
    else put_num(s, of(lines[k - n]));
  };
  s += "</PointData>\n<CellData Scalars=\"bond_normal_force_N\">\n";
  data_array(s, "Int32", "bond_id", 1, cells_n,
             [&](std::size_t k) { s.put("{}", k < n ? -1 : lines[k - n]); });
  // the engine's normal force is positive in compression; here tension is positive
  data_array(s, "Float64", "bond_normal_force_N", 1, cells_n,
             [&](std::size_t k) { bond_value(k, [&](int b) { return -sim.bond_normal_force(b); }); });
  data_array(s, "Float64", "bond_shear_force_N", 1, cells_n,
             [&](std::size_t k) { bond_value(k, [&](int b) { return norm(sim.bond_shear_force(b)); }); });
  data_array(s, "Float64", "bond_utilisation", 1, cells_n,
             [&](std::size_t k) { bond_value(k, [&](int b) { return sim.bond_utilisation(b); }); });
  s += "</CellData>\n";
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = sim.position(at(i));
  points(s, x);
  std::vector<std::size_t> conn(n), ends(n);  // a vertex per particle
  for (std::size_t i = 0; i < n; ++i) {
    conn[i] = i;
    ends[i] = i + 1;
  }
  cells(s, "Verts", conn, ends);
  conn.clear();
  ends.clear();
  for (const int b : lines) {  // a line per intact bond
    const auto [i, j] = sim.bond_ends(b);
    conn.insert(conn.end(), {static_cast<std::size_t>(i), static_cast<std::size_t>(j)});
    ends.push_back(conn.size());
  }
  cells(s, "Lines", conn, ends);
  s += kPieceTail;
  write_atomic(file, s.view());
}

void write_walls_vtp(const Simulation& sim, const std::filesystem::path& file, int measured) {
  std::vector<Vec3> pts;
  std::vector<std::size_t> conn, ends;  // the polygons' points, and where each polygon's end
  std::vector<int> poly_wall;
  auto polygon = [&](std::initializer_list<std::size_t> p, int w) {
    conn.insert(conn.end(), p);
    ends.push_back(conn.size());
    poly_wall.push_back(w);
  };
  std::string names = "<!-- walls (wall_id name kind):";
  for (std::size_t k = 0; k < sim.wall_count(); ++k) {
    const int w = static_cast<int>(k);
    const WallSpec& spec = sim.wall_spec(w);
    const Vec3 off = sim.wall_state(w).displacement;  // the walls move: spec + their translation so far
    names += fmt::format(" {} {} {};", w, comment_safe(spec.name), wall_kind_name(spec.kind));
    const std::size_t p0 = pts.size();
    if (spec.kind == WallKind::plane) {
      for (const Vec3& q : plane_patch(sim, spec.point + off, spec.normal)) pts.push_back(q);
      polygon({p0, p0 + 1, p0 + 2, p0 + 3}, w);
    } else if (spec.kind == WallKind::box) {
      const Vec3 c = spec.center + off, h = spec.half_extents;
      for (int corner = 0; corner < 8; ++corner)  // bit 0: +x, bit 1: +y, bit 2: +z
        pts.push_back(c + Vec3{corner & 1 ? h.x : -h.x, corner & 2 ? h.y : -h.y, corner & 4 ? h.z : -h.z});
      // the six faces (-x, +x, -y, +y, -z, +z), each counter-clockwise seen from outside
      static constexpr std::size_t faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
      for (const auto& f : faces) polygon({p0 + f[0], p0 + f[1], p0 + f[2], p0 + f[3]}, w);
    } else {
      for (const Triangle& t : spec.triangles) {
        for (const Vec3& q : {t.a, t.b, t.c}) pts.push_back(q + off);
        polygon({pts.size() - 3, pts.size() - 2, pts.size() - 1}, w);
      }
    }
  }
  const std::size_t nc = ends.size();
  Text s;
  s += "<?xml version=\"1.0\"?>\n";
  s += names;
  s += " -->\n";
  piece_head(s, pts.size(), 0, 0, nc);
  s += "<CellData Scalars=\"wall_id\" Vectors=\"force_on_wall_N\">\n";
  data_array(s, "Int32", "wall_id", 1, nc, [&](std::size_t c) { s.put("{}", poly_wall[c]); });
  data_array(s, "Float64", "force_on_wall_N", 3, nc, [&](std::size_t c) { put_vec(s, sim.wall_state(poly_wall[c]).force); });
  data_array(s, "Int32", "measured", 1, nc, [&](std::size_t c) { s += poly_wall[c] == measured ? '1' : '0'; });
  s += "</CellData>\n";
  points(s, pts);
  cells(s, "Polys", conn, ends);
  s += kPieceTail;
  write_atomic(file, s.view());
}

VtkSeries::VtkSeries(std::filesystem::path dir, double time_scale, int measured_wall)
    : dir_(std::move(dir)), time_scale_(time_scale), measured_(measured_wall) {
  std::filesystem::create_directories(dir_);
}

void VtkSeries::write(const Simulation& sim) {
  const std::size_t k = times_.size();
  write_vtp(sim, dir_ / fmt::format("particles_{:06d}.vtp", k));
  const bool walls = sim.wall_count() > 0;
  if (walls) write_walls_vtp(sim, dir_ / fmt::format("walls_{:06d}.vtp", k), measured_);
  times_.push_back(sim.time() * time_scale_);
  // the collections after the snapshot's files, each renamed into place: an interrupted run
  // leaves collections that list only complete snapshots (times exact: the shortest form)
  auto collection = [&](const char* stem) {
    Text s;
    s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
    for (std::size_t q = 0; q < times_.size(); ++q)
      s.put("<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}_{:06d}.vtp\"/>\n", times_[q], stem, q);
    s += "</Collection>\n</VTKFile>\n";
    write_atomic(dir_ / fmt::format("{}.pvd", stem), s.view());
  };
  collection("particles");
  if (walls) collection("walls");
}

}  // namespace dem
