// Refinement on the simulation (pipeline.hpp, [refinement]): when the verification mean misses the
// acceptance band because the response surface is biased, Newton/secant steps along the fitted
// gradient, each verified with independent packings, bring it into the band; with too few or too
// short steps it stops after refinement.max_iterations and says so. The stand-in evaluator's steep
// power law (bond radius^4, stiffness^2) with strong curvature over wide steepest steps is what a quadratic over the
// bracket region cannot follow: the first verification misses by more than the 2 % band.
#include "calibrate/config.hpp"
#include "calibrate/pipeline.hpp"

#include "calibrate_support.hpp"
#include "calibrate/report.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace support;

namespace {

// The stand-in with a deliberately biased response surface (see the file comment): exponents 2 and
// 4, curvature 0.2 and steepest steps of 2 coded units, so the bracket region is wide. Measured when
// written: the solve's solution verifies at +6.8 %, one secant step brings it to +0.5 %.
std::string biased(const std::string& refinement) {
    return model_config({{"curvature = 0.05", "curvature = 0.2"},
                         {"normal_bond_stiffness = 0.8", "normal_bond_stiffness = 2.0"},
                         {"bond_radius = 1.5", "bond_radius = 4.0"},
                         {"base_step = 0.5", "base_step = 2.0"},
                         {"[noise]", refinement + "\n\n[noise]"}});
}

calibrate::PipelineSummary run_model(const fs::path& out, const std::string& text) {
    const fs::path cfg = write_config(out.parent_path(), text, out.filename().string() + ".toml");
    calibrate::RunOptions o;
    o.out = out;
    o.jobs = 2;
    o.quiet = true;
    o.write_report = false;
    return calibrate::run_pipeline(calibrate::load_config(cfg), o);
}

double error_percent(const nlohmann::json& iteration) { return iteration["mean_error_percent"].get<double>(); }

}  // namespace

TEST_CASE("refinement: a biased response surface is corrected on the simulation into the acceptance band") {
    const fs::path dir = scratch("refine");
    const auto s = run_model(dir / "run", biased("[refinement]\nmax_iterations = 4"));
    const auto& j = s.json;
    REQUIRE(j["status"] == "ok");
    REQUIRE(j.contains("refinement"));
    const auto& its = j["refinement"]["iterations"];
    REQUIRE(its.size() >= 2);
    // The solve's solution misses the 2 % band (the surrogate's bias), the refined one meets it.
    CHECK(std::abs(error_percent(its[0])) > 2.0);
    CHECK(its[0]["accepted"] == false);
    CHECK(j["refinement"]["converged"] == true);
    CHECK(its.back()["accepted"] == true);
    CHECK(its.size() <= 5);  // at most max_iterations = 4 corrections after iteration 0
    CHECK(std::abs(error_percent(its.back())) <= 2.0);
    for (const auto& it : its) CHECK(it["forces"].size() == 5);  // each iteration verified with 5 replicates
    // The verification reported is the accepted iteration, and parameters.toml holds its values.
    const auto& v = j["verification"];
    CHECK(v["accepted"] == true);
    CHECK(v["iteration"] == its.back()["iteration"]);
    CHECK(std::abs(v["mean"].get<double>() - 35.68) / 35.68 <= 0.02);
    CHECK(v["ci95"][0].get<double>() >= 35.68 * 0.95);
    CHECK(v["ci95"][1].get<double>() <= 35.68 * 1.05);
    CHECK(s.accepted);
    const double radius = its.back()["parameters"]["bond_radius"].get<double>();
    CHECK(j["parameters"]["bond_radius"]["value"].get<double>() == radius);
    CHECK(s.report().find("refinement: accepted after") != std::string::npos);
    // The report's refinement table labels the mean and its interval with the target's unit.
    (void)calibrate::write_report(dir / "run");
    const std::string html = slurp(dir / "run" / "report" / "index.html");
    CHECK(html.find("<th>mean of peak_force_N (N)</th>") != std::string::npos);
    CHECK(html.find("<th>95 % CI (N)</th>") != std::string::npos);
    // Resumable like every stage: a rerun computes nothing and ends identically.
    const auto again = run_model(dir / "run", biased("[refinement]\nmax_iterations = 4"));
    CHECK(again.json["evaluations"]["computed"] == 0);
    CHECK(comparable(again.json) == comparable(j));
}

TEST_CASE("refinement: steps too short to reach the band stop after max_iterations and say so") {
    const fs::path dir = scratch("refine_stop");
    // max_step = 0.002 coded units per iteration cannot close a miss of several percent in 2 steps.
    const auto s = run_model(dir / "run", biased("[refinement]\nmax_iterations = 2\nmax_step = 0.002"));
    const auto& j = s.json;
    REQUIRE(j["status"] == "ok");
    REQUIRE(j.contains("refinement"));
    CHECK(j["refinement"]["converged"] == false);
    CHECK(j["refinement"]["iterations"].size() == 3);  // iteration 0 and the 2 allowed
    CHECK(j["refinement"]["outcome"].get<std::string>().find("not within the acceptance band after 2 iterations") != std::string::npos);
    CHECK_FALSE(s.accepted);
    CHECK(j["verification"]["accepted"] == false);
    bool warned = false;
    for (const auto& w : j["warnings"]) warned = warned || w.get<std::string>().find("refinement: not within the acceptance band") == 0;
    CHECK(warned);
    // The reported point is the best verified iteration (smallest |error|).
    double best = INFINITY;
    for (const auto& it : j["refinement"]["iterations"]) best = std::min(best, std::abs(error_percent(it)));
    CHECK(std::abs(j["verification"]["mean_error_percent"].get<double>()) == doctest::Approx(best).epsilon(1e-12));
}

TEST_CASE("refinement: off by configuration, the missed verification is reported as it is") {
    const fs::path dir = scratch("refine_off");
    const auto s = run_model(dir / "run", biased("[refinement]\nenabled = false"));
    CHECK_FALSE(s.json.contains("refinement"));
    CHECK_FALSE(s.accepted);
    CHECK(std::abs(s.json["verification"]["mean_error_percent"].get<double>()) > 2.0);
}
