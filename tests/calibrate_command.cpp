// The external-command evaluator (command_evaluator.hpp) with a tiny shell "simulator": template
// rendering, the curve responses (the definitions of dem_core's Curve), every way a run can fail,
// the config's checks, and a whole calibration through it on the local and the (fake) SLURM
// executor with identical results.
#include <doctest/doctest.h>

#include "calibrate_support.hpp"
#include "calibrate/command_evaluator.hpp"
#include "calibrate/config.hpp"
#include "calibrate/store.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#if __has_include(<dem/curve.hpp>)
#include <dem/curve.hpp>
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using support::slurp;
using support::spit;

fs::path base() {
    static const fs::path dir = support::fake_slurm_root("demcal_command_test_");
    return dir;
}

// The "simulator": a linear spring of stiffness k = A * B^2 / 1000 N/mm loaded to 1 mm and then
// broken; it prints its stiffness and writes the curve. Its template has Python-like braces that
// name no value ({not_a_value}), which must survive rendering.
const char* const simulator = R"(# {not_a_value} stays as it is
A={A}
B={B}
awk -v a="$A" -v b="$B" 'BEGIN {
  k = a * b * b / 1000
  print "displacement_mm,force_N" > "curve.csv"
  for (i = 0; i <= 10; i++) printf "%.17g,%.17g\n", i / 10, k * i / 10 >> "curve.csv"
  printf "%.17g,%.17g\n", 1.1, 0 >> "curve.csv"
  printf "spring stiffness = %.17g N/mm\n", k
}'
)";

std::string config_text(const std::string& evaluator_extra, const std::string& command = "sh spring.sh") {
    return R"([calibration]
name = "command test"
[evaluator]
kind = "command"
command = ")" + command + R"("
templates = ["spring.sh.in"]
)" + evaluator_extra + R"(
[[target]]
response = "initial_slope_N_per_mm"
value = 60.0
[[factor]]
name = "A"
key = "spring.a"
low = 50
high = 150
[[factor]]
name = "B"
key = "spring.b"
low = 10
high = 30
[screening]
keep = 2
[response_surface]
center = 3
[verification]
replicates = 2
)";
}

const char* const curve_section = "[evaluator.curve]\nfile = \"curve.csv\"\n";

fs::path write_case(const std::string& name, const std::string& text) {
    const fs::path dir = base() / name;
    spit(dir / "spring.sh.in", simulator);
    spit(dir / "calibration.toml", text);
    return dir / "calibration.toml";
}

calibrate::Evaluation point(double a, double b) {
    calibrate::Evaluation e;
    e.stage = "test";
    e.overrides = {{"spring.a", calibrate::exact_text(a)}, {"spring.b", calibrate::exact_text(b)}};
    return e;
}

struct Outcome {
    int exit_code = 0;
    std::string out, err;
};

Outcome cli(const std::string& args, const fs::path& state) {
    fs::create_directories(state);
    const fs::path out = state / "stdout.txt", err = state / "stderr.txt";
    const std::string cmd = "env FAKE_SLURM='" + state.string() + "' PATH='" + DEMCAL_TEST_DATA + "/fake_slurm:" + std::getenv("PATH") +
                            "' '" + DEMCAL_CLI + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    return {WEXITSTATUS(status), slurp(out), slurp(err)};
}

}  // namespace

TEST_CASE("command: templates keep braces that name no value") {
    const std::map<std::string, std::string> v{{"E", "2e7"}, {"bonds.radius_mm", "0.5"}};
    CHECK(calibrate::render_template("E = {E}; r = {bonds.radius_mm}; d = {'a': 1}; {E}{E}", v) ==
          "E = 2e7; r = 0.5; d = {'a': 1}; 2e72e7");
    CHECK(calibrate::render_template("{unknown} {E", v) == "{unknown} {E");
    CHECK(calibrate::render_template("{\nE}", v) == "{\nE}");
}

