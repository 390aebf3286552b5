// calibrate diagnose --config C.toml --params P.toml --recording R.csv [--recording ...] --out DIR
// calibrate bench diagnose [--per-candidate N] [--null N] [--out-of-library N] [--seed S]
// Parses arguments and calls the diagnose library (diagnose/diagnose.hpp, diagnose/bundle.hpp).
#include "commands.hpp"

#include "calibrate/config.hpp"
#include "diagnose/bundle.hpp"
#include "diagnose/diagnose.hpp"

#include <dem/scenario.hpp>
#include <dem/simulation.hpp>
#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <sstream>

namespace {

struct Args {
    std::string config, params, out;
    std::vector<std::string> recordings, maps;
    std::vector<std::string> candidates;
    double speed = 0;
    bool no_rerun = false;
    int threads = 0;
};

void flatten(const toml::table& t, const std::string& prefix, std::map<std::string, std::string>& out) {
    for (const auto& [k, v] : t) {
        const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = v.as_table()) {
            flatten(*sub, key, out);
        } else {
            std::ostringstream s;
            if (const auto* st = v.as_string()) s << '"' << st->get() << '"';
            else if (const auto* d = v.as_floating_point()) s << fmt::format("{}", d->get());
            else if (const auto* i = v.as_integer()) s << i->get();
            else if (const auto* bo = v.as_boolean()) s << (bo->get() ? "true" : "false");
            else throw diagnose::RecordingError(fmt::format("parameter '{}': arrays and dates are not parameters", key));
            out[key] = s.str();
        }
    }
}

/// The parameter set, checked against the config: every key a factor or fixed key, values in range.
std::map<std::string, std::string> load_params(const std::string& path, const calibrate::Config& cfg) {
    std::ifstream f(path);
    if (!f) throw diagnose::RecordingError(fmt::format("{}: cannot open the parameter set", path));
    std::string first;
    std::getline(f, first);
    static const std::regex hdr(R"(^# Calibrated parameters: (.*) \(([^)]*)\)\s*$)");
    std::smatch m;
    if (std::regex_match(first, m, hdr) && m[1] != cfg.name)
        throw diagnose::RecordingError(fmt::format("{}:1: a parameter set for '{}', the config is '{}' ({}): a parameter set from another material?",
                                                   path, std::string(m[1]), cfg.name, cfg.path.string()));
    toml::table t;
    try {
        t = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        throw diagnose::RecordingError(fmt::format("{}:{}: {}", path, e.source().begin.line, e.description()));
    }
    std::map<std::string, std::string> kv;
    flatten(t, "", kv);
    for (const auto& [k, v] : kv) {
        const calibrate::FactorSpec* fs = nullptr;
        for (const auto& fc : cfg.factors)
            if (fc.key == k) fs = &fc;
        if (!fs && !cfg.fixed.count(k))
            throw diagnose::RecordingError(fmt::format("{}: key '{}' is neither a factor nor a fixed key of {}: a parameter set from another material "
                                                       "or config?", path, k, cfg.path.string()));
        if (fs) {
            const double x = std::stod(v);
            if (x < fs->low * (1 - 1e-9) || x > fs->high * (1 + 1e-9))
                throw diagnose::RecordingError(fmt::format("{}: '{}' = {} lies outside the config's range [{}, {}] {}: a parameter set from another "
                                                           "material?", path, k, v, fs->low, fs->high, fs->unit));
        }
    }
    for (const auto& fc : cfg.factors)
        if (!kv.count(fc.key))
            throw diagnose::RecordingError(fmt::format("{}: no value for the factor '{}' ({})", path, fc.name, fc.key));
    return kv;
}

