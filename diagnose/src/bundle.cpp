// The fibre-bundle stand-in and the concealed-effect benchmark: see diagnose/bundle.hpp.
#include "diagnose/bundle.hpp"

#include "curve_integral.hpp"
#include "side_by_side.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>

namespace diagnose {

dem::Curve bundle_curve(const BundleParams& p, double speed_mm_min) {
    const double v = speed_mm_min / 60.0;
    const int N = p.bonds;
    std::vector<double> xb(N);
    const double m = p.strength_cv > 1e-6 ? weibull_modulus_for_cv(p.strength_cv) : 0;
    double mean = 0;
    for (int i = 0; i < N; ++i) {
        const double q = (i + 0.5) / N;
        double w = m > 0 ? std::pow(-std::log(1 - q), 1 / m) : 1.0;
        xb[i] = w;
        mean += w / N;
    }
    // the log-linear rate law of dem_core, with the bundle's uniform rate proportional to the speed
    const double gain = 1 + p.rate_sensitivity * std::log10(std::max(speed_mm_min, p.reference_speed_mm_min) / p.reference_speed_mm_min);
    for (int i = 0; i < N; ++i) {
        xb[i] *= p.break_mm * gain / mean;
        if (p.node_fraction > 0 && i % 1000 < p.node_fraction * 1000) xb[i] *= 2.2;
    }
    const double k = p.stiffness_N_mm / N;
    CurveXY c;
    const double du = 0.005;
    for (double u = 0; u <= p.travel_mm * 1.5; u += du) {
        double f = 0;
        for (int i = 0; i < N; ++i) {
            // bond i engages at o_i, evenly spread over the engagement travel, in an order unrelated
            // to its strength (a fixed permutation: 7919 is prime to the bond count)
            const double e = u - p.engagement_mm * ((static_cast<long>(i) * 7919 % N) + 0.5) / N;
            if (e <= 0) continue;
            if (e < xb[i]) f += k * e;
            else if (p.softening_ratio > 0 && e < xb[i] * (1 + p.softening_ratio))
                f += k * xb[i] * (1 - (e - xb[i]) / (p.softening_ratio * xb[i]));  // linear softening, as dem_core
        }
        c.x_mm.push_back(u);
        c.force_N.push_back(f);
    }
    // blade contact (Hertz) in series, then the measurement chain
    const double kh = p.contact_N_mm15;
    series_element(c, [kh](double f) { return std::pow(std::max(0.0, f) / kh, 2.0 / 3.0); });
    if (p.friction > 0) {
        double run = 0;
        for (auto& f : c.force_N) {
            run = std::max(run, f);
            f += p.friction * run;
        }
    }
    const double C = p.compliance_mm_per_N, s = p.toe_mm, ft = p.toe_force_N;
    if (C > 0 || s > 0) series_element(c, [=](double f) { return C * std::max(0.0, f) + s * (1 - std::exp(-std::max(0.0, f) / ft)); });
    dem::Curve out;
    double peak_x = 0, peak = 0;
    for (std::size_t i = 0; i < c.x_mm.size(); ++i)
        if (c.force_N[i] > peak) peak = c.force_N[i], peak_x = c.x_mm[i];
    // Each output sample is the mean of the curve over its 0.01 mm cell, as a load cell's filter
    // averages before the sample is taken. Point samples alias the bundle's 1500 bond breaks (one
    // every 0.001 mm or so) onto the output grid, so a 0.05 % change of a scale moved the curve by
    // 0.046 N RMS of roughness; the cell means halve it (docs/DIAGNOSE.md, the refit-in-full check).
    const double cell_mm = 0.01;
    std::vector<double> grid;
    for (double x = 0; x <= p.travel_mm + 1e-9; x += cell_mm) grid.push_back(x);
    const detail::PiecewiseLinearIntegral area(c.x_mm, c.force_N);
    std::vector<double> f(grid.size());
    for (std::size_t k = 0; k < grid.size(); ++k) {
        const double lo = std::max(0.0, grid[k] - cell_mm / 2), hi = grid[k] + cell_mm / 2;
        f[k] = (area.to(hi) - area.to(lo)) / (hi - lo);
    }
    for (std::size_t i = 0; i < grid.size(); ++i) {
        double fi = f[i] + p.drift_N_per_mm * grid[i];
        if (p.stick_slip_N > 0 && grid[i] > peak_x) fi += p.stick_slip_N * std::sin(2 * M_PI * (grid[i] - peak_x) / 0.6);
        out.add(grid[i] / v, grid[i], fi);
    }
    return out;
}

Simulator bundle_simulator(const BundleParams& nominal) {
    Simulator s;
    s.name = "fibre-bundle stand-in";
    auto with = [nominal](double a, double b, const Physics& physics) {
        // a and b act on the bond parameters only, as the DEM simulator's do (strengths x a, stiffnesses
        // x a/b): the geometry (the engagement travel) and the blade contact stay, so the curve is not
        // a similarity transform of the nominal one
        BundleParams p = nominal;
        p.break_mm *= b;
        p.stiffness_N_mm *= a / b;
        for (const auto& [name, value] : physics) {
            if (name == "strength_weibull_modulus") p.strength_cv = value > 0 ? weibull_cv(value) : 0.0;
            else if (name == "softening_ratio") p.softening_ratio = value;
            else if (name == "rate_sensitivity") p.rate_sensitivity = value;
            else if (name == "reference_speed_mm_min") p.reference_speed_mm_min = value;
            else if (name == "contact_stiffness") p.contact_N_mm15 *= 1 + value;
            else if (name == "strength_scale") p.break_mm *= value;
            else throw std::invalid_argument("fibre-bundle stand-in: unknown physics '" + name + "'");
        }
        return p;
    };
    s.run = [with](double speed, double a, double b, const Physics& physics) { return bundle_curve(with(a, b, physics), speed); };
    s.sensitivities = {"contact_stiffness"};  // the blade contact: not a bond parameter, so not in a or b
    s.corrected_parameters = [with](double a, double b, const Physics& physics) {
        const BundleParams p = with(a, b, physics);
        std::string t = fmt::format("# corrected stand-in parameters (scales a = {:.5g}, b = {:.5g})\nstiffness_N_mm = {:.6g}\nbreak_mm = {:.6g}\n", a, b,
                                    p.stiffness_N_mm, p.break_mm);
        t += fmt::format("contact_N_mm15 = {:.6g}\n", p.contact_N_mm15);
        for (const auto& [name, value] : physics)
            if (name != "contact_stiffness") t += fmt::format("{} = {:.6g}\n", name, value);
        return t;
    };
    return s;
}

std::string synthetic_recording_csv(const dem::Curve& c, double speed, double noise_percent, double hz, double baseline, double pre_mm,
                                    std::uint64_t seed, const std::string& how) {
    if (c.size() < 2) throw RecordingError("synthetic recording: the curve has fewer than two points");
    if (!(speed > 0) || !(hz > 0) || !(noise_percent >= 0) || !(pre_mm >= 0))
        throw RecordingError("synthetic recording: speed and sampling rate must be > 0, noise and pre-contact travel >= 0");
    const double v = speed / 60.0;
    const double peak = c.peak_force_N();
    std::mt19937_64 g(seed);
    std::normal_distribution<double> e(0.0, noise_percent / 100.0 * peak);
    std::string s = "# SYNTHETIC recording made by demcal (not a laboratory test)\n";
    s += "# how it was made: " + how + "\n";
    s += fmt::format("# speed: {} mm/min\n", speed);
    s += "Time,Extension,Load\n(sec),(mm),(N)\n";
    const double x0 = c.displacement_mm.front();
    const double t_end = (pre_mm + c.displacement_mm.back() - x0) / v;
    const std::size_t n = static_cast<std::size_t>(t_end * hz);
    for (std::size_t k = 0; k <= n; ++k) {
        const double t = k / hz;
        const double x = t * v;
        const double xs = x - pre_mm;
        double f = 0;
        if (xs > 0) f = interpolate(c.displacement_mm, c.force_N, {xs + x0})[0];
        s += fmt::format("{:.5f},{:.5f},{:.5f}\n", t, x, f + baseline + e(g));
    }
    return s;
}

std::string synthetic_recording_csv(const BundleParams& truth, double speed, double noise_percent, double hz, double baseline, double pre_mm,
                                    std::uint64_t seed, const std::string& how) {
    return synthetic_recording_csv(bundle_curve(truth, speed), speed, noise_percent, hz, baseline, pre_mm, seed, how);
}

namespace {
struct Truth {
    std::string name;
    double magnitude = 0;
};
}  // namespace

BenchResult run_bench(const BenchOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    BenchResult res;
    std::mt19937_64 g(o.seed);
    std::uniform_real_distribution<double> U(0, 1);
    auto uni = [&](double a, double b) { return a + (b - a) * U(g); };
    const BundleParams nominal;
    // the nominal curve's peak and its travel, to give magnitudes relative to the curve
    const dem::Curve nc = bundle_curve(nominal, 240);
    const double P = nc.peak_force_N(), xp = nc.displacement_at_peak_mm();
    std::vector<std::string> kinds;
    for (const auto& c : registry())
        if (o.only.empty() || o.only == c.name)
            for (int i = 0; i < o.per_candidate; ++i) kinds.push_back(c.name);
    for (int i = 0; i < o.null_cases; ++i) kinds.push_back("none");
    const char* ool[] = {"out:node", "out:drift", "out:stick_slip"};
    for (int i = 0; i < o.out_of_library; ++i) kinds.push_back(ool[i % 3]);
    // a selection that selects nothing is a mistake, not an empty benchmark
    if (!o.only.empty()) {
        try {
            candidate(o.only);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(fmt::format("--only: {}", e.what()));
        }
    }
    if (kinds.empty())
        throw std::invalid_argument(fmt::format("nothing to run: --per-candidate {}, --null {} and --out-of-library {} give no case",
                                                o.per_candidate, o.null_cases, o.out_of_library));
    if (o.only_case > static_cast<int>(kinds.size()))
        throw std::invalid_argument(fmt::format("--case {}: this benchmark has {} case(s) ({} per candidate{}, {} null, {} out of the library)",
                                                o.only_case, kinds.size(), o.per_candidate, o.only.empty() ? "" : " of " + o.only, o.null_cases,
                                                o.out_of_library));
    // Each case's recordings are drawn first, in order (one random sequence for the seed); the
    // diagnoses then run side by side, and their results are gathered in order again.
    struct Pending {
        int case_no;
        std::string kind;
        BundleParams t;
        double mag, noise, hz;
        int nrec;
        Inputs in;
        std::vector<double> noise_sd_N;  // the noise added to each recording
    };
    std::vector<Pending> pending;
    int case_no = 0;
    for (const auto& kind : kinds) {
        ++case_no;
        BundleParams t = nominal;
        // perturbed base parameters: +-10 % stiffness, strength, contact
        t.stiffness_N_mm *= uni(0.9, 1.1);
        t.break_mm *= uni(0.9, 1.1);
        t.contact_N_mm15 *= uni(0.9, 1.1);
        double mag = 0;
        if (kind == "machine_compliance") t.compliance_mm_per_N = mag = uni(0.15, 0.6) * xp / P;
        else if (kind == "seating_offset") t.toe_mm = mag = uni(0.1, 0.4) * xp, t.toe_force_N = uni(0.05, 0.2) * P;
        else if (kind == "blade_friction") t.friction = mag = uni(0.05, 0.25);
        else if (kind == "rate_dependence") {
            // strength gain per decade above the slower test speed (60 mm/min), with the strength at the
            // nominal 240 mm/min kept: the calibration at 240 mm/min absorbed it
            t.rate_sensitivity = mag = uni(0.08, 0.3);
            t.reference_speed_mm_min = 60.0;
            t.break_mm /= 1 + t.rate_sensitivity * std::log10(240.0 / 60.0);
        } else if (kind == "bond_softening") t.softening_ratio = mag = uni(0.3, 2.0);
        else if (kind == "strength_heterogeneity") t.strength_cv = mag = uni(0.2, 0.5);
        else if (kind == "out:node") t.node_fraction = uni(0.2, 0.4);
        else if (kind == "out:drift") t.drift_N_per_mm = uni(0.03, 0.08) * P / xp;
        else if (kind == "out:stick_slip") t.stick_slip_N = uni(0.04, 0.08) * P;
        const double noise = uni(1, 3), hz = std::exp(uni(std::log(20.0), std::log(500.0)));
        const int nrec = kind == "rate_dependence" ? 2 : (U(g) < 0.5 ? 2 : 1);
        if (o.only_case > 0 && case_no != o.only_case) {
            // the draws this case's recordings would take, so the cases after it are the full run's
            for (int r = 0; r < nrec; ++r) {
                if (kind != "rate_dependence" && nrec == 2) U(g);
                uni(-2, 2), uni(0.2, 0.6);
            }
            continue;
        }
        Inputs in;
        in.simulator = bundle_simulator(nominal);
        in.nominal_speed_mm_min = 240.0;  // the speed the nominal parameters stand for
        std::vector<double> noise_sd_N;   // the noise added to each recording
        for (int r = 0; r < nrec; ++r) {
            const double speed = (kind == "rate_dependence" || (nrec == 2 && U(g) < 0.5)) ? (r == 0 ? 240.0 : 60.0) : 240.0;
            const std::string csv = synthetic_recording_csv(t, speed, noise, hz, uni(-2, 2), uni(0.2, 0.6), o.seed * 1000 + case_no * 10 + r,
                                                            "benchmark case " + kind);
            in.recordings.push_back(parse_recording(csv, fmt::format("bench{}_{}", case_no, r)));
            noise_sd_N.push_back(noise / 100.0 * bundle_curve(t, speed).peak_force_N());
        }
        pending.push_back({case_no, kind, t, mag, noise, hz, nrec, std::move(in), std::move(noise_sd_N)});
    }
    Options opt;
    opt.starts = o.quick ? 2 : 4;
    opt.max_evaluations = o.quick ? 600 : 1500;
    opt.profile_interval = !o.curvature_intervals;
    opt.refit_noise = !o.recording_noise;
    opt.refit_in_full = !o.no_refit_in_full;
    opt.tentative_correction = !o.no_tentative_correction;
    opt.calibrated_sd = o.calibrated_sd;
    opt.recentre_rounds = o.recentre_rounds;
    opt.align.pre_contact_span = o.pre_contact_span;
    opt.profile_scan_values = o.profile_scan_values;
    opt.magnitude_mean = o.magnitude_mean;
    opt.jobs = 1;  // the cases side by side (BenchOptions::jobs), each one simulation at a time
    std::vector<Diagnosis> diagnoses(pending.size());
    detail::side_by_side(pending.size(), o.jobs, [&](std::size_t i) { diagnoses[i] = diagnose(opt, pending[i].in); });
    for (std::size_t i = 0; i < pending.size(); ++i) {
        const Pending& pc = pending[i];
        const int case_no = pc.case_no;
        const std::string& kind = pc.kind;
        const BundleParams& t = pc.t;
        const double mag = pc.mag, noise = pc.noise, hz = pc.hz;
        const int nrec = pc.nrec;
        const std::vector<double>& noise_sd_N = pc.noise_sd_N;
        const Diagnosis& d = diagnoses[i];
        if (!o.out_dir.empty()) d.write(std::filesystem::path(o.out_dir) / fmt::format("case{}", case_no));
        if (o.verbose) {
            fmt::print(stderr, "case {} {}: {} — {}\n", case_no, kind, d.verdict, d.evidence);
            for (const auto& n : d.notes) fmt::print(stderr, "    note: {}\n", n);
            fmt::print(stderr, "    truth: magnitude {:.4g}, stiffness {:.4g} N/mm, break {:.4g} mm, contact {:.4g} N/mm^1.5, toe force {:.3g} N; "
                               "{} recording(s), {:.2f} % noise, {:.0f} Hz\n",
                       mag, t.stiffness_N_mm, t.break_mm, t.contact_N_mm15, t.toe_force_N, nrec, noise, hz);
            for (const auto& c : d.candidates)
                fmt::print(stderr, "    {:<24} dBIC {:>9.1f} windows {} expl {:.3f} area {:.3f} cv {:.1f}/{:.1f} p0 {}\n", c.name, c.delta_bic, c.remaining_windows, c.explained_fraction, c.remaining_area, c.cv_error,
                           c.cv_error_base, c.parameters.empty() ? 0.0 : c.parameters[0].value);
            for (const auto& c : d.candidates) {
                std::string ps;
                for (const auto& p : c.parameters) ps += fmt::format(" {}={:.4g} {}", p.name, p.value, interval_text(p.ci_low, p.ci_high));
                fmt::print(stderr, "    {:<24}{}\n", c.name, ps);
            }
        }
        BenchCase bc;
        bc.truth = kind;
        bc.verdict = d.verdict;
        bc.indistinguishable = d.indistinguishable;
        bc.tentative_correction = d.tentative_correction;
        bc.magnitude_true = mag;
        for (const auto& c : d.candidates)
            if (c.name == kind && !c.parameters.empty()) {
                bc.magnitude_found = c.parameters[0].value;
                bc.magnitude_ci_low = c.parameters[0].ci_low;
                bc.magnitude_ci_high = c.parameters[0].ci_high;
                bc.magnitude_range_low = c.parameters[0].range_low;
                bc.magnitude_range_high = c.parameters[0].range_high;
                bc.parameter_at_range_end = parameter_at_range_end(c.parameters);
                bc.profile_contradicted = !c.parameters[0].contradicted.empty();
            }
        for (const auto& rr : d.recordings) {
            bc.nrmse_before += rr.nrmse_before / d.recordings.size();
            bc.nrmse_after += (rr.nrmse_rerun >= 0 ? rr.nrmse_rerun : rr.nrmse_after) / d.recordings.size();
        }
        bc.noise_percent = noise;
        bc.sampling_hz = hz;
        for (std::size_t r = 0; r < d.recordings.size(); ++r)
            bc.noise_sd_ratio += d.recordings[r].aligned.noise.sigma_N / noise_sd_N[r] / d.recordings.size();
        bc.recordings = nrec;
        res.cases.push_back(bc);
    }
    res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

std::string BenchResult::report() const {
    std::vector<std::string> truths, verdicts = {"none", "unexplained"};
    for (const auto& c : registry()) verdicts.insert(verdicts.end() - 2, c.name);
    std::map<std::string, std::map<std::string, int>> m;
    for (const auto& c : cases) {
        if (std::find(truths.begin(), truths.end(), c.truth) == truths.end()) truths.push_back(c.truth);
        m[c.truth][c.verdict]++;
    }
    // the columns as numbers, the verdicts they stand for listed above them: the names are too
    // long for a column each, and cut to 8 letters they ran together
    std::string s = "confusion matrix (rows: concealed truth; columns: the verdicts";
    for (std::size_t k = 0; k < verdicts.size(); ++k) s += fmt::format("{} {} {}", k == 0 ? "" : ",", k + 1, verdicts[k]);
    s += ")\n";
    s += fmt::format("{:<24}", "truth \\ verdict");
    for (std::size_t k = 0; k < verdicts.size(); ++k) s += fmt::format("{:>6}", k + 1);
    s += "\n";
    for (const auto& t : truths) {
        s += fmt::format("{:<24}", t);
        for (const auto& v : verdicts) s += fmt::format("{:>6}", m[t][v]);
        s += "\n";
    }
    int conc = 0, right = 0, wrong = 0, null = 0, null_ok = 0, null_named = 0, out = 0, out_ok = 0, halved = 0, mags = 0, mag_ok = 0, in_ci = 0;
    int halved_tentative = 0;  // halved by a tentative correction (the candidates not told apart)
    int determined = 0, determined_ok = 0;  // magnitudes whose 95 % interval pins them to 20 %
    int contradicted = 0;                    // profiles the full simulation contradicts
    int apart = 0, apart_truth = 0, apart_other = 0;  // not named for want of a margin (concealed; the truth among them; null or out-of-library)
    s += "\ncase  truth                   verdict                 noise%   Hz  rec  NRMSE before  after   magnitude true  found  error%  interval\n";
    int i = 0;
    for (const auto& c : cases) {
        const bool is_out = c.truth.rfind("out:", 0) == 0;
        double err = 0;
        std::string determination;  // of a right name's magnitude: determined to 20 %, its interval wider, or its profile contradicted
        if (c.truth != "none" && !is_out) {
            ++conc;
            right += c.verdict == c.truth;
            halved += c.nrmse_after <= 0.5 * c.nrmse_before;
            halved_tentative += c.nrmse_after <= 0.5 * c.nrmse_before && !c.tentative_correction.empty();
            err = 100 * (c.magnitude_found - c.magnitude_true) / c.magnitude_true;
            wrong += c.verdict != c.truth && c.verdict != "none" && c.verdict != "unexplained";
            if (!c.indistinguishable.empty()) {
                ++apart;
                apart_truth += std::find(c.indistinguishable.begin(), c.indistinguishable.end(), c.truth) != c.indistinguishable.end();
            }
            if (c.verdict == c.truth) {
                ++mags;
                mag_ok += std::abs(err) <= 20;
                in_ci += c.magnitude_true >= c.magnitude_ci_low && c.magnitude_true <= c.magnitude_ci_high;
                // where its interval lies within [found / 1.2, found / 0.8], short of the range's
                // ends, no other parameter of the fit sits on its bound and the full simulation does
                // not contradict the profile, the recordings determine the magnitude to 20 %: the
                // estimate is within 20 % of any truth inside it (magnitude_determined, diagnose.hpp)
                contradicted += c.profile_contradicted;
                FittedParameter magnitude;
                magnitude.value = c.magnitude_found, magnitude.ci_low = c.magnitude_ci_low, magnitude.ci_high = c.magnitude_ci_high;
                magnitude.range_low = c.magnitude_range_low, magnitude.range_high = c.magnitude_range_high;
                if (c.profile_contradicted) magnitude.contradicted = "contradicted";
                determination = c.profile_contradicted ? "contradicted"
                                : !c.parameter_at_range_end.empty() || interval_at_range_end(c.magnitude_ci_low, c.magnitude_ci_high, c.magnitude_range_low,
                                                                                           c.magnitude_range_high)
                                    ? "at a range end"
                                    : "wider";
                if (magnitude_determined(magnitude, c.parameter_at_range_end)) {
                    determination = "determined";
                    ++determined;
                    determined_ok += std::abs(err) <= 20;
                }
            }
        } else if (c.truth == "none") {
            apart_other += !c.indistinguishable.empty();
            ++null;
            null_ok += c.verdict == "none";
            null_named += c.verdict != "none" && c.verdict != "unexplained";
        } else {
            apart_other += !c.indistinguishable.empty();
            ++out;
            out_ok += c.verdict == "unexplained" || c.verdict == "none";
        }
        s += fmt::format("{:>4}  {:<23} {:<23} {:>5.2f} {:>5.0f} {:>3}  {:>10.4f}  {:>7.4f}  {:>12.4g}  {:>7.4g}  {:>6.1f}{}\n", ++i, c.truth, c.verdict,
                         c.noise_percent, c.sampling_hz, c.recordings, c.nrmse_before, c.nrmse_after, c.magnitude_true, c.magnitude_found, err,
                         determination.empty() ? "" : "  " + determination);
    }
    s += fmt::format("\nright name on concealed cases: {}/{} (target >= 90 %)\n", right, conc);
    s += fmt::format("wrong name on concealed cases: {}/{} (a wrong name is worse than none)\n", wrong, conc);
    s += fmt::format("not named for want of a margin, the candidates not told apart (concealed cases): {}, the truth among them in {}; "
                     "null and out-of-library cases with such candidates: {}\n",
                     apart, apart_truth, apart_other);
    s += fmt::format("verdict none on null cases: {}/{}, a candidate named on {} (target: no name)\n", null_ok, null, null_named);
    s += fmt::format("no wrong name on out-of-library cases (unexplained or none): {}/{} (target all)\n", out_ok, out);
    s += fmt::format("NRMSE at least halved on concealed cases: {}/{} ({} of them by a tentative correction, where the candidates were "
                     "not told apart)\n",
                     halved, conc, halved_tentative);
    s += fmt::format("magnitude within 20 % (where named right): {}/{}\n", mag_ok, mags);
    s += fmt::format("  of them, where the 95 % interval lies within -17 %/+25 % of the estimate, short of the range's ends, with no other parameter on its bound, "
                     "the profile not contradicted by the full simulation (the recordings determine it to 20 %): {}/{}; "
                     "where it is wider or contradicted: {}/{} ({} contradicted)\n",
                     determined_ok, determined, mag_ok - determined_ok, mags - determined, contradicted);
    s += fmt::format("true magnitude inside the fit's 95 % interval (where named right): {}/{}\n", in_ci, mags);
    {
        // the noise SD the diagnosis used against the one added, by sampling rate: an SD too high
        // shrinks every χ² by its square (docs/DIAGNOSE.md, Noise)
        const double edges[] = {20, 30, 50, 80, 200, 501};
        s += "noise SD estimated / added, by sampling rate:";
        for (int b = 0; b + 1 < 6; ++b) {
            double sum = 0, ss = 0;
            int n = 0;
            for (const auto& c : cases)
                if (c.sampling_hz >= edges[b] && c.sampling_hz < edges[b + 1] && c.noise_sd_ratio > 0) sum += c.noise_sd_ratio, ss += c.noise_sd_ratio * c.noise_sd_ratio, ++n;
            if (n == 0) continue;
            const double mean = sum / n, sd = n > 1 ? std::sqrt(std::max(0.0, (ss - n * mean * mean) / (n - 1))) : 0.0;
            s += fmt::format(" {:.0f}–{:.0f} Hz {:.3f} ± {:.3f} ({} cases);", edges[b], edges[b + 1] - (b == 4 ? 1 : 0), mean, sd, n);
        }
        s += "\n";
    }
    s += fmt::format("wall time {:.1f} s\n", wall_s);
    return s;
}

}  // namespace diagnose