TEST_CASE("command: the curve responses follow dem_core's definitions") {
    // A hand-computed curve: peak 4 N at 2 mm; half the peak is reached at the second point, so the
    // slope is the line through the first two (2 N/mm); energy to the peak = 1 + 3 N mm = 0.004 J.
    const auto r = calibrate::curve_responses({0, 1, 2, 3}, {0, 2, 4, 1});
    CHECK(r.at("peak_force_N") == doctest::Approx(4.0).epsilon(1e-15));
    CHECK(r.at("displacement_at_peak_mm") == doctest::Approx(2.0).epsilon(1e-15));
    CHECK(r.at("initial_slope_N_per_mm") == doctest::Approx(2.0).epsilon(1e-12));
    CHECK(r.at("energy_to_peak_J") == doctest::Approx(0.004).epsilon(1e-12));
    // A flat start: least squares over the points up to half the peak (0, 0, 1, 3 at 0..3 mm:
    // slope = 1 N/mm by the normal equations).
    const auto s = calibrate::curve_responses({0, 1, 2, 3, 4}, {0, 0, 1, 3, 6});
    CHECK(s.at("initial_slope_N_per_mm") == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(calibrate::curve_responses({}, {}).at("peak_force_N") == 0.0);
}

#if __has_include(<dem/curve.hpp>)
TEST_CASE("command: the curve responses equal dem_core's own measures of the same curve, which its run summary reports") {
    // an irregular curve: a toe, a noisy rise, a tie at the maximum (the first counts), a drop, a tail
    dem::Curve c;
    std::vector<double> d, f;
    for (int k = 0; k <= 400; ++k) {
        const double x = 0.01 * k;
        double y = x < 0.3 ? 2 * x * x : x < 2.0 ? 0.18 + 20 * (x - 0.3) + 0.7 * std::sin(37 * x) : std::max(1.0, 34.18 - 40 * (x - 2.0));
        if (k == 150 || k == 151) y = 40.0;  // the tie
        c.add(x / 4.0, x, y);
        d.push_back(x);
        f.push_back(y);
    }
    const auto r = calibrate::curve_responses(d, f);
    CHECK(r.at("peak_force_N") == doctest::Approx(c.peak_force_N()).epsilon(1e-14));
    CHECK(r.at("displacement_at_peak_mm") == doctest::Approx(c.displacement_at_peak_mm()).epsilon(1e-14));
    CHECK(r.at("displacement_at_peak_mm") == doctest::Approx(1.5).epsilon(1e-14));  // the first of the tie
    CHECK(r.at("initial_slope_N_per_mm") == doctest::Approx(c.initial_slope_N_per_mm()).epsilon(1e-12));
    CHECK(r.at("energy_to_peak_J") == doctest::Approx(c.energy_to_peak_J()).epsilon(1e-12));
}
#endif

TEST_CASE("command: one evaluation renders, runs and reads the curve and a pattern") {
    const auto path = write_case("one", config_text(std::string(curve_section) + R"(
[evaluator.responses.initial_slope_N_per_mm]
pattern = "spring stiffness = ([-+0-9.eE]+) N/mm"
scale = 2.0
)"));
    const auto config = calibrate::load_config(path);
    const auto ev = calibrate::make_evaluator(config);
    const auto r = ev->evaluate(point(100, 20));  // k = 100 * 400 / 1000 = 40 N/mm
    REQUIRE(r.ok);
    CHECK(r.responses.at("peak_force_N") == doctest::Approx(40.0).epsilon(1e-12));
    CHECK(r.responses.at("displacement_at_peak_mm") == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(r.responses.at("initial_slope_N_per_mm") == doctest::Approx(80.0).epsilon(1e-12));  // the pattern x scale
    CHECK(r.responses.at("energy_to_peak_J") == doctest::Approx(0.5 * 40 * 1 * 1e-3).epsilon(1e-12));
    CHECK(r.curve_csv.rfind("displacement_mm,force_N\n0,0\n0.1,4", 0) == 0);
    // The key covers the command, the template text and the response definitions.
    const std::string key = calibrate::evaluation_key(*ev, point(100, 20));
    const auto other = calibrate::load_config(write_case("one-b", config_text(curve_section)));
    CHECK(key != calibrate::evaluation_key(*calibrate::make_evaluator(other), point(100, 20)));
}

TEST_CASE("command: a CSV column, last, max or min, and kept work directories") {
    std::string responses;
    for (const char* name : {"peak_force_N", "displacement_at_peak_mm", "initial_slope_N_per_mm", "energy_to_peak_J"}) {
        const std::string reduce = std::string(name) == "peak_force_N" ? "max" : std::string(name) == "energy_to_peak_J" ? "min" : "last";
        responses += std::string("[evaluator.responses.") + name + "]\nfile = \"curve.csv\"\ncolumn = \"" +
                     (std::string(name) == "displacement_at_peak_mm" ? "displacement_mm" : "force_N") + "\"\nreduce = \"" + reduce + "\"\n";
    }
    const auto path = write_case("columns", config_text("work_dir = \"work\"\n" + responses));
    const auto ev = calibrate::make_evaluator(calibrate::load_config(path));
    auto e = point(100, 20);
    e.key = "0123456789abcdef";
    const auto r = ev->evaluate(e);
    CHECK(r.responses.at("peak_force_N") == doctest::Approx(40.0).epsilon(1e-12));         // max of force_N
    CHECK(r.responses.at("initial_slope_N_per_mm") == 0.0);                                 // last force_N (broken)
    CHECK(r.responses.at("displacement_at_peak_mm") == doctest::Approx(1.1).epsilon(1e-12)); // last displacement
    CHECK(r.responses.at("energy_to_peak_J") == 0.0);                                       // min of force_N
    CHECK(r.curve_csv.empty());  // no [evaluator.curve]
    CHECK(slurp(base() / "columns" / "work" / e.key / "spring.sh").find("A=100\nB=20\n") != std::string::npos);
    CHECK(slurp(base() / "columns" / "work" / e.key / "spring.sh").find("# {not_a_value} stays as it is") == 0);
}

TEST_CASE("command: every failure names the work directory and the cause") {
    const auto fails = [](const std::string& name, const std::string& evaluator_extra, const std::string& command, const std::string& needle) {
        const auto path = write_case(name, config_text(evaluator_extra, command));
        const auto ev = calibrate::make_evaluator(calibrate::load_config(path));
        std::string message;
        try {
            (void)ev->evaluate(point(100, 20));
        } catch (const std::exception& ex) {
            message = ex.what();
        }
        CHECK_MESSAGE(message.find(needle) != std::string::npos, message);
        CHECK_MESSAGE(message.rfind("command (work dir ", 0) == 0, message);
        return message;
    };
    fails("exit", curve_section, "echo boom >&2; exit 3", "`echo boom >&2; exit 3` failed (exit status 3): boom");
    fails("timeout", "timeout_s = 0.3\n" + std::string(curve_section), "sleep 5", "`sleep 5` failed (timed out after 0.3 s)");
    fails("no-file", "[evaluator.curve]\nfile = \"other.csv\"\n", "sh spring.sh", ": the command wrote no other.csv");
    fails("no-column", "[evaluator.curve]\nfile = \"curve.csv\"\nforce = \"F\"\n", "sh spring.sh",
          ": curve.csv has no column 'F' (columns: displacement_mm, force_N)");
    fails("not-number", curve_section, "printf 'displacement_mm,force_N\\n0,abc\\n' > curve.csv",
          ": curve.csv:2: 'abc' in column force_N is not a finite number");
    fails("ragged", curve_section, "printf 'displacement_mm,force_N\\n0\\n' > curve.csv", ": curve.csv:2: 1 cells, the header has 2");
    fails("no-match", std::string(curve_section) + "[evaluator.responses.peak_force_N]\npattern = \"peak = ([0-9.]+)\"\n", "sh spring.sh",
          ": response peak_force_N: pattern 'peak = ([0-9.]+)' matches nothing in stdout");
    fails("no-group", std::string(curve_section) + "[evaluator.responses.peak_force_N]\npattern = \"stiffness\"\n", "sh spring.sh",
          "matches nothing in stdout (it needs a capture group)");
    fails("bad-regex", std::string(curve_section) + "[evaluator.responses.peak_force_N]\npattern = \"([0-9\"\n", "sh spring.sh",
          ": response peak_force_N: pattern '([0-9' is not a valid regex");
    // A failed run keeps its temporary work directory for inspection; a good one removes it.
    const std::string m = fails("kept", curve_section, "exit 1", "failed (exit status 1)");
    const std::string dir = m.substr(18, m.find(')') - 18);
    CHECK(fs::is_regular_file(fs::path(dir) / "spring.sh"));
    fs::remove_all(dir);
}

TEST_CASE("command: the config's checks") {
    const auto rejected = [](const std::string& name, const std::string& text, const std::string& needle) {
        std::string message;
        try {
            (void)calibrate::load_config(write_case(name, text));
        } catch (const std::exception& ex) {
            message = ex.what();
        }
        CHECK_MESSAGE(message.find(needle) != std::string::npos, message);
    };
    rejected("cfg-no-source", config_text(""),
             "key 'evaluator.responses': 'peak_force_N' has no source: give [evaluator.curve] (a force–displacement CSV) or "
             "[evaluator.responses.peak_force_N]");
    rejected("cfg-empty-command", config_text(curve_section, ""), "key 'evaluator.command': must not be empty");
    std::string missing_template = config_text(curve_section);
    missing_template.replace(missing_template.find("spring.sh.in"), 12, "nosuch.in");
    rejected("cfg-missing-template", missing_template, "key 'evaluator.templates': template file '");
    rejected("cfg-both", config_text(std::string(curve_section) + "[evaluator.responses.peak_force_N]\npattern = \"x(1)\"\ncolumn = \"F\"\nfile = \"a.csv\"\n"),
             "key 'evaluator.responses.peak_force_N.column': give either column (a CSV column) or pattern (a regex)");
    rejected("cfg-column-file", config_text(std::string(curve_section) + "[evaluator.responses.peak_force_N]\ncolumn = \"F\"\n"),
             "key 'evaluator.responses.peak_force_N.file': a CSV column needs the file it is in");
    rejected("cfg-unknown-response", config_text(std::string(curve_section) + "[evaluator.responses.stiffness]\npattern = \"(1)\"\n"),
             "key 'evaluator.responses.stiffness': 'stiffness' is not one of: peak_force_N");
    rejected("cfg-unknown-key", config_text("comand = \"x\"\n" + std::string(curve_section)), "key 'evaluator.comand': unknown key");
}

TEST_CASE("command: a whole calibration, on the local and the SLURM executor alike") {
    // k = A B^2 / 1000 on A in [50, 150], B in [10, 30] (2.5 .. 135 N/mm): the target 60 N/mm lies inside.
    const auto path = write_case("pipeline", config_text(std::string(curve_section) + R"(
[evaluator.responses.initial_slope_N_per_mm]
pattern = "spring stiffness = ([-+0-9.eE]+) N/mm"
)"));
    const fs::path local = base() / "pipeline" / "local", slurm = base() / "pipeline" / "slurm";
    Outcome o = cli("run '" + path.string() + "' --out '" + local.string() + "' --jobs 2 --quiet --no-report", base() / "pipeline" / "s1");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    o = cli("run '" + path.string() + "' --out '" + slurm.string() + "' --executor slurm --poll 0.02 --grace 0 --quiet --no-report",
            base() / "pipeline" / "s2");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    json a = json::parse(slurp(local / "summary.json")), b = json::parse(slurp(slurm / "summary.json"));
    a.erase("timings_s");
    b.erase("timings_s");
    CHECK(a.dump() == b.dump());
    CHECK(a["status"] == "ok");
    CHECK(a["verification"]["accepted"] == true);
    // The verified stiffness: the simulator's exact k at the chosen A, B, within the 2 % acceptance.
    const double A = a["parameters"]["A"]["value"], B = a["parameters"]["B"]["value"];
    CHECK(a["verification"]["mean"].get<double>() == doctest::Approx(A * B * B / 1000).epsilon(1e-12));
    CHECK(std::abs(a["verification"]["mean"].get<double>() - 60.0) / 60.0 < 0.02);
}

TEST_CASE("command: a simulator not installed is named in the run's error, and a rerun once it is retries the stored failures") {
    // The simulator (an absolute path in the command) is not installed for the first run, so every
    // evaluation fails; it is for the second, into the same run directory with the same config.
    const fs::path dir = base() / "retry";
    const fs::path simulator_bin = dir / "bin" / "demcal_sim";
    const std::string responses = std::string(curve_section) + R"(
[evaluator.responses.initial_slope_N_per_mm]
pattern = "spring stiffness = ([-+0-9.eE]+) N/mm"
)";
    const auto path = write_case("retry", config_text(responses, "'" + simulator_bin.string() + "' spring.sh"));
    const fs::path run = dir / "run";
    Outcome o = cli("run '" + path.string() + "' --out '" + run.string() + "' --jobs 2 --quiet --no-report", dir / "s1");
    CHECK(o.exit_code == 1);
    const std::string last = o.err.substr(o.err.rfind("calibrate: error: ") == std::string::npos ? 0 : o.err.rfind("calibrate: error: "));
    CHECK_MESSAGE(last.find("screening: only 0 of ") != std::string::npos, o.err);
    CHECK_MESSAGE(last.find("; the first failure (screening point 1, replicate 1): command (work dir ") != std::string::npos, o.err);
    CHECK_MESSAGE(last.find("demcal_sim: not found") != std::string::npos, o.err);
    CHECK_MESSAGE(last.find(" failed for this reason)") != std::string::npos, o.err);
    CHECK_MESSAGE(last.find("(all ") != std::string::npos, o.err);  // the same cause, whatever each one's work directory
    CHECK(std::count(last.begin(), last.end(), '\n') == 1);
    const json failed = json::parse(slurp(run / "summary.json"));
    REQUIRE(failed["failures"].size() > 0);
    CHECK(failed["failures"][0]["attempts"] == 2);  // within a run, faults.retries = 1 as documented
    const int stored = static_cast<int>(failed["evaluations"]["total"].get<int>());

    // "Installed" now: the same run directory resumes, running every stored failure again.
    spit(simulator_bin, "#!/bin/sh\nexec sh \"$@\"\n");
    fs::permissions(simulator_bin, fs::perms::owner_all, fs::perm_options::add);
    o = cli("run '" + path.string() + "' --out '" + run.string() + "' --jobs 2 --no-report", dir / "s2");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK_MESSAGE(o.err.find(" already in the run store, ") != std::string::npos, o.err);
    CHECK_MESSAGE(o.err.find(" stored failures of an earlier run retried") != std::string::npos, o.err);
    const json ok = json::parse(slurp(run / "summary.json"));
    CHECK(ok["status"] == "ok");
    CHECK(ok["failures"].empty());
    CHECK(ok["evaluations"]["reused"] == 0);
    CHECK(ok["evaluations"]["computed"].get<int>() >= stored);
    // A third run reuses everything: successes are not run again.
    o = cli("run '" + path.string() + "' --out '" + run.string() + "' --jobs 2 --quiet --no-report", dir / "s3");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const json again = json::parse(slurp(run / "summary.json"));
    CHECK(again["evaluations"]["computed"] == 0);
}
