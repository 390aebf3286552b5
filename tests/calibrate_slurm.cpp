// The SLURM executor against a fake scheduler (tests/data/fake_slurm: sbatch, squeue and sacct as
// shell scripts put first on PATH), so these run on every machine: submission as job arrays,
// results identical to the local executor, resubmission of a timed-out task, a killed and
// restarted coordinator adopting queued tasks, and every error message the issue lists. The real
// one-node cluster is scripts/slurm-test.sh.
#include <doctest/doctest.h>

#include "calibrate_support.hpp"
#include "calibrate/config.hpp"
#include "calibrate/slurm.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using support::slurp;
using support::spit;

fs::path base() {
    static const fs::path dir = support::fake_slurm_root("demcal_slurm_test_");
    return dir;
}

// The closed-form stand-in model (evaluation.cpp) with packing noise, screening centre points and
// verification replicates: 36 evaluations over five stages, in well under a second.
const char* const model_config = R"([calibration]
name = "slurm test"
seed = 7
[evaluator]
kind = "model"
base = 30.0
curvature = 0.3
noise_cv = 0.01
[evaluator.exponents]
E = 0.8
G = 0.4
R = 1.2
D = 0.05
F = -0.02
[[target]]
response = "peak_force_N"
value = 35.68
[[factor]]
name = "E"
key = "bonds.normal_stiffness_N_m3"
low = 1e10
high = 1e11
scale = "log"
[[factor]]
name = "G"
key = "bonds.tangential_stiffness_N_m3"
low = 1e10
high = 1e11
scale = "log"
[[factor]]
name = "R"
key = "bonds.radius_mm"
low = 0.3
high = 0.6
[[factor]]
name = "D"
key = "a.d"
low = 1
high = 2
[[factor]]
name = "F"
key = "a.f"
low = 1
high = 2
[screening]
keep = 3
center_replicates = 2
[verification]
replicates = 3
)";

fs::path config_file() {
    const fs::path p = base() / "model.toml";
    if (!fs::exists(p)) spit(p, model_config);
    return p;
}

struct Outcome {
    int exit_code = 0;
    std::string out, err;
};

/// Runs the calibrate CLI with the fake scheduler first on PATH and its state in `state`.
Outcome cli(const std::string& args, const fs::path& state, const std::string& path_prefix = "", const std::string& wrap = "") {
    fs::create_directories(state);
    const fs::path out = state / "stdout.txt", err = state / "stderr.txt";
    const std::string path = path_prefix.empty() ? std::string(DEMCAL_TEST_DATA) + "/fake_slurm:" + std::getenv("PATH") : path_prefix;
    const std::string cmd = "env FAKE_SLURM='" + state.string() + "' PATH='" + path + "' " + wrap + " '" + DEMCAL_CLI + "' " + args +
                            " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), slurp(out), slurp(err)};
}

std::string slurm_run(const fs::path& run_dir, const std::string& extra = "") {
    return "run '" + config_file().string() + "' --out '" + run_dir.string() + "' --quiet --no-report --executor slurm --poll 0.02 --grace 0 " + extra;
}

json summary_without_timings(const fs::path& run_dir) {
    json j = json::parse(slurp(run_dir / "summary.json"));
    j.erase("timings_s");
    return j;
}

/// The reference: the same config on the local thread pool.
const json& local_summary() {
    static const json j = [] {
        const fs::path dir = base() / "local";
        const Outcome o = cli("run '" + config_file().string() + "' --out '" + dir.string() + "' --jobs 2 --quiet --no-report", base() / "local-state");
        REQUIRE_MESSAGE(o.exit_code == 0, o.err);
        return summary_without_timings(dir);
    }();
    return j;
}

/// The top-level keys where two summaries differ ("" when equal), so a failure prints a line, not the run.
std::string differences(const json& a, const json& b) {
    std::string keys;
    for (const auto& [k, v] : a.items())
        if (!b.contains(k) || b[k] != v) keys += k + " ";
    for (const auto& [k, v] : b.items())
        if (!a.contains(k)) keys += k + " ";
    return keys;
}

int count(const std::string& text, const std::string& needle) {
    int n = 0;
    for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
    return n;
}

int lines(const std::string& text) { return count(text, "\n"); }

}  // namespace

