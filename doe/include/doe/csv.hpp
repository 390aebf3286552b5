// doe/csv.hpp — the small CSV layer the command line and the pipeline share: reading tables with
// errors that name the file, line and column; reading factor levels; writing designs; and writing
// any file atomically (write `path.tmp`, then rename), so a failed run leaves no partial output.
//
// Example:
//   auto table = doe::read_csv("table11_box_behnken.csv");
//   Eigen::VectorXd y = table.numeric_column("Fm_N");
//   doe::Coding levels = doe::read_levels_csv("table10_bbd_factor_levels.csv");
#pragma once

#include "doe/design.hpp"

#include <string>
#include <vector>

namespace doe {

struct CsvTable {
    std::string path;                               ///< for messages
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;     ///< cells, trimmed
    std::vector<int> line_numbers;                  ///< 1-based file line of each row

    std::size_t n_rows() const { return rows.size(); }
    bool has_column(const std::string& name) const;
    /// Index of a column; throws InputError "PATH: no column 'NAME' (columns: a, b, c)".
    std::size_t column(const std::string& name) const;
    /// A numeric cell; throws InputError "PATH:LINE: column 'NAME': 'abc' is not a number" (NaN and
    /// infinity are rejected the same way, as are empty cells).
    double number(std::size_t row, std::size_t col) const;
    Eigen::VectorXd numeric_column(const std::string& name) const;
    Eigen::MatrixXd numeric_columns(const std::vector<std::string>& names) const;
};

/// Reads a comma-separated file with a header row. Blank lines are skipped. Throws InputError for
/// a missing or unreadable file, an empty file (no header), a header with duplicate or empty names,
/// no data rows, and ragged rows ("PATH:LINE: 4 cells, header has 5").
CsvTable read_csv(const std::string& path);

/// Reads factor levels: columns `code`, `low`, `high`; optional `name`, `unit`, `scale`
/// ("linear" | "log"), `center` (checked against the midpoint / geometric mean). Errors name the
/// file and line (e.g. "levels.csv:3: low (5) must be below high (3) for X2").
Coding read_levels_csv(const std::string& path);

/// CSV text of a design: `run` (execution order, 1-based), `std_order` (1-based), the coded column
/// of each factor named after it, then, when the design has a coding, `<code>_natural` columns.
/// Rows in run order.
std::string design_to_csv(const Design& design);

/// Writes `content` to `path` atomically: to `path.tmp` in the same directory, flushed, then
/// renamed over `path`. Throws InputError naming the path when it cannot be written.
void write_file_atomic(const std::string& path, const std::string& content);

/// The whole of a file, byte for byte (no newline translation); "" where it cannot be opened, for
/// callers to whom a missing file is an empty one (a JSON that then fails to parse, an error log
/// gnuplot did not write). read_csv is the reader that names a missing file.
///
///     write_file_atomic("a.txt", "x\r\ny");  read_file_text("a.txt") == "x\r\ny"  // true
std::string read_file_text(const std::string& path);

/// Splits "a,b, c" into trimmed, non-empty items.
std::vector<std::string> split_list(const std::string& text, char sep = ',');

}  // namespace doe
