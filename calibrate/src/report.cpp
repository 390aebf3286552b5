// The HTML report. Figures are drawn by gnuplot (pngcairo) from data files written to a temporary
// directory, then embedded as data URIs so the page is one file that reads offline.
#include "calibrate/report.hpp"

#include "calibrate/config.hpp"

#include "calibrate/store.hpp"
#include "doe/csv.hpp"
#include "surrogate/json.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace calibrate {
namespace {

namespace fs = std::filesystem;
using doe::InputError;
using nlohmann::json;

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else o += c;
    }
    return o;
}

std::string num(const json& v, int digits = 4) {
    if (!v.is_number()) return "";
    const double d = v.get<double>();
    if (std::abs(d) < 1e-4 && d != 0) return fmt::format("{:.{}e}", d, digits - 1);
    return fmt::format("{:.{}g}", d, digits);
}
std::string p_value(const json& v) {
    if (!v.is_number()) return "";
    return v.get<double>() < 1e-4 ? "&lt; 0.0001" : fmt::format("{:.4f}", v.get<double>());
}

/// Runs gnuplot on a script in a scratch directory and returns the PNG as a data URI.
class Plotter {
public:
    Plotter() {
        dir_ = fs::temp_directory_path() / fmt::format("demcal_report_{}_{}", ::getpid(), counter()++);
        fs::create_directories(dir_);
        if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
            throw InputError("report: gnuplot is not installed (Debian: apt-get install gnuplot-nox)");
    }
    ~Plotter() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    fs::path data(const std::string& name, const std::string& content) const {
        std::ofstream(dir_ / name) << content;
        return dir_ / name;
    }
    std::string plot(const std::string& name, const std::string& body, int width = 720, int height = 480) {
        const fs::path png = dir_ / (name + ".png");
        const std::string script = fmt::format(
            "set terminal pngcairo size {},{} font 'Sans,10'\nset output '{}'\nset grid\nset termoption noenhanced\nset key outside right top\n{}\n", width,
            height, png.string(), body);
        std::ofstream(dir_ / (name + ".gp")) << script;
        const std::string cmd = fmt::format("cd '{}' && gnuplot '{}.gp' 2>'{}.err'", dir_.string(), name, name);
        if (std::system(cmd.c_str()) != 0 || !fs::exists(png))
            throw InputError(fmt::format("report: gnuplot failed on figure '{}': {}", name, doe::read_file_text(dir_ / (name + ".err"))));
        ++figures;
        return "data:image/png;base64," + base64(doe::read_file_text(png));
    }
    int figures = 0;

private:
    static int& counter() {
        static int c = 0;
        return c;
    }
    fs::path dir_;
};

std::string figure(const std::string& uri, const std::string& caption) {
    return fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n", uri, esc(caption), esc(caption));
}

std::string table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
    std::string s = "<table><tr>";
    for (const auto& h : header) s += "<th>" + h + "</th>";
    s += "</tr>\n";
    for (const auto& r : rows) {
        s += "<tr>";
        for (const auto& c : r) s += "<td>" + c + "</td>";
        s += "</tr>\n";
    }
    return s + "</table>\n";
}

/// A stage's design with its responses: one row per evaluation.
std::string runs_table(const json& runs, const std::vector<std::string>& factors, const std::string& response) {
    std::vector<std::string> header{"run", "rep."};
    for (const auto& f : factors) header.push_back(esc(f) + " (coded)");
    for (const auto& f : factors) header.push_back(esc(f));
    header.push_back(esc(response));
    std::vector<std::vector<std::string>> rows;
    for (const auto& r : runs) {
        std::vector<std::string> row{std::to_string(r["point"].get<int>()), std::to_string(r["replicate"].get<int>())};
        for (const auto& f : factors) row.push_back(r["coded"].contains(f) ? num(r["coded"][f]) : (r.value("center", false) ? "0" : ""));
        for (const auto& f : factors) row.push_back(r.contains("natural") && r["natural"].contains(f) ? num(r["natural"][f]) : "centre");
        row.push_back(r["ok"].get<bool>() ? num(r["responses"][response]) : "<b>failed</b>: " + esc(r["error"].get<std::string>()));
        rows.push_back(row);
    }
    return table(header, rows);
}

