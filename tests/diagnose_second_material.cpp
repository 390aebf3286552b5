// calibrate diagnose on the second material, end to end: examples/soil_aggregate/calibration.toml
// (a bonded soil aggregate crushed between steel platens, peak about 7.3 N at 0.17 mm), with no
// code changes and no option of rice straw's. Two synthetic recordings of the model at the
// parameter set tests/data/soil_aggregate_params.toml (calibrate run's solution; each file's second line gives its
// recipe, with the engine after its bonded-contact fixes, d4ec153 and 67f51d7): a null and a concealed 0.01 mm/N machine
// compliance (0.073 mm of frame deflection at the peak, about 40 % of the travel to it). The measurement-chain candidates that fit a platen test
// (machine_compliance, seating_offset), without the other specimens, the re-centring, the profile
// and the full after-run, so that the diagnosis simulates three runs (the model and its two further
// factors' sensitivities) and the second reads them back: about 40 s of simulation in all. With
// every default (the config's five candidates, four other specimens), measured 2026-12-24 with the
// same engine and recordings: the null `none` in 89 simulations, the compliance named at
// 0.00990 mm/N (-1.0 %) in 89 (docs/DIAGNOSE.md, "Another material").
#include "calibrate_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace support;

#if __has_include(<dem/simulation.hpp>)
namespace {
const std::string src = DEMCAL_SOURCE_DIR;
const std::string data = DEMCAL_TEST_DATA;
const std::string soil = src + "/examples/soil_aggregate/calibration.toml";
const std::string params = data + "/soil_aggregate_params.toml";
const std::string quick = " --candidates machine_compliance,seating_offset --specimens 0 --recentre-rounds 0 --curvature-intervals --no-rerun --jobs 2";

nlohmann::json diagnosis(const fs::path& out, const std::string& recording) {
    const auto o = cli("diagnose --config " + soil + " --params " + params + " --recording " + data + "/" + recording + quick + " --out " + out.string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    return nlohmann::json::parse(slurp(out / "diagnosis.json"));
}
}  // namespace

TEST_CASE("diagnose on the soil aggregate: a null is not named, a concealed machine compliance is named and its size recovered") {
    const fs::path dir = scratch("diagnose_second_material");
    const auto null = diagnosis(dir / "null", "soil_aggregate_null_60.csv");
    CHECK(null["verdict"]["missing_physics"] == "none");
    CHECK(null["verdict"]["parameters"].empty());
    CHECK(null["candidates"].size() == 2);
    CHECK(null["recordings"][0]["speed_mm_min"].get<double>() == doctest::Approx(60));  // the platen's nominal speed

    // the same model at the same speed: the null's runs, read back from its store, serve the second diagnosis
    fs::create_directories(dir / "compliance");
    fs::copy(dir / "null" / "simulations", dir / "compliance" / "simulations", fs::copy_options::recursive);
    const auto j = diagnosis(dir / "compliance", "soil_aggregate_compliance_60.csv");
    REQUIRE(j["verdict"]["missing_physics"] == "machine_compliance");
    const auto& mag = j["verdict"]["parameters"][0];
    CHECK(mag["name"] == "compliance_mm_per_N");
    // measured 2026-12-24 (engine 67f51d7): 0.01004 mm/N (+0.4 %; 0.01021 with the engine of 6c4112f); issue 5's target, recovered magnitudes within 20 %
    // of the truth (doctest's Approx would take 20 % of the larger of the two)
    CHECK(std::abs(mag["value"].get<double>() - 0.01) <= 0.20 * 0.01);
    // the located mismatch is the compliance's: the recording below the simulation in the rise
    bool rise = false;
    for (const auto& w : j["mismatch"]) rise |= w["phase"] == "elastic rise" && w["mean_residual_N"].get<double>() < 0;
    CHECK(rise);
    // NRMSE at least halved (measured 0.095 -> 0.020)
    const auto& rec = j["recordings"][0];
    CHECK(rec["nrmse_after"].get<double>() <= 0.5 * rec["nrmse_before"].get<double>());
    // the corrected parameter set is the soil config's
    const std::string corrected = slurp(dir / "compliance" / "parameters.toml");
    CHECK(corrected.find("soil aggregate crushing") != std::string::npos);
    CHECK(corrected.find("bonds.critical_tangential_stress_Pa") != std::string::npos);
}

// A recording that ends soon after the failure, as a testing machine's break detection stops it:
// the compliance recording cut at 1.2 mm of its 3.4 (0.8 mm after its onset; the soil's force is
// rubble near zero after about 0.43 mm of the simulated 3 mm). Every run is compared up to a reach
// that covers the recording (Diagnoser::set_travel_limit), and the runs after the as-given one stop
// there; a run stopped early is the full run's first part, so the diagnosis must be the one
// --full-travel gives, to the digit. (What it saves is a timing, measured in docs/DIAGNOSE.md, "Cost", not tested here.)
TEST_CASE("diagnose on the soil aggregate: a recording that ends early is diagnosed on runs stopped at its travel, as on the whole travel") {
    const fs::path dir = scratch("diagnose_second_material_short");
    {
        std::istringstream in(slurp(data + "/soil_aggregate_compliance_60.csv"));
        std::ofstream out(dir / "short.csv");
        int kept = 0, cut = 0;
        for (std::string line; std::getline(in, line);) {
            const auto c1 = line.find(','), c2 = line.rfind(',');
            const bool row = !line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) && c1 != c2;
            if (row && std::stod(line.substr(c1 + 1, c2 - c1 - 1)) > 1.2) ++cut;
            else out << line << "\n", kept += row;
        }
        REQUIRE(kept == 241);  // 0.4 mm before contact and 0.8 after, at 200 Hz and 1 mm/s
        REQUIRE(cut > 400);
    }
    const std::string base = "diagnose --config " + soil + " --params " + params + " --recording " + (dir / "short.csv").string() +
                             " --candidates machine_compliance --specimens 0 --recentre-rounds 1 --curvature-intervals --no-rerun --jobs 2";
    auto o = cli(base + " --out " + (dir / "limited").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // the as-given run is the same in both: read back in the second
    fs::create_directories(dir / "full");
    fs::copy(dir / "limited" / "simulations", dir / "full" / "simulations", fs::copy_options::recursive);
    o = cli(base + " --full-travel --out " + (dir / "full").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto lim = nlohmann::json::parse(slurp(dir / "limited" / "diagnosis.json"));
    const auto full = nlohmann::json::parse(slurp(dir / "full" / "diagnosis.json"));

    // the reach, in the notes of both: where the runs stop by default, and where they are compared
    // in both
    auto reach = [](const nlohmann::json& j, const std::string& how) {
        const std::string head = "every run is compared up to ";
        for (const auto& n : j["notes"])
            if (const std::string t = n; t.starts_with(head)) {
                CHECK_MESSAGE(t.find(how) != std::string::npos, t);
                return std::stod(t.substr(head.size()));
            }
        return 0.0;
    };
    const double limit = reach(lim, "and the runs after the as-given ones stop there");
    CHECK(reach(full, "and simulated in full (--full-travel)") == limit);
    // measured 2026-12-24: 2.23 mm of the scenario's 3 mm (the compliance's largest shift included)
    CHECK(limit > 0.8);
    CHECK(limit < 0.9 * 3.0);

    // the runs stopped there: each stored run (diagnose/simulation_store.hpp: a "# run" line with its
    // arguments, the curve's rows, "# end") that was given the limit ends within one output step of
    // it (50 steps of the platen, well under 0.01 mm); the as-given one runs the scenario's 3 mm
    int stopped = 0, whole = 0;
    for (const auto& f : fs::directory_iterator(dir / "limited" / "simulations")) {
        std::istringstream in(slurp(f.path()));
        std::string line, run, last;
        while (std::getline(in, line))
            if (line.starts_with("# run ")) run = line;
            else if (!line.empty() && line[0] != '#' && std::isdigit(static_cast<unsigned char>(line[0]))) last = line;
        REQUIRE(!last.empty());
        const auto c1 = last.find(',');
        const double end = std::stod(last.substr(c1 + 1, last.find(',', c1 + 1) - c1 - 1));
        if (const auto at = run.find(" travel_mm="); at != std::string::npos) {
            const double given = std::stod(run.substr(at + 11));
            CHECK(std::abs(given - limit) <= 0.005 * limit);  // the note's three digits
            CHECK(end >= given);
            CHECK(end - given < 0.01);
            ++stopped;
        } else {
            CHECK(end > 2.99);
            ++whole;
        }
    }
    CHECK(whole == 1);
    CHECK(stopped >= 3);  // the re-centred model and its two sensitivities, at least

    // the same diagnosis: the verdict, its magnitude and every candidate's figures to the digit
    REQUIRE(lim["verdict"]["missing_physics"] == "machine_compliance");
    CHECK(full["verdict"]["missing_physics"] == "machine_compliance");
    const double c = lim["verdict"]["parameters"][0]["value"];
    CHECK(c == full["verdict"]["parameters"][0]["value"].get<double>());
    CHECK(lim["candidates"][0]["delta_bic"].get<double>() == full["candidates"][0]["delta_bic"].get<double>());
    CHECK(lim["candidates"][0]["nrmse_after"].get<double>() == full["candidates"][0]["nrmse_after"].get<double>());
    // and right: issue 5's 20 % of the concealed 0.01 mm/N (measured 0.01004 with the engine 67f51d7; 0.01077 with 6c4112f)
    CHECK(std::abs(c - 0.01) <= 0.20 * 0.01);
}
#endif
