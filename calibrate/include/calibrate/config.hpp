// calibrate/config.hpp — the calibration config (TOML): the material's scenario, the measured
// targets, the factors and the settings of every stage. Errors name the file, the line and the key
// ("calibration.toml:12: key 'factor[2].low': must be below high (5e10)"); unknown keys are errors.
//
// Example:
//   calibrate::Config config = calibrate::load_config("examples/rice_straw/calibration.toml");
//   std::cout << config.factors.size() << " factors, target " << config.targets[0].value << "\n";
#pragma once

#include "doe/design.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace calibrate {

/// A measured response the calibration must reproduce. `response` names a curve response:
/// peak_force_N | initial_slope_N_per_mm | energy_to_peak_J | displacement_at_peak_mm.
struct Target {
    std::string response;
    double value = 0.0;     ///< in the response's unit
    std::string unit;       ///< as the user labels it (e.g. "N"), for reports
    std::string source;     ///< where the measurement comes from
    double weight = 1.0;    ///< in the multi-response solve
};

/// A calibrated parameter: its name, unit and range, and the scenario key it sets.
struct FactorSpec {
    std::string name;
    std::string key;        ///< dotted scenario override key, e.g. bonds.normal_stiffness_N_m3
    std::string unit;
    double low = 0.0, high = 0.0;
    doe::Scale scale = doe::Scale::linear;
    std::optional<double> hold;  ///< value kept when screening drops the factor (default: centre)
    std::string where;           ///< "FILE:LINE" of its key, for messages about the key
    std::string low_where, high_where, hold_where;  ///< "FILE:LINE" of those values (empty: not given)
};

/// Where the command evaluator reads one response (command_evaluator.hpp): a CSV column (its last
/// row, maximum or minimum) or the first capture group of a regular expression.
struct CommandResponse {
    std::string file;               ///< in the evaluation's work directory; empty: the command's stdout
    std::string column;             ///< CSV column (a header name)
    std::string reduce = "last";    ///< last | max | min (of the column)
    std::string pattern;            ///< ECMAScript regex with one capture group (the last match is taken)
    double scale = 1.0;             ///< multiplies the value read (unit conversion, e.g. 1e-3 for N/m -> N/mm)
};

/// evaluator.kind = "command": an external simulator (EDEM batch, Yade, LIGGGHTS, a script) run once
/// per evaluation.
struct CommandSpec {
    std::string command;            ///< shell command; {name} placeholders (factor names, override keys, seed, key, work_dir)
    std::vector<std::filesystem::path> templates;  ///< absolute; rendered into the work dir ("x.py.in" -> "x.py")
    std::string curve_file;         ///< CSV of the force–displacement curve: all four responses from it
    std::string curve_displacement = "displacement_mm";
    std::string curve_force = "force_N";
    double curve_displacement_scale = 1.0, curve_force_scale = 1.0;  ///< to mm and N
    std::map<std::string, CommandResponse> responses;  ///< response name -> where (overrides the curve's)
    double timeout_s = 0.0;         ///< per run; 0: none
    std::filesystem::path work_dir; ///< absolute; kept work dirs <work_dir>/<key>; empty: temporary ones, removed after success
    std::string version;            ///< the simulator's version, part of every key
};

struct EvaluatorSpec {
    std::string kind = "dem";     ///< dem | model | command
    CommandSpec command;          ///< kind = "command"
    int threads = 1;              ///< DEM threads per evaluation
    // kind = "model": a closed-form stand-in F = base * prod (x_i / ref_i)^p_i (ref = factor centre),
    // with a curvature term and optional multiplicative noise, for tests and trying the pipeline.
    double base = 30.0;
    std::map<std::string, double> exponents;  ///< factor name -> exponent (absent: 0)
    double curvature = 0.0;       ///< F *= exp(-curvature * sum(log(x/ref))^2): a maximum, like Table 11
    double noise_cv = 0.0;        ///< coefficient of variation of the packing noise
    double delay_ms = 0.0;        ///< wall time of each evaluation (kill/resume tests)
    double fail_above_N = 0.0;    ///< > 0: evaluations whose force would exceed this fail (a blow-up)
};

struct ScreeningSpec {
    int runs = 12;                ///< Plackett–Burman runs: 12, 20 or 24
    double alpha = 0.05;
    int keep = 0;                 ///< > 0: keep this many factors by |effect| (the paper keeps 3)
    int center_replicates = 0;    ///< centre points, to measure the packing noise
};

struct SteepestSpec {
    double base_step = 0.5;       ///< coded step of the base factor
    std::string base_factor;      ///< empty: the largest |effect|
    int steps = 4;
    std::string on_no_bracket = "extend";  ///< extend | stop
    int max_steps = 8;            ///< total steps when extending
};

