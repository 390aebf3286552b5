// The diagnosis: simulate, align, locate, fit candidates, decide. See diagnose/diagnose.hpp.
#include "diagnose/diagnose.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

namespace diagnose {
namespace {

struct Spec {
    std::string name, unit;
    double low, high, start;
};

/// One recording prepared for fitting.
struct Data {
    const AlignedRecording* a = nullptr;
    std::vector<double> grid, y;  // compared samples
    CurveXY sim;                  // simulated at the recording's speed
    double v_mm_s = 0;
    double w = 1;                 // efficiency / sigma^2
    double eff = 1;
    std::vector<std::vector<double>> dF;  // per sensitivity: F(parameter x 1.1) - F on sim.x_mm
    double level_N = 0, x_at_level = 0;   // the recording crosses level_N (30 % of its peak) on its rise at x_at_level
    double baseline_se_N = 1;             // standard error of the recording's baseline (median of its pre-contact samples)
    std::vector<double> vm;               // N^2 per compared sample: the model's specimen-to-specimen variance (empty: none)
};

/// Where a curve first reaches `level` (linear between samples); the last x when it never does.
double first_crossing(const std::vector<double>& x, const std::vector<double>& f, double level) {
    for (std::size_t i = 1; i < f.size(); ++i)
        if (f[i] >= level) {
            const double t = f[i] > f[i - 1] ? (level - f[i - 1]) / (f[i] - f[i - 1]) : 1.0;
            return x[i - 1] + std::clamp(t, 0.0, 1.0) * (x[i] - x[i - 1]);
        }
    return x.empty() ? 0.0 : x.back();
}

/// The profile on simulated curves leaves moves of the scales up to this to the similarity (see there).
constexpr double kSimilarityTrusted = 0.05;

/// A profile value's refit is simulated again at its own scales at most this many times (see there).
constexpr int kProfileRecentreRounds = 3;

/// Relative step of the sensitivity runs: the curve's change for +10 % of a calibrated parameter.
constexpr double kSensitivityStep = 0.1;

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
    std::size_t S() const { return sensitivities ? sensitivities->size() : 0; }
    std::size_t sens0() const { return 2 + 2 * R; }  // the first relative change
    std::size_t off() const { return 2 + 2 * R + S(); }  // the candidate's first parameter
    std::vector<Spec> specs() const {
        std::vector<Spec> s = {{"scale_force", "-", 0.6, 1.6, 1.0}, {"scale_displacement", "-", 0.6, 1.6, 1.0}};
        for (std::size_t r = 0; r < R; ++r) s.push_back({fmt::format("onset_shift_{}_mm", r), "mm", -0.2, 0.2, 0.0});
        // the baseline is the median of the pre-contact samples, uncertain by about sigma / sqrt(n): a correction per recording
        for (std::size_t r = 0; r < R; ++r) s.push_back({fmt::format("baseline_shift_{}_N", r), "N", -base_range, base_range, 0.0});
        for (std::size_t j = 0; j < S(); ++j) s.push_back({"relative_change:" + (*sensitivities)[j], "-", -0.3, 0.3, 0.0});
        if (cand)
            for (std::size_t j = 0; j < cand->parameters.size(); ++j) {
                const ParameterSpec& p = cand->parameters[j];
                double low = p.low, high = p.high_per_peak > 0 && peak_N > 0 ? std::max(p.low, std::min(p.high, p.high_per_peak * peak_N)) : p.high;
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

double wchi2(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, const std::vector<double>& th) {
    double s = 0;
    for (std::size_t r : use) {
        const auto p = m.predict(ds[r], r, th);
        const Data& d = ds[r];
        if (d.vm.empty()) {
            double t = 0;
            for (std::size_t i = 0; i < p.size(); ++i) t += (d.y[i] - p[i]) * (d.y[i] - p[i]);
            s += t * d.w;
        } else {
            // each sample against the noise's variance (per effective sample) plus the specimen variance
            const double noise_var = 1.0 / d.w;
            for (std::size_t i = 0; i < p.size(); ++i) s += (d.y[i] - p[i]) * (d.y[i] - p[i]) / (noise_var + d.vm[i]);
        }
        // the baseline correction against what the pre-contact samples know of the baseline: their
        // median is uncertain by ~1.25 sigma / sqrt(n) (a Gaussian prior, so a correction the data do
        // not ask for costs chi-square, and a constant offset is not free to mimic friction)
        const double b = th[2 + m.R + r] / ds[r].baseline_se_N;
        s += b * b;
    }
    return s;
}

struct Fit {
    std::vector<double> th;
    double chi2 = 1e300;
};

/// Minimises the weighted chi-square over the free parameters (the others held at `th0`).
Fit minimise(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, std::vector<double> th0,
             const std::vector<bool>& free, const std::vector<std::vector<double>>& starts, int max_eval, int max_polish_rounds = 8) {
    const auto sp = m.specs();
    std::vector<std::size_t> idx;
    for (std::size_t j = 0; j < sp.size(); ++j)
        if (free[j]) idx.push_back(j);
    Fit best;
    best.th = th0;
    best.chi2 = wchi2(m, ds, use, th0);
    if (idx.empty()) return best;
    struct Ctx {
        const Model* m;
        const std::vector<Data>* ds;
        const std::vector<std::size_t>* use;
        std::vector<double> th;
        const std::vector<std::size_t>* idx;
        const std::vector<Spec>* sp;
    } ctx{&m, &ds, &use, th0, &idx, &sp};
    auto f = [](const std::vector<double>& u, std::vector<double>&, void* data) {
        auto* c = static_cast<Ctx*>(data);
        for (std::size_t k = 0; k < u.size(); ++k) {
            const Spec& s = (*c->sp)[(*c->idx)[k]];
            c->th[(*c->idx)[k]] = s.low + u[k] * (s.high - s.low);
        }
        return wchi2(*c->m, *c->ds, *c->use, c->th);
    };
    auto run_from = [&](const std::vector<double>& st, double step) {
        std::vector<double> u(idx.size());
        for (std::size_t k = 0; k < idx.size(); ++k) {
            const Spec& s = sp[idx[k]];
            u[k] = std::clamp((st[idx[k]] - s.low) / (s.high - s.low), 0.0, 1.0);
        }
        nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(idx.size()));
        opt.set_lower_bounds(std::vector<double>(idx.size(), 0.0));
        opt.set_upper_bounds(std::vector<double>(idx.size(), 1.0));
        opt.set_min_objective(f, &ctx);
        opt.set_xtol_rel(1e-7);
        opt.set_ftol_abs(1e-6);
        opt.set_maxeval(max_eval);
        opt.set_initial_step(std::vector<double>(idx.size(), step));
        double val = 0;
        try {
            opt.optimize(u, val);
        } catch (const std::exception&) {
            val = f(u, u, &ctx);
        }
        if (val < best.chi2) {
            best.chi2 = val;
            for (std::size_t k = 0; k < idx.size(); ++k) best.th[idx[k]] = sp[idx[k]].low + u[k] * (sp[idx[k]].high - sp[idx[k]].low);
            return true;
        }
        return false;
    };
    for (const auto& st : starts) run_from(st, 0.05);
    // Polish the best: the scales, the onsets and a measurement-chain magnitude trade off along narrow
    // valleys (a compliance against the displacement scale), where subplex spends its budget before it
    // converges. Restarted from its optimum with a fresh simplex it goes on down the valley; stopped
    // when a restart gains less than 0.01 of chi-square (the noise's scale is 1 per effective sample).
    for (int round = 0; round < max_polish_rounds; ++round) {
        const double before = best.chi2;
        if (!run_from(best.th, 0.02) || before - best.chi2 < 0.01) break;
    }
    return best;
}

std::vector<std::vector<double>> make_starts(const Model& m, const std::vector<double>& anchor, int n, std::uint64_t seed) {
    const auto sp = m.specs();
    std::vector<std::vector<double>> out{anchor};
    std::mt19937_64 g(seed);
    std::uniform_real_distribution<double> u(0, 1);
    // the candidate's parameters over their range (low, quarter, ...), the rest at the anchor
    for (int k = 1; k < n; ++k) {
        auto s = anchor;
        for (std::size_t j = m.off(); j < sp.size(); ++j) s[j] = sp[j].low + (sp[j].high - sp[j].low) * std::pow(u(g), 2.0);
        out.push_back(s);
    }
    return out;
}

/// Starts for a refit at a new centre (a, b) (the scales now relative to it): the previous optimum
/// (scales 1), and the calibrated parameters as given (scales 1/a, 1/b).
std::vector<std::vector<double>> recentred_starts(std::vector<double> th, double a, double b) {
    th[0] = th[1] = 1.0;
    auto given = th;
    given[0] = std::clamp(1 / a, 0.6, 1.6);
    given[1] = std::clamp(1 / b, 0.6, 1.6);
    return {th, given};
}

std::vector<double> default_theta(const Model& m) {
    std::vector<double> th;
    for (const auto& s : m.specs()) th.push_back(s.start);
    return th;
}

/// Starts that put the model's peaks on the recorded ones (the fit is not convex in the
/// displacement scale and the onsets: a brittle cut's drop only overlaps its recorded drop when the
/// peaks are near): from the model at th with unit scales and no corrections, (a) a and b from the
/// mean peak force and displacement ratios, (b) a from the force ratio and b = 1.
std::vector<std::vector<double>> peak_starts(const Model& m, const std::vector<Data>& ds, const std::vector<double>& th) {
    auto t = th;
    t[0] = t[1] = 1.0;
    for (std::size_t r = 0; r < m.R; ++r) t[2 + r] = 0.0;
    for (std::size_t r = 0; r < m.R; ++r) t[2 + m.R + r] = 0.0;
    for (std::size_t j = 0; j < m.S(); ++j) t[m.sens0() + j] = 0.0;  // the calibrated parameters as given
    double ra = 0, rb = 0;
    for (std::size_t r = 0; r < m.R; ++r) {
        const auto p = m.predict(ds[r], r, t);
        const std::size_t ip = std::max_element(p.begin(), p.end()) - p.begin();
        const std::size_t id = std::max_element(ds[r].y.begin(), ds[r].y.end()) - ds[r].y.begin();
        ra += ds[r].y[id] / std::max(1e-12, p[ip]) / m.R;
        rb += ds[r].grid[id] / std::max(1e-12, ds[r].grid[ip]) / m.R;
    }
    auto s1 = t, s2 = t;
    s1[0] = s2[0] = std::clamp(ra, 0.6, 1.6);
    s1[1] = std::clamp(rb, 0.6, 1.6);
    return {s1, s2};
}

/// 95 % intervals from the curvature of chi-square / 2 at the optimum.
std::vector<FittedParameter> intervals(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, const std::vector<double>& th) {
    const auto sp = m.specs();
    const std::size_t k = sp.size();
    Eigen::MatrixXd H(k, k);
    std::vector<double> h(k);
    for (std::size_t j = 0; j < k; ++j) h[j] = 1e-3 * (sp[j].high - sp[j].low);
    auto f = [&](std::vector<double> t) { return 0.5 * wchi2(m, ds, use, t); };
    const double f0 = f(th);
    for (std::size_t i = 0; i < k; ++i)
        for (std::size_t j = i; j < k; ++j) {
            auto t = th;
            double v;
            if (i == j) {
                auto tp = th, tm = th;
                tp[i] += h[i];
                tm[i] -= h[i];
                v = (f(tp) - 2 * f0 + f(tm)) / (h[i] * h[i]);
            } else {
                auto pp = th, pm = th, mp = th, mm = th;
                pp[i] += h[i], pp[j] += h[j];
                pm[i] += h[i], pm[j] -= h[j];
                mp[i] -= h[i], mp[j] += h[j];
                mm[i] -= h[i], mm[j] -= h[j];
                v = (f(pp) - f(pm) - f(mp) + f(mm)) / (4 * h[i] * h[j]);
            }
            H(i, j) = H(j, i) = v;
        }
    Eigen::MatrixXd C = H.completeOrthogonalDecomposition().pseudoInverse();
    std::vector<FittedParameter> out;
    for (std::size_t j = 0; j < k; ++j) {
        if (sp[j].name.rfind("onset_shift_", 0) == 0 || sp[j].name.rfind("baseline_shift_", 0) == 0) continue;
        FittedParameter p;
        p.name = sp[j].name;
        p.unit = sp[j].unit;
        p.value = th[j];
        const double se = C(j, j) > 0 ? std::sqrt(C(j, j)) : std::numeric_limits<double>::quiet_NaN();
        p.ci_low = th[j] - 1.96 * se;
        p.ci_high = th[j] + 1.96 * se;
        out.push_back(p);
    }
    // the candidate's own parameters first, then the scales, then the relative changes
    std::rotate(out.begin(), out.begin() + 2 + m.S(), out.end());  // cand, scales, relative changes
    return out;
}

double nrmse(const std::vector<double>& y, const std::vector<double>& p, double peak) {
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i) s += (y[i] - p[i]) * (y[i] - p[i]);
    return std::sqrt(s / std::max<std::size_t>(1, y.size())) / std::max(1e-300, peak);
}

/// A simulated curve as the diagnosis compares it: from its first sample, forces >= 0. Its fine
/// structure (the force drops of single bond breaks) is kept: with the calibrated parameters and the
/// packing the recording's own, it is reproduced; averaging it out would round the peak.
CurveXY to_xy(const dem::Curve& c) {
    CurveXY o;
    o.x_mm = c.displacement_mm;
    o.force_N = c.force_N;
    for (auto& f : o.force_N) f = std::max(0.0, f);
    const double x0 = o.x_mm.empty() ? 0 : o.x_mm.front();
    for (auto& x : o.x_mm) x -= x0;
    return o;
}

}  // namespace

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
    const double anchor = first_crossing(x, d.sim.force_N, d.level_N) - d.x_at_level;
    std::vector<double> q(d.grid.size());
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = d.grid[i] + anchor;
    return interpolate(x, var, q);
}

