// The subcommands of `calibrate`. Each register_* adds one subcommand with its options and a
// callback that calls library functions; nothing here computes.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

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

/// The names of a comma-separated option (--factors A,B,C), each trimmed; an empty one (A,,B or a
/// trailing comma) is refused rather than dropped, so that the design has the factors meant.
inline std::vector<std::string> name_list(const std::string& option, const std::string& text) {
    std::vector<std::string> names;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        item.erase(0, item.find_first_not_of(" \t"));
        item.erase(item.find_last_not_of(" \t") + 1);
        if (item.empty() && !text.empty())
            throw CLI::ValidationError(option, "'" + text + "': name " + std::to_string(names.size() + 1) + " is empty");
        if (!item.empty()) names.push_back(item);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return names;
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

namespace calibrate {
struct Config;
}
/// The names of a config's `[diagnose] candidates`, each against the candidate library (in
/// cmd_diagnose.cpp, where the library is linked): throws "FILE:LINE: key 'diagnose.candidates':
/// unknown candidate …". `calibrate run` calls it too, so that a misspelt name is found before a
/// calibration rather than after it.
void check_diagnose_candidates(const calibrate::Config& cfg);
