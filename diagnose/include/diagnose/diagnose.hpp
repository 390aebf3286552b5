// diagnose/diagnose.hpp — where simulation and recording differ, which physics is missing, the
// refit. For each recording: simulate the same test (its speed), align, estimate the noise, locate
// the windows of significant residual. Then refit the unaugmented model (force and displacement
// scales standing for the calibrated stiffness and strength, an onset shift per recording) and each
// candidate of the registry with it, compare by BIC on the estimated noise and by leave-one-
// recording-out cross-validation, and name a candidate only when the evidence is decisive.
//
// Bond-law candidates act in the simulator: it runs on a grid of the candidate's parameter (at
// every recorded speed) and the fit interpolates between those curves; measurement-chain
// candidates transform the simulated curve. The after comparison is a full simulation with the
// corrected parameters and the winner's physics.
//
// Verdict rules (thresholds from statistics, not from the benchmark):
//  * ΔBIC = BIC(candidate) - BIC(unaugmented refit) < -10: "very strong" evidence (Kass & Raftery
//    1995, 2 ln B > 10), and the runner-up is at least 10 behind the winner (otherwise ambiguous);
//  * the candidate's refit removes at least 80 % of the located mismatch (|mean residual| x width
//    summed over the significant windows left by the unaugmented refit): it explains the mismatch;
//  * with two or more recordings, its leave-one-out prediction error is below the unaugmented one
//    (not for rate_dependence where a fold leaves recordings at one speed: it cannot be fitted there);
//  * rate_dependence needs recordings at two or more speeds (ratio >= 1.5);
//  * the unaugmented refit's chi-square exceeds its noise expectation (there is a misfit to explain);
//  * the tail of its residual does not slope significantly (align.hpp, tail_trend): no candidate
//    makes a slope there, so one that is left comes from outside the library (a drifting load cell);
//  * with a fine-structure simulator (the DEM) and the after-run, its ΔBIC stays below -10 with
//    both fits simulated in full (a fit resting on a similarity the DEM does not reproduce is no evidence);
//  * with any simulator and the after-run, its full simulation fits better (pooled NRMSE) than the
//    simulation as given: a fit that does not improve in full has not been shown to explain anything.
//  Winner when all hold; otherwise `unexplained` when a window or a significant tail trend remains
//  after the unaugmented refit, `none` when neither does.
//
// Example:
//   diagnose::Inputs in{recordings, diagnose::dem_simulator(scenario, overrides)};
//   diagnose::Diagnosis d = diagnose::diagnose({}, in);
//   std::cout << d.report();  d.write(out_dir);
#pragma once

#include "diagnose/align.hpp"
#include "diagnose/candidates.hpp"
#include "diagnose/recording.hpp"

#include <dem/curve.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace diagnose {

/// What simulates the test: the curve at a speed (mm/min) with the calibrated parameters scaled
/// by the similarity factors (force scale a: strengths x a, stiffnesses x a/b; displacement scale b)
/// and the bond-law physics of a candidate (empty: the calibrated model as it is).
struct Simulator {
    std::string name;
    std::function<dem::Curve(double speed_mm_min, double a, double b, const Physics& physics)> run;
    /// The corrected parameter set (TOML lines) for scales a, b and the physics.
    std::function<std::string(double a, double b, const Physics& physics)> corrected_parameters;
    /// Further calibrated parameters the refit may move (beyond what a and b stand for): the
    /// simulator takes Physics {name, d} as "this parameter x (1 + d)". The unaugmented refit and
    /// every candidate's move along each, linearised from one simulation at +10 %.
    std::vector<std::string> sensitivities;
    /// Other specimens the simulator can make (another packing of the same material): Physics
    /// {"specimen", k} for k = 1 .. specimens. 0: every run is the same specimen (no scatter term).
    int specimens = 0;
    /// Its curves carry the fine structure of single bond breaks, which a run at other parameters
    /// reorders (a DEM packing; not the fibre-bundle stand-in, whose breaks follow its strengths).
    /// The profile on simulated curves then leaves small moves to the similarity (docs/DIAGNOSE.md).
    bool fine_structure = false;
    /// It takes Physics {"travel_mm", L}: the run stops once its travel reaches L mm. The diagnosis
    /// passes it to every run after the as-given ones where the recordings end well before the
    /// simulated travel does (Options::travel_limit, docs/DIAGNOSE.md "Cost").
    bool travel_limit = false;
};

