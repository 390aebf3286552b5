// examples/rice_straw/quick.toml end to end with the DEM (once: ~85 s on the loaded 2-core machine): the paper's
// workflow on a 16 mm straw section. Needs dem_core in the build.
#include "calibrate_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <set>

using namespace support;

#if __has_include(<dem/simulation.hpp>)
TEST_CASE("quick.toml: the rice straw workflow with the DEM ends in a verified parameter set") {
    const fs::path dir = scratch("quick");
    const auto o = cli("run " + std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/quick.toml --out " + (dir / "run").string() +
                       " --jobs 2 --quiet --no-report");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    CHECK(j["status"] == "ok");
    CHECK(j["stages"]["screening"]["kept"].size() == 3);  // screening.keep = 3, as the paper
    CHECK(j["stages"]["response_surface"]["fits"]["peak_force_N"]["fit"]["r2"].get<double>() > 0.95);
    // Packing noise is real: the lattice is perturbed per seed (particles.jitter_fraction = 0.05,
    // noise.seed_key = particles.seed), so the 3 screening centre points and the 8 verification
    // replicates differ. Measured when written: centre CV 4.0 %, verification CV 3.5 %.
    const auto& noise = j["stages"]["screening"]["noise"];
    CHECK(noise["replicates"] == 3);
    CHECK(noise["cv_percent"].get<double>() > 0.5);
    const auto& v = j["verification"];
    CHECK(v["forces"].size() == 8);
    CHECK(v["cv_percent"].get<double>() > 0.5);
    CHECK(v["cv_percent"].get<double>() < 10.0);
    std::set<double> distinct(v["forces"].begin(), v["forces"].end());
    CHECK(distinct.size() == 8);  // independent packings, not one evaluation eight times
    // Verification is accepted (issue: mean within 2 %, 95 % interval within ±5 %) or the run says
    // why not: refinement ran out of iterations. Measured when written: +2.45 % at the solve's
    // solution, refined in 3 secant steps to +0.70 %, CI [34.89, 36.97] N, accepted.
    const double error = v["mean_error_percent"].get<double>();
    if (v["accepted"].get<bool>()) {
        CHECK(std::abs(error) <= 2.0);
        CHECK(v["ci95"][0].get<double>() >= 35.68 * 0.95);
        CHECK(v["ci95"][1].get<double>() <= 35.68 * 1.05);
    } else {
        REQUIRE(j.contains("refinement"));
        CHECK(j["refinement"]["converged"] == false);
        CHECK(std::abs(error) < 5.0);
    }
    CHECK(j["evaluations"]["failed"] == 0);
    // its runs break the straw before the travel ends: none is named as stopped at its peak
    for (const auto& w : j["warnings"]) CHECK(w.get<std::string>().find("with the force still at its peak") == std::string::npos);
}

TEST_CASE("quick.toml with the travel cut to 0.3 mm: the screening's runs are named as stopped at their peak, not failed") {
    // helper-48's alfalfa stem: screening runs that stopped at the travel with the force rising were
    // taken for failure loads without a word
    const fs::path dir = scratch("quick_short_travel");
    std::string config = slurp(fs::path(DEMCAL_SOURCE_DIR) / "examples/rice_straw/quick.toml");
    const std::string fixed = "[fixed]                           # the reduced resolution\n";
    const auto at = config.find(fixed);
    REQUIRE(at != std::string::npos);
    config.replace(at, fixed.size(), fixed + "\"stop.travel_mm\" = 0.3\n");
    const auto scen = config.find("scenario = \"shear.toml\"");
    REQUIRE(scen != std::string::npos);
    config.replace(scen, 23, "scenario = \"" + std::string(DEMCAL_SOURCE_DIR) + "/examples/rice_straw/shear.toml\"");
    std::ofstream(dir / "short.toml") << config;
    (void)cli("run " + (dir / "short.toml").string() + " --out " + (dir / "run").string() + " --jobs 2 --quiet --no-report");
    // whatever the run made of such forces, its summary names the runs
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    std::vector<std::string> named;
    for (const auto& w : j["warnings"])
        if (w.get<std::string>().rfind("screening: ", 0) == 0 && w.get<std::string>().find("with the force still at its peak") != std::string::npos)
            named.push_back(w.get<std::string>());
    REQUIRE_MESSAGE(named.size() == 1, j["warnings"].dump());  // one line for the stage, its design and its centre replicates
    // the 12 Plackett-Burman runs and the 3 centre replicates, measured: every one short of its break
    CHECK(named[0].find("screening: 15 of 15 evaluations stopped at the scenario's stop.travel_mm with the force still at its peak (point 1 "
                        "replicate 1, point 2 replicate 1,") != std::string::npos);
    CHECK(named[0].find(" and 9 more): the specimen had not failed") != std::string::npos);
    CHECK(named[0].find("raise stop.travel_mm in the scenario") != std::string::npos);
}
#endif
