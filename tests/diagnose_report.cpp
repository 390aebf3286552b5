// diagnose/diagnose.hpp, the output side: Diagnosis::report() and write() on hand-made diagnoses
// (no fit), and determination(), the phrase both give for how well the recordings determine the
// winner's magnitude. Quick; runs under the sanitizers too.
#include "diagnose/diagnose.hpp"
#include "doe/csv.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

using namespace diagnose;
namespace fs = std::filesystem;

namespace {
// The verdict of the other packing's compliance recording (scripts/diagnose-other-specimens.sh,
// 2026-12-24, values as diagnosis.json gives them, rounded): a magnitude whose interval reaches
// the compliance range's upper end (0.05 mm/N).
Diagnosis named_compliance() {
    Diagnosis d;
    d.verdict = "machine_compliance";
    d.evidence = "decisive: best machine_compliance: ΔBIC -61.1";
    d.parameters = {{"compliance_mm_per_N", "mm/N", 0.02988, 0.005192, 0.05, "profile+specimens", 0.0, 0.05},
                    {"scale_force", "-", 0.99, 0.98, 1.0, "curvature", 0.6, 1.6},
                    {"relative_change:bonds.radius_mm", "-", 0.01, 0.0, 0.02, "curvature", -0.3, 0.3}};
    return d;
}
}  // namespace

TEST_CASE("determination: the doc comment's example, then each rule in its order") {
    const FittedParameter inside{"compliance_mm_per_N", "mm/N", 0.030, 0.026, 0.036, "profile", 0, 0.05};
    CHECK(determination({inside}) == "the recordings determine it to 20 %");
    CHECK(determination({}).empty());
    // wider than [estimate / 1.2, estimate / 0.8] = [0.025, 0.0375]
    FittedParameter wide = inside;
    wide.ci_high = 0.040;
    CHECK(determination({wide}) == "the recordings do not determine it to 20 %");
    CHECK(determination({wide}, 0.4) == "the recordings determine it to 40 %");
    // another parameter on its bound (benchmark seed 1, case 7: the toe force at a quarter of the peak)
    const FittedParameter toe{"toe_mm", "mm", 0.3823, 0.36, 0.40, "profile", 0.0, 3.0};
    const FittedParameter toe_force{"toe_force_N", "N", 10.32, 10.29, 10.36, "curvature", 0.05, 10.32};
    CHECK(determination({toe, toe_force}) == "toe_force_N sits at an end of its range, which holds the fit, so the recordings do not determine it");
    // the magnitude's own interval at its range's end comes first, even with another on its bound
    FittedParameter at_end = inside;
    at_end.ci_high = 0.05;
    CHECK(determination({at_end, toe_force}) == "it reaches an end of the parameter's range, so the recordings do not determine it");
    // a profile the full simulation contradicts comes first of all, however narrow its interval
    FittedParameter contradicted = at_end;
    contradicted.contradicted = "the full simulation contradicts the profile (its minimum, chi-square 6 below the fit's value's on the profile, fits worse in full)";
    CHECK(determination({contradicted, toe_force}) ==
          "the full simulation contradicts the profile (its minimum, chi-square 6 below the fit's value's on the profile, fits worse in full), so the recordings "
          "do not determine it");
}

TEST_CASE("magnitude_determined: the doc comment's example, and each rule that makes it false") {
    const FittedParameter inside{"compliance_mm_per_N", "mm/N", 0.030, 0.026, 0.036, "profile", 0, 0.05};
    CHECK(magnitude_determined({inside}));
    CHECK(!magnitude_determined({}));
    FittedParameter wide = inside;
    wide.ci_high = 0.040;  // beyond 0.030 / 0.8 = 0.0375
    CHECK(!magnitude_determined({wide}));
    CHECK(magnitude_determined({wide}, 0.4));
    const FittedParameter toe_force_on_bound{"toe_force_N", "N", 10.32, 10.29, 10.36, "curvature", 0.05, 10.32};
    CHECK(!magnitude_determined({inside, toe_force_on_bound}));
    FittedParameter contradicted = inside;
    contradicted.contradicted = "the full simulation contradicts the profile";
    CHECK(!magnitude_determined({contradicted}));
    // the phrase follows the same rule
    CHECK(determination({inside}) == "the recordings determine it to 20 %");
}

TEST_CASE("report: a named winner's own parameters under the verdict, the magnitude with how well it is determined") {
    const std::string r = named_compliance().report();
    CHECK(r.find("verdict: missing physics = machine_compliance\n"
                 "  compliance_mm_per_N = 0.02988 mm/N, 95 % interval [0.005192, 0.05] (profile+specimens): it reaches an end of the "
                 "parameter's range, so the recordings do not determine it\n"
                 "  decisive: best machine_compliance") != std::string::npos);
    // the calibrated parameters are in the notes and diagnosis.json, not under the verdict
    CHECK(r.find("scale_force =") == std::string::npos);
    CHECK(r.find("relative_change:bonds.radius_mm =") == std::string::npos);

    // a seating's two parameters: the toe with its determination, the toe force without
    Diagnosis s;
    s.verdict = "seating_offset";
    s.parameters = {{"toe_mm", "mm", 0.5, 0.45, 0.55, "profile", 0.0, 3.0},
                    {"toe_force_N", "N", 2.1, 1.8, 2.4, "curvature", 0.05, 10.0},
                    {"scale_force", "-", 1.0, 0.99, 1.01, "curvature", 0.6, 1.6}};
    const std::string rs = s.report();
    CHECK(rs.find("  toe_mm = 0.5 mm, 95 % interval [0.45, 0.55] (profile): the recordings determine it to 20 %\n"
                  "  toe_force_N = 2.1 N, 95 % interval [1.8, 2.4] (curvature)\n") != std::string::npos);
}