void Options::validate() const {
    align.validate();
    for (const auto& c : candidates) candidate(c);
    if (!(decisive_delta_bic > 0)) throw RecordingError(fmt::format("diagnose options: decisive_delta_bic must be > 0 (got {})", decisive_delta_bic));
    if (!(explained_area >= 0 && explained_area < 1))
        throw RecordingError(fmt::format("diagnose options: explained_area must be in [0, 1) (got {})", explained_area));
    if (profile_points < 1) throw RecordingError(fmt::format("diagnose options: profile_points must be >= 1 (got {})", profile_points));
    if (grid_refinements < 0) throw RecordingError(fmt::format("diagnose options: grid_refinements must be >= 0 (got {})", grid_refinements));
    if (recentre_rounds < 0) throw RecordingError(fmt::format("diagnose options: recentre_rounds must be >= 0 (got {})", recentre_rounds));
    if (specimens < 0) throw RecordingError(fmt::format("diagnose options: specimens must be >= 0 (got {})", specimens));
    if (starts < 1) throw RecordingError(fmt::format("diagnose options: starts must be >= 1 (got {})", starts));
    if (max_evaluations < 10) throw RecordingError(fmt::format("diagnose options: max_evaluations must be >= 10 (got {})", max_evaluations));
    if (!(scale_tolerance > 1)) throw RecordingError(fmt::format("diagnose options: scale_tolerance must be > 1 (got {})", scale_tolerance));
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
    throw RecordingError(fmt::format("{}: the recording's peak ({:.4g} N) is {:.3g} times the simulation's ({:.4g} N), outside [1/{}, {}]: a "
                                     "parameter set from another material or another test? Nothing is rescaled silently",
                                     a.source, a.peak_N, ratio, ps, o.scale_tolerance, o.scale_tolerance));
}