/// The calibrated parameters' prior SD where Options::calibrated_sd is unset.
inline constexpr double kDefaultCalibratedSd = 0.2;
/// Other specimens simulated per speed where Options::specimens is unset and the simulator's curves
/// have fine structure (the DEM) and it can make other specimens (a seeded packing).
inline constexpr int kDefaultSpecimens = 4;

struct Options {
    std::vector<std::string> candidates;   ///< empty: all of the registry
    /// Candidate parameters' ranges in place of the registry's (rice straw's): another material's
    /// compliance or toe (candidates.hpp, RangeOverride).
    std::vector<RangeOverride> ranges;
    AlignOptions align;
    double decisive_delta_bic = 10.0;      ///< Kass & Raftery "very strong"
    double speed_ratio_for_rate = 1.5;
    int starts = 4;                        ///< multi-start of each fit
    int profile_points = 8;                ///< values of a candidate's parameter profiled for a start
    int grid_refinements = 1;              ///< engine candidates: rounds of simulations added at the fitted value
    int recentre_rounds = 2;               ///< simulations again at the unaugmented refit's scales, and a refit from there
    double explained_area = 0.2;           ///< a winner leaves at most this share of the located mismatch
    int max_evaluations = 1500;            ///< per start
    double speed_tolerance = 0.05;         ///< a recording's speed vs the config's nominal speed (when not declared)
    double scale_tolerance = 5.0;          ///< recording peak / simulated peak outside [1/x, x]: units or material
    bool rerun = true;                     ///< the after comparison as a full simulation, which the winner must improve on the as-given one (and stay decisive in: with fine structure as simulated, without it refitted there, refit_in_full)
    /// The winner's magnitude gets a profile-likelihood interval on curves simulated again at each
    /// profiled value (a few simulations per speed); false: the curvature of chi-square alone.
    bool profile_interval = true;
    /// Where the curves have no fine structure, the profile is also taken at this many values
    /// spread evenly over the magnitude's range, so that a valley of the fit away from its value is
    /// seen (docs/DIAGNOSE.md, "The winner's magnitude"). 0 (the default): only stepped out from the
    /// fit's value. With 5, on eleven seeds of the stand-in benchmark: the same count of magnitudes
    /// within 20 %, three fewer intervals that wrongly claim to determine one, about 1.3 times the time.
    int profile_scan_values = 0;
    /// The winner's magnitude as the mean of its profile likelihood (exp(-chi-square / 2) over the
    /// profiled values, on the Birge-scaled noise) rather than the fit's value, where the full
    /// simulation there does not contradict it: on a flat profile the fit's value and the
    /// profile's minimum wander with the noise, the mean does not (docs/DIAGNOSE.md, "The
    /// winner's magnitude"). false (the default): the fit's value, or the profile's minimum where
    /// that contradicts it.
    bool magnitude_mean = false;
    /// Where the simulator can stop early (Simulator::travel_limit) and the recordings end well before
    /// the scenario's travel, every run is compared up to a reach that covers them
    /// (Diagnoser::set_travel_limit), and with this the runs after the as-given ones stop there;
    /// false: every run simulates the whole travel. The comparison, and so the diagnosis, is the same.
    bool travel_limit = true;
    /// Where a recording's pre-contact baseline is too short for its noise SD, and the simulation
    /// has no fine structure: the SD is taken again from the second differences of the unaugmented
    /// refit's residual where that is lower than the recording's own, which read the curve's bends
    /// as noise at a coarse sampling (docs/DIAGNOSE.md, Noise). false: the recording's own.
    bool refit_noise = true;
    /// Where the best candidate's residual is more correlated from sample to sample than the noise
    /// model (lag-1 autocorrelation beyond 3 SEs of the model's), every ΔBIC is re-weighted in the
    /// verdict by the efficiency that correlation implies (docs/DIAGNOSE.md, Verdict rules). false:
    /// not re-weighted (to measure what it changes).
    bool reweight_correlated_residual = true;
    /// With the specimen scatter and a simulator with fine structure (the DEM): the winner's ΔBIC on
    /// its own centre is compared with what a specimen difference alone gives it on each other
    /// specimen's version of a null recording (CandidateResult::delta_bic_specimen_nulls;
    /// docs/DIAGNOSE.md, Verdict rules); where it is not below min(0, those) − decisive_delta_bic,
    /// the evidence carries a caution. false: not computed.
    bool specimen_nulls = true;
    /// With specimen_nulls (validate() refuses it without): such a winner is not named (`unexplained`
    /// or `none`) rather than cautioned (`--specimen-null-rule`, or `[diagnose] specimen_null_rule`).
    /// false (the default): measured on the DEM recordings it took right names of recordings of the
    /// model's own packing away (docs/DIAGNOSE.md).
    bool specimen_null_rule = false;
    /// Called with one line as each stage begins (the unaugmented refit, each candidate's fit, the
    /// checks, the interval, the full simulation), with the time and the simulations so far: a
    /// diagnosis takes minutes with the DEM. `calibrate diagnose` prints them to stderr. Empty:
    /// silent. Example: `o.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };`
    std::function<void(const std::string&)> progress;
    /// Without fine structure, with the after-run: the winner and the unaugmented refit simulated
    /// again at all of their calibrated parameters (scales and the further factors' relative
    /// changes, which the fits move along linear sensitivities) and refitted there; the winner must
    /// stay decisive (docs/DIAGNOSE.md, Verdict rules). false: not checked.
    bool refit_in_full = true;
    /// Other specimens simulated per speed (where the simulator can make them): their pointwise
    /// scatter is the model's specimen-to-specimen variance, added to the noise's (a recording is
    /// another specimen than the simulated one). 0: the noise alone. Unset: kDefaultSpecimens where
    /// the simulator's curves have fine structure (the DEM, whose single bond breaks differ from
    /// one specimen to the next), none where they have not (the stand-in: one smooth specimen).
    /// With them the winner's profile interval is also widened by how far its magnitude moves when
    /// refitted on each specimen's version of the recordings ("profile+specimens").
    /// See docs/DIAGNOSE.md, "Specimen scatter", for what it gains and costs.
    std::optional<int> specimens;
    /// The calibrated parameters' uncertainty (1 SD, relative): every fit's scales and relative
    /// changes are held to them by a Gaussian prior on their logarithms, so that where the
    /// recordings do not tell a magnitude from a change of the calibrated parameters (a compliance
    /// against a shorter, stiffer specimen) the calibration decides (docs/DIAGNOSE.md). 0: no prior.
    /// (With the DEM it was off by default while the specimen scatter was: without that term it
    /// turned an independent seating recording into a wrong name, and with it, it takes a wrong
    /// name away; docs/DIAGNOSE.md.)
    double calibrated_sd = kDefaultCalibratedSd;
    /// Where no name is given only because candidates were not told apart: the after curves and the
    /// corrected parameters from the best of them, marked tentative (Diagnosis::tentative_correction),
    /// where its full simulation (with `rerun`) fits better than the unaugmented refit's and than the
    /// simulation as given. false: the unaugmented refit's, as for any `unexplained`.
    bool tentative_correction = true;
    /// Simulations run side by side where the diagnosis knows several that do not depend on each
    /// other (the other specimens, a centre's sensitivities, a grid's values, the profile's next
    /// values either side), each on a thread of its own. 0: one per core. The diagnosis is the same
    /// for any count (each simulation is the same on any thread); only its wall time changes. With
    /// a DEM scenario of several threads per simulation, jobs x threads should not exceed the cores.
    int jobs = 0;
    void validate() const;
};

