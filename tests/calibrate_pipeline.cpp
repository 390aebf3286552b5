// calibrate run on the closed-form stand-in evaluator: config validation with line-accurate
// messages, the run store's keys and lock, the whole pipeline (screening keeps the factors the
// stand-in makes matter, verification meets 35.68 N), determinism across --jobs and reruns, and
// every bad input / fault of the issue with its message.
#include "calibrate/config.hpp"
#include "calibrate/evaluation.hpp"
#include "calibrate/pipeline.hpp"
#include "calibrate/store.hpp"
#include "doe/design.hpp"

#include "calibrate_support.hpp"

#if __has_include(<dem/version.hpp>)
#include <dem/version.hpp>
#endif
#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

using namespace support;
using calibrate::parse_config;

namespace {

std::string config_error(const std::string& text) {
    try {
        (void)parse_config(text, "cfg.toml");
    } catch (const doe::InputError& e) {
        return e.what();
    }
    return "(no error)";
}

calibrate::PipelineSummary run_model(const fs::path& out, const std::string& text, int jobs = 2) {
    const fs::path cfg = write_config(out.parent_path(), text, out.filename().string() + ".toml");
    calibrate::RunOptions o;
    o.out = out;
    o.jobs = jobs;
    o.quiet = true;
    o.write_report = false;
    return calibrate::run_pipeline(calibrate::load_config(cfg), o);
}

}  // namespace

TEST_CASE("config: the stand-in config reads with its factors, target and stages") {
    const auto c = parse_config(model_config(), "cfg.toml");
    CHECK(c.factors.size() == 5);
    CHECK(c.targets.at(0).value == doctest::Approx(35.68).epsilon(1e-12));  // the paper's measured force
    CHECK(c.factors.at(2).scale == doe::Scale::log);
    CHECK(c.screening.keep == 3);
    CHECK(c.fixed.at("bonds.formation_time_s") == "0");  // [fixed] nested keys flattened to dotted overrides
    CHECK(c.fixed_where.at("bonds.formation_time_s") == "cfg.toml:63");
    // Floats keep the text the user wrote (toml++ itself writes 0.050000000000000003) and stay floats.
    const auto f = parse_config(model_config({{"[fixed]\n", "[fixed]\n\"a.jitter\" = 0.05\n\"a.length_mm\" = 16.0\n\"a.v\" = [0.1, 2.0, 3]\n"}}),
                                "cfg.toml");
    CHECK(f.fixed.at("a.jitter") == "0.05");
    CHECK(f.fixed.at("a.length_mm") == "16.0");
    CHECK(f.fixed.at("a.v") == "[ 0.1, 2.0, 3 ]");
}

TEST_CASE("config: bad input names the file, the line and the key") {
    // Line numbers refer to tests/data/calibrate_model.toml, where `seed = 7` is line 5.
    CHECK(config_error(model_config({{"seed = 7", "seed = 7\nsede = 3"}})) == "cfg.toml:6: key 'calibration.sede': unknown key");
    CHECK(config_error(model_config({{"low = 0.35", "low = 0.80"}})).find("key 'factor[5].low': must be below high (0.7)") != std::string::npos);
    CHECK(config_error(model_config({{"value = 35.68\n", ""}})).find("key 'target[1].value': missing") != std::string::npos);
    CHECK(config_error(model_config({{"response = \"peak_force_N\"", "response = \"peak\""}}))
              .find("'peak' is not one of: peak_force_N") != std::string::npos);
    CHECK(config_error(model_config({{"kind = \"model\"", "kind = \"model\"\nscenario = \"nowhere.toml\""}}))
              .find("unknown key") != std::string::npos);  // scenario belongs in [calibration]
    CHECK(config_error(model_config({{"seed = 7", "seed = 7\nscenario = \"nowhere.toml\""}}))
              .find("key 'calibration.scenario': scenario file 'nowhere.toml' does not exist") != std::string::npos);
    CHECK(config_error(model_config({{"runs = 12", "runs = 16"}})).find("12, 20 or 24 runs") != std::string::npos);
    CHECK(config_error("[calibration\n").find("cfg.toml:1:") == 0);  // a TOML syntax error keeps its line
}

TEST_CASE("config: a misspelt top-level table is named at its line, before a required table is called missing") {
    // tests/data/calibrate_model.toml's [[target]] is on line 19.
    const std::string e = config_error(model_config({{"[[target]]", "[[targett]]"}}));
    CHECK(e.find("cfg.toml:19: unknown table [[targett]] (known: calibration, ") == 0);
    CHECK(config_error(model_config({{"[screening]", "[screen]"}})).find("unknown table [screen]") != std::string::npos);
    CHECK(config_error("verbose = true\n" + model_config()).find("cfg.toml:1: unknown key 'verbose'") == 0);
    // A DEM scenario given where a config belongs is named as one.
    CHECK(config_error("[simulation]\nspeed_scale = 1\n[stop]\ntravel_mm = 1\n")
              .find("cfg.toml: this is a DEM scenario (it has [simulation]), not a calibration config") == 0);
}

TEST_CASE("config: a unit that contradicts the response or the key's unit suffix is refused, not converted") {
    // Line numbers refer to tests/data/calibrate_model.toml: the target's unit is line 22, bond_radius's 58.
    CHECK(config_error(model_config({{"unit = \"N\"", "unit = \"kN\""}})) ==
          "cfg.toml:22: key 'target[1].unit': 'kN' is not the unit of peak_force_N (N); give the value in N");
    CHECK(config_error(model_config({{"unit = \"mm\"", "unit = \"m\""}})) ==
          "cfg.toml:58: key 'factor[5].unit': 'm' is not the unit of bonds.radius_mm (mm); give low and high in mm");
    CHECK(config_error(model_config({{"unit = \"Pa\"", "unit = \"MPa\""}}))
              .find("key 'factor[3].unit': 'MPa' is not the unit of bonds.critical_normal_stress_Pa (Pa)") != std::string::npos);
    CHECK(config_error(model_config({{"unit = \"N/m3\"", "unit = \"N/m\""}}))
              .find("'N/m' is not the unit of bonds.normal_stiffness_N_m3 (N/m3)") != std::string::npos);
    // The same unit spelt otherwise, a unit left out, and a key that states no unit are accepted.
    for (const char* spelling : {"N/m^3", "N m^-3"})
        CHECK(config_error(model_config({{"unit = \"N/m3\"", fmt::format("unit = \"{}\"", spelling)}})) == "(no error)");
    CHECK(config_error(model_config({{"unit = \"N\"\n", ""}})) == "(no error)");
    CHECK(config_error(model_config({{"response = \"peak_force_N\"\nvalue = 35.68\nunit = \"N\"",
                                      "response = \"initial_slope_N_per_mm\"\nvalue = 80\nunit = \"N/mm\""}})) == "(no error)");
    CHECK(config_error(model_config({{"key = \"bonds.radius_mm\"\nunit = \"mm\"", "key = \"bonds.radius\"\nunit = \"m\""}})) ==
          "(no error)");
    // Every example config still reads.
    for (const char* example : {"rice_straw/quick.toml", "rice_straw/calibration.toml", "soil_aggregate/calibration.toml",
                                "yade_beam/calibration.toml"}) {
        CAPTURE(example);
        CHECK_NOTHROW(calibrate::load_config(std::string(DEMCAL_SOURCE_DIR) + "/examples/" + example));
    }
}

