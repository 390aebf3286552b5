// calibrate::solve against independent facts: closed-form roots of a one-factor line, the
// canonical maximum of the paper's quadratic, and the paper's own optimum.
#include <doctest/doctest.h>

#include "calibrate/paper.hpp"
#include "calibrate/solve.hpp"
#include "surrogate/fit.hpp"

#include <cmath>

namespace {

// The paper's Table 11 (coded X1, X2, X5 and Fm in N), fitted as a full quadratic.
surrogate::Fit table11_fit() {
    return calibrate::reproduce_paper(DEMCAL_PAPER_DIR).response_surface.fit;
}

}  // namespace

TEST_CASE("one factor, linear: the solution is the closed-form root") {
    Eigen::MatrixXd x(5, 1);
    x << -1, -0.5, 0, 0.5, 1;
    Eigen::VectorXd y(5);
    y << 1.0, 2.1, 2.9, 4.1, 5.0;  // nearly y = 3 + 2x
    const auto fit = surrogate::fit(x, y, surrogate::Model::linear({"A"}));
    calibrate::SolveOptions options;
    options.target = 4.0;
    const auto summary = calibrate::solve(options, fit);
    REQUIRE(summary.solutions.size() == 1);  // one factor: an isolated root, the duplicates merged
    const double root = (4.0 - fit.coefficients[0]) / fit.coefficients[1];  // independent: b0 + b1 x = t
    CHECK(summary.solutions[0].coded[0] == doctest::Approx(root).epsilon(1e-6));
    CHECK(summary.solution_set_dimension == 0);
}

TEST_CASE("Table 11 fit solved for 35.68 N: distinct solutions on the target, ranked by distance") {
    const auto fit = table11_fit();
    calibrate::SolveOptions options;
    options.target = 35.68;  // the measured peak shear force (paper, "Bonding Parameter Calibration")
    const auto summary = calibrate::solve(options, fit);
    REQUIRE(summary.reachable);
    REQUIRE(summary.solutions.size() >= 3);
    CHECK(summary.solution_set_dimension == 2);
    CHECK(summary.message.find("2-dimensional") != std::string::npos);
    for (std::size_t i = 0; i < summary.solutions.size(); ++i) {
        const auto& s = summary.solutions[i];
        CHECK(fit.predict(s.coded) == doctest::Approx(35.68).epsilon(1e-6));  // independent re-evaluation
        CHECK(s.coded.cwiseAbs().maxCoeff() <= 1.0 + 1e-9);                      // inside the design region
        CHECK(s.prediction_interval.low < 35.68);
        CHECK(s.prediction_interval.high > 35.68);
        if (i > 0) CHECK(s.distance_from_center >= summary.solutions[i - 1].distance_from_center);
        for (std::size_t j = 0; j < i; ++j) CHECK((s.coded - summary.solutions[j].coded).norm() >= options.distinct);
    }
    REQUIRE(summary.solutions[0].natural.has_value());
}

TEST_CASE("a target above the maximum is unreachable, and the closest value is the canonical maximum") {
    const auto fit = table11_fit();
    const auto canonical = surrogate::canonical(fit);
    REQUIRE(canonical.nature == "maximum");  // all eigenvalues of B negative (Table 11 peaks at the centre)
    REQUIRE(canonical.inside_region);
    calibrate::SolveOptions options;
    options.target = 100.0;
    const auto summary = calibrate::solve(options, fit);
    CHECK_FALSE(summary.reachable);
    CHECK(summary.solutions.empty());
    // Independent: the interior maximum of a concave quadratic is its stationary point.
    CHECK(summary.closest_value == doctest::Approx(canonical.predicted).epsilon(1e-8));
    CHECK((summary.closest_point - canonical.stationary_point).norm() < 1e-4);
    CHECK(summary.message.find("outside") != std::string::npos);
}

TEST_CASE("the paper's optimum predicts 35.68 N with the fitted coefficients") {
    const auto paper = calibrate::reproduce_paper(DEMCAL_PAPER_DIR);
    // The paper prints the optimum to 4 significant digits (3.092e10, 4.452e10, 0.496 mm); a
    // change of half a unit in the last digit of X5 (0.0005 mm = 0.01 coded) moves the prediction
    // by up to ~0.1 N on this surface, so 0.1 N is the agreement the printed digits allow.
    CHECK(paper.optimum_prediction == doctest::Approx(35.68).epsilon(0.1 / 35.68));
}

TEST_CASE("solve options are validated") {
    calibrate::SolveOptions options;
    options.target = std::nan("");
    CHECK_THROWS_WITH_AS(options.validate(), doctest::Contains("target"), doe::InputError);
    options.target = 1.0;
    options.starts = 0;
    CHECK_THROWS_WITH_AS(options.validate(), doctest::Contains("starts"), doe::InputError);
}

TEST_CASE("solve_targets: exact solutions ranked by distance, a compromise led by its least objective") {
    const auto fit = table11_fit();
    calibrate::SolveOptions options;
    // Two targets on the same response: 35.68 N twice can be met exactly (the paper's measured
    // peak), so the ranking among the exact solutions is the configured one, distance from centre.
    {
        const std::vector<calibrate::TargetFit> targets{{&fit, 35.68, 1.0}, {&fit, 35.68, 1.0}};
        const auto summary = calibrate::solve_targets(options, targets);
        REQUIRE(summary.reachable);
        REQUIRE(summary.solutions.size() >= 2);
        for (std::size_t i = 0; i < summary.solutions.size(); ++i) {
            const auto& s = summary.solutions[i];
            CHECK(fit.predict(s.coded) == doctest::Approx(35.68).epsilon(1e-6));  // independent re-evaluation
            CHECK(s.rank == static_cast<int>(i) + 1);
            if (i > 0) CHECK(s.distance_from_center >= summary.solutions[i - 1].distance_from_center);
        }
    }
    // 30 N and 40 N on the same response cannot both be met: the least-squares compromise of
    // ((f-30)/30)^2 + ((f-40)/40)^2 is its stationary point f = (30/30^2 + 40/40^2) / (1/30^2 +
    // 1/40^2) = 33.6 N (by hand), which the surface reaches, and the solutions follow that objective.
    {
        const std::vector<calibrate::TargetFit> targets{{&fit, 30.0, 1.0}, {&fit, 40.0, 1.0}};
        const auto summary = calibrate::solve_targets(options, targets);
        CHECK_FALSE(summary.reachable);
        REQUIRE(summary.solutions.size() >= 1);
        const double compromise = (30.0 / 900.0 + 40.0 / 1600.0) / (1.0 / 900.0 + 1.0 / 1600.0);
        auto objective = [&](const calibrate::Solution& s) {
            const double f = fit.predict(s.coded);
            return std::pow((f - 30.0) / 30.0, 2) + std::pow((f - 40.0) / 40.0, 2);
        };
        // 1e-4 relative: SLSQP stops where the objective changes by < 1e-16, and the objective is
        // quadratic in f about the compromise (curvature 2/30^2 + 2/40^2 per N^2), so f is held to
        // ~1e-6 N there; 1e-4 leaves room for the starts that end on the box's edge
        CHECK(fit.predict(summary.solutions.front().coded) == doctest::Approx(compromise).epsilon(1e-4));
        // ordered by objective; 1e-10 is the re-evaluation's rounding allowance, well above the
        // tie tolerance (2e-12), so within a tie group the order is not checked here
        for (std::size_t i = 1; i < summary.solutions.size(); ++i)
            CHECK(objective(summary.solutions[i]) >= objective(summary.solutions[i - 1]) - 1e-10);
    }
}
