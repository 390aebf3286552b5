// calibrate — command line of the demcal framework. Parses arguments and calls the libraries.
#include "commands.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <string>

#ifdef DEMCAL_HAVE_DEM
#include <dem/version.hpp>
#endif

int main(int argc, char** argv) {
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
        fmt::print(stderr, "calibrate: error: {} (see --help)\n", e.what());
        return e.get_exit_code();
    } catch (const std::exception& e) {
        // One line naming the file, row, key or option and what is wrong (DEVELOPERS.md, Errors).
        fmt::print(stderr, "calibrate: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
