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