diagnose::Simulator dem_simulator(const calibrate::Config& cfg, const std::map<std::string, std::string>& params, int threads, double* nominal) {
    std::vector<std::string> base;
    for (const auto& [k, v] : cfg.fixed) base.push_back(k + "=" + v);
    const dem::Scenario s0 = dem::load_scenario(cfg.scenario, base);
    int wi = -1;
    for (std::size_t i = 0; i < s0.walls.size(); ++i)
        if (s0.walls[i].measure) wi = static_cast<int>(i);
    if (wi < 0) throw diagnose::RecordingError(fmt::format("{}: the scenario has no measuring wall (measure = true)", cfg.scenario.string()));
    const auto vel = s0.walls[wi].spec.velocity;
    const double v0 = std::sqrt(vel.x * vel.x + vel.y * vel.y + vel.z * vel.z) * 60000.0;  // mm/min
    *nominal = v0;
    const std::string wname = s0.walls[wi].spec.name;
    auto scaled = [params](double a, double b) {
        std::map<std::string, std::string> p = params;
        for (auto& [k, v] : p) {
            const bool stiff = k.find("stiffness") != std::string::npos, strength = k.find("stress") != std::string::npos;
            if (stiff) v = fmt::format("{:.8g}", std::stod(v) * a / b);
            else if (strength) v = fmt::format("{:.8g}", std::stod(v) * a);
        }
        return p;
    };
    // The candidates' bond-law physics as dem_core's [bonds] options. The rate law's reference rate:
    // a bond at the reference speed deforms at about v / (2 r) (the blade's speed over one particle
    // diameter), so the slowest recording's speed gives the base strength.
    const double diameter_m = 2 * s0.particles.radius;
    auto physics_overrides = [diameter_m](const diagnose::Physics& physics) {
        std::vector<std::string> ov;
        for (const auto& [name, value] : physics) {
            if (name == "strength_weibull_modulus") ov.push_back(fmt::format("bonds.strength_weibull_modulus={:.8g}", value));
            else if (name == "softening_ratio") ov.push_back(fmt::format("bonds.softening_ratio={:.8g}", value));
            else if (name == "rate_sensitivity") ov.push_back(fmt::format("bonds.rate_sensitivity={:.8g}", value));
            else if (name == "reference_speed_mm_min") ov.push_back(fmt::format("bonds.reference_rate_per_s={:.8g}", value / 60000.0 / diameter_m));
            else throw diagnose::RecordingError("dem_core simulator: unknown physics '" + name + "'");
        }
        return ov;
    };
    diagnose::Simulator sim;
    sim.name = "dem_core: " + cfg.scenario.string();
    sim.run = [=](double speed, double a, double b, const diagnose::Physics& physics) {
        std::vector<std::string> ov = base;
        for (const auto& [k, v] : scaled(a, b)) ov.push_back(k + "=" + v);
        for (auto& o : physics_overrides(physics)) ov.push_back(std::move(o));
        const double f = speed / v0;
        ov.push_back(fmt::format("walls.{}.velocity_mm_min=[{},{},{}]", wname, vel.x * 60000 * f, vel.y * 60000 * f, vel.z * 60000 * f));
        // the whole travel: the recording's tail (friction, softening) is compared too
        ov.push_back("stop.force_drop_fraction=0");
        if (threads > 0) ov.push_back(fmt::format("simulation.threads={}", threads));
        return dem::run(dem::load_scenario(cfg.scenario, ov)).curve;
    };
    sim.corrected_parameters = [=](double a, double b, const diagnose::Physics& physics) {
        std::string t = fmt::format("# Corrected parameters: {} — calibrate diagnose (force scale {:.5g}, displacement scale {:.5g}: stiffnesses x a/b, "
                                    "strengths x a; other keys unchanged)\n", cfg.name, a, b);
        for (const auto& [k, v] : scaled(a, b)) t += k + " = " + v + "\n";
        if (!physics.empty()) t += "# the missing physics, as scenario keys (calibrate simulate --set KEY=VALUE)\n";
        for (const auto& o : physics_overrides(physics)) {
            const auto eq = o.find('=');
            t += o.substr(0, eq) + " = " + o.substr(eq + 1) + "\n";
        }
        return t;
    };
    return sim;
}

}  // namespace

void register_diagnose(CLI::App& app) {
    auto a = std::make_shared<Args>();
    CLI::App* sub = app.add_subcommand("diagnose", "Locate where a simulation and recordings differ, name the missing physics, refit");
    sub->add_option("--config", a->config, "Calibration config (TOML)")->required()->check(CLI::ExistingFile);
    sub->add_option("--params", a->params, "Parameter set (RUN_DIR/parameters.toml from calibrate run)")->required()->check(CLI::ExistingFile);
    sub->add_option("--recording", a->recordings, "Recording (CSV/TSV; repeat for several)")->required()->check(CLI::ExistingFile);
    sub->add_option("--out", a->out, "Output directory")->required();
    sub->add_option("--map", a->maps, "Column mapping ROLE=COLUMN[:UNIT], ROLE time|displacement|force (repeatable)");
    sub->add_option("--speed", a->speed, "Test speed of the recordings, mm/min (overrides their preamble)");
    sub->add_option("--candidates", a->candidates, "Candidates to test (default: all)")->delimiter(',');
    sub->add_option("--threads", a->threads, "DEM threads (0: the scenario's)");
    sub->add_flag("--no-rerun", a->no_rerun, "Skip the full after-simulation");
    sub->callback([a]() {
        const calibrate::Config cfg = calibrate::load_config(a->config);
        const auto params = load_params(a->params, cfg);
        diagnose::RecordingOptions ro;
        for (const auto& m : a->maps) ro.add_mapping(m);
        if (a->speed > 0) ro.speed_mm_min = a->speed;
        diagnose::Inputs in;
        for (const auto& r : a->recordings) in.recordings.push_back(diagnose::read_recording(r, ro));
        in.simulator = dem_simulator(cfg, params, a->threads, &in.nominal_speed_mm_min);
        diagnose::Options o;
        o.candidates = a->candidates;
        o.rerun = !a->no_rerun;
        const diagnose::Diagnosis d = diagnose::diagnose(o, in);
        d.write(a->out);
        fmt::print("{}", d.report());
        fmt::print("wrote {0}/diagnosis.json, {0}/parameters.toml, {0}/report/index.html\n", a->out);
    });

    CLI::App* bench = app.get_subcommand("bench");
    auto b = std::make_shared<diagnose::BenchOptions>();
    CLI::App* bd = bench->add_subcommand("diagnose", "Concealed-effect benchmark of calibrate diagnose (fibre-bundle stand-in recordings)");
    bd->add_option("--per-candidate", b->per_candidate, "Cases per candidate")->capture_default_str();
    bd->add_option("--null", b->null_cases, "Null cases (nothing concealed)")->capture_default_str();
    bd->add_option("--out-of-library", b->out_of_library, "Cases with an effect outside the library")->capture_default_str();
    bd->add_option("--seed", b->seed, "Seed")->capture_default_str();
    bd->add_option("--only", b->only, "One candidate only");
    bd->add_flag("--quick", b->quick, "Fewer fit starts");
    bd->callback([b]() { fmt::print("{}", diagnose::run_bench(*b).report()); });
}
