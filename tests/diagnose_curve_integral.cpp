// The piecewise-linear integral behind the cell means (diagnose/src/curve_integral.hpp, internal):
// checked against closed-form integrals.
#include "../diagnose/src/curve_integral.hpp"

#include <doctest/doctest.h>

#include <vector>

using diagnose::detail::PiecewiseLinearIntegral;

TEST_CASE("the integral of a sampled straight line is the line's closed form, inside and beyond its ends") {
    // f = 2 + 3x on [0, 1], five samples: the integral from 0 is 2x + 1.5x^2
    const std::vector<double> x{0.0, 0.25, 0.5, 0.75, 1.0};
    std::vector<double> f;
    for (double xi : x) f.push_back(2 + 3 * xi);
    const PiecewiseLinearIntegral area(x, f);
    CHECK(area.to(0.0) == doctest::Approx(0.0).epsilon(1e-15));
    CHECK(area.to(0.5) == doctest::Approx(2 * 0.5 + 1.5 * 0.25).epsilon(1e-14));
    CHECK(area.to(0.6) == doctest::Approx(2 * 0.6 + 1.5 * 0.36).epsilon(1e-14));  // within a segment
    CHECK(area.to(1.0) == doctest::Approx(3.5).epsilon(1e-14));
    // beyond the ends the end values are held: after 1, f = 5; before 0, f = 2
    CHECK(area.to(1.5) == doctest::Approx(3.5 + 5 * 0.5).epsilon(1e-14));
    CHECK(area.to(-0.2) == doctest::Approx(-0.4).epsilon(1e-14));
}

TEST_CASE("a cell mean across a peak is the mean of the triangle it cuts, not the peak's value") {
    // a tent 0 -> 1 -> 0 over [0, 2]: the mean over the cell [0.5, 1.5] is 0.75 (area 1 less two corners of 0.125)
    const std::vector<double> x{0.0, 1.0, 2.0}, f{0.0, 1.0, 0.0};
    const PiecewiseLinearIntegral area(x, f);
    CHECK(area.to(2.0) == doctest::Approx(1.0).epsilon(1e-15));
    CHECK((area.to(1.5) - area.to(0.5)) / 1.0 == doctest::Approx(0.75).epsilon(1e-14));
}

TEST_CASE("a vertical drop (two samples at one travel) integrates as a step") {
    // 10 N up to 1 mm, then 2 N: over [0.5, 1.5] the mean is 6 N
    const std::vector<double> x{0.0, 1.0, 1.0, 2.0}, f{10.0, 10.0, 2.0, 2.0};
    const PiecewiseLinearIntegral area(x, f);
    CHECK((area.to(1.5) - area.to(0.5)) / 1.0 == doctest::Approx(6.0).epsilon(1e-14));
}
