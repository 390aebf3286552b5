// The command line end to end: design -> analyze -> solve on the paper's tables, and every bad
// input the foundation issue lists: one line naming the file, row or option; exit non-zero; no
// partial output file.
#include <doctest/doctest.h>
#include "doe/csv.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Outcome {
    int exit_code = 0;
    std::string out, err;
};

fs::path scratch() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("demcal_cli_test_" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

Outcome run(const std::string& args) {
    const auto out = scratch() / "stdout.txt", err = scratch() / "stderr.txt";
    const std::string cmd = std::string("\"") + DEMCAL_CLI + "\" " + args + " >\"" + out.string() + "\" 2>\"" +
                            err.string() + "\" </dev/null";
    const int status = std::system(cmd.c_str());
    return {WEXITSTATUS(status), doe::read_file_text(out), doe::read_file_text(err)};
}

std::string paper(const char* file) { return std::string(DEMCAL_PAPER_DIR) + "/" + file; }
std::string data(const char* file) { return std::string(DEMCAL_TEST_DATA) + "/" + file; }

int count_lines(const std::string& text) {
    int n = 0;
    for (char c : text) n += c == '\n';
    return n;
}

// A bad input: non-zero exit, a single error line that contains `needle`, and no output file.
void check_rejected(const std::string& args, const std::string& needle, const fs::path& output) {
    fs::remove(output);
    const Outcome o = run(args);
    INFO("args: " << args << "\nstderr: " << o.err);
    CHECK(o.exit_code != 0);
    CHECK(o.err.find(needle) != std::string::npos);
    CHECK(count_lines(o.err) == 1);
    CHECK_FALSE(fs::exists(output));
    CHECK_FALSE(fs::exists(output.string() + ".tmp"));
}

}  // namespace