TEST_CASE("config: [diagnose.ranges] read with where each was given, malformed ones refused by key") {
    const std::string ranges = "\n[diagnose.ranges.machine_compliance]\ncompliance_mm_per_N = [0, 0.2]\n[diagnose.ranges.seating_offset]\ntoe_mm = [0.0, 8]\n";
    const auto c = parse_config(model_config() + ranges, "cfg.toml");
    REQUIRE(c.diagnose.ranges.size() == 2);
    const auto& r = c.diagnose.ranges[0];
    CHECK(r.candidate == "machine_compliance");
    CHECK(r.parameter == "compliance_mm_per_N");
    CHECK(r.low == 0.0);
    CHECK(r.high == 0.2);
    const std::string base = model_config();
    const std::size_t lines_before = static_cast<std::size_t>(std::count(base.begin(), base.end(), '\n'));
    CHECK(r.where == fmt::format("cfg.toml:{}", lines_before + 3));
    CHECK(c.diagnose.ranges[1].high == 8.0);
    CHECK(config_error(model_config() + "\n[diagnose.ranges.machine_compliance]\ncompliance_mm_per_N = 0.2\n")
              .find("key 'diagnose.ranges.machine_compliance.compliance_mm_per_N': must be [low, high], two numbers") != std::string::npos);
    CHECK(config_error(model_config() + "\n[diagnose.ranges.machine_compliance]\ncompliance_mm_per_N = [0.2, 0.1]\n")
              .find("[0.2, 0.1] is not a range") != std::string::npos);
    CHECK(config_error(model_config() + "\n[diagnose]\nrange = 1\n").find("key 'diagnose.range': unknown key") != std::string::npos);
}

TEST_CASE("config: [diagnose] candidates read in order with where they were given, malformed lists refused by key") {
    const std::string base = model_config();
    const auto c = parse_config(base + "\n[diagnose]\ncandidates = [\"seating_offset\", \"machine_compliance\"]\n", "cfg.toml");
    CHECK(c.diagnose.candidates == std::vector<std::string>{"seating_offset", "machine_compliance"});
    const auto lines = std::count(base.begin(), base.end(), '\n');
    CHECK(c.diagnose.candidates_where == std::vector<std::string>{fmt::format("cfg.toml:{}", lines + 3), fmt::format("cfg.toml:{}", lines + 3)});
    // a list over several lines: each name's own line
    const auto multi = parse_config(base + "\n[diagnose]\ncandidates = [\n  \"seating_offset\",\n  \"machine_compliance\",\n]\n", "cfg.toml");
    CHECK(multi.diagnose.candidates_where == std::vector<std::string>{fmt::format("cfg.toml:{}", lines + 4), fmt::format("cfg.toml:{}", lines + 5)});
    CHECK(parse_config(base, "cfg.toml").diagnose.candidates.empty());  // none given: the command tests all
    for (const auto& [value, what] : std::vector<std::pair<std::string, std::string>>{
             {"\"machine_compliance\"", "must be a list of candidate names"},
             {"[]", "must be a list of candidate names"},
             {"[1]", "must be a list of candidate names (strings)"},
             {"[\"seating_offset\", \"seating_offset\"]", "'seating_offset' is listed twice"}})
        CHECK_MESSAGE(config_error(base + "\n[diagnose]\ncandidates = " + value + "\n").find("key 'diagnose.candidates': " + what) != std::string::npos,
                      value);
}

TEST_CASE("config: [diagnose] specimens read as the diagnosis's default count, a bad one refused at its line") {
    const std::string base = model_config();
    CHECK_FALSE(parse_config(base, "cfg.toml").diagnose.specimens.has_value());  // unset: the diagnosis's own default
    const auto c = parse_config(base + "\n[diagnose]\nspecimens = 16\n", "cfg.toml");
    REQUIRE(c.diagnose.specimens.has_value());
    CHECK(*c.diagnose.specimens == 16);
    CHECK(*parse_config(base + "\n[diagnose]\nspecimens = 0\n", "cfg.toml").diagnose.specimens == 0);  // 0: the noise alone
    const auto lines = std::count(base.begin(), base.end(), '\n');
    for (const auto& [value, what] : std::vector<std::pair<std::string, std::string>>{{"-1", "must be >= 0"}, {"4.5", "must be an integer"},
                                                                                       {"\"4\"", "must be an integer"}}) {
        const std::string e = config_error(base + "\n[diagnose]\nspecimens = " + value + "\n");
        CHECK_MESSAGE(e.find(fmt::format("cfg.toml:{}", lines + 3)) != std::string::npos, e);
        CHECK_MESSAGE(e.find("key 'diagnose.specimens': " + what) != std::string::npos, e);
    }
    // the specimen-null rule: off unless the config turns it on
    CHECK_FALSE(parse_config(base, "cfg.toml").diagnose.specimen_null_rule);
    CHECK(parse_config(base + "\n[diagnose]\nspecimens = 16\nspecimen_null_rule = true\n", "cfg.toml").diagnose.specimen_null_rule);
    const std::string e = config_error(base + "\n[diagnose]\nspecimen_null_rule = 1\n");
    CHECK_MESSAGE(e.find(fmt::format("cfg.toml:{}", lines + 3)) != std::string::npos, e);
    CHECK_MESSAGE(e.find("key 'diagnose.specimen_null_rule'") != std::string::npos, e);
}

