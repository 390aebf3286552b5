// dem_core as the diagnosis's simulator for a calibration config (diagnose/dem_simulator.hpp).
#include "diagnose/dem_simulator.hpp"

#include "calibrate/config.hpp"
#include "calibrate/parameter_set.hpp"
#include "calibrate/store.hpp"
#include "diagnose/recording.hpp"
#include "doe/csv.hpp"

#include <dem/scenario.hpp>
#include <dem/simulation.hpp>
#include <dem/version.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <set>

namespace diagnose {

namespace {

/// The bond-law candidates' physics as dem_core [bonds] keys: what the simulator sets for them, and
/// what a corrected set may not carry back into --params. (The rate law's reference speed, mm/min,
/// is set as a rate per second, converted in dem_simulator.)
struct BondLawKey {
    const char* physics;
    const char* key;
};
constexpr BondLawKey bond_law_keys[] = {{"strength_weibull_modulus", "bonds.strength_weibull_modulus"},
                                        {"softening_ratio", "bonds.softening_ratio"},
                                        {"rate_sensitivity", "bonds.rate_sensitivity"},
                                        {"reference_speed_mm_min", "bonds.reference_rate_per_s"}};

const BondLawKey* bond_law_key_for(const std::string& physics) {
    for (const auto& b : bond_law_keys)
        if (physics == b.physics) return &b;
    return nullptr;
}

/// Two values of a key as TOML text, the same where they read as the same numbers (16 and 16.0,
/// [4.0, 0.0, 8.0] and [ 4, 0, 8 ]), else where their text without blanks is the same.
bool same_value(const std::string& a, const std::string& b) {
    auto strip = [](std::string t) {
        std::erase_if(t, [](char c) { return c == ' ' || c == '\t'; });
        return t;
    };
    auto number = [](const std::string& t) -> std::optional<double> {
        try {
            std::size_t used = 0;
            const double v = std::stod(t, &used);
            if (used == t.size()) return v;
        } catch (const std::exception&) {
        }
        return std::nullopt;
    };
    const std::string x = strip(a), y = strip(b);
    if (x.size() > 1 && y.size() > 1 && x.front() == '[' && y.front() == '[' && x.back() == ']' && y.back() == ']') {
        const auto xs = doe::split_list(x.substr(1, x.size() - 2)), ys = doe::split_list(y.substr(1, y.size() - 2));
        if (xs.size() != ys.size()) return false;
        for (std::size_t i = 0; i < xs.size(); ++i)
            if (!same_value(xs[i], ys[i])) return false;
        return true;
    }
    const auto u = number(x), v = number(y);
    if (u && v) return *u == *v || std::abs(*u - *v) <= 1e-12 * std::max(std::abs(*u), std::abs(*v));
    return x == y;
}

/// The summary.json of the `calibrate run` that wrote the set at `path` (RUN_DIR/parameters.toml),
/// where it names this config, ran its present text (`config_fnv1a`; a summary of an earlier
/// version, without it, is taken on the path alone) and gives the set's factor values: its
/// path, else empty. A set moved away from its run, edited, written by a run of another config
/// file, or by a run of this config before it was edited (any edit: a comment too) is not
/// recognised; `why_not` says so for the last (where given). The scenario's text is not compared:
/// the set's values, not the scenario, are what the decade check is about.
std::string this_configs_run(const std::string& path, const calibrate::Config& cfg, const std::map<std::string, std::string>& kv,
                             std::string* why_not = nullptr) {
    namespace fs = std::filesystem;
    const fs::path summary = fs::path(path).parent_path() / "summary.json";
    std::error_code ec;
    if (!fs::is_regular_file(summary, ec)) return {};
    try {
        std::ifstream in(summary);
        const auto j = nlohmann::json::parse(in);
        const fs::path ran = j.at("config").get<std::string>();
        if (!fs::equivalent(ran, cfg.path, ec) || ec) return {};
        if (j.contains("config_fnv1a") && j.at("config_fnv1a").get<std::string>() != fmt::format("{:016x}", calibrate::fnv1a64(cfg.text))) {
            if (why_not)
                *why_not = fmt::format(" The run beside it ({}) ran {} as it was before an edit: its set is judged as any other.",
                                       summary.string(), cfg.path.string());
            return {};
        }
        for (const auto& f : cfg.factors) {
            const auto it = kv.find(f.key);
            const auto& p = j.at("parameters").at(f.name);
            if (it == kv.end() || p.at("key").get<std::string>() != f.key) return {};
            const double written = p.at("value").get<double>();
            if (!same_value(it->second, fmt::format("{}", written))) return {};
        }
    } catch (const std::exception&) {
        return {};  // not a summary of this kind: the set is judged on its own
    }
    return summary.string();
}

}  // namespace

std::map<std::string, std::string> read_calibrated_parameters(const std::string& path, const calibrate::Config& cfg,
                                                              std::vector<std::string>* notes) {
    std::ifstream f(path);
    if (!f) throw RecordingError(fmt::format("{}: cannot open the parameter set", path));
    std::string first;
    std::getline(f, first);
    if (!first.empty() && first.back() == '\r') first.pop_back();  // a set saved with CR LF line ends
    static const std::regex hdr(R"(^# Calibrated parameters: (.*) \(([^)]*)\)\s*$)");
    // the header of a diagnosis's own corrected set (DIR/parameters.toml, written below)
    static const std::regex corrected_hdr(R"(^# Corrected parameters: (.*) — calibrate diagnose .*$)");
    std::smatch m;
    const bool corrected = std::regex_match(first, m, corrected_hdr);
    if ((corrected || std::regex_match(first, m, hdr)) && m[1] != cfg.name)
        throw RecordingError(fmt::format("{}:1: a parameter set for '{}', the config is '{}' ({}): a parameter set from another material?",
                                         path, std::string(m[1]), cfg.name, cfg.path.string()));
    // the bond-law physics a diagnosis writes into its corrected set: the candidates add it to the
    // model as given, so it cannot be part of it
    auto diagnosed_physics = [](const std::string& key) {
        for (const auto& b : bond_law_keys)
            if (key == b.key) return true;
        return false;
    };
    std::map<std::string, std::string> kv;
    std::map<std::string, long> line;
    for (const auto& p : calibrate::read_parameter_set(path)) kv[p.key] = p.value, line[p.key] = p.line;
    std::string not_own;
    const std::string own_run = this_configs_run(path, cfg, kv, &not_own);
    for (const auto& [k, v] : kv) {
        // a [fixed] key at another value than the config's: the set's value would be simulated
        // (the straw's length, the blade's position of another config), not the config's
        if (const auto f = cfg.fixed.find(k); f != cfg.fixed.end() && !same_value(v, f->second)) {
            const auto at = cfg.fixed_where.find(k);
            throw RecordingError(fmt::format("{}:{}: '{}' = {}, but the config fixes it at {} ({}): a parameter set from another config?",
                                             path, line[k], k, v, f->second, at != cfg.fixed_where.end() ? at->second : cfg.path.string()));
        }
        const calibrate::FactorSpec* fs = nullptr;
        for (const auto& fc : cfg.factors)
            if (fc.key == k) fs = &fc;
        if (!fs && !cfg.fixed.count(k) && diagnosed_physics(k))
            throw RecordingError(fmt::format(
                "{}:{}: '{}' is physics {}: diagnose tests each candidate against the model without it. Give the calibrated set the "
                "diagnosis started from (RUN_DIR/parameters.toml), or, to diagnose the model with it, fix the key in the config's [fixed] "
                "table; `calibrate simulate SCENARIO --params {}` simulates this set as it is",
                path, line[k], k, corrected ? "a diagnosis added (this is calibrate diagnose's corrected set)" : "that the candidates add",
                path));
        if (!fs && !cfg.fixed.count(k))
            throw RecordingError(fmt::format("{}:{}: key '{}' is neither a factor nor a fixed key of {}: a parameter set from another material "
                                             "or config?", path, line[k], k, cfg.path.string()));
        if (fs) {
            double x = 0;
            try {
                x = std::stod(v);
            } catch (const std::exception&) {
                throw RecordingError(fmt::format("{}:{}: factor '{}' = {} is not a number", path, line[k], k, v));
            }
            // The steepest path of `calibrate run` may leave the screening range, and its solve
            // then lies outside it (examples/soil_aggregate): such a set is this config's own. A
            // value more than a decade beyond the range is taken for another material's, before it
            // is simulated at length; one nearer is left to the diagnosis's own check of the forces
            // (a recorded peak more than 5 times the simulation's, or under a fifth), as the soil's
            // stiffness against the straw's range is (3e9 against [1e10, 9e10] N/m3).
            // (A decade of the bounds for a positive range; for one that reaches 0 or below, nine
            // widths beyond either end.)
            const double slack = 1e-9 * std::max(std::abs(fs->low), std::abs(fs->high));
            const bool outside = x < fs->low - slack || x > fs->high + slack;
            const double width = fs->high - fs->low;
            const bool far = fs->low > 0 ? x < fs->low / 10 || x > fs->high * 10 : x < fs->low - 9 * width || x > fs->high + 9 * width;
            // the config's own hold for a screened-out factor, or a run of this config that wrote the
            // set (its summary.json beside it): wherever they lie, they are this config's values
            const bool held = fs->hold && same_value(v, fmt::format("{}", *fs->hold));
            if (outside && far && !held && own_run.empty())
                throw RecordingError(fmt::format("{}:{}: '{}' = {:.6g} lies more than a decade outside the config's range [{:.6g}, {:.6g}] {}: a "
                                                 "parameter set from another material? (A set in the run directory of this config's "
                                                 "`calibrate run`, beside its summary.json, is read wherever its values lie.){}",
                                                 path, line[k], k, x, fs->low, fs->high, fs->unit, not_own));
            if (outside && notes)
                notes->push_back(fmt::format("{}:{}: '{}' = {:.6g} lies outside the config's range [{:.6g}, {:.6g}] {}, {}: simulated as given",
                                             path, line[k], k, x, fs->low, fs->high, fs->unit,
                                             held ? "the value the config holds it at when screening drops it"
                                             : !own_run.empty() ? "where the calibration that wrote the set (" + own_run + ") ended"
                                                                : "where a calibration's steepest path may end"));
        }
    }
    for (const auto& fc : cfg.factors)
        if (!kv.count(fc.key))
            throw RecordingError(fmt::format("{}: no value for the factor '{}' ({})", path, fc.name, fc.key));
    return kv;
}

namespace {

/// What determines a dem_core run of the diagnosis besides its own arguments: the engine, the
/// scenario's text and the geometry files it names (`s`: the scenario loaded with the fixed keys),
/// the config's fixed keys and seed key, the parameter set, the threads. The name of the runs kept
/// for a rerun (diagnose/simulation_store.hpp).
std::string dem_identity(const calibrate::Config& cfg, const dem::Scenario& s, const std::map<std::string, std::string>& params, int threads) {
    std::string t = fmt::format("engine {}\nscenario {}\n{}\n", dem::engine_version(), cfg.scenario.string(), doe::read_file_text(cfg.scenario));
    if (!s.particles.stl.empty()) t += "particles.stl\n" + doe::read_file_text(s.particles.stl) + "\n";
    for (const auto& w : s.walls)
        if (!w.stl.empty()) t += "wall stl " + w.stl.string() + "\n" + doe::read_file_text(w.stl) + "\n";
    for (const auto& [k, v] : cfg.fixed) t += "fixed " + k + "=" + v + "\n";
    t += "seed_key " + cfg.noise.seed_key + "\n";
    for (const auto& [k, v] : params) t += "param " + k + "=" + v + "\n";
    t += fmt::format("threads {}\n", threads);
    return t;
}

}  // namespace

DemSimulator dem_simulator(const calibrate::Config& cfg, const std::map<std::string, std::string>& params, int threads) {
    DemSimulator out;
    std::vector<std::string> base;
    for (const auto& [k, v] : cfg.fixed) base.push_back(k + "=" + v);
    const dem::Scenario s0 = dem::load_scenario(cfg.scenario, base, "set by the config");
    // the test's speed is the driving wall's: the measured one, or the crosshead where the load
    // cell sits under a fixed support, or the first moving wall where none is marked (dem::travel_wall,
    // as dem_core's curve follows it)
    const int wi = dem::travel_wall(s0);
    if (wi < 0) throw RecordingError(fmt::format("{}: no wall of the scenario moves (velocity_mm_min): no test speed to simulate the recordings at", cfg.scenario.string()));
    const auto vel = s0.walls[wi].spec.velocity;
    const double v0 = std::sqrt(vel.x * vel.x + vel.y * vel.y + vel.z * vel.z) * 60000.0;  // mm/min
    out.nominal_speed_mm_min = v0;
    out.identity = dem_identity(cfg, s0, params, threads);
    const double speed_scale0 = s0.sim.speed_scale;
    const std::string wname = s0.walls[wi].spec.name;
    // a and b stand for the first stiffness and the first strength factor; the other factors (the
    // tangential stiffness, the bond radius, ...) move through their sensitivities
    std::vector<std::string> sens;
    bool have_stiffness = false, have_strength = false;
    for (const auto& fc : cfg.factors) {
        const bool stiff = fc.key.find("stiffness") != std::string::npos, strength = fc.key.find("stress") != std::string::npos;
        if (stiff && !have_stiffness) have_stiffness = true;
        else if (strength && !have_strength) have_strength = true;
        else sens.push_back(fc.key);
    }
    // Only the factors scale: a [fixed] stiffness or strength is the config's, as one set only in the
    // scenario is (neither follows the similarity), and a corrected set given back to --params must
    // hold the config's fixed values.
    std::set<std::string> factor_keys;
    for (const auto& fc : cfg.factors) factor_keys.insert(fc.key);
    auto scaled = [params, factor_keys](double a, double b, const Physics& physics) {
        std::map<std::string, std::string> p = params;
        for (auto& [k, v] : p) {
            if (!factor_keys.count(k)) continue;
            const bool stiff = k.find("stiffness") != std::string::npos, strength = k.find("stress") != std::string::npos;
            // a value that is not one number (a string, a flag) is passed as written
            double x = 0;
            std::size_t used = 0;
            try {
                x = std::stod(v, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used == 0 || used != v.size()) continue;
            const double given = x;
            if (stiff) x *= a / b;
            else if (strength) x *= a;
            for (const auto& [name, d] : physics) {
                if (name == k) x *= 1 + d;  // a sensitivity: this factor x (1 + d)
                if (name == "strength_scale" && strength) x *= d;
            }
            // a factor the correction leaves alone stays as written, to the digit
            if (x != given) v = fmt::format("{:.8g}", x);
        }
        return p;
    };
    // The candidates' bond-law physics as dem_core's [bonds] options. The rate law's reference rate:
    // a bond at the reference speed deforms at about v / (2 r) (the blade's speed over one particle
    // diameter), so the slowest recording's speed gives the base strength.
    const double diameter_m = 2 * s0.particles.radius;
    const std::string seed_key = cfg.noise.seed_key;
    auto physics_overrides = [diameter_m, params, seed_key](const Physics& physics) {
        std::vector<std::string> ov;
        for (const auto& [name, value] : physics) {
            if (const BondLawKey* b = bond_law_key_for(name))
                ov.push_back(fmt::format("{}={:.8g}", b->key, name == "reference_speed_mm_min" ? value / 60000.0 / diameter_m : value));
            else if (name == "travel_mm")
                ov.push_back(fmt::format("stop.travel_mm={:.8g}", value));  // the diagnosis's limit (Simulator::travel_limit)
            else if (name == "specimen") {
                // another specimen: the config's packing seed key (noise.seed_key) at a seed of its own
                if (seed_key.empty()) throw RecordingError("dem_core simulator: the config has no noise.seed_key: one specimen only");
                ov.push_back(fmt::format("{}={}", seed_key, 1000 + static_cast<long>(value)));
            } else if (name != "strength_scale" && !params.count(name)) throw RecordingError("dem_core simulator: unknown physics '" + name + "'");
        }
        return ov;
    };
    Simulator sim;
    sim.name = "dem_core: " + cfg.scenario.string();
    sim.sensitivities = sens;
    // other specimens: other packings through the config's seed key, when the packing is seeded
    // (a random packing, or a lattice with jitter); a plain lattice makes one specimen only
    const bool seeded = s0.particles.packing == "random" || s0.particles.jitter_fraction > 0;
    sim.specimens = !seed_key.empty() && seeded ? 1000 : 0;
    sim.fine_structure = true;  // bonds break one by one, in an order a run at other parameters changes
    sim.travel_limit = true;    // stop.travel_mm
    sim.run = [=](double speed, double a, double b, const Physics& physics) {
        std::vector<std::string> ov = base;
        for (const auto& [k, v] : scaled(a, b, physics)) ov.push_back(k + "=" + v);
        for (auto& o : physics_overrides(physics)) ov.push_back(std::move(o));
        // the recording's speed as the nominal one, and the speed scale changed with it so that the
        // simulated blade moves as fast as in the scenario (same cost, same inertia); rate-dependent
        // terms see the physical rate
        const double f = speed / v0;
        ov.push_back(fmt::format("walls.{}.velocity_mm_min=[{},{},{}]", wname, vel.x * 60000 * f, vel.y * 60000 * f, vel.z * 60000 * f));
        ov.push_back(fmt::format("simulation.speed_scale={:.10g}", speed_scale0 / f));
        // the whole travel, or the diagnosis's limit: the recording's tail (friction, softening) is
        // compared too
        ov.push_back("stop.force_drop_fraction=0");
        if (threads > 0) ov.push_back(fmt::format("simulation.threads={}", threads));
        return dem::run(dem::load_scenario(cfg.scenario, ov, "set by the diagnosis")).curve;
    };
    sim.corrected_parameters = [=](double a, double b, const Physics& physics) {
        std::string t = fmt::format("# Corrected parameters: {} — calibrate diagnose (force scale {:.5g}, displacement scale {:.5g}: stiffnesses x a/b, "
                                    "strengths x a; further factors by their fitted relative changes)\n", cfg.name, a, b);
        for (const auto& [k, v] : scaled(a, b, physics)) t += k + " = " + v + "\n";
        const auto extra = physics_overrides(physics);
        if (!extra.empty()) t += "# the missing physics, as scenario keys (calibrate simulate --set KEY=VALUE)\n";
        for (const auto& o : extra) {
            const auto eq = o.find('=');
            t += o.substr(0, eq) + " = " + o.substr(eq + 1) + "\n";
        }
        return t;
    };
    out.simulator = std::move(sim);
    return out;
}

std::vector<RangeOverride> candidate_ranges(const calibrate::Config& cfg, const std::vector<std::string>& given) {
    std::vector<RangeOverride> out;
    for (const auto& r : cfg.diagnose.ranges) out.push_back({r.candidate, r.parameter, r.low, r.high, r.where});
    static const std::regex form(R"(^\s*([A-Za-z_]+)\.([A-Za-z_]+)\s*=\s*([^:]+):([^:]+)$)");
    for (const auto& g : given) {
        std::smatch m;
        auto number = [](const std::string& t) -> std::optional<double> {
            std::size_t used = 0;
            try {
                const double v = std::stod(t, &used);
                if (t.find_first_not_of(" \t", used) == std::string::npos) return v;
            } catch (const std::exception&) {
            }
            return std::nullopt;
        };
        std::optional<double> low, high;
        if (std::regex_match(g, m, form)) low = number(m[3]), high = number(m[4]);
        if (!low || !high)
            throw RecordingError(fmt::format("--range '{}': expected CANDIDATE.PARAMETER=LOW:HIGH, e.g. machine_compliance.compliance_mm_per_N=0:0.2", g));
        for (const auto& r : out)
            if (r.candidate == m[1] && r.parameter == m[2] && r.where.starts_with("--range"))
                throw RecordingError(fmt::format("--range '{}': {}.{} is given twice", g, std::string(m[1]), std::string(m[2])));
        std::erase_if(out, [&](const RangeOverride& r) { return r.candidate == m[1] && r.parameter == m[2]; });
        out.push_back({m[1], m[2], *low, *high, fmt::format("--range {}", g)});
    }
    return out;
}

}  // namespace diagnose
