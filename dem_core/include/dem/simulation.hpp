#pragma once
// The bonded-particle DEM engine: spheres, Hertz-Mindlin (no-slip) contacts, Potyondy-Cundall
// parallel bonds (EDEM "Hertz-Mindlin with bonding" parameters), planes/boxes/meshes as walls.
// SI units throughout this header.
#include <dem/curve.hpp>
#include <dem/errors.hpp>
#include <dem/parameters.hpp>
#include <dem/scenario.hpp>
#include <dem/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace dem {

struct WallState {
  Vec3 force;         // force exerted BY the particles ON the wall, N
  Vec3 torque;        // torque of that force about the wall's reference point, N m
  Vec3 displacement;  // translation since the start, m
};

enum class BreakMode { tensile, shear };
struct BondBreak {
  double time = 0;  // s (simulated)
  Vec3 position;    // bond midpoint, m
  int bond = -1;
  BreakMode mode = BreakMode::tensile;
};

struct Energy {
  double kinetic_translational = 0, kinetic_rotational = 0;  // J
  double bond_elastic = 0, contact_elastic = 0;               // J
  double kinetic() const { return kinetic_translational + kinetic_rotational; }
  double elastic() const { return bond_elastic + contact_elastic; }
  double total() const { return kinetic() + elastic(); }
};

struct TimeStepMode {
  std::string name;   // rayleigh, bond_normal, bond_tangential, bond_bending, bond_twisting
  double limit = 0;   // s, the critical time step of that mode
};
struct TimeStepInfo {
  double dt = 0;            // s, used
  double stable_limit = 0;  // s, the smallest critical step
  std::string mode;         // the mode that sets it
  std::vector<TimeStepMode> modes;
};