TEST_CASE("store: FNV-1a test vectors and stable, order-independent keys") {
    // Reference values of the FNV-1a 64-bit hash (Fowler–Noll–Vo test suite).
    CHECK(calibrate::fnv1a64("") == 0xcbf29ce484222325ULL);
    CHECK(calibrate::fnv1a64("a") == 0xaf63dc4c8601ec8cULL);
    CHECK(calibrate::fnv1a64("foobar") == 0x85944171f73967e8ULL);
    const auto config = parse_config(model_config(), "cfg.toml");
    const auto evaluator = calibrate::make_evaluator(config);
    calibrate::Evaluation a, b;
    a.overrides = {{"x", "1"}, {"y", "2"}};
    b.overrides = {{"y", "2"}, {"x", "1"}};
    b.stage = "verification";  // the stage is bookkeeping, not an input
    CHECK(calibrate::evaluation_key(*evaluator, a) == calibrate::evaluation_key(*evaluator, b));
    b.seed = 2;
    CHECK(calibrate::evaluation_key(*evaluator, a) != calibrate::evaluation_key(*evaluator, b));
}

#if __has_include(<dem/version.hpp>)
TEST_CASE("store: a DEM result is keyed on the engine's source fingerprint, so a rebuilt engine does not reuse it") {
    const auto ev = calibrate::make_evaluator(calibrate::load_config(std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/quick.toml"));
    CHECK(ev->engine_version() == "dem_core-" + std::string(dem::engine_version()));
    CHECK(calibrate::canonical_text(*ev, calibrate::Evaluation{}).find("engine=dem_core-" + std::string(dem::engine_version()) + "\n") == 0);
}
#endif

#if __has_include(<dem/version.hpp>)
TEST_CASE("pipeline: a scenario key the DEM scenario lacks is refused before any evaluation or run directory") {
    const fs::path dir = scratch("dem_keys");
    const std::string examples = std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/";
    // quick.toml, its scenario found from here; `key = "bonds.radius_mm"` is its line 55.
    const std::string quick = [&] {
        std::string t = slurp(examples + "quick.toml");
        t.replace(t.find("scenario = \"shear.toml\""), 23, "scenario = \"" + examples + "shear.toml\"");
        return t;
    }();
    const auto refusal = [&](const std::string& from, const std::string& to) {
        std::string text = quick;
        REQUIRE(text.find(from) != std::string::npos);
        text.replace(text.find(from), from.size(), to);
        const fs::path cfg = write_config(dir, text, "cfg.toml");
        calibrate::RunOptions o;
        o.out = dir / "run";
        o.quiet = true;
        std::string error = "(no error)";
        try {
            (void)calibrate::run_pipeline(calibrate::load_config(cfg), o);
        } catch (const doe::InputError& e) {
            error = e.what();
        }
        CHECK_FALSE(fs::exists(dir / "run"));  // refused before the run directory is made
        return error;
    };
    const std::string cfg = (dir / "cfg.toml").string();
    std::string e = refusal("key = \"bonds.radius_mm\"", "key = \"bonds.radius_m\"");
    CHECK(e.find(cfg + ":55: key 'factor[5].key': factor 'bond_radius': ") == 0);
    CHECK(e.find("unknown key 'bonds.radius_m'") != std::string::npos);
    // the value the scenario refuses is named at its own line, and the scenario's part says that
    // the config set it (before 2026-12-24: the key's line 55, and "(--set)", which no one gave)
    e = refusal("high = 0.70", "high = 700");
    CHECK(e.find(cfg + ":58: key 'factor[5].high': factor 'bond_radius' at 700: ") == 0);
    CHECK(e.find("shear.toml (set by the config): key 'bonds.radius_mm': 700 mm is") != std::string::npos);
    e = refusal("low = 0.35", "low = -0.35");
    CHECK(e.find(cfg + ":57: key 'factor[5].low': factor 'bond_radius' at -0.35: ") == 0);
    CHECK(e.find("(--set)") == std::string::npos);
    // both ends refused, the key known: the low value is named, not the key (helper-45)
    e = refusal("low = 0.35\nhigh = 0.70", "low = -2\nhigh = -1");
    CHECK(e.find(cfg + ":57: key 'factor[5].low': factor 'bond_radius' at -2: ") == 0);
    e = refusal("\"particles.length_mm\" = 16", "\"particles.lenght_mm\" = 16");
    // The [fixed] entry the scenario refuses is named at its line (quick.toml's line 61).
    CHECK(e.find(cfg + ":61: key 'fixed.particles.lenght_mm': ") == 0);
    CHECK(e.find("unknown key 'particles.lenght_mm'") != std::string::npos);
    e = refusal("\"output.vtk_every_steps\" = 0", "\"output.vtk_every_steps\" = \"none\"");
    CHECK(e.find(cfg + ":64: key 'fixed.output.vtk_every_steps': ") == 0);
    CHECK(e.find("expected an integer") != std::string::npos);
    e = refusal("seed_key = \"particles.seed\"", "seed_key = \"particles.sead\"");
    CHECK(e.find(cfg + ": key 'noise.seed_key': ") == 0);
    CHECK(e.find("unknown key 'particles.sead'") != std::string::npos);
    // From the command line: one line, a non-zero exit, no run directory.
    const auto o = cli("run " + cfg + " --out " + (dir / "run").string() + " --quiet");
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("unknown key 'particles.sead'") != std::string::npos);
    CHECK(std::count(o.err.begin(), o.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "run"));
}
#endif

TEST_CASE("store: atomic save and find, and a second store on the same directory is refused") {
    const fs::path dir = scratch("store");
    calibrate::RunStore store(dir / "run");
    calibrate::Evaluation e;
    e.key = "00000000000000ab";
    calibrate::EvaluationResult r;
    r.ok = true;
    r.responses = {{"peak_force_N", 35.123456789012345}};
    r.curve_csv = "displacement_mm,force_N\n0,0\n";
    store.save(e, r);
    const auto back = store.find(e.key);
    REQUIRE(back);
    CHECK(back->responses.at("peak_force_N") == 35.123456789012345);  // JSON round trip is exact
    CHECK(back->reused);
    CHECK_FALSE(fs::exists(dir / "run" / "evaluations" / (".tmp-" + e.key)));
    // what the dry run reports of a run directory: the stored successes, and the failures a rerun retries
    calibrate::Evaluation failing;
    failing.key = "00000000000000cd";
    calibrate::EvaluationResult failed;
    failed.error = "blow-up";
    store.save(failing, failed);
    const calibrate::StoredEvaluations n = calibrate::stored_evaluations(dir / "run");
    CHECK(n.succeeded == 1);
    CHECK(n.failed == 1);
    CHECK(calibrate::stored_evaluations(dir / "nowhere").succeeded == 0);
    try {
        calibrate::RunStore second(dir / "run");
        FAIL("a second store on a locked directory must be refused");
    } catch (const doe::InputError& err) {
        CHECK(std::string(err.what()).find("is in use by another `calibrate run`") != std::string::npos);
    }
}

TEST_CASE("pipeline: screening keeps X1, X2, X5 and verification meets 35.68 N") {
    const fs::path dir = scratch("full");
    const auto s = run_model(dir / "run", model_config());
    const auto& j = s.json;
    CHECK(j["status"] == "ok");
    // The stand-in's exponents (0.8, 0.4, 0.02, 0, 1.5) make X1, X5, X2 the three largest effects.
    CHECK(j["stages"]["screening"]["kept"] == nlohmann::json({"normal_bond_stiffness", "tangential_bond_stiffness", "bond_radius"}));
    CHECK(j["stages"]["screening"]["dropped"].size() == 2);
    CHECK(j["stages"]["steepest"]["direction"] == "ascent");  // centre (18 N) is below 35.68 N
    const auto& v = j["verification"];
    CHECK(v["forces"].size() == 5);
    CHECK(v["errors_percent"].size() == 5);
    // Issue acceptance: mean within 2 % and the 95 % interval of the mean within ±5 %; the
    // stand-in's 0.3 % packing noise gives far less.
    CHECK(std::abs(v["mean"].get<double>() - 35.68) / 35.68 < 0.02);
    CHECK(v["ci95"][0].get<double>() > 35.68 * 0.95);
    CHECK(v["ci95"][1].get<double>() < 35.68 * 1.05);
    CHECK(v["cv_percent"].get<double>() < 1.0);  // noise_cv = 0.3 % -> CV of a few tenths
    CHECK(s.accepted);
    // its solution lies within 0.2 coded of the centre: no edge warning (the multi-target case has one)
    for (const auto& w : j["warnings"]) CHECK(w.get<std::string>().find("edge of the response-surface") == std::string::npos);
    CHECK(j["identifiability"]["solution_set_dimension"] == 2);  // one target, three factors
    const int total = j["evaluations"]["total"];
    CHECK(total >= 35);  // the "at least 35 evaluations"
    CHECK(j["evaluations"]["computed"].get<int>() + j["evaluations"]["reused"].get<int>() == total);
    const std::string params = slurp(dir / "run" / "parameters.toml");
    CHECK(params.find("bonds.normal_stiffness_N_m3 = ") != std::string::npos);
    CHECK(params.find("# normal_critical_stress, Pa, held (screened out)") != std::string::npos);
    CHECK(j["timings_s"].contains("screening"));
    CHECK(j["timings_s"].contains("verification"));
}

TEST_CASE("pipeline: a dropped factor held outside its screened range is run there, with a warning saying so") {
    const fs::path dir = scratch("hold_outside");
    // the stand-in's tangential strength has exponent 0 (no effect): screening drops it
    const auto s = run_model(dir / "run", model_config({{"high = 1e13\nscale = \"log\"", "high = 1e13\nscale = \"log\"\nhold = 5e13"}}));
    const auto& j = s.json;
    REQUIRE(j["stages"]["screening"]["dropped"].size() == 2);
    bool held = false;
    for (const auto& d : j["stages"]["screening"]["dropped"])
        if (d["factor"] == "tangential_critical_stress") held = d["held_at"].get<double>() == 5e13;
    CHECK(held);
    std::string all;
    for (const auto& w : j["warnings"]) all += w.get<std::string>() + "\n";
    CHECK_MESSAGE(all.find("screening: factor 'tangential_critical_stress' is dropped and held at 5e+13 Pa, outside its screened range "
                           "[1e+11, 1e+13] Pa: the screening says nothing of its effect there") != std::string::npos,
                  all);
    // the one held at its default (the centre) is not named
    CHECK(all.find("'normal_critical_stress' is dropped") == std::string::npos);
    CHECK(slurp(dir / "run" / "parameters.toml").find("bonds.critical_tangential_stress_Pa = 50000000000000  # tangential_critical_stress, Pa, held") != std::string::npos);
    // the steepest path starts at the hold: the centre runs' mean plus the dropped factor's
    // first-order effect there, its coefficient times its coded hold, log10(5e13 / 1e12) = 1.699
    // decades (the screening's effects table and centre runs, recomputed here)
    double centre = 0, coefficient = NAN;
    int n = 0;
    for (const auto& r : j["stages"]["screening"]["runs"])
        if (r.contains("center")) centre += r["responses"]["peak_force_N"].get<double>(), ++n;
    for (const auto& e : j["stages"]["screening"]["effects"])
        if (e["factor"] == "tangential_critical_stress") coefficient = e["coefficient"].get<double>();
    REQUIRE(n == 3);
    REQUIRE(std::isfinite(coefficient));
    const auto& st = j["stages"]["steepest"];
    CHECK(st["start_from"] == "the mean of the screening's 3 centre runs, and the dropped factors' effects at their holds");
    // round-off of the sums only (1e-12 relative)
    CHECK(st["start_response"].get<double>() == doctest::Approx(centre / n + coefficient * std::log10(50.0)).epsilon(1e-12));
}

TEST_CASE("pipeline: a dropped log factor held at 0 (switched off) adds nothing to the steepest path's start") {
    // A log factor's coding cannot place 0 (its coded value is -inf): the start must leave it out,
    // not throw, as the pipeline before 5ef5cc3 (2026-12-24) did, nor add coef x -inf. The stand-in
    // takes a log factor at exactly 0 as off. The tangential strength has no effect (exponent 0),
    // so screening drops it; the other dropped factor is held at its centre.
    const fs::path dir = scratch("hold_zero");
    const auto s = run_model(dir / "run", model_config({{"high = 1e13\nscale = \"log\"", "high = 1e13\nscale = \"log\"\nhold = 0"}}));
    const auto& j = s.json;
    CHECK(j["status"] == "ok");
    bool held = false;
    for (const auto& d : j["stages"]["screening"]["dropped"])
        if (d["factor"] == "tangential_critical_stress") held = d["held_at"].get<double>() == 0.0;
    REQUIRE(held);
    double centre = 0;
    int n = 0;
    for (const auto& r : j["stages"]["screening"]["runs"])
        if (r.contains("center")) centre += r["responses"]["peak_force_N"].get<double>(), ++n;
    REQUIRE(n == 3);
    const auto& st = j["stages"]["steepest"];
    CHECK(st["start_from"] == "the mean of the screening's 3 centre runs");
    // the centre runs' mean alone (round-off of the sum, 1e-12 relative)
    CHECK(st["start_response"].get<double>() == doctest::Approx(centre / n).epsilon(1e-12));
    CHECK(slurp(dir / "run" / "parameters.toml").find("bonds.critical_tangential_stress_Pa = 0  # tangential_critical_stress, Pa, held") !=
          std::string::npos);
}

TEST_CASE("pipeline: the steepest path's direction comes from the centre runs where the two-level runs' mean misses the curvature") {
    // The stand-in's curvature (exp(-0.05 sum ln^2)) puts its centre at 18 N and the Plackett-Burman
    // runs' mean at 7.9 N. A target of 12 N lies between: the path starts above it and must descend.
    // The pipeline before 974ac49 (2026-12-24) took the direction from the first-order fit's intercept (the
    // two-level mean) and climbed away from it (examples/soil_aggregate with the engine of
    // d4ec153: centre 6.0 N, intercept 7.32 N, target 7.31 N, no bracket).
    const fs::path dir = scratch("direction");
    const auto s = run_model(dir / "run", model_config({{"value = 35.68", "value = 12.0"}}));
    const auto& st = s.json["stages"]["steepest"];
    double two_level_mean = 0;
    int n = 0;
    for (const auto& r : s.json["stages"]["screening"]["runs"])
        if (!r.contains("center")) two_level_mean += r["responses"]["peak_force_N"].get<double>(), ++n;
    two_level_mean /= n;
    REQUIRE(two_level_mean < 12.0);  // the premise: the old rule's value is below the target
    CHECK(st["direction"] == "descent");
    CHECK(st["start_from"] == "the mean of the screening's 3 centre runs");
    // the centre's 18 N times the packing noise (cv 0.3 %, so within 2 % at 6 sd)
    CHECK(st["start_response"].get<double>() == doctest::Approx(18.0).epsilon(0.02));
    CHECK(st["bracket"]["lower_step"] == 0);
    CHECK(st["bracket"]["upper_step"] == 1);
    CHECK(s.json["status"] == "ok");
    CHECK(std::abs(s.json["verification"]["mean"].get<double>() - 12.0) <= 0.02 * 12.0);  // acceptance_percent = 2
}

TEST_CASE("pipeline: --jobs does not change results, and a rerun reuses every evaluation") {
    const fs::path dir = scratch("jobs");
    const std::string text = model_config();
    const auto one = run_model(dir / "a", text, 1);
    const auto four = run_model(dir / "b", text, 4);
    nlohmann::json x = comparable(one.json), y = comparable(four.json);
    x.erase("config");
    y.erase("config");
    CHECK(x == y);
    const auto again = run_model(dir / "a", text, 2);
    CHECK(again.json["evaluations"]["computed"] == 0);
    CHECK(again.json["evaluations"]["reused"] == again.json["evaluations"]["total"]);
    CHECK(comparable(again.json) == comparable(one.json));
}

TEST_CASE("pipeline: two targets use the multi-response solve") {
    const fs::path dir = scratch("multi");
    // A slope the stand-in reaches at the single-target solution set's region: pi F / (2 d_p).
    const auto s = run_model(dir / "run", model_config({{"[[factor]]", "[[target]]\nresponse = \"initial_slope_N_per_mm\"\nvalue = 80.0\nunit = \"N/mm\"\n\n[[factor]]"}}));
    CHECK(s.json["stages"]["solve"]["message"].get<std::string>().find("2 targets, 3 factors") == 0);
    CHECK(s.json["identifiability"]["solution_set_dimension"] == 1);
    // the best compromise lies on the region's edge (coded +1.00 for two factors): a warning names
    // them, which the chosen solution's coordinates bear out (the single-target run's solution lies
    // inside and carries none: "screening keeps X1, X2, X5")
    const auto& coded = s.json["stages"]["solve"]["solutions"][0]["coded"];
    std::vector<std::string> edge;
    for (const auto& [name, c] : coded.items())
        if (std::abs(c.get<double>()) >= 0.98) edge.push_back(fmt::format("{} at coded {:+.2f}", name, c.get<double>()));
    REQUIRE(!edge.empty());
    std::string warnings;
    for (const auto& w : s.json["warnings"]) warnings += w.get<std::string>() + "\n";
    CHECK_MESSAGE(warnings.find("solve: the chosen solution lies on the edge of the region the solve searches (coded ±1: ") !=
                      std::string::npos,
                  warnings);
    for (const auto& e : edge) CHECK_MESSAGE(warnings.find(e) != std::string::npos, e);
    // a compromise between two targets: solutions nearer the centre may meet one of them, so the
    // warning does not say that none does (the single-target ranking's reading, helper-45)
    CHECK(warnings.find("no solution nearer its centre meets the target") == std::string::npos);

}

TEST_CASE("pipeline: a target the region cannot reach stops with a clear message and keeps the runs") {
    const fs::path dir = scratch("unreachable");
    try {
        run_model(dir / "run", model_config({{"value = 35.68", "value = 900"}, {"steps = 4", "steps = 4\non_no_bracket = \"stop\""}}));
        FAIL("an unreachable target must stop the run");
    } catch (const doe::InputError& e) {
        CHECK(std::string(e.what()).find("the target 900 N cannot be reached") != std::string::npos);
        CHECK(std::string(e.what()).find("Widen the factor ranges or check the target") != std::string::npos);
    }
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    CHECK(j["status"] == "failed");
    CHECK(stored_evaluations(dir / "run") == 12 + 3 + 4);  // PB + centre points + steps 1..4 (step 0 = centre)
}

TEST_CASE("pipeline: a path along which the response hardly moves is named as such, not as short of range") {
    // every exponent 0 (the bond radius's given) and no curvature: the stand-in gives its base,
    // 18 N, times the packing noise (cv 0.3 %) wherever the factors are, as a stress in MPa where
    // the key is in Pa gave the DEM's contact floor (helper-44: 0.02117 to 0.02123 N against 30 N,
    // and the advice was to widen); the run's error message
    const fs::path dir = scratch("flat_path");
    const auto refusal = [&](const std::string& run, const std::string& radius_exponent, const std::string& base_step) {
        try {
            run_model(dir / run, model_config({{"curvature = 0.05", "curvature = 0"},
                                               {"normal_bond_stiffness = 0.8", "normal_bond_stiffness = 0"},
                                               {"tangential_bond_stiffness = 0.4", "tangential_bond_stiffness = 0"},
                                               {"normal_critical_stress = 0.02", "normal_critical_stress = 0"},
                                               {"bond_radius = 1.5", "bond_radius = " + radius_exponent},
                                               {"base_step = 0.5", "base_step = " + base_step},
                                               {"steps = 4", "steps = 4\non_no_bracket = \"stop\""}}));
        } catch (const doe::InputError& x) {
            return std::string(x.what());
        }
        return std::string("(no error)");
    };
    std::string e = refusal("run", "0", "0.5");
    CHECK(e.find("the target 35.68 N cannot be reached") != std::string::npos);
    CHECK_MESSAGE(e.find("It hardly changes along the path (by less than 1 % of the target): the factors do not act on it in these "
                         "ranges. Check their units and values") != std::string::npos,
                  e);
    CHECK(e.find("Widen the factor ranges") == std::string::npos);
    // a path cut short at its first step has seen one point: too little to call the response flat
    // (helper-45). The bond radius's exponent -0.001 points the ascent down it, and a step of 50
    // coded units would make it negative: the path ends at step 0
    e = refusal("cut", "-0.001", "50");
    CHECK_MESSAGE(e.find("path (0 steps)") != std::string::npos, e);
    CHECK(e.find("It hardly changes") == std::string::npos);
    CHECK(e.find("Widen the factor ranges or check the target") != std::string::npos);
}

TEST_CASE("pipeline: failing evaluations are recorded with their reason, excluded or stop the run") {
    const fs::path dir = scratch("faults");
    // The stand-in "blows up" above 60 N: some Plackett–Burman corners and late steepest steps.
    const auto s = run_model(dir / "exclude", model_config({{"noise_cv = 0.003", "noise_cv = 0.003\nfail_above_N = 60"}}));
    CHECK(s.json["status"] == "ok");
    REQUIRE(s.json["failures"].size() > 0);
    CHECK(s.json["failures"][0]["reason"].get<std::string>().find("blow-up") == 0);
    CHECK(s.json["failures"][0]["attempts"] == 2);  // faults.retries = 1 (default)
    CHECK(s.json["evaluations"]["failed"].get<int>() == static_cast<int>(s.json["failures"].size()));
    try {
        run_model(dir / "stop", model_config({{"noise_cv = 0.003", "noise_cv = 0.003\nfail_above_N = 60"},
                                              {"[noise]", "[faults]\non_failure = \"stop\"\n\n[noise]"}}));
        FAIL("on_failure = stop must stop");
    } catch (const doe::InputError& e) {
        CHECK(std::string(e.what()).find("evaluation(s) failed (faults.on_failure = \"stop\")") != std::string::npos);
    }
}

TEST_CASE("cli: bad input and faults each get one clear error line") {
    const fs::path dir = scratch("cli");
    const fs::path cfg = write_config(dir, model_config());
    // Run directory below a regular file: cannot be created.
    std::ofstream(dir / "file") << "x";
    auto o = cli("run " + cfg.string() + " --out " + (dir / "file" / "run").string() + " --quiet");
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("calibrate: error: cannot create run directory") == 0);
    // A missing config.
    o = cli("run " + (dir / "none.toml").string() + " --out " + (dir / "r").string());
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("none.toml: cannot read the config file") != std::string::npos);
    // A full disk after 5 evaluations: the error names the reason, the 5 finished ones are kept
    // and a rerun with space completes from them.
    o = cli("run " + cfg.string() + " --out " + (dir / "full").string() + " --quiet --jobs 1", "DEMCAL_STORE_FAIL_AFTER=15");
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("No space left on device") != std::string::npos);
    CHECK(stored_evaluations(dir / "full") == 5);  // 3 files per evaluation: 15 writes = 5 evaluations
    o = cli("run " + cfg.string() + " --out " + (dir / "full").string() + " --quiet --no-report");
    CHECK(o.exit_code == 0);
    const auto j = nlohmann::json::parse(slurp(dir / "full" / "summary.json"));
    CHECK(j["evaluations"]["reused"].get<int>() >= 5);
}

