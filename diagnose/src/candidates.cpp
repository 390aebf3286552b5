// The physics-candidate registry: see diagnose/candidates.hpp.
#include "diagnose/candidates.hpp"

#include "diagnose/align.hpp"
#include "curve_integral.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace diagnose {

double weibull_cv(double m) {
    const double g1 = std::tgamma(1 + 1 / m), g2 = std::tgamma(1 + 2 / m);
    return std::sqrt(std::max(0.0, g2 / (g1 * g1) - 1));
}
double weibull_modulus_for_cv(double cv) {
    double lo = 0.3, hi = 500;  // cv decreases with m
    for (int i = 0; i < 100; ++i) {
        const double mid = std::sqrt(lo * hi);
        (weibull_cv(mid) > cv ? lo : hi) = mid;
    }
    return std::sqrt(lo * hi);
}

std::vector<double> smoothed(const std::vector<double>& x, const std::vector<double>& f, double h) {
    std::vector<double> out(f.size());
    std::size_t lo = 0, hi = 0;
    double sum = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
        while (hi < f.size() && x[hi] <= x[i] + h) sum += f[hi++];
        while (x[lo] < x[i] - h) sum -= f[lo++];
        out[i] = sum / static_cast<double>(hi - lo);
    }
    return out;
}

void series_element(CurveXY& c, const std::function<double(double)>& delta) {
    double xmax = -1e300;
    CurveXY out;
    for (std::size_t i = 0; i < c.x_mm.size(); ++i) {
        const double x = c.x_mm[i] + delta(c.force_N[i]);
        if (x > xmax) {
            out.x_mm.push_back(x);
            out.force_N.push_back(c.force_N[i]);
            xmax = x;
        } else if (!out.force_N.empty()) {
            // the machine cannot go back: the force drops at the travel it has reached
            out.force_N.back() = std::min(out.force_N.back(), c.force_N[i]);
        }
    }
    c = std::move(out);
}

void measured_series_element(CurveXY& c, const std::function<double(double)>& delta) {
    const std::size_t n = c.x_mm.size();
    if (n < 3) {
        series_element(c, delta);
        return;
    }
    // 1. The mapping x' = x + delta(F) along the machine's monotone travel. Where the travel would
    //    go back (a snap-back) the specimen passes the states in between at once: the force drops at
    //    the travel reached, to the force where the curve crosses that travel again. Each point
    //    carries how much of the specimen's travel the chain squeezed into its segment (0 where
    //    the mapping does not compress, 1 at a collapse).
    CurveXY m;
    std::vector<double> squeeze;
    double reached = -std::numeric_limits<double>::infinity();
    std::size_t last = 0;  // the last input point that advanced the travel
    for (std::size_t i = 0; i < n; ++i) {
        const double x = c.x_mm[i] + delta(c.force_N[i]);
        if (!(x > reached)) continue;
        if (!m.x_mm.empty() && i > last + 1) {
            const double xp = c.x_mm[i - 1] + delta(c.force_N[i - 1]);
            const double t = std::clamp((reached - xp) / (x - xp), 0.0, 1.0);
            m.x_mm.push_back(std::nextafter(reached, std::numeric_limits<double>::infinity()));
            m.force_N.push_back(c.force_N[i - 1] + t * (c.force_N[i] - c.force_N[i - 1]));
            squeeze.back() = 1.0;
            squeeze.push_back(1.0);
        }
        const double sq = m.x_mm.empty() ? 0.0 : std::clamp(1.0 - (x - reached) / (c.x_mm[i] - c.x_mm[last]), 0.0, 1.0);
        if (!squeeze.empty()) squeeze.back() = std::max(squeeze.back(), sq);
        m.x_mm.push_back(x);
        m.force_N.push_back(c.force_N[i]);
        squeeze.push_back(sq);
        reached = x;
        last = i;
    }
    // 2. Back onto the curve's own cells (the input grid, continued at its last spacing to the
    //    mapped travel's end). A simulated force is a cell mean (the load cell's filter, and the
    //    stand-in's output: diagnose/bundle.cpp), so a drop within a cell shows as that cell's mean,
    //    not as a vertical step: where the chain squeezed travel, each cell takes the mean of the
    //    mapped curve over its width, weighted by the squeeze within one cell of it. Elsewhere the
    //    mapped curve is read at the cell's centre, so with delta = 0 the curve is returned as it
    //    was. (Without step 2 the model's snap-back differed from a cell-averaged recording of the
    //    same physics by up to 18 N within 0.02 mm: docs/DIAGNOSE.md, "Where each candidate's
    //    physics lives".)
    std::vector<double> grid = c.x_mm;
    const double last_step = grid[n - 1] - grid[n - 2];
    if (last_step > 0)
        while (grid.back() < m.x_mm.back()) grid.push_back(grid.back() + last_step);
    const detail::PiecewiseLinearIntegral area(m.x_mm, m.force_N);  // the mapped curve's integral, for its cell means
    const std::vector<double> at_centre = interpolate(m.x_mm, m.force_N, grid);
    CurveXY out;
    out.x_mm = grid;
    out.force_N = at_centre;
    for (std::size_t j = 0; j < m.x_mm.size(); ++j) {
        if (!(squeeze[j] > 0)) continue;
        const auto lo = std::lower_bound(grid.begin(), grid.end(), m.x_mm[j] - 2 * last_step);
        for (auto it = lo; it != grid.end() && *it <= m.x_mm[j] + 2 * last_step; ++it) {
            const std::size_t k = it - grid.begin();
            const double h = k == 0 ? grid[1] - grid[0] : k + 1 == grid.size() ? grid[k] - grid[k - 1] : 0.5 * (grid[k + 1] - grid[k - 1]);
            if (std::abs(m.x_mm[j] - grid[k]) > h) continue;
            const double mean = (area.to(grid[k] + h / 2) - area.to(grid[k] - h / 2)) / h;
            // the largest squeeze within a cell decides; several squeezed points near one cell give the same mean
            const double w = squeeze[j];
            const double blended = at_centre[k] + w * (mean - at_centre[k]);
            if (std::abs(blended - at_centre[k]) > std::abs(out.force_N[k] - at_centre[k])) out.force_N[k] = blended;
        }
    }
    c = std::move(out);
}

