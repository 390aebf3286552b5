// A hostile user's inputs across the commands (besides the recording reader): a config whose keys
// contradict each other, a directory where a file belongs, options out of their range, an output
// path that cannot be written. Each: one line naming the file, line, key or option; a non-zero
// exit; no output left behind.
#include "calibrate/config.hpp"
#include "calibrate/pipeline.hpp"
#include "calibrate/solve_json.hpp"

#include "calibrate_support.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>

using namespace support;

namespace {

std::string config_error(const std::string& text) {
    try {
        (void)calibrate::parse_config(text, "cfg.toml");
    } catch (const doe::InputError& e) {
        return e.what();
    }
    return "(no error)";
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

/// The error `calibrate run` stops with on the config at `cfg`, into dir/run (quiet), or "(no error)".
std::string run_error(const fs::path& cfg, const fs::path& dir) {
    calibrate::RunOptions o;
    o.out = dir / "run";
    o.quiet = true;
    try {
        (void)calibrate::run_pipeline(calibrate::load_config(cfg), o);
    } catch (const doe::InputError& x) {
        return x.what();
    }
    return "(no error)";
}

}  // namespace

TEST_CASE("bad config: a [fixed] key that a factor varies is refused, not silently overridden") {
    // tests/data/calibrate_model.toml: [fixed] is line 62, the factor bond_radius's key line 57.
    const std::string e = config_error(model_config({{"[fixed]\n", "[fixed]\nbonds.radius_mm = 0.5\n"}}));
    CHECK(e == "cfg.toml:63: key 'fixed.bonds.radius_mm': is the key of factor 'bond_radius' (cfg.toml:57), which the design "
               "varies: remove one of them");
}

TEST_CASE("bad config: one [fixed] key spelt twice (quoted and dotted) is refused with both lines") {
    const std::string e = config_error(model_config({{"[fixed]\n", "[fixed]\n\"a.length_mm\" = 16\na.length_mm = 20\n"}}));
    CHECK(e.find("key 'fixed.a.length_mm': given twice") != std::string::npos);
    CHECK(e.find("cfg.toml:63") != std::string::npos);
    CHECK(e.find("cfg.toml:64") != std::string::npos);
}

TEST_CASE("bad config: noise.seed_key naming a factor's key or a [fixed] key is refused") {
    std::string e = config_error(model_config({{"common_random_numbers = true", "common_random_numbers = true\nseed_key = \"bonds.radius_mm\""}}));
    CHECK(e.find("key 'noise.seed_key': 'bonds.radius_mm' is the key of factor 'bond_radius'") != std::string::npos);
    CHECK(e.find("cfg.toml:") == 0);
    e = config_error(model_config({{"[fixed]\n", "[fixed]\nparticles.seed = 3\n"},
                                   {"common_random_numbers = true", "common_random_numbers = true\nseed_key = \"particles.seed\""}}));
    CHECK(e.find("key 'noise.seed_key': 'particles.seed' is also a [fixed] key (cfg.toml:63)") != std::string::npos);
}

TEST_CASE("bad config: the same response targeted twice is refused") {
    const std::string e = config_error(model_config(
        {{"[[target]]\n", "[[target]]\nresponse = \"peak_force_N\"\nvalue = 30.0\n\n[[target]]\n"}}));
    CHECK(e.find("key 'target[2].response': 'peak_force_N' is already targeted by target[1]") != std::string::npos);
    CHECK(e.find("cfg.toml:") == 0);
}

TEST_CASE("bad config: a target value at or below 0 for a response positive by definition is refused at load") {
    // tests/data/calibrate_model.toml: target[1].value = 35.68 is line 21. The audit's -35.68 ran
    // screening and steepest ascent before failing.
    CHECK(config_error(model_config({{"value = 35.68", "value = -35.68"}})) ==
          "cfg.toml:21: key 'target[1].value': must be > 0: peak_force_N is positive by definition (got -35.68)");
    CHECK(config_error(model_config({{"value = 35.68", "value = 0"}})) ==
          "cfg.toml:21: key 'target[1].value': must be > 0: peak_force_N is positive by definition (got 0)");
    for (const char* response : {"initial_slope_N_per_mm", "energy_to_peak_J", "displacement_at_peak_mm"}) {
        CAPTURE(response);
        const std::string e = config_error(model_config({{"response = \"peak_force_N\"\nvalue = 35.68\nunit = \"N\"",
                                                          fmt::format("response = \"{}\"\nvalue = -2.5", response)}}));
        CHECK(e == fmt::format("cfg.toml:21: key 'target[1].value': must be > 0: {} is positive by definition (got -2.5)", response));
    }
    CHECK(config_error(model_config()) == "(no error)");  // 35.68 still reads
}

TEST_CASE("bad config: verification percentages outside (0, 100) are refused naming the key") {
    // tests/data/calibrate_model.toml: [verification] acceptance_percent is line 80; interval_percent,
    // added after it, line 81.
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 200"}})) ==
          "cfg.toml:80: key 'verification.acceptance_percent': must be in (0, 100) percent of the target (got 200)");
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 100"}})) ==
          "cfg.toml:80: key 'verification.acceptance_percent': must be in (0, 100) percent of the target (got 100)");
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 0"}})) ==
          "cfg.toml:80: key 'verification.acceptance_percent': must be in (0, 100) percent of the target (got 0)");
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 2.0\ninterval_percent = 150.0"}})) ==
          "cfg.toml:81: key 'verification.interval_percent': must be in (0, 100) percent of the target (got 150)");
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 2.0\ninterval_percent = -5"}})) ==
          "cfg.toml:81: key 'verification.interval_percent': must be in (0, 100) percent of the target (got -5)");
    CHECK(config_error(model_config({{"acceptance_percent = 2.0", "acceptance_percent = 99.5"}})) == "(no error)");
}