struct Inputs {
    std::vector<Recording> recordings;
    Simulator simulator;
    double nominal_speed_mm_min = 0;       ///< the config's speed (0: not checked)
};

struct FittedParameter {
    std::string name, unit;
    double value = 0, ci_low = 0, ci_high = 0;  ///< 95 %
    std::string interval = "curvature";          ///< how: "curvature" of chi-square, "profile" (simulated again), or
                                                 ///< "profile+specimens" (widened by the other specimens' refits)
    double range_low = -std::numeric_limits<double>::infinity();  ///< the bounds it was fitted within
    double range_high = std::numeric_limits<double>::infinity();
    /// Non-empty where the full simulation contradicts the profile this interval comes from (its
    /// minimum, beyond the threshold below the fit's value on the profile, fits worse in full than
    /// the fit's value): why the interval does not determine the magnitude, however narrow it is.
    std::string contradicted;
};

/// Whether the interval [low, high] determines the estimate `value` to `fraction` (0.2: 20 %): it
/// lies within [value / (1 + fraction), value / (1 - fraction)], so the estimate is within
/// `fraction` of any true value inside it, and it does not reach an end of the parameter's range
/// [range_low, range_high]. An interval that does was cut there: the profile could not step past
/// the bound, the chi-square rise that defines it was never reached, and the estimate may sit on
/// the bound (benchmark seed 41, case 4: a compliance at the range's 0.05 mm/N with an interval
/// [0.04999, 0.05], the truth 0.040).
///
///     interval_determines(0.030, 0.026, 0.036)              // true: -13 %/+20 % of the estimate
///     interval_determines(0.030, 0.020, 0.050)              // false
///     interval_determines(0.050, 0.049, 0.050, 0.2, 0, 0.05) // false: at the range's end
bool interval_determines(double value, double low, double high, double fraction = 0.2,
                         double range_low = -std::numeric_limits<double>::infinity(),
                         double range_high = std::numeric_limits<double>::infinity());