namespace {

std::vector<Candidate> make_registry() {
    std::vector<Candidate> r;
    {
        Candidate c;
        c.name = "machine_compliance";
        c.description = "series compliance of frame, fixture and load cell: the crosshead travel includes C x F of elastic machine deflection";
        c.acts_on = "measurement chain";
        c.signature = "recording below the simulation in the elastic rise and approach to peak (softer apparent slope, peak later); steeper drop";
        c.parameters = {{"compliance_mm_per_N", "mm/N", "series compliance", 0.0, 0.05, 0.005}};
        c.stage = 2;
        c.apply = [](CurveXY& cv, const double* p, double) {
            const double C = p[0];
            measured_series_element(cv, [C](double f) { return C * std::max(0.0, f); });
        };
        r.push_back(c);
    }
    {
        Candidate c;
        c.name = "seating_offset";
        c.description = "slack and toe before full contact: a seating layer (fixture play, flattening of the specimen where it is held) that closes as s (1 - exp(-F/F_t))";
        c.acts_on = "measurement chain";
        c.signature = "recording below the simulation in seating/toe and early elastic rise (a toe), the same slope afterwards shifted by the slack";
        c.parameters = {{"toe_mm", "mm", "travel taken up by the seating layer", 0.0, 3.0, 0.2},
                        {"toe_force_N", "N", "force scale over which it closes", 0.05, 20.0, 2.0, 0.25}};
        c.stage = 2;
        c.apply = [](CurveXY& cv, const double* p, double) {
            const double s = p[0], ft = p[1];
            measured_series_element(cv, [s, ft](double f) { return s * (1 - std::exp(-std::max(0.0, f) / ft)); });
        };
        r.push_back(c);
    }
    {
        Candidate c;
        c.name = "blade_friction";
        c.description = "specimen-blade friction on the faces of a blade or tool that moves along them, carried by the load cell (a cut or a shear; not a platen test): mu times the side force, which follows the largest cut force so far (its envelope)";
        c.acts_on = "measurement chain";
        c.signature = "recording above the simulation, growing with the force and persisting after the peak (post-peak drop and tail)";
        c.parameters = {{"friction_coefficient", "-", "effective friction coefficient (mu x side-force ratio)", 0.0, 0.5, 0.1}};
        c.stage = 1;
        c.apply = [](CurveXY& cv, const double* p, double) {
            // the side force follows the cut force's envelope, not the single bond-break spikes of
            // a simulated curve: the running maximum of the force averaged over +-3 % of the peak travel
            if (cv.force_N.empty()) return;
            const std::size_t ip = std::max_element(cv.force_N.begin(), cv.force_N.end()) - cv.force_N.begin();
            const std::vector<double> env = smoothed(cv.x_mm, cv.force_N, 0.03 * std::max(1e-9, cv.x_mm[ip]));
            double run = 0;
            for (std::size_t i = 0; i < env.size(); ++i) {
                run = std::max(run, env[i]);
                cv.force_N[i] += p[0] * run;
            }
        };
        r.push_back(c);
    }
    {
        Candidate c;
        c.name = "rate_dependence";
        c.description = "rate-dependent bond strength: critical stresses x (1 + beta log10(rate / reference rate)), the log-linear strength-rate "
                        "law of biological materials; reference = the slowest recording's speed";
        c.acts_on = "bond law (engine)";
        c.signature = "peak and post-peak differ between test speeds in proportion to log10 of the speed ratio; the elastic rise unchanged";
        c.parameters = {{"rate_sensitivity", "1/decade", "strength gain per decade of deformation rate", 0.0, 0.6, 0.1}};
        c.needs_two_speeds = true;
        // the calibrated strength is the strength at the calibration's speed: the law is normalised there
        c.engine = [](const double* p, double slowest, double calibrated) {
            const double gain = 1 + p[0] * std::log10(std::max(calibrated, slowest) / slowest);
            return Physics{{"rate_sensitivity", p[0]}, {"reference_speed_mm_min", slowest}, {"strength_scale", 1 / gain}};
        };
        r.push_back(c);
    }
    {
        Candidate c;
        c.name = "bond_softening";
        c.description = "progressive bond failure: past its strength a bond softens linearly to zero while its deformation grows by w times the "
                        "deformation at the strength (fracture energy (1 + w) x the brittle bond's)";
        c.acts_on = "bond law (engine)";
        c.signature = "recording above the simulation in the post-peak drop (a slower, longer drop) and at the peak; the rise unchanged";
        c.parameters = {{"softening_ratio", "-", "softening deformation / deformation at the strength", 0.0, 4.0, 0.5}};
        c.engine = [](const double* p, double, double) { return Physics{{"softening_ratio", p[0]}}; };
        r.push_back(c);
    }
    {
        Candidate c;
        c.name = "strength_heterogeneity";
        c.description = "Weibull-distributed bond strength (mean kept): weak bonds break early, strong ones late";
        c.acts_on = "bond law (engine)";
        c.signature = "recording below the simulation at the approach to peak (a rounded, lower peak), above it in the drop (a spread-out failure)";
        c.parameters = {{"strength_cv", "-", "coefficient of variation of the bond strength (the engine's Weibull modulus m from it)", 0.0, 0.8, 0.2}};
        c.engine = [](const double* p, double, double) {
            return Physics{{"strength_weibull_modulus", p[0] > 1e-4 ? weibull_modulus_for_cv(p[0]) : 0.0}};
        };
        r.push_back(c);
    }
    return r;
}

}  // namespace