TEST_CASE("design pb writes Table 7's coded columns in its run order") {
    const auto csv = scratch() / "pb.csv";
    const Outcome o = run("design pb --runs 12 --factors X1,X2,X3,X4,X5 --levels " +
                          paper("table06_pb_factor_levels.csv") + " --out " + csv.string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    std::ifstream ours(csv), table(paper("table07_plackett_burman.csv"));
    std::string header, line, expected;
    std::getline(ours, header);
    std::getline(table, expected);
    CHECK(header.find("X1_natural") != std::string::npos);  // natural columns when levels are given
    int rows = 0;
    while (std::getline(table, expected)) {
        REQUIRE(std::getline(ours, line));
        // Ours: run,std_order,X1..X5,...; Table 7: run,X1..X5,Fm_N. Compare the five coded cells.
        std::stringstream a(line), b(expected);
        std::string ca, cb;
        std::getline(a, ca, ',');
        std::getline(a, ca, ',');
        std::getline(b, cb, ',');
        for (int f = 0; f < 5; ++f) {
            std::getline(a, ca, ',');
            std::getline(b, cb, ',');
            CHECK(std::stod(ca) == std::stod(cb));  // exact: coded ±1 (Table 7)
        }
        ++rows;
    }
    CHECK(rows == 12);
}

TEST_CASE("analyze -> solve on Table 11: JSON keys, and solutions that predict 35.68 N") {
    const auto fit = scratch() / "fit.json", sol = scratch() / "solve.json";
    Outcome o = run("analyze " + paper("table11_box_behnken.csv") + " --response Fm_N --factors X1,X2,X5 --model quadratic"
                    " --levels " + paper("table10_bbd_factor_levels.csv") + " --json " + fit.string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.out.find("Lack of Fit") != std::string::npos);
    const auto j = nlohmann::json::parse(doe::read_file_text(fit));
    for (const char* key : {"terms", "anova", "fit"}) CHECK(j.contains(key));
    for (const char* key : {"model", "residual", "lack_of_fit", "pure_error", "total"}) CHECK(j["anova"].contains(key));
    for (const char* key : {"r2", "adj_r2", "pred_r2", "press", "adeq_precision", "std_dev", "mean", "cv_percent"})
        CHECK(j["fit"].contains(key));
    CHECK(j["terms"][0]["term"] == "Intercept");
    // Table 12: R² 0.9969 (printed to 4 decimals).
    CHECK(j["fit"]["r2"].get<double>() == doctest::Approx(0.9969).epsilon(0.00006).scale(0));

    o = run("solve " + fit.string() + " --target 35.68 --json " + sol.string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto s = nlohmann::json::parse(doe::read_file_text(sol));
    REQUIRE(s["solutions"].size() >= 3);  // a 2-D solution surface: several distinct points
    for (const auto& solution : s["solutions"]) {
        CHECK(solution["predicted"].get<double>() == doctest::Approx(35.68).epsilon(1e-6));  // the target
        CHECK(solution["natural"].contains("X1"));
        for (const char* f : {"X1", "X2", "X5"}) CHECK(std::abs(solution["coded"][f].get<double>()) <= 1.0 + 1e-9);
    }
    CHECK(s["solution_set_dimension"] == 2);
}

TEST_CASE("solve with a target the model cannot reach: the closest point is reported and written, and the exit is 1") {
    const auto fit = scratch() / "fit_unreachable.json", sol = scratch() / "solve_unreachable.json";
    Outcome o = run("analyze " + paper("table11_box_behnken.csv") + " --response Fm_N --factors X1,X2,X5 --model quadratic"
                    " --levels " + paper("table10_bbd_factor_levels.csv") + " --json " + fit.string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // Table 11's Fm_N runs from 11.96 to 52.98 N (the quadratic reaches about 4.8 .. 52.8 in the cube): 500 N is far outside
    o = run("solve " + fit.string() + " --target 500 --json " + sol.string());
    CHECK(o.exit_code == 1);  // as calibrate run exits for the same situation: a script must not take it for a solution
    CHECK(o.out.find("is outside what the model reaches") != std::string::npos);
    CHECK(o.out.find("closest reachable point (coded):") != std::string::npos);
    CHECK(count_lines(o.err) == 1);
    CHECK(o.err.find("calibrate: error: no solution: target 500 is outside what the model reaches") == 0);
    CHECK(o.err.find("the closest reachable point is in " + sol.string()) != std::string::npos);
    REQUIRE(fs::exists(sol));  // the closest point is still written
    const auto s = nlohmann::json::parse(doe::read_file_text(sol));
    CHECK(s["reachable"] == false);
    CHECK(s["solutions"].empty());
    // the closest value is the reachable maximum, as written beside it (same double, no tolerance)
    CHECK(s["closest"]["value"].get<double>() == s["reachable_range"][1].get<double>());
    // and where, in the factors' own units too: Table 10's levels, centre + coded × half-range
    const std::map<std::string, std::pair<double, double>> table10 = {{"X1", {4e10, 1e10}}, {"X2", {4e10, 1e10}}, {"X5", {0.50, 0.05}}};
    for (const auto& [f, level] : table10) {
        REQUIRE(s["closest"]["natural"].contains(f));
        const double coded = s["closest"]["coded"][f].get<double>();
        CHECK(s["closest"]["natural"][f].get<double>() == doctest::Approx(level.first + coded * level.second).epsilon(1e-9));
    }
    CHECK(o.out.find("closest reachable point (natural):") != std::string::npos);
    // without --json: the same exit, the report on stdout
    o = run("solve " + fit.string() + " --target 500");
    CHECK(o.exit_code == 1);
    CHECK(o.out.find("closest reachable point (coded):") != std::string::npos);
    CHECK(o.err.find("the closest reachable point is reported above") != std::string::npos);
}

TEST_CASE("analyze without replicates has no lack-of-fit row and says why") {
    const Outcome o = run("analyze " + data("calibrate_bbd_one_center.csv") + " --response Fm_N --factors X1,X2,X5");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.out.find("Lack of Fit") == std::string::npos);
    CHECK(o.out.find("replicate") != std::string::npos);
}

namespace {

// Table 11 in natural units (Table 10's levels: X1, X2 3e10..5e10 N/m3, X5 0.45..0.55 mm), X5
// multiplied by `x5_scale` (1e-3: in m) and, where `edit_row` > 0, that run's X1 set to `x1`.
fs::path natural_table11(const std::string& name, double x5_scale, int edit_row = 0, double x1 = 0) {
    const fs::path path = scratch() / name;
    std::ifstream in(paper("table11_box_behnken.csv"));
    std::ofstream out(path);
    std::string line;
    std::getline(in, line);
    out << line << "\n";
    while (std::getline(in, line)) {
        int run = 0;
        double c1 = 0, c2 = 0, c5 = 0, fm = 0;
        REQUIRE(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%lf", &run, &c1, &c2, &c5, &fm) == 5);
        const double n1 = run == edit_row ? x1 : 4e10 + 1e10 * c1;
        out << run << "," << n1 << "," << 4e10 + 1e10 * c2 << "," << (0.50 + 0.05 * c5) * x5_scale << "," << fm << "\n";
    }
    return path;
}

}  // namespace

TEST_CASE("analyze --natural: values in the levels' units fit as coded ones, and values far outside them are refused") {
    const auto out = scratch() / "natural.json";
    const std::string levels = " --levels " + paper("table10_bbd_factor_levels.csv") + " --natural --json " + out.string();
    const std::string args = " --response Fm_N --factors X1,X2,X5" + levels;
    const Outcome o = run("analyze " + natural_table11("natural_mm.csv", 1.0).string() + args);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(nlohmann::json::parse(doe::read_file_text(out))["fit"]["r2"].get<double>() ==
          doctest::Approx(0.9969).epsilon(0.00006).scale(0));  // Table 12, as from the coded table
    // A CCD's axial point at coded 2 (X1 = 6e10) is a design point, not a unit mistake.
    CHECK(run("analyze " + natural_table11("natural_axial.csv", 1.0, 13, 6e10).string() + args).exit_code == 0);
    // X5 in m: the first run (line 2) is at the centre, 0.0005 m, 10 half-ranges below it.
    const fs::path metres = natural_table11("natural_m.csv", 1e-3);
    check_rejected("analyze " + metres.string() + args,
                   metres.string() + ":2: factor X5 = 0.0005 lies outside its levels [0.45, 0.55] mm by far (coded -9.99): "
                   "the wrong unit?", out);
    // One run 3 half-ranges out, which no alias reveals (the fit would take it).
    check_rejected("analyze " + natural_table11("natural_far.csv", 1.0, 5, 7e10).string() + args,
                   "natural_far.csv:6: factor X1 = 7e+10 lies outside its levels [3e+10, 5e+10] N/m3 by far (coded 3)", out);
    // A value a log scale cannot code is named by its line too.
    const fs::path log_levels = scratch() / "log_levels.csv";
    std::ofstream(log_levels) << "code,unit,low,high,scale\nX1,N/m3,3e10,5e10,log\nX2,N/m3,3e10,5e10,linear\nX5,mm,0.45,0.55,linear\n";
    check_rejected("analyze " + natural_table11("natural_negative.csv", 1.0, 3, -4e10).string() +
                       " --response Fm_N --factors X1,X2,X5 --natural --levels " + log_levels.string() + " --json " + out.string(),
                   "natural_negative.csv:4: factor X1: log-coded value must be positive", out);
}

TEST_CASE("bad input: one line naming the file, row or option, and no output file") {
    const auto out = scratch() / "never.json";
    const std::string json = " --json " + out.string();
    const std::string t11 = paper("table11_box_behnken.csv");
    SUBCASE("missing response column") {
        check_rejected("analyze " + t11 + " --response Fm --factors X1,X2,X5" + json, "no column 'Fm'", out);
    }
    SUBCASE("misspelt factor column") {
        check_rejected("analyze " + t11 + " --response Fm_N --factors X1,X2,X6" + json, "no column 'X6'", out);
    }
    SUBCASE("non-numeric cell names file and line") {
        check_rejected("analyze " + data("calibrate_non_numeric.csv") + " --response Fm_N --factors X1,X2,X5" + json,
                       "calibrate_non_numeric.csv:3", out);
    }
    SUBCASE("NaN cell") {
        check_rejected("analyze " + data("calibrate_nan.csv") + " --response Fm_N --factors X1,X2,X5" + json,
                       "calibrate_nan.csv:3", out);
    }
    SUBCASE("ragged row") {
        check_rejected("analyze " + data("calibrate_ragged.csv") + " --response Fm_N --factors X1,X2,X5" + json,
                       "calibrate_ragged.csv:3", out);
    }
    SUBCASE("empty file") {
        check_rejected("analyze " + data("calibrate_empty.csv") + " --response Fm_N --factors X1,X2,X5" + json,
                       "calibrate_empty.csv", out);
    }
    SUBCASE("fewer runs than model terms") {
        check_rejected("analyze " + data("calibrate_few_runs.csv") + " --response Fm_N --factors X1,X2,X5" + json,
                       "runs", out);
    }
    SUBCASE("aliased model: a quadratic on a Plackett-Burman design") {
        check_rejected("analyze " + paper("table07_plackett_burman.csv") +
                           " --response Fm_N --factors X1,X2,X3,X4,X5 --model quadratic" + json,
                       "12 runs are too few for a model of 21 terms", out);
    }
    SUBCASE("low >= high in the levels") {
        check_rejected("analyze " + t11 + " --response Fm_N --factors X1,X2,X5 --levels " +
                           data("calibrate_levels_low_high.csv") + json,
                       "calibrate_levels_low_high.csv:3", out);
    }
    SUBCASE("unknown option") {
        check_rejected("analyze " + t11 + " --response Fm_N --factors X1,X2,X5 --modle linear" + json, "--modle", out);
    }
    SUBCASE("a misspelt command is named, not 'a subcommand is required'") {
        check_rejected("desing pb --runs 12 --factors X1,X2 --out " + out.string(), "unknown command 'desing' (commands: design, analyze", out);
    }
    SUBCASE("a misspelt option is named even where a required one is missing") {
        check_rejected("design pb --runs 12 --factor X1,X2 --out " + out.string(), "'calibrate design pb' has no option --factor", out);
    }
    SUBCASE("unknown model") {
        check_rejected("analyze " + t11 + " --response Fm_N --factors X1,X2,X5 --model cubic" + json, "cubic", out);
    }
    SUBCASE("solve: fit file that does not exist") {
        check_rejected("solve " + (scratch() / "missing.json").string() + " --target 35.68" + json, "missing.json", out);
    }
    SUBCASE("design: too many factors for the runs") {
        check_rejected("design pb --runs 12 --factors 12 --out " + out.string(), "12", out);
    }
}

#if __has_include(<dem/version.hpp>)
#include "dem_support.hpp"

namespace {
// The shared short straw (dem_support.hpp) on one thread as DIR/straw.toml, its blade travel in mm.
fs::path straw_scenario(const fs::path& dir, const std::string& travel_mm) {
    fs::create_directories(dir);
    const fs::path scenario = dir / "straw.toml";
    std::ofstream(scenario) << dem_test::short_straw("1", travel_mm);
    return scenario;
}
}  // namespace

TEST_CASE("simulate --check-quasi-static: a failed check exits non-zero and says why, the results written") {
    const fs::path dir = scratch() / "qs";
    const fs::path scenario = straw_scenario(dir, "2.0");
    // a tolerance no rerun meets, the energy criterion out of the way: the force criterion fails
    const Outcome failed = run("simulate " + scenario.string() + " --out " + (dir / "a").string() +
                               " --check-quasi-static --quiet --set quasi_static.tolerance=1e-9 --set quasi_static.max_kinetic_to_elastic=1e9");
    CHECK(failed.exit_code != 0);
    CHECK(failed.err.find("--check-quasi-static failed: peak") != std::string::npos);
    CHECK(failed.err.find("tolerance 0 %); the results are written to " + (dir / "a").string()) != std::string::npos);
    CHECK(count_lines(failed.err) == 1);
    CHECK(fs::exists(dir / "a" / "curve.csv"));
    CHECK(fs::exists(dir / "a" / "summary.json"));
    const Outcome passed = run("simulate " + scenario.string() + " --out " + (dir / "b").string() +
                               " --check-quasi-static --quiet --set quasi_static.tolerance=1e9 --set quasi_static.max_kinetic_to_elastic=1e9");
    CHECK(passed.exit_code == 0);
    CHECK(passed.out.find("quasi-static passed") != std::string::npos);
    // without the check asked for, the energy criterion's verdict is reported, not an error
    const Outcome unasked = run("simulate " + scenario.string() + " --out " + (dir / "c").string() +
                                " --quiet --set quasi_static.max_kinetic_to_elastic=1e-12");
    CHECK(unasked.exit_code == 0);
    // only the energy ratio is known without the rerun: reported as that, not as the check's verdict
    CHECK(unasked.out.find("kinetic/elastic energy ") != std::string::npos);
    CHECK(unasked.out.find("(quasi-static by energy: NOT, above 1e-12; --check-quasi-static reruns slower)") != std::string::npos);
    CHECK(unasked.out.find("quasi-static FAILED") == std::string::npos);
}

TEST_CASE("simulate without --check-quasi-static reports the energy ratio, not a quasi-static verdict") {
    const fs::path dir = scratch() / "qs_energy";
    const fs::path scenario = straw_scenario(dir, "1.0");
    const Outcome o = run("simulate " + scenario.string() + " --out " + (dir / "a").string() + " --quiet --set quasi_static.max_kinetic_to_elastic=1e9");
    CHECK(o.exit_code == 0);
    CHECK(o.out.find("(quasi-static by energy; --check-quasi-static reruns slower)") != std::string::npos);
    CHECK(o.out.find("quasi-static passed") == std::string::npos);
}

TEST_CASE("simulate --params: a calibrated parameter set applies before --set, and its unknown key names the file") {
    const fs::path dir = scratch() / "params";
    const fs::path scenario = straw_scenario(dir, "2.0");
    const fs::path params = dir / "parameters.toml";
    // as `calibrate run` writes it: comments, dotted keys, a vector
    std::ofstream(params) << "# Calibrated parameters: straw (peak)\n# Generated by `calibrate run`\nbonds.radius_mm = 0.3  # X5, mm, calibrated\n"
                             "walls.blade.center_mm = [ 4.0, 0.0, 3.0 ]  # fixed by the config\n";
    auto peak_of = [&](const std::string& extra, const std::string& out) {
        const Outcome o = run("simulate " + scenario.string() + " --out " + (dir / out).string() + " --quiet " + extra);
        INFO("stderr: " << o.err);
        REQUIRE(o.exit_code == 0);
        std::ifstream f(dir / out / "summary.json");
        return nlohmann::json::parse(f).at("peak_force_N").get<double>();
    };
    const double base = peak_of("", "base");
    const double with_params = peak_of("--params " + params.string(), "p");
    const double with_set = peak_of("--set bonds.radius_mm=0.3", "s");
    CHECK(with_params != base);
    CHECK(with_params == with_set);
    // --set wins over the parameter set
    CHECK(peak_of("--params " + params.string() + " --set bonds.radius_mm=0.4", "ps") == base);
    // summary.json says how the run was asked for (what a recording made from it reports)
    CHECK(nlohmann::json::parse(std::ifstream(dir / "ps" / "summary.json")).at("command") ==
          "calibrate simulate " + scenario.string() + " --params " + params.string() + " --set bonds.radius_mm=0.4");
    const fs::path bad = dir / "bad.toml";
    std::ofstream(bad) << "# a set from another scenario\nbonds.radius_m = 0.3\n";
    check_rejected("simulate " + scenario.string() + " --params " + bad.string() + " --out " + (dir / "bad").string() + " --quiet",
                   bad.string() + ":2: parameter 'bonds.radius_m' (--params): ", dir / "bad" / "summary.json");
    check_rejected("simulate " + scenario.string() + " --params " + bad.string() + " --out " + (dir / "bad").string() + " --quiet",
                   "unknown key 'bonds.radius_m'", dir / "bad" / "summary.json");
}
#endif
