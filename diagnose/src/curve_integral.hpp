// The running integral of a piecewise-linear curve, for cell means: a load cell's filter averages
// the force over each sample's cell, so the stand-in's output (bundle.cpp) and the series elements'
// curves (candidates.cpp) are read as means over cells, not as point values. Internal to diagnose.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace diagnose::detail {

/// ∫ f dx of the piecewise-linear curve (x, f) from x.front() to any x; beyond the curve's ends
/// f is held at its end values. The curve must hold at least one point, with x non-decreasing, and
/// must outlive the integral (it is read, not copied).
///
/// Example: the mean of a curve over the cell [0.1, 0.11] mm:
///   const PiecewiseLinearIntegral area(x_mm, force_N);
///   const double mean_N = (area.to(0.11) - area.to(0.1)) / 0.01;
class PiecewiseLinearIntegral {
public:
    PiecewiseLinearIntegral(const std::vector<double>& x, const std::vector<double>& f) : x_(x), f_(f), area_(x.size(), 0.0) {
        // the trapezoid rule is exact on a piecewise-linear curve
        for (std::size_t i = 1; i < x.size(); ++i) area_[i] = area_[i - 1] + 0.5 * (f[i] + f[i - 1]) * (x[i] - x[i - 1]);
    }

    double to(double x) const {
        if (x <= x_.front()) return (x - x_.front()) * f_.front();
        const std::size_t i = std::upper_bound(x_.begin(), x_.end(), x) - x_.begin();
        if (i >= x_.size()) return area_.back() + f_.back() * (x - x_.back());
        // within segment i - 1: the linear force's integral from the segment's start
        const double t = x - x_[i - 1], dx = x_[i] - x_[i - 1];
        const double slope = dx > 0 ? (f_[i] - f_[i - 1]) / dx : 0.0;
        return area_[i - 1] + f_[i - 1] * t + 0.5 * slope * t * t;
    }

private:
    const std::vector<double>& x_;
    const std::vector<double>& f_;
    std::vector<double> area_;
};

}  // namespace diagnose::detail
