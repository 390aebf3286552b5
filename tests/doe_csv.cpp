// Tests of doe/csv.hpp: reading the paper's tables, every error message, design CSV output and
// atomic writes.
#include "doe/csv.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace {

std::string paper(const std::string& file) { return std::string(DEMCAL_PAPER_DIR) + "/" + file; }
std::string data(const std::string& file) { return std::string(DEMCAL_TEST_DATA) + "/" + file; }

// A fresh scratch directory per test process, removed at scope exit.
struct ScratchDir {
    std::filesystem::path path = std::filesystem::temp_directory_path() / ("demcal_doe_csv_" + std::to_string(::getpid()));
    ScratchDir() {
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~ScratchDir() {
        std::error_code ignored;
        std::filesystem::remove_all(path, ignored);
    }
};

}  // namespace

TEST_CASE("read_csv reads Table 11 with line numbers") {
    const doe::CsvTable t = doe::read_csv(paper("table11_box_behnken.csv"));
    CHECK(t.header == std::vector<std::string>{"run", "X1", "X2", "X5", "Fm_N"});
    REQUIRE(t.n_rows() == 15u);
    CHECK(t.line_numbers.front() == 2);
    CHECK(t.has_column("Fm_N"));
    CHECK_FALSE(t.has_column("Fm"));
    const Eigen::VectorXd fm = t.numeric_column("Fm_N");
    CHECK(fm[0] == doctest::Approx(11.96).epsilon(1e-12));   // Table 11, run 1
    CHECK(fm[14] == doctest::Approx(52.98).epsilon(1e-12));  // Table 11, run 15
    const Eigen::MatrixXd x = t.numeric_columns({"X5", "X1"});
    CHECK(x.cols() == 2);
    CHECK(std::abs(x(4, 0) + 1.0) <= 0.0);  // run 5: X5 = -1 (integer cell, parsed exactly)
    CHECK(std::abs(x(4, 1) + 1.0) <= 0.0);  // run 5: X1 = -1
}

TEST_CASE("read_csv trims cells, skips blank lines, honours quotes") {
    const doe::CsvTable t = doe::read_csv(data("doe_cells.csv"));
    REQUIRE(t.n_rows() == 5u);
    CHECK(t.rows[0][0] == "ok");
    CHECK(t.number(0, 1) == doctest::Approx(1.5).epsilon(1e-15));  // " 1.5 " trimmed
    CHECK(t.number(0, 2) == doctest::Approx(2.0).epsilon(1e-15));  // "+2": explicit sign accepted
    CHECK(t.rows[4][1] == "1,5");                                  // a quoted comma stays in the cell
    CHECK(t.line_numbers == std::vector<int>{2, 3, 4, 5, 6});
}

TEST_CASE("read_csv errors name the file and line") {
    using doctest::Contains;
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_does_not_exist.csv")), Contains("doe_does_not_exist.csv: cannot open file"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_empty.csv")), Contains("doe_empty.csv: empty file (no header row)"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_header_only.csv")), Contains("doe_header_only.csv: no data rows"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_ragged.csv")), Contains("doe_ragged.csv:4: 2 cells, header has 3"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_duplicate_header.csv")),
                         Contains("doe_duplicate_header.csv:1: duplicate column 'a' in header"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_csv(data("doe_empty_header.csv")),
                         Contains("doe_empty_header.csv:1: header column 2 has no name"), doe::InputError);
}

