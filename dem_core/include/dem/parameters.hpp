#pragma once
// Parameters of the engine: materials, pairs, bonds, walls, options. SI units.
#include <dem/errors.hpp>
#include <dem/vec3.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace dem {

struct Material {
  std::string name;
  double density = 1000;         // kg/m^3
  double shear_modulus = 1e6;    // Pa
  double poisson_ratio = 0.3;    // -
  void validate() const;         // throws InputError naming the material and the field
};

// Interaction properties of a material pair (EDEM: "interaction" tab).
struct PairProperties {
  double restitution = 0.5;      // coefficient of restitution, (0, 1]
  double static_friction = 0.5;  // Coulomb coefficient, >= 0
  double rolling_friction = 0.0; // constant directional torque coefficient, >= 0
  void validate() const;
};

// EDEM bond parameters (all bonds of a simulation share them), plus three optional extensions of
// the brittle Potyondy-Cundall bond, each off by default (dem_core/README.md, "Bond extensions"):
//  * strength heterogeneity: each bond's critical stresses times a factor w_b drawn, in bond order,
//    from a Weibull distribution of modulus m scaled to mean 1;
//  * softening: past its strength the bond's transmitted stress falls linearly to zero while its
//    elastic stress ratio grows from 1 to 1 + softening_ratio (linear cohesive law);
//  * rate-dependent strength: critical stresses times 1 + beta log10(max(rate, ref) / ref), rate the
//    bond's filtered physical deformation rate |v_rel| / L / speed_scale.
struct BondParameters {
  double normal_stiffness = 1e10;           // N/m^3 (stiffness per unit area)
  double tangential_stiffness = 1e10;       // N/m^3
  double critical_normal_stress = 1e12;     // Pa
  double critical_tangential_stress = 1e12; // Pa
  double radius = 0.5e-3;                   // bonded disk radius, m
  double strength_weibull_modulus = 0;      // -, Weibull modulus m of the strength factors; 0: all equal
  std::uint64_t strength_seed = 1;          // seed of the strength factors (drawn serially in bond order)
  double softening_ratio = 0;               // -, w: failure at elastic stress ratio 1 + w; 0: brittle
  double rate_sensitivity = 0;              // -, beta: strength gain per decade of deformation rate; 0: off
  double reference_rate = 1e-3;             // 1/s, the rate below which the strength is the static one
  double rate_filter_time = 0.005;          // s (physical), time constant of the per-bond rate filter
  // A pair bonded while its spheres overlap (a jittered lattice): false (the default), the bond
  // forms with the pair at rest and its contact counts the overlap from that distance; true, the
  // overlap's contact force acts from the start and the bond holds it (Potyondy & Cundall 2004's
  // locked-in forces; a jittered packing then breaks some bonds with nothing loading it).
  bool locked_in_overlap = false;
  // Whether any extension is on (the bond kernel then runs its extended variant).
  bool extended() const { return strength_weibull_modulus > 0 || softening_ratio > 0 || rate_sensitivity > 0; }
  void validate() const;
};

enum class WallKind { plane, box, mesh };
struct Triangle {
  Vec3 a, b, c;
};
struct WallSpec {
  std::string name;
  WallKind kind = WallKind::plane;
  int material = 0;
  Vec3 point, normal{0, 0, 1};      // plane: a point on it and the normal towards the particles
  Vec3 center, half_extents;        // box: axis-aligned
  std::vector<Triangle> triangles;  // mesh
  Vec3 velocity;                    // prescribed translation velocity, m/s
  double start_time = 0;            // s, the wall is at rest before
};
struct SimulationOptions {
  double time_step = 0;           // s; 0: automatic (safety * stable limit)
  double time_step_safety = 0.3;  // fraction of the stable limit
  bool allow_unstable_time_step = false;  // diagnosis only: accept an override above the limit
  double local_damping = 0.0;     // Cundall non-viscous damping coefficient in [0, 1)
  Vec3 gravity;                   // m/s^2
  double speed_scale = 1.0;       // quasi-static acceleration: prescribed speeds are this many times
                                  // the nominal ones; viscous terms see rates divided by it
  double mass_scale = 1.0;        // inertial masses are this many times the physical ones
  int threads = 0;                // OpenMP threads; 0: OpenMP default
  double skin = 0;                // Verlet skin, m; 0: 0.3 * smallest radius
  int blowup_check_every = 100;   // steps between NaN / energy-growth checks
  void validate() const;
};

}  // namespace dem
