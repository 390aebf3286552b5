// The model of the recordings as the diagnosis compares them, and its weighted least-squares fit:
// the simulated curve moved by similarity (force and displacement scales), onset and baseline
// corrections, the further calibrated parameters' linear terms, a candidate's physics (on the curve,
// or an engine candidate's surrogate over its grid of simulations). Internal to diagnose.
#pragma once

#include "diagnose/diagnose.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace diagnose::detail {

/// A fitted parameter's name, unit, bounds and start.
struct Spec {
    std::string name, unit;
    double low, high, start;
};

/// One recording prepared for fitting.
struct Data {
    const AlignedRecording* a = nullptr;
    std::vector<double> grid, y;  // compared samples
    std::size_t contact_from = 0; // the first of them at the recording's onset (those before: pre-contact)
    CurveXY sim;                  // simulated at the recording's speed
    double v_mm_s = 0;
    double w = 1;                 // efficiency / sigma^2
    double eff = 1;
    std::vector<std::vector<double>> dF;  // per sensitivity: F(parameter x 1.1) - F on sim.x_mm
    double level_N = 0, x_at_level = 0;   // the recording crosses level_N (30 % of its peak) on its rise at x_at_level
    // the baseline correction's prior: what the baseline samples the fits do not compare say of it
    // (their median less the baseline removed, and its standard error; infinite where the fits
    // compare every baseline sample themselves, which then hold it alone)
    double baseline_prior_N = 0, baseline_se_N = 1;
    std::vector<double> vm;               // N^2 per compared sample: the model's specimen-to-specimen variance (empty: none)
    // the calibrated parameters sim was simulated at, relative to those given: the scales (a, b) and
    // the further parameters' relative changes (empty: none); the fit's are relative to them
    double centre_a = 1, centre_b = 1;
    std::vector<double> centre_relative;
};

/// Where a curve first reaches `level` (linear between samples); the last x when it never does.
double first_crossing(const std::vector<double>& x, const std::vector<double>& f, double level);

/// Relative step of the sensitivity runs: the curve's change for +10 % of a calibrated parameter.
inline constexpr double kSensitivityStep = 0.1;

/// An engine candidate's surrogate over its parameter: the simulated curve (a = b = 1) at each grid
/// value, held as its peak (displacement, force) and its shape F/F_peak over xi = x/x_peak. Between
/// grid values the peak moves linearly and the shapes blend on the xi axis, so a peak that slides
/// with the parameter slides in the surrogate too (blending raw curves would show two half peaks).
struct EngineGrid {
    struct Shape {
        double x_peak = 1, f_peak = 0;
        std::vector<double> f;  // F/F_peak at xi = j * dxi
    };
    static constexpr double dxi = 0.002;
    std::vector<double> values;                 // ascending, values[0] = the parameter's low end
    std::vector<std::vector<Shape>> shapes;     // [recording][grid value]
    static Shape shape_of(const CurveXY& c, double xi_max) {
        Shape s;
        const std::size_t ip = std::max_element(c.force_N.begin(), c.force_N.end()) - c.force_N.begin();
        s.x_peak = std::max(1e-6, c.x_mm[ip]);
        s.f_peak = std::max(1e-12, c.force_N[ip]);
        const std::size_t n = static_cast<std::size_t>(xi_max / dxi) + 2;
        std::vector<double> q(n);
        for (std::size_t j = 0; j < n; ++j) q[j] = j * dxi * s.x_peak;
        s.f = interpolate(c.x_mm, c.force_N, q);
        for (auto& v : s.f) v /= s.f_peak;
        return s;
    }
    /// The surrogate's force at x (mm) for parameter value p, recording r.
    void force(std::size_t r, double p, const std::vector<double>& x, std::vector<double>& out) const {
        std::size_t k = std::upper_bound(values.begin(), values.end(), p) - values.begin();
        k = std::clamp<std::size_t>(k, 1, values.size() - 1);
        const double t = std::clamp((p - values[k - 1]) / (values[k] - values[k - 1]), 0.0, 1.0);
        const Shape &a = shapes[r][k - 1], &b = shapes[r][k];
        const double xp = (1 - t) * a.x_peak + t * b.x_peak, fp = (1 - t) * a.f_peak + t * b.f_peak;
        const std::size_t n = std::min(a.f.size(), b.f.size());
        out.resize(x.size());
        for (std::size_t i = 0; i < x.size(); ++i) {
            const double u = std::max(0.0, x[i] / xp / dxi);
            const std::size_t j = std::min(static_cast<std::size_t>(u), n - 2);
            const double w = std::min(1.0, u - j);
            const double fa = a.f[j] + w * (a.f[j + 1] - a.f[j]), fb = b.f[j] + w * (b.f[j + 1] - b.f[j]);
            out[i] = fp * ((1 - t) * fa + t * fb);
        }
    }
};

