// The report: `calibrate report RUN_DIR` writes one self-contained page, and headless Chromium
// loads every figure in it. Chromium is required (scripts/setup.sh installs it): absent, this fails.
#include "calibrate_support.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>
#include <fmt/ranges.h>


using namespace support;

TEST_CASE("report: self-contained page whose every figure loads in headless Chromium") {
    const fs::path dir = scratch("report");
    const fs::path cfg = write_config(dir, model_config());
    auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet --no-report");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK_FALSE(fs::exists(dir / "run" / "report" / "index.html"));
    o = cli("report " + (dir / "run").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string html = slurp(dir / "run" / "report" / "index.html");
    // Pareto, steepest path, predicted-vs-actual, residuals, 3 contour pairs, verification curves.
    int images = 0;
    for (auto at = html.find("<img "); at != std::string::npos; at = html.find("<img ", at + 1)) ++images;
    CHECK(images == 8);
    CHECK(html.find("src=\"http") == std::string::npos);  // nothing fetched: readable offline
    CHECK(html.find("Lack of Fit") != std::string::npos);
    CHECK(html.find("Pure Error") != std::string::npos);
    CHECK(html.find("Predicted R²") != std::string::npos);

    // Chromium marks the body with the count of images that decoded (naturalWidth > 0).
    const std::string probe = "<script>window.addEventListener('load',()=>{const i=[...document.images];"
                              "document.body.setAttribute('data-loaded',i.filter(x=>x.complete&&x.naturalWidth>0).length+'/'+i.length);});</script>";
    std::ofstream(dir / "probe.html") << html.substr(0, html.rfind("</body>")) << probe << "</body></html>\n";
    REQUIRE_MESSAGE(std::system("command -v chromium >/dev/null 2>&1") == 0, "chromium is not installed (scripts/setup.sh installs it)");
    const std::string cmd = "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                            "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
                            (dir / "chromium-profile").string() + " --virtual-time-budget=5000 --dump-dom file://" +
                            (dir / "probe.html").string() + " >" + (dir / "dom.html").string() + " 2>/dev/null";
    CHECK(std::system(cmd.c_str()) == 0);
    const std::string dom = slurp(dir / "dom.html");
    CHECK(dom.find("data-loaded=\"8/8\"") != std::string::npos);
}

TEST_CASE("report: verification errors are signed to 2 decimals, and the bracket and mean carry the unit") {
    const fs::path dir = scratch("report-units");
    const fs::path cfg = write_config(dir, model_config());
    auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet --no-report");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    o = cli("report " + (dir / "run").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string html = slurp(dir / "run" / "report" / "index.html");
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    const auto& v = j["verification"];
    std::vector<std::string> errors;
    for (const auto& f : v["forces"]) errors.push_back(fmt::format("{:+.2f}", 100.0 * (f.get<double>() - 35.68) / 35.68));
    const std::string expected = fmt::format("Target 35.68 N; errors {} %", fmt::join(errors, ", "));
    CHECK_MESSAGE(html.find(expected) != std::string::npos, expected);
    const auto at = html.find("bracket the target (");
    REQUIRE(at != std::string::npos);
    CHECK(html.substr(at, html.find("</p>", at) - at).find(" N).") != std::string::npos);
    CHECK(html.find(" N (error ") != std::string::npos);  // the mean
}

TEST_CASE("report: the ANOVA tags p-values as Design-Expert does, and screening centre rows give their values") {
    const fs::path dir = scratch("report-anova");
    const fs::path cfg = write_config(dir, model_config());
    auto o = cli("run " + cfg.string() + " --out " + (dir / "run").string() + " --quiet");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string html = slurp(dir / "run" / "report" / "index.html");
    const auto j = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
    const auto& fit = j["stages"]["response_surface"]["fits"]["peak_force_N"];
    // The row's last cell is the tag; the expected tag is computed here from summary.json's p at
    // Design-Expert's 0.05 level, independently of the report's code.
    const auto anova = html.find("ANOVA for the quadratic model");
    REQUIRE(anova != std::string::npos);
    const auto row_tag = [&](const std::string& source) -> std::string {
        const auto at = html.find("<tr><td>" + source + "</td>", anova);
        REQUIRE_MESSAGE(at != std::string::npos, source);
        const std::string row = html.substr(at, html.find("</tr>", at) - at);
        const auto last = row.rfind("<td>");
        return row.substr(last + 4, row.size() - last - 9);
    };
    const auto expected = [](const nlohmann::json& p) -> std::string { return p.get<double>() < 0.05 ? "significant" : "not significant"; };
    CHECK(row_tag("Model") == expected(fit["anova"]["model"]["p"]));
    REQUIRE(fit["anova"]["lack_of_fit"].is_object());
    CHECK(row_tag("Lack of Fit") == expected(fit["anova"]["lack_of_fit"]["p"]));
    CHECK(row_tag("Residual").empty());
    CHECK(row_tag("Cor Total").empty());
    int significant = 0, not_significant = 0;
    for (const auto& t : fit["terms"])
        if (t["term"] != "Intercept") {
            CHECK(row_tag(t["term"].get<std::string>()) == expected(t["p"]));
            (t["p"].get<double>() < 0.05 ? significant : not_significant)++;
        }
    CHECK(significant > 0);  // both tags occur, so a constant tag would fail
    CHECK(not_significant > 0);
    // The screening's centre runs give coded 0 and the natural centre: the arithmetic mean of a
    // linear factor's levels, the geometric mean of a log one's (tests/data/calibrate_model.toml).
    const auto& runs = j["stages"]["screening"]["runs"];
    const auto& centre = runs.back();
    REQUIRE(centre["center"] == true);
    CHECK(centre["natural"]["bond_radius"].get<double>() == doctest::Approx(0.525).epsilon(1e-12));
    CHECK(centre["natural"]["normal_critical_stress"].get<double>() == doctest::Approx(std::sqrt(1.5e11 * 1.5e13)).epsilon(1e-12));
    CHECK(centre["coded"]["bond_radius"].get<double>() == 0.0);
    CHECK(html.find(">centre<") == std::string::npos);
}
