// The subcommands of `calibrate`. Each register_* adds one subcommand with its options and a
// callback that calls library functions; nothing here computes.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

/// A whole number >= `min` (CLI::NonNegativeNumber's message prints the range's end, 1.8e308, in
/// full): "--center: must be >= 0 (got -1)".
inline CLI::Validator at_least(long min) {
    return CLI::Validator(
        [min](std::string& text) -> std::string {
            bool whole = false;
            try {
                std::size_t used = 0;
                const long v = std::stol(text, &used);
                whole = used == text.size();
                if (whole && v >= min) return {};
            } catch (const std::exception&) {
            }
            return std::string(whole ? "must be >= " : "must be a whole number >= ") + std::to_string(min) + " (got " + text + ")";
        },
        ">=" + std::to_string(min));
}

/// A seed: digits only. CLI11 reads "-1" into an unsigned integer as 2^64 - 1, silently.
inline CLI::Validator seed_value() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            if (!text.empty() && text.find_first_not_of("0123456789") == std::string::npos) return {};
            return "must be a whole number >= 0 (got " + text + ")";
        },
        "SEED");
}

void register_design(CLI::App& app);
void register_analyze(CLI::App& app);
void register_solve(CLI::App& app);
void register_paper(CLI::App& app);
void register_run(CLI::App& app);
void register_evaluate(CLI::App& app);
void register_report(CLI::App& app);
void register_simulate(CLI::App& app);
void register_bench(CLI::App& app);
void register_diagnose(CLI::App& app);  // after register_bench (adds `bench diagnose`)