std::string screening_section(const json& st, const std::string& response, Plotter& plot) {
    std::string s = "<h2>1. Screening (Plackett–Burman)</h2>\n";
    const auto factors = st["factors"].get<std::vector<std::string>>();
    s += runs_table(st["runs"], factors, response);
    std::vector<std::vector<std::string>> rows;
    std::string data;
    std::vector<std::pair<double, std::string>> sorted;
    for (const auto& e : st["effects"]) {
        rows.push_back({esc(e["factor"].get<std::string>()), num(e["effect"]), num(e["sum_of_squares"]), num(e["percent_contribution"], 3),
                        num(e["F"]), p_value(e["p"]), std::to_string(e["rank"].get<int>()), e["significant"].get<bool>() ? "yes" : ""});
        sorted.emplace_back(std::abs(e["effect"].get<double>()), e["factor"].get<std::string>());
    }
    s += "<h3>Effects</h3>\n" + table({"factor", "effect", "sum of squares", "% contribution", "F", "p", "rank", "significant"}, rows);
    std::sort(sorted.rbegin(), sorted.rend());
    for (std::size_t i = 0; i < sorted.size(); ++i) data += fmt::format("{} \"{}\" {}\n", i, sorted[i].second, sorted[i].first);
    plot.data("pareto.dat", data);
    std::string me = st["lenth_me"].is_number() ? fmt::format("set arrow from graph 0, first {0} to graph 1, first {0} nohead dt 2 lc rgb 'red'\nset label 'Lenth ME' at graph 0.8, first {0} offset 0,0.7\n", st["lenth_me"].get<double>()) : "";
    s += figure(plot.plot("pareto", "set title 'Pareto chart of |effects|'\nset style fill solid 0.7\nset boxwidth 0.6\nset ylabel '|effect| (" + response +
                                        ")'\nset yrange [0:*]\nunset key\n" + me + "plot 'pareto.dat' using 1:3:xtic(2) with boxes lc rgb '#3060a0'"),
                "Pareto chart of the screening effects (|effect| = 2 × coefficient); dashed: Lenth's margin of error");
    s += "<p>Kept: <b>" + esc(fmt::format("{}", fmt::join(st["kept"].get<std::vector<std::string>>(), ", "))) + "</b> (" + esc(st["rule"].get<std::string>()) + ")</p>\n";
    for (const auto& d : st["dropped"])
        s += fmt::format("<p>Dropped {}: held at {} {} ({})</p>\n", esc(d["factor"].get<std::string>()), num(d["held_at"], 6), esc(d["unit"].get<std::string>()), esc(d["key"].get<std::string>()));
    return s;
}

/// " N" after a figure of the response: its unit as the target labels it, else as its name ends.
std::string unit_suffix(const std::string& unit, const std::string& response) {
    const std::string u = unit.empty() ? unit_of_name(response) : unit;
    return u.empty() ? "" : " " + esc(u);
}

std::string steepest_section(const json& st, const std::string& response, const std::string& unit, double target, Plotter& plot) {
    std::string s = "<h2>2. Steepest " + esc(st["direction"].get<std::string>()) + "</h2>\n";
    const auto factors = st["factors"].get<std::vector<std::string>>();
    s += runs_table(st["runs"], factors, response);
    std::string data;
    for (std::size_t i = 0; i < st["step_means"].size(); ++i)
        if (st["step_means"][i].is_number()) data += fmt::format("{} {}\n", i, st["step_means"][i].get<double>());
    plot.data("path.dat", data);
    s += figure(plot.plot("steepest", fmt::format("set title 'Steepest path'\nset xlabel 'step (0 = screening centre)'\nset ylabel '{}'\n"
                                                  "plot 'path.dat' with linespoints pt 7 title 'mean response', {} dt 2 lc rgb 'red' title 'target'",
                                                  response, target)),
                "Response along the steepest path, with the target");
    if (st.contains("bracket"))
        s += fmt::format("<p>Steps {} and {} bracket the target ({} .. {}{}).</p>\n", st["bracket"]["lower_step"].get<int>(),
                         st["bracket"]["upper_step"].get<int>(), num(st["bracket"]["lower_response"]), num(st["bracket"]["upper_response"]),
                         unit_suffix(unit, response));
    return s;
}

