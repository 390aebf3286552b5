// surrogate/fit.hpp — polynomial response surfaces in coded units, with ANOVA as Design-Expert
// prints it. Knows nothing about DEM.
//
// Example (the reference paper's Table 11 -> Table 12):
//   auto model = surrogate::Model::quadratic({"X1", "X2", "X5"});
//   auto fit = surrogate::fit(coded_X, y, model);
//   std::cout << fit.report();            // ANOVA, fit statistics, coefficients, equations
//   double f = fit.predict(Eigen::Vector3d(-0.908, 0.452, -0.08));
#pragma once

#include "doe/design.hpp"

#include <Eigen/Dense>

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace surrogate {

using doe::InputError;

enum class ModelKind { linear, interaction, quadratic, custom };

/// One polynomial term: the exponent of each factor (all zero = intercept).
struct Term {
    std::vector<int> powers;
    int order() const;                           ///< sum of powers
    bool is_intercept() const { return order() == 0; }
    /// Design-Expert-style name: "Intercept", "X1", "X1*X2", "X1^2".
    std::string name(const std::vector<std::string>& factors) const;
};

struct Model {
    ModelKind kind = ModelKind::custom;
    std::vector<std::string> factors;
    std::vector<Term> terms;   ///< intercept first; then main effects, interactions, squares

    static Model linear(std::vector<std::string> factors);
    static Model interaction(std::vector<std::string> factors);  ///< linear + all two-factor interactions
    static Model quadratic(std::vector<std::string> factors);    ///< interaction + pure squares
    static Model of_kind(ModelKind kind, std::vector<std::string> factors);
    /// Parses "linear" | "interaction" (also "2fi") | "quadratic"; throws InputError otherwise.
    static ModelKind parse_kind(const std::string& text);

    std::size_t n_terms() const { return terms.size(); }
    std::vector<std::string> term_names() const;
    /// Index of a term by its name; throws InputError.
    std::size_t term_index(const std::string& name) const;
    /// Model matrix (runs x terms) for coded points (runs x factors).
    Eigen::MatrixXd matrix(const Eigen::MatrixXd& coded) const;
    Eigen::RowVectorXd row(const Eigen::VectorXd& coded) const;
    /// Gradient of the model row w.r.t. the coded factors, times `coefficients`: d(prediction)/dx.
    Eigen::VectorXd gradient(const Eigen::VectorXd& coefficients, const Eigen::VectorXd& coded) const;
};

/// One ANOVA line. F and p are NaN where Design-Expert leaves them blank.
struct AnovaRow {
    std::string source;
    double sum_of_squares = 0.0;
    int df = 0;
    double mean_square = 0.0;
    double F = std::numeric_limits<double>::quiet_NaN();
    double p = std::numeric_limits<double>::quiet_NaN();
};

/// Design-Expert's tag beside an ANOVA p-value: "significant" below 0.05, "not significant" at or
/// above it, and "" where there is no p (NaN). For example significance_tag(0.0004) == "significant".
std::string significance_tag(double p);

struct TermEstimate {
    std::string name;
    double coefficient = 0.0;        ///< coded units
    double std_error = 0.0;          ///< NaN when no residual df
    double ci_low = 0.0, ci_high = 0.0;  ///< confidence interval at FitOptions::confidence
    double vif = 1.0;                ///< variance inflation factor; NaN for the intercept (blank in Design-Expert) and after fit_from_json
    double sum_of_squares = 0.0;     ///< Type III (partial) sum of squares; 0 for the intercept
    int df = 1;
    double F = std::numeric_limits<double>::quiet_NaN();
    double p = std::numeric_limits<double>::quiet_NaN();
    /// Effect = 2 x coefficient for a main effect or interaction on a ±1 coding (as screening prints);
    /// NaN for the intercept and squares.
    double effect = std::numeric_limits<double>::quiet_NaN();
};

struct FitStatistics {
    double std_dev = 0.0;       ///< sqrt(residual mean square)
    double mean = 0.0;
    double cv_percent = 0.0;
    double r2 = 0.0;
    double adj_r2 = 0.0;
    double pred_r2 = 0.0;       ///< 1 - PRESS / SS_total; NaN when a run has leverage 1
    double press = 0.0;         ///< sum (e_i / (1 - h_ii))^2
    double adeq_precision = 0.0;///< (max ŷ - min ŷ) / sqrt(p * MSE / n)  (Design-Expert)
};

struct FitOptions {
    double confidence = 0.95;          ///< for coefficient and prediction intervals
    bool backward_elimination = false; ///< drop the least significant term while p > alpha_out
    double alpha_out = 0.10;
    bool hierarchical = true;          ///< elimination keeps terms that a remaining term contains
    /// Tolerance of the rank-revealing decomposition; a smaller rank than terms is an aliased model.
    double rank_tolerance = 1e-10;
    void validate() const;
};

struct Interval {
    double low = 0.0, high = 0.0;
};

struct Fit {
    Model model;
    Eigen::VectorXd coefficients;        ///< one per model term, coded units
    Eigen::MatrixXd xtx_inverse;         ///< (X'X)^-1, for intervals
    int n_runs = 0;
    int residual_df = 0;
    double mse = 0.0;                    ///< residual mean square; NaN when residual_df is 0
    double confidence = 0.95;
    std::vector<TermEstimate> terms;     ///< same order as model.terms
    AnovaRow model_row, residual, total;
    std::optional<AnovaRow> lack_of_fit, pure_error;
    /// Why there is no lack-of-fit row (no replicated points, or no df left for lack of fit).
    std::string lack_of_fit_note;
    FitStatistics stats;
    std::vector<std::string> eliminated;  ///< terms removed by backward elimination, in order
    Eigen::VectorXd fitted, residuals, leverage;
    std::optional<doe::Coding> coding;   ///< for natural-unit equations and natural predictions
    std::string response_name = "y";

    double predict(const Eigen::VectorXd& coded) const;
    /// Interval for the mean response at `coded` (level = confidence).
    Interval confidence_interval(const Eigen::VectorXd& coded) const;
    /// Interval for one new observation at `coded`: ŷ ± t sqrt(MSE (1 + x'(X'X)^-1 x)).
    Interval prediction_interval(const Eigen::VectorXd& coded) const;
    /// "Fm = +52.62 +0.73*X1 ..." in coded factors.
    std::string equation_coded(int digits = 4) const;
    /// The same surface in natural units (log10(x) for log-coded factors); needs `coding`.
    std::string equation_natural(int digits = 6) const;
    /// Natural-unit coefficients of the expanded polynomial, same term order as model.terms, in
    /// the scaled variable (x, or log10 x); needs `coding`.
    Eigen::VectorXd natural_coefficients() const;
    /// Design-Expert layout: ANOVA table, fit statistics, coefficients with CIs and VIFs, equations.
    std::string report() const;
};

/// Least-squares fit of `model` to coded points X (runs x factors) and responses y, with a
/// column-pivoted QR. Throws InputError for fewer runs than terms, non-finite data, mismatched
/// sizes, or an aliased model (rank deficient), naming the aliased terms. The model's first term
/// must be the intercept (the ANOVA is on the corrected total).
Fit fit(const Eigen::MatrixXd& coded, const Eigen::VectorXd& y, const Model& model,
        const FitOptions& options = {});

// ---------------------------------------------------------------------------------------------

/// Canonical analysis of a quadratic (Myers & Montgomery §6.3): stationary point x_s = -B^-1 b / 2,
/// predicted response there, eigenvalues and eigenvectors of B, and its nature.
struct Canonical {
    Eigen::VectorXd stationary_point;    ///< coded
    std::optional<Eigen::VectorXd> stationary_natural;
    double predicted = 0.0;
    Eigen::VectorXd eigenvalues;         ///< ascending
    Eigen::MatrixXd eigenvectors;        ///< columns
    std::string nature;                  ///< "maximum", "minimum", "saddle point", "ridge"
    bool inside_region = false;          ///< |x_s|_inf <= 1
    std::string report() const;
};
/// Throws InputError when the model has no square terms.
Canonical canonical(const Fit& fit);

// ---------------------------------------------------------------------------------------------

/// Screening analysis of a two-level design (Plackett–Burman, fractional factorial).
struct ScreeningEffect {
    std::string factor;
    double effect = 0.0;          ///< mean(y | +1) - mean(y | -1) = 2 x coefficient
    double coefficient = 0.0;
    double sum_of_squares = 0.0;
    double percent_contribution = 0.0;
    double F = std::numeric_limits<double>::quiet_NaN();
    double p = std::numeric_limits<double>::quiet_NaN();
    int rank = 0;                 ///< 1 = largest |effect|
    bool significant = false;     ///< p < alpha, or |effect| > ME by Lenth when no residual df
};

struct Screening {
    std::vector<ScreeningEffect> effects;   ///< in factor order
    Fit linear_fit;                          ///< the first-order model behind it
    double alpha = 0.05;
    /// Lenth (1989): PSE = 1.5 median(|c_j| : |c_j| < 2.5 s0), s0 = 1.5 median|c_j|; margin of error
    /// ME = t(1 - alpha/2, m/3) PSE and simultaneous SME = t((1 + (1 - alpha)^(1/m))/2, m/3) PSE, on
    /// effects (t(0.975, m/3) and 0.95^(1/m) at the default alpha = 0.05).
    double lenth_pse = 0.0, lenth_me = 0.0, lenth_sme = 0.0;
    std::vector<std::string> ranking;        ///< factors by decreasing |effect|
    std::string report() const;
};
Screening screen(const Eigen::MatrixXd& coded, const Eigen::VectorXd& y,
                 const std::vector<std::string>& factors, double alpha = 0.05);

}  // namespace surrogate