TEST_CASE("bad config: a directory or a missing file given as the config is named as such") {
    const fs::path dir = scratch("bad_input_config_dir");
    std::string e;
    try {
        (void)calibrate::load_config(dir);
    } catch (const doe::InputError& x) {
        e = x.what();
    }
    CHECK(e == dir.string() + ": is a directory, not a config file");
    e.clear();
    try {
        (void)calibrate::load_config(dir / "missing.toml");
    } catch (const doe::InputError& x) {
        e = x.what();
    }
    CHECK(e == (dir / "missing.toml").string() + ": cannot read the config file (No such file or directory)");
    const auto o = cli("run " + dir.string() + " --out " + (dir / "run").string() + " --quiet");
    CHECK(o.exit_code == 1);
    CHECK(o.err == "calibrate: error: " + dir.string() + ": is a directory, not a config file\n");
    CHECK_FALSE(fs::exists(dir / "run"));
}

TEST_CASE("bad fit file: a directory given to solve is named") {
    const fs::path dir = scratch("bad_input_fit_dir");
    std::string e;
    try {
        (void)calibrate::read_fit_json(dir.string());
    } catch (const doe::InputError& x) {
        e = x.what();
    }
    CHECK(e == dir.string() + ": is a directory, not a fit file (JSON)");
}

TEST_CASE("bad options: negative counts and levels are refused, not taken for the default") {
    const fs::path dir = scratch("bad_input_options");
    const std::string out = (dir / "d.csv").string();
    auto o = cli("design bbd --factors 3 --center -1 --out " + out);
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--center") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK_FALSE(fs::exists(out));
    o = cli("design lhs --factors 3 --runs 0 --out " + out);
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--runs") != std::string::npos);
    CHECK(o.err.find("is required") == std::string::npos);  // it was given
    CHECK_FALSE(fs::exists(out));
    o = cli("analyze " + std::string(DEMCAL_PAPER_DIR) + "/table11_box_behnken.csv --response Fm_N --factors X1,X2,X5 --alpha 1.5");
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--alpha") != std::string::npos);
    CHECK(lines(o.err) == 1);
}