std::string anova_table(const json& fj) {
    std::vector<std::vector<std::string>> rows;
    // Design-Expert's tag beside the Model's, each term's and the Lack of Fit's p-value.
    const auto tag = [](const json& p) { return p.is_number() ? surrogate::significance_tag(p.get<double>()) : std::string(); };
    auto line = [&](const std::string& name, const json& r, bool tagged) {
        if (r.is_null()) return;
        rows.push_back({name, num(r["sum_of_squares"]), std::to_string(r["df"].get<int>()), num(r["mean_square"]), num(r["F"]), p_value(r["p"]),
                        tagged ? tag(r["p"]) : ""});
    };
    line("Model", fj["anova"]["model"], true);
    for (const auto& t : fj["terms"])
        if (t["term"] != "Intercept") {
            const int df = t["df"].get<int>();
            rows.push_back({esc(t["term"].get<std::string>()), num(t["sum_of_squares"]), std::to_string(df),
                            num(json(t["sum_of_squares"].get<double>() / df)), num(t["F"]), p_value(t["p"]), tag(t["p"])});
        }
    line("Residual", fj["anova"]["residual"], false);
    line("Lack of Fit", fj["anova"]["lack_of_fit"], true);
    line("Pure Error", fj["anova"]["pure_error"], false);
    line("Cor Total", fj["anova"]["total"], false);
    std::string s = table({"Source", "Sum of Squares", "df", "Mean Square", "F-value", "p-value", ""}, rows);
    const auto& f = fj["fit"];
    s += table({"Std. Dev.", "Mean", "C.V. %", "R²", "Adjusted R²", "Predicted R²", "Adeq Precision"},
               {{num(f["std_dev"]), num(f["mean"]), num(f["cv_percent"]), num(f["r2"]), num(f["adj_r2"]), num(f["pred_r2"]), num(f["adeq_precision"])}});
    s += "<p>Coded: <code>" + esc(fj["equation_coded"].get<std::string>()) + "</code></p>\n";
    s += "<p>Natural: <code>" + esc(fj["equation_natural"].get<std::string>()) + "</code></p>\n";
    return s;
}

std::string surface_section(const json& st, const json& solve, const std::string& response, double target, Plotter& plot) {
    std::string s = "<h2>3. Response surface (" + esc(st["design"].get<std::string>()) + ")</h2>\n";
    const auto factors = st["factors"].get<std::vector<std::string>>();
    std::vector<std::vector<std::string>> coding;
    for (const auto& c : st["coding"])
        coding.push_back({esc(c["factor"].get<std::string>()), num(c["low"], 6), num(c["high"], 6), esc(c["unit"].get<std::string>()), c["scale"].get<std::string>()});
    s += table({"factor", "low (−1)", "high (+1)", "unit", "scale"}, coding);
    s += runs_table(st["runs"], factors, response);
    const json& fj = st["fits"][response];
    s += "<h3>ANOVA for the quadratic model (" + esc(response) + ")</h3>\n" + anova_table(fj);
    const surrogate::Fit fit = surrogate::fit_from_json(fj, "summary.json");
    std::string pa;
    int i = 0;
    for (const auto& r : st["runs"]) {
        if (!r["ok"].get<bool>()) continue;
        Eigen::VectorXd x(static_cast<Eigen::Index>(factors.size()));
        for (std::size_t j = 0; j < factors.size(); ++j) x[static_cast<Eigen::Index>(j)] = r["coded"][factors[j]].get<double>();
        const double y = r["responses"][response].get<double>(), yhat = fit.predict(x);
        pa += fmt::format("{} {} {} {}\n", ++i, y, yhat, y - yhat);
    }
    plot.data("pa.dat", pa);
    s += figure(plot.plot("predicted_actual", "set title 'Predicted vs actual'\nset xlabel 'actual'\nset ylabel 'predicted'\nset size square\n"
                                              "plot 'pa.dat' using 2:3 with points pt 7 title 'runs', x dt 2 lc rgb 'gray' title 'y = x'", 520, 480),
                "Predicted vs actual " + response);
    s += figure(plot.plot("residuals", "set title 'Residuals vs predicted'\nset xlabel 'predicted'\nset ylabel 'residual'\n"
                                       "plot 'pa.dat' using 3:4 with points pt 7 title 'runs', 0 lc rgb 'gray' notitle"),
                "Residuals vs predicted " + response);
    // Contours for each pair through the chosen solution (the other factors at its values).
    if (solve.is_object() && !solve["solutions"].empty()) {
        Eigen::VectorXd sol(static_cast<Eigen::Index>(factors.size()));
        for (std::size_t j = 0; j < factors.size(); ++j) sol[static_cast<Eigen::Index>(j)] = solve["solutions"][0]["coded"][factors[j]].get<double>();
        for (std::size_t a = 0; a < factors.size(); ++a)
            for (std::size_t b = a + 1; b < factors.size(); ++b) {
                std::string grid;
                for (int u = 0; u <= 40; ++u) {
                    for (int v = 0; v <= 40; ++v) {
                        Eigen::VectorXd x = sol;
                        x[static_cast<Eigen::Index>(a)] = -1 + u / 20.0;
                        x[static_cast<Eigen::Index>(b)] = -1 + v / 20.0;
                        grid += fmt::format("{} {} {}\n", x[static_cast<Eigen::Index>(a)], x[static_cast<Eigen::Index>(b)], fit.predict(x));
                    }
                    grid += "\n";
                }
                const std::string name = fmt::format("contour_{}_{}", a, b);
                plot.data(name + ".dat", grid);
                plot.data(name + "_pt.dat", fmt::format("{} {} 0\n", sol[static_cast<Eigen::Index>(a)], sol[static_cast<Eigen::Index>(b)]));
                s += figure(plot.plot(name, fmt::format(
                    "set title '{} through the solution'\nset xlabel '{} (coded)'\nset ylabel '{} (coded)'\nset view map\nset size square\n"
                    "set contour base\nset cntrparam levels 10\nset cntrparam levels incremental 0,{},1000\nunset surface\nset table '{}_c.dat'\n"
                    "splot '{}.dat' using 1:2:3 with lines notitle\nunset table\nset contour base\nset cntrparam levels discrete {}\nset table '{}_t.dat'\n"
                    "splot '{}.dat' using 1:2:3 with lines notitle\nunset table\nset xrange [-1:1]\nset yrange [-1:1]\n"
                    "plot '{}.dat' using 1:2:3 with image notitle, '{}_c.dat' with lines lc rgb 'black' notitle, "
                    "'{}_t.dat' with lines lw 3 lc rgb 'red' title 'target', '{}_pt.dat' using 1:2 with points pt 7 ps 2 lc rgb 'white' title 'solution'",
                    response, factors[a], factors[b], std::max(1e-12, std::abs(target) / 10), name, name, target, name, name, name, name, name, name), 600, 520),
                    fmt::format("Contours of {} over {} × {}; red: the target {}; dot: the chosen solution", response, factors[a], factors[b], target));
            }
    }
    return s;
}

