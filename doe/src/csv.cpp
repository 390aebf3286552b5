// The CSV layer (doe/csv.hpp): reading tables and factor levels with located errors, writing
// designs, atomic file writes.
#include "doe/csv.hpp"

#include "detail.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace doe {

namespace {

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(" \t\r\n");
    if (first == std::string::npos) return {};
    return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

// Splits one line on commas; a cell in double quotes may hold commas, "" is a literal quote.
std::vector<std::string> split_cells(const std::string& line) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (c == '"' && quoted && i + 1 < line.size() && line[i + 1] == '"') cells.back() += c, ++i;
        else if (c == '"') quoted = !quoted;
        else if (c == ',' && !quoted) cells.emplace_back();
        else cells.back() += c;
    }
    for (auto& cell : cells) cell = trim(cell);
    return cells;
}

bool is_blank(const std::string& line) { return trim(line).empty(); }

void check_header(const CsvTable& table, int line) {
    for (std::size_t i = 0; i < table.header.size(); ++i) {
        if (table.header[i].empty())
            throw InputError(fmt::format("{}:{}: header column {} has no name", table.path, line, i + 1));
        for (std::size_t j = 0; j < i; ++j)
            if (table.header[j] == table.header[i])
                throw InputError(fmt::format("{}:{}: duplicate column '{}' in header", table.path, line, table.header[i]));
    }
}

// Strict number: the whole cell must parse and be finite (std::from_chars accepts "nan"/"inf").
std::optional<double> parse_number(const std::string& cell) {
    const char* first = cell.data();
    const char* last = cell.data() + cell.size();
    if (first != last && *first == '+') ++first;
    double value = 0.0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (first == last || ec != std::errc{} || end != last || !std::isfinite(value)) return std::nullopt;
    return value;
}

std::string optional_cell(const CsvTable& table, std::size_t row, const char* column) {
    return table.has_column(column) ? table.rows[row][table.column(column)] : std::string{};
}

Scale parse_scale(const CsvTable& table, std::size_t row, const std::string& code) {
    const std::string text = optional_cell(table, row, "scale");
    if (text.empty() || text == "linear") return Scale::linear;
    if (text == "log") return Scale::log;
    throw InputError(fmt::format("{}:{}: scale '{}' for {} must be linear or log", table.path, table.line_numbers[row],
                                 text, code));
}

// Factor::validate's checks, with the file and line in front.
void validate_levels(const CsvTable& table, std::size_t row, const Factor& f) {
    const int line = table.line_numbers[row];
    if (!(f.low < f.high))
        throw InputError(fmt::format("{}:{}: low ({}) must be below high ({}) for {}", table.path, line, f.low, f.high, f.code));
    if (f.scale == Scale::log && !(f.low > 0.0))
        throw InputError(fmt::format("{}:{}: log scale needs low > 0 for {} (got {})", table.path, line, f.code, f.low));
}

// A given centre must be the midpoint (linear) or geometric mean (log) of low and high; compared
// in the scaled space to 1e-6 of the half range, which tolerates printed rounding of the levels.
void check_center(const CsvTable& table, std::size_t row, const Factor& f) {
    if (!table.has_column("center") || table.rows[row][table.column("center")].empty()) return;
    const double given = table.number(row, table.column("center"));
    const double expected = f.center();
    const bool ok = f.scale == Scale::log ? given > 0.0 && std::abs(std::log10(given / expected)) <= 1e-6 * f.half_range()
                                          : std::abs(given - expected) <= 1e-6 * f.half_range();
    if (!ok)
        throw InputError(fmt::format("{}:{}: center ({}) of {} is not the {} of low and high ({})", table.path,
                                     table.line_numbers[row], given, f.code,
                                     f.scale == Scale::log ? "geometric mean" : "midpoint", expected));
}

std::vector<int> execution_order(const Design& design) {
    if (design.run_order.empty()) return detail::identity_order(design.n_runs());
    std::vector<bool> seen(static_cast<std::size_t>(design.n_runs()), false);
    for (int index : design.run_order) {
        if (index < 0 || index >= design.n_runs() || seen[static_cast<std::size_t>(index)])
            throw InputError(fmt::format("design_to_csv: run_order is not a permutation of 0..{}", design.n_runs() - 1));
        seen[static_cast<std::size_t>(index)] = true;
    }
    if (static_cast<int>(design.run_order.size()) != design.n_runs())
        throw InputError(fmt::format("design_to_csv: run_order has {} entries for {} runs", design.run_order.size(), design.n_runs()));
    return design.run_order;
}

}  // namespace

bool CsvTable::has_column(const std::string& name) const {
    return std::find(header.begin(), header.end(), name) != header.end();
}

std::size_t CsvTable::column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end())
        throw InputError(fmt::format("{}: no column '{}' (columns: {})", path, name, fmt::join(header, ", ")));
    return static_cast<std::size_t>(it - header.begin());
}

double CsvTable::number(std::size_t row, std::size_t col) const {
    if (row >= rows.size() || col >= header.size())
        throw InputError(fmt::format("{}: cell ({}, {}) is outside the table ({} rows, {} columns)", path, row, col,
                                     rows.size(), header.size()));
    const std::string& cell = rows[row][col];
    if (const auto value = parse_number(cell)) return *value;
    throw InputError(fmt::format("{}:{}: column '{}': '{}' is not a number", path, line_numbers[row], header[col], cell));
}