struct ResponseSurfaceSpec {
    std::string design = "box_behnken";  ///< box_behnken | central_composite
    int center = 3;
    std::string alpha = "rotatable";     ///< ccd: rotatable | face | orthogonal
    double lack_of_fit_alpha = 0.05;
    double min_pred_r2 = 0.5;
};

struct SolveSpec {
    int starts = 32;
    std::string ranking = "center";      ///< center | sensitivity
    int max_solutions = 8;
};

struct VerificationSpec {
    int replicates = 5;
    double acceptance_percent = 2.0;     ///< |mean - target| / target accepted
    double interval_percent = 5.0;       ///< the 95 % interval of the mean must lie within ± this
};

/// When the verification mean misses the acceptance band: Newton/secant steps on the simulation
/// itself along the response surface's gradient at the solution, each verified with the replicates.
struct RefinementSpec {
    bool enabled = true;
    int max_iterations = 3;              ///< verified corrections at most
    double max_step = 1.0;               ///< coded units (of the response-surface region) per iteration
};

struct NoiseSpec {
    std::string seed_key;                ///< scenario key that receives the packing seed (empty: none)
    bool common_random_numbers = true;   ///< the same packings for every point of a stage
    int design_replicates = 1;           ///< each design point run this many times
};

struct FaultSpec {
    int retries = 1;
    std::string on_failure = "exclude";  ///< exclude | stop
};

/// `[diagnose.ranges.CANDIDATE] PARAMETER = [low, high]`: a diagnosis candidate's parameter range
/// for this material (calibrate diagnose; the names are checked against its registry there).
struct DiagnoseRangeSpec {
    std::string candidate, parameter;
    double low = 0, high = 0;
    std::string where;  ///< "FILE:LINE"
};

/// `[diagnose]`: `candidates = ["machine_compliance", ...]`, the candidates a diagnosis of this
/// material tests when `--candidates` is not given (empty: all of the registry; a platen test has
/// no blade to carry friction), with where it was given; and the ranges.
struct DiagnoseSpec {
    std::vector<std::string> candidates;
    std::vector<std::string> candidates_where;  ///< "FILE:LINE" of each name
    std::vector<DiagnoseRangeSpec> ranges;
    /// `specimens = N`: the other specimens (packings) a diagnosis simulates per speed for the
    /// specimen scatter when `--specimens` is not given (unset: diagnose::kDefaultSpecimens with the
    /// DEM). A material whose runs are cheap and whose packings spread widely wants more; e.g.
    /// `[diagnose]` `specimens = 16` (examples/wheat_straw_bending, docs/DIAGNOSE.md).
    std::optional<int> specimens;
    /// `specimen_null_rule = true`: a winner within what a specimen difference alone gives it is not
    /// named (diagnose::Options::specimen_null_rule, as `--specimen-null-rule`); unset or false: a
    /// caution in the evidence. Worth it where the specimens sample the packings' spread well.
    bool specimen_null_rule = false;
};

struct Config {
    std::filesystem::path path;          ///< the config file
    std::string text;                    ///< the TOML text read (its FNV-1a marks a run's summary.json)
    std::string name;
    std::filesystem::path scenario;      ///< absolute (relative paths are taken from the config's directory)
    std::uint64_t seed = 1;
    std::vector<Target> targets;
    std::vector<FactorSpec> factors;
    std::map<std::string, std::string> fixed;   ///< scenario key -> TOML value text, every evaluation
    std::map<std::string, std::string> fixed_where;  ///< scenario key -> "FILE:LINE" of its [fixed] entry
    EvaluatorSpec evaluator;
    ScreeningSpec screening;
    SteepestSpec steepest;
    ResponseSurfaceSpec response_surface;
    SolveSpec solve;
    VerificationSpec verification;
    RefinementSpec refinement;
    NoiseSpec noise;
    FaultSpec faults;
    DiagnoseSpec diagnose;
    int jobs = 0;                        ///< 0: all cores

    /// The factors as a doe::Coding (codes = factor names).
    doe::Coding coding() const;
    std::size_t factor_index(const std::string& name) const;  ///< throws doe::InputError
};

/// The unit a name ends in by the project's convention (peak_force_N -> "N", initial_slope_N_per_mm
/// -> "N/mm", bonds.radius_mm -> "mm"); "" where the name states none.
std::string unit_of_name(const std::string& name);

/// The curve responses a target may name.
const std::vector<std::string>& known_responses();

/// Reads and validates a config. Throws doe::InputError "FILE:LINE: key 'K': what is wrong".
Config load_config(const std::filesystem::path& path);
Config parse_config(const std::string& toml_text, const std::filesystem::path& source);

}  // namespace calibrate
