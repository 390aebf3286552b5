// Tests of doe/design.hpp: the designs against the reference paper's tables (Table 7, Table 11)
// and against the analytic properties that define them (orthogonality, rotatability, ...).
#include "doe/csv.hpp"
#include "doe/design.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

namespace {

// Coded levels are small integers (or alpha): any difference beyond rounding is a wrong design.
constexpr double exact = 1e-12;

std::string paper(const std::string& file) { return std::string(DEMCAL_PAPER_DIR) + "/" + file; }

double max_abs_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    REQUIRE(a.rows() == b.rows());
    REQUIRE(a.cols() == b.cols());
    return (a - b).cwiseAbs().maxCoeff();
}

// X'X = n I: balanced, pairwise orthogonal +-1 columns.
void check_orthogonal_two_level(const Eigen::MatrixXd& x) {
    const Eigen::MatrixXd gram = x.transpose() * x;
    const Eigen::MatrixXd expected = static_cast<double>(x.rows()) * Eigen::MatrixXd::Identity(x.cols(), x.cols());
    CHECK(max_abs_diff(gram, expected) <= exact);
    CHECK(x.colwise().sum().cwiseAbs().maxCoeff() <= exact);  // n/2 highs and n/2 lows per column
}

// Sum over runs of x_i^a * x_j^b (a design moment, Box & Hunter 1957).
double moment(const Eigen::MatrixXd& x, int i, int a, int j, int b) {
    return (x.col(i).array().pow(a) * x.col(j).array().pow(b)).sum();
}

int count_nonzero(const Eigen::RowVectorXd& row) { return static_cast<int>((row.array().abs() > exact).count()); }

}  // namespace

