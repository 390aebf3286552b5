// diagnose/bundle.hpp — a fast stand-in for the straw shear DEM (tests and `calibrate bench
// diagnose`): a fibre bundle of N bonds (linear elastic, with the three bond-law options of
// dem_core: Weibull strengths, linear softening past the strength, log-linear rate-dependent
// strength) cut by a blade through a Hertzian blade contact in series, with the measurement chain
// (compliance, seating layer, blade friction) and out-of-library effects for the benchmark's
// generator. As a Simulator it takes the same Physics names as the DEM simulator.
#pragma once

#include "diagnose/diagnose.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace diagnose {

struct BundleParams {
    double stiffness_N_mm = 30.0;   ///< bundle stiffness (all bonds engaged)
    double break_mm = 1.8;          ///< mean bond break displacement (peak ~ 36 N: the paper's 35.68 N)
    double engagement_mm = 1.2;     ///< the blade engages the bonds progressively over this travel (the
                                    ///< straw wall is cut across its section), so the drop is gradual as in
                                    ///< the DEM, not a brittle step
    double contact_N_mm15 = 60.0;   ///< Hertz blade contact, F = k d^1.5
    double strength_cv = 0.0;       ///< Weibull scatter of the strengths (CV; the modulus from it)
    double softening_ratio = 0.0;   ///< softening travel / break travel of each bond (0: brittle)
    double rate_sensitivity = 0.0;  ///< strength gain per decade of speed above the reference
    double reference_speed_mm_min = 60.0;
    double compliance_mm_per_N = 0.0, toe_mm = 0.0, toe_force_N = 1.0, friction = 0.0;
    // out-of-library effects (benchmark)
    double node_fraction = 0.0;     ///< a share of the bonds 2.2x stronger (a node in the straw)
    double drift_N_per_mm = 0.0;    ///< load-cell drift
    double stick_slip_N = 0.0;      ///< post-peak oscillation amplitude
    double travel_mm = 8.0;
    int bonds = 1500;
};

/// The curve at a speed in mm/min: 1 point per 0.01 mm of travel, each the mean over its cell (as a
/// load cell's filter averages), so the 1500 bond breaks are not aliased onto the grid.
dem::Curve bundle_curve(const BundleParams& p, double speed_mm_min);
/// The simulator over nominal parameters (a scales the strength, b the break displacement); its
/// Physics: strength_weibull_modulus, softening_ratio, rate_sensitivity, reference_speed_mm_min.
Simulator bundle_simulator(const BundleParams& nominal);

struct BenchOptions {
    int per_candidate = 5, null_cases = 5, out_of_library = 3;
    std::uint64_t seed = 1;
    bool quick = false;  ///< fewer fit starts (tests)
    std::string only;    ///< one candidate (empty: all)
    bool verbose = false; ///< each case's verdict, evidence and candidate table on stderr
    int only_case = 0;    ///< > 0: diagnose this case alone (its recordings as in the full run of the seed)
    bool curvature_intervals = false;  ///< Options::profile_interval off: the estimate and interval of the similarity fit
    bool recording_noise = false;      ///< Options::refit_noise off: the noise SD from each recording alone
    bool no_refit_in_full = false;     ///< Options::refit_in_full off: the winner not checked at all of its parameters simulated again
    bool no_tentative_correction = false;  ///< Options::tentative_correction off: the after curves the unaugmented refit's where not named
    double calibrated_sd = Options{}.calibrated_sd;  ///< Options::calibrated_sd (0: no prior on the calibrated parameters)
    int recentre_rounds = Options{}.recentre_rounds; ///< Options::recentre_rounds (0: the fits by similarity alone)
    double pre_contact_span = AlignOptions{}.pre_contact_span;  ///< Options::align.pre_contact_span (0: the fits from the onset on)
    /// Cases diagnosed side by side (0: one per core), each diagnosis with one simulation at a
    /// time: the stand-in's simulations are a small part of a diagnosis, its fits the rest. The
    /// results and the report are the same for any count (their order is the cases'), only the
    /// wall time changes.
    int jobs = 0;
    int profile_scan_values = Options{}.profile_scan_values;  ///< Options::profile_scan_values (0: the profile stepped out from the fit's value only)
    bool magnitude_mean = Options{}.magnitude_mean;  ///< Options::magnitude_mean
    /// Non-empty: each case's diagnosis written to OUT/case<N> as `calibrate diagnose --out` writes it
    /// (diagnosis.json, parameters.toml, report/), to look into a case.
    std::string out_dir;
};
struct BenchCase {
    std::string truth, verdict;
    std::vector<std::string> indistinguishable;  ///< Diagnosis::indistinguishable: not named for want of a margin
    std::string tentative_correction;            ///< Diagnosis::tentative_correction: the after curves' model where not named
    double magnitude_true = 0, magnitude_found = 0;
    double magnitude_ci_low = 0, magnitude_ci_high = 0;  ///< its 95 % interval from the fit
    double magnitude_range_low = -std::numeric_limits<double>::infinity();  ///< the range it was fitted within
    double magnitude_range_high = std::numeric_limits<double>::infinity();
    std::string parameter_at_range_end;  ///< of the fit's other parameters, one on its bound (parameter_at_range_end)
    bool profile_contradicted = false;   ///< the magnitude's profile contradicted by the full simulation (FittedParameter::contradicted)
    double nrmse_before = 0, nrmse_after = 0;
    double noise_percent = 0, sampling_hz = 0;
    double noise_sd_ratio = 0;  ///< the diagnosis's noise SD over the one added, mean over the recordings
    int recordings = 1;
};
struct BenchResult {
    std::vector<BenchCase> cases;
    double wall_s = 0;
    std::string report() const;  ///< confusion matrix, NRMSE before/after, magnitude errors, targets
};
BenchResult run_bench(const BenchOptions& o);

/// A synthetic recording (CSV text, labelled synthetic, Instron-style columns with a units row and
/// the speed in the preamble) of any simulated curve: white noise of noise_percent of its peak,
/// sampled at sampling_hz, a baseline offset, pre-contact travel. `calibrate synthesize-recording`
/// makes one from a `calibrate simulate` curve (with a measurement-chain effect applied first).
std::string synthetic_recording_csv(const dem::Curve& curve, double speed_mm_min, double noise_percent, double sampling_hz, double baseline_N,
                                    double precontact_mm, std::uint64_t seed, const std::string& how_made);
/// The same from a bundle curve.
std::string synthetic_recording_csv(const BundleParams& truth, double speed_mm_min, double noise_percent, double sampling_hz,
                                    double baseline_N, double precontact_mm, std::uint64_t seed, const std::string& how_made);

}  // namespace diagnose
