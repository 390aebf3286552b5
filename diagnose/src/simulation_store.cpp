// A Simulator's runs kept on disk: see diagnose/simulation_store.hpp.
#include "diagnose/simulation_store.hpp"

#include "calibrate/store.hpp"  // fnv1a64

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace diagnose {
namespace fs = std::filesystem;

namespace {

constexpr const char* kTitle = "# demcal diagnose: one simulation, kept so that a rerun resumes (diagnose/simulation_store.hpp)";

// The run's arguments as the file's header repeats them; 17 digits tell any two doubles apart.
std::string run_text(double speed, double a, double b, const Physics& physics) {
    std::string s = fmt::format("speed_mm_min={:.17g} a={:.17g} b={:.17g}", speed, a, b);
    for (const auto& [name, value] : physics) s += fmt::format(" {}={:.17g}", name, value);
    return s;
}

std::vector<std::string> split(const std::string& line, char sep) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, sep)) out.push_back(cell);
    return out;
}

std::string end_line(const std::string& body) { return fmt::format("# end {:016x}\n", calibrate::fnv1a64(body)); }

std::optional<dem::Curve> read_run(const fs::path& file, const std::string& model_line, const std::string& run_line) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    std::string title, model, run;
    if (!std::getline(in, title) || !std::getline(in, model) || !std::getline(in, run)) return std::nullopt;
    if (title != kTitle || model != model_line || run != run_line) return std::nullopt;
    std::stringstream rest;
    rest << in.rdbuf();
    // the body, then "# end <its hash>": a file cut anywhere (a full disk, a copy stopped half-way)
    // fails here even where the cut falls between two digits of a number
    std::string body = rest.str();
    const std::size_t end = body.rfind("# end ");
    if (end == std::string::npos || body.substr(end) != end_line(body.substr(0, end))) return std::nullopt;
    body.resize(end);
    return curve_from_exact_csv(body);
}

// To a name of its own (process and thread), flushed, renamed over the file: a kill at any moment
// leaves the whole run or none, and two writers of one run never share a temporary file.
void write_run(const fs::path& file, const std::string& text) {
    // made with the first run, so that a diagnosis refused before it simulates writes nothing
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec || !fs::is_directory(file.parent_path()))
        throw RecordingError(fmt::format("{}: cannot create the directory for the simulations kept for a rerun ({})", file.parent_path().string(),
                                         ec ? ec.message() : "not a directory"));
    const fs::path tmp = fs::path(file.string() + fmt::format(".tmp{}.{}", static_cast<long>(::getpid()), std::hash<std::thread::id>{}(std::this_thread::get_id())));
    {
        std::ofstream o(tmp, std::ios::binary);
        o << text;
        o.flush();
        if (!o) throw RecordingError(fmt::format("{}: cannot write the simulation kept for a rerun", tmp.string()));
    }
    fs::rename(tmp, file, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw RecordingError(fmt::format("{}: cannot write the simulation kept for a rerun ({})", file.string(), ec.message()));
    }
}

// The temporary files of runs that a kill cut off while they were being written. A run's file is
// written in milliseconds, so one older than a minute belongs to no live writer, on this machine or
// another sharing the directory; a younger one may be a writer's at work and is left.
int remove_stale_temporaries(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return 0;
    const auto cutoff = fs::file_time_type::clock::now() - std::chrono::minutes(1);
    int removed = 0;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.find(".csv.tmp") == std::string::npos || !e.is_regular_file(ec)) continue;
        const auto written = fs::last_write_time(e.path(), ec);
        if (!ec && written < cutoff && fs::remove(e.path(), ec)) ++removed;
    }
    return removed;
}

}  // namespace

std::string curve_exact_csv(const dem::Curve& c) {
    std::string s = "time_s,displacement_mm,force_N";
    for (const auto& name : c.extra_names) s += "," + name;
    s += "\n";
    for (std::size_t k = 0; k < c.size(); ++k) {
        s += fmt::format("{:.17g},{:.17g},{:.17g}", c.time_s[k], c.displacement_mm[k], c.force_N[k]);
        for (const auto& column : c.extra) s += fmt::format(",{:.17g}", k < column.size() ? column[k] : 0.0);
        s += "\n";
    }
    return s;
}

std::optional<dem::Curve> curve_from_exact_csv(const std::string& text) {
    std::istringstream in(text);
    std::string line;
    if (!std::getline(in, line)) return std::nullopt;
    const std::vector<std::string> header = split(line, ',');
    if (header.size() < 3 || header[0] != "time_s" || header[1] != "displacement_mm" || header[2] != "force_N") return std::nullopt;
    dem::Curve c;
    c.extra_names.assign(header.begin() + 3, header.end());
    c.extra.resize(c.extra_names.size());
    while (std::getline(in, line)) {
        const std::vector<std::string> cells = split(line, ',');
        if (cells.size() != header.size()) return std::nullopt;  // a ragged or cut row: not a whole run
        std::vector<double> v(cells.size());
        for (std::size_t i = 0; i < cells.size(); ++i) {
            char* end = nullptr;
            v[i] = std::strtod(cells[i].c_str(), &end);
            if (cells[i].empty() || *end != '\0') return std::nullopt;
        }
        c.time_s.push_back(v[0]);
        c.displacement_mm.push_back(v[1]);
        c.force_N.push_back(v[2]);
        for (std::size_t k = 3; k < v.size(); ++k) c.extra[k - 3].push_back(v[k]);
    }
    return c;
}

Simulator stored(Simulator s, const fs::path& dir, const std::string& identity, std::shared_ptr<StoreCounts> counts) {
    if (!counts) counts = std::make_shared<StoreCounts>();
    counts->stale_removed += remove_stale_temporaries(dir);
    const std::string model_line = fmt::format("# model {:016x}", calibrate::fnv1a64(identity));
    s.run = [run = std::move(s.run), dir, identity, model_line, counts](double speed, double a, double b, const Physics& physics) {
        const std::string args = run_text(speed, a, b, physics);
        const std::string run_line = "# run " + args;
        const fs::path file = dir / fmt::format("{:016x}.csv", calibrate::fnv1a64(identity + "\n" + args));
        if (fs::exists(file)) {
            if (auto c = read_run(file, model_line, run_line)) {
                ++counts->read;
                return *c;
            }
            ++counts->unreadable;  // simulated again below, and the file replaced
        }
        dem::Curve c = run(speed, a, b, physics);
        const std::string body = curve_exact_csv(c);
        write_run(file, std::string(kTitle) + "\n" + model_line + "\n" + run_line + "\n" + body + end_line(body));
        ++counts->simulated;
        return c;
    };
    return s;
}

}  // namespace diagnose