TEST_CASE("cli: a second calibrate run on the same directory at the same time is refused") {
    const fs::path dir = scratch("lock");
    const fs::path cfg = write_config(dir, model_config());
    calibrate::RunStore holder(dir / "run");  // as a running `calibrate run` would
    const auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet");
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("is in use by another `calibrate run` (pid " + std::to_string(::getpid()) + ")") != std::string::npos);
    CHECK(stored_evaluations(dir / "run") == 0);
}

TEST_CASE("pipeline: a stage with too few successes names its first failure's reason in the error") {
    const fs::path dir = scratch("all-fail");
    // Every evaluation "blows up" (limit 1 N): screening cannot estimate anything.
    try {
        run_model(dir / "run", model_config({{"noise_cv = 0.003", "noise_cv = 0.003\nfail_above_N = 1"}}));
        FAIL("a screening without successes must stop");
    } catch (const doe::InputError& e) {
        const std::string m = e.what();
        CHECK_MESSAGE(m.find(" of 12 runs succeeded; too few to estimate 5 effects; the first failure "
                             "(screening point 1, replicate 1): blow-up: force ") != std::string::npos, m);
        CHECK_MESSAGE(m.find("failed for this reason)") != std::string::npos, m);
        CHECK(m.find('\n') == std::string::npos);
    }
}