TEST_CASE("slurm: each stage is one job array and the results equal the local executor's") {
    const fs::path state = base() / "plain", run_dir = state / "run";
    const Outcome o = cli(slurm_run(run_dir), state);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // Five batches: screening, the centre replicates, steepest, response surface, verification
    // (the counts of the stand-in config: 12 + 2 + 4 + 15 + 3 = 36 computed evaluations).
    const std::string log = slurp(state / "sbatch.log");
    CHECK(lines(log) == 5);
    CHECK(count(log, "--array=0-11 ") == 1);     // the 12-run Plackett–Burman design in one array
    CHECK(count(log, "--array=0-14 ") == 1);     // the 15-run Box–Behnken design
    CHECK(count(log, "--job-name=demcal-screening-1") == 1);
    const json batch = json::parse(slurp(run_dir / "slurm" / "screening-1.json"));
    CHECK(batch["evaluations"].size() == 12);
    CHECK(batch["config_text"].get<std::string>() == model_config);
    CHECK(slurp(run_dir / "slurm" / "screening-1.sh").find("evaluate '" + fs::absolute(run_dir).lexically_normal().string() + "' 'screening-1':\"$SLURM_ARRAY_TASK_ID\"") != std::string::npos);
    const json s = summary_without_timings(run_dir);
    CHECK(s["evaluations"]["computed"] == 36);
    CHECK(differences(s, local_summary()) == "");  // bit for bit, apart from timings
    CHECK(fs::is_empty(run_dir / "slurm" / "scratch"));  // every task moved its record into place
}

TEST_CASE("slurm: --max-array limits the running tasks of an array") {
    const fs::path state = base() / "max-array", run_dir = state / "run";
    const Outcome o = cli(slurm_run(run_dir, "--max-array 4 --partition short --time 00:10:00 --mem 1G"), state);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string log = slurp(state / "sbatch.log");
    CHECK(count(log, "--array=0-11%4 ") == 1);
    CHECK(count(log, "--partition=short --time=00:10:00 --mem=1G") == 5);
}

TEST_CASE("slurm: a task killed at its time limit is resubmitted and the run ends as the local one") {
    const fs::path state = base() / "resubmit", run_dir = state / "run";
    spit(state / "kill_3", "1");  // the first submission of screening task 3 ends TIMEOUT
    const Outcome o = cli(slurm_run(run_dir), state);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const int point = json::parse(slurp(run_dir / "slurm" / "screening-1.json"))["evaluations"][3]["point"].get<int>() + 1;
    CHECK(o.err == "\ncalibrate: SLURM task screening-1[3] (screening point " + std::to_string(point) + " replicate 1) job 101_3 TIMEOUT, log " +
                       (run_dir / "slurm" / "logs" / "screening-1-101_3.out").string() +
                       ": slurmstepd: error: *** JOB 101_3 CANCELLED DUE TO TIME LIMIT *** without a result; resubmitting (1 of 2)\n");
    const std::string log = slurp(state / "sbatch.log");
    CHECK(lines(log) == 6);                       // one resubmission
    CHECK(count(log, "--job-name=demcal-screening-1 --array=3 ") == 1);  // of task 3 alone
    CHECK(differences(summary_without_timings(run_dir), local_summary()) == "");
}

TEST_CASE("slurm: a task without a result after every resubmission stops the run, and a rerun resumes") {
    const fs::path state = base() / "exhausted", run_dir = state / "run";
    spit(state / "kill_5", "2");
    spit(state / "no_sacct", "");  // a cluster without accounting: the state is unknown
    Outcome o = cli(slurm_run(run_dir, "--max-resubmits 1"), state);
    CHECK(o.exit_code == 1);
    CHECK(lines(o.err) == 3);  // a blank line (after the progress bar), the resubmission note, the error
    const json b = json::parse(slurp(run_dir / "slurm" / "screening-1.json"));
    const std::string point = std::to_string(b["evaluations"][5]["point"].get<int>() + 1), key = b["evaluations"][5]["key"];
    CHECK(o.err.find("calibrate: error: SLURM: 1 evaluation(s) of screening-1 got no result after 2 submission(s) each: "
                     "screening point " + point + " replicate 1 (evaluations/" + key + "): job 101_5 ended (state unknown: sacct: error: "
                     "Slurm accounting storage is disabled), log ") != std::string::npos);
    CHECK(o.err.find("; fix the cause (--time, --mem, the task log); stored evaluations are kept: run the same command again to resume\n") != std::string::npos);
    CHECK(o.err.find("job 102_5 ended (state unknown") != std::string::npos);
    CHECK(o.err.find("stored evaluations are kept: run the same command again to resume") != std::string::npos);
    // Nothing lost: the other 11 screening points are stored.
    int stored = 0;
    for (const auto& e : fs::directory_iterator(run_dir / "evaluations")) stored += fs::exists(e.path() / "summary.json");
    CHECK(stored == 11);
    // The rerun submits only the missing point, then the later stages, and ends as the local run.
    fs::remove(state / "sbatch.log");
    o = cli(slurm_run(run_dir, "--max-resubmits 1"), state);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string log = slurp(state / "sbatch.log");
    CHECK(count(log, "--job-name=demcal-screening-2 --array=0 ") == 1);  // the one missing evaluation
    json s = summary_without_timings(run_dir), ref = local_summary();
    CHECK(s["evaluations"]["reused"] == 12);  // 11 stored + the centre point's shared key
    s.erase("evaluations");
    ref.erase("evaluations");
    CHECK(differences(s, ref) == "");
}

