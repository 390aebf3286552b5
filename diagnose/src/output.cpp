// diagnosis.json, the text report and report/index.html: see diagnose/diagnose.hpp.
#include "diagnose/diagnose.hpp"
#include "doe/csv.hpp"

#include "calibrate/report.hpp"  // base64 for the data URIs

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace diagnose {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Text inside a gnuplot single-quoted string: a quote is written twice. (The terminal is set
// noenhanced, so underscores in a file or candidate name are not subscripts.)
std::string gnuplot_quoted(const std::string& text) {
    std::string out;
    for (char c : text) {
        out += c;
        if (c == '\'') out += '\'';
    }
    return out;
}

json params_json(const std::vector<FittedParameter>& ps) {
    json a = json::array();
    for (const auto& p : ps) {
        a.push_back({{"name", p.name}, {"unit", p.unit}, {"value", p.value}, {"ci95", {p.ci_low, p.ci_high}},
                     // NaN bounds are null in the file; the method says why
                     {"ci95_method", std::isfinite(p.ci_low) && std::isfinite(p.ci_high) ? p.interval : "none: the chi-square is not curved upward there"}});
        if (!p.contradicted.empty()) a.back()["ci95_contradicted"] = p.contradicted;  // the interval does not determine it, however narrow
    }
    return a;
}
void write_atomic(const fs::path& f, const std::string& text) {
    const fs::path tmp = f.string() + ".tmp";
    {
        std::ofstream o(tmp, std::ios::binary);
        if (!o) throw RecordingError("cannot write " + tmp.string());
        o << text;
    }
    fs::rename(tmp, f);
}
// " (not told apart: bond_softening, strength_heterogeneity)", or nothing
std::string not_told_apart(const std::vector<std::string>& names) {
    if (names.empty()) return {};
    std::string s = " (not told apart: ";
    for (std::size_t k = 0; k < names.size(); ++k) s += (k ? ", " : "") + names[k];
    return s + ")";
}

// The named winner's own parameters under the verdict, the magnitude first with how well the
// recordings determine it, e.g. "  compliance_mm_per_N = 0.02988 mm/N, 95 % interval [0.005192,
// 0.05] (profile+specimens): it reaches an end of the parameter's range, so the recordings do not
// determine it"; nothing for `none` or `unexplained`. The scales and the further calibrated
// parameters follow a candidate's own in Diagnosis::parameters.
std::string winner_parameter_lines(const Diagnosis& d) {
    if (d.verdict == "none" || d.verdict == "unexplained" || d.parameters.empty()) return {};
    std::string s;
    for (std::size_t k = 0; k < d.parameters.size(); ++k) {
        const FittedParameter& p = d.parameters[k];
        if (p.name.rfind("scale_", 0) == 0) break;
        s += fmt::format("  {} = {:.4g} {}, 95 % interval {} ({}){}\n", p.name, p.value, p.unit, interval_text(p.ci_low, p.ci_high), p.interval,
                         k == 0 ? ": " + determination(d.parameters) : std::string());
    }
    return s;
}

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) o += c == '<' ? std::string("&lt;") : c == '>' ? std::string("&gt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
    return o;
}
}  // namespace

