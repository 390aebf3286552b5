// calibrate/pipeline.hpp — `calibrate run`: screening (Plackett–Burman) -> steepest ascent to a
// bracket of the target -> response surface (Box–Behnken or CCD) with ANOVA -> solve -> verification
// with independent packings, every evaluation stored as it finishes (store.hpp), so a killed run
// resumes where it stopped and ends with the same results.
//
// Example:
//   calibrate::RunOptions options;
//   options.out = "runs/rice";
//   options.jobs = 2;
//   auto summary = calibrate::run_pipeline(calibrate::load_config("calibration.toml"), options);
//   std::cout << summary.report();
#pragma once

#include "calibrate/config.hpp"
#include "calibrate/slurm.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace calibrate {

struct RunOptions {
    std::filesystem::path out;   ///< run directory
    int jobs = 0;                ///< concurrent evaluations; 0: the config's execution.jobs, else all cores
    bool progress_bar = true;    ///< a bar on a terminal (stderr); plain lines otherwise
    bool quiet = false;          ///< no progress at all
    bool write_report = true;    ///< RUN_DIR/report/index.html after the run
    std::string executor = "local";  ///< local (thread pool) | slurm (job arrays, slurm.hpp)
    SlurmOptions slurm;          ///< with executor = "slurm"
    void validate() const;       ///< throws doe::InputError
};

/// Thrown when SIGINT stopped the run: finished evaluations are stored, the rest resume.
struct Interrupted : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct PipelineSummary {
    nlohmann::json json;         ///< what RUN_DIR/summary.json holds
    bool accepted = false;       ///< verification within the acceptance band and interval
    /// Stages, kept and dropped factors, ANOVA warnings, solutions, verification, evaluation counts.
    std::string report() const;
};

/// Runs the calibration. Throws doe::InputError for bad input and for outcomes that stop the run
/// (target not bracketed with on_no_bracket = "stop", unreachable target, failed evaluations with
/// on_failure = "stop") after writing a summary.json with "status": "failed" and the reason;
/// Interrupted on SIGINT. Nothing computed is ever lost.
PipelineSummary run_pipeline(const Config& config, const RunOptions& options);

/// One stage of a plan: what it runs and how many evaluations that takes (a run whose values and
/// packing repeat another's is evaluated once). `least` < `most` where the outcomes decide: the
/// factors the screening keeps, whether the path brackets the target, the refinements.
struct StagePlan {
    std::string stage;    ///< screening | steepest | response_surface | verification
    std::string design;   ///< what it runs, in words
    std::size_t least = 0, most = 0;
    std::string note;     ///< repeated rows, reused runs, the count per number of kept factors
};

/// What `calibrate run` would evaluate, worked out from the config alone (`calibrate run
/// --dry-run`): the budget before any DEM run. The config and its scenario are checked as the run
/// checks them; nothing is simulated or written.
///
///     const auto plan = calibrate::plan_run(calibrate::load_config("examples/rice_straw/calibration.toml"));
///     std::cout << plan.report();   // "screening  13 evaluations: 12-run Plackett–Burman in 5 factors, ..."
struct RunPlan {
    std::string name, config;
    std::vector<StagePlan> stages;
    std::vector<std::string> warnings;  ///< the scenario's own (particles that start inside a wall)
    std::size_t least() const;
    std::size_t most() const;
    std::string report() const;
};

/// Throws doe::InputError for a config or scenario the run would refuse.
RunPlan plan_run(const Config& config);

}  // namespace calibrate
