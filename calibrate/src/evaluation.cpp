// The two evaluators: the DEM (dem_core, when this build has it) and the closed-form stand-in.
#include "calibrate/evaluation.hpp"

#include "calibrate/command_evaluator.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#if __has_include(<dem/simulation.hpp>)
#include <dem/simulation.hpp>
#include <dem/version.hpp>
#define DEMCAL_EVALUATOR_HAS_DEM 1
#endif

namespace calibrate {

EvaluationResult evaluate_with_retries(const Evaluator& evaluator, const Evaluation& evaluation, int retries) {
    EvaluationResult r;
    const auto t0 = std::chrono::steady_clock::now();
    for (int a = 1; a <= 1 + retries; ++a) {
        try {
            r = evaluator.evaluate(evaluation);
            r.attempts = a;
            break;
        } catch (const std::exception& ex) {
            r = EvaluationResult{};
            r.ok = false;
            r.error = ex.what();
            r.attempts = a;
            if (interrupt_requested()) break;
        }
    }
    if (r.wall_time_s == 0.0)
        r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

std::atomic<bool>& interrupt_requested() {
    static std::atomic<bool> flag{false};
    return flag;
}

std::string exact_text(double value) {
    std::string s = fmt::format("{}", value);  // shortest text that reads back to the same double
    // TOML wants a float to look like one only for integers-as-floats; dem_core reads both.
    return s;
}

namespace {

/// Closed-form stand-in for a bonded-particle test: F = base * prod (x_i/ref_i)^p_i *
/// exp(-c * sum ln^2(x_i/ref_i)), each factor's reference its centre (geometric for log scale; a
/// log factor at exactly 0 is off and left out of both); packing noise is a multiplicative N(1, cv) factor drawn from the seed alone, so evaluations with
/// the same seed (common random numbers) share it. The curve is a quarter sine to the peak at
/// d_p = 1 mm * ref_1 / x_1, then a drop, so the initial slope (pi F / 2 d_p) and the energy
/// (2 F d_p / pi) carry information the peak does not.
class ModelEvaluator final : public Evaluator {
public:
    explicit ModelEvaluator(const Config& c) : spec_(c.evaluator), factors_(c.factors) {}

    std::string engine_version() const override {
        std::string v = fmt::format("model-1 base={} c={} cv={} fail={}", spec_.base, spec_.curvature, spec_.noise_cv,
                                    spec_.fail_above_N);
        for (const auto& [k, p] : spec_.exponents) v += fmt::format(" {}^{}", k, p);
        return v;
    }
    std::string scenario_text() const override { return ""; }

    EvaluationResult evaluate(const Evaluation& e) const override {
        if (spec_.delay_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(spec_.delay_ms));
        double log_force = std::log(spec_.base), sum_sq = 0.0, first_ratio = 1.0;
        for (std::size_t i = 0; i < factors_.size(); ++i) {
            const auto& f = factors_[i];
            const auto it = e.overrides.find(f.key);
            if (it == e.overrides.end()) throw std::runtime_error("model evaluator: no value for " + f.key);
            const double x = std::stod(it->second);
            const double ref = f.scale == doe::Scale::log ? std::sqrt(f.low * f.high) : 0.5 * (f.low + f.high);
            // a log factor at exactly 0 is switched off (a hold of 0, as the pipeline's steepest start
            // reads it): it acts on nothing
            if (x == 0 && f.scale == doe::Scale::log) continue;
            if (x <= 0) throw std::runtime_error(fmt::format("model evaluator: {} = {} is not positive", f.key, x));
            const double l = std::log(x / ref);
            if (i == 0) first_ratio = x / ref;
            const auto p = spec_.exponents.find(f.name);
            if (p != spec_.exponents.end()) log_force += p->second * l;
            sum_sq += l * l;
        }
        std::mt19937_64 rng(e.seed);
        std::normal_distribution<double> normal(0.0, 1.0);
        const double noise = 1.0 + spec_.noise_cv * normal(rng);
        const double force = std::exp(log_force - spec_.curvature * sum_sq) * noise;
        if (spec_.fail_above_N > 0 && force > spec_.fail_above_N)
            throw std::runtime_error(fmt::format("blow-up: force {:.4g} N exceeds the stand-in's limit {:.4g} N", force,
                                                 spec_.fail_above_N));
        const double dp = 1.0 / first_ratio;  // mm
        EvaluationResult r;
        r.ok = true;
        r.responses = {{"peak_force_N", force},
                       {"displacement_at_peak_mm", dp},
                       {"initial_slope_N_per_mm", M_PI * force / (2 * dp)},
                       {"energy_to_peak_J", 2 * force * dp / M_PI * 1e-3}};
        std::string csv = "displacement_mm,force_N\n";
        for (int k = 0; k <= 40; ++k) {
            const double d = 1.25 * dp * k / 40.0;
            const double fk = d <= dp ? force * std::sin(M_PI / 2 * d / dp) : force * (1 - 3.2 * (d / dp - 1));
            csv += fmt::format("{},{}\n", d, std::max(0.0, fk));
        }
        r.curve_csv = csv;
        return r;
    }

private:
    EvaluatorSpec spec_;
    std::vector<FactorSpec> factors_;
};

#ifdef DEMCAL_EVALUATOR_HAS_DEM
/// The DEM: the scenario text is read once; each evaluation parses it with its overrides (so a bad
/// override is reported with the scenario's key) and runs it single-threaded unless configured.
class DemEvaluator final : public Evaluator {
public:
    explicit DemEvaluator(const Config& c) : path_(c.scenario), threads_(c.evaluator.threads) {
        std::ifstream in(path_);
        if (!in) throw doe::InputError(fmt::format("cannot read scenario {}", path_.string()));
        std::stringstream s;
        s << in.rdbuf();
        text_ = s.str();
        // Fail early, with the scenario's own message, on a scenario or fixed value it rejects.
        std::vector<std::string> overrides;
        for (const auto& [k, v] : c.fixed) overrides.push_back(k + "=" + v);
        try {
            (void)dem::parse_scenario(text_, path_.string(), overrides, path_.parent_path(), "set by the config");
        } catch (const std::exception& e) {
            throw doe::InputError(e.what());
        }
    }
    // the release and a fingerprint of the engine's sources: a changed engine does not reuse stored results
    std::string engine_version() const override { return "dem_core-" + std::string(dem::engine_version()); }
    std::string scenario_text() const override { return text_; }

    EvaluationResult evaluate(const Evaluation& e) const override {
        std::vector<std::string> overrides;
        for (const auto& [k, v] : e.overrides) overrides.push_back(k + "=" + v);
        dem::Scenario s = dem::parse_scenario(text_, path_.string(), overrides, path_.parent_path(), "set by the evaluation");
        s.sim.threads = threads_;
        dem::RunOptions options;
        options.progress = [](const dem::Progress&) {
            if (interrupt_requested()) throw std::runtime_error("interrupted");
        };
        const dem::Result result = dem::run(s, options);
        EvaluationResult r;
        r.ok = true;
        // dem_core's own measures, which the engine's fingerprint (the store's key) covers; an
        // external code's curve gets calibrate::curve_responses, held equal to these by a test
        r.responses = {{"peak_force_N", result.curve.peak_force_N()},
                       {"displacement_at_peak_mm", result.curve.displacement_at_peak_mm()},
                       {"initial_slope_N_per_mm", result.curve.initial_slope_N_per_mm()},
                       {"energy_to_peak_J", result.curve.energy_to_peak_J()}};
        r.curve_csv = result.curve.to_csv();
        r.summary_json = result.summary.to_json();
        r.wall_time_s = result.summary.wall_time_s;
        return r;
    }

private:
    std::filesystem::path path_;
    std::string text_;
    int threads_;
};
#endif

}  // namespace

std::unique_ptr<Evaluator> make_evaluator(const Config& config) {
    if (config.evaluator.kind == "model") return std::make_unique<ModelEvaluator>(config);
    if (config.evaluator.kind == "command") return make_command_evaluator(config);
#ifdef DEMCAL_EVALUATOR_HAS_DEM
    return std::make_unique<DemEvaluator>(config);
#else
    throw doe::InputError(fmt::format("{}: evaluator.kind = \"dem\" needs dem_core, which this build does not have "
                                      "(configure with -DDEMCAL_WITH_DEM=ON)",
                                      config.path.string()));
#endif
}

}  // namespace calibrate