TEST_CASE("numeric cells: non-numbers, NaN, infinity, empty cells and missing columns") {
    using doctest::Contains;
    const doe::CsvTable t = doe::read_csv(data("doe_cells.csv"));
    CHECK_THROWS_WITH_AS(t.number(1, 1), Contains("doe_cells.csv:3: column 'x': 'abc' is not a number"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.number(2, 1), Contains("doe_cells.csv:4: column 'x': 'nan' is not a number"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.number(2, 2), Contains("doe_cells.csv:4: column 'y': 'inf' is not a number"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.number(3, 1), Contains("doe_cells.csv:5: column 'x': '' is not a number"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.numeric_column("x"), Contains("doe_cells.csv:3: column 'x'"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.column("z"), Contains("doe_cells.csv: no column 'z' (columns: name, x, y)"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.numeric_columns({"y", "z"}), Contains("no column 'z'"), doe::InputError);
    CHECK_THROWS_WITH_AS(t.number(9, 0), Contains("cell (9, 0) is outside the table (5 rows, 3 columns)"), doe::InputError);
}

TEST_CASE("read_levels_csv reads Tables 6 and 10 (centres checked)") {
    const doe::Coding t10 = doe::read_levels_csv(paper("table10_bbd_factor_levels.csv"));
    REQUIRE(t10.size() == 3u);
    CHECK(t10.factors[2].code == "X5");
    CHECK(t10.factors[2].name == "bond_radius");
    CHECK(t10.factors[2].unit == "mm");
    CHECK(t10.factors[2].low == doctest::Approx(0.45).epsilon(1e-15));   // Table 10
    CHECK(t10.factors[2].high == doctest::Approx(0.55).epsilon(1e-15));  // Table 10
    CHECK(t10.factors[0].scale == doe::Scale::linear);
    const doe::Coding t6 = doe::read_levels_csv(paper("table06_pb_factor_levels.csv"));
    REQUIRE(t6.size() == 5u);
    CHECK(t6.factors[3].high == doctest::Approx(1e13).epsilon(1e-15));  // Table 6, X4

    const doe::Coding log = doe::read_levels_csv(data("doe_levels_log.csv"));
    REQUIRE(log.size() == 2u);
    CHECK(log.factors[0].scale == doe::Scale::log);
    CHECK(std::abs(log.factors[0].to_coded(1.5e12)) <= 1e-12);  // geometric mean is coded 0
    // The centre is the geometric mean to the bit where sqrt(low * high) is exact (1e6..4e6: 2e6),
    // and coded 0 gives that same centre; 10^((lg low + lg high)/2) gave 2000000.0000000002.
    const doe::Factor held{"X", "k", "Pa", 1e6, 4e6, doe::Scale::log};
    CHECK(held.center() == 2e6);
    CHECK(held.to_natural(0.0) == 2e6);
    CHECK(held.to_natural(1.0) == doctest::Approx(4e6).epsilon(1e-14));
    CHECK(doe::Factor{"Y", "k", "mm", 0.35, 0.7, doe::Scale::linear}.center() == doctest::Approx(0.525).epsilon(1e-15));
    CHECK(log.factors[1].scale == doe::Scale::linear);          // explicit "linear", empty centre
}

TEST_CASE("coded -1 and +1 are the levels file's low and high to the bit, on either scale") {
    // Audit: 1.5e11 .. 1.5e13 log wrote 150000000000.00003 and 15000000000000.004 at -1 and +1,
    // since 10^(lg low) rounds. The ends are the levels as given, so exact equality (no tolerance).
    const doe::Coding log = doe::read_levels_csv(data("doe_levels_log.csv"));
    const doe::Factor& x3 = log.factors[0];
    CHECK(x3.to_natural(-1.0) == 1.5e11);
    CHECK(x3.to_natural(1.0) == 1.5e13);
    CHECK(x3.to_natural(0.0) == 1.5e12);  // sqrt(1.5e11 * 1.5e13) = 1.5e12, exact in double
    CHECK(x3.to_coded(1.5e11) == -1.0);
    CHECK(x3.to_coded(1.5e13) == 1.0);
    CHECK(x3.to_coded(1.5e12) == 0.0);
    // Interior points are unchanged: coded 0.5 is 10^(11.5 + lg 1.5 + 0.5), relative 1e-14 (double rounding).
    CHECK(x3.to_natural(0.5) == doctest::Approx(std::pow(10.0, 12.5) * 1.5).epsilon(1e-14));
    // Linear ends that c + x h does not hit exactly (0.1 .. 0.7: 0.4 - 0.3 = 0.10000000000000003).
    const doe::Factor lin{"Y", "", "", 0.1, 0.7, doe::Scale::linear};
    CHECK(lin.to_natural(-1.0) == 0.1);
    CHECK(lin.to_natural(1.0) == 0.7);
    CHECK(lin.to_coded(0.1) == -1.0);
    CHECK(lin.to_coded(0.7) == 1.0);
    // Round trip of an interior point, 1e-12 absolute in coded units (double rounding of log10/pow).
    CHECK(x3.to_coded(x3.to_natural(0.3)) == doctest::Approx(0.3).epsilon(1e-12));
    CHECK(lin.to_coded(lin.to_natural(-0.4)) == doctest::Approx(-0.4).epsilon(1e-12));
}

TEST_CASE("read_levels_csv errors name the file, line and factor") {
    using doctest::Contains;
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_low_high.csv")),
                         Contains("doe_levels_low_high.csv:3: low (5) must be below high (3) for X2"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_center.csv")),
                         Contains("doe_levels_center.csv:2: center (45000000000"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_center.csv")),
                         Contains("of X1 is not the midpoint of low and high (40000000000"), doe::InputError);
    // 5.05e12 is the arithmetic mean of 1e11 and 1e13; a log factor's centre is the geometric mean 1e12.
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_log_center.csv")),
                         Contains("doe_levels_log_center.csv:2: center (5050000000000"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_log_center.csv")), Contains("is not the geometric mean"),
                         doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_scale.csv")),
                         Contains("doe_levels_scale.csv:2: scale 'cubic' for X1 must be linear or log"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_log_nonpositive.csv")),
                         Contains("doe_levels_log_nonpositive.csv:2: log scale needs low > 0 for X1 (got 0)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_duplicate.csv")),
                         Contains("doe_levels_duplicate.csv:3: factor code 'X1' appears twice"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_no_code.csv")),
                         Contains("doe_levels_no_code.csv: no column 'code' (columns: factor, low, high)"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_empty_code.csv")),
                         Contains("doe_levels_empty_code.csv:2: empty factor code"), doe::InputError);
    CHECK_THROWS_WITH_AS(doe::read_levels_csv(data("doe_levels_bad_number.csv")),
                         Contains("doe_levels_bad_number.csv:2: column 'low': 'abc' is not a number"), doe::InputError);
}

TEST_CASE("design_to_csv writes run order, standard order, coded and natural columns") {
    doe::Design d = doe::full_factorial(2);
    d.run_order = {3, 0, 2, 1};
    CHECK(doe::design_to_csv(d) == "run,std_order,X1,X2\n1,4,1,1\n2,1,-1,-1\n3,3,-1,1\n4,2,1,-1\n");
    d.coding = doe::Coding{{{"X1", "", "", 0.0, 10.0}, {"X2", "", "", 1.0, 3.0}}};
    CHECK(doe::design_to_csv(d) ==
          "run,std_order,X1,X2,X1_natural,X2_natural\n1,4,1,1,10,3\n2,1,-1,-1,0,1\n3,3,-1,1,0,3\n4,2,1,-1,10,1\n");

    d.run_order = {0, 0, 1, 2};
    CHECK_THROWS_WITH_AS(doe::design_to_csv(d), doctest::Contains("run_order is not a permutation of 0..3"), doe::InputError);
    d.run_order = {0, 1};
    CHECK_THROWS_WITH_AS(doe::design_to_csv(d), doctest::Contains("run_order has 2 entries for 4 runs"), doe::InputError);
    d.run_order.clear();  // a hand-made design without run order: standard order
    CHECK(doe::design_to_csv(d).find("\n1,1,-1,-1,0,1\n") != std::string::npos);
    d.factor_names = {"X1"};
    CHECK_THROWS_WITH_AS(doe::design_to_csv(d), doctest::Contains("design_to_csv: 1 names for 2 factors"), doe::InputError);
}

TEST_CASE("write_file_atomic replaces the file and leaves no temporary behind") {
    const ScratchDir dir;
    const auto target = dir.path / "design.csv";
    doe::write_file_atomic(target.string(), "first\n");
    doe::write_file_atomic(target.string(), "second\n");
    CHECK(doe::read_file_text(target) == "second\n");
    CHECK_FALSE(std::filesystem::exists(target.string() + ".tmp"));
}

TEST_CASE("write_file_atomic failures name the path and clean up") {
    const ScratchDir dir;
    const auto missing = dir.path / "no_such_dir" / "out.csv";
    const std::string missing_message = missing.string() + ": cannot write file";
    CHECK_THROWS_WITH_AS(doe::write_file_atomic(missing.string(), "x"), doctest::Contains(missing_message.c_str()),
                         doe::InputError);
    // Renaming a file over a directory fails after the temporary was written: it must go.
    const auto occupied = dir.path / "occupied";
    std::filesystem::create_directories(occupied / "child");
    const std::string occupied_message = occupied.string() + ": cannot write file";
    CHECK_THROWS_WITH_AS(doe::write_file_atomic(occupied.string(), "x"), doctest::Contains(occupied_message.c_str()),
                         doe::InputError);
    CHECK_FALSE(std::filesystem::exists(occupied.string() + ".tmp"));
}

TEST_CASE("read_file_text: every byte as written, and a file that cannot be opened is empty") {
    const ScratchDir dir;
    const auto target = dir.path / "bytes.bin";
    // CR LF, a NUL, a byte above 127 and no final newline: nothing translated or cut
    const std::string bytes = std::string("x\r\ny") + '\0' + "\xff end";
    doe::write_file_atomic(target.string(), bytes);
    CHECK(doe::read_file_text(target) == bytes);
    CHECK(doe::read_file_text(target).size() == 10);
    doe::write_file_atomic(target.string(), "");
    CHECK(doe::read_file_text(target).empty());
    CHECK(doe::read_file_text(dir.path / "missing.json").empty());
}

TEST_CASE("split_list trims and drops empty items") {
    CHECK(doe::split_list("a,b, c,,  ") == std::vector<std::string>{"a", "b", "c"});
    CHECK(doe::split_list(" X1 ; X5 ", ';') == std::vector<std::string>{"X1", "X5"});
    CHECK(doe::split_list("").empty());
}