/// Whether [low, high] reaches an end of [range_low, range_high] (within 1e-6 of its span).
bool interval_at_range_end(double low, double high, double range_low, double range_high);
/// The name of the first of a fit's parameters after its magnitude (the first) whose value sits at
/// an end of the range it was fitted within (within 1e-3 of its span); empty where none does. There
/// the bound, not the recordings, holds the fit, and the magnitude's profile is conditional on that
/// bound, so its interval does not determine the magnitude (benchmark seed 1, case 7: a seating
/// whose toe force sits at its range's upper end, a quarter of the peak).
///
///     parameter_at_range_end({{"toe_mm", "mm", 0.38, 0.23, 0.52, "profile", 0, 3},
///                             {"toe_force_N", "N", 10.32, 10.29, 10.36, "curvature", 0.05, 10.32}})  // "toe_force_N"
std::string parameter_at_range_end(const std::vector<FittedParameter>& ps);
/// A 95 % interval as the printout, the report and parameters.toml give it, to `digits`
/// significant digits; where the curvature gives none (the chi-square is flat or curved downward
/// along the parameter at the fit, so the pseudo-inverse of its Hessian has no positive variance
/// there and the bounds are NaN), says so rather than printing "[nan, nan]".
///
///     interval_text(0.01806, 0.02337)     // "[0.01806, 0.02337]"
///     interval_text(NAN, NAN, 3)          // "[none: the chi-square is not curved upward there]"
std::string interval_text(double low, double high, int digits = 4);
/// Whether the recordings determine a fit's magnitude (ps.front()) to `fraction`: its interval does
/// (interval_determines), no other parameter of the fit sits on its bound (parameter_at_range_end),
/// and the full simulation does not contradict the profile the interval comes from
/// (FittedParameter::contradicted). `calibrate bench diagnose` splits its magnitudes by this.
///
///     magnitude_determined({{"compliance_mm_per_N", "mm/N", 0.030, 0.026, 0.036, "profile", 0, 0.05}})  // true
bool magnitude_determined(const std::vector<FittedParameter>& ps, double fraction = 0.2);
/// The same rule given the magnitude and the name of another parameter of the fit on its bound
/// (parameter_at_range_end; empty where none is), as the benchmark keeps them.
bool magnitude_determined(const FittedParameter& magnitude, const std::string& other_on_bound, double fraction = 0.2);
/// How well the recordings determine a fit's magnitude (ps.front()) to `fraction`, as a phrase for
/// the notes and the report, by the rules of FittedParameter::contradicted, interval_at_range_end,
/// parameter_at_range_end and interval_determines, in that order (magnitude_determined); empty
/// where ps is.
///
///     determination({{"compliance_mm_per_N", "mm/N", 0.030, 0.026, 0.036, "profile", 0, 0.05}})
///         // "the recordings determine it to 20 %"
std::string determination(const std::vector<FittedParameter>& ps, double fraction = 0.2);

