// The model of the recordings as compared and its fit: see fit.hpp.
#include "fit.hpp"

#include <Eigen/Dense>
#include <nlopt.hpp>

#include <cmath>
#include <limits>
#include <random>

namespace diagnose::detail {

double first_crossing(const std::vector<double>& x, const std::vector<double>& f, double level) {
    for (std::size_t i = 1; i < f.size(); ++i)
        if (f[i] >= level) {
            const double t = f[i] > f[i - 1] ? (level - f[i - 1]) / (f[i] - f[i - 1]) : 1.0;
            return x[i - 1] + std::clamp(t, 0.0, 1.0) * (x[i] - x[i - 1]);
        }
    return x.empty() ? 0.0 : x.back();
}

double prior_chi2(const Model& m, const Data& d, const std::vector<double>& th) {
    if (!(m.calibrated_sd > 0)) return 0.0;
    double s = std::pow(std::log(d.centre_a * th[0]), 2) + std::pow(std::log(d.centre_b * th[1]), 2);
    for (std::size_t j = 0; j < m.S(); ++j) {
        const double c = j < d.centre_relative.size() ? d.centre_relative[j] : 0.0;
        s += std::pow(std::log(std::max(1e-6, 1 + c + th[m.sens0() + j])), 2);
    }
    return s / (m.calibrated_sd * m.calibrated_sd);
}

double wchi2(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, const std::vector<double>& th) {
    // the prior once, whichever recordings are used (they share the calibrated parameters)
    double s = use.empty() ? 0.0 : prior_chi2(m, ds[use.front()], th);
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
        // the baseline correction against what the baseline samples outside the compared ones know
        // of it: their median is uncertain by ~1.25 sigma / sqrt(n) (a Gaussian prior, so a
        // correction the data do not ask for costs chi-square, and a constant offset is not free to
        // mimic friction). The pre-contact samples compared hold it as well, and are not counted twice.
        const double b = (th[2 + m.R + r] - ds[r].baseline_prior_N) / ds[r].baseline_se_N;
        s += b * b;
    }
    return s;
}

Fit minimise(const Model& m, const std::vector<Data>& ds, const std::vector<std::size_t>& use, std::vector<double> th0,
             const std::vector<bool>& free, const std::vector<std::vector<double>>& starts, int max_eval, int max_polish_rounds) {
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
        p.range_low = sp[j].low, p.range_high = sp[j].high;
        out.push_back(p);
    }
    // the candidate's own parameters first, then the scales, then the relative changes
    std::rotate(out.begin(), out.begin() + 2 + m.S(), out.end());  // cand, scales, relative changes
    return out;
}

double nrmse(const std::vector<double>& y, const std::vector<double>& p, double peak, std::size_t from) {
    double s = 0;
    for (std::size_t i = from; i < y.size(); ++i) s += (y[i] - p[i]) * (y[i] - p[i]);
    return std::sqrt(s / std::max<std::size_t>(1, y.size() - std::min(from, y.size()))) / std::max(1e-300, peak);
}

CurveXY to_xy(const dem::Curve& c) {
    CurveXY o;
    o.x_mm = c.displacement_mm;
    o.force_N = c.force_N;
    for (auto& f : o.force_N) f = std::max(0.0, f);
    const double x0 = o.x_mm.empty() ? 0 : o.x_mm.front();
    for (auto& x : o.x_mm) x -= x0;
    return o;
}

}  // namespace diagnose::detail