Eigen::VectorXd CsvTable::numeric_column(const std::string& name) const {
    const std::size_t col = column(name);
    Eigen::VectorXd out(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) out[static_cast<Eigen::Index>(r)] = number(r, col);
    return out;
}

Eigen::MatrixXd CsvTable::numeric_columns(const std::vector<std::string>& names) const {
    for (const auto& name : names) column(name);  // a missing column is reported before any bad cell
    Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
    for (std::size_t j = 0; j < names.size(); ++j) out.col(static_cast<Eigen::Index>(j)) = numeric_column(names[j]);
    return out;
}

CsvTable read_csv(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw InputError(fmt::format("{}: is a directory, not a CSV file", path));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(fmt::format("{}: cannot open file", path));
    CsvTable table;
    table.path = path;
    std::string line;
    int line_number = 0;
    int header_line = 0;
    while (std::getline(in, line)) {
        ++line_number;
        if (line_number == 1 && line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // UTF-8 byte-order mark
        if (is_blank(line)) continue;
        std::vector<std::string> cells = split_cells(line);
        if (header_line == 0) {
            table.header = std::move(cells);
            header_line = line_number;
            check_header(table, header_line);
            continue;
        }
        if (cells.size() != table.header.size())
            throw InputError(fmt::format("{}:{}: {} cells, header has {}", path, line_number, cells.size(), table.header.size()));
        table.rows.push_back(std::move(cells));
        table.line_numbers.push_back(line_number);
    }
    if (in.bad()) throw InputError(fmt::format("{}: read error", path));
    if (header_line == 0) throw InputError(fmt::format("{}: empty file (no header row)", path));
    if (table.rows.empty()) throw InputError(fmt::format("{}: no data rows below the header", path));
    return table;
}

Coding read_levels_csv(const std::string& path) {
    const CsvTable table = read_csv(path);
    const std::size_t code_col = table.column("code");
    const std::size_t low_col = table.column("low");
    const std::size_t high_col = table.column("high");
    Coding coding;
    for (std::size_t r = 0; r < table.n_rows(); ++r) {
        Factor f;
        f.code = table.rows[r][code_col];
        if (f.code.empty()) throw InputError(fmt::format("{}:{}: empty factor code", path, table.line_numbers[r]));
        for (const auto& earlier : coding.factors)
            if (earlier.code == f.code)
                throw InputError(fmt::format("{}:{}: factor code '{}' appears twice", path, table.line_numbers[r], f.code));
        f.name = optional_cell(table, r, "name");
        f.unit = optional_cell(table, r, "unit");
        f.low = table.number(r, low_col);
        f.high = table.number(r, high_col);
        f.scale = parse_scale(table, r, f.code);
        validate_levels(table, r, f);
        check_center(table, r, f);
        coding.factors.push_back(std::move(f));
    }
    return coding;
}

std::string design_to_csv(const Design& design) {
    const std::vector<int> order = execution_order(design);
    if (static_cast<int>(design.factor_names.size()) != design.n_factors())
        throw InputError(fmt::format("design_to_csv: {} names for {} factors", design.factor_names.size(), design.n_factors()));
    const bool with_natural = design.coding.has_value();
    const Eigen::MatrixXd natural = with_natural ? design.natural() : Eigen::MatrixXd();

    std::string out = "run,std_order";
    for (const auto& name : design.factor_names) out.append(",").append(name);
    if (with_natural)
        for (const auto& f : design.coding->factors) out.append(",").append(f.code).append("_natural");
    out.append("\n");
    for (std::size_t i = 0; i < order.size(); ++i) {
        const int r = order[i];
        out.append(fmt::format("{},{}", i + 1, r + 1));
        for (int j = 0; j < design.n_factors(); ++j) out.append(",").append(detail::format_number(design.coded(r, j)));
        if (with_natural)
            for (int j = 0; j < design.n_factors(); ++j) out.append(",").append(detail::format_number(natural(r, j)));
        out.append("\n");
    }
    return out;
}

void write_file_atomic(const std::string& path, const std::string& content) {
    const std::string tmp = path + ".tmp";
    {
        errno = 0;
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out)  // the reason too: a missing folder, a file where a folder should be, permissions
            throw InputError(fmt::format("{}: cannot write file (cannot create {}{})", path, tmp, errno ? std::string(": ") + std::strerror(errno) : ""));
        out << content;
        out.flush();
        if (!out) {
            std::error_code ignored;
            std::filesystem::remove(tmp, ignored);
            throw InputError(fmt::format("{}: cannot write file (write to {} failed)", path, tmp));
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw InputError(fmt::format("{}: cannot write file ({})", path, ec.message()));
    }
}

std::string read_file_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    if (in) text << in.rdbuf();
    return text.str();
}

std::vector<std::string> split_list(const std::string& text, char sep) {
    std::vector<std::string> items;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, sep))
        if (std::string t = trim(item); !t.empty()) items.push_back(std::move(t));
    return items;
}

}  // namespace doe