std::string solve_section(const json& solve, const json& ident) {
    std::string s = "<h2>4. Solve</h2>\n<p>" + esc(solve["message"].get<std::string>()) + "</p>\n";
    std::vector<std::string> header{"rank"};
    std::vector<std::string> factors;
    if (!solve["solutions"].empty())
        for (const auto& [k, v] : solve["solutions"][0]["coded"].items()) factors.push_back(k);
    for (const auto& f : factors) header.push_back(esc(f));
    header.insert(header.end(), {"predicted", "95% PI", "distance from centre"});
    for (const auto& [name, v] : solve["predicted_responses"].items()) header.push_back("pred. " + esc(name));
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 0; i < solve["solutions"].size(); ++i) {
        const auto& so = solve["solutions"][i];
        std::vector<std::string> row{std::to_string(so["rank"].get<int>())};
        for (const auto& f : factors) row.push_back(so["natural"].is_null() ? num(so["coded"][f]) : num(so["natural"][f], 5));
        row.push_back(num(so["predicted"]));
        row.push_back(num(so["prediction_interval"][0]) + " .. " + num(so["prediction_interval"][1]));
        row.push_back(num(so["distance_from_center"], 3));
        for (const auto& [name, v] : solve["predicted_responses"].items()) row.push_back(num(v[i]));
        rows.push_back(row);
    }
    s += table(header, rows);
    if (solve.contains("chosen")) s += "<p>Chosen: rank 1, " + esc(solve["chosen"]["why"].get<std::string>()) + ".</p>\n";
    if (ident.contains("advice")) s += "<p><b>Identifiability.</b> " + esc(ident["message"].get<std::string>()) + ". " + esc(ident["advice"].get<std::string>()) + ".</p>\n";
    return s;
}