Diagnosis diagnose(const Options& o, const Inputs& in) {
    o.validate();
    const auto t_start = std::chrono::steady_clock::now();
    if (in.recordings.empty()) throw RecordingError("diagnose: no recording");
    if (!in.simulator.run) throw RecordingError("diagnose: no simulator");
    Diagnosis D;
    const std::size_t R = in.recordings.size();
    std::vector<AlignedRecording> aligned;
    std::vector<double> speeds;
    for (const auto& rec : in.recordings) {
        AlignedRecording a = align_recording(rec, o.align);
        double v = 0;
        if (rec.speed_mm_min) {
            v = *rec.speed_mm_min;
            if (in.nominal_speed_mm_min > 0 && std::abs(v - in.nominal_speed_mm_min) > o.speed_tolerance * in.nominal_speed_mm_min)
                D.notes.push_back(fmt::format("{}: declared speed {:.4g} mm/min differs from the config's {:.4g} mm/min; simulated at {:.4g} mm/min",
                                              rec.source, v, in.nominal_speed_mm_min, v));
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
    // one simulation per distinct speed
    std::map<double, dem::Curve> sims;
    for (double v : speeds)
        if (!sims.count(v)) sims[v] = in.simulator.run(v, 1.0, 1.0, {});
    // other specimens at each speed: the model's specimen-to-specimen scatter
    const int n_specimens = std::min(o.specimens, in.simulator.specimens);
    std::map<double, std::vector<CurveXY>> specimens;
    if (n_specimens > 0)
        for (double v : speeds)
            if (!specimens.count(v))
                for (int k = 1; k <= n_specimens; ++k) specimens[v].push_back(to_xy(in.simulator.run(v, 1.0, 1.0, {{"specimen", k}})));
    std::vector<Data> ds(R);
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
                d.grid.push_back(a.x_mm[i]);
                d.y.push_back(a.force_N[i]);
            }
        if (d.grid.size() < 20)
            throw RecordingError(fmt::format("{}: only {} samples overlap the simulated travel (0–{:.3g} mm)", a.source, d.grid.size(), xend));
        {
            // the rise's crossing of 30 % of the peak, from a line through the samples between 20 % and
            // 40 % before the peak (robust to noise and to sparse sampling)
            const std::size_t ip = std::max_element(d.y.begin(), d.y.end()) - d.y.begin();
            const double P = d.y[ip];
            d.level_N = 0.3 * P;
            double sx = 0, sy = 0, sxx = 0, sxy = 0;
            int n = 0;
            for (std::size_t i = 0; i < ip; ++i)
                if (d.y[i] >= 0.2 * P && d.y[i] <= 0.4 * P) sx += d.y[i], sy += d.grid[i], sxx += d.y[i] * d.y[i], sxy += d.y[i] * d.grid[i], ++n;
            if (n >= 2 && n * sxx - sx * sx > 0) {
                const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
                d.x_at_level = (sy - slope * sx) / n + slope * d.level_N;
            } else {
                d.x_at_level = first_crossing(d.grid, d.y, d.level_N);
            }
        }
        d.eff = a.noise.efficiency();
        d.baseline_se_N = 1.2533 * a.noise.sigma_N / std::sqrt(std::max<double>(1, static_cast<double>(a.baseline_samples) * d.eff));
        d.w = d.eff / (a.noise.sigma_N * a.noise.sigma_N);
        RecordingResult& rr = D.recordings[r];
        rr.aligned = a;
        rr.sim_before_N = interpolate(d.sim.x_mm, d.sim.force_N, d.grid);
        rr.residual_before_N.resize(d.grid.size());
        for (std::size_t i = 0; i < d.grid.size(); ++i) rr.residual_before_N[i] = d.y[i] - rr.sim_before_N[i];
        rr.nrmse_before = nrmse(d.y, rr.sim_before_N, a.peak_N);
    }
    if (o.specimens > 0 && n_specimens == 0)
        D.notes.push_back(fmt::format("specimen scatter: {} other specimen(s) asked for, but {} makes one specimen only (a packing without a seed "
                                      "key, or an unseeded lattice): the noise alone", o.specimens, in.simulator.name));
    if (n_specimens > 0)
        D.notes.push_back(fmt::format("specimen scatter: {} other specimen(s) simulated per speed; their pointwise variance (x 2: the recording "
                                      "is another specimen than the model) is added to the noise's in every chi-square and window test",
                                      n_specimens));
    // The model a refit moves from: the simulation at scales (a, b) of the calibrated parameters and,
    // per further calibrated parameter, the change for +10 % of it there (one simulation per parameter
    // and speed). First (1, 1): the parameters as given.
    auto centred_data = [&](double a, double b) {
        std::vector<Data> out = ds;
        std::map<double, CurveXY> curve;
        std::map<std::pair<double, std::size_t>, CurveXY> pert;
        for (std::size_t r = 0; r < R; ++r) {
            const double v = speeds[r];
            if (!curve.count(v)) curve[v] = a == 1.0 && b == 1.0 ? to_xy(sims.at(v)) : to_xy(in.simulator.run(v, a, b, {}));
            out[r].sim = curve.at(v);
            out[r].dF.clear();
            for (std::size_t j = 0; j < in.simulator.sensitivities.size(); ++j) {
                const auto key = std::make_pair(v, j);
                if (!pert.count(key)) pert[key] = to_xy(in.simulator.run(v, a, b, {{in.simulator.sensitivities[j], kSensitivityStep}}));
                std::vector<double> f = interpolate(pert[key].x_mm, pert[key].force_N, out[r].sim.x_mm);
                for (std::size_t i = 0; i < f.size(); ++i) f[i] -= out[r].sim.force_N[i];
                out[r].dF.push_back(std::move(f));
            }
        }
        return out;
    };
    ds = centred_data(1.0, 1.0);
    double a0 = 1.0, b0 = 1.0;  // the unaugmented refit's centre
    // the baseline correction's range: 4 SD of the noise (the median of even 5 samples is within that)
    double base_range = 0;
    for (const auto& d : ds) base_range = std::max(base_range, 4.0 * d.a->noise.sigma_N);
    double min_peak = 1e300;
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
    const std::vector<Data> ds_given = ds;
    double n_eff = 0;
    for (const auto& d : ds) n_eff += d.grid.size() * d.eff;
    std::vector<std::size_t> all(R);
    std::iota(all.begin(), all.end(), 0);
    const double vmin = *std::min_element(speeds.begin(), speeds.end()), vmax = *std::max_element(speeds.begin(), speeds.end());
    const bool two_speeds = vmax / vmin >= o.speed_ratio_for_rate;
    // the speed the parameters were calibrated at: the config's, else the fastest recording's
    const double calibrated_speed = in.nominal_speed_mm_min > 0 ? in.nominal_speed_mm_min : vmax;

    // the located mismatch as an area: sum over windows of |mean residual| x width, N mm, relative to
    // the recording's peak (so recordings weigh alike)
    auto area_of = [](const std::vector<Window>& ws, double peak) {
        double a = 0;
        for (const auto& w : ws) a += std::abs(w.mean_residual_N) * (w.to_mm - w.from_mm) / std::max(1e-12, peak);
        return a;
    };
    double last_area = 0;
    auto windows_after = [&](const Model& m, const std::vector<double>& th, std::vector<RecordingResult>* store) {
        int count = 0;
        last_area = 0;
        for (std::size_t r = 0; r < R; ++r) {
            const auto p = m.predict(ds[r], r, th);
            std::vector<double> res(p.size());
            for (std::size_t i = 0; i < p.size(); ++i) res[i] = ds[r].y[i] - p[i];
            const auto w = residual_windows(ds[r].grid, res, ds[r].a->noise, phases_of(ds[r].grid, ds[r].y), o.align,
                                            ds[r].vm.empty() ? nullptr : &ds[r].vm);
            count += static_cast<int>(w.size());
            last_area += area_of(w, ds[r].a->peak_N);
            if (store) {
                (*store)[r].windows_refit = w;
            }
        }
        return count;
    };
    auto pooled_nrmse = [&](const Model& m, const std::vector<double>& th) {
        double s = 0;
        for (std::size_t r = 0; r < R; ++r) s += nrmse(ds[r].y, m.predict(ds[r], r, th), ds[r].a->peak_N);
        return s / R;
    };
    auto ic = [&](double chi2, std::size_t k, double& bic, double& aicc) {
        bic = chi2 + k * std::log(n_eff);
        aicc = chi2 + 2.0 * k + 2.0 * k * (k + 1) / std::max(1.0, n_eff - k - 1);
    };

    // a model over these recordings: the unaugmented one (no candidate) or a candidate's (an engine
    // candidate with its grid's surrogate)
    auto model_of = [&](const Candidate* cand, const EngineGrid* grid) {
        Model m;
        m.cand = cand;
        m.grid = grid;
        m.R = R;
        m.base_range = base_range;
        m.peak_N = min_peak;
        m.sensitivities = &in.simulator.sensitivities;
        return m;
    };
    // the unaugmented refit
    const Model base = model_of(nullptr, nullptr);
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
    Fit bf = minimise(base, ds, all, default_theta(base), free_base, base_starts, o.max_evaluations);
    const Fit bf_given = bf;  // the unaugmented refit on the as-given simulation
    // Re-centring. The fit moves the simulated curve by similarity (x b, F a), which is exact only for
    // a self-similar model: the DEM's geometry (the straw wall the blade crosses) does not scale with
    // its bond parameters, so a 10 % change of them is not a 10 % stretch of the curve. Simulating again
    // at the fitted scales and refitting from there leaves the similarity only the small change that
    // remains (second order), so a candidate no longer absorbs the calibrated parameters' error.
    // The new centre is kept only where it fits better: for a recording of the model itself (the same
    // packing) the as-given simulation carries the recording's fine structure, single bond breaks, and
    // a new simulation at other scales breaks its bonds in its own order (on the DEM a 7 % move raised
    // chi-square fivefold for that alone); the similarity fit then stands.
    for (int it = 0; it < o.recentre_rounds; ++it) {
        if (std::abs(bf.th[0] - 1) < 1e-3 && std::abs(bf.th[1] - 1) < 1e-3) break;
        const double na = a0 * bf.th[0], nb = b0 * bf.th[1];
        std::vector<Data> nd = centred_data(na, nb);
        const auto st = recentred_starts(bf.th, na, nb);
        Fit nf = minimise(base, nd, all, st[0], free_base, st, o.max_evaluations);
        if (!(nf.chi2 < bf.chi2)) break;
        a0 = na, b0 = nb, ds = std::move(nd), bf = std::move(nf);
    }
    // scales reported against the calibrated parameters as given
    auto absolute_scales = [](std::vector<FittedParameter> ps, double a, double b) {
        for (auto& p : ps) {
            const double k = p.name == "scale_force" ? a : p.name == "scale_displacement" ? b : 1.0;
            p.value *= k, p.ci_low *= k, p.ci_high *= k;
        }
        return ps;
    };
    double base_aicc;
    ic(bf.chi2, base.specs().size(), D.base_bic, base_aicc);
    D.base_chi2 = bf.chi2;
    D.base_parameters = absolute_scales(intervals(base, ds, all, bf.th), a0, b0);
    const int base_windows = windows_after(base, bf.th, &D.recordings);
    const double base_area = last_area;
    // the noise expectation of chi-square is n_eff (weights eff / sigma^2)
    auto explained = [&](double chi2) { return D.base_chi2 > n_eff ? (D.base_chi2 - chi2) / (D.base_chi2 - n_eff) : 0.0; };
    std::vector<double> base_res;  // pooled residual of the base refit, for the signature scores
    std::vector<std::vector<double>> base_pred(R);
    for (std::size_t r = 0; r < R; ++r) {
        base_pred[r] = base.predict(ds[r], r, bf.th);
        for (std::size_t i = 0; i < base_pred[r].size(); ++i) base_res.push_back(ds[r].y[i] - base_pred[r][i]);
    }
    // leave-one-recording-out error of a model (shared parameters fitted on the others, the
    // held-out onset shift fitted alone)
    auto cv_error = [&](const Model& m, const std::vector<double>& anchor) {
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
            const Fit g = minimise(m, ds, {k}, f.th, only, {f.th}, o.max_evaluations);
            total += g.chi2;
        }
        return total;
    };
    const double base_cv = cv_error(base, bf.th);
    // The candidates start from the calibrated parameters as given (their grids simulated there), with
    // the unaugmented refit's scales on that simulation as a start: re-centred, that refit stretches
    // the model further to make up for the missing physics, and its centre can lie far off the one the
    // candidate needs.
    const double base_nrmse = pooled_nrmse(base, bf.th);
    const std::vector<Data> ds_base = ds;
    ds = ds_given;
    const std::vector<double> base_th_given = bf_given.th;

    std::vector<std::string> names = o.candidates;
    if (names.empty())
        for (const auto& c : registry()) names.push_back(c.name);
    std::vector<Fit> fits;
    std::vector<EngineGrid> grids(names.size());
    // An engine candidate's grid: per speed, the simulation at each of its values at scales (a, b);
    // value 0 (the physics off) is the base simulation there, data[r].sim
    auto grid_curves = [&](const Candidate& cand, const std::vector<double>& values, double a, double b, const std::vector<Data>& data) {
        std::map<double, std::vector<CurveXY>> by_speed;
        for (std::size_t r = 0; r < R; ++r) {
            if (by_speed.count(speeds[r])) continue;
            auto& curves = by_speed[speeds[r]];
            for (double value : values)
                curves.push_back(value == 0.0 ? data[r].sim : to_xy(in.simulator.run(speeds[r], a, b, cand.engine(&value, vmin, calibrated_speed))));
        }
        return by_speed;
    };
    std::vector<std::pair<double, double>> centres(names.size(), {1.0, 1.0});  // each candidate's (a, b) centre
    std::vector<std::vector<Data>> cand_data(names.size());                // and its data there (empty: the unaugmented's)
    std::vector<double> xi_reach;  // per recording: how far (x / x_peak) an engine grid's shapes reach
    for (std::size_t ci = 0; ci < names.size(); ++ci) {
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
            fits.push_back(bf);
            D.candidates.push_back(cr);
            continue;
        }
        if (cand.acts_in_engine()) {
            // the surrogate over the parameter: one simulation per grid value and speed, the physics in the bonds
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
            m.grid = &g;
        }
        std::vector<double> anchor = base_th_given;
        const std::vector<Spec> model_specs = m.specs();
        const std::vector<Spec> cand_specs(model_specs.begin() + m.off(), model_specs.end());  // its bounds on these recordings
        for (const auto& p : cand_specs) anchor.push_back(p.start);
        // signature score: the change its default magnitude predicts against the base residual
        {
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
            cr.signature_score = (n1 > 0 && n2 > 0) ? dot / std::sqrt(n1 * n2) : 0;
        }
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
            const Spec& ps = cand_specs[0];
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
        Fit f = minimise(m, ds, all, anchor, std::vector<bool>(m.specs().size(), true), starts, o.max_evaluations);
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
                const auto by_speed = grid_curves(cand, g.values, na, nb, nd);
                for (std::size_t r = 0; r < R; ++r)
                    for (std::size_t k = 0; k < g.values.size(); ++k) g.shapes[r][k] = EngineGrid::shape_of(by_speed.at(speeds[r])[k], xi_reach[r]);
            }
            const auto st = recentred_starts(f.th, na, nb);
            Fit nf = minimise(m, nd, all, st[0], std::vector<bool>(m.specs().size(), true), st, o.max_evaluations);
            if (!(nf.chi2 < f.chi2)) {  // the similarity fit stands (see the unaugmented refit's)
                if (cand.acts_in_engine()) grids[ci] = std::move(saved);
                break;
            }
            ac = na, bc = nb, own = std::move(nd), f = std::move(nf);
        }
        if (cand.acts_in_engine()) {
            // grid refinement: simulations at the fitted value and half-way to its neighbours join the
            // grid, and the fit restarts from its optimum. Between grid values the surrogate is
            // piecewise linear in the parameter; with low noise and fast sampling its error is
            // significant, and the optimum sticks to grid values (its kinks)
            EngineGrid& g = grids[ci];
            const double span = cand.parameters[0].high - cand.parameters[0].low;
            for (int it = 0; it < o.grid_refinements; ++it) {
                const double p = f.th[m.off()];
                const std::size_t k = std::upper_bound(g.values.begin(), g.values.end(), p) - g.values.begin();
                std::vector<double> add{p};
                if (k > 0) add.push_back(0.5 * (p + g.values[k - 1]));
                if (k < g.values.size()) add.push_back(0.5 * (p + g.values[k]));
                bool added = false;
                for (double value : add) {
                    const auto at = std::lower_bound(g.values.begin(), g.values.end(), value);
                    if ((at != g.values.end() && std::abs(*at - value) < 1e-4 * span) ||
                        (at != g.values.begin() && std::abs(*(at - 1) - value) < 1e-4 * span))
                        continue;
                    const std::size_t pos = at - g.values.begin();
                    std::map<double, CurveXY> by_speed;
                    for (double v : speeds)
                        if (!by_speed.count(v)) by_speed[v] = to_xy(in.simulator.run(v, ac, bc, cand.engine(&value, vmin, calibrated_speed)));
                    g.values.insert(g.values.begin() + pos, value);
                    for (std::size_t r = 0; r < R; ++r)
                        g.shapes[r].insert(g.shapes[r].begin() + pos, EngineGrid::shape_of(by_speed.at(speeds[r]), xi_reach[r]));
                    added = true;
                }
                if (!added) break;
                const Fit refined = minimise(m, own.empty() ? ds : own, all, f.th, std::vector<bool>(m.specs().size(), true), {f.th}, o.max_evaluations);
                // the surrogate changed near the optimum, so the chi-square there did too: keep the refit
                f = refined;
            }
        }
        centres[ci] = {ac, bc};
        cand_data[ci] = own.empty() ? ds : own;
        if (!own.empty()) std::swap(ds, own);  // the statistics below on the candidate's own centre
        fits.push_back(f);
        cr.chi2 = f.chi2;
        ic(f.chi2, m.specs().size(), cr.bic, cr.aicc);
        cr.delta_bic = cr.bic - D.base_bic;
        cr.nrmse_before = 0;
        for (const auto& rr : D.recordings) cr.nrmse_before += rr.nrmse_before / R;
        cr.nrmse_after = pooled_nrmse(m, f.th);
        cr.remaining_windows = windows_after(m, f.th, nullptr);
        cr.remaining_area = base_area > 0 ? last_area / base_area : (last_area > 0 ? 1.0 : 0.0);
        cr.explained_fraction = explained(f.chi2);
        cr.parameters = absolute_scales(intervals(m, ds, all, f.th), ac, bc);
        if (R >= 2) {
            cr.cv_error = cv_error(m, f.th);
            cr.cv_error_base = base_cv;
        }
        if (!own.empty()) std::swap(ds, own);
        D.candidates.push_back(cr);
    }
    ds = ds_base;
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
    // The full simulation at a fit th of candidate `cand` (nullptr: the unaugmented; scales relative to
    // `centre`): per recording the curve as compared, with a bond-law candidate's physics in the engine
    // and a measurement-chain candidate on the simulated curve; its chi-square into *chi2.
    // what a simulation at a fit th of `cand` carries: a bond-law candidate's physics, and the relative
    // changes of the further calibrated parameters
    auto physics_of = [&](const Candidate* cand, const std::vector<double>& th) {
        const Model m = model_of(nullptr, nullptr);
        Physics physics;
        if (cand && cand->acts_in_engine()) physics = cand->engine(th.data() + m.off(), vmin, calibrated_speed);
        for (std::size_t j = 0; j < m.S(); ++j) physics.emplace_back(in.simulator.sensitivities[j], th[m.sens0() + j]);
        return physics;
    };
    // The full simulation of a fit: the winner's physics in the simulator (a bond-law candidate's in
    // the bonds, a measurement chain's on the simulated curve), at the fit's scales and relative
    // changes. With a simulator whose curves carry fine structure, moves within kSimilarityTrusted of
    // the candidate's centre stay with the similarity and the linear sensitivities, as in the profile:
    // for a recording of the same packing a run 0.4 % off reorders the bond breaks, and its curve
    // then differs from the recording by as much as the missing physics did (a friction's full-run
    // NRMSE 0.129 against 0.128 before and 0.020 fitted). `*near` tells which was done.
    auto full_run = [&](const Candidate* cand, const std::vector<double>& th, std::pair<double, double> centre, const std::vector<Data>& wd,
                        double* chi2, bool* near_out = nullptr) {
        const Model chain = model_of(cand && !cand->acts_in_engine() ? cand : nullptr, nullptr);
        double largest_move = std::max(std::abs(th[0] - 1), std::abs(th[1] - 1));
        for (std::size_t j = 0; j < chain.S(); ++j) largest_move = std::max(largest_move, std::abs(th[chain.sens0() + j]));
        const bool near = in.simulator.fine_structure && largest_move <= kSimilarityTrusted;
        if (near_out) *near_out = near;
        Physics physics = physics_of(cand, th);
        std::vector<double> th2(th.begin(), th.begin() + chain.specs().size());
        if (near) {
            physics.resize(physics.size() - chain.S());  // the relative changes stay linear
        } else {
            th2[0] = th2[1] = 1.0;  // the scales and the relative changes are in the simulation now
            for (std::size_t j = 0; j < chain.S(); ++j) th2[chain.sens0() + j] = 0.0;
        }
        const double a = centre.first * (near ? 1.0 : th[0]), b = centre.second * (near ? 1.0 : th[1]);
        std::map<double, CurveXY> again;
        std::vector<Data> d2 = wd;
        std::vector<std::vector<double>> out(R);
        for (std::size_t r = 0; r < R; ++r) {
            if (!again.count(speeds[r])) again[speeds[r]] = to_xy(in.simulator.run(speeds[r], a, b, physics));
            d2[r].sim = again.at(speeds[r]);
            for (auto& df : d2[r].dF) df = interpolate(wd[r].sim.x_mm, df, d2[r].sim.x_mm);  // on the new curve's samples
            out[r] = chain.predict(d2[r], r, th2);
        }
        if (chi2) *chi2 = wchi2(chain, d2, all, th2);
        return out;
    };
    struct Interval {
        double low = 0, high = 0, threshold = 3.84, curvature_low = 0, curvature_high = 0;
        int evaluations = 0;
        std::vector<double> best_th;  // the fit at the profile's minimum (scales relative to the candidate's centre)
        double best_chi2 = 0, hat_chi2 = 0;  // chi-square there, and at the fit's value simulated again
    };
    auto profile_interval = [&](const Model& m, const std::vector<double>& th_hat, const std::vector<Data>& cds, std::pair<double, double> centre,
                                double n_effective, const FittedParameter& curvature) {
        const std::size_t j = m.off();
        const Spec sj = m.specs()[j];
        const bool engine = m.cand->acts_in_engine();
        Interval iv;
        iv.curvature_low = curvature.ci_low, iv.curvature_high = curvature.ci_high;
        struct Point {
            double p, chi2;
            std::vector<double> th;  // the whole fit there, its scales relative to the candidate's centre
        };
        std::vector<Point> pts;
        // the simulator's chi-square at value p from one similarity fit g of the rest: simulated again
        // at g's scales and refitted there
        std::map<std::tuple<double, double, double>, std::map<double, CurveXY>> simulated;  // by (a, b, value), then speed
        auto simulated_refit = [&](double p, const Fit& g) {
            // With a simulator whose curves carry fine structure, a small move is left to the
            // similarity: simulated again, a DEM curve breaks its bonds in another order, and for a
            // recording of the same packing that alone outweighs the move (a 7 % move raised
            // chi-square fivefold). A measurement-chain candidate's profile there is the fit's own; an
            // engine candidate's value goes into the bonds at the centre's scales.
            const bool near = in.simulator.fine_structure && std::max(std::abs(g.th[0] - 1), std::abs(g.th[1] - 1)) <= kSimilarityTrusted;
            if (near && !engine) return Point{p, g.chi2, g.th};
            double na = centre.first * (near ? 1.0 : g.th[0]), nb = centre.second * (near ? 1.0 : g.th[1]);
            const Physics physics = engine ? m.cand->engine(&p, vmin, calibrated_speed) : Physics{};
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
                for (std::size_t r = 0; r < R; ++r) {
                    if (!by_speed.count(speeds[r])) by_speed[speeds[r]] = to_xy(in.simulator.run(speeds[r], na, nb, physics));
                    nd[r].sim = by_speed.at(speeds[r]);
                    // the sensitivities stay those of the centre (first-order terms), on the new curve's samples
                    for (auto& df : nd[r].dF) df = interpolate(cds[r].sim.x_mm, df, nd[r].sim.x_mm);
                }
                const Fit h = minimise(mp, nd, all, t, fr, {t}, o.max_evaluations);
                if (h.chi2 < best.chi2) {
                    best = Point{p, h.chi2, g.th};
                    best.th[0] = na / centre.first * h.th[0], best.th[1] = nb / centre.second * h.th[1];
                    for (std::size_t k = 2; k < h.th.size(); ++k)
                        if (k != j) best.th[k] = h.th[k];
                }
                const double move = std::max(std::abs(h.th[0] - 1), std::abs(h.th[1] - 1));
                if (round + 1 >= kProfileRecentreRounds || move < 2e-3 || (in.simulator.fine_structure && move <= kSimilarityTrusted)) break;
                na *= h.th[0], nb *= h.th[1];
                t = h.th;
                t[0] = t[1] = 1.0;
            }
            return best;
        };
        // A profile value is the minimum over the rest, and far from the optimum one start can stay
        // in another valley than the simulator's minimum (benchmark seed 11, case 3: a compliance whose
        // fit put the displacement scale at 0.77, where at the true compliance the minimum lies near
        // 1.0). So the rest is fitted from three starts: the fit's optimum, the nearest value profiled
        // so far, and the calibrated parameters as given. Each is simulated again and refitted, and
        // the lowest refit is the profile's value: chosen after the simulation, because a better
        // similarity fit can lead to a worse refit. Starts that reach the same fit are simulated once.
        auto chi2_at = [&](double p) {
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
            Point best{p, 1e300, {}};
            for (auto th : starts) {
                th[j] = p;
                const Fit g = minimise(m, cds, all, th, rest, {th}, o.max_evaluations);
                const bool seen = std::any_of(fits_at.begin(), fits_at.end(), [&](const Fit& q) {
                    for (std::size_t k = 0; k < q.th.size(); ++k)
                        if (std::abs(q.th[k] - g.th[k]) > 1e-4 * (m.specs()[k].high - m.specs()[k].low)) return false;
                    return true;
                });
                if (seen) continue;
                fits_at.push_back(g);
                Point pt = simulated_refit(p, g);
                if (pt.chi2 < best.chi2) best = std::move(pt);
            }
            return best;
        };
        const double p_hat = th_hat[j];
        pts.push_back(chi2_at(p_hat));
        auto reference = [&] {
            double c = 1e300;
            for (const auto& q : pts) c = std::min(c, q.chi2);
            return c;
        };
        auto threshold = [&] { return 3.84 * std::max(1.0, reference() / std::max(1.0, n_effective - static_cast<double>(th_hat.size()))); };
        // steps out from the optimum, doubling, until the profile has risen past the threshold or the bound is reached
        const double se = std::isfinite(curvature.ci_high - curvature.ci_low) ? (curvature.ci_high - curvature.ci_low) / 3.92 : 0.0;
        const double h0 = std::max({se, 0.02 * std::abs(p_hat), 1e-3 * (sj.high - sj.low)});
        for (int side : {-1, 1}) {
            double step = 2 * h0;
            for (int k = 0; k < 6; ++k) {
                const double p = std::clamp(p_hat + side * step, sj.low, sj.high);
                if (std::abs(p - pts.back().p) < 1e-12 || std::abs(p - p_hat) < 1e-12) break;
                pts.push_back(chi2_at(p));
                if (pts.back().chi2 - reference() >= threshold() || p == sj.low || p == sj.high) break;
                step *= 2;
            }
        }
        auto by_value = [](const Point& a, const Point& b) { return a.p < b.p; };
        auto by_chi2 = [](const Point& a, const Point& b) { return a.chi2 < b.chi2; };
        std::sort(pts.begin(), pts.end(), by_value);
        {
            // the profile's minimum, from a parabola through the lowest value and its neighbours: the
            // estimate on the simulator itself, where the similarity's optimum can lie off it
            const std::size_t k = std::min_element(pts.begin(), pts.end(), by_chi2) - pts.begin();
            if (k > 0 && k + 1 < pts.size()) {
                const double x0 = pts[k - 1].p, x1 = pts[k].p, x2 = pts[k + 1].p;
                const double y0 = pts[k - 1].chi2, y1 = pts[k].chi2, y2 = pts[k + 1].chi2;
                const double den = (x0 - x1) * (x0 - x2) * (x1 - x2);
                const double A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
                const double B = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
                if (A > 0) {
                    const double pv = std::clamp(-B / (2 * A), x0, x2);
                    if (std::abs(pv - x1) > 1e-6 * (sj.high - sj.low)) {
                        pts.push_back(chi2_at(pv));
                        std::sort(pts.begin(), pts.end(), by_value);
                    }
                }
            }
        }
        const double ref = reference(), thr = threshold();
        iv.threshold = thr;
        const std::size_t im = std::min_element(pts.begin(), pts.end(), by_chi2) - pts.begin();
        iv.best_th = pts[im].th;
        iv.best_chi2 = pts[im].chi2;
        iv.hat_chi2 = std::find_if(pts.begin(), pts.end(), [&](const Point& q) { return q.p == p_hat; })->chi2;
        // where the profile crosses the threshold between two values: linear in sqrt(rise) (a quadratic profile's is linear)
        auto crossing = [&](std::size_t in_side, std::size_t out_side) {
            const double r0 = std::sqrt(std::max(0.0, pts[in_side].chi2 - ref)), r1 = std::sqrt(std::max(0.0, pts[out_side].chi2 - ref));
            const double t = r1 > r0 ? std::clamp((std::sqrt(thr) - r0) / (r1 - r0), 0.0, 1.0) : 1.0;
            return pts[in_side].p + t * (pts[out_side].p - pts[in_side].p);
        };
        iv.low = pts.front().p;
        for (std::size_t k = im; k-- > 0;)
            if (pts[k].chi2 - ref >= thr) {
                iv.low = crossing(k + 1, k);
                break;
            }
        iv.high = pts.back().p;
        for (std::size_t k = im + 1; k < pts.size(); ++k)
            if (pts[k].chi2 - ref >= thr) {
                iv.high = crossing(k - 1, k);
                break;
            }
        return iv;
    };
    // verdict
    std::vector<std::size_t> order(D.candidates.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](auto i, auto j) { return D.candidates[i].delta_bic < D.candidates[j].delta_bic; });
    int mismatch_windows = 0;
    for (const auto& rr : D.recordings) mismatch_windows += static_cast<int>(rr.windows.size());
    std::string why;
    std::string winner;
    if (!order.empty()) {
        const CandidateResult& b = D.candidates[order[0]];
        const double runner = order.size() > 1 ? D.candidates[order[1]].delta_bic : 0.0;
        const double margin = std::min(runner, 0.0) - b.delta_bic;
        const bool strong = b.delta_bic < -o.decisive_delta_bic;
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
        const bool cv_ok = R < 2 || b.cv_error < b.cv_error_base;
        why = fmt::format("best {}: ΔBIC {:.1f} ({} −{}), runner-up {} at {:.1f} (margin {:.1f}, {} {}), {} residual window(s) left after its "
                          "refit ({:.0f} % of the located mismatch){}{}",
                          b.name, b.delta_bic, strong ? "beyond" : "not beyond", o.decisive_delta_bic,
                          order.size() > 1 ? D.candidates[order[1]].name : "-", runner, margin, distinct ? "beyond" : "not beyond",
                          o.decisive_delta_bic, b.remaining_windows, 100 * b.remaining_area,
                          R >= 2 ? fmt::format(", leave-one-out χ² {:.1f} vs {:.1f} unaugmented", b.cv_error, b.cv_error_base) : ", one recording: no cross-validation",
                          b.eligible ? "" : "; " + b.note);
        if (!misfit)
            why += fmt::format("; the unaugmented refit is at the noise level (χ² {:.1f} against its expectation {:.1f}): no significant "
                               "mismatch",
                               D.base_chi2, n_eff);
        if (strong && distinct && explains && misfit && cv_ok && b.eligible) {
            winner = b.name;
            D.parameters = b.parameters;
        }
    }
    if (!winner.empty() && o.profile_interval) {
        const std::size_t wi = std::find(names.begin(), names.end(), winner) - names.begin();
        const Candidate& wc = candidate(winner);
        const Model m = model_of(&wc, wc.acts_in_engine() ? &grids[wi] : nullptr);
        const Interval iv = profile_interval(m, fits[wi].th, cand_data[wi], centres[wi], n_eff, D.parameters.front());
        const double moved_from = fits[wi].th[m.off()];
        // Both simulated again. Where the fit's value lies outside the profile's interval the simulator
        // contradicts it, and the profile's minimum is the estimate. Within it the data do not tell them
        // apart, and the fit's value stands: the profile is coarse (a few values and a parabola), the
        // fit's surrogate is dense, and on a flat profile its minimum wanders with the noise (a 22 Hz
        // seating's toe moved from +11 % to +64 % on a chi-square 0.5 lower).
        bool moved = iv.hat_chi2 - iv.best_chi2 > iv.threshold;
        if (moved && o.rerun) {
            // Verified by the full simulation: the profile's refit moves its scales by similarity once
            // more, and with the DEM a run there breaks its bonds in yet another order. The move
            // stands only where the full run at it fits better than the full run at the fit's value
            // (a same-packing softening moved from w = 1.000 to 1.043 and its after-NRMSE rose from
            // 0.016 to 0.042 before this check).
            double chi2_moved = 0, chi2_fit = 0;
            full_run(m.cand, iv.best_th, centres[wi], cand_data[wi], &chi2_moved);
            full_run(m.cand, fits[wi].th, centres[wi], cand_data[wi], &chi2_fit);
            D.notes.push_back(fmt::format("{}: full simulations at the profile's minimum and at the fit's value: chi-square {:.1f} and {:.1f}",
                                          D.parameters.front().name, chi2_moved, chi2_fit));
            if (!(chi2_moved < chi2_fit)) {
                moved = false;
                D.notes.push_back(fmt::format("{}: the profile's minimum {:.4g} was not kept: its full simulation fits worse (chi-square {:.1f}) than "
                                              "the fit's value {:.4g} (chi-square {:.1f})",
                                              D.parameters.front().name, iv.best_th[m.off()], chi2_moved, fits[wi].th[m.off()], chi2_fit));
            }
        }
        if (moved) fits[wi].th = iv.best_th;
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
        }
        if (moved)
            D.notes.push_back(fmt::format("{}: the profile has its minimum at {:.4g} (chi-square {:.1f}), outside the interval of the fit's {:.4g} "
                                          "(profiled: {:.1f}); the estimate and the corrected parameters are taken there",
                                          D.parameters.front().name, fits[wi].th[m.off()], iv.best_chi2, moved_from, iv.hat_chi2));
        D.notes.push_back(fmt::format("{}: 95 % interval [{:.4g}, {:.4g}] from the profile likelihood, the rest refitted at each value ({} "
                                      "simulated again; chi-square rise {:.3g}: 3.84 x the reduced chi-square {:.3g}); from the curvature "
                                      "alone it was [{:.4g}, {:.4g}]",
                                      D.parameters.front().name, D.parameters.front().ci_low, D.parameters.front().ci_high, iv.evaluations,
                                      iv.threshold, iv.threshold / 3.84,
                                      iv.curvature_low, iv.curvature_high));
    }
    if (!winner.empty()) {
        D.verdict = winner;
        D.evidence = "decisive: " + why;
    } else if (base_windows > 0) {
        D.verdict = "unexplained";
        D.evidence = fmt::format("{} significant residual window(s) remain after refitting the calibrated parameters, and no candidate "
                                 "explains them decisively — {}", base_windows, why);
    } else {
        D.verdict = "none";
        D.evidence = fmt::format("no significant residual window after refitting the calibrated parameters ({} window(s) against the "
                                 "as-given simulation); {}", mismatch_windows, why);
    }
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
        rr.nrmse_after = nrmse(ds[r].y, rr.sim_after_N, rr.aligned.peak_N);
    }
    if (o.rerun) {
        // the full simulation with the corrected calibrated parameters and the winner's physics: in the
        // engine for a bond-law winner, on the simulated curve for a measurement-chain one (with fine
        // structure and a small move: at the centre, the move by similarity; see full_run)
        bool near = false;
        const auto again = full_run(fin.cand, th, {ca, cb}, *wds, nullptr, &near);
        if (near)
            D.notes.push_back(fmt::format("the after curves: the full simulation at the centre scales ({:.4g}, {:.4g}){}, and the fit's move "
                                          "from there (scales x {:.4f}, x {:.4f}, and any relative change, all within {:.0f} %) by "
                                          "similarity: a run at the moved parameters reorders the single bond breaks (docs/DIAGNOSE.md)",
                                          ca, cb, fin.cand && fin.cand->acts_in_engine() ? " with the physics in the bonds" : "", th[0], th[1],
                                          100 * kSimilarityTrusted));
        for (std::size_t r = 0; r < R; ++r) {
            const auto& p = again[r];
            D.recordings[r].nrmse_rerun = nrmse(ds[r].y, p, D.recordings[r].aligned.peak_N);
            D.recordings[r].sim_after_N = p;
            for (std::size_t i = 0; i < p.size(); ++i) D.recordings[r].residual_after_N[i] = ds[r].y[i] - p[i];
        }
    }
    if (in.simulator.corrected_parameters) {
        D.corrected_parameters = in.simulator.corrected_parameters(ca * th[0], cb * th[1], physics);
        D.corrected_parameters += fmt::format("# diagnose: missing physics = {}\n", D.verdict);
        for (const auto& p : D.parameters)
            D.corrected_parameters += fmt::format("# diagnose.{} = {:.6g}  # {}, 95 % CI [{:.4g}, {:.4g}]\n", p.name, p.value, p.unit, p.ci_low, p.ci_high);
    }
    D.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return D;
}

}  // namespace diagnose