TEST_CASE("pipeline: verification errors are signed and the console figures carry the target's unit") {
    const fs::path dir = scratch("signed");
    const auto s = run_model(dir / "run", model_config());
    const auto& v = s.json["verification"];
    REQUIRE(v["forces"].size() == v["errors_percent"].size());
    bool below = false;
    for (std::size_t i = 0; i < v["forces"].size(); ++i) {
        const double f = v["forces"][i].get<double>();
        CHECK(v["errors_percent"][i].get<double>() == doctest::Approx(100.0 * (f - 35.68) / 35.68).epsilon(1e-12));
        below = below || f < 35.68;
    }
    CHECK(below);  // some replicate is below the target: its error is negative
    const std::string r = s.report();
    CHECK_MESSAGE(r.find("bracket the target (") != std::string::npos, r);
    CHECK_MESSAGE(r.find(" N)\nresponse surface") != std::string::npos, r);
    CHECK_MESSAGE(r.find(fmt::format("verification: 5 runs, mean {:.4g} N (error ", v["mean"].get<double>())) != std::string::npos, r);
    CHECK_MESSAGE(r.find(fmt::format("95% CI [{:.4g}, {:.4g}] N: ", v["ci95"][0].get<double>(), v["ci95"][1].get<double>())) != std::string::npos, r);
}

