// calibrate — command line of the demcal framework. Parses arguments and calls the libraries.
#include "commands.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#ifdef DEMCAL_HAVE_DEM
#include <dem/version.hpp>
#endif

namespace {

/// A command or an option that no command knows, where one was given: CLI11 reports the first
/// error it meets, which for `calibrate desing` is "a subcommand is required" and for a misspelt
/// option beside a missing required one is the required one. Empty where every word is known.
std::string unknown_word(const CLI::App& app, int argc, char** argv) {
    const CLI::App* at = &app;
    std::string path = "calibrate";
    int i = 1;
    // the command and its subcommands (bench dem, design pb, ...)
    while (i < argc && argv[i][0] != '-') {
        const CLI::App* sub = nullptr;
        for (const CLI::App* c : at->get_subcommands([](const CLI::App*) { return true; }))
            if (c->get_name() == argv[i]) sub = c;
        if (!sub) break;
        at = sub;
        path += std::string(" ") + argv[i++];
    }
    if (at == &app && i < argc && argv[i][0] != '-') {
        std::string names;
        for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; })) names += (names.empty() ? "" : ", ") + c->get_name();
        return fmt::format("unknown command '{}' (commands: {})", argv[i], names);
    }
    for (; i < argc; ++i) {
        const std::string word = argv[i];
        if (word.rfind("--", 0) != 0 || word == "--") continue;
        const std::string name = word.substr(0, word.find('='));
        if (name == "--help" || name == "--version") continue;
        if (!at->get_option_no_throw(name)) return fmt::format("'{}' has no option {}", path, name);
    }
    return {};
}

}  // namespace

int main(int argc, char** argv) {
    // Line-buffered even into a pipe or a file: a diagnosis's progress lines ("read FILE: …", the
    // windows, each candidate) came out only at its end, 18 minutes later (helper-48), where a
    // terminal showed them as they came.
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    CLI::App app{"calibrate: DEM calibration against laboratory tests (designs, DEM runs, response "
                 "surfaces with ANOVA, solve for a target)"};
    app.require_subcommand(1);
#ifdef DEMCAL_HAVE_DEM
    // the engine's fingerprint too: it is what the evaluation store keys each result on
    app.set_version_flag("--version", fmt::format("calibrate {} (dem_core {})", DEMCAL_VERSION, dem::engine_version()));
#else
    app.set_version_flag("--version", std::string("calibrate ") + DEMCAL_VERSION);
#endif
    register_design(app);
    register_analyze(app);
    register_solve(app);
    register_paper(app);
    register_run(app);
    register_evaluate(app);
    register_report(app);
#ifdef DEMCAL_HAVE_DEM
    register_simulate(app);
    register_bench(app);
    register_diagnose(app);
#endif
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version print as CLI11 does; a bad option is one line like every other error
        if (e.get_exit_code() == 0) return app.exit(e);
        const std::string unknown = unknown_word(app, argc, argv);
        fmt::print(stderr, "calibrate: error: {} (see --help)\n", unknown.empty() ? std::string(e.what()) : unknown);
        return e.get_exit_code();
    } catch (const std::exception& e) {
        // One line naming the file, row, key or option and what is wrong (DEVELOPERS.md, Errors),
        // after what was printed before it: stdout is buffered where it is piped or redirected
        std::cout.flush();
        std::fflush(stdout);
        fmt::print(stderr, "calibrate: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