TEST_CASE("slurm: a killed coordinator's queued tasks are adopted by the restarted one, not resubmitted") {
    const fs::path state = base() / "adopt", run_dir = state / "run";
    spit(state / "hold", "");  // tasks stay PENDING
    Outcome o = cli(slurm_run(run_dir), state, "", "timeout -s KILL 2");
    CHECK(o.exit_code == 128 + 9);  // killed by SIGKILL while it waited
    CHECK(lines(slurp(state / "queue.txt")) == 12);
    // A fake squeue the killed coordinator had started may still be running: let it finish before
    // the scheduler's state changes under it (a real squeue only reads).
    std::this_thread::sleep_for(std::chrono::seconds(1));
    fs::remove(state / "hold");
    spit(state / "release", "");   // the scheduler starts the queued tasks
    o = cli(slurm_run(run_dir), state);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string log = slurp(state / "sbatch.log");
    CHECK(count(log, "--job-name=demcal-screening-1 ") == 1);  // the first coordinator's array only
    CHECK_MESSAGE(count(log, "--job-name=demcal-screening-2 ") == 0, std::string(log + slurp(state / "squeue.log")));  // the restart submitted no screening
    CHECK(count(log, "--job-name=demcal-screening-3 ") == 1);  // the centre replicates, a new batch
    CHECK(differences(summary_without_timings(run_dir), local_summary()) == "");
}

TEST_CASE("slurm: errors are one line, name the cause, and lose nothing") {
    SUBCASE("no sbatch on the PATH") {
        const fs::path state = base() / "no-sbatch";
        fs::create_directories(state / "empty-bin");
        const Outcome o = cli(slurm_run(state / "run"), state, (state / "empty-bin").string());
        CHECK(o.exit_code == 1);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find("calibrate: error: --executor slurm: `sbatch` is not on the PATH (" + (state / "empty-bin").string() +
                         "); install the SLURM client tools (Debian: slurm-client) or run with --executor local") == 0);
    }
    SUBCASE("a rejected submission gives sbatch's reason") {
        const fs::path state = base() / "rejected";
        spit(state / "sbatch_stderr", "sbatch: error: Batch job submission failed: Invalid partition name specified\n");
        const Outcome o = cli(slurm_run(state / "run", "--partition nosuch"), state);
        CHECK(o.exit_code == 1);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find("calibrate: error: SLURM rejected the submission of screening-1 (12 tasks): sbatch: error: Batch job "
                         "submission failed: Invalid partition name specified; stored evaluations are kept") == 0);
    }
    SUBCASE("an unreachable controller at submission") {
        const fs::path state = base() / "unreachable-submit";
        spit(state / "sbatch_stderr", "sbatch: error: Batch job submission failed: Unable to contact slurm controller (connect failure)\n");
        const Outcome o = cli(slurm_run(state / "run"), state);
        CHECK(o.exit_code == 1);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find("calibrate: error: SLURM controller unreachable: sbatch: error: Batch job submission failed: Unable to "
                         "contact slurm controller (connect failure) (is slurmctld running? `scontrol ping` tells); 12 of 12 "
                         "evaluations of screening-1 were not submitted") == 0);
    }
    SUBCASE("a controller that stops answering while the tasks are queued") {
        const fs::path state = base() / "unreachable-poll";
        spit(state / "hold", "");
        spit(state / "squeue_stderr", "squeue: error: Unable to contact slurm controller (connect failure)\n");
        const Outcome o = cli(slurm_run(state / "run", "--controller-timeout 0.2"), state);
        CHECK(o.exit_code == 1);
        CHECK(lines(o.err) == 1);
        CHECK(o.err.find("calibrate: error: SLURM controller unreachable: squeue has failed for 0 s (squeue: error: Unable to contact "
                         "slurm controller (connect failure)); 12 task(s) of screening-1 were queued or running") == 0);
    }
    SUBCASE("sbatch printing no job id") {
        const fs::path state = base() / "no-job-id";
        spit(state / "sbatch_stderr", "");
        spit(state / "sbatch_rc", "0");
        const Outcome o = cli(slurm_run(state / "run"), state);
        CHECK(o.exit_code == 1);
        CHECK(o.err.find("calibrate: error: SLURM: sbatch printed no job id for screening-1 (got '')") == 0);
    }
    SUBCASE("a bad executor name and bad SLURM options") {
        const fs::path state = base() / "options";
        Outcome o = cli("run '" + config_file().string() + "' --out '" + (state / "run").string() + "' --executor pbs", state);
        CHECK(o.exit_code == 1);
        CHECK(o.err == "calibrate: error: --executor: 'pbs' is not one of: local, slurm\n");
        o = cli(slurm_run(state / "run", "--max-array -1"), state);
        CHECK(o.err == "calibrate: error: --max-array must be >= 0 (got -1)\n");
        o = cli(slurm_run(state / "run", "--time '1 h'"), state);
        CHECK(o.err == "calibrate: error: --time '1 h': must not contain spaces or quotes\n");
    }
}

