// Factor and Coding: conversions between coded and natural units (doe/design.hpp).
#include "doe/design.hpp"

#include <fmt/format.h>

#include <cmath>

namespace doe {

void Factor::validate() const {
    if (!std::isfinite(low) || !std::isfinite(high))
        throw InputError(fmt::format("factor {}: low and high must be finite numbers", code));
    if (!(low < high))
        throw InputError(fmt::format("factor {}: low ({}) must be below high ({})", code, low, high));
    if (scale == Scale::log && !(low > 0.0))
        throw InputError(fmt::format("factor {}: log scale needs low > 0 (got {})", code, low));
}

// Coded x = (s(v) - s_c) / s_h with s = identity or log10, s_c the centre and s_h the half range
// of the scaled interval; so x = -1 at low and +1 at high for either scale.
static double scaled(const Factor& f, double v) { return f.scale == Scale::log ? std::log10(v) : v; }

double Factor::center() const {
    // A log factor's centre is the geometric mean, taken as sqrt(low * high): 10^((lg low + lg high)/2)
    // is the same number but rounds, so a held 1e6..4e6 factor would read 2000000.0000000002.
    if (scale == Scale::log) {
        const double product = low * high;
        if (std::isfinite(product) && product > 0) return std::sqrt(product);
        return std::pow(10.0, 0.5 * (scaled(*this, low) + scaled(*this, high)));
    }
    return 0.5 * (low + high);
}

double Factor::half_range() const { return 0.5 * (scaled(*this, high) - scaled(*this, low)); }

// The ends and the centre are returned as given, not through the formula: 10^(lg 1.5e11) is
// 150000000000.00003 and 0.4 - 0.3 is 0.10000000000000003, so a design's -1/+1 runs would not be
// the levels file's low and high. to_coded maps the same three values back exactly.
double Factor::to_natural(double coded) const {
    if (coded == 0.0) return center();  // the same centre as a held factor's, to the bit
    if (coded == -1.0) return low;
    if (coded == 1.0) return high;
    const double c = 0.5 * (scaled(*this, low) + scaled(*this, high));
    const double s = c + coded * half_range();
    return scale == Scale::log ? std::pow(10.0, s) : s;
}

double Factor::to_coded(double natural) const {
    if (scale == Scale::log && !(natural > 0.0))
        throw InputError(fmt::format("factor {}: log-coded value must be positive (got {})", code, natural));
    if (natural == low) return -1.0;
    if (natural == high) return 1.0;
    if (natural == center()) return 0.0;
    const double c = 0.5 * (scaled(*this, low) + scaled(*this, high));
    return (scaled(*this, natural) - c) / half_range();
}

void Coding::validate() const {
    for (std::size_t i = 0; i < factors.size(); ++i) {
        factors[i].validate();
        for (std::size_t j = 0; j < i; ++j)
            if (factors[j].code == factors[i].code)
                throw InputError(fmt::format("factor code '{}' appears twice", factors[i].code));
    }
}

std::size_t Coding::index_of(const std::string& key) const {
    for (std::size_t i = 0; i < factors.size(); ++i)
        if (factors[i].code == key) return i;
    for (std::size_t i = 0; i < factors.size(); ++i)
        if (!factors[i].name.empty() && factors[i].name == key) return i;
    std::string known;
    for (const auto& f : factors) known += (known.empty() ? "" : ", ") + f.code;
    throw InputError(fmt::format("no factor '{}' in the levels (factors: {})", key, known));
}

Eigen::VectorXd Coding::to_natural(const Eigen::VectorXd& coded) const {
    if (static_cast<std::size_t>(coded.size()) != factors.size())
        throw InputError(fmt::format("point has {} values, coding has {} factors", coded.size(), factors.size()));
    Eigen::VectorXd out(coded.size());
    for (Eigen::Index i = 0; i < coded.size(); ++i) out[i] = factors[i].to_natural(coded[i]);
    return out;
}

Eigen::VectorXd Coding::to_coded(const Eigen::VectorXd& natural) const {
    if (static_cast<std::size_t>(natural.size()) != factors.size())
        throw InputError(fmt::format("point has {} values, coding has {} factors", natural.size(), factors.size()));
    Eigen::VectorXd out(natural.size());
    for (Eigen::Index i = 0; i < natural.size(); ++i) out[i] = factors[i].to_coded(natural[i]);
    return out;
}

Eigen::MatrixXd Coding::to_natural(const Eigen::MatrixXd& coded) const {
    Eigen::MatrixXd out(coded.rows(), coded.cols());
    for (Eigen::Index r = 0; r < coded.rows(); ++r) out.row(r) = to_natural(Eigen::VectorXd(coded.row(r).transpose())).transpose();
    return out;
}

Eigen::MatrixXd Coding::to_coded(const Eigen::MatrixXd& natural) const {
    Eigen::MatrixXd out(natural.rows(), natural.cols());
    for (Eigen::Index r = 0; r < natural.rows(); ++r) out.row(r) = to_coded(Eigen::VectorXd(natural.row(r).transpose())).transpose();
    return out;
}

Coding Coding::subset(const std::vector<std::string>& codes) const {
    Coding out;
    for (const auto& c : codes) out.factors.push_back(factors[index_of(c)]);
    return out;
}

}  // namespace doe
