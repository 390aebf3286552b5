// Equations in coded and natural units and the Design-Expert-style report (surrogate/fit.hpp).
#include "surrogate/fit.hpp"

#include "statistics.hpp"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <map>

namespace surrogate {

namespace {

constexpr double significance_level = 0.05;  // Design-Expert's "significant" tag

double binomial(int n, int k) {
    double out = 1.0;
    for (int i = 1; i <= k; ++i) out = out * (n - k + i) / i;
    return out;
}

/// Calls `visit` with every power vector k, 0 <= k_i <= powers_i.
void for_each_sub_power(const std::vector<int>& powers, const std::function<void(const std::vector<int>&)>& visit) {
    std::vector<int> k(powers.size(), 0);
    while (true) {
        visit(k);
        std::size_t i = 0;
        while (i < k.size() && k[i] == powers[i]) k[i++] = 0;
        if (i == k.size()) return;
        ++k[i];
    }
}

const doe::Coding& coding_of(const Fit& f) {
    if (!f.coding) throw InputError("natural-unit equation needs the factor coding (levels), and the fit has none");
    if (f.coding->size() != f.model.factors.size())
        throw InputError(fmt::format("the coding has {} factors, the model {}", f.coding->size(), f.model.factors.size()));
    return *f.coding;
}

/// "Fm = +52.62 +0.73*X1 ..." from coefficients and term labels.
std::string equation(const std::string& response, const Eigen::VectorXd& coefficients, const Model& model,
                     const std::vector<std::string>& factor_labels, int digits) {
    std::string out = response + " =";
    for (std::size_t t = 0; t < model.terms.size(); ++t) {
        out += fmt::format(" {:+.{}g}", coefficients[static_cast<Eigen::Index>(t)], digits);
        if (model.terms[t].is_intercept()) continue;
        out += '*';  // appended separately: GCC 12 warns (-Wrestrict, falsely) on "*" + string
        out += model.terms[t].name(factor_labels);
    }
    return out;
}

std::string anova_line(const AnovaRow& row, bool tagged) {
    return fmt::format("{:<16}{:>14}{:>5}{:>14}{:>11}{:>11}  {}\n", row.source, detail::format_number(row.sum_of_squares),
                       row.df, detail::format_number(row.mean_square), detail::format_number(row.F, 4),
                       detail::format_p(row.p), tagged ? significance_tag(row.p) : "");
}

std::string anova_table(const Fit& f) {
    std::string out = fmt::format("ANOVA for {} model (Type III partial sums of squares)\n", f.model.kind == ModelKind::custom ? "reduced" : "the");
    out += fmt::format("{:<16}{:>14}{:>5}{:>14}{:>11}{:>11}\n", "Source", "Sum of Squares", "df", "Mean Square", "F-value", "p-value");
    out += anova_line(f.model_row, true);
    for (const auto& t : f.terms)
        if (t.name != "Intercept") out += anova_line(AnovaRow{t.name, t.sum_of_squares, t.df, t.sum_of_squares / t.df, t.F, t.p}, true);
    out += anova_line(f.residual, false);
    if (f.lack_of_fit) out += anova_line(*f.lack_of_fit, true);
    if (f.pure_error) out += anova_line(*f.pure_error, false);
    out += anova_line(f.total, false);
    if (!f.lack_of_fit_note.empty()) out += "Note: " + f.lack_of_fit_note + "\n";
    if (!f.eliminated.empty()) out += fmt::format("Removed by backward elimination: {}\n", fmt::join(f.eliminated, ", "));
    return out;
}

std::string statistics_block(const FitStatistics& s) {
    const auto line = [](const char* label, double value) {
        return fmt::format("{:<18}{:>12}\n", label, detail::format_number(value, 4));
    };
    return "Fit statistics\n" + line("Std. Dev.", s.std_dev) + line("Mean", s.mean) + line("C.V. %", s.cv_percent) +
           line("R²", s.r2) + line("Adjusted R²", s.adj_r2) + line("Predicted R²", s.pred_r2) +
           line("PRESS", s.press) + line("Adeq Precision", s.adeq_precision);
}

std::string coefficient_table(const Fit& f) {
    const int percent = static_cast<int>(std::lround(100.0 * f.confidence));
    std::string out = "Coefficients in terms of coded factors\n";
    out += fmt::format("{:<16}{:>14}{:>4}{:>12}{:>14}{:>14}{:>9}\n", "Factor", "Estimate", "df", "Std. Error",
                       fmt::format("{}% CI Low", percent), fmt::format("{}% CI High", percent), "VIF");
    for (const auto& t : f.terms)
        out += fmt::format("{:<16}{:>14}{:>4}{:>12}{:>14}{:>14}{:>9}\n", t.name, detail::format_number(t.coefficient),
                           t.df, detail::format_number(t.std_error, 4), detail::format_number(t.ci_low),
                           detail::format_number(t.ci_high), detail::format_number(t.vif, 4));
    return out;
}

}  // namespace

std::string significance_tag(double p) {
    if (std::isnan(p)) return "";
    return p < significance_level ? "significant" : "not significant";
}

// With x_i = a_i s_i + d_i, a_i = 1 / h_i and d_i = -c_i / h_i (s = natural value or its log10,
// c and h the centre and half range of s), a term b prod x_i^p_i expands binomially into
// b prod_i sum_k C(p_i, k) a_i^k d_i^(p_i - k) s_i^k; each monomial s^k lands on the model term
// with powers k, which a hierarchical model always has.
Eigen::VectorXd Fit::natural_coefficients() const {
    const doe::Coding& levels = coding_of(*this);
    std::vector<double> slope, offset;
    for (const auto& factor : levels.factors) {
        const auto scaled = [&](double v) { return factor.scale == doe::Scale::log ? std::log10(v) : v; };
        const double centre = 0.5 * (scaled(factor.low) + scaled(factor.high));
        slope.push_back(1.0 / factor.half_range());
        offset.push_back(-centre / factor.half_range());
    }
    std::map<std::vector<int>, Eigen::Index> index_of_powers;
    for (std::size_t t = 0; t < model.terms.size(); ++t) index_of_powers[model.terms[t].powers] = static_cast<Eigen::Index>(t);

    Eigen::VectorXd natural = Eigen::VectorXd::Zero(coefficients.size());
    for (std::size_t t = 0; t < model.terms.size(); ++t) {
        const auto& powers = model.terms[t].powers;
        for_each_sub_power(powers, [&](const std::vector<int>& k) {
            const auto target = index_of_powers.find(k);
            if (target == index_of_powers.end())
                throw InputError(fmt::format("the natural-unit equation needs term {} that the model lacks (the model is not hierarchical)",
                                             Term{k}.name(model.factors)));
            double weight = coefficients[static_cast<Eigen::Index>(t)];
            for (std::size_t i = 0; i < powers.size(); ++i)
                weight *= binomial(powers[i], k[i]) * std::pow(slope[i], k[i]) * std::pow(offset[i], powers[i] - k[i]);
            natural[target->second] += weight;
        });
    }
    return natural;
}

std::string Fit::equation_coded(int digits) const {
    return equation(response_name, coefficients, model, model.factors, digits);
}

std::string Fit::equation_natural(int digits) const {
    const doe::Coding& levels = coding_of(*this);
    std::vector<std::string> labels;
    for (std::size_t i = 0; i < model.factors.size(); ++i)
        labels.push_back(levels.factors[i].scale == doe::Scale::log ? "log10(" + model.factors[i] + ")" : model.factors[i]);
    return equation(response_name, natural_coefficients(), model, labels, digits);
}

std::string Fit::report() const {
    std::string out = fmt::format("Response: {} ({} runs, {} model terms)\n\n", response_name, n_runs, model.n_terms());
    out += anova_table(*this) + "\n" + statistics_block(stats) + "\n" + coefficient_table(*this) + "\n";
    out += "Final equation in terms of coded factors:\n  " + equation_coded() + "\n";
    if (coding) {
        out += "Final equation in terms of actual factors";
        for (const auto& factor : coding->factors)
            if (!factor.unit.empty()) out += fmt::format(" [{}: {}]", factor.code, factor.unit);
        out += ":\n  " + equation_natural() + "\n";
    }
    return out;
}

}  // namespace surrogate
