// Central composite designs (Box & Wilson 1951; alpha choices from Myers, Montgomery &
// Anderson-Cook, Response Surface Methodology, §7.4).
#include "detail.hpp"

#include <fmt/format.h>

#include <cmath>

namespace doe {

namespace {

// The core under the design's own names, so that its notes ("letters: A=speed, ...") and its
// generators may name the factors as the user did.
Design factorial_core(int n_factors, const CcdOptions& options, const std::vector<std::string>& names = {}) {
    if (n_factors < 2) throw InputError(fmt::format("central_composite: n_factors must be >= 2 (got {})", n_factors));
    if (options.n_center < 0)
        throw InputError(fmt::format("central_composite: n_center must be >= 0 (got {})", options.n_center));
    return options.generators.empty() ? full_factorial(n_factors, names) : fractional_factorial(n_factors, options.generators, names);
}

double alpha_for(const CcdOptions& options, int n_factors, double n_factorial) {
    const double n_total = n_factorial + 2.0 * n_factors + options.n_center;
    switch (options.alpha) {
        case Alpha::rotatable: return std::pow(n_factorial, 0.25);  // Var(y^) depends on |x| only
        case Alpha::face_centered: return 1.0;                      // axial points on the cube faces
        case Alpha::orthogonal:
            // Makes the centred pure-quadratic columns orthogonal: (F + 2 alpha^2)/N = sqrt(F/N).
            return std::sqrt((std::sqrt(n_factorial * n_total) - n_factorial) / 2.0);
    }
    throw InputError("central_composite: unknown alpha choice");
}

const char* alpha_name(Alpha alpha) {
    switch (alpha) {
        case Alpha::rotatable: return "rotatable";
        case Alpha::face_centered: return "face-centred";
        case Alpha::orthogonal: return "orthogonal";
    }
    return "?";
}

}  // namespace

double ccd_alpha(int n_factors, const CcdOptions& options) {
    return alpha_for(options, n_factors, static_cast<double>(factorial_core(n_factors, options).n_runs()));
}

Design central_composite(int n_factors, const CcdOptions& options, std::vector<std::string> names) {
    names = detail::names_or_default(std::move(names), n_factors, "central_composite");
    const Design core = factorial_core(n_factors, options, names);
    const Eigen::Index n_factorial = core.n_runs();
    const double alpha = alpha_for(options, n_factors, static_cast<double>(n_factorial));

    // Rows: factorial core (standard order), axial pairs -alpha, +alpha per factor, centre runs.
    Eigen::MatrixXd coded = Eigen::MatrixXd::Zero(n_factorial + 2 * n_factors + options.n_center, n_factors);
    coded.topRows(n_factorial) = core.coded;
    for (int j = 0; j < n_factors; ++j) {
        coded(n_factorial + 2 * j, j) = -alpha;
        coded(n_factorial + 2 * j + 1, j) = alpha;
    }

    Design d = detail::make_design("central_composite", std::move(coded), std::move(names));
    d.notes.push_back(fmt::format("alpha = {} ({})", detail::format_number(alpha), alpha_name(options.alpha)));
    d.notes.push_back(fmt::format("{} factorial, {} axial, {} centre runs", n_factorial, 2 * n_factors, options.n_center));
    for (const auto& note : core.notes) d.notes.push_back("core " + note);
    return d;
}

}  // namespace doe