#if __has_include(<dem/version.hpp>)
TEST_CASE("bad options: bench dem --json to a directory is refused before the run, and leaves no temporary file") {
    const fs::path dir = scratch("bad_input_bench");
    const auto o = cli("bench dem --steps 5 --json " + dir.string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find(dir.string()) != std::string::npos);
    CHECK(o.err.find("is a directory") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK(o.out.empty());  // refused before the benchmark ran
    CHECK_FALSE(fs::exists(dir.string() + ".tmp"));
}

TEST_CASE("bad options: simulate --threads below 0 and an --out that is a file are refused before the run") {
    const fs::path dir = scratch("bad_input_simulate");
    const std::string scenario = std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/shear.toml";
    auto o = cli("simulate " + scenario + " --threads -3 --quiet --out " + (dir / "sim").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--threads") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK_FALSE(fs::exists(dir / "sim"));
    std::ofstream(dir / "file") << "x";
    o = cli("simulate " + scenario + " --quiet --out " + (dir / "file").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find((dir / "file").string() + ": the output directory is a file") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK(o.out.empty());  // refused before the simulation ran
}

TEST_CASE("bad config: a factor's hold the scenario refuses is named before any evaluation") {
    const fs::path dir = scratch("bad_input_hold");
    const std::string examples = std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/";
    std::string text = slurp(examples + "quick.toml");
    text.replace(text.find("scenario = \"shear.toml\""), 23, "scenario = \"" + examples + "shear.toml\"");
    const std::string from = "low = 0.35\nhigh = 0.70\n";
    REQUIRE(text.find(from) != std::string::npos);
    text.replace(text.find(from), from.size(), "low = 0.35\nhigh = 0.70\nhold = -0.5\n");
    const fs::path cfg = write_config(dir, text, "cfg.toml");
    const std::string e = run_error(cfg, dir);
    // the hold's own line (the key's, 55, before 2026-12-24)
    CHECK(e.find(cfg.string() + ":59: key 'factor[5].hold': factor 'bond_radius' held at -0.5: ") == 0);
    CHECK(e.find("must be > 0") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "run"));
}
TEST_CASE("bad config: a scenario's STL file that is not there is named at the scenario's line before any evaluation, not blamed on a [fixed] key") {
    // helper-51's walk-through: stl = "sead.stl" failed all 14 screening runs, named by its path
    // alone; read up front, it was blamed on the config's first [fixed] key
    const fs::path dir = scratch("bad_input_stl");
    const std::string examples = std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/";
    std::string scenario = slurp(examples + "shear.toml");
    const std::string generator = "generator = \"hollow_cylinder\"";
    REQUIRE(scenario.find(generator) != std::string::npos);
    scenario.replace(scenario.find(generator), generator.size(), "generator = \"stl\"\nstl = \"sead.stl\"");
    const fs::path scen = write_config(dir, scenario, "seed.toml");
    std::string text = slurp(examples + "quick.toml");
    text.replace(text.find("scenario = \"shear.toml\""), 23, "scenario = \"seed.toml\"");
    REQUIRE(text.find("[fixed]") != std::string::npos);
    const fs::path cfg = write_config(dir, text, "cfg.toml");
    const std::string e = run_error(cfg, dir);
    const int line = 1 + static_cast<int>(std::count(scenario.begin(), scenario.begin() + static_cast<std::ptrdiff_t>(scenario.find("stl = ")), '\n'));
    CHECK(e.find(fmt::format("{}: {}:{}: key 'particles.stl': no such file: {}", cfg.string(), scen.string(), line, (dir / "sead.stl").string())) == 0);
    CHECK(e.find("fixed.") == std::string::npos);
    CHECK_FALSE(fs::exists(dir / "run"));
}

TEST_CASE("diagnose: a run's parameters.toml with a [fixed] vector is simulated, not refused with 'stod'") {
    // `calibrate run examples/rice_straw/quick.toml` writes walls.blade.center_mm = [ 4.0, 0.0, 8.0 ]
    // among its parameters; the diagnosis's simulator read every value as one number
    const fs::path dir = scratch("bad_input_diagnose_vector");
    const std::string src = DEMCAL_SOURCE_DIR;
    std::ofstream(dir / "params.toml") << slurp(std::string(DEMCAL_TEST_DATA) + "/quick_params.toml")
                                       << "walls.blade.center_mm = [ 4.0, 0.0, 8.0 ]\n";
    const auto o = cli("diagnose --config " + src + "/examples/rice_straw/quick.toml --params " + (dir / "params.toml").string() +
                       " --recording " + src + "/examples/rice_straw/recordings/compliance_240.csv --out " + (dir / "diag").string() +
                       " --no-rerun --recentre-rounds 0 --grid-refinements 0 --specimens 0 --curvature-intervals --candidates machine_compliance --jobs 2");
    INFO(o.err);
    CHECK(o.exit_code == 0);
    CHECK(o.err.find("stod") == std::string::npos);
    const std::string corrected = slurp(dir / "diag" / "parameters.toml");
    CHECK(corrected.find("walls.blade.center_mm = [ 4.0, 0.0, 8.0 ]\n") != std::string::npos);  // passed as written
    CHECK(fs::exists(dir / "diag" / "diagnosis.json"));
}

TEST_CASE("diagnose: --specimen-null-rule with --no-specimen-nulls is refused before anything is read or written") {
    // the rule acts on the check's nulls; without them it would silently do nothing (Options::validate)
    const fs::path dir = scratch("bad_input_diagnose_null_rule");
    const std::string src = DEMCAL_SOURCE_DIR;
    const auto o = cli("diagnose --config " + src + "/examples/rice_straw/quick.toml --params " + std::string(DEMCAL_TEST_DATA) +
                       "/quick_params.toml --recording " + src + "/examples/rice_straw/recordings/compliance_240.csv --out " +
                       (dir / "diag").string() + " --specimen-null-rule --no-specimen-nulls");
    CHECK(o.exit_code != 0);
    CHECK_MESSAGE(o.err.find("specimen_null_rule needs specimen_nulls (--specimen-null-rule with --no-specimen-nulls would do nothing)") !=
                      std::string::npos,
                  o.err);
    CHECK(lines(o.err) == 1);
    CHECK(o.out.empty());
    CHECK_FALSE(fs::exists(dir / "diag"));
}
#endif

TEST_CASE("run --no-report: the closing line does not name a report that was not written") {
    const fs::path dir = scratch("bad_input_no_report");
    const fs::path cfg = write_config(dir, model_config(), "cfg.toml");
    const auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet --no-report");
    CHECK(o.exit_code == 0);
    CHECK(o.out.find("results in " + (dir / "run").string() + "/{summary.json, parameters.toml}") != std::string::npos);
    CHECK(o.out.find("report/index.html") == std::string::npos);
    CHECK_FALSE(fs::exists(dir / "run" / "report"));
}

#if __has_include(<dem/version.hpp>)
TEST_CASE("run: a misspelt [diagnose] candidate is refused at its line before the calibration, which does not read the table") {
    const fs::path dir = scratch("bad_input_run_candidates");
    std::string text = model_config();
    const auto line = lines(text) + 4;  // the second name's line: a blank, [diagnose], the first name, then it
    text += "\n[diagnose]\ncandidates = [\"machine_compliance\",\n              \"platen_friction\"]\n";
    const fs::path cfg = write_config(dir, text, "cfg.toml");
    auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet --no-report");
    CHECK(o.exit_code != 0);
    CHECK_MESSAGE(o.err.find(cfg.string() + ":" + std::to_string(line) + ": key 'diagnose.candidates': unknown candidate 'platen_friction'") !=
                      std::string::npos,
                  o.err);
    CHECK_FALSE(fs::exists(dir / "run"));
    // the names of the library: the same config runs
    text.replace(text.find("platen_friction"), 15, "seating_offset");
    o = cli("run " + write_config(dir, text, "good.toml").string() + " --out " + (dir / "good").string() + " --quiet --no-report");
    CHECK_MESSAGE(o.exit_code == 0, o.err);
}

TEST_CASE("diagnose: a parameter set whose [fixed] value differs from the config's is refused before anything is simulated") {
    const fs::path dir = scratch("bad_input_diagnose_fixed");
    const std::string src = DEMCAL_SOURCE_DIR;
    const std::string params = slurp(std::string(DEMCAL_TEST_DATA) + "/quick_params.toml");
    const int n = lines(params);
    // quick.toml fixes particles.length_mm = 16 (its line 61): a set with 80 is another config's
    std::ofstream(dir / "other.toml") << params << "particles.length_mm = 80  # fixed by the config\n";
    // the same values written otherwise are the same: 16.0 for 16, a vector with other blanks and digits
    std::ofstream(dir / "same.toml") << params << "particles.length_mm = 16.0\nwalls.blade.center_mm = [4, 0.0, 8.0]\n";
    const std::string base = "diagnose --config " + src + "/examples/rice_straw/quick.toml --recording " + src +
                             "/examples/rice_straw/recordings/compliance_240.csv --no-rerun --recentre-rounds 0 --grid-refinements 0 "
                             "--specimens 0 --curvature-intervals --candidates machine_compliance --jobs 2";
    auto o = cli(base + " --params " + (dir / "other.toml").string() + " --out " + (dir / "a").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find(fmt::format("{}:{}: 'particles.length_mm' = 80, but the config fixes it at 16 ({}/examples/rice_straw/quick.toml:61)",
                                 (dir / "other.toml").string(), n + 1, src)) != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK(o.out.empty());  // refused before the recordings are read and anything is simulated
    CHECK_FALSE(fs::exists(dir / "a"));
    o = cli(base + " --params " + (dir / "same.toml").string() + " --out " + (dir / "b").string());
    INFO(o.err);
    CHECK(o.exit_code == 0);
}

TEST_CASE("diagnose: a scenario in which no wall moves is refused: there is no test speed to simulate at") {
    // quick.toml with the blade held still (and not moved onto the straw): before dem::travel_wall
    // the diagnosis divided the recording's speed by the measured wall's, 0
    const fs::path dir = scratch("bad_input_diagnose_still");
    const std::string src = DEMCAL_SOURCE_DIR;
    std::string config = slurp(src + "/examples/rice_straw/quick.toml");
    const std::string fixed = "\"particles.length_mm\" = 16\n";
    REQUIRE(config.find(fixed) != std::string::npos);
    config.replace(config.find(fixed), fixed.size(), fixed + "\"walls.blade.velocity_mm_min\" = [0.0, 0.0, 0.0]\n\"walls.blade.touch_particles\" = false\n");
    const std::string scenario = "scenario = \"shear.toml\"";
    REQUIRE(config.find(scenario) != std::string::npos);
    config.replace(config.find(scenario), scenario.size(), "scenario = \"" + src + "/examples/rice_straw/shear.toml\"");
    std::ofstream(dir / "still.toml") << config;
    const auto o = cli("diagnose --config " + (dir / "still.toml").string() + " --params " + std::string(DEMCAL_TEST_DATA) +
                       "/quick_params.toml --recording " + src + "/examples/rice_straw/recordings/null_240.csv --out " + (dir / "d").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err == "calibrate: error: " + src + "/examples/rice_straw/shear.toml: no wall of the scenario moves (velocity_mm_min): no test "
                   "speed to simulate the recordings at\n");
    CHECK_FALSE(fs::exists(dir / "d"));
}
#endif

TEST_CASE("bad input: a directory given as analyze's data CSV is named as such") {
    const fs::path dir = scratch("bad_input_csv_dir");
    const auto o = cli("analyze " + dir.string() + " --response y --factors A,B");
    CHECK(o.exit_code != 0);
    CHECK(o.err == "calibrate: error: " + dir.string() + ": is a directory, not a CSV file\n");
}

#if __has_include(<dem/version.hpp>)
namespace {
// Each `base + option` refused: a non-zero exit, one line holding its needle, `output` not written.
void refused_each(const std::string& base, const fs::path& output, const std::vector<std::pair<std::string, std::string>>& cases) {
    for (const auto& [option, needle] : cases) {
        const auto o = cli(base + option);
        CAPTURE(option);
        CHECK(o.exit_code != 0);
        CHECK(o.err.find(needle) != std::string::npos);
        CHECK(lines(o.err) == 1);
        CHECK_FALSE(fs::exists(output));
    }
}
}  // namespace
#endif

#if __has_include(<dem/version.hpp>)
TEST_CASE("bad options: synthesize-recording names the option out of range, and bench diagnose refuses negative counts") {
    const fs::path dir = scratch("bad_input_synth");
    std::ofstream(dir / "curve.csv") << "displacement_mm,force_N\n0,0\n1,10\n2,5\n";
    const std::string base = "synthesize-recording --curve " + (dir / "curve.csv").string() + " --out " + (dir / "rec.csv").string();
    refused_each(base, dir / "rec.csv", {
             {" --speed 0", "--speed: must be > 0 mm/min (got 0)"},
             {" --speed 240 --hz 0", "--hz: must be > 0 (got 0)"},
             {" --speed 240 --noise-percent -2", "--noise-percent: must be >= 0 (got -2)"},
             {" --speed 240 --precontact-mm -0.1", "--precontact-mm: must be >= 0 (got -0.1)"}});
    for (const char* option : {"--per-candidate", "--null", "--out-of-library"}) {
        // each count given once: the one tested at -2, the others at 0 (given twice, CLI11 would
        // refuse the repeat instead, with exit 105, whatever the validator said)
        std::string command = "bench diagnose";
        for (const char* other : {"--per-candidate", "--null", "--out-of-library"})
            command += fmt::format(" {} {}", other, std::string(other) == option ? "-2" : "0");
        const auto o = cli(command);
        CAPTURE(option);
        CHECK(o.exit_code != 0);
        CHECK(o.err.find(fmt::format("{}: must be >= 0 (got -2)", option)) != std::string::npos);
        CHECK(o.out.empty());
    }
}
#endif

#if __has_include(<dem/version.hpp>)
TEST_CASE("bad options: synthesize-recording --effect refuses a parameter outside its physical domain, not one outside the fitting range") {
    const fs::path dir = scratch("bad_input_synth_effect");
    std::ofstream(dir / "curve.csv") << "displacement_mm,force_N\n0,0\n1,10\n2,5\n";
    const std::string base = "synthesize-recording --curve " + (dir / "curve.csv").string() + " --speed 240 --out " + (dir / "rec.csv").string();
    refused_each(base, dir / "rec.csv", {
             {" --effect machine_compliance=-0.1", "--effect machine_compliance: compliance_mm_per_N = -0.1 mm/N is not physical: it must be at least 0"},
             {" --effect blade_friction=-0.05", "--effect blade_friction: friction_coefficient = -0.05 is not physical: it must be at least 0"},
             {" --effect seating_offset=-1,2", "--effect seating_offset: toe_mm = -1 mm is not physical: it must be at least 0"},
             {" --effect seating_offset=0.2,0", "--effect seating_offset: toe_force_N = 0 N is not physical: it must be above 0"},
             {" --effect seating_offset=0.2,-3", "--effect seating_offset: toe_force_N = -3 N is not physical: it must be above 0"}});
    // 0.2 mm/N is physical, above the registry's 0 .. 0.05 that diagnose searches by default: written,
    // with a note on how to diagnose it
    auto o = cli(base + " --effect machine_compliance=0.2");
    CHECK(o.exit_code == 0);
    CHECK(fs::exists(dir / "rec.csv"));
    CHECK(o.err.find("note: --effect machine_compliance: compliance_mm_per_N = 0.2 mm/N is outside the range calibrate diagnose "
                     "searches by default (0 to 0.05); diagnose it with --range machine_compliance.compliance_mm_per_N=0:0.2") !=
          std::string::npos);
    fs::remove(dir / "rec.csv");
    o = cli(base + " --effect machine_compliance=0");  // the floor itself: nothing concealed, no note
    CHECK(o.exit_code == 0);
    CHECK(o.err.empty());
}
#endif

#if __has_include(<dem/version.hpp>)
TEST_CASE("bad options: bench diagnose with no case to run is refused, not an empty benchmark") {
    auto o = cli("bench diagnose --per-candidate 0 --null 0 --out-of-library 0");
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("nothing to run: --per-candidate 0, --null 0 and --out-of-library 0 give no case") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK(o.out.empty());
    o = cli("bench diagnose --only blade_friction --per-candidate 0 --null 0 --out-of-library 0");
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("nothing to run") != std::string::npos);
    CHECK(o.out.empty());
}
#endif

TEST_CASE("bad options: a negative --seed is refused, not read as 2^64 - 1") {
    const fs::path dir = scratch("bad_input_seed");
    const std::string out = (dir / "d.csv").string();
    auto o = cli("design bbd --factors 3 --seed -1 --out " + out);
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--seed: must be a whole number >= 0 (got -1)") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK_FALSE(fs::exists(out));
    o = cli("design bbd --factors 3 --seed 18 --out " + out);  // a seed is still a seed
    CHECK(o.exit_code == 0);
    CHECK(o.out.find("randomised with seed 18") != std::string::npos);
    o = cli("solve " + (dir / "fit.json").string() + " --target 30 --seed -3");
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--seed: must be a whole number >= 0 (got -3)") != std::string::npos);
}

TEST_CASE("bad options: an empty name in --factors (A,,B) is refused, not dropped") {
    const fs::path dir = scratch("bad_input_factor_names");
    const std::string out = (dir / "d.csv").string();
    auto o = cli("design pb --runs 12 --factors A,,B --out " + out);
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--factors: 'A,,B': name 2 is empty") != std::string::npos);
    CHECK(lines(o.err) == 1);
    CHECK_FALSE(fs::exists(out));
    o = cli("analyze " + std::string(DEMCAL_PAPER_DIR) + "/table11_box_behnken.csv --response Fm_N --factors X1,X2,X5,");
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--factors: 'X1,X2,X5,': name 4 is empty") != std::string::npos);
    o = cli("design pb --runs 12 --factors \" A, B ,C\" --out " + out);  // blanks around names are fine
    CHECK(o.exit_code == 0);
    CHECK(slurp(out).find("A,B,C") != std::string::npos);
}

TEST_CASE("bad output path: the reason a file cannot be written is given") {
    const fs::path dir = scratch("bad_input_out_reason");
    std::ofstream(dir / "file") << "x";
    auto o = cli("design pb --runs 12 --factors 3 --out " + (dir / "none" / "d.csv").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find((dir / "none" / "d.csv.tmp").string() + ": No such file or directory)") != std::string::npos);
    o = cli("design pb --runs 12 --factors 3 --out " + (dir / "file" / "d.csv").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find((dir / "file" / "d.csv.tmp").string() + ": Not a directory)") != std::string::npos);
    CHECK(lines(o.err) == 1);
}
