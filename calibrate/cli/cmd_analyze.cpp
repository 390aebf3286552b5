// calibrate analyze DATA.csv — fit a response surface and print the ANOVA.
#include "commands.hpp"

#include "calibrate/analyze.hpp"
#include "doe/csv.hpp"

#include <fmt/format.h>

#include <memory>

void register_analyze(CLI::App& app) {
    struct Args {
        calibrate::AnalyzeRequest request;
        std::string factors;
        std::string json;
    };
    auto args = std::make_shared<Args>();
    auto* sub = app.add_subcommand("analyze", "Fit a response surface to a CSV of runs; print ANOVA as Design-Expert does");
    sub->add_option("data", args->request.data_path, "CSV with one column per factor and the response")->required();
    sub->add_option("--response", args->request.response, "Response column")->required();
    sub->add_option("--factors", args->factors, "Factor columns, comma-separated")->required();
    sub->add_option("--model", args->request.model, "linear, interaction or quadratic")->capture_default_str();
    sub->add_option("--levels", args->request.levels_path, "CSV of factor levels, for natural-unit equations");
    sub->add_flag("--natural", args->request.natural, "Factor columns hold natural values (coded with --levels)");
    sub->add_flag("--backward", args->request.backward, "Backward elimination of insignificant terms");
    sub->add_option("--alpha-out", args->request.alpha_out, "p above which backward elimination drops a term")
        ->capture_default_str();
    sub->add_option("--alpha", args->request.alpha, "Significance level")->capture_default_str();
    sub->add_option("--json", args->json, "Write the fit as JSON (input of `calibrate solve`)");
    sub->callback([args] {
        args->request.factors = name_list("--factors", args->factors);
        const auto result = calibrate::analyze(args->request);
        if (!args->json.empty()) doe::write_file_atomic(args->json, result.json.dump(2) + "\n");
        fmt::print("{}", result.report);
        if (!args->json.empty()) fmt::print("\nfit written to {}\n", args->json);
    });
}