std::string verification_section(const json& v, const fs::path& run_dir, Plotter& plot) {
    std::string s = "<h2>5. Verification</h2>\n";
    std::vector<std::vector<std::string>> rows;
    std::string plots;
    int n = 0;
    for (const auto& r : v["runs"]) {
        rows.push_back({std::to_string(r["replicate"].get<int>()), std::to_string(r["seed"].get<std::uint64_t>()),
                        r["ok"].get<bool>() ? num(r["responses"][v["response"].get<std::string>()]) : "<b>failed</b>: " + esc(r["error"].get<std::string>())});
        const fs::path curve = run_dir / "evaluations" / r["key"].get<std::string>() / "curve.csv";
        if (!r["ok"].get<bool>() || !fs::exists(curve)) continue;
        const auto t = doe::read_csv(curve.string());
        std::string d;
        const auto x = t.numeric_column("displacement_mm"), y = t.numeric_column("force_N");
        for (Eigen::Index i = 0; i < x.size(); ++i) d += fmt::format("{} {}\n", x[i], y[i]);
        plot.data(fmt::format("curve{}.dat", ++n), d);
        plots += fmt::format("{}'curve{}.dat' with lines lw 2 title 'replicate {}'", plots.empty() ? "" : ", ", n, r["replicate"].get<int>());
    }
    s += table({"replicate", "packing seed", v["response"].get<std::string>()}, rows);
    if (v.contains("mean")) {
        // Each replicate's error against the target, signed ((value - target) / target), to 2 decimals.
        std::vector<std::string> errors;
        for (const auto& e : v["errors_percent"]) errors.push_back(fmt::format("{:+.2f}", e.get<double>()));
        const std::string u = unit_suffix(v.value("unit", ""), v["response"].get<std::string>());
        s += fmt::format("<p>Target {}{}; errors {} %; mean {}{} (error {:+.2f} %), CV {:.2f} %, 95 % CI of the mean [{}, {}]{}: <b>{}</b> ({}).</p>\n",
                         num(v["target"]), u, fmt::join(errors, ", "), num(v["mean"]), u,
                         v["mean_error_percent"].get<double>(), v["cv_percent"].get<double>(), num(v["ci95"][0]), num(v["ci95"][1]), u,
                         v["accepted"].get<bool>() ? "accepted" : "not accepted", esc(v["acceptance"].get<std::string>()));
    }
    if (!plots.empty())
        s += figure(plot.plot("verification", fmt::format("set title 'Verification runs'\nset xlabel 'displacement (mm)'\nset ylabel 'force (N)'\n"
                                                          "plot {}, {} dt 2 lw 2 lc rgb 'red' title 'measured peak'", plots, v["target"].get<double>())),
                    "Force–displacement curves of the verification runs against the measured peak");
    return s;
}

std::string refinement_section(const json& r, const std::string& response, const std::string& unit) {
    std::string s = "<h2>5a. Refinement on the simulation</h2>\n<p>The first verification missed the acceptance band: "
                    "Newton/secant steps along the response surface's gradient, each verified with independent packings.</p>\n";
    std::vector<std::vector<std::string>> rows;
    for (const auto& it : r["iterations"]) {
        std::string params;
        for (const auto& [name, v] : it["parameters"].items()) params += (params.empty() ? "" : ", ") + esc(name) + " = " + num(v, 5);
        rows.push_back({std::to_string(it["iteration"].get<int>()), num(it["step_coded"], 4), esc(it["slope_source"].get<std::string>()), params,
                        it["mean"].is_number() ? num(it["mean"]) : "n/a",
                        it["mean_error_percent"].is_number() ? fmt::format("{:+.2f}", it["mean_error_percent"].get<double>()) : "n/a",
                        it["ci95"].is_array() ? "[" + num(it["ci95"][0]) + ", " + num(it["ci95"][1]) + "]" : "n/a",
                        it["accepted"].get<bool>() ? "yes" : "no"});
    }
    // The mean and its interval in the response's unit, labelled in the header ("mean (N)").
    const std::string u = unit_suffix(unit, response);
    const std::string in_unit = u.empty() ? "" : " (" + u.substr(1) + ")";
    s += table({"iteration", "step (coded)", "slope", "parameters", "mean of " + esc(response) + in_unit, "error %", "95 % CI" + in_unit, "accepted"},
               rows);
    s += "<p><b>" + esc(r["outcome"].get<std::string>()) + "</b>; reported parameters: iteration " + std::to_string(r["best_iteration"].get<int>()) + ".</p>\n";
    return s;
}

}  // namespace