json Diagnosis::to_json() const {
    json j;
    j["verdict"] = {{"missing_physics", verdict}, {"parameters", params_json(parameters)}, {"evidence", evidence},
                    {"indistinguishable", indistinguishable},
                    {"tentative_correction", tentative_correction.empty() ? json(nullptr) : json(tentative_correction)}};
    j["mismatch"] = json::array();
    j["recordings"] = json::array();
    for (const auto& r : recordings) {
        for (const auto& w : r.windows)
            j["mismatch"].push_back({{"recording", r.aligned.source}, {"from_mm", w.from_mm}, {"to_mm", w.to_mm}, {"phase", w.phase},
                                     {"mean_residual_N", w.mean_residual_N}, {"se_N", w.se_N}, {"z", w.z}, {"text", w.describe()}});
        json rr = {{"source", r.aligned.source}, {"speed_mm_min", r.aligned.speed_mm_min}, {"sampling_hz", r.aligned.sampling_hz},
                   {"onset_mm", r.aligned.onset_mm}, {"baseline_N", r.aligned.baseline_N}, {"noise_sd_N", r.aligned.noise.sigma_N},
                   {"noise_lag1_autocorrelation", r.aligned.noise.rho1}, {"noise_source", r.aligned.noise.source}, {"peak_N", r.aligned.peak_N},
                   {"nrmse_before", r.nrmse_before}, {"nrmse_after", r.nrmse_after}, {"notes", r.aligned.notes}};
        if (r.nrmse_rerun >= 0) rr["nrmse_after_full_simulation"] = r.nrmse_rerun;
        rr["specimen_scatter_rms_N"] = r.specimen_scatter_rms_N;
        rr["specimen_scatter_max_N"] = r.specimen_scatter_max_N;
        rr["windows_after_unaugmented_refit"] = json::array();
        for (const auto& w : r.windows_refit) rr["windows_after_unaugmented_refit"].push_back(w.describe());
        j["recordings"].push_back(rr);
    }
    j["candidates"] = json::array();
    for (const auto& c : candidates) {
        json cj = {{"name", c.name}, {"delta_bic", c.delta_bic}, {"bic", c.bic}, {"aicc", c.aicc}, {"chi2", c.chi2},
                   {"nrmse_before", c.nrmse_before}, {"nrmse_after", c.nrmse_after}, {"parameters", params_json(c.parameters)},
                   {"signature_score", c.signature_score}, {"remaining_windows", c.remaining_windows}, {"explained_fraction", c.explained_fraction}, {"remaining_area", c.remaining_area}, {"tail_trend_N_per_mm", c.tail_trend_N_per_mm}, {"tail_trend_z", c.tail_trend_z}, {"eligible", c.eligible}};
        if (c.delta_bic_own_centre) cj["delta_bic_at_own_centre"] = *c.delta_bic_own_centre;
        if (!c.delta_bic_specimen_nulls.empty()) cj["delta_bic_specimen_nulls"] = c.delta_bic_specimen_nulls;
        if (c.cv_error >= 0) cj["cross_validation"] = {{"chi2_held_out", c.cv_error}, {"chi2_held_out_unaugmented", c.cv_error_base}};
        if (!c.note.empty()) cj["note"] = c.note;
        j["candidates"].push_back(cj);
    }
    j["unaugmented_refit"] = {{"bic", base_bic}, {"chi2", base_chi2}, {"parameters", params_json(base_parameters)}};
    j["decision_rules"] = "name a candidate only if ΔBIC < -10 (Kass & Raftery: very strong), the runner-up is >= 10 behind, no significant "
                          "residual window remains after its refit, its leave-one-recording-out error beats the unaugmented model (>= 2 "
                          "recordings), and rate_dependence only with speeds >= 1.5x apart; with the DEM also decisive against the "
                          "unaugmented model refitted on its own centre, and confirmed by the full simulation; otherwise unexplained "
                          "(windows remain after the unaugmented refit) or none. With the DEM the evidence also cautions where the "
                          "winner's gain is not beyond what a specimen difference alone gives it (a rule with --specimen-null-rule or the config's [diagnose] specimen_null_rule)";
    j["corrected_parameters"] = corrected_parameters;
    j["notes"] = notes;
    j["wall_s"] = wall_s;
    j["simulations"] = {{"runs", simulations}, {"seconds", simulation_s}, {"most_at_once", simulations_at_once}};
    return j;
}