TEST_CASE("calibrate evaluate: the array task's command") {
    // A run directory with its batch files, from a plain SLURM run.
    const fs::path state = base() / "evaluate", run_dir = state / "run";
    REQUIRE(cli(slurm_run(run_dir), state).exit_code == 0);
    const std::string rd = "'" + run_dir.string() + "' ";
    SUBCASE("a stored point is reported, not recomputed; the three-argument form works too") {
        const json b = json::parse(slurp(run_dir / "slurm" / "screening-1.json"));
        const std::string key = b["evaluations"][2]["key"];
        const auto before = fs::last_write_time(run_dir / "evaluations" / key / "summary.json");
        Outcome o = cli("evaluate " + rd + "screening-1:2", state);
        CHECK(o.exit_code == 0);
        CHECK(o.out.find("calibrate evaluate screening-1:2: evaluations/" + key + ": ok, displacement_at_peak_mm = ") == 0);
        o = cli("evaluate " + rd + "screening-1 2", state);
        CHECK(o.exit_code == 0);
        CHECK(fs::last_write_time(run_dir / "evaluations" / key / "summary.json") == before);
    }
    SUBCASE("a removed point is evaluated again, to the same record") {
        const json b = json::parse(slurp(run_dir / "slurm" / "screening-1.json"));
        const std::string key = b["evaluations"][4]["key"];
        const std::string before = slurp(run_dir / "evaluations" / key / "curve.csv");
        fs::remove_all(run_dir / "evaluations" / key);
        const Outcome o = cli("evaluate " + rd + "screening-1", state, "", "SLURM_ARRAY_TASK_ID=4");
        CHECK(o.exit_code == 0);
        CHECK(slurp(run_dir / "evaluations" / key / "curve.csv") == before);
    }
    SUBCASE("errors") {
        Outcome o = cli("evaluate " + rd + "screening-1:12", state);
        CHECK(o.exit_code == 1);
        CHECK(o.err == "calibrate: error: task 'screening-1:12': index 12 is out of range: screening-1.json has 12 evaluations (0-11)\n");
        o = cli("evaluate " + rd + "screening-1:x", state);
        CHECK(o.err == "calibrate: error: task 'screening-1:x': index 'x' is not a non-negative integer\n");
        o = cli("evaluate " + rd + "nosuch:0", state);
        CHECK(o.err.find("calibrate: error: task 'nosuch:0': no batch file " + (run_dir / "slurm" / "nosuch.json").string()) == 0);
        o = cli("evaluate " + rd + "screening-1", state, "", "env -u SLURM_ARRAY_TASK_ID");
        CHECK(o.err == "calibrate: error: task 'screening-1': give BATCH:INDEX (e.g. screening-1:3), or run it as a SLURM array "
                       "task ($SLURM_ARRAY_TASK_ID is not set)\n");
        // A batch whose config no longer gives the submitted key (another engine on the node).
        json b = json::parse(slurp(run_dir / "slurm" / "screening-1.json"));
        b["evaluations"][0]["key"] = "0000000000000000";
        spit(run_dir / "slurm" / "tampered.json", b.dump());
        o = cli("evaluate " + rd + "tampered:0", state);
        CHECK(o.err.find("but 0000000000000000 when submitted: the scenario or the engine differs on this node; not evaluated") != std::string::npos);
    }
}

TEST_CASE("slurm: the executor factory and an empty batch") {
    const calibrate::Config config = calibrate::load_config(config_file());
    calibrate::SlurmOptions o;
    auto local = calibrate::make_executor("local", base() / "factory", config, 3, o, nullptr);
    CHECK(local->slots() == 3);
    o.max_array = 7;
    auto slurm = calibrate::make_executor("slurm", base() / "factory", config, 3, o, nullptr);
    CHECK(slurm->slots() == 7);
    int calls = 0;
    slurm->run({}, [](const calibrate::Evaluation&) { return calibrate::EvaluationResult{}; },
               [&](std::size_t, calibrate::EvaluationResult) { ++calls; });
    CHECK(calls == 0);
    CHECK_FALSE(fs::exists(base() / "factory" / "slurm"));  // nothing submitted, nothing written
    CHECK_THROWS_WITH(calibrate::make_executor("pbs", base(), config, 1, o, nullptr), "--executor: 'pbs' is not one of: local, slurm");
}