TEST_CASE("pipeline: the noise warning does not advise common random numbers where they are already on") {
    const fs::path dir = scratch("noisy");
    // 20 % packing noise: the centre points' scatter is comparable to the kept effects.
    const auto noisy = [&](const std::string& name, const std::string& crn) {
        try {
            (void)run_model(dir / name, model_config({{"noise_cv = 0.003", "noise_cv = 0.2"}, {"common_random_numbers = true", crn}}));
        } catch (const doe::InputError&) {  // a noisy run may stop later; its warnings are in summary.json
        }
        std::string all;
        const auto j = nlohmann::json::parse(slurp(dir / name / "summary.json"));
        for (const auto& w : j["warnings"]) all += w.get<std::string>() + "\n";
        return all;
    };
    const std::string on = noisy("on", "common_random_numbers = true");
    CHECK_MESSAGE(on.find("comparable to the smallest kept effect") != std::string::npos, on);
    CHECK_MESSAGE(on.find("common random numbers are already on (noise.common_random_numbers), so replicate the design") != std::string::npos, on);
    CHECK(on.find("use common random numbers") == std::string::npos);
    const std::string off = noisy("off", "common_random_numbers = false");
    CHECK_MESSAGE(off.find("use common random numbers (noise.common_random_numbers = true) or replicate the design") != std::string::npos, off);
}

