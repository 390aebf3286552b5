// diagnose/candidates.hpp — the physics-candidate registry. Each entry is a plug-in: name,
// description, where the physics acts, parameters with units, ranges and defaults, the signature
// it predicts, and the physics itself. Two kinds:
//  * measurement chain (machine_compliance, seating_offset, blade_friction): the model of the
//    frame, fixture and load cell between the specimen and the recorded numbers, applied to a
//    simulated curve by `apply`; no new DEM run.
//  * bond law (rate_dependence, bond_softening, strength_heterogeneity): options of the engine's
//    bond law (dem_core's rate-dependent strength, linear softening with a fracture energy,
//    Weibull strengths), handed to the simulator by `engine`; the diagnosis runs the simulator on a
//    grid of the candidate's parameter and fits through that grid (a surrogate over the parameter,
//    each of its points a full simulation with the physics in the bonds).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace diagnose {

/// Physics handed to a simulator: engine parameter name -> value. The names a simulator must
/// understand: strength_weibull_modulus (-), softening_ratio (-), rate_sensitivity (per decade),
/// reference_speed_mm_min (the test speed at which the rate law gives the base strength),
/// strength_scale (the critical stresses x this).
using Physics = std::vector<std::pair<std::string, double>>;

struct ParameterSpec {
    std::string name, unit, description;
    double low = 0, high = 1, default_value = 0;
    /// > 0: the upper bound is this x the smallest recorded peak force, in place of `high` (which
    /// holds where no peak is known): a force-valued parameter whose meaning is tied to the curve's
    /// scale, e.g. a toe that closes before the peak, follows the material (a 120 N seed's toe may
    /// close over 30 N, rice straw's over 7.5 N).
    double high_per_peak = 0;
};

/// The upper end of the range a fit searches `p` over, given the smallest recorded peak force
/// (0: none known): `p.high`, or `p.high_per_peak` x the peak where the parameter has one (never
/// below `p.low`).
///
///     upper_bound({"toe_force_N", "N", "", 0.05, 20.0, 2.0, 0.25}, 120.0)  // 30
double upper_bound(const ParameterSpec& p, double smallest_peak_N);

/// Why `value` is outside the parameter's physical domain, or "" where it is inside: finite, and
/// >= 0 (> 0 where the registry's range starts above 0, e.g. the force a seating layer closes over,
/// which divides). Only the floor is physical; the range's upper end is where the fit searches (a
/// compliance of 0.2 mm/N is a machine, though the registry's range ends at 0.05).
std::string unphysical(const ParameterSpec& p, double value);

/// A curve on its own displacement grid (mm, N), the state a candidate acts on.
struct CurveXY {
    std::vector<double> x_mm, force_N;
};

struct Candidate {
    std::string name, description;
    std::string acts_on;     ///< "measurement chain" | "bond law (engine)"
    std::string signature;   ///< the phases and signs of the residual it predicts
    std::vector<ParameterSpec> parameters;
    bool needs_two_speeds = false;  ///< cannot be told apart from stiffness at one speed
    int stage = 0;                  ///< 0 bond law, 1 load cell, 2 series (displacement) chain
    /// Measurement chain: modifies `c` in place for parameter values `p` at test speed `speed_mm_s`.
    std::function<void(CurveXY& c, const double* p, double speed_mm_s)> apply;
    /// Bond law: the engine physics for parameter values `p`; `slowest_speed_mm_min` is the slowest
    /// recording's speed (the rate law's reference), `calibrated_speed_mm_min` the speed the
    /// parameters were calibrated at (the strength there is kept). Engine candidates have one parameter.
    std::function<Physics(const double* p, double slowest_speed_mm_min, double calibrated_speed_mm_min)> engine;
    int grid_points = 17;           ///< engine candidates: simulations over the parameter's range
    bool acts_in_engine() const { return static_cast<bool>(engine); }
};

const std::vector<Candidate>& registry();
const Candidate& candidate(const std::string& name);  ///< throws std::invalid_argument listing the names

/// A candidate parameter's range set by the user. The registry's ranges are rice straw's (a
/// compliance up to 0.05 mm/N, a toe up to 3 mm against a peak of about 30 N); another material
/// sets its own, e.g. `[diagnose.ranges.machine_compliance] compliance_mm_per_N = [0.0, 0.2]` in the
/// config or `--range machine_compliance.compliance_mm_per_N=0:0.2`.
struct RangeOverride {
    std::string candidate, parameter;
    double low = 0, high = 0;
    std::string where;  ///< where it was given ("C.toml:42", "--range"), for messages
};

/// The registry with these ranges in place of its own: the default moved inside the range, a
/// per-peak cap dropped (the range is taken as given). Throws std::invalid_argument naming `where`
/// for an unknown candidate or parameter, a range given twice, or one that is not finite, empty,
/// or below the parameter's physical floor (a negative compliance, a toe force of 0).
std::vector<Candidate> registry_with(const std::vector<RangeOverride>& ranges);

/// Series elements in the displacement chain: x' = x + delta(F), followed along the machine's
/// monotone travel (a snap-back becomes a vertical drop, as a displacement-controlled machine sees it).
void series_element(CurveXY& c, const std::function<double(double)>& delta_mm);
/// The same element on a simulated curve whose forces are cell means (as a load cell reports):
/// the result keeps the curve's own cells, and a snap-back's drop within a cell shows as the
/// cell's mean. With delta = 0 the curve is returned unchanged. The candidates use this one.
///
///     CurveXY c{curve.displacement_mm, curve.force_N};                // cells of 0.01 mm
///     measured_series_element(c, [](double f) { return 0.03 * f; });  // 0.03 mm/N of machine
void measured_series_element(CurveXY& c, const std::function<double(double)>& delta_mm);

/// Moving average over +-h mm (on the curve's own grid, uniform or not).
std::vector<double> smoothed(const std::vector<double>& x, const std::vector<double>& f, double h);

/// Coefficient of variation of a Weibull variable with modulus m, and its inverse (m for a CV).
double weibull_cv(double m);
double weibull_modulus_for_cv(double cv);

}  // namespace diagnose