std::string Diagnosis::report() const {
    std::string s;
    for (const auto& r : recordings) {
        s += fmt::format("{}: speed {:.4g} mm/min, {:.4g} Hz, onset {:.3g} mm, baseline {:.3g} N, noise SD {:.3g} N ({})\n", r.aligned.source,
                         r.aligned.speed_mm_min, r.aligned.sampling_hz, r.aligned.onset_mm, r.aligned.baseline_N, r.aligned.noise.sigma_N,
                         r.aligned.noise.source);
        if (r.specimen_scatter_rms_N > 0)
            s += fmt::format("  specimen scatter of the model: RMS {:.3g} N, up to {:.3g} N\n", r.specimen_scatter_rms_N, r.specimen_scatter_max_N);
        // the as-given windows come before any refit: a late onset on a Hertzian toe shows as an
        // elastic-rise window the refit takes up (helper-53's potato null: 5.1 N "more" there, the
        // verdict none), so the refit's own windows follow them
        if (r.windows.empty()) {
            s += "  no significant residual window against the as-given simulation\n";
        } else {
            s += "  against the simulation as given (aligned at the detected onset, before any refit):\n";
            for (const auto& w : r.windows) s += "    " + w.describe() + "\n";
            s += fmt::format("  after refitting the calibrated parameters (the unaugmented model): {}\n",
                             r.windows_refit.empty() ? "none left" : fmt::format("{} left", r.windows_refit.size()));
            for (const auto& w : r.windows_refit) s += "    " + w.describe() + "\n";
        }
    }
    s += "\ncandidate                 ΔBIC     NRMSE before  after   windows left  signature  parameters\n";
    for (const auto& c : candidates) {
        std::string ps;
        for (const auto& p : c.parameters)
            if (p.name.rfind("scale_", 0) != 0) ps += fmt::format("{} = {:.4g} {} {}  ", p.name, p.value, interval_text(p.ci_low, p.ci_high, 3), p.unit);
        s += fmt::format("{:<24} {:>8.1f}  {:>10.4f}  {:>7.4f}  {:>6}        {:>6.2f}    {}{}\n", c.name, c.delta_bic, c.nrmse_before, c.nrmse_after,
                         c.remaining_windows, c.signature_score, ps, c.note.empty() ? "" : "(" + c.note + ")");
    }
    s += fmt::format("\nverdict: missing physics = {}{}\n{}  {}\n", verdict, not_told_apart(indistinguishable), winner_parameter_lines(*this), evidence);
    if (!tentative_correction.empty())
        s += fmt::format("after curves and corrected parameters: a tentative correction with {} (not a verdict)\n", tentative_correction);
    for (const auto& n : notes) s += "note: " + n + "\n";
    s += fmt::format("wall time {:.1f} s ({} simulations, {:.1f} s of simulation, up to {} at once)\n", wall_s, simulations, simulation_s,
                     simulations_at_once);
    return s;
}

