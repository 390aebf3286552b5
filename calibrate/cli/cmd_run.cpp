// calibrate run CONFIG.toml --out RUN_DIR [--jobs N] — the whole calibration from one config file;
// calibrate run CONFIG.toml --dry-run — the evaluations it would take, stage by stage.
#include "commands.hpp"

#include "calibrate/config.hpp"
#include "calibrate/evaluation.hpp"
#include "calibrate/pipeline.hpp"
#include "calibrate/store.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include <csignal>
#include <cstdlib>
#include <memory>

namespace {
// SIGINT (Ctrl-C) and SIGTERM (kill, a job's time limit) stop cleanly: nothing new starts, running
// DEM evaluations abort, stored ones stay, and the message says so.
volatile std::sig_atomic_t stop_signal = 0;
void on_interrupt(int sig) {
    stop_signal = sig;
    calibrate::interrupt_requested() = true;
}
}  // namespace

void register_run(CLI::App& app) {
    struct Args {
        std::string config;
        calibrate::RunOptions options;
        bool no_report = false;
        bool dry_run = false;
    };
    auto args = std::make_shared<Args>();
    auto* sub = app.add_subcommand("run", "Calibrate: screening, steepest ascent, response surface, solve, verification");
    sub->add_option("config", args->config, "Calibration config (TOML)")->required();
    sub->add_option("--out", args->options.out, "Run directory (created; an existing one resumes)");
    sub->add_flag("--dry-run", args->dry_run,
                  "Print the evaluations each stage would take (the budget) and check the config and scenario; run nothing, write nothing "
                  "(with --out: how many that directory already stores)");
    sub->add_option("--jobs", args->options.jobs, "Concurrent evaluations (0: execution.jobs of the config, else all cores)")
        ->capture_default_str();
    sub->add_flag("--quiet", args->options.quiet, "No progress output");
    sub->add_option("--executor", args->options.executor, "Where evaluations run: local (a thread pool of --jobs) or slurm (one job array per stage)")
        ->capture_default_str();
    auto& slurm = args->options.slurm;
    sub->add_option("--partition", slurm.partition, "slurm: sbatch --partition");
    sub->add_option("--time", slurm.time, "slurm: time limit per task (sbatch --time, e.g. 00:30:00)");
    sub->add_option("--mem", slurm.mem, "slurm: memory per task (sbatch --mem, e.g. 2G)");
    sub->add_option("--max-array", slurm.max_array, "slurm: tasks of an array running at once (0: no limit)")->capture_default_str();
    sub->add_option("--max-resubmits", slurm.max_resubmits, "slurm: resubmissions of a task that ended without a result")->capture_default_str();
    sub->add_option("--poll", slurm.poll_s, "slurm: seconds between looks at the queue")->capture_default_str();
    sub->add_option("--grace", slurm.grace_s, "slurm: seconds a task gone from the queue may take to show its result (NFS)")->capture_default_str();
    sub->add_option("--controller-timeout", slurm.controller_timeout_s, "slurm: seconds of failing squeue before giving up")->capture_default_str();
    sub->add_option("--sbatch-arg", slurm.sbatch_args, "slurm: a further sbatch option, verbatim (repeatable)");
    sub->add_flag("--no-report", args->no_report, "Skip report/index.html (calibrate report writes it later)");
    sub->callback([args] {
        args->options.write_report = !args->no_report;
        const calibrate::Config config = calibrate::load_config(args->config);
#ifdef DEMCAL_HAVE_DEM
        check_diagnose_candidates(config);  // the [diagnose] table is read only by diagnose: checked here before the run
#endif
        if (args->dry_run) {
            fmt::print("{}", calibrate::plan_run(config).report());
            // a run there resumes: its stored evaluations are reused where their inputs match, its
            // stored failures retried
            if (!args->options.out.empty()) {
                const calibrate::StoredEvaluations n = calibrate::stored_evaluations(args->options.out);
                fmt::print("{}: {}{}\n", args->options.out.string(),
                           n.succeeded ? fmt::format("{} evaluations stored, which a run there reuses where their inputs match", n.succeeded)
                                       : std::string("no evaluation stored yet"),
                           n.failed ? fmt::format("; {} stored failure{} it retries", n.failed, n.failed == 1 ? "" : "s") : "");
            }
            return;
        }
        if (args->options.out.empty()) throw CLI::RequiredError("--out");
        std::signal(SIGINT, on_interrupt);
        std::signal(SIGTERM, on_interrupt);
        try {
            const auto summary = calibrate::run_pipeline(config, args->options);
            fmt::print("{}", summary.report());
            if (summary.json.contains("report_error"))
                fmt::print(stderr, "calibrate: warning: report not written: {}\n", summary.json["report_error"].get<std::string>());
            // without the report (--no-report, or one that could not be written) it is not named
            const bool report = args->options.write_report && !summary.json.contains("report_error");
            fmt::print("results in {}/{{summary.json, parameters.toml{}}}\n", args->options.out.string(), report ? ", report/index.html" : "");
        } catch (const calibrate::Interrupted& e) {
            fmt::print(stderr, "calibrate: {}\n", e.what());
            std::exit(128 + (stop_signal ? stop_signal : SIGINT));  // 130 or 143, as shells report a command the signal ended
        }
    });
}