TEST_CASE("plackett_burman(12, 5) is Table 7 of the paper, row by row") {
    const doe::CsvTable table7 = doe::read_csv(paper("table07_plackett_burman.csv"));
    const doe::Design d = doe::plackett_burman(12, 5);
    CHECK(d.kind == "plackett_burman");
    CHECK(d.factor_names == std::vector<std::string>{"X1", "X2", "X3", "X4", "X5"});
    // Source: Table 7 (coded levels of runs 1..12 in the published order).
    CHECK(max_abs_diff(d.coded, table7.numeric_columns({"X1", "X2", "X3", "X4", "X5"})) <= exact);
    CHECK(d.run_order == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
    CHECK_FALSE(d.seed.has_value());
}

TEST_CASE("Plackett-Burman 12, 20 and 24 runs: cyclic layout, balanced orthogonal columns") {
    for (int n : {12, 20, 24}) {
        CAPTURE(n);
        const doe::Design d = doe::plackett_burman(n, n - 1);
        REQUIRE(d.n_runs() == n);
        REQUIRE(d.n_factors() == n - 1);
        // Plackett & Burman 1946: X'X = N I for the saturated design.
        check_orthogonal_two_level(d.coded);
        // Layout of Table 7: column j is column 1 shifted down cyclically by j, last row all low.
        const int cycle = n - 1;
        for (int j = 1; j < n - 1; ++j)
            for (int r = 0; r < cycle; ++r) CHECK(std::abs(d.coded(r, j) - d.coded((r - j + cycle) % cycle, 0)) <= exact);
        CHECK(max_abs_diff(d.coded.row(n - 1), Eigen::RowVectorXd::Constant(n - 1, -1.0)) <= exact);
    }
}

TEST_CASE("Plackett-Burman with fewer factors takes the first columns, with given names") {
    const doe::Design full = doe::plackett_burman(20, 19);
    const doe::Design d = doe::plackett_burman(20, 3, {"stiffness", "stress", "radius"});
    CHECK(d.factor_names == std::vector<std::string>{"stiffness", "stress", "radius"});
    CHECK(max_abs_diff(d.coded, full.coded.leftCols(3)) <= exact);
    REQUIRE_FALSE(d.notes.empty());
    CHECK(d.notes.front().find("++--++++-+-+----++-") != std::string::npos);  // the N = 20 generator
}

TEST_CASE("Plackett-Burman rejects bad sizes and names") {
    CHECK_THROWS_WITH_AS(doe::plackett_burman(16, 5), doctest::Contains("n_runs must be 12, 20 or 24 (got 16)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::plackett_burman(12, 12), doctest::Contains("n_factors must be 1..11 for 12 runs (got 12)"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::plackett_burman(24, 0), doctest::Contains("n_factors must be 1..23"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::plackett_burman(12, 5, {"a", "b"}), doctest::Contains("plackett_burman: 2 names given for 5 factors"),
                         doe::InputError);
}

TEST_CASE("box_behnken(3, 3) is Table 11 of the paper, in its order") {
    const doe::CsvTable table11 = doe::read_csv(paper("table11_box_behnken.csv"));
    const doe::Design d = doe::box_behnken(3, 3, {"X1", "X2", "X5"});
    CHECK(d.kind == "box_behnken");
    // Source: Table 11 (15 runs: pairs (1,2), (1,3), (2,3) at +-1, then 3 centre runs).
    CHECK(max_abs_diff(d.coded, table11.numeric_columns({"X1", "X2", "X5"})) <= exact);
    CHECK(d.center_runs() == std::vector<bool>{false, false, false, false, false, false, false, false, false, false, false,
                                               false, true, true, true});
}

TEST_CASE("Box-Behnken 3..7 factors: run counts and first-order orthogonality") {
    // Run counts of Box & Behnken 1960 (without centre runs): k = 3..5 all pairs x 4, k = 6, 7
    // seven/six blocks of three factors x 8.
    const std::vector<std::pair<int, int>> runs_without_center = {{3, 12}, {4, 24}, {5, 40}, {6, 48}, {7, 56}};
    for (const auto& [k, edge_runs] : runs_without_center) {
        CAPTURE(k);
        const int n_center = 2;
        const doe::Design d = doe::box_behnken(k, n_center);
        REQUIRE(d.n_runs() == edge_runs + n_center);
        const int varied = k <= 5 ? 2 : 3;
        for (int r = 0; r < edge_runs; ++r) CHECK(count_nonzero(d.coded.row(r)) == varied);
        const auto centre = d.center_runs();
        CHECK(std::count(centre.begin(), centre.end(), true) == n_center);
        // Linear columns balanced and mutually orthogonal: X'X diagonal.
        const Eigen::MatrixXd gram = d.coded.transpose() * d.coded;
        CHECK(max_abs_diff(gram, Eigen::MatrixXd(gram.diagonal().asDiagonal())) <= exact);
        CHECK(d.coded.colwise().sum().cwiseAbs().maxCoeff() <= exact);
    }
}

TEST_CASE("Box-Behnken 6 and 7 factors use the published blocks of three") {
    const std::vector<std::set<int>> blocks6 = {{0, 1, 3}, {1, 2, 4}, {2, 3, 5}, {0, 3, 4}, {1, 4, 5}, {0, 2, 5}};
    const std::vector<std::set<int>> blocks7 = {{3, 4, 5}, {0, 5, 6}, {1, 4, 6}, {0, 1, 3}, {2, 3, 6}, {0, 2, 4}, {1, 2, 5}};
    for (const auto& [k, blocks] : {std::pair{6, blocks6}, std::pair{7, blocks7}}) {
        CAPTURE(k);
        const doe::Design d = doe::box_behnken(k, 0);
        for (std::size_t b = 0; b < blocks.size(); ++b)
            for (int r = 0; r < 8; ++r) {
                const Eigen::RowVectorXd row = d.coded.row(static_cast<Eigen::Index>(8 * b) + r);
                std::set<int> varied;
                for (int j = 0; j < k; ++j)
                    if (std::abs(row[j]) > exact) varied.insert(j);
                CHECK(varied == blocks[b]);
            }
    }
}

TEST_CASE("Box-Behnken 4 and 7 factors are rotatable, 6 factors estimate every interaction") {
    // Rotatability (Box & Hunter 1957): [iiii] = 3 [iijj] for every pair i != j; Box & Behnken 1960
    // list the 4- and 7-factor designs as rotatable. Centre runs do not change these moments.
    for (int k : {4, 7}) {
        CAPTURE(k);
        const Eigen::MatrixXd x = doe::box_behnken(k, 3).coded;
        for (int i = 0; i < k; ++i)
            for (int j = 0; j < k; ++j)
                if (i != j) CHECK(std::abs(moment(x, i, 4, j, 0) - 3.0 * moment(x, i, 2, j, 2)) <= exact);
    }
    // The 7-factor blocks are a balanced incomplete block design: each pair in one block, 8 runs.
    const Eigen::MatrixXd x7 = doe::box_behnken(7, 0).coded;
    for (int i = 0; i < 7; ++i)
        for (int j = i + 1; j < 7; ++j) CHECK(std::abs(moment(x7, i, 2, j, 2) - 8.0) <= exact);
    // 6 factors: every pair shares a block at least once (so x_i x_j is estimable), each factor in
    // three blocks (24 runs at +-1).
    const Eigen::MatrixXd x6 = doe::box_behnken(6, 0).coded;
    for (int i = 0; i < 6; ++i) {
        CHECK(std::abs(x6.col(i).squaredNorm() - 24.0) <= exact);
        for (int j = i + 1; j < 6; ++j) CHECK(moment(x6, i, 2, j, 2) >= 8.0 - exact);
    }
}

TEST_CASE("Box-Behnken rejects bad sizes") {
    CHECK_THROWS_WITH_AS(doe::box_behnken(2, 3), doctest::Contains("box_behnken: n_factors must be 3..7 (got 2)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::box_behnken(8, 3), doctest::Contains("n_factors must be 3..7 (got 8)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::box_behnken(3, -1), doctest::Contains("n_center must be >= 0 (got -1)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::box_behnken(3, 1, {"a"}), doctest::Contains("box_behnken: 1 names given for 3 factors"),
                         doe::InputError);
}

TEST_CASE("full_factorial is in Yates standard order") {
    const doe::Design d = doe::full_factorial(3);
    Eigen::MatrixXd yates(8, 3);
    // Yates order: the first factor alternates fastest (Box, Hunter & Hunter, Table 5.2).
    yates << -1, -1, -1, 1, -1, -1, -1, 1, -1, 1, 1, -1, -1, -1, 1, 1, -1, 1, -1, 1, 1, 1, 1, 1;
    CHECK(d.kind == "full_factorial");
    CHECK(max_abs_diff(d.coded, yates) <= exact);
    check_orthogonal_two_level(doe::full_factorial(5).coded);
    CHECK_THROWS_WITH_AS(doe::full_factorial(0), doctest::Contains("full_factorial: n_factors must be 1..20 (got 0)"),
                         doe::InputError);
}

TEST_CASE("general_factorial: equally spaced levels, first factor fastest") {
    const doe::Design d = doe::general_factorial({3, 2});
    Eigen::MatrixXd expected(6, 2);
    expected << -1, -1, 0, -1, 1, -1, -1, 1, 0, 1, 1, 1;
    CHECK(max_abs_diff(d.coded, expected) <= exact);
    // With two levels everywhere it is the Yates-order 2^k.
    CHECK(max_abs_diff(doe::general_factorial({2, 2, 2}).coded, doe::full_factorial(3).coded) <= exact);
    // Five levels: -1, -0.5, 0, 0.5, 1.
    CHECK(std::abs(doe::general_factorial({5}).coded(1, 0) + 0.5) <= exact);
    CHECK_THROWS_WITH_AS(doe::general_factorial({3, 1}), doctest::Contains("factor 2 needs at least 2 levels (got 1)"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::general_factorial({}), doctest::Contains("general_factorial: no factors given"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::general_factorial({100, 100, 101}), doctest::Contains("more than 1000000 runs"), doe::InputError);
}

TEST_CASE("fractional_factorial 2^(4-1) with D = ABC") {
    const doe::Design d = doe::fractional_factorial(4, {"D=ABC"});
    REQUIRE(d.n_runs() == 8);
    CHECK(d.kind == "fractional_factorial");
    CHECK(max_abs_diff(d.coded.leftCols(3), doe::full_factorial(3).coded) <= exact);
    const Eigen::VectorXd abc = d.coded.col(0).cwiseProduct(d.coded.col(1)).cwiseProduct(d.coded.col(2));
    CHECK(max_abs_diff(d.coded.col(3), abc) <= exact);  // the generator itself
    check_orthogonal_two_level(d.coded);
    // Written with factor names and '*': the same design.
    CHECK(max_abs_diff(doe::fractional_factorial(4, {"X4 = X1*X2*X3"}).coded, d.coded) <= exact);
    // Defining relation I = ABCD: resolution IV, mains aliased with three-factor interactions
    // and two-factor interactions in pairs (Montgomery, Example 8.1).
    const doe::AliasStructure alias = doe::alias_structure(4, {"D=ABC"});
    CHECK(alias.defining_relation == std::vector<std::string>{"I = ABCD"});
    CHECK(alias.resolution == 4);
    CHECK(alias.aliases == std::vector<std::string>{"A = BCD", "B = ACD", "C = ABD", "D = ABC", "AB = CD", "AC = BD", "AD = BC"});
    CHECK(std::find(d.notes.begin(), d.notes.end(), "resolution IV") != d.notes.end());
    CHECK(std::find(d.notes.begin(), d.notes.end(), "alias: AB = CD") != d.notes.end());
}

TEST_CASE("fractional_factorial 2^(5-2) and negative generators") {
    // D = AB, E = AC: I = ABD = ACE = BCDE, resolution III (Montgomery §8.3).
    const doe::AliasStructure alias = doe::alias_structure(5, {"D=AB", "E=AC"});
    CHECK(alias.defining_relation == std::vector<std::string>{"I = ABD", "I = ACE", "I = BCDE"});
    CHECK(alias.resolution == 3);
    REQUIRE_FALSE(alias.aliases.empty());
    CHECK(alias.aliases.front() == "A = BD = CE = ABCDE");
    check_orthogonal_two_level(doe::fractional_factorial(5, {"D=AB", "E=AC"}).coded);

    // D = -ABC is the other half fraction: I = -ABCD.
    const doe::Design minus = doe::fractional_factorial(4, {"D=-ABC"});
    const doe::Design plus = doe::fractional_factorial(4, {"D=ABC"});
    CHECK(max_abs_diff(minus.coded.col(3), -plus.coded.col(3)) <= exact);
    const doe::AliasStructure minus_alias = doe::alias_structure(4, {"D=-ABC"});
    CHECK(minus_alias.defining_relation == std::vector<std::string>{"I = -ABCD"});
    CHECK(minus_alias.aliases.front() == "A = -BCD");

    // Without generators: a full factorial, nothing aliased.
    const doe::AliasStructure none = doe::alias_structure(3, {});
    CHECK(none.defining_relation.empty());
    CHECK(none.aliases.empty());
    CHECK(none.resolution == 0);
}

TEST_CASE("fractional_factorial rejects malformed generators") {
    using doctest::Contains;
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"DABC"}), Contains("generator 'DABC' must have the form D=ABC"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"A=BCD"}), Contains("generator 'A=BCD' defines base factor X1"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"D=ABQ"}), Contains("generator 'D=ABQ': unknown factor 'Q' in 'ABQ' (use letters A..D"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(5, {"D=AB", "D=AC"}), Contains("factor X4 has two generators"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(5, {"D=AB", "E=AD"}),
                         Contains("generator 'E=AD': the right side may use only the base factors X1..X3"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"D=AAB"}), Contains("generator 'D=AAB' uses factor X1 twice"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"DC=AB"}), Contains("the left side must be one factor"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"D="}), Contains("generator 'D=' has an empty side"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(4, {"D=A**B"}), Contains("has an empty factor between '*'"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(3, {"A=B", "B=C", "C=A"}), Contains("3 generators leave no base factors"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::fractional_factorial(1, {}), Contains("fractional_factorial: n_factors must be 2..26 (got 1)"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::alias_structure(4, {"D=ABC"}, {"a"}), Contains("alias_structure: 1 names given for 4 factors"),
                         doe::InputError);
}

TEST_CASE("central_composite: rotatable alpha and rotatability condition") {
    const doe::Design d = doe::central_composite(3);  // defaults: rotatable, 4 centre runs
    CHECK(d.kind == "central_composite");
    REQUIRE(d.n_runs() == 8 + 6 + 4);
    const double alpha = std::pow(8.0, 0.25);  // F^(1/4), Myers & Montgomery §7.4.1
    CHECK(std::abs(doe::ccd_alpha(3, {}) - alpha) <= exact);
    CHECK(max_abs_diff(d.coded.topRows(8), doe::full_factorial(3).coded) <= exact);
    CHECK(std::abs(d.coded(8, 0) + alpha) <= exact);  // axial pair of X1: -alpha, +alpha
    CHECK(std::abs(d.coded(9, 0) - alpha) <= exact);
    const std::vector<bool> centre = d.center_runs();
    CHECK(std::count(centre.begin(), centre.end(), true) == 4);
    // Rotatability: [iiii] = 3 [iijj].
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (i != j) CHECK(std::abs(moment(d.coded, i, 4, j, 0) - 3.0 * moment(d.coded, i, 2, j, 2)) <= 1e-9);
}

TEST_CASE("central_composite: a fractional core under the design's own names") {
    doe::CcdOptions half;
    half.generators = {"speed=load*gap*angle*depth"};  // the generator by the user's names, as the notes show them
    const doe::Design d = doe::central_composite(5, half, {"load", "gap", "angle", "depth", "speed"});
    CHECK(d.n_runs() == 16 + 10 + 4);
    CHECK(std::find(d.notes.begin(), d.notes.end(), "core letters: A=load, B=gap, C=angle, D=depth, E=speed") != d.notes.end());
}

TEST_CASE("central_composite: face-centred and orthogonal alpha") {
    doe::CcdOptions face;
    face.alpha = doe::Alpha::face_centered;
    face.n_center = 2;
    const doe::Design f = doe::central_composite(2, face);
    REQUIRE(f.n_runs() == 4 + 4 + 2);
    CHECK(std::abs(f.coded.cwiseAbs().maxCoeff() - 1.0) <= exact);  // alpha = 1: all runs on the cube

    doe::CcdOptions orthogonal;
    orthogonal.alpha = doe::Alpha::orthogonal;
    orthogonal.n_center = 3;
    const doe::Design o = doe::central_composite(3, orthogonal);
    const double n = o.n_runs();
    const double alpha = doe::ccd_alpha(3, orthogonal);
    CHECK(std::abs(alpha - std::sqrt((std::sqrt(8.0 * n) - 8.0) / 2.0)) <= exact);  // Myers & Montgomery
    // Defining property: the centred pure-quadratic columns are orthogonal.
    const Eigen::MatrixXd sq = o.coded.array().square().matrix();
    const Eigen::MatrixXd centred = sq.rowwise() - sq.colwise().mean();
    const Eigen::MatrixXd gram = centred.transpose() * centred;
    for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j) CHECK(std::abs(gram(i, j)) <= 1e-9);
}

TEST_CASE("central_composite with a fractional 2^(5-1) core") {
    doe::CcdOptions options;
    options.generators = {"E=ABCD"};
    options.n_center = 6;
    const doe::Design d = doe::central_composite(5, options);
    REQUIRE(d.n_runs() == 16 + 10 + 6);
    CHECK(std::abs(doe::ccd_alpha(5, options) - 2.0) <= exact);  // 16^(1/4)
    CHECK(max_abs_diff(d.coded.topRows(16), doe::fractional_factorial(5, {"E=ABCD"}).coded) <= exact);
    CHECK(std::find(d.notes.begin(), d.notes.end(), "core resolution V") != d.notes.end());
    CHECK_THROWS_WITH_AS(doe::central_composite(1), doctest::Contains("central_composite: n_factors must be >= 2 (got 1)"),
                         doe::InputError);
    doe::CcdOptions bad;
    bad.n_center = -1;
    CHECK_THROWS_WITH_AS(doe::ccd_alpha(3, bad), doctest::Contains("n_center must be >= 0 (got -1)"), doe::InputError);
}

TEST_CASE("latin_hypercube: one point per stratum, deterministic per seed, maximin") {
    doe::LhsOptions options;
    options.seed = 7;
    const int n = 10, k = 3;
    const doe::Design d = doe::latin_hypercube(n, k, options);
    CHECK(d.kind == "latin_hypercube");
    REQUIRE(d.seed.has_value());
    CHECK(*d.seed == 7u);
    CHECK(d.coded.cwiseAbs().maxCoeff() <= 1.0);
    // Latin property (McKay et al. 1979): each column has exactly one point in each of n strata.
    for (int j = 0; j < k; ++j) {
        std::set<int> strata;
        for (int r = 0; r < n; ++r) strata.insert(static_cast<int>(std::floor((d.coded(r, j) + 1.0) / 2.0 * n)));
        CHECK(strata.size() == static_cast<std::size_t>(n));
    }
    CHECK(max_abs_diff(doe::latin_hypercube(n, k, options).coded, d.coded) <= 0.0);  // same seed, same design
    doe::LhsOptions other = options;
    other.seed = 8;
    CHECK(max_abs_diff(doe::latin_hypercube(n, k, other).coded, d.coded) > 0.0);

    // The search starts from the first random candidate of the same stream and never accepts a
    // worse design, so its minimum distance is at least that candidate's.
    auto min_distance = [](const Eigen::MatrixXd& x) {
        double m = INFINITY;
        for (Eigen::Index i = 0; i < x.rows(); ++i)
            for (Eigen::Index j = i + 1; j < x.rows(); ++j) m = std::min(m, (x.row(i) - x.row(j)).norm());
        return m;
    };
    doe::LhsOptions single = options;
    single.candidates = 1;
    single.iterations = 0;
    CHECK(min_distance(d.coded) >= min_distance(doe::latin_hypercube(n, k, single).coded) - exact);
}

TEST_CASE("latin_hypercube rejects bad sizes") {
    CHECK_THROWS_WITH_AS(doe::latin_hypercube(1, 2), doctest::Contains("n_runs must be >= 2 (got 1)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::latin_hypercube(5, 0), doctest::Contains("n_factors must be >= 1 (got 0)"), doe::InputError);
    doe::LhsOptions bad;
    bad.candidates = 0;
    CHECK_THROWS_WITH_AS(doe::latin_hypercube(5, 2, bad), doctest::Contains("candidates must be >= 1 (got 0)"), doe::InputError);
    bad = {};
    bad.iterations = -1;
    CHECK_THROWS_WITH_AS(doe::latin_hypercube(5, 2, bad), doctest::Contains("iterations must be >= 0 (got -1)"), doe::InputError);
}

TEST_CASE("randomized shuffles the run order only and records the seed") {
    const doe::Design d = doe::plackett_burman(12, 5);
    const doe::Design r = doe::randomized(d, 42);
    CHECK(max_abs_diff(r.coded, d.coded) <= 0.0);  // standard order kept
    REQUIRE(r.seed.has_value());
    CHECK(*r.seed == 42u);
    std::vector<int> sorted = r.run_order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == d.run_order);  // a permutation of 0..11
    CHECK(r.run_order != d.run_order);
    CHECK(doe::randomized(d, 42).run_order == r.run_order);
    CHECK(doe::randomized(d, 43).run_order != r.run_order);
}

TEST_CASE("natural() maps the coded design through the coding (Table 6 levels)") {
    doe::Design d = doe::plackett_burman(12, 5);
    CHECK_THROWS_WITH_AS(d.natural(), doctest::Contains("plackett_burman design has no coding"), doe::InputError);
    d.coding = doe::read_levels_csv(paper("table06_pb_factor_levels.csv"));
    const Eigen::MatrixXd natural = d.natural();
    // Table 7 run 1 is (+, +, -, +, +): Table 6 highs and lows, relative 1e-12.
    const Eigen::RowVectorXd run1 = natural.row(0);
    const std::vector<double> expected = {9e10, 9e10, 1.5e11, 1e13, 0.70};
    for (int j = 0; j < 5; ++j) CHECK(run1[j] == doctest::Approx(expected[static_cast<std::size_t>(j)]).epsilon(1e-12));
    d.coding->factors.pop_back();
    CHECK_THROWS_WITH_AS(d.natural(), doctest::Contains("design has 5 factors, its coding 4"), doe::InputError);
}

TEST_CASE("default_names") {
    CHECK(doe::default_names(3) == std::vector<std::string>{"X1", "X2", "X3"});
    CHECK(doe::default_names(0).empty());
    CHECK_THROWS_WITH_AS(doe::default_names(-1), doctest::Contains("negative factor count -1"), doe::InputError);
}