class Simulation {
 public:
  explicit Simulation(SimulationOptions options = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // --- building -------------------------------------------------------------------------------
  int add_material(const Material& m);
  void set_pair(int material_a, int material_b, const PairProperties& p);
  int add_particle(Vec3 x, double radius, double contact_radius, int material, Vec3 v = {}, Vec3 w = {});
  // Fixed degrees of freedom keep their current velocity (a prescribed motion; zero = clamped).
  void fix(int i, bool translation = true, bool rotation = true);
  void set_velocity(int i, Vec3 v);
  void set_angular_velocity(int i, Vec3 w);
  void set_external_force(int i, Vec3 f);
  int add_wall(const WallSpec& w);
  // Bonds form at formation_time between particles whose contact radii overlap.
  void set_bonds(const BondParameters& b, double formation_time = 0);
  int add_bond(int i, int j);  // an explicit bond (uses the bond parameters)
  void set_local_damping(double alpha);

  // --- running --------------------------------------------------------------------------------
  const TimeStepInfo& time_step();  // prepares the run on first use
  void step();
  void run(long n);

  // --- state ----------------------------------------------------------------------------------
  double time() const;
  long steps() const;
  std::size_t particle_count() const;
  Vec3 position(int i) const;
  Vec3 velocity(int i) const;
  Vec3 angular_velocity(int i) const;
  Vec3 force(int i) const;   // total force of the last step (after damping); zero before time_step()
  double radius(int i) const;
  double mass(int i) const;  // inertial (scaled) mass
  std::size_t bond_count() const;
  bool is_fixed(int i) const;
  std::size_t broken_bond_count() const;
  std::pair<int, int> bond_ends(int b) const;
  bool bond_broken(int b) const;
  double bond_normal_force(int b) const;  // N, positive in compression; transmitted ((1 - D) x elastic)
  Vec3 bond_shear_force(int b) const;     // N, tangential force on j (in the bond plane); transmitted
  // max(sigma / sigma_c, tau / tau_c): the breakage rule's stresses (elastic state) over this bond's
  // current strengths (Weibull factor x rate gain); a brittle bond breaks above 1, a softening one
  // at a history maximum of 1 + softening_ratio.
  double bond_utilisation(int b) const;
  // Bond extensions (BondParameters): the softening damage D in [0, 1] (0 unless softening is on),
  // the Weibull strength factor (1 unless strength_weibull_modulus > 0) and the filtered physical
  // deformation rate in 1/s that the rate-dependent strength sees (0 unless rate_sensitivity > 0).
  double bond_damage(int b) const;
  double bond_strength_factor(int b) const;
  double bond_deformation_rate(int b) const;
  const std::vector<BondBreak>& breaks() const;
  std::size_t contact_count() const;  // touching particle pairs of the last step
  long neighbour_rebuilds() const;    // Verlet list rebuilds so far
  const WallState& wall_state(int w) const;
  std::size_t wall_count() const;
  const WallSpec& wall_spec(int w) const;
  Energy energy() const;
  Vec3 linear_momentum() const;
  Vec3 angular_momentum() const;  // about the origin, including spins
  double work_input() const;      // J done by moving walls and prescribed particles

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};


// --- running a scenario -------------------------------------------------------------------------
struct QuasiStaticResult {
  bool passed = false;
  double kinetic_to_elastic = 0;  // mean kinetic / mean stored elastic energy, loading up to the peak
  double threshold = 0;
  bool rerun = false;             // --check-quasi-static: rerun at a lower speed
  double rerun_speed_scale = 0;
  double rerun_peak_force_N = 0;
  double rerun_travel_mm = 0;        // the rerun stops here (check_travel_factor x the main run's travel at peak)
  double relative_difference = 0; // |peak - rerun peak| / rerun peak
  double tolerance = 0;
};

struct Summary {
  double peak_force_N = 0, displacement_at_peak_mm = 0, energy_to_peak_J = 0, initial_slope_N_per_mm = 0;
  std::size_t bonds = 0, broken_bonds = 0, tensile_breaks = 0, shear_breaks = 0;
  std::size_t particles = 0, fixed_particles = 0;
  long steps = 0;
  long neighbour_rebuilds = 0;  // Verlet list rebuilds of the main run
  double dt_s = 0, dt_stable_limit_s = 0;
  std::string dt_mode;
  double simulated_time_s = 0, wall_time_s = 0;
  double speed_scale = 1, mass_scale = 1;
  int threads = 1;
  std::string stop_reason;
  // stopped by the travel with the peak in its last 2 %: the specimen had not failed, and
  // peak_force_N is the force when the test stopped (a warning says so)
  bool peak_at_stop = false;
  // the particles' extent at the start, sphere surfaces, mm: the specimen as generated (a hollow
  // cylinder's nominal diameters are those of its sphere centres; a jittered lattice is not centred)
  Vec3 specimen_lo_mm{}, specimen_hi_mm{};
  QuasiStaticResult quasi_static;
  std::vector<BondBreak> breaks;
  std::vector<std::string> warnings;  // the scenario's (build_simulation), then the run's own, one line each
  // how the run was asked for, where a command line asked (calibrate simulate: its scenario,
  // --params and --set), so that what is made from the curve can say so; empty: not written
  std::string command;
  std::string to_json() const;  // summary.json
};

struct Result {
  Curve curve;
  Summary summary;
};

struct Progress {
  long step = 0;
  double fraction = 0;  // of the stop criterion (travel), 0..1
  double displacement_mm = 0, force_N = 0, peak_force_N = 0;
  std::size_t broken_bonds = 0;
};

struct RunOptions {
  bool check_quasi_static = false;
  // VTK snapshots go here (empty: none): the first and the last state, and every
  // [output] vtk_every_steps steps between (0: those two only)
  std::filesystem::path vtk_dir;
  std::function<void(const Progress&)> progress;
};

// The simulation a scenario describes, ready to step; `measured` receives the index of the
// force-sensing wall (-1 if none), `warnings` one line per wall that particles start inside
// (deeper than 1 % of their radius plus the lattice jitter's reach, sqrt(3) x jitter_fraction x
// radius), and per wall that stands still ahead of an unclamped specimen along a moving wall's
// motion but clear of it (by more than 10 % of the radius plus that reach), naming the scenario
// and the wall.
Simulation build_simulation(const Scenario& s, int* measured = nullptr, std::vector<std::string>* warnings = nullptr);
// The wall whose travel is the curve's displacement and whose speed is the test's: the measured
// wall where it moves, else the first moving wall (the crosshead, where the load cell sits under
// a fixed support); -1 where no wall moves. Example: `s.walls[travel_wall(s)].spec.velocity`.
int travel_wall(const Scenario& s);
// Runs a scenario to its stop condition (and, when asked, the quasi-static rerun).
// Throws InputError for bad input and BlowUpError for an unstable run.
Result run(const Scenario& s, const RunOptions& options = {});
// curve.csv, summary.json and breaks.csv, each written to a temporary file and renamed.
void write_result(const Result& r, const std::filesystem::path& dir);
// VTK output for ParaView (dem_core/README.md, "VTK output" names each array and its unit).
// PolyData (.vtp, ASCII) of the particles (points, m; point data: radius, velocity, angular
// velocity, resultant force, fixed, intact bonds) and the intact bonds (lines; cell data: bond
// index, normal force tension-positive, shear force, utilisation).
void write_vtp(const Simulation& sim, const std::filesystem::path& file);
// PolyData of the walls at their current positions: a plane as a finite square patch around the
// particles, a box as its 6 faces, an STL wall as its triangles (cell data: wall index, the force
// on the wall, whether it is the `measured` one).
void write_walls_vtp(const Simulation& sim, const std::filesystem::path& file, int measured = -1);
// A snapshot series in one folder: particles_NNNNNN.vtp and (with walls) walls_NNNNNN.vtp, and
// the collections particles.pvd and walls.pvd that list every snapshot with its time
// (sim.time() x time_scale, s), rewritten atomically after each snapshot.
class VtkSeries {
 public:
  explicit VtkSeries(std::filesystem::path dir, double time_scale = 1, int measured_wall = -1);
  void write(const Simulation& sim);  // the next snapshot
  std::size_t size() const { return times_.size(); }

 private:
  std::filesystem::path dir_;
  double time_scale_ = 1;
  int measured_ = -1;
  std::vector<double> times_;
};

}  // namespace dem