/// The model: base scales, an onset shift per recording, then a candidate (or none).
struct Model {
    const Candidate* cand = nullptr;
    const EngineGrid* grid = nullptr;  // engine candidates
    std::size_t R = 0;
    const std::vector<std::string>* sensitivities = nullptr;  // further calibrated parameters, linearised
    double base_range = 1.0;  // N, the baseline correction's range
    double peak_N = 0;        // the smallest recorded peak (N), for bounds tied to the curve's scale
    double calibrated_sd = 0; // the calibrated parameters' prior SD on the log scale (0: no prior; Options::calibrated_sd)
    // the relative changes the data's centre was simulated at (empty: none); the fit's are offsets from
    // them, bounded so that centre + offset stays within the range of +-30 %
    std::vector<double> sens_centre;
    std::size_t S() const { return sensitivities ? sensitivities->size() : 0; }
    std::size_t sens0() const { return 2 + 2 * R; }  // the first relative change
    std::size_t off() const { return 2 + 2 * R + S(); }  // the candidate's first parameter
    std::vector<Spec> specs() const {
        std::vector<Spec> s = {{"scale_force", "-", 0.6, 1.6, 1.0}, {"scale_displacement", "-", 0.6, 1.6, 1.0}};
        for (std::size_t r = 0; r < R; ++r) s.push_back({fmt::format("onset_shift_{}_mm", r), "mm", -0.2, 0.2, 0.0});
        // the baseline is the median of the pre-contact samples, uncertain by about sigma / sqrt(n): a correction per recording
        for (std::size_t r = 0; r < R; ++r) s.push_back({fmt::format("baseline_shift_{}_N", r), "N", -base_range, base_range, 0.0});
        for (std::size_t j = 0; j < S(); ++j) {
            const double c = j < sens_centre.size() ? sens_centre[j] : 0.0;
            s.push_back({"relative_change:" + (*sensitivities)[j], "-", -0.3 - c, 0.3 - c, 0.0});
        }
        if (cand)
            for (std::size_t j = 0; j < cand->parameters.size(); ++j) {
                const ParameterSpec& p = cand->parameters[j];
                double low = p.low, high = upper_bound(p, peak_N);
                // an engine candidate's surrogate holds between its grid's ends
                if (grid && j == 0 && !grid->values.empty()) low = std::max(low, grid->values.front()), high = std::min(high, grid->values.back());
                s.push_back({p.name, p.unit, low, high, std::clamp(p.default_value, low, high)});
            }
        return s;
    }
    std::vector<double> predict(const Data& d, std::size_t r, const std::vector<double>& th) const {
        CurveXY c;
        const std::size_t n = d.sim.x_mm.size();
        c.x_mm.resize(n);
        c.force_N.resize(n);
        // engine candidate: its surrogate between the two bracketing simulations
        std::vector<double> fe;
        if (grid) grid->force(r, th[off()], d.sim.x_mm, fe);
        const std::vector<double>& f0 = grid ? fe : d.sim.force_N;
        for (std::size_t i = 0; i < n; ++i) {
            double f = f0[i];
            for (std::size_t j = 0; j < S(); ++j) f += th[sens0() + j] / kSensitivityStep * d.dF[j][i];
            c.x_mm[i] = d.sim.x_mm[i] * th[1];
            c.force_N[i] = f * th[0];
        }
        if (cand && cand->apply) cand->apply(c, th.data() + off(), d.v_mm_s);
        // the model and the recording put on one another where they cross 30 % of the recorded peak on
        // the rise (contact onsets are ill-defined under a toe), plus the fitted onset correction
        const double anchor = first_crossing(c.x_mm, c.force_N, d.level_N) - d.x_at_level;
        std::vector<double> q(d.grid.size());
        for (std::size_t i = 0; i < q.size(); ++i) q[i] = d.grid[i] + anchor + th[2 + r];
        std::vector<double> out = interpolate(c.x_mm, c.force_N, q);
        for (auto& v : out) v += th[2 + R + r];
        return out;
    }
};

double wchi2(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, const std::vector<double>& th);

/// The calibrated parameters' Gaussian prior as chi-square: (ln a)^2 + (ln b)^2 + sum (ln(1 + d_j))^2
/// over calibrated_sd^2, at the fit's parameters (its scales and relative changes times the data's
/// centre). 0 where m.calibrated_sd is 0.
double prior_chi2(const Model& m, const Data& d, const std::vector<double>& th);

struct Fit {
    std::vector<double> th;
    double chi2 = 1e300;
};

/// Minimises the weighted chi-square over the free parameters (the others held at `th0`).
Fit minimise(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, std::vector<double> th0,
             const std::vector<bool>& free, const std::vector<std::vector<double>>& starts, int max_eval, int max_polish_rounds = 8);

std::vector<std::vector<double>> make_starts(const Model& m, const std::vector<double>& anchor, int n, std::uint64_t seed);

/// Starts for a refit at a new centre (a, b) (the scales now relative to it): the previous optimum
/// (scales 1), and the calibrated parameters as given (scales 1/a, 1/b).
std::vector<std::vector<double>> recentred_starts(std::vector<double> th, double a, double b);

std::vector<double> default_theta(const Model& m);

/// Starts that put the model's peaks on the recorded ones (the fit is not convex in the
/// displacement scale and the onsets: a brittle cut's drop only overlaps its recorded drop when the
/// peaks are near): from the model at th with unit scales and no corrections, (a) a and b from the
/// mean peak force and displacement ratios, (b) a from the force ratio and b = 1.
std::vector<std::vector<double>> peak_starts(const Model& m, const std::vector<Data>& ds, const std::vector<double>& th);

/// 95 % intervals from the curvature of chi-square / 2 at the optimum.
std::vector<FittedParameter> intervals(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, const std::vector<double>& th);

/// RMS of y - p over the samples from `from` on (a recording's from its onset: the pre-contact
/// samples the fits also compare would only dilute it), over the peak.
double nrmse(const std::vector<double>& y, const std::vector<double>& p, double peak, std::size_t from = 0);

/// A simulated curve as the diagnosis compares it: from its first sample, forces >= 0. Its fine
/// structure (the force drops of single bond breaks) is kept: with the calibrated parameters and the
/// packing the recording's own, it is reproduced; averaging it out would round the peak.
CurveXY to_xy(const dem::Curve& c);

}  // namespace diagnose::detail