std::string base64(const std::string& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) | static_cast<unsigned char>(bytes[i + 2]);
        out += {table[v >> 18], table[(v >> 12) & 63], table[(v >> 6) & 63], table[v & 63]};
    }
    if (i + 1 == bytes.size()) {
        const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
        out += {table[v >> 18], table[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == bytes.size()) {
        const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
        out += {table[v >> 18], table[(v >> 12) & 63], table[(v >> 6) & 63], '='};
    }
    return out;
}

std::string ReportSummary::report() const { return fmt::format("report written to {} ({} figures)\n", html.string(), figures); }

ReportSummary write_report(const fs::path& run_dir) {
    const fs::path summary_path = run_dir / "summary.json";
    if (!fs::is_regular_file(summary_path)) throw InputError(fmt::format("{}: no summary.json; is this a `calibrate run` directory?", run_dir.string()));
    const json j = json::parse(doe::read_file_text(summary_path), nullptr, false);
    if (j.is_discarded()) throw InputError(fmt::format("{}: not valid JSON", summary_path.string()));
    Plotter plot;
    const std::string response = j["targets"][0]["response"].get<std::string>();
    const double target = j["targets"][0]["value"].get<double>();
    std::string body = "<h1>Calibration report: " + esc(j.value("name", "")) + "</h1>\n";
    body += "<p>Status: <b>" + esc(j.value("status", "")) + "</b>" + (j.contains("error") ? ": " + esc(j["error"].get<std::string>()) : "") + "</p>\n";
    std::vector<std::vector<std::string>> targets;
    for (const auto& t : j["targets"])
        targets.push_back({esc(t["response"].get<std::string>()), num(t["value"], 6), esc(t["unit"].get<std::string>()), esc(t["source"].get<std::string>())});
    body += "<h2>Measured properties (targets)</h2>\n" + table({"response", "value", "unit", "source"}, targets);
    if (!j["warnings"].empty()) {
        body += "<h2>Warnings</h2><ul>";
        for (const auto& w : j["warnings"]) body += "<li>" + esc(w.get<std::string>()) + "</li>";
        body += "</ul>\n";
    }
    const json& st = j.value("stages", json::object());
    if (st.contains("screening")) body += screening_section(st["screening"], response, plot);
    if (st.contains("steepest")) body += steepest_section(st["steepest"], response, j["targets"][0].value("unit", ""), target, plot);
    if (st.contains("response_surface")) body += surface_section(st["response_surface"], st.value("solve", json()), response, target, plot);
    if (st.contains("solve")) body += solve_section(st["solve"], j.value("identifiability", json::object()));
    if (j.contains("verification")) body += verification_section(j["verification"], run_dir, plot);
    if (j.contains("refinement")) body += refinement_section(j["refinement"], response, j["targets"][0].value("unit", ""));
    if (j.contains("parameters")) {
        std::vector<std::vector<std::string>> rows;
        for (const auto& [name, p] : j["parameters"].items())
            rows.push_back({esc(name), p["value"].is_number() ? num(p["value"], 6) : esc(p["value"].get<std::string>()), esc(p.value("unit", "")),
                            esc(p["key"].get<std::string>()), esc(p["role"].get<std::string>())});
        body += "<h2>Parameters (parameters.toml)</h2>\n" + table({"parameter", "value", "unit", "scenario key", "role"}, rows);
    }
    std::vector<std::vector<std::string>> failures;
    for (const auto& f : j.value("failures", json::array()))
        failures.push_back({esc(f["stage"].get<std::string>()), std::to_string(f["point"].get<int>()), std::to_string(f["replicate"].get<int>()),
                            esc(f["key"].get<std::string>()), esc(f["reason"].get<std::string>())});
    body += "<h2>Failed evaluations</h2>\n" + (failures.empty() ? std::string("<p>None.</p>\n") : table({"stage", "point", "replicate", "key", "reason"}, failures));
    if (j.contains("evaluations"))
        body += fmt::format("<p>Evaluations: {} total, {} computed, {} reused from the run store, {} failed.</p>\n", j["evaluations"]["total"].get<int>(),
                            j["evaluations"]["computed"].get<int>(), j["evaluations"]["reused"].get<int>(), j["evaluations"]["failed"].get<int>());
    const std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>demcal: " + esc(j.value("name", "")) +
                             "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;margin:0.5em 0}"
                             "td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%;text-align:right}th{background:#eee}"
                             "figure{display:inline-block;margin:0.5em}figcaption{font-size:85%;max-width:700px}code{font-size:85%}</style></head>\n<body>\n" +
                             body + "</body></html>\n";
    const fs::path out = run_dir / "report" / "index.html";
    fs::create_directories(out.parent_path());
    doe::write_file_atomic(out.string(), html);
    return {out, plot.figures};
}

}  // namespace calibrate