// helper-48's alfalfa stem: a factor whose key the model does not use, kept by screening.keep, was
// warned of only as "the packing scatter is comparable to the smallest kept effect (1.2e-15 N):
// replicate the design". The stand-in with the bond radius its only exponent, no curvature and no
// noise: the other four factors' Plackett-Burman contrasts are 0 to round-off (the design's columns
// are orthogonal), and screening.keep = 3 keeps two of them.
TEST_CASE("screening: a kept factor with no effect is named as such, not as a scatter to replicate against") {
    const fs::path dir = scratch("inert_factor");
    const std::string text = model_config({{"noise_cv = 0.003", "noise_cv = 0"},
                                           {"curvature = 0.05", "curvature = 0"},
                                           {"normal_bond_stiffness = 0.8", "normal_bond_stiffness = 0"},
                                           {"tangential_bond_stiffness = 0.4", "tangential_bond_stiffness = 0"},
                                           {"normal_critical_stress = 0.02", "normal_critical_stress = 0"}});
    try {
        (void)run_model(dir / "run", text);
    } catch (const std::exception&) {
        // the run may end on the flat factors later; its summary holds what the screening said
    }
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    const auto& inert = j["stages"]["screening"]["inert"];
    REQUIRE(inert.size() == 2);
    for (const auto& f : inert) CHECK(f != "bond_radius");
    int named = 0;
    for (const auto& w : j["warnings"]) {
        const std::string t = w.get<std::string>();
        CHECK(t.find("is comparable to the smallest kept effect") == std::string::npos);
        if (t.find("has no effect on peak_force_N") == std::string::npos) continue;
        ++named;
        const bool names_an_inert_factor = t.rfind("screening: factor '" + inert[0].get<std::string>() + "'", 0) == 0 ||
                                           t.rfind("screening: factor '" + inert[1].get<std::string>() + "'", 0) == 0;
        CHECK(names_an_inert_factor);
        CHECK(t.find("for 'bond_radius', round-off") != std::string::npos);
        CHECK(t.find("kept by the 3 largest |effects| (screening.keep)") != std::string::npos);
    }
    CHECK(named == 2);
    // the stand-in as it is (power laws, curvature, packing noise): no effect is round-off
    try {
        (void)run_model(dir / "noisy", model_config({{"keep = 3", "keep = 5"}}));
    } catch (const std::exception&) {
    }
    CHECK(nlohmann::json::parse(slurp(dir / "noisy" / "summary.json"))["stages"]["screening"]["inert"].empty());
}

// helper-51's soybean seed: a 12-run Plackett-Burman on 4 factors repeats a row (points 3 and 11,
// [+1, +1, +1, -1]), and the design points share one packing seed, so the two are one evaluation:
// "screening: 11 evaluations" beside a screening of 12 runs, unexplained.
TEST_CASE("screening: design runs that repeat another's values and packing are said to be evaluated once") {
    const fs::path dir = scratch("repeated_rows");
    const std::string tangential = "[[factor]]\nname = \"tangential_critical_stress\"\nkey = \"bonds.critical_tangential_stress_Pa\"\n"
                                   "unit = \"Pa\"\nlow = 1e11\nhigh = 1e13\nscale = \"log\"\n";
    const fs::path cfg = write_config(dir, model_config({{tangential, ""}}));
    const auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --no-report");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // the same count from the design itself: its distinct rows
    const doe::Design d = doe::plackett_burman(12, 4, {"a", "b", "c", "d"});
    std::set<std::vector<double>> rows;
    for (Eigen::Index i = 0; i < d.coded.rows(); ++i) rows.insert({d.coded(i, 0), d.coded(i, 1), d.coded(i, 2), d.coded(i, 3)});
    REQUIRE(rows.size() < 12);
    const std::string line = fmt::format("screening: {} evaluations for 12 runs ({} of them repeat{} another's values and packing: evaluated once)",
                                         rows.size(), 12 - rows.size(), 12 - rows.size() == 1 ? "s" : "");
    CHECK_MESSAGE(o.err.find(line) != std::string::npos, o.err);
    // the five-factor design repeats none: no such clause
    const auto five = cli("run " + write_config(dir, model_config(), "five.toml").string() + " --out " + (dir / "five").string() + " --no-report");
    REQUIRE(five.exit_code == 0);
    CHECK(five.err.find("screening: 12 evaluations, ") != std::string::npos);
    CHECK(five.err.find(" repeat") == std::string::npos);
}