TEST_CASE("report: no parameter lines where nothing is named") {
    for (const char* verdict : {"none", "unexplained"}) {
        Diagnosis d = named_compliance();  // parameters left in: the verdict alone decides
        d.verdict = verdict;
        const std::string r = d.report();
        CHECK(r.find(std::string("verdict: missing physics = ") + verdict + "\n  decisive") != std::string::npos);
        CHECK(r.find("compliance_mm_per_N =") == std::string::npos);
    }
}

TEST_CASE("write: the HTML report shows the winner's parameter lines under its heading") {
    const fs::path dir = fs::temp_directory_path() / ("demcal_test_diagnose_report_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    named_compliance().write(dir);
    const std::string html = doe::read_file_text(dir / "report" / "index.html");
    const std::size_t heading = html.find("<h1>Diagnosis: missing physics = machine_compliance</h1>");
    const std::size_t lines = html.find("<pre>  compliance_mm_per_N = 0.02988 mm/N");
    REQUIRE(heading != std::string::npos);
    REQUIRE(lines != std::string::npos);
    CHECK(lines > heading);
    CHECK(lines < html.find("<h2>Located mismatch"));
    CHECK(fs::exists(dir / "diagnosis.json"));
    CHECK_FALSE(fs::exists(dir / "diagnosis.json.tmp"));  // written atomically
    fs::remove_all(dir);
}

TEST_CASE("interval_text: the doc comment's examples, and a NaN bound is said, not printed") {
    CHECK(interval_text(0.01806, 0.02337) == "[0.01806, 0.02337]");
    CHECK(interval_text(0.01806, 0.02337, 3) == "[0.0181, 0.0234]");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(interval_text(nan, nan, 3) == "[none: the chi-square is not curved upward there]");
    CHECK(interval_text(0.5, nan) == "[none: the chi-square is not curved upward there]");
}

// A scale whose curvature gives no variance (fit.cpp: a diagonal of the Hessian's pseudo-inverse
// that is not positive gives NaN bounds): the printout, the HTML report and diagnosis.json say so.
TEST_CASE("report and write: a parameter with no curvature interval") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Diagnosis d = named_compliance();
    d.parameters[1].ci_low = d.parameters[1].ci_high = nan;
    CandidateResult c;
    c.name = "machine_compliance";
    c.parameters = d.parameters;
    c.parameters[0].ci_low = c.parameters[0].ci_high = nan;  // the candidate table prints its own parameters
    d.candidates = {c};
    const std::string r = d.report();
    CHECK(r.find("nan") == std::string::npos);
    CHECK(r.find("compliance_mm_per_N = 0.02988 [none: the chi-square is not curved upward there] mm/N") != std::string::npos);

    const fs::path dir = fs::temp_directory_path() / ("demcal_test_diagnose_report_nan_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    d.write(dir);
    const std::string html = doe::read_file_text(dir / "report" / "index.html");
    CHECK(html.find("nan") == std::string::npos);
    const auto j = nlohmann::json::parse(doe::read_file_text(dir / "diagnosis.json"));
    const auto& scale = j.at("verdict").at("parameters").at(1);
    REQUIRE(scale.at("name") == "scale_force");
    CHECK(scale.at("ci95").at(0).is_null());
    CHECK(scale.at("ci95_method") == "none: the chi-square is not curved upward there");
    CHECK(j.at("verdict").at("parameters").at(0).at("ci95_method") == "profile+specimens");  // the others as they were
    CHECK(!j.at("verdict").at("parameters").at(0).contains("ci95_contradicted"));
    fs::remove_all(dir);
}

TEST_CASE("diagnosis.json and the printout: a magnitude whose profile the full simulation contradicts says so") {
    Diagnosis d = named_compliance();
    d.parameters[0].ci_low = 0.0290, d.parameters[0].ci_high = 0.0310;  // narrow: it would determine the magnitude
    CHECK(d.report().find("the recordings determine it to 20 %") != std::string::npos);
    d.parameters[0].contradicted = "the full simulation contradicts the profile (its minimum, chi-square 6.1 below the fit's value's on the profile, fits worse "
                                   "in full: chi-square 294.0 against 293.3)";
    const std::string r = d.report();
    CHECK(r.find("the recordings determine it") == std::string::npos);
    CHECK(r.find("fits worse in full: chi-square 294.0 against 293.3), so the recordings do not determine it") != std::string::npos);
    const fs::path dir = fs::temp_directory_path() / ("demcal_test_diagnose_report_contradicted_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    d.write(dir);
    const auto j = nlohmann::json::parse(doe::read_file_text(dir / "diagnosis.json"));
    CHECK(j.at("verdict").at("parameters").at(0).at("ci95_contradicted") == d.parameters[0].contradicted);
    CHECK(!j.at("verdict").at("parameters").at(1).contains("ci95_contradicted"));
    fs::remove_all(dir);
}
