// calibrate solve FIT.json --target T — factor settings whose prediction equals the target.
#include "commands.hpp"

#include "calibrate/solve.hpp"
#include "calibrate/solve_json.hpp"
#include "doe/csv.hpp"

#include <fmt/format.h>

#include <memory>
#include <stdexcept>

void register_solve(CLI::App& app) {
    struct Args {
        std::string fit_path;
        calibrate::SolveOptions options;
        std::string ranking = "center";
        std::string json;
    };
    auto args = std::make_shared<Args>();
    auto* sub = app.add_subcommand("solve", "Solve a fitted response surface for a target response");
    sub->add_option("fit", args->fit_path, "Fit JSON written by `calibrate analyze --json`")->required();
    sub->add_option("--target", args->options.target, "Target response, in the response's units")->required();
    sub->add_option("--starts", args->options.starts, "Multi-start points")->capture_default_str();
    sub->add_option("--seed", args->options.seed, "Seed of the start points")->check(seed_value())->capture_default_str();
    sub->add_option("--max-solutions", args->options.max_solutions, "Solutions listed")->capture_default_str();
    sub->add_option("--rank", args->ranking, "Rank by: center (nearest the design centre) or sensitivity")
        ->capture_default_str();
    sub->add_option("--json", args->json, "Write the solutions as JSON");
    sub->callback([args] {
        args->options.ranking = calibrate::parse_ranking(args->ranking);
        const surrogate::Fit fit = calibrate::read_fit_json(args->fit_path);
        const auto summary = calibrate::solve(args->options, fit);
        if (!args->json.empty()) doe::write_file_atomic(args->json, calibrate::to_json(summary).dump(2) + "\n");
        fmt::print("{}", summary.report());
        // No solution meets the target: exit 1, as calibrate run does, so that a script does not take
        // the closest point for a solution; the report and the JSON (with `closest`) are still written.
        if (summary.solutions.empty()) {
            if (!summary.reachable)
                throw std::runtime_error(fmt::format("no solution: {}; the closest reachable point is {}", summary.message,
                                                     args->json.empty() ? "reported above" : "in " + args->json));
            throw std::runtime_error(fmt::format("no solution: target {:.6g} is within the reachable range but none of the {} starts "
                                                 "converged to it (try more --starts)", summary.target, args->options.starts));
        }
        if (!args->json.empty()) fmt::print("\nsolutions written to {}\n", args->json);
    });
}