// helper-51's soybean seed: a kept factor at p 0.64 in the response surface was reported as
// calibrated. The stand-in without curvature, all five kept: the tangential strength has no
// exponent, so it acts on nothing and its terms' contrasts are 0 under the common packing (p 1).
TEST_CASE("response surface: a kept factor none of whose terms is significant is said not to be determined by the target") {
    const fs::path dir = scratch("unresolved_factor");
    (void)run_model(dir / "run", model_config({{"keep = 3", "keep = 5"}, {"curvature = 0.05", "curvature = 0"}}));
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    // the rule on the run's own ANOVA: every term of the factor at p >= 0.10, and none of the others'
    const auto& fit = j["stages"]["response_surface"]["fits"]["peak_force_N"];
    const auto& factors = fit["model"]["factors"];
    std::set<std::string> unresolved;
    for (std::size_t f = 0; f < factors.size(); ++f) {
        bool any_significant = false;
        for (std::size_t t = 0; t < fit["terms"].size(); ++t)
            if (fit["model"]["powers"][t][f].get<int>() > 0 && fit["terms"][t]["p"].get<double>() < 0.10) any_significant = true;
        if (!any_significant) unresolved.insert(factors[f].get<std::string>());
    }
    REQUIRE(unresolved == std::set<std::string>{"tangential_critical_stress"});
    int warned = 0;
    for (const auto& w : j["warnings"]) {
        const std::string t = w.get<std::string>();
        if (t.rfind("response surface: ", 0) != 0 || t.find(" in none of its terms (") == std::string::npos) continue;
        ++warned;
        CHECK(t.rfind("response surface: tangential_critical_stress acts on peak_force_N in none of its terms (tangential_critical_stress p 1.00, ", 0) == 0);
        CHECK(t.find("tangential_critical_stress^2 p ") != std::string::npos);
    }
    CHECK(warned == 1);
    CHECK(j["parameters"]["tangential_critical_stress"]["role"] == "solved, not determined by the target: no significant term in the response surface");
    CHECK(j["parameters"]["bond_radius"]["role"] == "calibrated");
    CHECK(slurp(dir / "run" / "parameters.toml").find("# tangential_critical_stress, Pa, solved, not determined by the target") != std::string::npos);
    // the stand-in as the other tests run it (three kept, each acting): no such warning, each calibrated
    (void)run_model(dir / "default", model_config());
    const auto d = nlohmann::json::parse(slurp(dir / "default" / "summary.json"));
    for (const auto& w : d["warnings"]) CHECK(w.get<std::string>().find(" in none of its terms (") == std::string::npos);
    for (const auto& f : d["stages"]["response_surface"]["factors"]) CHECK(d["parameters"][f.get<std::string>()]["role"] == "calibrated");
}

// `calibrate run --dry-run`: the evaluations the plan counts from the config alone are those the run
// computes (an independent count: the distinct keys of each stage's runs in summary.json, less those
// an earlier stage ran), and the dry run writes nothing.
TEST_CASE("plan: the dry run counts the evaluations each stage of the run computes") {
    const fs::path dir = scratch("plan");
    const std::string tangential = "[[factor]]\nname = \"tangential_critical_stress\"\nkey = \"bonds.critical_tangential_stress_Pa\"\n"
                                   "unit = \"Pa\"\nlow = 1e11\nhigh = 1e13\nscale = \"log\"\n";
    // normal_critical_stress (exponent 0.02) is dropped by screening.keep = 3: held off its centre
    // (1.5e12 Pa) it moves the path's start off the screening's centre, which is evaluated anew
    const std::string held = "low = 1.5e11\nhigh = 1.5e13\nscale = \"log\"\nhold = 2e12\n";
    const std::vector<std::pair<std::string, std::string>> variants = {
        {"five", model_config()},
        {"four", model_config({{tangential, ""}})},
        {"held", model_config({{"low = 1.5e11\nhigh = 1.5e13\nscale = \"log\"\n", held}})},
        {"replicated", model_config({{"common_random_numbers = true", "common_random_numbers = false\ndesign_replicates = 2"}})}};
    for (const auto& [label, text] : variants) {
        CAPTURE(label);
        const fs::path cfg = write_config(dir, text, label + ".toml");
        const calibrate::RunPlan plan = calibrate::plan_run(calibrate::load_config(cfg));
        REQUIRE(plan.stages.size() == 4);
        const auto s = run_model(dir / label, text);
        REQUIRE(s.json["status"] == "ok");
        std::set<std::string> seen;
        const auto new_keys = [&](const nlohmann::json& runs) {
            std::size_t n = 0;
            for (const auto& r : runs) n += seen.insert(r["key"].get<std::string>()).second;
            return n;
        };
        const auto& st = s.json["stages"];
        const std::size_t screening = new_keys(st["screening"]["runs"]), steepest = new_keys(st["steepest"]["runs"]),
                          surface = new_keys(st["response_surface"]["runs"]), verification = new_keys(s.json["verification"]["runs"]);
        CHECK(screening == plan.stages[0].least);
        CHECK(screening == plan.stages[0].most);
        // the start and `steps` steps, or the start and `max_steps` where the path was extended
        const std::size_t start = label == "held" ? 1 : label == "replicated" ? 2 : 0, per_step = label == "replicated" ? 2 : 1;
        CHECK((steepest == start + 4 * per_step || steepest == start + 8 * per_step));
        CHECK(steepest >= plan.stages[1].least);
        CHECK(steepest <= plan.stages[1].most);
        if (label == "held") {
            CHECK(plan.stages[1].least == 4);  // where the held factor is kept, the start is the centre
            CHECK(plan.stages[1].most == 9);
        }
        if (label == "replicated") {
            CHECK(screening == 12 * 2 + 3);  // each row twice on packings of its own, and the centre runs
            CHECK(plan.stages[1].least == 2 + 4 * 2);
        }
        CHECK(surface == plan.stages[2].least);  // screening.keep = 3: one design
        CHECK(surface == plan.stages[2].most);
        CHECK(verification == plan.stages[3].least);  // accepted at once: no refinement
        CHECK(s.json["evaluations"]["computed"].get<std::size_t>() == screening + steepest + surface + verification);
        CHECK(plan.least() <= s.json["evaluations"]["computed"].get<std::size_t>());
        CHECK(plan.most() >= s.json["evaluations"]["computed"].get<std::size_t>());
    }
    // the four-factor design's repeated row is named; the command prints the plan and makes no run directory
    const fs::path four = dir / "four.toml";
    const auto o = cli("run " + four.string() + " --dry-run");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.out.find("nothing run, nothing written") != std::string::npos);
    CHECK(o.out.find("row 11 repeats row 3") != std::string::npos);
    CHECK(o.out.find("  total ") != std::string::npos);
    const auto with_out = cli("run " + four.string() + " --dry-run --out " + (dir / "dry").string());
    CHECK(with_out.exit_code == 0);
    CHECK(with_out.out.find((dir / "dry").string() + ": no evaluation stored yet") != std::string::npos);
    CHECK(!fs::exists(dir / "dry"));
    // on the directory of the run above: what a rerun there would reuse
    const auto stored = cli("run " + four.string() + " --dry-run --out " + (dir / "four").string());
    CHECK(stored.out.find(fmt::format("{}: {} evaluations stored, which a run there reuses", (dir / "four").string(), stored_evaluations(dir / "four"))) !=
          std::string::npos);
    const auto no_out = cli("run " + four.string());
    CHECK(no_out.exit_code != 0);
    CHECK_MESSAGE(no_out.err.find("--out is required") != std::string::npos, no_out.err);
}