void Diagnosis::write(const fs::path& dir) const {
    fs::create_directories(dir / "report");
    write_atomic(dir / "diagnosis.json", to_json().dump(2) + "\n");
    if (!corrected_parameters.empty()) write_atomic(dir / "parameters.toml", corrected_parameters);
    // figures
    std::string figs;
    const bool have_gnuplot = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
    const fs::path tmp = fs::temp_directory_path() / fmt::format("demcal_diagnose_{}", ::getpid());
    fs::create_directories(tmp);
    for (std::size_t r = 0; r < recordings.size() && have_gnuplot; ++r) {
        const auto& rr = recordings[r];
        std::ofstream d(tmp / fmt::format("r{}.dat", r));
        std::size_t n = rr.sim_before_N.size();
        for (std::size_t i = 0; i < n; ++i)
            d << rr.aligned.x_mm[i] << ' ' << rr.aligned.force_N[i] << ' ' << rr.sim_before_N[i] << ' ' << rr.sim_after_N[i] << ' '
              << rr.residual_before_N[i] << ' ' << rr.residual_after_N[i] << '\n';
        d.close();
        std::string shade;
        int k = 1;
        for (const auto& w : rr.windows)
            shade += fmt::format("set object {} rect from {},graph 0 to {},graph 1 fc rgb '#ffcc66' fs solid 0.4 noborder behind\n", k++, w.from_mm, w.to_mm);
        const std::string gp = fmt::format(
            "set terminal pngcairo size 900,700\nset termoption noenhanced\nset output 'r{0}.png'\nset multiplot layout 2,1\nset grid\nset xlabel 'displacement from contact (mm)'\n"
            "set ylabel 'force (N)'\nset title '{1}: curves'\nplot 'r{0}.dat' u 1:2 w l lc rgb '#888888' t 'recording', '' u 1:3 w l lw 2 lc rgb "
            "'#cc3333' t 'simulation (before)', '' u 1:4 w l lw 2 lc rgb '#3366cc' t 'after ({2})'\n{3}set ylabel 'residual (N)'\nset title 'residual "
            "(recording - simulation), located windows shaded'\nplot 'r{0}.dat' u 1:5 w l lc rgb '#cc3333' t 'before', '' u 1:6 w l lc rgb '#3366cc' "
            "t 'after', 0 w l lc rgb 'black' notitle\nunset multiplot\n",
            r, gnuplot_quoted(rr.aligned.source), tentative_correction.empty() ? verdict : tentative_correction + ", tentative", shade);
        std::ofstream(tmp / fmt::format("r{}.gp", r)) << gp;
        const std::string cmd = fmt::format("cd '{}' && gnuplot r{}.gp >/dev/null 2>&1", tmp.string(), r);
        if (std::system(cmd.c_str()) == 0 && fs::exists(tmp / fmt::format("r{}.png", r)))
            figs += fmt::format("<h3>{}</h3><img src=\"data:image/png;base64,{}\">\n", esc(rr.aligned.source),
                                calibrate::base64(doe::read_file_text(tmp / fmt::format("r{}.png", r))));
    }
    std::error_code ec;
    fs::remove_all(tmp, ec);
    std::string rows;
    for (const auto& c : candidates) {
        std::string ps;
        for (const auto& p : c.parameters) ps += fmt::format("{} = {:.4g} {} {}<br>", esc(p.name), p.value, interval_text(p.ci_low, p.ci_high, 3), esc(p.unit));
        if (!c.note.empty()) ps += "<i>" + esc(c.note) + "</i>";  // why it was not fitted or not named
        rows += fmt::format("<tr{}><td>{}</td><td>{:.1f}</td><td>{:.4f}</td><td>{:.4f}</td><td>{}</td><td>{:.2f}</td><td>{}</td></tr>\n",
                            c.name == verdict ? " style='background:#dfd'" : c.name == tentative_correction ? " style='background:#ffd'" : "", c.name, c.delta_bic, c.nrmse_before, c.nrmse_after, c.remaining_windows,
                            c.signature_score, ps);
    }
    std::string mism;
    for (const auto& r : recordings)
        for (const auto& w : r.windows) mism += "<li>" + esc(r.aligned.source + ": " + w.describe()) + "</li>\n";
    const std::string winner_lines = winner_parameter_lines(*this);
    const std::string html = fmt::format(
        "<!doctype html><html><head><meta charset='utf-8'><title>demcal diagnosis</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}}"
        "td,th{{border:1px solid #ccc;padding:3px 6px}}table{{border-collapse:collapse}}</style></head><body>\n<h1>Diagnosis: missing physics = {}</h1>\n"
        "{}<p>{}</p>\n{}<h2>Located mismatch (against the as-given simulation)</h2><ul>{}</ul>\n{}"
        "<h2>Candidates</h2><table><tr><th>candidate</th><th>ΔBIC</th><th>NRMSE before</th><th>NRMSE after</th><th>windows left</th><th>signature "
        "score</th><th>parameters (95 % CI)</th></tr>\n{}</table>\n<h2>Figures</h2>{}\n<pre>{}</pre></body></html>\n",
        esc(verdict + not_told_apart(indistinguishable)),
        winner_lines.empty() ? std::string() : "<pre>" + esc(winner_lines) + "</pre>\n", esc(evidence),
        tentative_correction.empty() ? std::string()
                                     : "<p><b>Tentative correction</b> (not a verdict): the after curves and parameters.toml are " +
                                           esc(tentative_correction) + "'s fit; the recordings do not tell it apart from the others named above.</p>\n",
        mism.empty() ? "<li>none</li>" : mism, have_gnuplot ? "" : "<p>gnuplot is not installed: no figures.</p>", rows, figs,
        esc(report()));
    write_atomic(dir / "report" / "index.html", html);
}

}  // namespace diagnose