struct CandidateResult {
    std::string name;
    double signature_score = 0;   ///< cosine of the candidate's predicted change with the residual
    double chi2 = 0, bic = 0, aicc = 0, delta_bic = 0;
    double nrmse_before = 0, nrmse_after = 0;  ///< as given / after its refit (first recording... all pooled)
    double cv_error = -1, cv_error_base = -1;  ///< leave-one-out chi-square (-1: one recording, or a two-speed candidate whose folds leave one speed)
    int remaining_windows = 0;
    /// Share of the unaugmented refit's excess misfit (chi-square above its noise expectation) that
    /// the candidate's refit removes: 1 explains it all, 0 nothing; above 1 its χ² falls below the
    /// noise expectation (it fits some of the noise). A χ² over the whole curve, not the windows':
    /// it and remaining_area can both exceed 1.
    double explained_fraction = 0;
    /// The located mismatch left after its refit (sum of |mean residual| x width over the remaining
    /// windows) over the one left by the unaugmented refit: 0 removes it all, above 1 leaves more.
    double remaining_area = 1;
    /// The steepest slope left in the tail of its residual (align.hpp, tail_trend; the recording with
    /// the largest |z|) and its z: 0 without a tail long enough, or with the specimen scatter.
    double tail_trend_N_per_mm = 0, tail_trend_z = 0;
    /// Lag-1 autocorrelation of its standardised residual, pooled over the recordings, and how
    /// many free parameters its fit had: where the residual is more correlated than the noise
    /// model says, its ΔBIC is re-weighted in the verdict (docs/DIAGNOSE.md, Verdict rules).
    double residual_lag1 = 0;
    std::size_t free_parameters = 0;
    std::vector<FittedParameter> parameters;   ///< its own, then scale_force, scale_displacement
    /// With fine structure (the DEM): its ΔBIC against the unaugmented model refitted on the
    /// candidate's own centre simulation, the gain of its physics alone (docs/DIAGNOSE.md, Verdict
    /// rules); a candidate is counted only where this is decisive too. Unset without fine structure.
    std::optional<double> delta_bic_own_centre;
    /// With the specimen scatter, for the winner of the fits: its ΔBIC on each other specimen's
    /// version of a null recording (the unaugmented refit on its centre plus that specimen's
    /// difference from the simulated one), counted as the verdict counts it. Where its own ΔBIC
    /// (on its centre: delta_bic_own_centre, re-weighted as the nulls are) does not lie below
    /// min(0, the most negative of these) by the decisive margin, the evidence carries a caution, or
    /// with Options::specimen_null_rule it is not named (docs/DIAGNOSE.md, Verdict rules). Empty
    /// otherwise.
    std::vector<double> delta_bic_specimen_nulls;
    bool eligible = true;
    std::string note;
};

struct RecordingResult {
    AlignedRecording aligned;
    std::vector<double> sim_before_N, sim_after_N, residual_before_N, residual_after_N;
    std::vector<Window> windows;        ///< on the as-given simulation
    std::vector<Window> windows_refit;  ///< after the unaugmented refit
    double nrmse_before = 0, nrmse_after = 0, nrmse_rerun = -1;
    /// The specimen scatter on this recording's samples (SD of recording-vs-model differences between
    /// specimens, N): its RMS and maximum; 0 without the scatter term.
    double specimen_scatter_rms_N = 0, specimen_scatter_max_N = 0;
};

struct Diagnosis {
    std::string verdict;  ///< a candidate's name, "none" or "unexplained"
    std::string evidence;
    /// Where no name is given only because the recordings do not tell candidates apart: those that
    /// each pass every verdict rule but the runner-up's margin, within that margin of the best (by
    /// ΔBIC, best first; empty otherwise), e.g. {"strength_heterogeneity", "bond_softening"}.
    std::vector<std::string> indistinguishable;
    /// Where the verdict is `unexplained` only because candidates were not told apart: the best of
    /// them (indistinguishable.front()), whose fit the after curves and the corrected parameter set
    /// show, marked tentative, where its full simulation fits the recordings better than the
    /// unaugmented refit's and than the simulation as given (Options::tentative_correction). Not a
    /// verdict: the recordings do not say which of the pair it is, but either fits, and the user
    /// sees how. Empty otherwise.
    std::string tentative_correction;
    std::vector<FittedParameter> parameters;
    std::vector<CandidateResult> candidates;
    std::vector<RecordingResult> recordings;
    double base_bic = 0, base_chi2 = 0;
    std::vector<FittedParameter> base_parameters;
    std::string corrected_parameters;  ///< parameters.toml text
    double wall_s = 0;
    int simulations = 0;            ///< simulator runs
    double simulation_s = 0;        ///< their summed wall time (s): above wall_s where they ran side by side
    int simulations_at_once = 0;    ///< the most run side by side (Options::jobs)
    std::vector<std::string> notes;

    nlohmann::json to_json() const;
    std::string report() const;
    /// DIR/diagnosis.json, DIR/parameters.toml, DIR/report/index.html (gnuplot figures, base64).
    void write(const std::filesystem::path& dir) const;
};

Diagnosis diagnose(const Options& options, const Inputs& inputs);

/// Throws RecordingError when the simulated and recorded scales disagree (kN taken for N, a
/// parameter set from another material) or the speed does not match the config.
void check_scales(const AlignedRecording& a, const dem::Curve& sim, const Options& o);

}  // namespace diagnose
