// File-level design and analysis steps (calibrate/analyze.hpp).
#include "calibrate/analyze.hpp"

#include "doe/csv.hpp"
#include "surrogate/json.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace calibrate {

namespace {

bool is_count(const std::string& text) {
    return !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
}

std::vector<std::string> factor_names(const std::vector<std::string>& factors) {
    if (factors.empty()) throw doe::InputError("--factors: give factor names (X1,X2,...) or a count");
    if (factors.size() == 1 && is_count(factors[0])) return doe::default_names(std::stoi(factors[0]));
    for (std::size_t i = 0; i < factors.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            if (factors[i] == factors[j]) throw doe::InputError(fmt::format("--factors: '{}' appears twice", factors[i]));
    return factors;
}

// Levels of the named factors, in that order; the message names the levels file.
doe::Coding levels_for(const std::string& path, const std::vector<std::string>& names) {
    const doe::Coding all = doe::read_levels_csv(path);
    try {
        return all.subset(names);
    } catch (const doe::InputError& e) {
        throw doe::InputError(fmt::format("{}: {}", path, e.what()));
    }
}

doe::Alpha parse_alpha(const std::string& text) {
    if (text == "rotatable") return doe::Alpha::rotatable;
    if (text == "face" || text == "face_centered" || text == "face-centered") return doe::Alpha::face_centered;
    if (text == "orthogonal") return doe::Alpha::orthogonal;
    throw doe::InputError(fmt::format("--alpha: '{}' is not one of rotatable, face, orthogonal", text));
}

bool two_level(const Eigen::MatrixXd& coded) {
    return (coded.array().abs() - 1.0).abs().maxCoeff() < 1e-12;
}

/// Natural design values coded with the levels, cell by cell so that a bad one is named by its
/// line. A value far outside its levels is one in another unit (X5 in m where the levels say mm),
/// not a design point: the fit would call the column aliased, or take it silently. "Far" is beyond
/// a central composite design's axial points: 2, or the rotatable alpha of a full 2^k core
/// (doe::ccd_alpha, 2^(k/4)) where that is larger, and a little more for rounded cells.
Eigen::MatrixXd code_natural(const doe::CsvTable& table, const Eigen::MatrixXd& natural, const doe::Coding& coding) {
    const double limit = std::max(2.0, std::pow(2.0, static_cast<double>(coding.size()) / 4.0)) + 0.05;
    Eigen::MatrixXd coded(natural.rows(), natural.cols());
    for (Eigen::Index r = 0; r < natural.rows(); ++r) {
        const std::string where = fmt::format("{}:{}", table.path, table.line_numbers[static_cast<std::size_t>(r)]);
        for (Eigen::Index j = 0; j < natural.cols(); ++j) {
            const doe::Factor& f = coding.factors[static_cast<std::size_t>(j)];
            try {
                coded(r, j) = f.to_coded(natural(r, j));
            } catch (const doe::InputError& e) {
                throw doe::InputError(fmt::format("{}: {}", where, e.what()));
            }
            if (std::abs(coded(r, j)) > limit)
                throw doe::InputError(fmt::format("{}: factor {} = {:g} lies outside its levels [{:g}, {:g}]{} by far (coded {:.3g}): "
                                                  "the wrong unit?",
                                                  where, f.code, natural(r, j), f.low, f.high, f.unit.empty() ? "" : " " + f.unit,
                                                  coded(r, j)));
        }
    }
    return coded;
}

}  // namespace

doe::Design build_design(const DesignRequest& request) {
    const std::vector<std::string> names = factor_names(request.factors);
    const int k = static_cast<int>(names.size());
    doe::Design design;
    if (request.kind == "pb") {
        if (request.runs <= 0) throw doe::InputError("design pb: --runs is required (12, 20 or 24)");
        design = doe::plackett_burman(request.runs, k, names);
    } else if (request.kind == "bbd") {
        design = doe::box_behnken(k, request.center < 0 ? 3 : request.center, names);
    } else if (request.kind == "ccd") {
        doe::CcdOptions options;
        options.alpha = parse_alpha(request.alpha);
        if (request.center >= 0) options.n_center = request.center;
        options.generators = request.generators;
        design = doe::central_composite(k, options, names);
    } else if (request.kind == "factorial") {
        if (request.levels_per_factor < 2)
            throw doe::InputError(fmt::format("design factorial: --levels-per-factor must be at least 2 (got {})",
                                              request.levels_per_factor));
        if (request.levels_per_factor == 2)
            design = request.generators.empty() ? doe::full_factorial(k, names)
                                                : doe::fractional_factorial(k, request.generators, names);
        else if (!request.generators.empty())
            throw doe::InputError("design factorial: --generators needs a two-level factorial");
        else
            design = doe::general_factorial(std::vector<int>(names.size(), request.levels_per_factor), names);
    } else if (request.kind == "lhs") {
        if (request.runs <= 0) throw doe::InputError("design lhs: --runs is required");
        doe::LhsOptions options;
        if (request.seed) options.seed = *request.seed;
        design = doe::latin_hypercube(request.runs, k, options, names);
    } else {
        throw doe::InputError(fmt::format("design: unknown kind '{}' (pb, bbd, ccd, factorial, lhs)", request.kind));
    }
    if (!request.levels_path.empty()) design.coding = levels_for(request.levels_path, names);
    if (request.seed) design = doe::randomized(std::move(design), *request.seed);
    return design;
}

AnalyzeResult analyze(const AnalyzeRequest& request) {
    if (!(request.alpha > 0 && request.alpha < 1))
        throw doe::InputError(fmt::format("--alpha: the significance level must lie in (0, 1) (got {})", request.alpha));
    const doe::CsvTable table = doe::read_csv(request.data_path);
    const std::vector<std::string> names = factor_names(request.factors);
    for (const auto& name : names) (void)table.column(name);  // names the missing column
    (void)table.column(request.response);
    if (std::find(names.begin(), names.end(), request.response) != names.end())
        throw doe::InputError(fmt::format("--response '{}' is also listed in --factors", request.response));

    Eigen::MatrixXd coded = table.numeric_columns(names);
    const Eigen::VectorXd y = table.numeric_column(request.response);

    std::optional<doe::Coding> coding;
    if (!request.levels_path.empty()) coding = levels_for(request.levels_path, names);
    if (request.natural) {
        if (!coding) throw doe::InputError("--natural needs --levels to code the factor columns");
        coded = code_natural(table, coded, *coding);
    }

    const auto kind = surrogate::Model::parse_kind(request.model);
    const auto model = surrogate::Model::of_kind(kind, names);
    surrogate::FitOptions options;
    options.backward_elimination = request.backward;
    options.alpha_out = request.alpha_out;
    options.validate();

    AnalyzeResult result;
    try {
        result.fit = surrogate::fit(coded, y, model, options);
    } catch (const doe::InputError& e) {
        throw doe::InputError(fmt::format("{}: {}", request.data_path, e.what()));
    }
    result.fit.coding = coding;
    result.fit.response_name = request.response;

    if (kind == surrogate::ModelKind::linear && two_level(coded))
        result.screening = surrogate::screen(coded, y, names, request.alpha);
    if (kind == surrogate::ModelKind::quadratic && result.fit.eliminated.empty())
        result.canonical = surrogate::canonical(result.fit);

    result.report = fmt::format("Response {} from {} ({} runs), {} model in {}\n\n", request.response,
                                request.data_path, table.n_rows(), request.model, fmt::join(names, ", "));
    result.report += result.fit.report();
    // appended in two steps: "\n" + a temporary string made GCC 12 warn falsely (-Wrestrict, GCC bug 105329)
    if (result.screening) result.report.append("\n").append(result.screening->report());
    if (result.canonical) result.report.append("\n").append(result.canonical->report());

    result.json = surrogate::to_json(result.fit);
    if (result.screening) {
        auto& effects = result.json["screening"]["effects"];
        effects = nlohmann::json::array();
        for (const auto& e : result.screening->effects) {
            const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
            effects.push_back({{"factor", e.factor}, {"effect", e.effect}, {"sum_of_squares", e.sum_of_squares},
                               {"percent_contribution", e.percent_contribution}, {"F", num(e.F)}, {"p", num(e.p)},
                               {"rank", e.rank}, {"significant", e.significant}});
        }
        result.json["screening"]["lenth_pse"] = result.screening->lenth_pse;
        result.json["screening"]["lenth_me"] = result.screening->lenth_me;
        result.json["screening"]["lenth_sme"] = result.screening->lenth_sme;
        result.json["screening"]["ranking"] = result.screening->ranking;
    }
    return result;
}

}  // namespace calibrate
