// calibrate design pb|bbd|ccd|factorial|lhs — write a design as CSV.
#include "commands.hpp"

#include "calibrate/analyze.hpp"
#include "doe/csv.hpp"

#include <fmt/format.h>

#include <memory>

namespace {

struct DesignArgs {
    calibrate::DesignRequest request;
    std::string factors;
    std::string generators;
    std::uint64_t seed = 0;
    std::string out;
};

void add_kind(CLI::App& design, const std::shared_ptr<DesignArgs>& args, const std::string& kind,
              const std::string& description) {
    auto* sub = design.add_subcommand(kind, description);
    sub->add_option("--factors", args->factors, "Factor names, comma-separated (X1,X2,...), or a count")->required();
    sub->add_option("--levels", args->request.levels_path, "CSV of factor levels: code, low, high [, center, name, unit, scale]")
        ->check(CLI::ExistingFile);
    sub->add_option("--seed", args->seed, "Randomise the run order with this seed (standard order without)")->check(seed_value());
    sub->add_option("--out", args->out, "Output CSV")->required();
    // 0 and -1 are the request's "not given": a count the user gives is checked here, not taken for that
    if (kind == "pb" || kind == "lhs") sub->add_option("--runs", args->request.runs, "Number of runs")->required()->check(at_least(1));
    if (kind == "bbd" || kind == "ccd") sub->add_option("--center", args->request.center, "Centre runs")->check(at_least(0));
    if (kind == "ccd")
        sub->add_option("--alpha", args->request.alpha, "Axial distance: rotatable, face, orthogonal")
            ->capture_default_str();
    if (kind == "ccd" || kind == "factorial")
        sub->add_option("--generators", args->generators, "Fractional generators, e.g. D=ABC,E=ABD");
    if (kind == "factorial")
        sub->add_option("--levels-per-factor", args->request.levels_per_factor, "Levels per factor (2 = two-level)")
            ->capture_default_str();
    sub->callback([args, kind, sub] {
        args->request.kind = kind;
        args->request.factors = name_list("--factors", args->factors);
        args->request.generators = doe::split_list(args->generators);
        if (sub->count("--seed")) args->request.seed = args->seed;
        const doe::Design design = calibrate::build_design(args->request);
        doe::write_file_atomic(args->out, doe::design_to_csv(design));
        fmt::print("{}: {} design, {} runs x {} factors -> {}\n", kind, design.kind, design.n_runs(),
                   design.n_factors(), args->out);
        for (const auto& note : design.notes) fmt::print("  {}\n", note);
    });
}

}  // namespace

void register_design(CLI::App& app) {
    auto args = std::make_shared<DesignArgs>();
    auto* design = app.add_subcommand("design", "Build an experimental design and write it as CSV");
    design->require_subcommand(1);
    add_kind(*design, args, "pb", "Plackett-Burman screening design (12, 20 or 24 runs)");
    add_kind(*design, args, "bbd", "Box-Behnken design (3 to 7 factors)");
    add_kind(*design, args, "ccd", "Central composite design");
    add_kind(*design, args, "factorial", "Two-level full or fractional factorial, or a general factorial");
    add_kind(*design, args, "lhs", "Maximin Latin hypercube");
}
