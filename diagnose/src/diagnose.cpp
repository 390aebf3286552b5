// The diagnosis: simulate, align, locate, fit candidates, decide. See diagnose/diagnose.hpp.
#include "diagnose/diagnose.hpp"

#include "fit.hpp"
#include "side_by_side.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>

namespace diagnose {

namespace {
enum class RangeEnd { bottom, top };
// Whether a fitted value sits at an end of the finite range it was fitted within (within 1e-3 of
// its span): there the bound, not the recordings, holds the fit.
bool fitted_at_range_end(const FittedParameter& p, RangeEnd end) {
    const double span = p.range_high - p.range_low;
    if (!std::isfinite(span) || !(span > 0)) return false;
    return end == RangeEnd::top ? p.value >= p.range_high - 1e-3 * span : p.value <= p.range_low + 1e-3 * span;
}
}  // namespace

using namespace detail;

/// The profile on simulated curves leaves moves of the scales up to this to the similarity (see
/// Diagnoser::profile_interval).
constexpr double kSimilarityTrusted = 0.05;

/// A profile value's refit is simulated again at its own scales at most this many times (see there).
constexpr int kProfileRecentreRounds = 3;

namespace {

/// Where a recording's samples fall on a simulated curve's displacement axis, with the as-given
/// alignment: the curves put on one another where they cross 30 % of the recorded peak.
std::vector<double> sample_points(const Data& d, const CurveXY& sim) {
    const double anchor = first_crossing(sim.x_mm, sim.force_N, d.level_N) - d.x_at_level;
    std::vector<double> q(d.grid.size());
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = d.grid[i] + anchor;
    return q;
}

/// The model's specimen-to-specimen variance on a recording's samples (N^2). The simulated specimen
/// and `others` (other packings, a = b = 1) give a pointwise sample variance on the simulation's
/// displacement axis, smoothed over +-5 % of the peak travel (K + 1 curves alone scatter by
/// sqrt(2/K)). A recording is a further specimen and the model one of them, so their difference
/// varies by twice that. Placed on the recording's samples with the as-given alignment (the curves
/// put on one another where they cross 30 % of the recorded peak).
///
/// This is conservative on purpose: the refit's scales absorb the smooth part of a specimen's
/// difference (its peak force and travel), and the variance keeps it. The variance left after a
/// refit of each other specimen is about 40 % of this one, but with it the bond-law candidates
/// won on specimen differences alone: each grid simulation breaks its bonds in its own order, and
/// choosing the grid value whose fine structure happens to match the recording's specimen gains
/// chi-square (seen on recordings made from other packings: a softening taken for compliance).
std::vector<double> specimen_variance(const Data& d, const std::vector<CurveXY>& others) {
    const std::vector<double>& x = d.sim.x_mm;
    const std::size_t n = x.size(), K = others.size();
    std::vector<std::vector<double>> f{d.sim.force_N};
    for (const auto& c : others) f.push_back(interpolate(c.x_mm, c.force_N, x));
    std::vector<double> var(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        double mean = 0;
        for (const auto& fk : f) mean += fk[i];
        mean /= static_cast<double>(K + 1);
        double ss = 0;
        for (const auto& fk : f) ss += (fk[i] - mean) * (fk[i] - mean);
        var[i] = 2.0 * ss / static_cast<double>(K);
    }
    const std::size_t ip = std::max_element(d.sim.force_N.begin(), d.sim.force_N.end()) - d.sim.force_N.begin();
    var = smoothed(x, var, 0.05 * std::max(1e-6, x[ip]));
    return interpolate(x, var, sample_points(d, d.sim));
}

}  // namespace

template <class T>
void append(std::vector<T>& to, std::vector<T> more) {
    to.insert(to.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
}

/// The diagnosis's simulations. Each (speed, scales, physics) is run once and kept; where a stage
/// knows several runs that do not depend on each other (the other specimens, a centre's
/// sensitivities, a grid's values, the profile's next values either side), prefetch() runs them
/// side by side, one per thread, up to Options::jobs at a time. A simulation gives the same curve
/// on any thread and in any order (dem_core with its threads as configured; the stand-in is a pure
/// function), so the diagnosis does not depend on the count, only its wall time does.
class Simulations {
public:
    struct Request {
        double speed_mm_min, a, b;
        Physics physics;
        bool operator<(const Request& o) const { return std::tie(speed_mm_min, a, b, physics) < std::tie(o.speed_mm_min, o.a, o.b, o.physics); }
    };
    /// jobs: at most this many at a time (0: one per core).
    Simulations(const Simulator& simulator, int jobs) : jobs(jobs_or_cores(jobs)), simulator(simulator) {}

    /// The curve of one run: from the runs so far, else simulated now.
    const dem::Curve& run(double speed_mm_min, double a, double b, const Physics& physics) {
        Request q{speed_mm_min, a, b, physics};
        if (auto it = done.find(q); it != done.end()) return it->second;
        prefetch({q});
        return done.at(q);
    }

    /// Runs the requests not run yet, up to `jobs` at a time. An error of a run is thrown after all
    /// have ended (the first in the requests' order), so no thread outlives the call.
    void prefetch(const std::vector<Request>& requests) {
        std::vector<Request> todo;
        for (const auto& q : requests)
            if (!done.count(q) && std::none_of(todo.begin(), todo.end(), [&](const Request& t) { return !(t < q) && !(q < t); })) todo.push_back(q);
        if (todo.empty()) return;
        std::vector<dem::Curve> curves(todo.size());
        std::vector<double> seconds(todo.size(), 0.0);
        const int n_threads = side_by_side(todo.size(), jobs, [&](std::size_t i) {
            const auto t0 = std::chrono::steady_clock::now();
            Physics physics = todo[i].physics;
            if (reach_mm > 0 && stop_at_reach) physics.push_back({"travel_mm", reach_mm});
            curves[i] = simulator.run(todo[i].speed_mm_min, todo[i].a, todo[i].b, physics);
            if (reach_mm > 0) cut(curves[i], reach_mm);
            seconds[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        });
        for (std::size_t i = 0; i < todo.size(); ++i) {
            busy_s += seconds[i];
            done.emplace(std::move(todo[i]), std::move(curves[i]));
        }
        runs += static_cast<int>(todo.size());
        most_at_once = std::max(most_at_once, n_threads);
    }

    /// Whether every one of the requests has been run.
    bool has(const std::vector<Request>& requests) const {
        return std::all_of(requests.begin(), requests.end(), [&](const Request& q) { return done.count(q) > 0; });
    }

    const int jobs;
    /// Every run's curve from here on, and those run so far, hold only their samples before this
    /// travel (mm, the runs' own; 0: the whole curve), and with `stop_at_reach` the runs stop there
    /// (a simulator that takes it: Simulator::travel_limit). A run that stops there and one that
    /// does not then give the same curve. Not part of a request.
    void set_reach(double travel_mm, bool stop) {
        reach_mm = travel_mm, stop_at_reach = stop;
        for (auto& [q, c] : done) cut(c, reach_mm);
    }
    /// A curve's samples before `travel_mm` (its first sample at or beyond it dropped too: a run
    /// stopped there has one the whole run lacks).
    static void cut(dem::Curve& c, double travel_mm) {
        const std::size_t n = samples_before(c.displacement_mm, travel_mm);
        c.time_s.resize(n), c.displacement_mm.resize(n), c.force_N.resize(n);
        for (auto& e : c.extra) e.resize(n);
    }
    static void cut(CurveXY& c, double x_mm) {
        const std::size_t n = samples_before(c.x_mm, x_mm);
        c.x_mm.resize(n), c.force_N.resize(n);
    }
    /// How many of the samples at x (ascending) a cut at `at` keeps: those before it, or all where
    /// fewer than two lie before it.
    static std::size_t samples_before(const std::vector<double>& x, double at) {
        const auto n = static_cast<std::size_t>(std::lower_bound(x.begin(), x.end(), at) - x.begin());
        return n < 2 ? x.size() : n;
    }
    double reach_mm = 0;
    bool stop_at_reach = false;
    int runs = 0;          // simulations run
    double busy_s = 0;     // their summed wall time (s)
    int most_at_once = 0;  // the most run side by side

private:
    const Simulator& simulator;
    std::map<Request, dem::Curve> done;
};

void Options::validate() const {
    align.validate();
    for (const auto& c : candidates) candidate(c);
    try {
        registry_with(ranges);
    } catch (const std::invalid_argument& e) {
        throw RecordingError(e.what());
    }
    if (!(decisive_delta_bic > 0)) throw RecordingError(fmt::format("diagnose options: decisive_delta_bic must be > 0 (got {})", decisive_delta_bic));
    if (!(explained_area >= 0 && explained_area < 1))
        throw RecordingError(fmt::format("diagnose options: explained_area must be in [0, 1) (got {})", explained_area));
    if (profile_scan_values < 0)
        throw RecordingError(fmt::format("diagnose options: profile_scan_values must be >= 0 (got {})", profile_scan_values));
    if (profile_points < 1) throw RecordingError(fmt::format("diagnose options: profile_points must be >= 1 (got {})", profile_points));
    if (grid_refinements < 0) throw RecordingError(fmt::format("diagnose options: grid_refinements must be >= 0 (got {})", grid_refinements));
    if (!(calibrated_sd >= 0)) throw RecordingError(fmt::format("diagnose options: calibrated_sd must be >= 0 (got {})", calibrated_sd));
    if (recentre_rounds < 0) throw RecordingError(fmt::format("diagnose options: recentre_rounds must be >= 0 (got {})", recentre_rounds));
    if (jobs < 0) throw RecordingError(fmt::format("diagnose options: jobs must be >= 0 (got {})", jobs));
    if (specimens && *specimens < 0) throw RecordingError(fmt::format("diagnose options: specimens must be >= 0 (got {})", *specimens));
    if (starts < 1) throw RecordingError(fmt::format("diagnose options: starts must be >= 1 (got {})", starts));
    if (max_evaluations < 10) throw RecordingError(fmt::format("diagnose options: max_evaluations must be >= 10 (got {})", max_evaluations));
    if (!(scale_tolerance > 1)) throw RecordingError(fmt::format("diagnose options: scale_tolerance must be > 1 (got {})", scale_tolerance));
    // The rule acts on the check's nulls: asked for without them it would do nothing, silently.
    if (specimen_null_rule && !specimen_nulls)
        throw RecordingError("diagnose options: specimen_null_rule needs specimen_nulls (--specimen-null-rule with --no-specimen-nulls would do nothing)");
}

void check_scales(const AlignedRecording& a, const dem::Curve& sim, const Options& o) {
    const double ps = sim.size() ? sim.peak_force_N() : 0;
    if (!(ps > 0)) throw RecordingError(fmt::format("{}: the simulation carries no force (peak {} N): nothing to compare", a.source, ps));
    const double ratio = a.peak_N / ps;
    if (ratio >= 1 / o.scale_tolerance && ratio <= o.scale_tolerance) return;
    const double l = std::log10(ratio);
    if (std::abs(l - 3) < 0.5)
        throw RecordingError(fmt::format("{}: the recording's peak ({:.4g} N) is about 1000 times the simulation's ({:.4g} N): is the force in N "
                                         "labelled kN? Fix the units row or map it: --map force=NAME:N", a.source, a.peak_N, ps));
    if (std::abs(l + 3) < 0.5)
        throw RecordingError(fmt::format("{}: the recording's peak ({:.4g} N) is about 1/1000 of the simulation's ({:.4g} N): is the force in kN "
                                         "taken for N? Fix the units row or map it: --map force=NAME:kN", a.source, a.peak_N, ps));
    // a tenth (or ten times): daN or kgf (9.81 N) taken for N, or N for them, before another
    // material (helper-51's daN recording labelled N, 0.0971 times, was only asked about that)
    if (std::abs(std::abs(l) - 1) < 0.15)
        throw RecordingError(fmt::format("{}: the recording's peak ({:.4g} N) is about {} the simulation's ({:.4g} N): {}? Fix the units row or "
                                         "map it ({}); else a parameter set from another material or another test. Nothing is rescaled "
                                         "silently",
                                         a.source, a.peak_N, l < 0 ? "1/10 of" : "10 times", ps,
                                         l < 0 ? "is the force in daN (or kgf, 9.81 N) taken for N" : "is the force in N labelled daN (or kgf)",
                                         l < 0 ? "--map force=NAME:daN, or NAME:kgf" : "--map force=NAME:N"));
    throw RecordingError(fmt::format("{}: the recording's peak ({:.4g} N) is {:.3g} times the simulation's ({:.4g} N), outside [1/{}, {}]: a "
                                     "parameter set from another material or another test? Nothing is rescaled silently",
                                     a.source, a.peak_N, ratio, ps, o.scale_tolerance, o.scale_tolerance));
}

namespace {

// A recording's weight (efficiency / sigma^2) and its baseline correction's prior from its noise:
// the median of the baseline samples the fits do not compare, SE 1.2533 sigma / sqrt(n x
// efficiency). Where the fits compare them all (the pre-contact samples kept, AlignOptions::
// pre_contact_span) no prior: those samples hold the baseline in the chi-square already, and their
// median again as a prior would count them twice.
void set_noise_weights(Data& d, const AlignedRecording& a) {
    const auto n_out = static_cast<double>(a.baseline_samples_not_kept);
    d.baseline_prior_N = a.baseline_not_kept_N;
    d.baseline_se_N = n_out > 0 ? 1.2533 * a.noise.sigma_N / std::sqrt(std::max(1.0, n_out * d.eff)) : std::numeric_limits<double>::infinity();
    d.w = d.eff / (a.noise.sigma_N * a.noise.sigma_N);
}

// the located mismatch as an area: sum over windows of |mean residual| x width, N mm, relative to
// the recording's peak (so recordings weigh alike)
double area_of(const std::vector<Window>& ws, double peak) {
    double a = 0;
    for (const auto& w : ws) a += std::abs(w.mean_residual_N) * (w.to_mm - w.from_mm) / std::max(1e-12, peak);
    return a;
}

// scales reported against the calibrated parameters as given
std::vector<FittedParameter> absolute_scales(std::vector<FittedParameter> ps, double a, double b) {
    for (auto& p : ps) {
        const double k = p.name == "scale_force" ? a : p.name == "scale_displacement" ? b : 1.0;
        p.value *= k, p.ci_low *= k, p.ci_high *= k, p.range_low *= k, p.range_high *= k;
    }
    return ps;
}

/// The calibrated parameters a refit moved beyond two SDs of their prior (Options::calibrated_sd,
/// on the logarithm of the scale or of 1 + the relative change, as prior_chi2 counts them), e.g.
/// "scale_displacement 1.665 (+66 %, 2.5 SD)"; empty where none did or there is no prior.
std::string far_moves(const std::vector<FittedParameter>& ps, double sd) {
    std::string out;
    if (!(sd > 0)) return out;
    for (const auto& p : ps) {
        const bool scale = p.name.rfind("scale_", 0) == 0, relative = p.name.rfind("relative_change:", 0) == 0;
        if (!scale && !relative) continue;
        const double factor = scale ? p.value : 1 + p.value;
        if (!(factor > 0)) continue;
        const double z = std::abs(std::log(factor)) / sd;
        if (z > 2)
            out += fmt::format("{}{} {:.4g} ({:+.0f} %, {:.1f} SD)", out.empty() ? "" : ", ", p.name, p.value, 100 * (factor - 1), z);
    }
    return out;
}

/// The winner's magnitude from the profile on simulated curves (Diagnoser::profile_interval).
struct ProfileInterval {
    double low = 0, high = 0, threshold = 3.84, curvature_low = 0, curvature_high = 0;
    int evaluations = 0;
    int values = 0, scanned = 0;  // values profiled, and of them those spread over the range (Profile::scan)
    std::vector<double> best_th;  // the fit at the profile's minimum (scales relative to the candidate's centre)
    double best_chi2 = 0, hat_chi2 = 0;  // chi-square there, and at the fit's value simulated again
    // Options::magnitude_mean: the profile likelihood's mean, and the fit there (empty: not asked)
    double mean = 0, mean_chi2 = 0;
    std::vector<double> mean_th;
};

/// One diagnosis, stage by stage: diagnose() below is their sequence. The stages share the
/// recordings as compared (`ds`: each with its simulation, sensitivities and weights), the
/// unaugmented refit and each candidate's fit; each stage's comment says what it adds.
class Diagnoser {
public:
    Diagnoser(const Options& options, const Inputs& inputs)
        : o(options), in(inputs), R(inputs.recordings.size()),
          specimens_asked(options.specimens ? *options.specimens : inputs.simulator.fine_structure ? kDefaultSpecimens : 0),
          simulations(inputs.simulator, options.jobs), library(registry_with(options.ranges)) {}
    /// 1. Each recording aligned, simulated at its speed with the calibrated parameters as given, its
    /// noise and weights, and the windows where the as-given simulation differs significantly.
    void compare_as_given();
    /// 1b. Where the recordings end well before the as-given simulations do, the travel every later
    /// run is compared to and, by default, stops at (Simulations::set_reach), with a note.
    void set_travel_limit();
    /// 2. The unaugmented refit of the calibrated parameters (re-centred), its chi-square, windows and
    /// cross-validation error: what every candidate is compared with.
    void refit_unaugmented();
    /// 3. Each candidate fitted together with the calibrated parameters, re-centred on its own scales
    /// (an engine candidate over its grid of simulations).
    void fit_candidates();
    /// 3a. A note naming each candidate parameter fitted at the top of its range.
    void note_fits_held_by_ranges();
    /// 4. The verdict, its evidence and the winner's parameters; returns the winner (empty: `none` or
    /// `unexplained`).
    std::string decide();
    /// 4b. With a fine-structure simulator (the DEM) and Options::rerun, the winner confirmed by the
    /// full simulation: its fit and the unaugmented refit, each simulated in full, must still differ
    /// by the decisive ΔBIC; otherwise the verdict is `unexplained` (or `none`). Returns the winner,
    /// or empty where it was not confirmed.
    std::string confirm_by_full_simulation(const std::string& winner);
    /// 4a. With the specimen scatter (the DEM, Options::specimen_nulls): the winner's gain against
    /// what a specimen difference alone gives it, fitted as the recordings are on each other
    /// specimen's version of a null recording (the unaugmented refit on the winner's centre, plus
    /// that specimen's difference from the simulated one). Where it is not beyond, a caution in the
    /// evidence, or with Options::specimen_null_rule the verdict `unexplained` (or `none`). Returns
    /// the winner, or empty where the rule withheld it.
    std::string check_specimen_nulls(const std::string& winner);
    /// 4c. Without fine structure (Options::rerun, Options::refit_in_full): the winner and the
    /// unaugmented refit each simulated again at all of their calibrated parameters (the scales and
    /// the further factors' relative changes) and refitted there; the winner must still be decisive.
    /// Returns the winner, or empty where it was not confirmed.
    std::string confirm_by_refit_in_full(const std::string& winner);
    /// 5. The winner's magnitude and its 95 % interval from the profile on simulated curves.
    void profile_winner(const std::string& winner);
    /// Marks where the notes on the named winner begin (before stage 5).
    void mark_verdict_notes() { notes_at_verdict = D.notes.size(); }
    /// 6. The after curves (the full simulation with the corrections) and the corrected parameter set.
    void after_curves(const std::string& winner);
    /// 6b. With the after-run (Options::rerun): whether the winner's full simulation fits the
    /// recordings worse than the simulation as given (pooled NRMSE). Then the fit did not improve
    /// in full, the verdict is `unexplained` (or `none`) and the caller draws the after curves
    /// again for the unaugmented refit.
    bool worse_in_full_than_given(const std::string& winner);
    /// 6c. Where the verdict is `unexplained` only because candidates were not told apart: the after
    /// curves and the corrected parameter set of the best of them, marked tentative, where its full
    /// simulation fits better than the unaugmented refit's and than the simulation as given (with
    /// Options::rerun; Options::tentative_correction).
    void tentative_correction();
    Diagnosis take() {
        D.simulations = simulations.runs, D.simulation_s = simulations.busy_s, D.simulations_at_once = simulations.most_at_once;
        return std::move(D);
    }

private:
    std::vector<Data> centred_data(double a, double b, const std::vector<double>& relative_changes = {}) const;
    /// The further calibrated parameters at these relative changes, as the simulator takes them.
    Physics further_factors(const std::vector<double>& relative_changes) const;
    double refit_in_full(const Candidate* cand, std::size_t ci, const std::vector<double>& th, std::pair<double, double> centre) const;
    bool noise_from_refit_residual(const Fit& f);
    int windows_after(const Model& m, const std::vector<double>& th, std::vector<RecordingResult>* store);
    /// A tail trend's z beyond the significance of one test per recording (align.hpp).
    bool trend_significant(double z) const { return std::abs(z) > significance_z(R, o.align); }
    /// A mismatch the unaugmented refit leaves: a significant window, or a significant tail trend.
    bool mismatch_left() const { return base_windows > 0 || trend_significant(base_trend.z); }
    double pooled_nrmse(const Model& m, const std::vector<double>& th) const;
    void ic(double chi2, std::size_t k, double& bic, double& aicc) const;
    Model model_of(const Candidate* cand, const EngineGrid* grid) const;
    double explained(double chi2) const;
    void demote(const std::string& winner, const std::string& row_note, const std::string& reason);
    double cv_error(const Model& m, const std::vector<double>& anchor) const;
    std::map<double, std::vector<CurveXY>> grid_curves(const Candidate& cand, const std::vector<double>& values, double a, double b,
                                                       const std::vector<Data>& data, const Physics& further = {}) const;
    void resimulate_grid(EngineGrid& g, const Candidate& cand, double a, double b, const std::vector<Data>& data,
                         const Physics& further = {}) const;
    void fit_candidate(std::size_t ci);
    EngineGrid& build_grid(std::size_t ci, const Candidate& cand);
    double signature_score(const Model& m, const std::vector<double>& anchor) const;
    std::vector<std::vector<double>> candidate_starts(const Model& m, const Candidate& cand, const std::vector<double>& anchor) const;
    void refine_grid(std::size_t ci, const Candidate& cand, const Model& m, const std::vector<Data>& data, double ac, double bc, Fit& f);
    Physics physics_of(const Candidate* cand, const std::vector<double>& th) const;
    /// The simulations full_run does for this fit, one per speed; *near: whether at its centre.
    std::vector<Simulations::Request> full_run_requests(const Candidate* cand, const std::vector<double>& th, std::pair<double, double> centre,
                                                        bool* near = nullptr) const;
    std::vector<std::vector<double>> full_run(const Candidate* cand, const std::vector<double>& th, std::pair<double, double> centre,
                                              const std::vector<Data>& wd, double* chi2, bool* near_out = nullptr) const;
    bool near_centre(const Model& m, const std::vector<double>& th) const;
    /// A free mask over n fit parameters (Model::specs) with only the per-recording alignment free:
    /// the onset and baseline corrections.
    std::vector<bool> alignment_only(std::size_t n) const {
        std::vector<bool> free(n, false);
        for (std::size_t r = 0; r < R; ++r) free[2 + r] = free[2 + R + r] = true;
        return free;
    }
    double as_given_chi2() const;
    class Profile;  // the profile's values, refits and interval (profile_interval)
    ProfileInterval profile_interval(const Model& m, const std::vector<double>& th_hat, const std::vector<Data>& cds, std::pair<double, double> centre,
                                     double n_effective, const FittedParameter& curvature) const;
    /// The winner's magnitude refitted on each other specimen's version of the recordings; returns
    /// the refits' errors (see its definition).
    std::vector<double> specimen_errors(const Model& m, std::size_t wi) const;
    /// The data `cds` (a candidate's centre) with each recording's samples replaced by `pred` plus
    /// other specimen k's difference from the simulated one (both at the calibrated parameters as
    /// given, on the recordings' samples as the scatter is).
    std::vector<Data> specimen_version(const std::vector<Data>& cds, const std::vector<std::vector<double>>& pred, int k) const;

    const Options& o;
    /// Its candidates: the registry with the user's ranges (Options::ranges) in place.
    const Candidate& candidate(const std::string& name) const {
        for (const auto& c : library)
            if (c.name == name) return c;
        return diagnose::candidate(name);  // throws, naming the known ones
    }
    const Inputs& in;
    Diagnosis D;
    const std::size_t R;
    const int specimens_asked;   // other specimens per speed (Options::specimens, or its default for this simulator)
    mutable Simulations simulations;  // every run of the simulator, kept; several at once where they are independent
    const std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

public:
    /// Options::progress: the stage beginning, with the time and the simulations so far.
    void say(const std::string& stage) const {
        if (!o.progress) return;
        o.progress(fmt::format("diagnose: {} ({:.0f} s, {} simulation{} so far)", stage,
                               std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), simulations.runs,
                               simulations.runs == 1 ? "" : "s"));
    }

private:
    const std::vector<Candidate> library;  // the candidates, with the user's ranges
    // the recordings as compared (stage 1)
    std::vector<AlignedRecording> aligned;
    std::vector<double> speeds;
    std::map<double, dem::Curve> sims;                    // the as-given simulation per distinct speed
    int n_specimens = 0;                                  // other specimens simulated for the scatter term
    std::map<double, std::vector<CurveXY>> specimens;     // and their curves per speed
    std::vector<Data> ds;                                 // the recordings as compared, at the current centre
    std::vector<Data> ds_given, ds_base;                  // at the calibrated parameters as given, at the unaugmented refit's centre
    double a0 = 1.0, b0 = 1.0;                            // the unaugmented refit's centre
    double base_range = 0;                                // N, the baseline correction's range
    double min_peak = 1e300;                              // N, the smallest recorded peak
    double n_eff = 0;                                     // the noise expectation of chi-square
    std::vector<std::size_t> all;                         // every recording
    double vmin = 0, calibrated_speed = 0;                // mm/min
    bool two_speeds = false;
    bool fold_two_speeds = false;  // every leave-one-recording-out fold still holds two speeds
    double last_area = 0;                                 // the located mismatch of the last windows_after()
    TailTrend last_trend;                                 // and its steepest tail trend (largest |z| over the recordings)
    double last_lag1 = 0;                                 // and its standardised residual's lag-1 autocorrelation, pooled
    double base_lag1 = 0;                                 // the unaugmented refit's
    // the unaugmented refit (stage 2)
    Model base;
    Fit bf;
    std::vector<double> base_th_given;  // its parameters on the as-given simulation
    double base_aicc = 0, base_area = 0, base_cv = 0, base_nrmse = 0;
    int base_windows = 0;
    TailTrend base_trend;  // the unaugmented refit's steepest tail trend
    std::vector<double> base_res;                   // pooled residual of the base refit, for the signature scores
    std::vector<std::vector<double>> base_pred;
    // the candidates (stage 3)
    std::vector<std::string> names;
    std::vector<Fit> fits;
    std::vector<EngineGrid> grids;
    std::vector<std::pair<double, double>> centres;  // each candidate's (a, b) centre
    std::vector<std::vector<Data>> cand_data;        // and its data there (empty: the unaugmented's)
    std::vector<std::vector<double>> base_at_centre; // with fine structure: the unaugmented model refitted there (empty: not)
    std::vector<double> base_at_centre_chi2;         // and its chi-square there
    double verdict_reweight = 1.0;                   // decide()'s re-weighting of every ΔBIC (1: none)
    std::vector<double> xi_reach;                    // per recording: how far (x / x_peak) an engine grid's shapes reach
    // the winner's full simulation from its confirmation (stage 4b): its fit, curves, chi-square and
    // whether it ran at the centre, for the profile's check and the after curves while that fit stands
    std::vector<double> confirmed_th;
    std::vector<std::vector<double>> confirmed_run;
    double confirmed_chi2 = 0;
    bool confirmed_near = false;
    std::size_t notes_at_verdict = 0;  // D.notes before the winner's profile and after curves (stage 5)
    std::size_t notes_at_after_curves = 0;  // D.notes before the last after_curves call (its notes follow)
};

void Diagnoser::compare_as_given() {
    for (const auto& r : o.ranges) {
        const Candidate& c = candidate(r.candidate);
        const auto& p = *std::find_if(c.parameters.begin(), c.parameters.end(), [&](const ParameterSpec& x) { return x.name == r.parameter; });
        D.notes.push_back(fmt::format("{}.{} fitted within [{:g}, {:g}] {} ({}), the registry's range replaced", r.candidate, r.parameter, r.low, r.high,
                                      p.unit, r.where));
    }
    for (const auto& rec : in.recordings) {
        AlignedRecording a = align_recording(rec, o.align);
        double v = 0;
        if (rec.speed_mm_min) {
            v = *rec.speed_mm_min;
            if (in.nominal_speed_mm_min > 0 && std::abs(v - in.nominal_speed_mm_min) > o.speed_tolerance * in.nominal_speed_mm_min)
                D.notes.push_back(fmt::format("{}: {} {:.4g} mm/min differs from the config's {:.4g} mm/min; simulated at {:.4g} mm/min",
                                              rec.source, rec.speed_origin(), v, in.nominal_speed_mm_min, v));
        } else if (rec.speed_from_data_mm_min > 0) {
            v = rec.speed_from_data_mm_min;
            if (in.nominal_speed_mm_min > 0 && std::abs(v - in.nominal_speed_mm_min) > o.speed_tolerance * in.nominal_speed_mm_min)
                throw RecordingError(fmt::format("{}: the recording moves at {:.4g} mm/min (from its time and displacement columns), the config's "
                                                 "test at {:.4g} mm/min ({:.0f} % apart): declare the recording's speed (--speed, or '# speed: "
                                                 "... mm/min' in its preamble) to simulate it at its own speed",
                                                 rec.source, v, in.nominal_speed_mm_min, 100 * std::abs(v / in.nominal_speed_mm_min - 1)));
        } else if (in.nominal_speed_mm_min > 0) {
            v = in.nominal_speed_mm_min;
            D.notes.push_back(fmt::format("{}: no time column and no declared speed: taken at the config's {:.4g} mm/min", rec.source, v));
        } else {
            v = rec.speed();  // throws with the message
        }
        a.speed_mm_min = v;
        speeds.push_back(v);
        aligned.push_back(std::move(a));
    }
    // one simulation per distinct speed, and other specimens at each speed (the model's
    // specimen-to-specimen scatter), all side by side
    n_specimens = std::min(specimens_asked, in.simulator.specimens);
    {
        std::vector<Simulations::Request> batch;
        for (double v : speeds) {
            batch.push_back({v, 1.0, 1.0, {}});
            for (int k = 1; k <= n_specimens; ++k) batch.push_back({v, 1.0, 1.0, {{"specimen", k}}});
        }
        simulations.prefetch(batch);
    }
    for (double v : speeds)
        if (!sims.count(v)) {
            sims[v] = simulations.run(v, 1.0, 1.0, {});
            // a model whose specimen breaks apart after its peak (helper-51's seed at low damping)
            // gives a post-peak curve of fragments met now and then, which the candidates' physics
            // does not describe and the recordings' specimen may not share
            if (const dem::ContactAfterPeak contact = dem::contact_after_peak(sims[v]); contact.broke_apart())
                D.notes.push_back(fmt::format("the simulation as given at {:.4g} mm/min: its measuring wall lost the specimen after the peak and met it "
                                              "again {} times (0 N over {:.0f} % of the travel after the peak): the model breaks apart there, and the "
                                              "comparison after the peak is with its fragments (calibrate simulate --vtk shows them)",
                                              v, contact.regained, 100 * contact.share_at_zero));
        }
    if (n_specimens > 0)
        for (double v : speeds)
            if (!specimens.count(v))
                for (int k = 1; k <= n_specimens; ++k) specimens[v].push_back(to_xy(simulations.run(v, 1.0, 1.0, {{"specimen", k}})));
    ds.assign(R, Data{});
    D.recordings.resize(R);
    for (std::size_t r = 0; r < R; ++r) {
        const auto& a = aligned[r];
        const dem::Curve& c = sims.at(speeds[r]);
        check_scales(a, c, o);
        Data& d = ds[r];
        d.a = &aligned[r];
        d.sim = to_xy(c);
        d.v_mm_s = speeds[r] / 60.0;
        const double xend = std::min(a.x_mm.back(), d.sim.x_mm.back());
        for (std::size_t i = 0; i < a.x_mm.size(); ++i)
            if (a.x_mm[i] <= xend) {
                if (i < a.contact_index) ++d.contact_from;
                d.grid.push_back(a.x_mm[i]);
                d.y.push_back(a.force_N[i]);
            }
        if (d.grid.size() < 20)
            throw RecordingError(fmt::format("{}: only {} samples overlap the simulated travel (0–{:.3g} mm)", a.source, d.grid.size(), xend));
        {
            // the rise's crossing of 30 % of the peak, from a line through the samples between 20 % and
            // 40 % before the peak (robust to noise and to sparse sampling); from the onset on, so that
            // pre-contact noise in that band (a recording only ~10 noise SDs high) cannot move it
            const std::size_t ip = std::max_element(d.y.begin(), d.y.end()) - d.y.begin();
            const double P = d.y[ip];
            d.level_N = 0.3 * P;
            double sx = 0, sy = 0, sxx = 0, sxy = 0;
            int n = 0;
            for (std::size_t i = d.contact_from; i < ip; ++i)
                if (d.y[i] >= 0.2 * P && d.y[i] <= 0.4 * P) sx += d.y[i], sy += d.grid[i], sxx += d.y[i] * d.y[i], sxy += d.y[i] * d.grid[i], ++n;
            if (n >= 2 && n * sxx - sx * sx > 0) {
                const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
                d.x_at_level = (sy - slope * sx) / n + slope * d.level_N;
            } else {
                const auto from = static_cast<std::ptrdiff_t>(d.contact_from);
                d.x_at_level = first_crossing(std::vector<double>(d.grid.begin() + from, d.grid.end()),
                                              std::vector<double>(d.y.begin() + from, d.y.end()), d.level_N);
            }
        }
        d.eff = a.noise.efficiency();
        set_noise_weights(d, a);
        RecordingResult& rr = D.recordings[r];
        rr.aligned = a;
        rr.sim_before_N = interpolate(d.sim.x_mm, d.sim.force_N, d.grid);
        rr.residual_before_N.resize(d.grid.size());
        for (std::size_t i = 0; i < d.grid.size(); ++i) rr.residual_before_N[i] = d.y[i] - rr.sim_before_N[i];
        rr.nrmse_before = nrmse(d.y, rr.sim_before_N, a.peak_N, d.contact_from);
    }
    set_travel_limit();
    if (specimens_asked > 0 && n_specimens == 0)
        D.notes.push_back(fmt::format("specimen scatter: {} other specimen(s) {}, but {} makes one specimen only (a packing without a seed "
                                      "key, or an unseeded lattice): the noise alone", specimens_asked,
                                      o.specimens ? "asked for" : "by default with fine structure", in.simulator.name));
    if (n_specimens > 0)
        D.notes.push_back(fmt::format("specimen scatter: {} other specimen(s) simulated per speed; their pointwise variance (x 2: the recording "
                                      "is another specimen than the model) is added to the noise's in every chi-square and window test",
                                      n_specimens));
    ds = centred_data(1.0, 1.0);
    // the baseline correction's range: 4 SD of the noise (the median of even 5 samples is within that)
    for (const auto& d : ds) base_range = std::max(base_range, 4.0 * d.a->noise.sigma_N);
    for (const auto& d : ds) min_peak = std::min(min_peak, d.a->peak_N);
    // the specimen scatter, then the windows of the as-given simulation against noise and scatter
    for (std::size_t r = 0; r < R; ++r) {
        Data& d = ds[r];
        RecordingResult& rr = D.recordings[r];
        if (n_specimens > 0) {
            d.vm = specimen_variance(d, specimens.at(speeds[r]));
            double s2 = 0, mx = 0;
            for (double v : d.vm) s2 += v, mx = std::max(mx, v);
            rr.specimen_scatter_rms_N = std::sqrt(s2 / d.vm.size());
            rr.specimen_scatter_max_N = std::sqrt(mx);
        }
        rr.windows = residual_windows(d.grid, rr.residual_before_N, d.a->noise, phases_of(d.grid, d.y), o.align, d.vm.empty() ? nullptr : &d.vm);
    }
    // at the calibrated parameters as given, with the specimen scatter: the candidates start here, and
    // their re-centred data copy it (taken before the scatter, the candidates were fitted without it
    // and the unaugmented refit with it, so every candidate's ΔBIC came out positive)
    ds_given = ds;
    for (const auto& d : ds) n_eff += d.grid.size() * d.eff;
    all.assign(R, 0);
    std::iota(all.begin(), all.end(), 0);
    vmin = *std::min_element(speeds.begin(), speeds.end());
    const double vmax = *std::max_element(speeds.begin(), speeds.end());
    two_speeds = vmax / vmin >= o.speed_ratio_for_rate;
    fold_two_speeds = two_speeds && R >= 2;
    for (std::size_t k = 0; fold_two_speeds && k < R; ++k) {
        double lo = std::numeric_limits<double>::infinity(), hi = 0;
        for (std::size_t r = 0; r < R; ++r)
            if (r != k) lo = std::min(lo, speeds[r]), hi = std::max(hi, speeds[r]);
        fold_two_speeds = hi / lo >= o.speed_ratio_for_rate;
    }
    // the speed the parameters were calibrated at: the config's, else the fastest recording's
    calibrated_speed = in.nominal_speed_mm_min > 0 ? in.nominal_speed_mm_min : vmax;
}

// The model a refit moves from: the simulation at scales (a, b) of the calibrated parameters and,
// per further calibrated parameter, the change for +10 % of it there (one simulation per parameter
// and speed). First (1, 1): the parameters as given. With relative_changes (one per further
// parameter) the centre carries them too, and each sensitivity is the change for a further +0.1 of
// its relative change: a fit from there moves them by offsets from the centre.
std::vector<Data> Diagnoser::centred_data(double a, double b, const std::vector<double>& relative_changes) const {
    std::vector<Data> out = ds;
    std::map<double, CurveXY> curve;
    std::map<std::pair<double, std::size_t>, CurveXY> pert;
    const auto& names_j = in.simulator.sensitivities;
    Physics centre = further_factors(relative_changes);
    const bool as_given_shape = centre.empty();
    // the centre and each sensitivity's step (the same steps as below), side by side
    auto stepped_at = [&](std::size_t j) {
        Physics stepped = centre;
        if (j < stepped.size()) stepped[j].second += kSensitivityStep;
        else stepped.emplace_back(names_j[j], kSensitivityStep);
        return stepped;
    };
    {
        std::vector<Simulations::Request> batch;
        for (double v : speeds) {
            if (!(a == 1.0 && b == 1.0 && as_given_shape)) batch.push_back({v, a, b, centre});
            for (std::size_t j = 0; j < names_j.size(); ++j) batch.push_back({v, a, b, stepped_at(j)});
        }
        simulations.prefetch(batch);
    }
    for (std::size_t r = 0; r < R; ++r) {
        const double v = speeds[r];
        if (!curve.count(v))
            curve[v] = a == 1.0 && b == 1.0 && as_given_shape ? to_xy(sims.at(v)) : to_xy(simulations.run(v, a, b, centre));
        out[r].sim = curve.at(v);
        out[r].centre_a = a, out[r].centre_b = b, out[r].centre_relative = relative_changes;
        out[r].dF.clear();
        for (std::size_t j = 0; j < names_j.size(); ++j) {
            const auto key = std::make_pair(v, j);
            if (!pert.count(key)) pert[key] = to_xy(simulations.run(v, a, b, stepped_at(j)));
            std::vector<double> f = interpolate(pert[key].x_mm, pert[key].force_N, out[r].sim.x_mm);
            for (std::size_t i = 0; i < f.size(); ++i) f[i] -= out[r].sim.force_N[i];
            out[r].dF.push_back(std::move(f));
        }
    }
    return out;
}

int Diagnoser::windows_after(const Model& m, const std::vector<double>& th, std::vector<RecordingResult>* store) {
    int count = 0;
    last_area = 0;
    last_trend = {};
    double lag_num = 0, lag_den = 0;
    for (std::size_t r = 0; r < R; ++r) {
        const auto p = m.predict(ds[r], r, th);
        std::vector<double> res(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) res[i] = ds[r].y[i] - p[i];
        {
            // standardised by the noise and the specimen scatter (the variance each sample has in χ²)
            const double s2 = ds[r].a->noise.sigma_N * ds[r].a->noise.sigma_N;
            std::vector<double> z(res.size());
            for (std::size_t i = 0; i < res.size(); ++i) z[i] = res[i] / std::sqrt(s2 + (ds[r].vm.empty() ? 0.0 : ds[r].vm[i]));
            for (std::size_t i = 0; i < z.size(); ++i) {
                lag_den += z[i] * z[i];
                if (i > 0) lag_num += z[i] * z[i - 1];
            }
        }
        const Phases phases = phases_of(ds[r].grid, ds[r].y);
        const auto w = residual_windows(ds[r].grid, res, ds[r].a->noise, phases, o.align, ds[r].vm.empty() ? nullptr : &ds[r].vm);
        count += static_cast<int>(w.size());
        last_area += area_of(w, ds[r].a->peak_N);
        // not with the specimen scatter: another specimen's tail can slope, and the scatter term
        // describes it only as a variance per sample
        if (ds[r].vm.empty()) {
            const TailTrend t = tail_trend(ds[r].grid, res, ds[r].a->noise, phases, o.align);
            if (std::abs(t.z) > std::abs(last_trend.z)) last_trend = t;
        }
        if (store) {
            (*store)[r].windows_refit = w;
        }
    }
    last_lag1 = lag_den > 0 ? lag_num / lag_den : 0;
    return count;
}

double Diagnoser::pooled_nrmse(const Model& m, const std::vector<double>& th) const {
    double s = 0;
    for (std::size_t r = 0; r < R; ++r) s += nrmse(ds[r].y, m.predict(ds[r], r, th), ds[r].a->peak_N, ds[r].contact_from);
    return s / R;
}

// A run's curve is compared only where the recordings have samples (the grid), and the as-given
// runs keep the scenario's whole travel: they set the grid's end. A recording's sample x lies on the
// model at x + anchor + onset shift (Model::predict), the anchor being the model's crossing of 30 %
// of the recorded peak. That crossing moves with the displacement scales of a run and of the fit
// (3 times the as-given one is allowed: 1.6 each, and a little more for re-centring) and with a
// measurement-chain candidate's series element, which shifts the crossing more than the tail where
// the tail's force is lower (a toe of s closes by the crossing: up to s; searched over its ranges);
// the onset shift adds at most 0.2 mm; the fit's displacement scale (down to 0.6) shrinks
// what a run covers. Ten per cent more besides, and at least twice the travel at the as-given peak:
// the reach. Every run is then compared up to the reach only (Simulations::set_reach), with or
// without --full-travel, so that stopping the runs there (the default, where the simulator can)
// changes no figure. A crushing test's rubble after the recording stops (examples/soil_aggregate:
// the force below 0.01 N after 0.43 of 3 mm) is then not simulated. Where the reach is beyond 90 %
// of the as-given travel, every run is compared and simulated in full, as before.
void Diagnoser::set_travel_limit() {
    if (!in.simulator.travel_limit) return;
    // the measurement-chain candidates tested: their series elements can move the crossing further
    // than the tail
    std::vector<const Candidate*> chain;
    for (const auto& c : library)
        if (c.apply && (o.candidates.empty() || std::find(o.candidates.begin(), o.candidates.end(), c.name) != o.candidates.end()))
            chain.push_back(&c);
    double limit = 0, as_given_end = 1e300, longest = 0, min_peak_recorded = 1e300;
    for (const auto& d : ds) min_peak_recorded = std::min(min_peak_recorded, d.a->peak_N);
    for (std::size_t r = 0; r < R; ++r) {
        const Data& d = ds[r];
        const std::size_t ip = std::max_element(d.sim.force_N.begin(), d.sim.force_N.end()) - d.sim.force_N.begin();
        const double crossing = std::max(0.0, first_crossing(d.sim.x_mm, d.sim.force_N, d.level_N));
        // over a grid of 9 values per parameter (the ranges as the fits bound them, Model::specs):
        // a series element's shift is not largest at a corner (a toe that closes over about the
        // crossing's force shifts the crossing and leaves the tail)
        double shift = 0;
        for (const Candidate* c : chain) {
            const std::size_t k = c->parameters.size();
            std::size_t points = 1;
            for (std::size_t j = 0; j < k; ++j) points *= 9;
            for (std::size_t at = 0; at < points; ++at) {
                std::vector<double> p(k);
                for (std::size_t j = 0, rest = at; j < k; ++j, rest /= 9) {
                    const ParameterSpec& ps = c->parameters[j];
                    const double high = upper_bound(ps, min_peak_recorded);
                    p[j] = ps.low + (high - ps.low) * static_cast<double>(rest % 9) / 8.0;
                }
                CurveXY moved = d.sim;
                c->apply(moved, p.data(), d.v_mm_s);
                const double dx = first_crossing(moved.x_mm, moved.force_N, d.level_N) - crossing - (moved.x_mm.back() - d.sim.x_mm.back());
                shift = std::max(shift, dx);
            }
        }
        const double reach = d.grid.back() - d.x_at_level + 0.2 + 3 * crossing + shift;
        // the run's travel counts from the scenario's start, the curve's from its first sample
        const auto& run = sims.at(speeds[r]).displacement_mm;
        const double x0 = run.empty() ? 0.0 : run.front();
        limit = std::max({limit, x0 + 1.1 * reach / 0.6, x0 + 2 * d.sim.x_mm[ip]});
        as_given_end = std::min(as_given_end, x0 + d.sim.x_mm.back());
        longest = std::max(longest, d.grid.back());
    }
    if (!(limit < 0.9 * as_given_end)) return;
    const bool stop = o.travel_limit;
    simulations.set_reach(limit, stop);
    for (auto& [v, c] : sims) Simulations::cut(c, limit);
    for (auto& [v, curves] : specimens) {
        const auto& run = sims.at(v).displacement_mm;
        const double x0 = run.empty() ? 0.0 : run.front();
        for (auto& c : curves) Simulations::cut(c, limit - x0);  // on the curve's own axis, from its first sample
    }
    D.notes.push_back(fmt::format("every run is compared up to {:.3g} mm of travel, of the scenario's {:.3g} mm, {}: the recordings end before "
                                  "(the longest {:.3g} mm after its onset), and that reach covers them at the fits' scales and the candidates' "
                                  "largest shifts",
                                  limit, as_given_end, stop ? "and the runs after the as-given ones stop there" : "and simulated in full (--full-travel)",
                                  longest));
}

void Diagnoser::ic(double chi2, std::size_t k, double& bic, double& aicc) const {
    bic = chi2 + k * std::log(n_eff);
    aicc = chi2 + 2.0 * k + 2.0 * k * (k + 1) / std::max(1.0, n_eff - k - 1);
}

// a model over these recordings: the unaugmented one (no candidate) or a candidate's (an engine
// candidate with its grid's surrogate)
Model Diagnoser::model_of(const Candidate* cand, const EngineGrid* grid) const {
    Model m;
    m.cand = cand;
    m.grid = grid;
    m.R = R;
    m.base_range = base_range;
    m.peak_N = min_peak;
    m.sensitivities = &in.simulator.sensitivities;
    m.calibrated_sd = o.calibrated_sd;
    return m;
}

// the noise expectation of chi-square is n_eff (weights eff / sigma^2)
double Diagnoser::explained(double chi2) const { return D.base_chi2 > n_eff ? (D.base_chi2 - chi2) / (D.base_chi2 - n_eff) : 0.0; }

// leave-one-recording-out error of a model (shared parameters fitted on the others, the
// held-out onset shift fitted alone)
double Diagnoser::cv_error(const Model& m, const std::vector<double>& anchor) const {
    if (R < 2) return -1.0;
    double total = 0;
    for (std::size_t k = 0; k < R; ++k) {
        std::vector<std::size_t> use;
        for (std::size_t r = 0; r < R; ++r)
            if (r != k) use.push_back(r);
        std::vector<bool> fr(m.specs().size(), true);
        fr[2 + k] = fr[2 + R + k] = false;
        const Fit f = minimise(m, ds, use, anchor, fr, make_starts(m, anchor, std::max(1, o.starts / 2), 7 + k), o.max_evaluations);
        std::vector<bool> only(m.specs().size(), false);
        only[2 + k] = only[2 + R + k] = true;
        // The held-out recording's onset from several starts, up to one sample spacing either way:
        // where one of its samples lies on a drop, chi-square is a step in the onset, flat on both
        // sides, and a refit from the fold's onset alone stays on the wrong side of it (benchmark
        // seed 11, case 3: a drop moved 0.03 mm by the fold's fit left a 21 Hz sample on it, and the
        // held-out chi-square 2575 against 64 with the onset 0.04 mm on).
        const std::vector<double>& gx = ds[k].grid;
        const double spacing = gx.size() > 1 ? (gx.back() - gx.front()) / static_cast<double>(gx.size() - 1) : 0.0;
        std::vector<std::vector<double>> onsets;
        for (double step : {0.0, -0.5, 0.5, -1.0, 1.0}) {
            std::vector<double> t = f.th;
            const auto& spec = m.specs()[2 + k];
            t[2 + k] = std::clamp(t[2 + k] + step * spacing, spec.low, spec.high);
            onsets.push_back(std::move(t));
        }
        const Fit g = minimise(m, ds, {k}, f.th, only, onsets, o.max_evaluations);
        total += g.chi2 - prior_chi2(m, ds[k], g.th);  // the held-out recording's misfit alone
    }
    return total;
}

// Where the baseline is too short for the noise, its SD came from the recording's own second
// differences, which read the curve's bends as noise where the sampling is coarse: 17 % high at
// 20 Hz and 240 mm/min (docs/DIAGNOSE.md, Noise), which shrinks every χ² by a quarter and with it
// the power to name anything. The residual of the unaugmented refit f has the bends taken out as
// far as the model has them. Both estimates carry the same noise and each only adds the curve's
// bends or the misfit's, so the lower stands. Not where the simulation carries fine structure: its
// own bond breaks would be read as the recording's noise. Returns whether any SD changed (the
// weights, the as-given windows and the baseline range then follow it, and the caller refits).
bool Diagnoser::noise_from_refit_residual(const Fit& f) {
    if (!o.refit_noise || in.simulator.fine_structure) return false;
    bool changed = false;
    for (std::size_t r = 0; r < R; ++r) {
        AlignedRecording& a = aligned[r];
        if (a.noise.from_baseline) continue;
        const std::vector<double> p = base.predict(ds[r], r, f.th);
        std::vector<double> res(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) res[i] = ds[r].y[i] - p[i];
        const double sigma = second_difference_sigma(res);
        if (!(sigma > 0 && sigma < a.noise.sigma_N)) continue;
        D.notes.push_back(fmt::format("{}: noise SD {:.4g} N from the second differences of the unaugmented refit's residual (of the "
                                      "recording itself: {:.4g} N; its pre-contact baseline is too short)",
                                      a.source, sigma, a.noise.sigma_N));
        a.noise.sigma_N = sigma;
        a.noise.source = "second differences of the unaugmented refit's residual (pre-contact baseline too short)";
        for (std::vector<Data>* v : {&ds, &ds_given}) set_noise_weights((*v)[r], a);
        RecordingResult& rr = D.recordings[r];
        rr.aligned.noise = a.noise;
        rr.windows = residual_windows(ds[r].grid, rr.residual_before_N, a.noise, phases_of(ds[r].grid, ds[r].y), o.align,
                                      ds[r].vm.empty() ? nullptr : &ds[r].vm);
        changed = true;
    }
    if (changed) {
        base_range = 0;
        for (const auto& d : ds) base_range = std::max(base_range, 4.0 * d.a->noise.sigma_N);
        base = model_of(nullptr, nullptr);
    }
    return changed;
}

void Diagnoser::refit_unaugmented() {
    if (o.calibrated_sd > 0)
        D.notes.push_back(fmt::format("every fit holds the calibrated parameters to a Gaussian prior on their logarithms, SD {:.3g} "
                                      "(--calibrated-sd): its chi-square, and so each ΔBIC, includes it (docs/DIAGNOSE.md)",
                                      o.calibrated_sd));
    base = model_of(nullptr, nullptr);
    const std::vector<bool> free_base(base.specs().size(), true);
    // starts: the calibrated parameters as given, and the scales 15 % off them each way (the fit is
    // not convex in the displacement scale: the peak must slide onto the recorded one)
    std::vector<std::vector<double>> base_starts;
    for (double a : {1.0, 0.85, 1.15})
        for (double b : {1.0, 0.85, 1.15}) {
            auto s = default_theta(base);
            s[0] = a, s[1] = b;
            base_starts.push_back(s);
        }
    for (auto& st : peak_starts(base, ds, default_theta(base))) base_starts.push_back(st);
    bf = minimise(base, ds, all, default_theta(base), free_base, base_starts, o.max_evaluations);
    if (noise_from_refit_residual(bf)) {
        base_starts.push_back(bf.th);
        bf = minimise(base, ds, all, default_theta(base), free_base, base_starts, o.max_evaluations);
    }
    const Fit bf_given = bf;  // the unaugmented refit on the as-given simulation
    // Re-centring. The fit moves the simulated curve by similarity (x b, F a), which is exact only for
    // a self-similar model: the DEM's geometry (the straw wall the blade crosses) does not scale with
    // its bond parameters, so a 10 % change of them is not a 10 % stretch of the curve. Simulating again
    // at the fitted scales and refitting from there leaves the similarity only the small change that
    // remains (second order), so a candidate no longer absorbs the calibrated parameters' error.
    // Where the curves carry fine structure the new centre is kept only where it fits better: for a
    // recording of the model itself (the same packing) the as-given simulation carries the
    // recording's fine structure, single bond breaks, and a new simulation at other scales breaks its
    // bonds in its own order (on the DEM a 7 % move raised chi-square fivefold for that alone); the
    // similarity fit then stands. Without fine structure the new centre is kept whatever its
    // chi-square: the similarity's chi-square far from its centre is not the simulator's (benchmark
    // seed 52, case 4: a compliance fit at 1744 by similarity, displacement scale 0.81, was 24929
    // simulated there), and the refit at the new centre starts from that simulation.
    for (int it = 0; it < o.recentre_rounds; ++it) {
        if (std::abs(bf.th[0] - 1) < 1e-3 && std::abs(bf.th[1] - 1) < 1e-3) break;
        const double na = a0 * bf.th[0], nb = b0 * bf.th[1];
        std::vector<Data> nd = centred_data(na, nb);
        const auto st = recentred_starts(bf.th, na, nb);
        Fit nf = minimise(base, nd, all, st[0], free_base, st, o.max_evaluations);
        if (!(nf.chi2 < bf.chi2) && in.simulator.fine_structure) break;
        a0 = na, b0 = nb, ds = std::move(nd), bf = std::move(nf);
    }
    ic(bf.chi2, base.specs().size(), D.base_bic, base_aicc);
    D.base_chi2 = bf.chi2;
    D.base_parameters = absolute_scales(intervals(base, ds, all, bf.th), a0, b0);
    base_windows = windows_after(base, bf.th, &D.recordings);
    base_area = last_area;
    base_lag1 = last_lag1;
    base_trend = last_trend;
    base_pred.assign(R, {});
    for (std::size_t r = 0; r < R; ++r) {
        base_pred[r] = base.predict(ds[r], r, bf.th);
        for (std::size_t i = 0; i < base_pred[r].size(); ++i) base_res.push_back(ds[r].y[i] - base_pred[r][i]);
    }
    base_cv = cv_error(base, bf.th);
    base_nrmse = pooled_nrmse(base, bf.th);
    ds_base = ds;
    // The candidates start from the calibrated parameters as given (their grids simulated there), with
    // the unaugmented refit's scales on that simulation as a start: re-centred, that refit stretches
    // the model further to make up for the missing physics, and its centre can lie far off the one the
    // candidate needs.
    ds = ds_given;
    base_th_given = bf_given.th;
}

void Diagnoser::fit_candidates() {
    names = o.candidates;
    if (names.empty())
        for (const auto& c : registry()) names.push_back(c.name);
    grids.assign(names.size(), EngineGrid{});
    centres.assign(names.size(), {1.0, 1.0});
    cand_data.assign(names.size(), {});
    for (std::size_t ci = 0; ci < names.size(); ++ci) {
        say(fmt::format("fitting candidate {}/{}: {}", ci + 1, names.size(), names[ci]));
        fit_candidate(ci);
    }
    ds = ds_base;
    note_fits_held_by_ranges();
}

// A candidate's fit that ends at the top of a parameter's range was held there by the range, not
// by the recordings: its ΔBIC is what the range allowed. The registry's ranges are rice straw's (a
// peak of about 30 N), so another material's may need its own (the walk-through with a 120 N seed:
// a seating's toe force at the registry's 20 N cap, unflagged). The bottom of a range is the
// physics off (0) or a floor, and says nothing of the range's size.
void Diagnoser::note_fits_held_by_ranges() {
    std::vector<std::string> held;
    for (const auto& c : D.candidates) {
        const auto spec = std::find_if(library.begin(), library.end(), [&](const Candidate& x) { return x.name == c.name; });
        if (spec == library.end()) continue;
        for (const auto& p : c.parameters) {
            const auto ps = std::find_if(spec->parameters.begin(), spec->parameters.end(), [&](const ParameterSpec& x) { return x.name == p.name; });
            if (ps == spec->parameters.end() || !fitted_at_range_end(p, RangeEnd::top)) continue;
            const auto given = std::find_if(o.ranges.begin(), o.ranges.end(), [&](const RangeOverride& r) { return r.candidate == c.name && r.parameter == p.name; });
            const std::string whose = given != o.ranges.end() ? fmt::format("the range given at {}", given->where)
                                      : ps->high_per_peak > 0 ? fmt::format("{:g} x the smallest recorded peak", ps->high_per_peak)
                                                              : "the registry's range, sized for rice straw";
            held.push_back(fmt::format("{}.{} = {:.4g}{} ({})", c.name, p.name, p.value, p.unit == "-" ? "" : " " + p.unit, whose));
        }
    }
    if (held.empty()) return;
    D.notes.push_back(fmt::format("fitted at the top of the range it was searched over, which may have held the fit (and its ΔBIC): {}; "
                                  "a range for another material: [diagnose.ranges.CANDIDATE] PARAMETER = [low, high] in the config, or "
                                  "--range CANDIDATE.PARAMETER=LOW:HIGH",
                                  fmt::join(held, "; ")));
}

// An engine candidate's grid: per speed, the simulation at each of its values at scales (a, b);
// value 0 (the physics off) is the base simulation there, data[r].sim
std::map<double, std::vector<CurveXY>> Diagnoser::grid_curves(const Candidate& cand, const std::vector<double>& values, double a, double b,
                                                                const std::vector<Data>& data, const Physics& further) const {
    auto physics_at = [&](double value) {
        Physics physics = cand.engine(&value, vmin, calibrated_speed);
        physics.insert(physics.end(), further.begin(), further.end());
        return physics;
    };
    std::vector<Simulations::Request> batch;
    for (double v : speeds)
        for (double value : values)
            if (value != 0.0) batch.push_back({v, a, b, physics_at(value)});
    simulations.prefetch(batch);
    std::map<double, std::vector<CurveXY>> by_speed;
    for (std::size_t r = 0; r < R; ++r) {
        if (by_speed.count(speeds[r])) continue;
        auto& curves = by_speed[speeds[r]];
        for (double value : values)
            curves.push_back(value == 0.0 ? data[r].sim : to_xy(simulations.run(speeds[r], a, b, physics_at(value))));
    }
    return by_speed;
}

// An engine candidate's grid g simulated again at its values, at scales (a, b) with the further
// physics: its shapes replaced in place (value 0 is data[r].sim, the new centre).
void Diagnoser::resimulate_grid(EngineGrid& g, const Candidate& cand, double a, double b, const std::vector<Data>& data,
                                const Physics& further) const {
    const auto by_speed = grid_curves(cand, g.values, a, b, data, further);
    for (std::size_t r = 0; r < R; ++r)
        for (std::size_t k = 0; k < g.values.size(); ++k) g.shapes[r][k] = EngineGrid::shape_of(by_speed.at(speeds[r])[k], xi_reach[r]);
}

// An engine candidate's surrogate over its parameter: one simulation per grid value and speed at the
// calibrated parameters as given, the physics in the bonds.
EngineGrid& Diagnoser::build_grid(std::size_t ci, const Candidate& cand) {
    EngineGrid& g = grids[ci];
    const ParameterSpec& ps = cand.parameters.at(0);
    const int K = std::max(3, cand.grid_points);
    for (int k = 0; k < K; ++k) {
        const double u = static_cast<double>(k) / (K - 1);
        g.values.push_back(ps.low + (ps.high - ps.low) * u * u);  // denser at small magnitudes
    }
    const auto by_speed = grid_curves(cand, g.values, 1.0, 1.0, ds);
    g.shapes.resize(R);
    xi_reach.assign(R, 0.0);
    for (std::size_t r = 0; r < R; ++r) {
        // the shapes reach as far as the comparison can look: the simulated travel over the smallest peak travel, x 1.7
        double xi_max = 0;
        for (const CurveXY& c : by_speed.at(speeds[r])) xi_max = std::max(xi_max, c.x_mm.back() / std::max(1e-6, EngineGrid::shape_of(c, 0).x_peak));
        xi_reach[r] = 1.7 * xi_max;
        for (const CurveXY& c : by_speed.at(speeds[r])) g.shapes[r].push_back(EngineGrid::shape_of(c, xi_reach[r]));
    }
    return g;
}

// The signature score: how the change a candidate's default magnitude predicts lines up with the
// unaugmented refit's residual (a cosine).
double Diagnoser::signature_score(const Model& m, const std::vector<double>& anchor) const {
    double dot = 0, n1 = 0, n2 = 0;
    std::size_t q = 0;
    for (std::size_t r = 0; r < R; ++r) {
        const auto p = m.predict(ds[r], r, anchor);
        for (std::size_t i = 0; i < p.size(); ++i, ++q) {
            const double dm = p[i] - base_pred[r][i];
            dot += dm * base_res[q];
            n1 += dm * dm;
            n2 += base_res[q] * base_res[q];
        }
    }
    return (n1 > 0 && n2 > 0) ? dot / std::sqrt(n1 * n2) : 0;
}

// A candidate fit's starts: around the anchor (the unaugmented refit's scales, the candidate's
// defaults) with its magnitudes spread over their range, its parameters at their lowest, the
// calibrated parameters as given, and the best of a coarse profile over its first parameter.
std::vector<std::vector<double>> Diagnoser::candidate_starts(const Model& m, const Candidate& cand, const std::vector<double>& anchor) const {
    const std::vector<Spec> model_specs = m.specs();
    std::vector<double> zero_anchor = anchor;
    for (std::size_t j = 0; j < cand.parameters.size(); ++j) zero_anchor[m.off() + j] = cand.parameters[j].low;
    auto starts = make_starts(m, anchor, o.starts, 100 + fits.size());
    starts.push_back(zero_anchor);
    {
        auto given = anchor;  // the calibrated parameters as given
        given[0] = given[1] = 1.0;
        starts.push_back(given);
    }
    // a profile over the candidate's first parameter: the rest refitted at each of its values, the
    // best as a further start (the candidate's parameter and the scales trade off, and a local
    // search from one magnitude can stall at zero)
    {
        const Spec& ps = model_specs[m.off()];
        std::vector<bool> rest(m.specs().size(), true);
        rest[m.off()] = false;
        Fit best;
        for (int k = 1; k <= o.profile_points; ++k) {
            const double u = static_cast<double>(k) / o.profile_points;
            auto s = anchor;
            s[m.off()] = ps.low + (ps.high - ps.low) * u * u;
            auto pst = peak_starts(m, ds, s);
            pst.push_back(s);
            const Fit pf = minimise(m, ds, all, s, rest, pst, o.max_evaluations / 4, 0);  // a start for the fit below, which polishes it
            if (pf.chi2 < best.chi2) best = pf;
        }
        if (!best.th.empty()) starts.push_back(best.th);
    }
    return starts;
}

// Grid refinement of engine candidate `ci`, fitted at f on `data` (its centre (ac, bc)): simulations
// at the fitted value and half-way to its neighbours join the grid, and the fit restarts from its
// optimum. Between grid values the surrogate is piecewise linear in the parameter; with low noise
// and fast sampling its error is significant, and the optimum sticks to grid values (its kinks).
void Diagnoser::refine_grid(std::size_t ci, const Candidate& cand, const Model& m, const std::vector<Data>& data, double ac, double bc, Fit& f) {
    EngineGrid& g = grids[ci];
    const double span = cand.parameters[0].high - cand.parameters[0].low;
    for (int it = 0; it < o.grid_refinements; ++it) {
        const double p = f.th[m.off()];
        const std::size_t k = std::upper_bound(g.values.begin(), g.values.end(), p) - g.values.begin();
        std::vector<double> add{p};
        if (k > 0) add.push_back(0.5 * (p + g.values[k - 1]));
        if (k < g.values.size()) add.push_back(0.5 * (p + g.values[k]));
        // a value next to one of the grid's (or of those added before it) adds nothing
        auto taken = [span](const std::vector<double>& values, double value) {
            const auto at = std::lower_bound(values.begin(), values.end(), value);
            return (at != values.end() && std::abs(*at - value) < 1e-4 * span) || (at != values.begin() && std::abs(*(at - 1) - value) < 1e-4 * span);
        };
        {  // the values to add, simulated side by side
            std::vector<double> values = g.values;
            std::vector<Simulations::Request> batch;
            for (double value : add) {
                if (taken(values, value)) continue;
                values.insert(std::lower_bound(values.begin(), values.end(), value), value);
                for (double v : speeds) batch.push_back({v, ac, bc, cand.engine(&value, vmin, calibrated_speed)});
            }
            simulations.prefetch(batch);
        }
        bool added = false;
        for (double value : add) {
            if (taken(g.values, value)) continue;
            const std::size_t pos = std::lower_bound(g.values.begin(), g.values.end(), value) - g.values.begin();
            std::map<double, CurveXY> by_speed;
            for (double v : speeds)
                if (!by_speed.count(v)) by_speed[v] = to_xy(simulations.run(v, ac, bc, cand.engine(&value, vmin, calibrated_speed)));
            g.values.insert(g.values.begin() + pos, value);
            for (std::size_t r = 0; r < R; ++r)
                g.shapes[r].insert(g.shapes[r].begin() + pos, EngineGrid::shape_of(by_speed.at(speeds[r]), xi_reach[r]));
            added = true;
        }
        if (!added) break;
        const Fit refined = minimise(m, data, all, f.th, std::vector<bool>(m.specs().size(), true), {f.th}, o.max_evaluations);
        // the surrogate changed near the optimum, so the chi-square there did too: keep the refit
        f = refined;
    }
}

/// Candidate `ci` fitted (stage 3): its result into D.candidates, its fit, centre and data kept for the verdict.
void Diagnoser::fit_candidate(std::size_t ci) {
    const std::string& name = names[ci];
    const Candidate& cand = candidate(name);
    Model m = model_of(&cand, nullptr);
    CandidateResult cr;
    cr.name = name;
    if (cand.needs_two_speeds && !two_speeds) {
        // not fitted: at one speed it cannot be told apart from the calibrated stiffness and strength
        cr.eligible = false;
        cr.note = fmt::format("needs recordings at two or more speeds (ratio >= {}) to be told apart from stiffness; not fitted",
                              o.speed_ratio_for_rate);
        cr.chi2 = bf.chi2;
        cr.bic = D.base_bic;
        cr.aicc = base_aicc;
        for (const auto& rr : D.recordings) cr.nrmse_before += rr.nrmse_before / R;
        cr.nrmse_after = base_nrmse;
        cr.remaining_windows = base_windows;
        cr.tail_trend_z = base_trend.z;
        cr.tail_trend_N_per_mm = base_trend.slope_N_per_mm;
        fits.push_back(bf);
        D.candidates.push_back(cr);
        return;
    }
    if (cand.acts_in_engine()) m.grid = &build_grid(ci, cand);
    std::vector<double> anchor = base_th_given;
    const std::vector<Spec> model_specs = m.specs();
    const std::vector<Spec> cand_specs(model_specs.begin() + m.off(), model_specs.end());  // its bounds on these recordings
    for (const auto& p : cand_specs) anchor.push_back(p.start);
    cr.signature_score = signature_score(m, anchor);
    const auto starts = candidate_starts(m, cand, anchor);
    Fit f = minimise(m, ds, all, anchor, std::vector<bool>(m.specs().size(), true), starts, o.max_evaluations);
    if (m.S() > 0) {
        // Once more from the fit with the further calibrated parameters as calibrated: every start
        // but the peak's carries the unaugmented refit's, which took up what the missing physics
        // left, and the fit can hold them there (benchmark seed 11, case 10: a seating fitted with
        // the blade contact 20 % softer at chi-square 7293, where the same search from the true
        // parameters reaches 5777; restarted here it is named at -1.2 %).
        std::vector<double> calibrated = f.th;
        for (std::size_t j = 0; j < m.S(); ++j) calibrated[m.sens0() + j] = 0.0;
        const Fit g = minimise(m, ds, all, calibrated, std::vector<bool>(m.specs().size(), true), {calibrated}, o.max_evaluations);
        if (g.chi2 < f.chi2) f = g;
    }
    // Re-centring on this candidate's own scales (see the unaugmented refit's): its scales can lie far
    // from the unaugmented ones (a softening moves the peak), and there the similarity is no longer
    // a small correction. Simulated again at them (an engine candidate: its whole grid), then
    // refitted from there. An engine candidate's grid costs a simulation per value: one round.
    double ac = 1.0, bc = 1.0;
    std::vector<Data> own;  // this candidate's data at its centre (empty: the unaugmented refit's)
    const int rounds = cand.acts_in_engine() ? std::min(1, o.recentre_rounds) : o.recentre_rounds;
    for (int it = 0; it < rounds; ++it) {
        if (std::abs(f.th[0] - 1) < 1e-3 && std::abs(f.th[1] - 1) < 1e-3) break;
        const double na = ac * f.th[0], nb = bc * f.th[1];
        std::vector<Data> nd = centred_data(na, nb);
        EngineGrid saved;
        if (cand.acts_in_engine()) {
            EngineGrid& g = grids[ci];
            saved = g;
            resimulate_grid(g, cand, na, nb, nd);
        }
        const auto st = recentred_starts(f.th, na, nb);
        Fit nf = minimise(m, nd, all, st[0], std::vector<bool>(m.specs().size(), true), st, o.max_evaluations);
        if (!(nf.chi2 < f.chi2) && in.simulator.fine_structure) {  // the similarity fit stands (see the unaugmented refit's)
            if (cand.acts_in_engine()) grids[ci] = std::move(saved);
            break;
        }
        ac = na, bc = nb, own = std::move(nd), f = std::move(nf);
    }
    if (cand.acts_in_engine()) refine_grid(ci, cand, m, own.empty() ? ds : own, ac, bc, f);
    centres[ci] = {ac, bc};
    cand_data[ci] = own.empty() ? ds : own;
    if (!own.empty()) std::swap(ds, own);  // the statistics below on the candidate's own centre
    fits.push_back(f);
    cr.chi2 = f.chi2;
    ic(f.chi2, m.specs().size(), cr.bic, cr.aicc);
    cr.delta_bic = cr.bic - D.base_bic;
    if (in.simulator.fine_structure) {
        // With fine structure the candidate's centre is another simulation than the unaugmented
        // refit's, its bonds broken in another order, and that alone can fit a recording of another
        // specimen better or worse. So the unaugmented model is refitted on the candidate's own centre
        // too: the candidate's gain over it there is its physics' alone (decide() counts a candidate
        // only where that gain is decisive as well).
        const std::vector<bool> free_base(base.specs().size(), true);
        const std::vector<double> from_fit(f.th.begin(), f.th.begin() + static_cast<std::ptrdiff_t>(base.specs().size()));
        std::vector<double> from_base(bf.th);
        from_base[0] = a0 * bf.th[0] / ac, from_base[1] = b0 * bf.th[1] / bc;
        const Fit at_centre = minimise(base, cand_data[ci], all, from_fit, free_base,
                                       {from_fit, from_base, recentred_starts(base_th_given, ac, bc)[1]}, o.max_evaluations);
        double bic_there = 0, aicc_there = 0;
        ic(at_centre.chi2, base.specs().size(), bic_there, aicc_there);
        cr.delta_bic_own_centre = cr.bic - bic_there;
        if (base_at_centre.size() <= ci) base_at_centre.resize(ci + 1), base_at_centre_chi2.resize(ci + 1);
        base_at_centre[ci] = at_centre.th;
        base_at_centre_chi2[ci] = at_centre.chi2;
    }
    cr.nrmse_before = 0;
    for (const auto& rr : D.recordings) cr.nrmse_before += rr.nrmse_before / R;
    cr.nrmse_after = pooled_nrmse(m, f.th);
    cr.remaining_windows = windows_after(m, f.th, nullptr);
    cr.tail_trend_z = last_trend.z;
    cr.tail_trend_N_per_mm = last_trend.slope_N_per_mm;
    cr.residual_lag1 = last_lag1;
    cr.free_parameters = m.specs().size();
    cr.remaining_area = base_area > 0 ? last_area / base_area : (last_area > 0 ? 1.0 : 0.0);
    cr.explained_fraction = explained(f.chi2);
    cr.parameters = absolute_scales(intervals(m, ds, all, f.th), ac, bc);
    if (R >= 2 && (!cand.needs_two_speeds || fold_two_speeds)) {
        cr.cv_error = cv_error(m, f.th);
        cr.cv_error_base = base_cv;
    } else if (R >= 2) {
        // Left out, one of the speeds leaves the others at one speed, where the candidate's parameter
        // cannot be told apart from the calibrated strength (why it is not fitted at one speed): the
        // held-out prediction then depends only on where the optimiser left that parameter (seed 32,
        // case 18 of the benchmark: a rate named by ΔBIC -1440 failed it, 19546 against 11556).
        cr.note = fmt::format("no cross-validation: leaving a recording out leaves recordings at one speed, where {} cannot be fitted", name);
    }
    if (!own.empty()) std::swap(ds, own);
    D.candidates.push_back(cr);
}

// what a simulation at a fit th of `cand` carries: a bond-law candidate's physics, and the relative
// changes of the further calibrated parameters
Physics Diagnoser::physics_of(const Candidate* cand, const std::vector<double>& th) const {
    const Model m = model_of(nullptr, nullptr);
    Physics physics;
    if (cand && cand->acts_in_engine()) physics = cand->engine(th.data() + m.off(), vmin, calibrated_speed);
    const Physics further = further_factors({th.begin() + m.sens0(), th.begin() + m.sens0() + m.S()});
    physics.insert(physics.end(), further.begin(), further.end());
    return physics;
}

Physics Diagnoser::further_factors(const std::vector<double>& relative_changes) const {
    Physics out;
    const auto& names_j = in.simulator.sensitivities;
    for (std::size_t j = 0; j < relative_changes.size() && j < names_j.size(); ++j) out.emplace_back(names_j[j], relative_changes[j]);
    return out;
}

// Whether a fit th of model m stays with the similarity and the linear sensitivities in a full run:
// a fine-structure simulator, and its scales and relative changes all within kSimilarityTrusted (full_run).
bool Diagnoser::near_centre(const Model& m, const std::vector<double>& th) const {
    double largest_move = std::max(std::abs(th[0] - 1), std::abs(th[1] - 1));
    for (std::size_t j = 0; j < m.S(); ++j) largest_move = std::max(largest_move, std::abs(th[m.sens0() + j]));
    return in.simulator.fine_structure && largest_move <= kSimilarityTrusted;
}

// The full simulation of a fit: the winner's physics in the simulator (a bond-law candidate's in
// the bonds, a measurement chain's on the simulated curve), at the fit's scales and relative
// changes. With a simulator whose curves carry fine structure, moves within kSimilarityTrusted of
// the candidate's centre stay with the similarity and the linear sensitivities, as in the profile:
// for a recording of the same packing a run 0.4 % off reorders the bond breaks, and its curve
// then differs from the recording by as much as the missing physics did (a friction's full-run
// NRMSE 0.129 against 0.128 before and 0.020 fitted). `*near` tells which was done. A run at the
// moved parameters has its onsets and baselines refitted (below); the rest of th stands.
std::vector<Simulations::Request> Diagnoser::full_run_requests(const Candidate* cand, const std::vector<double>& th,
                                                               std::pair<double, double> centre, bool* near_out) const {
    const Model chain = model_of(cand && !cand->acts_in_engine() ? cand : nullptr, nullptr);
    const bool near = near_centre(chain, th);
    if (near_out) *near_out = near;
    Physics physics = physics_of(cand, th);
    if (near) physics.resize(physics.size() - chain.S());  // the relative changes stay linear
    const double a = centre.first * (near ? 1.0 : th[0]), b = centre.second * (near ? 1.0 : th[1]);
    std::vector<Simulations::Request> out;
    for (double v : speeds) out.push_back({v, a, b, physics});
    return out;
}

std::vector<std::vector<double>> Diagnoser::full_run(const Candidate* cand, const std::vector<double>& th, std::pair<double, double> centre,
                                                     const std::vector<Data>& wd, double* chi2, bool* near_out) const {
    const Model chain = model_of(cand && !cand->acts_in_engine() ? cand : nullptr, nullptr);
    bool near = false;
    const auto requests = full_run_requests(cand, th, centre, &near);
    if (near_out) *near_out = near;
    simulations.prefetch(requests);  // each speed's side by side
    const double a = requests.front().a, b = requests.front().b;
    const Physics& physics = requests.front().physics;
    std::vector<double> th2(th.begin(), th.begin() + chain.specs().size());
    if (!near) {
        th2[0] = th2[1] = 1.0;  // the scales and the relative changes are in the simulation now
        for (std::size_t j = 0; j < chain.S(); ++j) th2[chain.sens0() + j] = 0.0;
    }
    std::map<double, CurveXY> again;
    std::vector<Data> d2 = wd;
    std::vector<std::vector<double>> out(R);
    for (std::size_t r = 0; r < R; ++r) {
        if (!again.count(speeds[r])) again[speeds[r]] = to_xy(simulations.run(speeds[r], a, b, physics));
        d2[r].sim = again.at(speeds[r]);
        d2[r].centre_a = a, d2[r].centre_b = b;
        if (!near) d2[r].centre_relative.assign(th.begin() + chain.sens0(), th.begin() + chain.sens0() + chain.S());
        for (auto& df : d2[r].dF) df = interpolate(wd[r].sim.x_mm, df, d2[r].sim.x_mm);  // on the new curve's samples
    }
    if (!near) {
        // The fit placed the curve's features where its similarity put them, and the simulation at its
        // parameters puts them a fraction of a per cent elsewhere. Where the curve is steep that alone
        // costs chi-square: a compliance's snap-back drops within one output cell, and a recorded
        // sample on the drop weighs up to (F_peak / sigma)^2 (benchmark seed 42, case 1: one sample,
        // 13.1 N recorded and -0.4 N simulated, took the after curves' NRMSE from the fit's 0.027 to
        // 0.0575). So the per-recording alignment, the onset and baseline corrections, is refitted on
        // the new simulation, as it is for the simulation as given (as_given_chi2); the physics and the
        // calibrated parameters stay the fit's. (Near the centre, with fine structure, the run is the
        // fit's own model and keeps its alignment.)
        th2 = minimise(chain, d2, all, th2, alignment_only(th2.size()), {th2}, o.max_evaluations).th;
    }
    for (std::size_t r = 0; r < R; ++r) out[r] = chain.predict(d2[r], r, th2);
    if (chi2) *chi2 = wchi2(chain, d2, all, th2);
    return out;
}

// The winner's magnitude: a 95 % interval from the profile likelihood on the simulator itself.
// The curvature of chi-square is taken on the fit's model, where the scales act by similarity
// around a centre; the similarity's error grows with the distance from it, so away from the
// optimum that model's chi-square rises faster than the simulator's along the valley where the
// magnitude trades off against the calibrated parameters (a compliance against the displacement
// scale), and its intervals held the true magnitude in 24 of 83 benchmark cases. Here each
// profiled value is fitted with the rest free (by similarity), simulated again at the fitted
// scales (an engine candidate: with the value in the bonds) and refitted there. The interval is
// where the profile stays within 3.84 (chi-square, 1 degree of freedom, 95 %) of its minimum,
// scaled by the reduced chi-square where that exceeds 1 (the Birge ratio: a fit above the noise
// carries model error the noise does not).
class Diagnoser::Profile {
public:
    Profile(const Diagnoser& diagnoser, const Model& model, const std::vector<double>& th_hat, const std::vector<Data>& cds,
            std::pair<double, double> centre, double n_effective, const FittedParameter& curvature)
        : dg(diagnoser), m(model), th_hat(th_hat), cds(cds), centre(centre), n_effective(n_effective), j(model.off()), sj(model.specs()[j]),
          engine(model.cand->acts_in_engine()) {
        iv.curvature_low = curvature.ci_low, iv.curvature_high = curvature.ci_high;
        const double se = std::isfinite(curvature.ci_high - curvature.ci_low) ? (curvature.ci_high - curvature.ci_low) / 3.92 : 0.0;
        first_step = std::max({se, 0.02 * std::abs(th_hat[j]), 1e-3 * (sj.high - sj.low)});
    }

    /// The fit's value, values stepping out from it to both sides, the parabola's minimum, and the interval.
    ProfileInterval run() {
        pts.push_back(value_at(th_hat[j]));
        step_out();
        scan();
        std::sort(pts.begin(), pts.end(), by_value);
        add_parabola_minimum();
        interval();
        if (dg.o.magnitude_mean) add_mean();
        return iv;
    }

private:
    struct Point {
        double p, chi2;
        std::vector<double> th;  // the whole fit there, its scales relative to the candidate's centre
    };
    static bool by_value(const Point& a, const Point& b) { return a.p < b.p; }
    static bool by_chi2(const Point& a, const Point& b) { return a.chi2 < b.chi2; }

    // Whether a fit g's move of the scales is left to the similarity (simulated_refit).
    bool left_to_similarity(const Fit& g) const {
        return dg.in.simulator.fine_structure && std::max(std::abs(g.th[0] - 1), std::abs(g.th[1] - 1)) <= kSimilarityTrusted;
    }

    // The simulator's chi-square at value p from one similarity fit g of the rest: simulated again
    // at g's scales and refitted there.
    Point simulated_refit(double p, const Fit& g) {
        // With a simulator whose curves carry fine structure, a small move is left to the
        // similarity: simulated again, a DEM curve breaks its bonds in another order, and for a
        // recording of the same packing that alone outweighs the move (a 7 % move raised
        // chi-square fivefold). A measurement-chain candidate's profile there is the fit's own; an
        // engine candidate's value goes into the bonds at the centre's scales.
        const bool fine_structure = dg.in.simulator.fine_structure;
        const bool near = left_to_similarity(g);
        if (near && !engine) return Point{p, g.chi2, g.th};
        double na = centre.first * (near ? 1.0 : g.th[0]), nb = centre.second * (near ? 1.0 : g.th[1]);
        const Physics physics = physics_at(p);
        Model mp = m;
        mp.grid = nullptr;  // the value is in the simulation now
        std::vector<double> t = g.th;
        if (!near) t[0] = t[1] = 1.0;
        std::vector<bool> fr(t.size(), true);
        if (engine) {
            mp.cand = nullptr;
            t.resize(mp.specs().size());
            fr.resize(t.size());
        } else {
            fr[j] = false;
        }
        // The refit moves the scales by similarity once more, and where it moves them far the
        // simulator disagrees with it (benchmark seed 12, case 1: a profile value's refit at chi-square
        // 387 was 1243 simulated in full). So, as in the re-centring, the refit is simulated again at
        // its scales and refitted there while it moves them (up to kProfileRecentreRounds), and the
        // lowest refit stands. Not where the curves carry fine structure and the move is small: there
        // a new simulation's break order outweighs the move (above).
        Point best{p, 1e300, {}};
        for (int round = 0;; ++round) {
            std::vector<Data> nd = cds;
            // the starts of one value that stay near the centre share its simulation
            auto& by_speed = simulated[{na, nb, p}];
            if (by_speed.empty()) ++iv.evaluations;
            dg.simulations.prefetch(requests_at(na, nb, physics));  // each speed's side by side
            for (std::size_t r = 0; r < dg.R; ++r) {
                const double v = dg.speeds[r];
                if (!by_speed.count(v)) by_speed[v] = to_xy(dg.simulations.run(v, na, nb, physics));
                nd[r].sim = by_speed.at(v);
                nd[r].centre_a = na, nd[r].centre_b = nb;
                // the sensitivities stay those of the centre (first-order terms), on the new curve's samples
                for (auto& df : nd[r].dF) df = interpolate(cds[r].sim.x_mm, df, nd[r].sim.x_mm);
            }
            const Fit h = minimise(mp, nd, dg.all, t, fr, {t}, dg.o.max_evaluations);
            if (h.chi2 < best.chi2) {
                best = Point{p, h.chi2, g.th};
                best.th[0] = na / centre.first * h.th[0], best.th[1] = nb / centre.second * h.th[1];
                for (std::size_t k = 2; k < h.th.size(); ++k)
                    if (k != j) best.th[k] = h.th[k];
            }
            const double move = std::max(std::abs(h.th[0] - 1), std::abs(h.th[1] - 1));
            if (round + 1 >= kProfileRecentreRounds || move < 2e-3 || (fine_structure && move <= kSimilarityTrusted)) break;
            na *= h.th[0], nb *= h.th[1];
            t = h.th;
            t[0] = t[1] = 1.0;
        }
        return best;
    }

    // A profile value is the minimum over the rest, and far from the optimum one start can stay
    // in another valley than the simulator's minimum (benchmark seed 11, case 3: a compliance whose
    // fit put the displacement scale at 0.77, where at the true compliance the minimum lies near
    // 1.0). So the rest is fitted from three starts: the fit's optimum, the nearest value profiled
    // so far, and the calibrated parameters as given. Each is simulated again and refitted, and
    // the lowest refit is the profile's value: chosen after the simulation, because a better
    // similarity fit can lead to a worse refit. Starts that reach the same fit are simulated once.
    Point value_at(double p) {
        std::vector<std::vector<double>> starts{th_hat};
        if (!pts.empty()) {
            const auto nearest = std::min_element(pts.begin(), pts.end(), [&](const Point& a, const Point& b) { return std::abs(a.p - p) < std::abs(b.p - p); });
            starts.push_back(nearest->th);
        }
        {
            auto given = recentred_starts(th_hat, centre.first, centre.second)[1];  // the as-given scales
            for (std::size_t k = 0; k < m.S(); ++k) given[m.sens0() + k] = 0.0;        // and relative changes
            starts.push_back(given);
        }
        std::vector<bool> rest(th_hat.size(), true);
        rest[j] = false;
        std::vector<Fit> fits_at;
        for (auto th : starts) {
            th[j] = p;
            const Fit g = minimise(m, cds, dg.all, th, rest, {th}, dg.o.max_evaluations);
            const bool seen = std::any_of(fits_at.begin(), fits_at.end(), [&](const Fit& q) {
                for (std::size_t k = 0; k < q.th.size(); ++k)
                    if (std::abs(q.th[k] - g.th[k]) > 1e-4 * (m.specs()[k].high - m.specs()[k].low)) return false;
                return true;
            });
            if (!seen) fits_at.push_back(g);
        }
        // each distinct fit's first simulation side by side (its further rounds follow its refit)
        std::vector<Simulations::Request> batch;
        for (const Fit& g : fits_at) append(batch, first_requests(p, g));
        dg.simulations.prefetch(batch);
        Point best{p, 1e300, {}};
        for (const Fit& g : fits_at) {
            Point pt = simulated_refit(p, g);
            if (pt.chi2 < best.chi2) best = std::move(pt);
        }
        return best;
    }

    // One simulation per speed at scales (a, b) with the physics.
    std::vector<Simulations::Request> requests_at(double a, double b, const Physics& physics) const {
        std::vector<Simulations::Request> out;
        for (double v : dg.speeds)
            if (std::none_of(out.begin(), out.end(), [v](const Simulations::Request& q) { return q.speed_mm_min == v; })) out.push_back({v, a, b, physics});
        return out;
    }
    // The simulations simulated_refit(p, g) runs first (as it decides them): none where a
    // measurement-chain candidate stays near the centre with fine structure.
    std::vector<Simulations::Request> first_requests(double p, const Fit& g) const {
        const bool near = left_to_similarity(g);
        if (near && !engine) return {};
        return requests_at(centre.first * (near ? 1.0 : g.th[0]), centre.second * (near ? 1.0 : g.th[1]), physics_at(p));
    }
    Physics physics_at(double p) const { return engine ? m.cand->engine(&p, dg.vmin, dg.calibrated_speed) : Physics{}; }
    // What a value's refit will simulate where that is known before its fits: an engine candidate's
    // value in the bonds at the centre's scales, where the curves carry fine structure (its refits
    // stay near the centre there, simulated_refit). Empty otherwise.
    std::vector<Simulations::Request> centre_requests(double p) const {
        if (!(engine && dg.in.simulator.fine_structure)) return {};
        return requests_at(centre.first, centre.second, physics_at(p));
    }

    double reference() const {
        double c = 1e300;
        for (const auto& q : pts) c = std::min(c, q.chi2);
        return c;
    }
    double threshold() const { return 3.84 * std::max(1.0, reference() / std::max(1.0, n_effective - static_cast<double>(th_hat.size()))); }

    // Steps out from the optimum, doubling, until the profile has risen past the threshold or the bound is reached.
    //
    // Where a value's simulation is known before its fits (centre_requests: with the DEM, an
    // engine candidate), the values it may step to next are simulated alongside it on the spare
    // threads (Options::jobs): first the other side's value at the same step, then this side's
    // next ones. A value that is not reached was simulated in vain; the profile is the same.
    void step_out() {
        const double p_hat = th_hat[j];
        std::vector<double> ahead[2];  // the values each side (0: below, 1: above) steps to, doubling its step
        for (int s = 0; s < 2; ++s) {
            double step = 2 * first_step;
            for (int k = 0; k < 6; ++k, step *= 2) ahead[s].push_back(std::clamp(p_hat + (s ? 1 : -1) * step, sj.low, sj.high));
        }
        for (int side : {-1, 1}) {
            const auto& values = ahead[side < 0 ? 0 : 1];
            for (int k = 0; k < 6; ++k) {
                const double p = values[k];
                if (std::abs(p - pts.back().p) < 1e-12 || std::abs(p - p_hat) < 1e-12) break;
                auto batch = centre_requests(p);
                if (!batch.empty() && !dg.simulations.has(batch)) {
                    const std::size_t per_value = batch.size();
                    std::vector<double> next;
                    if (side < 0) next.push_back(ahead[1][k]);
                    next.insert(next.end(), values.begin() + k + 1, values.end());
                    for (double pn : next) {
                        if (batch.size() + per_value > static_cast<std::size_t>(dg.simulations.jobs)) break;
                        if (std::abs(pn - p) < 1e-12 || std::abs(pn - p_hat) < 1e-12) continue;
                        append(batch, centre_requests(pn));
                    }
                    dg.simulations.prefetch(batch);
                }
                pts.push_back(value_at(p));
                if (pts.back().chi2 - reference() >= threshold() || p == sj.low || p == sj.high) break;
            }
        }
    }

    // The profile steps out from the fit's value and stops where it crosses the threshold, so a
    // valley beyond that rise is never profiled: benchmark seed 51, case 5, a compliance of 0.0267
    // mm/N fitted at 0.0401 (scales 1.04, 0.96), where the profile crossed the threshold 0.0016
    // either side, but at 0.025 the rest refits at scales (0.89, 1.31) with chi-square 532 against
    // 593 at the stepped-out minimum. So, without fine structure and where asked
    // (Options::profile_scan_values; not the default, for its cost), the profile is also taken at
    // values spread evenly over the magnitude's range (the candidate's declared range, not the
    // case's), each from the same three starts; the minimum, the parabola and the interval then
    // see the whole range. With the DEM each value far from the centre costs new simulations (at
    // the paper's resolution a minute or more each) whose break order, not the magnitude, would
    // decide their chi-square, so there the profile stays local.
    void scan() {
        if (dg.in.simulator.fine_structure) return;
        const int n = dg.o.profile_scan_values;
        for (int k = 0; k < n; ++k) {
            const double p = sj.low + (k + 0.5) / n * (sj.high - sj.low);
            const bool profiled = std::any_of(pts.begin(), pts.end(), [&](const Point& q) { return std::abs(q.p - p) < first_step; });
            if (!profiled) pts.push_back(value_at(p)), ++iv.scanned;
        }
    }

    // The profile's minimum, from a parabola through the lowest value and its neighbours: the
    // estimate on the simulator itself, where the similarity's optimum can lie off it.
    void add_parabola_minimum() {
        const std::size_t k = std::min_element(pts.begin(), pts.end(), by_chi2) - pts.begin();
        if (k == 0 || k + 1 >= pts.size()) return;
        const double x0 = pts[k - 1].p, x1 = pts[k].p, x2 = pts[k + 1].p;
        const double y0 = pts[k - 1].chi2, y1 = pts[k].chi2, y2 = pts[k + 1].chi2;
        const double den = (x0 - x1) * (x0 - x2) * (x1 - x2);
        const double A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
        const double B = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
        if (!(A > 0)) return;
        const double pv = std::clamp(-B / (2 * A), x0, x2);
        if (std::abs(pv - x1) > 1e-6 * (sj.high - sj.low)) {
            pts.push_back(value_at(pv));
            std::sort(pts.begin(), pts.end(), by_value);
        }
    }

    // The mean of the profile likelihood, L(p) = exp(-(chi-square(p) - minimum) / (2 x the Birge
    // ratio)), over the profiled values (chi-square linear between them), and the fit there: the
    // estimate under a flat prior on the magnitude and squared error. On a flat profile the minimum
    // wanders with the noise from one value to another; the mean weighs them all. Where the profile
    // is sharp it is the minimum. Beyond the outermost values (past the threshold, or the range's
    // ends) nothing is added.
    void add_mean() {
        const double ref = reference(), birge = threshold() / 3.84;
        double w_sum = 0, wp_sum = 0;
        for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
            const int sub = 64;
            const double dp = (pts[k + 1].p - pts[k].p) / sub;
            for (int i = 0; i < sub; ++i) {
                const double t = (i + 0.5) / sub;
                const double c = pts[k].chi2 + t * (pts[k + 1].chi2 - pts[k].chi2);
                const double w = std::exp(-(c - ref) / (2 * birge)) * dp;
                w_sum += w, wp_sum += w * (pts[k].p + t * (pts[k + 1].p - pts[k].p));
            }
        }
        iv.mean = w_sum > 0 ? wp_sum / w_sum : pts.front().p;
        // the fit there: a profiled value's own where one lies within a thousandth of the range
        const auto near = std::min_element(pts.begin(), pts.end(), [&](const Point& a, const Point& b) { return std::abs(a.p - iv.mean) < std::abs(b.p - iv.mean); });
        const Point at = std::abs(near->p - iv.mean) <= 1e-3 * (sj.high - sj.low) ? *near : value_at(iv.mean);
        iv.mean = at.p, iv.mean_chi2 = at.chi2, iv.mean_th = at.th;
    }

    // The interval where the profile (sorted by value) stays within the threshold of its minimum.
    ProfileInterval interval() {
        const double ref = reference(), thr = threshold();
        iv.threshold = thr;
        iv.values = static_cast<int>(pts.size());
        const std::size_t im = std::min_element(pts.begin(), pts.end(), by_chi2) - pts.begin();
        iv.best_th = pts[im].th;
        iv.best_chi2 = pts[im].chi2;
        iv.hat_chi2 = std::find_if(pts.begin(), pts.end(), [&](const Point& q) { return q.p == th_hat[j]; })->chi2;
        // where the profile crosses the threshold between two values: linear in sqrt(rise) (a quadratic profile's is linear)
        auto crossing = [&](std::size_t in_side, std::size_t out_side) {
            const double r0 = std::sqrt(std::max(0.0, pts[in_side].chi2 - ref)), r1 = std::sqrt(std::max(0.0, pts[out_side].chi2 - ref));
            const double t = r1 > r0 ? std::clamp((std::sqrt(thr) - r0) / (r1 - r0), 0.0, 1.0) : 1.0;
            return pts[in_side].p + t * (pts[out_side].p - pts[in_side].p);
        };
        // The interval is the hull of the confidence set {p : chi-square(p) - minimum < threshold}:
        // from the outermost values within the threshold on either side. The simulated profile is
        // not smooth, and a value whose refit stayed in a worse valley can rise past the threshold
        // between values within it (benchmark seed 41, case 4: 278.0 at 0.0480 and 276.5 at 0.0500
        // mm/N, but 282.7 at the fit's 0.04998; walking out from the minimum, the interval was
        // [0.04999, 0.05]).
        std::size_t lo = im, hi = im;
        for (std::size_t k = 0; k < im; ++k)
            if (pts[k].chi2 - ref < thr) {
                lo = k;
                break;
            }
        for (std::size_t k = pts.size(); k-- > im + 1;)
            if (pts[k].chi2 - ref < thr) {
                hi = k;
                break;
            }
        iv.low = lo > 0 ? crossing(lo, lo - 1) : pts.front().p;
        iv.high = hi + 1 < pts.size() ? crossing(hi, hi + 1) : pts.back().p;
        return iv;
    }

    const Diagnoser& dg;
    const Model& m;
    const std::vector<double>& th_hat;     // the candidate's fit
    const std::vector<Data>& cds;          // the recordings at its centre
    const std::pair<double, double> centre;
    const double n_effective;
    const std::size_t j;                   // the profiled parameter (the magnitude)
    const Spec sj;
    const bool engine;
    double first_step = 0;                 // the first step out from the fit's value
    ProfileInterval iv;
    std::vector<Point> pts;
    std::map<std::tuple<double, double, double>, std::map<double, CurveXY>> simulated;  // by (a, b, value), then speed
};

ProfileInterval Diagnoser::profile_interval(const Model& m, const std::vector<double>& th_hat, const std::vector<Data>& cds,
                                            std::pair<double, double> centre, double n_effective, const FittedParameter& curvature) const {
    return Profile(*this, m, th_hat, cds, centre, n_effective, curvature).run();
}

std::string Diagnoser::decide() {
    std::vector<std::size_t> order;
    std::vector<std::string> centre_only;  // the candidates whose gain is their centre's (fit_candidate)
    for (std::size_t k = 0; k < D.candidates.size(); ++k) {
        CandidateResult& c = D.candidates[k];
        if (c.delta_bic_own_centre && c.delta_bic < -o.decisive_delta_bic && !(*c.delta_bic_own_centre < -o.decisive_delta_bic)) {
            c.note = (c.note.empty() ? "" : c.note + "; ") + fmt::format("not counted: against the unaugmented model refitted on its own centre it gains ΔBIC {:.1f} (not beyond −{}): "
                                 "its ΔBIC {:.1f} is its centre's simulation, not its physics",
                                 *c.delta_bic_own_centre, o.decisive_delta_bic, c.delta_bic);
            centre_only.push_back(fmt::format("{} ({:.1f}; {:.1f} at its own centre)", c.name, c.delta_bic, *c.delta_bic_own_centre));
            continue;
        }
        // one not fitted (rate_dependence at one speed: ΔBIC 0) is no best nor runner-up; sorted
        // among them at 0 it never changed a margin, min(runner-up, 0), only the message
        if (c.free_parameters == 0) continue;
        order.push_back(k);
    }
    std::sort(order.begin(), order.end(), [&](auto i, auto j) { return D.candidates[i].delta_bic < D.candidates[j].delta_bic; });
    int mismatch_windows = 0;
    for (const auto& rr : D.recordings) mismatch_windows += static_cast<int>(rr.windows.size());
    std::string why;
    std::string winner;
    if (!order.empty()) {
        const CandidateResult& b = D.candidates[order[0]];
        // Every χ² takes the noise as correlated as the noise model says: white, unless a long enough
        // pre-contact baseline measured its lag-1 autocorrelation. A load cell's filter that no
        // baseline showed leaves the best candidate's residual correlated too (a blind null recording
        // with a 5 Hz filter at 100 Hz: lag-1 0.58, and a seating named at ΔBIC −26), and so does
        // structure the candidate leaves. Either way its samples carry less evidence than χ² counts:
        // where the residual's lag-1 autocorrelation lies beyond the model's by more than 3 of its
        // SEs, sqrt((1 − ρ²)/n), every ΔBIC is re-weighted by the efficiency the residual's implies
        // relative to the model's ((1 − ρ)/(1 + ρ), align.hpp): χ² × that, n_eff × that.
        double rho_model = 0, samples = 0;
        // (a baseline's lag-1 estimate below 0 is its own scatter: the efficiency takes it as 0, and so does this)
        for (const auto& d : ds)
            rho_model += std::clamp(d.a->noise.rho1, 0.0, 0.99) * static_cast<double>(d.grid.size()), samples += static_cast<double>(d.grid.size());
        rho_model = samples > 0 ? rho_model / samples : 0;
        const double lag1_z = (b.residual_lag1 - rho_model) / std::sqrt(std::max(1e-12, 1 - rho_model * rho_model) / std::max(1.0, samples));
        const auto efficiency_at = [](double rho) {
            Noise n;
            n.rho1 = rho;
            return n.efficiency();
        };
        const double reweight = o.reweight_correlated_residual && lag1_z > 3 ? std::min(1.0, efficiency_at(b.residual_lag1) / efficiency_at(rho_model)) : 1.0;
        verdict_reweight = reweight;
        const auto evidence = [&](const CandidateResult& c) {
            if (reweight == 1.0 || c.free_parameters == 0) return c.delta_bic;  // 0: not fitted (rate at one speed)
            const double dk = static_cast<double>(c.free_parameters) - static_cast<double>(base.specs().size());
            return (c.chi2 - D.base_chi2) * reweight + dk * std::log(n_eff * reweight);
        };
        const double best = evidence(b);
        const double runner = order.size() > 1 ? evidence(D.candidates[order[1]]) : 0.0;
        const double margin = std::min(runner, 0.0) - best;
        const bool strong = best < -o.decisive_delta_bic;
        const bool distinct = margin > o.decisive_delta_bic;
        // it explains the mismatch when its refit removes at least four fifths of the located mismatch
        // (|mean residual| x width summed over the significant windows); a partial absorption of an
        // effect outside the library leaves more
        const bool explains = b.remaining_area <= o.explained_area;
        // and only where there is a mismatch: the unaugmented refit's chi-square above its noise
        // expectation. At or below it the recordings are the unaugmented model within the noise, which
        // the issue calls `none` (no significant mismatch), whatever a candidate still gains: a
        // null's seating gained ΔBIC -43 there, from the base's own small model error. With the
        // specimen scatter in the variance the expectation lies below n by design (the term is
        // conservative), so there the test is not made.
        const bool misfit = n_specimens > 0 || D.base_chi2 > n_eff;
        // its held-out error below the unaugmented one (not for a two-speed candidate whose folds hold one speed)
        auto cross_validated_of = [&](const CandidateResult& c) { return R >= 2 && c.cv_error >= 0; };
        auto cv_ok_of = [&](const CandidateResult& c) { return !cross_validated_of(c) || c.cv_error < c.cv_error_base; };
        const bool cross_validated = cross_validated_of(b);
        const bool cv_ok = cv_ok_of(b);
        // and it leaves the tail of its residual flat: none of the library's physics makes a slope
        // there (align.hpp, tail_trend), so one it leaves is a mismatch from outside the library (a
        // drifting load cell; benchmark seeds 31 and 51, case 37, which friction took up)
        const bool flat_tail = !trend_significant(b.tail_trend_z);
        why = fmt::format("best {}: ΔBIC {:.1f}{} ({} −{}), runner-up {} at {:.1f} (margin {:.1f}, {} {}), {} residual window(s) left after its "
                          "refit ({:.0f} % of the located mismatch{}){}{}",
                          b.name, best,
                          reweight < 1.0 ? fmt::format(" (its residual's lag-1 autocorrelation {:.2f} against the noise model's {:.2f}, z {:.1f}: "
                                                       "every ΔBIC re-weighted by the efficiency that implies, {:.2f}; {:.1f} as counted)",
                                                       b.residual_lag1, rho_model, lag1_z, reweight, b.delta_bic)
                                         : "",
                          strong ? "beyond" : "not beyond", o.decisive_delta_bic,
                          order.size() > 1 ? D.candidates[order[1]].name : "-", runner, margin, distinct ? "beyond" : "not beyond",
                          o.decisive_delta_bic, b.remaining_windows, 100 * b.remaining_area,
                          // above 100 %: its windows hold more than the unaugmented refit's (a blind
                          // null read "143 % of the located mismatch" as if a share were left)
                          b.remaining_area > 1 ? ": more than the unaugmented refit left" : "",
                          cross_validated ? fmt::format(", leave-one-out χ² {:.1f} vs {:.1f} unaugmented", b.cv_error, b.cv_error_base)
                          : R < 2         ? ", one recording: no cross-validation"
                          : b.eligible    ? ", " + b.note
                                          : "",
                          b.eligible ? "" : "; " + b.note);
        if (!misfit)
            why += fmt::format("; the unaugmented refit is at the noise level (χ² {:.1f} against its expectation {:.1f}): no significant "
                               "mismatch",
                               D.base_chi2, n_eff);
        if (!flat_tail)
            why += fmt::format("; the tail of its residual still slopes by {:.2g} N/mm (z {:.1f}, beyond {:.2f}), which no candidate makes",
                               b.tail_trend_N_per_mm, b.tail_trend_z, significance_z(R, o.align));
        if (strong && distinct && explains && misfit && cv_ok && b.eligible && flat_tail) {
            winner = b.name;
            D.parameters = b.parameters;
        } else if (strong && explains && misfit && cv_ok && b.eligible && flat_tail) {
            // not named only for want of a margin: which candidates the recordings do not tell apart,
            // each passing every other rule on its own
            for (std::size_t k : order) {
                const CandidateResult& c = D.candidates[k];
                if (!(evidence(c) < best + o.decisive_delta_bic)) break;
                if (evidence(c) < -o.decisive_delta_bic && c.remaining_area <= o.explained_area && cv_ok_of(c) && c.eligible &&
                    !trend_significant(c.tail_trend_z))
                    D.indistinguishable.push_back(c.name);
            }
            if (D.indistinguishable.size() < 2) D.indistinguishable.clear();
        }
    }
    if (!centre_only.empty()) {
        std::string list;
        for (const auto& c : centre_only) list += (list.empty() ? "" : ", ") + c;
        why += fmt::format("{}not counted, their gain against the unaugmented model refitted on their own centre not decisive: {}",
                           why.empty() ? "" : "; ", list);
    }
    // e.g. "bond_softening and strength_heterogeneity each explain it decisively, but the recordings
    // do not tell them apart"
    std::string apart;
    if (!D.indistinguishable.empty()) {
        apart = D.indistinguishable.front();
        for (std::size_t k = 1; k < D.indistinguishable.size(); ++k)
            apart += (k + 1 == D.indistinguishable.size() ? " and " : ", ") + D.indistinguishable[k];
        apart += " each explain it decisively, but the recordings do not tell them apart";
    }
    if (!winner.empty()) {
        D.verdict = winner;
        D.evidence = "decisive: " + why;
    } else if (mismatch_left()) {
        D.verdict = "unexplained";
        const std::string left = base_windows > 0 ? fmt::format("{} significant residual window(s) remain", base_windows)
                                                  : fmt::format("the residual slopes over the {} (z {:.1f})", base_trend.describe(), base_trend.z);
        D.evidence = apart.empty() ? fmt::format("{} after refitting the calibrated parameters, and no candidate explains the mismatch "
                                                 "decisively — {}",
                                                 left, why)
                                   : fmt::format("{} after refitting the calibrated parameters; {} — {}", left, apart, why);
    } else {
        D.verdict = "none";
        D.evidence = fmt::format("no significant residual window after refitting the calibrated parameters ({} window(s) against the "
                                 "as-given simulation); {}{}",
                                 mismatch_windows, apart.empty() ? "" : apart + " — ", why);
        // `none` says no physics is missing, not that the calibrated set fits: a refit that had to
        // move it beyond two prior SDs (outside what the prior holds likely for a calibration) is a
        // recalibration, and it may have absorbed a missing effect (a compliance and a softer
        // specimen give nearly the same curve, Known limits 1). helper-44's pith recording with a
        // concealed 0.012 mm/N, stopped at a 50 % drop: `none`, the displacement scale at 1.66.
        const std::string moves = far_moves(D.base_parameters, o.calibrated_sd);
        if (!moves.empty())
            D.evidence += fmt::format("; but the refit moved the calibrated parameters beyond two prior SDs ({}): the calibrated set does "
                                      "not reproduce these recordings as given, and the refit may have absorbed a missing effect — the "
                                      "corrected parameters.toml is a recalibration, to be checked against the calibration's own test",
                                      moves);
    }
    return winner;
}

// A recording is another specimen than the simulated one, and the specimen scatter term counts
// their difference as a variance per sample, independent from sample to sample. But a specimen's
// difference runs along the whole curve (a peak a little lower, a drop a little later), and a
// candidate whose parameters reshape the curve can take up part of it, a gain that thousands of
// samples count many times over. What a specimen difference alone gains a candidate is measured
// here, on the recordings as the null hypothesis says they are: the unaugmented model refitted on
// the winner's own centre, plus each other specimen's difference from the simulated one. Each is
// fitted as the recordings were (the candidate from its starts; the unaugmented model from its own
// fit there, the as-given scales and the candidate's fit less its parameters), and its ΔBIC
// counted as the verdict counts it (re-weighted alike). The winner passes where its own
// ΔBIC, in the same frame (over the unaugmented model refitted on its centre), lies below
// min(0, the most negative null) by the decisive margin; where it does not, the
// evidence says so (a caution), and with Options::specimen_null_rule the verdict is `unexplained`
// (or `none`). Written for the wheat straw bending example (a null of another packing at 200 Hz
// named bond_softening by ΔBIC −229.7, confirmed in full simulations at −797), which with four
// specimens it does not catch: that packing's peak lies earlier than any of the four others' (its
// nulls −10.5 at most). With sixteen, which reach the packings' tail, and the rule, the wheat
// example's config, such nulls are not named (docs/DIAGNOSE.md, Known limits 8).
// No new simulation: the other specimens are those of the scatter term, an engine winner keeps
// its grid.
std::string Diagnoser::check_specimen_nulls(const std::string& winner) {
    const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
    if (n_specimens <= 0 || wi >= base_at_centre.size() || base_at_centre[wi].empty()) return winner;
    say(fmt::format("{} leads: fitting the other specimens' versions of a null recording", winner));
    const Candidate& wc = candidate(winner);
    const Model m = model_of(&wc, wc.acts_in_engine() ? &grids[wi] : nullptr);
    const std::vector<Data>& cds = cand_data[wi];
    const std::vector<double>& th0 = base_at_centre[wi];
    const std::vector<bool> free_base(base.specs().size(), true), free_all(m.specs().size(), true);
    std::vector<double> anchor = th0;
    const std::vector<Spec> model_specs = m.specs();
    for (std::size_t j = m.off(); j < model_specs.size(); ++j) anchor.push_back(model_specs[j].start);
    std::vector<std::vector<double>> pred(R);
    for (std::size_t r = 0; r < R; ++r) pred[r] = base.predict(cds[r], r, th0);
    const double rw = verdict_reweight;
    const double extra = static_cast<double>(model_specs.size()) - static_cast<double>(base.specs().size());
    const auto counted = [&](double chi2_candidate, double chi2_base) { return (chi2_candidate - chi2_base) * rw + extra * std::log(n_eff * rw); };
    CandidateResult& c = D.candidates[wi];
    c.delta_bic_specimen_nulls.clear();
    for (int k = 0; k < n_specimens; ++k) {
        std::vector<Data> dk = specimen_version(cds, pred, k);
        std::swap(ds, dk);  // candidate_starts profiles on ds
        std::vector<std::vector<double>> starts = candidate_starts(m, wc, anchor);
        std::swap(ds, dk);
        starts.push_back(fits[wi].th);
        const Fit fc = minimise(m, dk, all, anchor, free_all, starts, o.max_evaluations);
        // The unaugmented model from its fit there, the as-given scales, and the candidate's fit
        // less the candidate's parameters: the candidate searched from many starts, and a null's
        // gain that only its search found would count against the winner (helper-49's read).
        const std::vector<double> candidate_base_part(fc.th.begin(), fc.th.begin() + static_cast<std::ptrdiff_t>(th0.size()));
        const Fit f0 = minimise(base, dk, all, th0, free_base,
                                {th0, recentred_starts(base_th_given, centres[wi].first, centres[wi].second)[1], candidate_base_part},
                                o.max_evaluations);
        c.delta_bic_specimen_nulls.push_back(counted(fc.chi2, f0.chi2));
    }
    // The winner's own gain in the same frame as the nulls': against the unaugmented model refitted
    // on the winner's centre, not on the unaugmented refit's (helper-49's second point). A centre
    // is a simulation with its bonds broken in its own order, so the gain over the unaugmented
    // refit's centre holds what the winner's centre alone fits better, which the nulls, all on the
    // winner's centre, never see. Measured on the wheat tail null 13 (four specimens): -181.7
    // re-weighted over the unaugmented refit's centre, -59.4 on the winner's (docs/DIAGNOSE.md,
    // Verdict rules).
    const double own = counted(c.chi2, base_at_centre_chi2[wi]);
    const double worst = std::min(0.0, *std::min_element(c.delta_bic_specimen_nulls.begin(), c.delta_bic_specimen_nulls.end()));
    std::string list;
    for (double v : c.delta_bic_specimen_nulls) list += fmt::format("{}{:.1f}", list.empty() ? "" : ", ", v);
    const std::string whose = n_specimens == 1 ? std::string("the other specimen's version") : fmt::format("the {} other specimens' versions", n_specimens);
    const std::string how =
        fmt::format("on {} of a null recording (the unaugmented refit plus each specimen's difference) it gains ΔBIC {}", whose, list);
    if (own < worst - o.decisive_delta_bic) {
        D.evidence += fmt::format("; beyond what a specimen difference alone gives it: {} (its own {:.1f} on its centre, beyond {:.1f} − {})",
                                  how, own, worst, o.decisive_delta_bic);
        return winner;
    }
    const std::string reason =
        fmt::format("its ΔBIC {:.1f} on its centre is not beyond what a specimen difference alone gives it ({:.1f} − {}): {}", own, worst,
                    o.decisive_delta_bic, how);
    if (o.specimen_null_rule) {
        demote(winner, fmt::format("not beyond what a specimen difference alone gives it: {}", how), reason);
        return {};
    }
    // By default a caution, not a rule: on the rice DEM recordings of docs/DIAGNOSE.md it takes
    // away a right name of the model's own packing (a softening whose specimen nulls reach −149
    // against its own −99.6 on its centre), with sixteen specimens two of other packings, and
    // catches no wrong name; on wheat, with sixteen, it does (that example's config sets it).
    D.evidence += "; caution: " + reason + " — a recording of another specimen could give this gain with nothing missing";
    return winner;
}

std::string Diagnoser::confirm_by_full_simulation(const std::string& winner) {
    // The verdict rests on fits in which the scales act by similarity around a centre. Where the
    // curves carry fine structure, a fit that moved beyond kSimilarityTrusted was never re-centred (a
    // new centre breaks its bonds in another order and fits worse, see refit_unaugmented), so its
    // chi-square rests on a similarity the simulator may not reproduce. Here it is simulated at its
    // own parameters: a load-cell drift concealed in a DEM recording (docs/DIAGNOSE.md, independent
    // recordings) was taken for blade friction at ΔBIC −210 with no window left, its fit 5.6 % from
    // its centre, and its full simulation fitted worse than before the fit (NRMSE 0.106 against
    // 0.090). A wrong name is worse than no name, so the winner must stay decisive with both fits
    // simulated in full: the same parameter counts, so ΔBIC moves by the two chi-square changes.
    // (Without fine structure the fits are re-centred on the simulator, and the full run at a
    // similarity optimum differs from it by the similarity's second-order error, which a refit there
    // would remove: a right seating on the stand-in went from χ² 263 fitted to 551 in full.)
    const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
    const Candidate& wc = candidate(winner);
    double chi2_winner = 0, chi2_base = bf.chi2;
    bool near_winner = false;
    const bool near_base = near_centre(base, bf.th);
    {  // both full runs side by side
        auto batch = full_run_requests(&wc, fits[wi].th, centres[wi]);
        if (!near_base) append(batch, full_run_requests(nullptr, bf.th, {a0, b0}));
        simulations.prefetch(batch);
    }
    confirmed_run = full_run(&wc, fits[wi].th, centres[wi], cand_data[wi], &chi2_winner, &near_winner);
    confirmed_th = fits[wi].th, confirmed_chi2 = chi2_winner, confirmed_near = near_winner;
    // near its centre the unaugmented refit's full run is the centre's own simulation, which its fit
    // compared already: the same chi-square, without running it again
    if (!near_base) full_run(nullptr, bf.th, {a0, b0}, ds_base, &chi2_base);
    // The unaugmented model's full simulation is the better of that run and the simulation as given
    // (its onsets and baselines refitted): both are simulations of it, and a refit run that breaks
    // its bonds in another order is no evidence for the winner. A load-cell drift (tests/data/
    // diagnose_dem_drift_240.csv, with the specimen scatter) was taken for friction at χ² 197.9 in
    // full against 319.7 for the unaugmented refit's run, both fitted near 34 and 61.
    const double chi2_given = as_given_chi2();
    const bool given_better = chi2_given < chi2_base;
    chi2_base = std::min(chi2_base, chi2_given);
    const double full_delta = D.candidates[wi].delta_bic + (chi2_winner - fits[wi].chi2) - (chi2_base - bf.chi2);
    const std::string how = fmt::format("in full simulations (χ² {:.1f} for {}{}, {:.1f} unaugmented{}; the fits' {:.1f} and {:.1f}) its ΔBIC is {:.1f}",
                                        chi2_winner, winner, near_winner ? ", near its centre" : "", chi2_base,
                                        given_better ? ", as given" : near_base ? ", near its centre" : "", fits[wi].chi2, bf.chi2, full_delta);
    if (full_delta < -o.decisive_delta_bic) {
        D.evidence += "; confirmed by the full simulation: " + how;
        return winner;
    }
    demote(winner, fmt::format("not confirmed by the full simulation: {}", how),
           fmt::format("the full simulation does not confirm it: {} (not beyond −{})", how, o.decisive_delta_bic));
    return {};
}

// The unaugmented model's chi-square on the simulation as given: the scales and relative changes as
// calibrated, only the onsets and baselines fitted.
double Diagnoser::as_given_chi2() const {
    const std::vector<double> th = default_theta(base);
    return minimise(base, ds_given, all, th, alignment_only(th.size()), {th}, o.max_evaluations).chi2;
}

// The chi-square of a fit th of `cand` (nullptr: the unaugmented model) refitted after simulating
// again at all of its calibrated parameters: its centre times its scales, and the further factors'
// relative changes, which the fits move along linear sensitivities taken at the centre (an engine
// candidate: its grid simulated again there too). The starts are the fit itself, now the centre;
// repeated from each refit until chi-square gains less than 1, in at most kRefitInFullRounds rounds.
// The relative changes stay within the fits' range of +-30 % of the calibrated values.
constexpr int kRefitInFullRounds = 4;

double Diagnoser::refit_in_full(const Candidate* cand, std::size_t ci, const std::vector<double>& th, std::pair<double, double> centre) const {
    const bool engine = cand && cand->acts_in_engine();
    Model m = model_of(cand, engine ? &grids[ci] : nullptr);
    double na = centre.first, nb = centre.second;
    std::vector<double> rel(m.S(), 0.0), cur = th;
    double best = std::numeric_limits<double>::infinity();
    EngineGrid g;
    // Each round moves the centre to the last refit and refits from there; a linear sensitivity is
    // accurate only near its centre, so a large move takes a few rounds (kRefitInFullRounds).
    for (int round = 0; round < kRefitInFullRounds; ++round) {
        na *= cur[0], nb *= cur[1];
        for (std::size_t j = 0; j < m.S(); ++j) rel[j] += cur[m.sens0() + j];
        const std::vector<Data> nd = centred_data(na, nb, rel);
        m.sens_centre = rel;
        if (engine) {
            g = grids[ci];
            resimulate_grid(g, *cand, na, nb, nd, further_factors(rel));
            m.grid = &g;
        }
        std::vector<double> start = cur;
        start[0] = start[1] = 1.0;
        for (std::size_t j = 0; j < m.S(); ++j) start[m.sens0() + j] = 0.0;
        // and from the further parameters as calibrated: the fit may hold them where only the linear
        // sensitivities' error made that a minimum
        std::vector<double> calibrated = start;
        for (std::size_t j = 0; j < m.S(); ++j) calibrated[m.sens0() + j] = -rel[j];
        const Fit f = minimise(m, nd, all, start, std::vector<bool>(m.specs().size(), true), {start, calibrated}, o.max_evaluations);
        const bool settled = !(f.chi2 < best - 1.0);
        best = std::min(best, f.chi2);
        if (settled) break;
        cur = f.th;
    }
    return best;
}

std::string Diagnoser::confirm_by_refit_in_full(const std::string& winner) {
    // The fits move the further calibrated parameters (the stand-in's blade contact) along linear
    // sensitivities, and a Hertz contact is not linear in its stiffness: on two benchmark nulls at
    // 416 and 491 Hz (seeds 52 and 61) a series compliance of 0.0014-0.0016 mm/N took up the linear
    // term's error at ΔBIC -373 and -94, no window left (docs/DIAGNOSE.md). Simulated again at all of
    // their parameters and refitted there, both fits lose that error, and the winner must stay
    // decisive: the same parameter counts, so ΔBIC moves by the two chi-square changes.
    const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
    const Candidate& wc = candidate(winner);
    const double chi2_winner = refit_in_full(&wc, wi, fits[wi].th, centres[wi]);
    const double chi2_base = refit_in_full(nullptr, 0, bf.th, {a0, b0});
    const double full_delta = D.candidates[wi].delta_bic + (chi2_winner - fits[wi].chi2) - (chi2_base - bf.chi2);
    const std::string how = fmt::format("simulated again at all of their calibrated parameters and refitted (χ² {:.1f} for {}, {:.1f} unaugmented; "
                                        "the fits' {:.1f} and {:.1f}), its ΔBIC is {:.1f}",
                                        chi2_winner, winner, chi2_base, fits[wi].chi2, bf.chi2, full_delta);
    if (full_delta < -o.decisive_delta_bic) {
        D.evidence += "; confirmed when " + how;
        return winner;
    }
    demote(winner, fmt::format("not confirmed when {}", how), fmt::format("not confirmed when {} (not beyond −{})", how, o.decisive_delta_bic));
    return {};
}

std::vector<Data> Diagnoser::specimen_version(const std::vector<Data>& cds, const std::vector<std::vector<double>>& pred, int k) const {
    std::vector<Data> dk = cds;
    for (std::size_t r = 0; r < R; ++r) {
        const CurveXY& own = ds_given[r].sim;
        const CurveXY& other = specimens.at(speeds[r])[static_cast<std::size_t>(k)];
        const std::vector<double> q = sample_points(cds[r], own);
        const std::vector<double> fo = interpolate(other.x_mm, other.force_N, q), fs = interpolate(own.x_mm, own.force_N, q);
        for (std::size_t i = 0; i < q.size(); ++i) dk[r].y[i] = pred[r][i] + fo[i] - fs[i];
    }
    return dk;
}

// A real recording is another specimen than the simulated one. The profile's interval knows the
// noise and the specimen scatter as a variance per sample, as if independent from sample to sample,
// but a specimen's difference runs along the whole curve (a peak a little higher, a drop a little
// later), and it moves the magnitude as one. Here each other specimen stands in for the recording's:
// the winner's fitted curves plus that specimen's difference from the simulated one (both at the
// calibrated parameters as given, put on the recordings' samples as the scatter is), refitted from
// the fit. Against the same refit of the fitted curves alone (which the prior moves a little), the
// magnitude's change is what one specimen difference makes of it: a parametric bootstrap over the
// specimens, one draw each. No new simulation: an engine winner keeps its grid.
std::vector<double> Diagnoser::specimen_errors(const Model& m, std::size_t wi) const {
    const std::vector<Data>& cds = cand_data[wi];
    const std::vector<double>& th = fits[wi].th;
    const std::vector<bool> free(m.specs().size(), true);
    std::vector<Data> dk = cds;
    std::vector<std::vector<double>> pred(R);
    for (std::size_t r = 0; r < R; ++r) dk[r].y = pred[r] = m.predict(cds[r], r, th);
    const double control = minimise(m, dk, all, th, free, {th}, o.max_evaluations).th[m.off()];
    std::vector<double> err;
    for (int k = 0; k < n_specimens; ++k)
        err.push_back(minimise(m, specimen_version(cds, pred, k), all, th, free, {th}, o.max_evaluations).th[m.off()] - control);
    return err;
}

void Diagnoser::profile_winner(const std::string& winner) {
    const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
    const Candidate& wc = candidate(winner);
    const Model m = model_of(&wc, wc.acts_in_engine() ? &grids[wi] : nullptr);
    const ProfileInterval iv = profile_interval(m, fits[wi].th, cand_data[wi], centres[wi], n_eff, D.parameters.front());
    const double moved_from = fits[wi].th[m.off()];
    // Both simulated again. Where the fit's value lies outside the profile's interval the simulator
    // contradicts it, and the profile's minimum is the estimate. Within it the data do not tell them
    // apart, and the fit's value stands: the profile is coarse (a few values and a parabola), the
    // fit's surrogate is dense, and on a flat profile its minimum wanders with the noise (a 22 Hz
    // seating's toe moved from +11 % to +64 % on a chi-square 0.5 lower).
    // The full simulations at th and at the fit's value (the latter where the confirmation did not
    // run it already), side by side: their chi-square.
    auto full_runs_at_and_at_fit = [&](const std::vector<double>& th) {
        double chi2_at = 0, chi2_fit = confirmed_chi2;
        const bool fit_run_needed = confirmed_run.empty() || confirmed_th != fits[wi].th;
        auto batch = full_run_requests(m.cand, th, centres[wi]);
        if (fit_run_needed) append(batch, full_run_requests(m.cand, fits[wi].th, centres[wi]));
        simulations.prefetch(batch);
        full_run(m.cand, th, centres[wi], cand_data[wi], &chi2_at);
        if (fit_run_needed) full_run(m.cand, fits[wi].th, centres[wi], cand_data[wi], &chi2_fit);
        return std::pair{chi2_at, chi2_fit};
    };
    bool moved = iv.hat_chi2 - iv.best_chi2 > iv.threshold;
    std::vector<double> moved_th = iv.best_th;
    std::string contradicted;  // FittedParameter::contradicted
    bool to_mean = false;
    if (o.magnitude_mean && !iv.mean_th.empty() && iv.mean_th != fits[wi].th) {
        // The profile likelihood's mean (Options::magnitude_mean), verified by the full simulation
        // as the minimum is below, but it need not fit better than the fit's value: it stands
        // where the full run there lies within the profile's threshold of the full run at the
        // fit's value (the simulator does not contradict it).
        double chi2_mean = 0, chi2_fit = 0;
        if (o.rerun) std::tie(chi2_mean, chi2_fit) = full_runs_at_and_at_fit(iv.mean_th);
        if (!o.rerun || chi2_mean - chi2_fit < iv.threshold) {
            to_mean = moved = true;
            moved_th = iv.mean_th;
        }
        D.notes.push_back(fmt::format("{}: the profile likelihood's mean {:.4g} (profiled: chi-square {:.1f}){}", D.parameters.front().name, iv.mean,
                                      iv.mean_chi2,
                                      !o.rerun ? "; the estimate and the corrected parameters are taken there"
                                      : to_mean ? fmt::format("; full simulations there and at the fit's value: chi-square {:.1f} and {:.1f}, within "
                                                              "the threshold {:.3g}, so the estimate and the corrected parameters are taken there",
                                                              chi2_mean, chi2_fit, iv.threshold)
                                                : fmt::format(" was not kept: its full simulation fits worse (chi-square {:.1f}) than the fit's value's "
                                                              "({:.1f}) by more than the threshold {:.3g}",
                                                              chi2_mean, chi2_fit, iv.threshold)));
    }
    if (moved && !to_mean && o.rerun) {
        // Verified by the full simulation: the profile's refit moves its scales by similarity once
        // more, and with the DEM a run there breaks its bonds in yet another order. The move
        // stands only where the full run at it fits better than the full run at the fit's value
        // (a same-packing softening moved from w = 1.000 to 1.043 and its after-NRMSE rose from
        // 0.016 to 0.042 before this check).
        const auto [chi2_moved, chi2_fit] = full_runs_at_and_at_fit(iv.best_th);
        D.notes.push_back(fmt::format("{}: full simulations at the profile's minimum and at the fit's value: chi-square {:.1f} and {:.1f}",
                                      D.parameters.front().name, chi2_moved, chi2_fit));
        if (!(chi2_moved < chi2_fit)) {
            moved = false;
            // The profile put its minimum more than the threshold below the fit's value, the full
            // simulations put it above: the profile's minimum, which every rise is measured from,
            // is too low by more than the threshold that defines the interval (its value at the
            // fit's magnitude starts from the fit, so it is no higher than the fit's full chi-square),
            // and the interval is too narrow by an unknown amount (helper-44's
            // 50 Hz maize pith: [0.01454, 0.0161] mm/N "determined", its minimum at chi-square 5944
            // in full against the fit's 1229, the truth 0.012 outside).
            contradicted = fmt::format("the full simulation contradicts the profile (its minimum, chi-square {:.3g} below the fit's value's on the "
                                       "profile, fits worse in full: chi-square {:.1f} against {:.1f})",
                                       iv.hat_chi2 - iv.best_chi2, chi2_moved, chi2_fit);
            D.notes.push_back(fmt::format("{}: the profile's minimum {:.4g} was not kept: its full simulation fits worse (chi-square {:.1f}) than "
                                          "the fit's value {:.4g} (chi-square {:.1f})",
                                          D.parameters.front().name, iv.best_th[m.off()], chi2_moved, fits[wi].th[m.off()], chi2_fit));
        }
    }
    if (moved) fits[wi].th = moved_th;
    const std::vector<Spec> sp = m.specs();
    for (auto* ps : {&D.parameters, &D.candidates[wi].parameters}) {
        for (FittedParameter& p : *ps) {
            const std::size_t k = std::find_if(sp.begin(), sp.end(), [&](const Spec& q) { return q.name == p.name; }) - sp.begin();
            if (!moved || k == sp.size()) continue;
            const double scale = k == 0 ? centres[wi].first : k == 1 ? centres[wi].second : 1.0;
            const double shift = scale * fits[wi].th[k] - p.value;  // the curvature intervals of the rest move with their values
            p.value += shift, p.ci_low += shift, p.ci_high += shift;
        }
        FittedParameter& p = ps->front();
        p.value = fits[wi].th[m.off()];
        p.ci_low = std::min(iv.low, p.value), p.ci_high = std::max(iv.high, p.value), p.interval = "profile";
        p.contradicted = contradicted;
    }
    if (moved && !to_mean)
        D.notes.push_back(fmt::format("{}: the profile has its minimum at {:.4g} (chi-square {:.1f}), beyond the threshold below the fit's {:.4g} "
                                      "(profiled: {:.1f}); the estimate and the corrected parameters are taken there",
                                      D.parameters.front().name, fits[wi].th[m.off()], iv.best_chi2, moved_from, iv.hat_chi2));
    if (n_specimens > 0) {
        // the profile's interval on the noise and the pointwise scatter, widened by what a specimen
        // difference alone does to the magnitude (specimen_errors): their RMS times Student's t for
        // as many draws, added in quadrature to each side
        const std::vector<double> err = specimen_errors(m, wi);
        double ss = 0;
        for (double e : err) ss += e * e;
        const double rms = std::sqrt(ss / static_cast<double>(err.size()));
        const double t = gsl_cdf_tdist_Pinv(0.975, static_cast<double>(err.size()));
        const FittedParameter before = D.parameters.front();
        for (auto* ps : {&D.parameters, &D.candidates[wi].parameters}) {
            FittedParameter& p = ps->front();
            p.ci_low = std::max(p.range_low, p.value - std::hypot(p.value - p.ci_low, t * rms));
            p.ci_high = std::min(p.range_high, p.value + std::hypot(p.ci_high - p.value, t * rms));
            p.interval = "profile+specimens";
        }
        std::string es;
        for (double e : err) es += fmt::format("{}{:+.3g}", es.empty() ? "" : ", ", e);
        D.notes.push_back(fmt::format("{}: refitted on the {} other specimens' versions of the recordings (the fit's curves plus each specimen's "
                                      "difference from the simulated one), it moves by {} (RMS {:.3g}); the profile's interval [{:.4g}, {:.4g}] "
                                      "widened by {:.3g} x that RMS in quadrature: [{:.4g}, {:.4g}]",
                                      before.name, err.size(), es, rms, before.ci_low, before.ci_high, t, D.parameters.front().ci_low,
                                      D.parameters.front().ci_high));
    }
    // how well the recordings determine the magnitude, relative to the estimate
    const FittedParameter& mag = D.parameters.front();
    const double rel_low = mag.value != 0 ? 100 * (mag.ci_low / mag.value - 1) : 0.0, rel_high = mag.value != 0 ? 100 * (mag.ci_high / mag.value - 1) : 0.0;
    D.notes.push_back(fmt::format("{}: 95 % interval [{:.4g}, {:.4g}] ({:+.0f} %/{:+.0f} % of the estimate: {}) from the profile likelihood{}, the "
                                  "rest refitted at each of {} values{} ({} simulated again; chi-square rise {:.3g}: 3.84 x the reduced chi-square "
                                  "{:.3g}); from the curvature alone it was {}",
                                  mag.name, mag.ci_low, mag.ci_high, rel_low, rel_high, determination(D.parameters),
                                  n_specimens > 0 ? " widened by the other specimens' refits" : "", iv.values,
                                  iv.scanned > 0 ? fmt::format(", {} of them spread over its range", iv.scanned) : "", iv.evaluations, iv.threshold, iv.threshold / 3.84, interval_text(iv.curvature_low, iv.curvature_high)));
}

void Diagnoser::after_curves(const std::string& winner) {
    notes_at_after_curves = D.notes.size();
    // the after curves: the winner's refit, or the unaugmented one
    Model fin = model_of(nullptr, nullptr);
    std::vector<double> th = bf.th;
    double ca = a0, cb = b0;       // the centre the winner's (or the unaugmented) scales are relative to
    const std::vector<Data>* wds = &ds;
    if (!winner.empty()) {
        const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
        std::tie(ca, cb) = centres[wi];
        if (!cand_data[wi].empty()) wds = &cand_data[wi];
        fin.cand = &candidate(winner);
        fin.grid = fin.cand->acts_in_engine() ? &grids[wi] : nullptr;
        th = fits[wi].th;
    }
    const Physics physics = physics_of(fin.cand, th);  // for the corrected parameters
    for (std::size_t r = 0; r < R; ++r) {
        auto& rr = D.recordings[r];
        rr.sim_after_N = fin.predict((*wds)[r], r, th);
        rr.residual_after_N.resize(rr.sim_after_N.size());
        for (std::size_t i = 0; i < rr.sim_after_N.size(); ++i) rr.residual_after_N[i] = ds[r].y[i] - rr.sim_after_N[i];
        rr.nrmse_after = nrmse(ds[r].y, rr.sim_after_N, rr.aligned.peak_N, ds[r].contact_from);
    }
    if (o.rerun) {
        // the full simulation with the corrected calibrated parameters and the winner's physics: in the
        // engine for a bond-law winner, on the simulated curve for a measurement-chain one (with fine
        // structure and a small move: at the centre, the move by similarity; see full_run)
        bool near = confirmed_near;
        // the confirmation's run where the winner's fit still stands (the profile did not move it)
        const auto again = !confirmed_run.empty() && confirmed_th == th ? confirmed_run : full_run(fin.cand, th, {ca, cb}, *wds, nullptr, &near);
        if (near)
            D.notes.push_back(fmt::format("the after curves: the full simulation at the centre scales ({:.4g}, {:.4g}){}, and the fit's move "
                                          "from there (scales x {:.4f}, x {:.4f}, and any relative change, all within {:.0f} %) by "
                                          "similarity: a run at the moved parameters reorders the single bond breaks (docs/DIAGNOSE.md)",
                                          ca, cb, fin.cand && fin.cand->acts_in_engine() ? " with the physics in the bonds" : "", th[0], th[1],
                                          100 * kSimilarityTrusted));
        for (std::size_t r = 0; r < R; ++r) {
            const auto& p = again[r];
            D.recordings[r].nrmse_rerun = nrmse(ds[r].y, p, D.recordings[r].aligned.peak_N, ds[r].contact_from);
            D.recordings[r].sim_after_N = p;
            for (std::size_t i = 0; i < p.size(); ++i) D.recordings[r].residual_after_N[i] = ds[r].y[i] - p[i];
        }
    }
    if (in.simulator.corrected_parameters) {
        D.corrected_parameters = in.simulator.corrected_parameters(ca * th[0], cb * th[1], physics);
        D.corrected_parameters += fmt::format("# diagnose: missing physics = {}\n", D.verdict);
        for (const auto& p : D.parameters)
            D.corrected_parameters += fmt::format("# diagnose.{} = {:.6g}  # {}, 95 % CI {}{}\n", p.name, p.value, p.unit, interval_text(p.ci_low, p.ci_high),
                                                  p.contradicted.empty() ? "" : " (not determined: " + p.contradicted + ")");
    }
}

// The winner of the fits, not named after all: its row's note, the verdict `unexplained` (or
// `none`), no parameters, and evidence that keeps the fits' case for it.
void Diagnoser::demote(const std::string& winner, const std::string& row_note, const std::string& reason) {
    const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
    D.candidates[wi].note = row_note;  // its table row says why it lost
    D.parameters.clear();
    confirmed_th.clear(), confirmed_run.clear();
    D.verdict = mismatch_left() ? "unexplained" : "none";
    const std::string fitted = D.evidence.rfind("decisive: ", 0) == 0 ? D.evidence.substr(std::string("decisive: ").size()) : D.evidence;
    D.evidence = fmt::format("{} won the fits, but {}; the fits: {}", winner, reason, fitted);
}

bool Diagnoser::worse_in_full_than_given(const std::string& winner) {
    // The issue's promise is a fit that improves, shown by the full simulation. On the stand-in,
    // whose fits are not checked in full (confirm_by_full_simulation), a compliance fit that slid
    // along its valley to displacement scale 0.6 claimed chi-square 41, and its full run fitted
    // worse than the simulation as given (benchmark seed 32, case 5: NRMSE 0.226 against 0.103).
    // Such a winner is not shown to explain anything, whatever its fit's ΔBIC.
    double before = 0, after = 0;
    for (const auto& rr : D.recordings) before += rr.nrmse_before / R, after += rr.nrmse_rerun / R;
    if (after < before) return false;
    const std::string how = fmt::format("its full simulation fits worse than the simulation as given (NRMSE {:.4f} against {:.4f})", after, before);
    demote(winner, fmt::format("not named: {}", how), fmt::format("it is not named: {}", how));
    // the notes on its magnitude and its after curves came after the verdict: they describe a winner
    // no longer named, and say so
    for (std::size_t k = notes_at_verdict; k < D.notes.size(); ++k) D.notes[k] = fmt::format("(of {}, not named) {}", winner, D.notes[k]);
    return true;
}

void Diagnoser::tentative_correction() {
    // The pair not told apart both explain the mismatch decisively (decide: each passes every rule
    // but the margin), so the unaugmented refit's after curves, the default for `unexplained`, show a
    // fit that neither needs: on benchmark seed 2, case 28 (a heterogeneity with softening within
    // 8.2 of it) they left NRMSE 0.054 of 0.102 as given. The best of the pair fits, whichever
    // physics it is; which one, the recordings do not say, so it is shown as tentative and the verdict
    // stays `unexplained`.
    // Only as a full simulation (Options::rerun): a fit alone would beat the unaugmented refit by
    // construction, so the check below would say nothing.
    if (!o.tentative_correction || !o.rerun || D.verdict != "unexplained" || D.indistinguishable.empty()) return;
    double unaugmented = 0, as_given = 0;
    for (const auto& rr : D.recordings) unaugmented += rr.nrmse_rerun / R, as_given += rr.nrmse_before / R;
    const std::vector<RecordingResult> kept = D.recordings;
    const std::string kept_parameters = D.corrected_parameters;
    const std::size_t kept_notes = D.notes.size(), unaugmented_notes = notes_at_after_curves;
    const std::string& best = D.indistinguishable.front();
    after_curves(best);
    double tentative = 0;
    for (const auto& rr : D.recordings) tentative += rr.nrmse_rerun / R;
    // as for a named winner (worse_in_full_than_given), and better than what it would replace
    if (!(tentative < unaugmented && tentative < as_given)) {
        D.recordings = kept, D.corrected_parameters = kept_parameters, D.notes.resize(kept_notes);
        notes_at_after_curves = unaugmented_notes;
        D.notes.push_back(fmt::format("the after curves are the unaugmented refit's: those of {}, the best of the candidates not told apart, "
                                      "fit no better in full (NRMSE {:.4f} against {:.4f} for the unaugmented refit and {:.4f} as given)",
                                      best, tentative, unaugmented, as_given));
        return;
    }
    // the unaugmented after curves' notes describe curves no longer shown
    D.notes.erase(D.notes.begin() + static_cast<std::ptrdiff_t>(unaugmented_notes), D.notes.begin() + static_cast<std::ptrdiff_t>(kept_notes));
    D.tentative_correction = best;
    std::string others;
    for (std::size_t k = 1; k < D.indistinguishable.size(); ++k) others += (k > 1 ? ", " : "") + D.indistinguishable[k];
    const std::size_t wi = std::find(names.begin(), names.end(), best) - names.begin();
    if (!D.corrected_parameters.empty()) {
        D.corrected_parameters += fmt::format("# diagnose: a tentative correction with {}, which the recordings do not tell apart from {} "
                                              "(not a verdict)\n",
                                              best, others);
        for (const auto& p : D.candidates[wi].parameters)
            D.corrected_parameters += fmt::format("# diagnose.tentative.{} = {:.6g}  # {}95 % CI {} ({})\n", p.name, p.value,
                                                  p.unit.empty() || p.unit == "-" ? "" : p.unit + ", ", interval_text(p.ci_low, p.ci_high), p.interval);
    }
    D.notes.push_back(fmt::format("the after curves and the corrected parameters are a tentative correction with {}, the best of the candidates "
                                  "not told apart (NRMSE {:.4f} in full, against {:.4f} for the unaugmented refit); {} fits as well within "
                                  "the margin, and the recordings do not say which it is",
                                  best, tentative, unaugmented, others));
}

}  // namespace

bool interval_at_range_end(double low, double high, double range_low, double range_high) {
    const double span = std::isfinite(range_high - range_low) ? range_high - range_low : 1.0;
    return low <= range_low + 1e-6 * span || high >= range_high - 1e-6 * span;
}

std::string parameter_at_range_end(const std::vector<FittedParameter>& ps) {
    for (std::size_t k = 1; k < ps.size(); ++k)
        if (fitted_at_range_end(ps[k], RangeEnd::bottom) || fitted_at_range_end(ps[k], RangeEnd::top)) return ps[k].name;
    return {};
}

bool interval_determines(double value, double low, double high, double fraction, double range_low, double range_high) {
    return value > 0 && low >= value / (1 + fraction) && high <= value / (1 - fraction) &&
           !interval_at_range_end(low, high, range_low, range_high);
}

std::string interval_text(double low, double high, int digits) {
    if (!std::isfinite(low) || !std::isfinite(high)) return "[none: the chi-square is not curved upward there]";
    return fmt::format("[{:.{}g}, {:.{}g}]", low, digits, high, digits);
}

bool magnitude_determined(const FittedParameter& m, const std::string& other_on_bound, double fraction) {
    return m.contradicted.empty() && other_on_bound.empty() && interval_determines(m.value, m.ci_low, m.ci_high, fraction, m.range_low, m.range_high);
}

bool magnitude_determined(const std::vector<FittedParameter>& ps, double fraction) {
    return !ps.empty() && magnitude_determined(ps.front(), parameter_at_range_end(ps), fraction);
}

std::string determination(const std::vector<FittedParameter>& ps, double fraction) {
    if (ps.empty()) return {};
    const FittedParameter& m = ps.front();
    if (!m.contradicted.empty()) return m.contradicted + ", so the recordings do not determine it";
    if (interval_at_range_end(m.ci_low, m.ci_high, m.range_low, m.range_high))
        return "it reaches an end of the parameter's range, so the recordings do not determine it";
    if (const std::string bound = parameter_at_range_end(ps); !bound.empty())
        return fmt::format("{} sits at an end of its range, which holds the fit, so the recordings do not determine it", bound);
    return fmt::format("the recordings {} it to {:.0f} %", magnitude_determined(ps, fraction) ? "determine" : "do not determine", 100 * fraction);
}

Diagnosis diagnose(const Options& o, const Inputs& in) {
    o.validate();
    const auto t_start = std::chrono::steady_clock::now();
    if (in.recordings.empty()) throw RecordingError("diagnose: no recording");
    if (!in.simulator.run) throw RecordingError("diagnose: no simulator");
    Diagnoser run(o, in);
    run.say("simulating the model as given");
    run.compare_as_given();
    run.say("refitting the calibrated parameters (the unaugmented model)");
    run.refit_unaugmented();
    run.fit_candidates();
    std::string winner = run.decide();
    if (!winner.empty() && o.specimen_nulls) winner = run.check_specimen_nulls(winner);
    const bool in_full = o.rerun && (in.simulator.fine_structure || o.refit_in_full);
    if (!winner.empty() && in_full) {
        run.say(fmt::format("{} leads: simulating it in full", winner));
        winner = in.simulator.fine_structure ? run.confirm_by_full_simulation(winner) : run.confirm_by_refit_in_full(winner);
    }
    run.mark_verdict_notes();
    if (!winner.empty() && o.profile_interval) {
        run.say(fmt::format("{}: its magnitude's interval, profiled on simulations", winner));
        run.profile_winner(winner);
    }
    run.say("the after curves");
    run.after_curves(winner);
    if (!winner.empty() && o.rerun && run.worse_in_full_than_given(winner)) run.after_curves({});
    if (winner.empty()) run.tentative_correction();
    Diagnosis D = run.take();
    D.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return D;
}

}  // namespace diagnose