double upper_bound(const ParameterSpec& p, double smallest_peak_N) {
    return p.high_per_peak > 0 && smallest_peak_N > 0 ? std::max(p.low, p.high_per_peak * smallest_peak_N) : p.high;
}

std::string unphysical(const ParameterSpec& p, double value) {
    if (!std::isfinite(value)) return "it must be finite";
    if (value < 0 || (p.low > 0 && value <= 0)) return fmt::format("it must be {} 0", p.low > 0 ? "above" : "at least");
    return "";
}

const std::vector<Candidate>& registry() {
    static const std::vector<Candidate> r = make_registry();
    return r;
}

const Candidate& candidate(const std::string& name) {
    for (const auto& c : registry())
        if (c.name == name) return c;
    std::string names;
    for (const auto& c : registry()) names += (names.empty() ? "" : ", ") + c.name;
    throw std::invalid_argument("unknown candidate '" + name + "' (known: " + names + ")");
}

std::vector<Candidate> registry_with(const std::vector<RangeOverride>& ranges) {
    std::vector<Candidate> library = registry();
    std::vector<std::string> seen;
    for (const auto& r : ranges) {
        const std::string key = r.candidate + "." + r.parameter;
        auto bad = [&](const std::string& what) { return std::invalid_argument(fmt::format("{}: range '{}': {}", r.where, key, what)); };
        const auto c = std::find_if(library.begin(), library.end(), [&](const Candidate& x) { return x.name == r.candidate; });
        if (c == library.end()) {
            std::vector<std::string> names;
            for (const auto& x : library) names.push_back(x.name);
            throw bad(fmt::format("no candidate '{}' (known: {})", r.candidate, fmt::join(names, ", ")));
        }
        const auto p = std::find_if(c->parameters.begin(), c->parameters.end(), [&](const ParameterSpec& x) { return x.name == r.parameter; });
        if (p == c->parameters.end()) {
            std::vector<std::string> names;
            for (const auto& x : c->parameters) names.push_back(x.name);
            throw bad(fmt::format("{} has no parameter '{}' (its parameters: {})", r.candidate, r.parameter, fmt::join(names, ", ")));
        }
        if (std::find(seen.begin(), seen.end(), key) != seen.end()) throw bad("given twice");
        seen.push_back(key);
        if (!std::isfinite(r.low) || !std::isfinite(r.high) || !(r.low < r.high))
            throw bad(fmt::format("[{}, {}] is not a range (low < high, both finite)", r.low, r.high));
        // physical floors: no negative compliance, toe, friction, rate gain, softening or spread;
        // where the registry's own range starts above 0 (the force a seating layer closes over,
        // which divides), above 0
        const ParameterSpec& own = registry()[c - library.begin()].parameters[p - c->parameters.begin()];
        if (const std::string why = unphysical(own, r.low); !why.empty())
            throw bad(fmt::format("the low end {} {} is not physical: {}", r.low, own.unit, why));
        p->low = r.low;
        p->high = r.high;
        p->high_per_peak = 0;
        p->default_value = std::clamp(p->default_value, r.low, r.high);
    }
    return library;
}

}  // namespace diagnose
