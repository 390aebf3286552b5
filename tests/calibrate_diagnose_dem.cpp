// calibrate diagnose with the DEM end to end (examples/rice_straw/quick.toml, ~1 min each): a
// recording made from the calibrated model's own simulation with a machine compliance concealed
// (calibrate synthesize-recording), diagnosed blind with all six candidates; a recording made
// outside demcal's code with a load-cell drift (not a wrong name); and the parameter-set checks
// against the config. Needs dem_core in the build.
#include "calibrate_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

using namespace support;

#if __has_include(<dem/simulation.hpp>)
namespace {
const std::string src = DEMCAL_SOURCE_DIR;
const std::string quick = src + "/examples/rice_straw/quick.toml";
const std::string params = std::string(DEMCAL_TEST_DATA) + "/quick_params.toml";
// quick.toml's fixed keys and the parameter set, as calibrate simulate overrides (the diagnosis
// simulates the whole travel: no force-drop stop)
const std::string model =
    " --set particles.length_mm=16 --set walls.blade.center_mm=[4.0,0.0,8.0] --set simulation.speed_scale=2000"
    " --set output.vtk_every_steps=0 --set particles.jitter_fraction=0.05 --set stop.force_drop_fraction=0"
    " --set bonds.normal_stiffness_N_m3=3.092e10 --set bonds.tangential_stiffness_N_m3=4.452e10"
    " --set bonds.critical_normal_stress_Pa=2e6 --set bonds.critical_tangential_stress_Pa=2e6 --set bonds.radius_mm=0.496";
}  // namespace

TEST_CASE("diagnose with the DEM: a concealed machine compliance is named, its size recovered, the report written") {
    const fs::path dir = scratch("diagnose_dem");
    auto o = cli("simulate " + src + "/examples/rice_straw/shear.toml" + model + " --out " + (dir / "sim").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // 0.03 mm/N: 0.8 mm of frame deflection at the ~26 N peak, 2 % noise, 100 Hz, a 0.6 N offset
    o = cli("synthesize-recording --curve " + (dir / "sim" / "curve.csv").string() +
            " --speed 240 --effect machine_compliance=0.03 --noise-percent 2 --hz 100 --baseline-N 0.6 --seed 3 --out " +
            (dir / "rec.csv").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(slurp(dir / "rec.csv").find("SYNTHETIC") != std::string::npos);
    o = cli("diagnose --config " + quick + " --params " + params + " --recording " + (dir / "rec.csv").string() + " --out " +
            (dir / "diag").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    CHECK(j["verdict"]["missing_physics"] == "machine_compliance");
    // each stage as it begins on stderr, the simulations so far counted up to the closing line's
    // (helper-51: minutes without a line after `read`)
    CHECK(o.err.find("diagnose: simulating the model as given (0 s, 0 simulations so far)\n") != std::string::npos);
    CHECK(o.err.find("diagnose: fitting candidate 6/6: strength_heterogeneity (") != std::string::npos);
    CHECK(o.err.find("diagnose: machine_compliance leads: simulating it in full (") != std::string::npos);
    CHECK(o.err.find("diagnose: fitting candidate 1/6: ") < o.err.find("diagnose: the after curves ("));
    CHECK(o.out.find("diagnose: ") == std::string::npos);
    const double C = j["verdict"]["parameters"][0]["value"].get<double>();
    CHECK(C == doctest::Approx(0.03).epsilon(0.20).scale(0));  // issue: recovered magnitudes within 20 %
    // the winner's interval: the profile on simulated curves, widened by the other specimens' refits
    // (DIAGNOSE.md, "The winner's magnitude"), holding its own estimate and the truth
    const auto& mag = j["verdict"]["parameters"][0];
    CHECK(mag["ci95_method"] == "profile+specimens");
    CHECK(mag["ci95"][0].get<double>() <= C);
    CHECK(mag["ci95"][1].get<double>() >= C);
    CHECK(mag["ci95"][0].get<double>() <= 0.03);
    CHECK(mag["ci95"][1].get<double>() >= 0.03);
    bool spread_note = false;
    for (const auto& n : j["notes"])
        spread_note |= n.get<std::string>().find("compliance_mm_per_N: refitted on the 4 other specimens' versions of the recordings") == 0;
    CHECK(spread_note);
    // the full simulation with the corrected parameters: NRMSE at least halved (issue), and it confirms
    // the fit's curve (DIAGNOSE.md, the after-run: before the centre rule a run 0.4 % off the
    // recording's packing gave 0.054 against the fit's 0.020)
    const auto& rec = j["recordings"][0];
    const double before = rec["nrmse_before"].get<double>(), fitted = rec["nrmse_after"].get<double>();
    const double full = rec["nrmse_after_full_simulation"].get<double>();
    CHECK(full <= 0.5 * before);
    CHECK(full <= 1.5 * fitted);
    CHECK(j["candidates"].size() == 6);
    // the specimen-null check's pass: the compliance gains far more than on any other specimen's
    // version of a null recording (measured: its own −124.2 against nulls of +4.1 to +5.4), and the
    // evidence says so (DIAGNOSE.md, Verdict rules)
    const std::string evidence = j["verdict"]["evidence"].get<std::string>();
    CHECK_MESSAGE(evidence.find("; beyond what a specimen difference alone gives it: on the 4 other specimens' versions") != std::string::npos,
                  evidence);
    CHECK(evidence.find("caution:") == std::string::npos);
    for (const auto& c : j["candidates"]) {
        if (c["name"] != "machine_compliance") {
            CHECK_FALSE(c.contains("delta_bic_specimen_nulls"));  // the check is the winner's alone
            continue;
        }
        REQUIRE(c["delta_bic_specimen_nulls"].size() == 4);
        // compared in the nulls' frame: the gain over the unaugmented model refitted on its own centre
        for (const auto& v : c["delta_bic_specimen_nulls"])
            CHECK(c["delta_bic_at_own_centre"].get<double>() < std::min(0.0, v.get<double>()) - 10);
    }
    // the windows' SE carries the specimen scatter as a stretch-correlated term (docs/DIAGNOSE.md):
    // against it the compliance's residual (a few N on the rise) is not a significant window, and
    // the fits decide; without the scatter it is located (the stand-in tests)
    CHECK(j["mismatch"].is_array());
    // by default with the DEM and a seeded packing (quick.toml), four other specimens give the
    // specimen scatter (Options::specimens, docs/DIAGNOSE.md)
    bool scatter_note = false;
    for (const auto& n : j["notes"]) scatter_note |= n.get<std::string>().find("specimen scatter: 4 other specimen(s) simulated per speed") == 0;
    CHECK(scatter_note);
    CHECK(rec["specimen_scatter_rms_N"].get<double>() > 0.1);
    CHECK(fs::exists(dir / "diag" / "report" / "index.html"));
    CHECK(slurp(dir / "diag" / "parameters.toml").find("bonds.critical_normal_stress_Pa") != std::string::npos);
}

// A recording made outside demcal's code (scripts/independent_recording.py): the model as given
// with a load-cell drift of 1.5 N/s, an effect outside the library. The fits take it for blade
// friction (ΔBIC -35.4 by default, with the specimen scatter and the calibrated parameters' prior;
// -210 with neither; no window left), but only with the scales moved from the candidate's centre, a
// move the similarity makes and the DEM does not: simulated there, the friction fits worse than the
// unaugmented model, and the full-simulation check takes the name away (docs/DIAGNOSE.md, Verdict
// rules and independent recordings; issue: unexplained rather than a wrong name).
// A null recording of another specimen whose noise is a load cell's filtered noise (lag-1 0.72)
// and whose 0.4 mm before contact (8 samples) are too few to measure that: the noise model takes it
// as white, with an SD from the second differences (0.36 N against the 0.57 N added), and the fits
// counted a seating at ΔBIC −26.3, confirmed by the full simulation: a wrong name (a blind test,
// docs/DIAGNOSE.md, Verdict rules). The seating's residual is correlated (lag-1 0.58), and with every
// ΔBIC re-weighted by the efficiency that implies the seating is not decisive.
TEST_CASE("diagnose with the DEM: a null recording with filtered noise is not given a name") {
    const fs::path dir = scratch("diagnose_dem_correlated");
    const std::string rec = std::string(DEMCAL_TEST_DATA) + "/diagnose_dem_correlated_null_240.csv";
    auto o = cli("diagnose --config " + quick + " --params " + params + " --recording " + rec + " --out " + (dir / "diag").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    const std::string verdict = j["verdict"]["missing_physics"].get<std::string>();
    CHECK_MESSAGE((verdict == "none" || verdict == "unexplained"), verdict);
    const std::string evidence = j["verdict"]["evidence"].get<std::string>();
    const auto at = evidence.find("every ΔBIC re-weighted by the efficiency that implies");
    REQUIRE_MESSAGE(at != std::string::npos, evidence);
    // As counted, before the re-weighting, the best candidate was decisive: the rule is what decides.
    const auto counted_at = evidence.find(" as counted", at);
    REQUIRE(counted_at != std::string::npos);
    const auto from = evidence.rfind(' ', counted_at - 1);
    const double counted = std::stod(evidence.substr(from + 1, counted_at - from - 1));
    CHECK(counted < -10);
    CHECK(j["verdict"]["parameters"].empty());
}

TEST_CASE("diagnose with the DEM: a load-cell drift is not named blade friction once the full simulation is checked") {
    const fs::path dir = scratch("diagnose_dem_drift");
    const std::string rec = std::string(DEMCAL_TEST_DATA) + "/diagnose_dem_drift_240.csv";
    // the fits still take it for friction, so the check is what decides (if a change to dem_core
    // makes this recording another packing, this fails first: regenerate it, its header says how)
    auto check_not_named = [](const nlohmann::json& j) {
        const std::string verdict = j["verdict"]["missing_physics"].get<std::string>();
        CHECK_MESSAGE((verdict == "none" || verdict == "unexplained"), verdict);
        CHECK(j["verdict"]["evidence"].get<std::string>().find("blade_friction won the fits, but the full simulation does not confirm it") !=
              std::string::npos);
        CHECK(j["verdict"]["parameters"].empty());
        bool friction_decisive_in_fits = false;
        for (const auto& c : j["candidates"])
            if (c["name"] == "blade_friction")
                friction_decisive_in_fits = c["delta_bic"].get<double>() < -10 && c.value("note", "").find("not confirmed") != std::string::npos;
        CHECK(friction_decisive_in_fits);
    };
    auto o = cli("diagnose --config " + quick + " --params " + params + " --recording " + rec + " --out " + (dir / "diag").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    check_not_named(nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json")));
    // Without the prior the unaugmented refit moves beyond the similarity's reach, and its own full
    // run (its bonds broken in another order, χ² 319.7) fits worse than the friction's (197.9): the
    // check compares the winner with the better of that run and the simulation as given (98.9)
    // (from the onset on, --pre-contact-span 0: with the samples before it the unaugmented refit
    // without the prior stays near its centre, χ² 86.8, and the friction's full run at 152.4 is
    // compared with that; this branch needs the refit out of the similarity's reach)
    o = cli("diagnose --config " + quick + " --params " + params + " --recording " + rec + " --calibrated-sd 0 --pre-contact-span 0 --quiet --out " +
            (dir / "no_prior").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.err.find("diagnose: ") == std::string::npos);  // --quiet: no progress lines
    const auto j = nlohmann::json::parse(slurp(dir / "no_prior" / "diagnosis.json"));
    check_not_named(j);
    CHECK(j["verdict"]["evidence"].get<std::string>().find("unaugmented, as given") != std::string::npos);
}

// A Weibull spread of bond strength (modulus 3, CV 0.363) in the model's own packing, 2 % noise at
// 150 Hz (scripts/diagnose-same-packing.sh's weibull_3). Blade friction fits it as well (ΔBIC -43.9
// against -41.2), but only on the friction's own centre, a simulation at other scales whose bonds
// break in another order: against the unaugmented model refitted on that centre it gains 3.9. The
// rule that counts a candidate only where that gain is decisive too (docs/DIAGNOSE.md, Verdict
// rules) leaves the heterogeneity, confirmed in full simulations; without it the pair was not told
// apart and the verdict `none`. Fitted from the detected onset on (--pre-contact-span 0), as when
// the rule was made: with the pre-contact samples (the default) the verdict is `none`, the
// heterogeneity's fit at ΔBIC -7.2 and the softening's gain its centre's (docs/DIAGNOSE.md, With the
// DEM), and the rule is not what decides.
TEST_CASE("diagnose with the DEM: a candidate whose gain is its centre's simulation is not counted") {
    const fs::path dir = scratch("diagnose_dem_centre");
    auto o = cli("simulate " + src + "/examples/rice_straw/shear.toml" + model + " --set bonds.strength_weibull_modulus=3 --out " +
                 (dir / "sim").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    o = cli("synthesize-recording --curve " + (dir / "sim" / "curve.csv").string() + " --speed 240 --noise-percent 2 --hz 150 --seed 11 --out " +
            (dir / "rec.csv").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    // the recording says what was concealed: the simulate run's --set, from its summary.json (helper-53
    // had to write it into a rate recording by hand)
    CHECK(slurp(dir / "rec.csv").find("# how it was made: from " + (dir / "sim" / "curve.csv").string() + " at 240 mm/min (calibrate simulate ") !=
          std::string::npos);
    CHECK(slurp(dir / "rec.csv").find(" --set bonds.strength_weibull_modulus=3), 2 % noise, 150 Hz") != std::string::npos);
    o = cli("diagnose --config " + quick + " --params " + params + " --recording " + (dir / "rec.csv").string() +
            " --pre-contact-span 0 --out " + (dir / "diag").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    REQUIRE(j["verdict"]["missing_physics"] == "strength_heterogeneity");
    // the truth 0.363 (weibull_cv(3)) within 20 % of the estimate (issue) and inside its interval
    const auto& cv = j["verdict"]["parameters"][0];
    CHECK(cv["value"].get<double>() == doctest::Approx(0.363).epsilon(0.20).scale(0));
    CHECK(cv["ci95"][0].get<double>() <= 0.363);
    CHECK(cv["ci95"][1].get<double>() >= 0.363);
    bool friction_not_counted = false;
    for (const auto& c : j["candidates"]) {
        if (c["eligible"].get<bool>()) REQUIRE(c.contains("delta_bic_at_own_centre"));  // with the DEM every fitted candidate's
        if (c["name"] == "blade_friction")
            friction_not_counted = c["delta_bic"].get<double>() < -10 && c["delta_bic_at_own_centre"].get<double>() > -10 &&
                                   c.value("note", "").find("not counted") != std::string::npos;
    }
    CHECK(friction_not_counted);
}

// What a specimen difference alone gives the winner (docs/DIAGNOSE.md, Verdict rules): the recording
// of scripts/diagnose-same-packing.sh with a softening w = 1.4 concealed in the model's own packing.
// Its softening wins by ΔBIC -36.3 (-99.6 on its own centre, the nulls' frame), and on the four
// other specimens' versions of a null recording the softening gains -56.3, -3.3, -148.9 and -77.5
// (measured 2026-12-25): by default a caution in the evidence, the name kept and confirmed in full;
// with --specimen-null-rule not named. The second run reads every simulation back from the first
// (~30 s in all).
TEST_CASE("diagnose with the DEM: a winner within what a specimen difference alone gives it is cautioned, or with the rule not named") {
    const fs::path dir = scratch("diagnose_dem_specimen_nulls");
    auto o = cli("simulate " + src + "/examples/rice_straw/shear.toml" + model + " --set bonds.softening_ratio=1.4 --out " + (dir / "sim").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    o = cli("synthesize-recording --curve " + (dir / "sim" / "curve.csv").string() +
            " --speed 240 --noise-percent 1.5 --hz 250 --baseline-N -0.3 --seed 32 --out " + (dir / "rec.csv").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string diagnose =
        "diagnose --config " + quick + " --params " + params + " --recording " + (dir / "rec.csv").string() + " --out " + (dir / "diag").string();
    o = cli(diagnose);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    auto j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    REQUIRE(j["verdict"]["missing_physics"] == "bond_softening");
    const std::string evidence = j["verdict"]["evidence"].get<std::string>();
    CHECK(evidence.find("caution: its ΔBIC") != std::string::npos);
    CHECK(evidence.find("on its centre is not beyond what a specimen difference alone gives it") != std::string::npos);
    CHECK(evidence.find("confirmed by the full simulation") != std::string::npos);
    double own = 0, worst = 0, across_centres = 0;
    std::size_t rows_with_nulls = 0;
    for (const auto& c : j["candidates"]) {
        if (!c.contains("delta_bic_specimen_nulls")) continue;
        ++rows_with_nulls;  // the winner's row only
        CHECK(c["name"] == "bond_softening");
        REQUIRE(c["delta_bic_specimen_nulls"].size() == 4);  // one per other specimen
        own = c["delta_bic_at_own_centre"].get<double>();  // the nulls' frame: the winner's own centre
        across_centres = c["delta_bic"].get<double>();
        for (const auto& v : c["delta_bic_specimen_nulls"]) worst = std::min(worst, v.get<double>());
    }
    CHECK(rows_with_nulls == 1);
    // the caution's condition, from the json's own numbers (no re-weighting on this recording)
    CHECK(own >= worst - 10);
    // and the caution quotes the winner's gain on its own centre (measured -99.6), not the verdict's
    // ΔBIC over the unaugmented refit's centre (-36.3): the frame the nulls are measured in
    {
        const std::string quoted = "caution: its ΔBIC ";
        const std::size_t at = evidence.find(quoted);
        REQUIRE(at != std::string::npos);
        const double printed = std::stod(evidence.substr(at + quoted.size()));
        CHECK(std::abs(printed - own) < 0.051);  // printed to one decimal
        CHECK(std::abs(printed - across_centres) > 10);  // the two frames differ here, so the check can fail
    }
    o = cli(diagnose + " --specimen-null-rule");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.out.find(" 0 simulated") != std::string::npos);  // every simulation read back
    j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    CHECK(j["verdict"]["missing_physics"] == "none");
    CHECK(j["verdict"]["evidence"].get<std::string>().find("bond_softening won the fits, but its ΔBIC") == 0);
}

// The command's own switches reach the diagnosis: --curvature-intervals leaves the winner's interval
// to the curvature of chi-square, and --no-rerun skips the full after-simulation (its NRMSE absent).
// One candidate only, to keep it short (~10 s).
TEST_CASE("diagnose --curvature-intervals --no-rerun: the interval's method and no full after-run") {
    const fs::path dir = scratch("diagnose_dem_switches");
    const std::string rec = src + "/examples/rice_straw/recordings/compliance_240.csv";
    const std::string base = "diagnose --config " + quick + " --params " + params + " --recording " + rec + " --candidates machine_compliance";
    auto o = cli(base + " --curvature-intervals --no-rerun --out " + (dir / "a").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "a" / "diagnosis.json"));
    REQUIRE(j["verdict"]["missing_physics"] == "machine_compliance");
    CHECK(j["verdict"]["parameters"][0]["ci95_method"] == "curvature");
    CHECK_FALSE(j["recordings"][0].contains("nrmse_after_full_simulation"));
    // run again into the same directory: every simulation read back from a/simulations, none
    // simulated, the same diagnosis (diagnose/simulation_store.hpp)
    const auto first = o.out;
    REQUIRE(first.find(" read back from an earlier run, ") != std::string::npos);
    CHECK(first.find(": 0 read back from an earlier run, ") != std::string::npos);
    o = cli(base + " --curvature-intervals --no-rerun --out " + (dir / "a").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK(o.out.find(" 0 simulated") != std::string::npos);
    CHECK(o.out.find(": 0 read back") == std::string::npos);
    auto again = nlohmann::json::parse(slurp(dir / "a" / "diagnosis.json")), once = j;
    for (auto* x : {&again, &once}) {  // without the runs' times
        x->erase("wall_s");
        x->erase("simulations");
    }
    CHECK(again.dump() == once.dump());
    o = cli(base + " --grid-refinements -1 --out " + (dir / "b").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--grid-refinements") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "b"));
}

TEST_CASE("diagnose: a parameter set from another material or config is refused, nothing written") {
    const fs::path dir = scratch("diagnose_dem_bad");
    const std::string rec = src + "/examples/rice_straw/recordings/compliance_240.csv";
    // a factor outside the config's range (a soil aggregate's stiffness, say)
    std::string text = slurp(params);
    const auto at = text.find("3.092e10");
    REQUIRE(at != std::string::npos);
    std::ofstream(dir / "other.toml") << text.replace(at, 8, "9.5e11");
    auto o = cli("diagnose --config " + quick + " --params " + (dir / "other.toml").string() + " --recording " + rec + " --out " + (dir / "a").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("other.toml:3: 'bonds.normal_stiffness_N_m3' = 9.5e+11 lies more than a decade outside the config's range") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(dir / "a" / "diagnosis.json"));
    // just outside it, where calibrate run's steepest path may end (examples/soil_aggregate's
    // strength): read, with a note; the refusal is the bad --range's, checked after the set
    text = slurp(params);
    std::ofstream(dir / "steepest.toml") << text.replace(text.find("3.092e10"), 8, "9.5e10");
    o = cli("diagnose --config " + quick + " --params " + (dir / "steepest.toml").string() + " --recording " + rec +
            " --range machine_compliance.compliance=0:0.2 --out " + (dir / "s").string());
    CHECK(o.err.find("calibrate: note: " + (dir / "steepest.toml").string() +
                     ":3: 'bonds.normal_stiffness_N_m3' = 9.5e+10 lies outside the config's range [1e+10, 9e+10] N/m3, where a calibration's "
                     "steepest path may end: simulated as given") != std::string::npos);
    CHECK(o.err.find("machine_compliance has no parameter 'compliance'") != std::string::npos);
    // a key that is neither a factor nor a fixed key of the config
    std::ofstream(dir / "unknown.toml") << slurp(params) << "bonds.poisson = 0.3\n";
    o = cli("diagnose --config " + quick + " --params " + (dir / "unknown.toml").string() + " --recording " + rec + " --out " + (dir / "b").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("neither a factor nor a fixed key") != std::string::npos);
    // a factor missing
    std::ofstream(dir / "short.toml") << "bonds.radius_mm = 0.5\n";
    o = cli("diagnose --config " + quick + " --params " + (dir / "short.toml").string() + " --recording " + rec + " --out " + (dir / "c").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("no value for the factor") != std::string::npos);
    // the calibrated-parameters header of another config
    std::ofstream(dir / "header.toml") << "# Calibrated parameters: soil aggregate (peak_force_N)\n" << slurp(params);
    o = cli("diagnose --config " + quick + " --params " + (dir / "header.toml").string() + " --recording " + rec + " --out " + (dir / "d").string());
    CHECK(o.exit_code != 0);
    CHECK_FALSE(fs::exists(dir / "d" / "diagnosis.json"));
}
#endif

TEST_CASE("diagnose: a run's parameters.toml with a fixed vector is read, and a bad --range is refused before anything is written") {
    const fs::path dir = scratch("diagnose_dem_range");
    const std::string rec = src + "/examples/rice_straw/recordings/compliance_240.csv";
    // `calibrate run quick.toml` writes its [fixed] keys with the factors, the blade's centre a vector
    std::ofstream(dir / "run_params.toml") << slurp(params) << "walls.blade.center_mm = [ 4.0, 0.0, 8.0 ]\n";
    const std::string base = "diagnose --config " + quick + " --params " + (dir / "run_params.toml").string() + " --recording " + rec;
    auto o = cli(base + " --range machine_compliance.compliance=0:0.2 --out " + (dir / "a").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--range machine_compliance.compliance=0:0.2: range 'machine_compliance.compliance': machine_compliance has no parameter "
                     "'compliance' (its parameters: compliance_mm_per_N)") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "a"));
    o = cli(base + " --range machine_compliance.compliance_mm_per_N=0-0.2 --out " + (dir / "b").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--range 'machine_compliance.compliance_mm_per_N=0-0.2': expected CANDIDATE.PARAMETER=LOW:HIGH") != std::string::npos);
    o = cli(base + " --range machine_compliance.compliance_mm_per_N=0:0.2 --range machine_compliance.compliance_mm_per_N=0:0.3 --out " +
            (dir / "c").string());
    CHECK(o.err.find("is given twice") != std::string::npos);
    // the config's range is named by its file and line
    std::string config = slurp(quick);
    const auto at = config.find("scenario = \"shear.toml\"");
    REQUIRE(at != std::string::npos);
    config.replace(at, 23, "scenario = \"" + src + "/examples/rice_straw/shear.toml\"");
    config += "\n[diagnose.ranges.seating_offset]\ntoe_force_N = [0, 40]\n";
    const fs::path own = dir / "range_quick.toml";
    std::ofstream(own) << config;
    o = cli("diagnose --config " + own.string() + " --params " + (dir / "run_params.toml").string() + " --recording " + rec + " --out " +
            (dir / "d").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("range_quick.toml:" + std::to_string(std::count(config.begin(), config.end(), '\n')) +
                     ": range 'seating_offset.toe_force_N': the low end 0 N is not physical: it must be above 0") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "d"));
}

// A diagnosis's corrected parameters.toml given back to --params: the config's [fixed] keys in it as
// the run's set wrote them, to the digit (they were rewritten to 8 digits, and a fixed value of more
// was then refused as "another config"), and the corrected factors accepted; the bond-law physics a
// diagnosis writes into it refused with what the file is and what to give instead.
TEST_CASE("diagnose: its own corrected parameter set given back to --params") {
    const fs::path dir = scratch("diagnose_dem_roundtrip");
    const std::string rec = src + "/examples/rice_straw/recordings/compliance_240.csv";
    std::string config = slurp(quick);
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"scenario = \"shear.toml\"", "scenario = \"" + src + "/examples/rice_straw/shear.toml\""},
                                   {"\"particles.jitter_fraction\" = 0.05",
                                    "\"particles.jitter_fraction\" = 0.0512345678901\n\"bonds.tangential_stiffness_N_m3\" = 4.452e10"},
                                   // a stiffness the config fixes rather than varies: not scaled with the factors
                                   {"[[factor]]\nname = \"tangential_bond_stiffness\"\nkey = \"bonds.tangential_stiffness_N_m3\"\nunit = \"N/m3\"\nlow = 1e10\nhigh = 9e10\n\n",
                                    ""}}) {
        const auto at = config.find(from);
        REQUIRE(at != std::string::npos);
        config.replace(at, from.size(), to);
    }
    const fs::path own = dir / "digits_quick.toml";
    std::ofstream(own) << config;
    // as calibrate run writes its set: the factors, then the fixed keys
    std::ofstream(dir / "run_params.toml") << slurp(params) << "particles.jitter_fraction = 0.0512345678901\n";
    auto o = cli("diagnose --config " + own.string() + " --params " + (dir / "run_params.toml").string() + " --recording " + rec +
                 " --candidates machine_compliance --curvature-intervals --no-rerun --out " + (dir / "a").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string corrected = slurp(dir / "a" / "parameters.toml");
    CHECK(corrected.find("\nparticles.jitter_fraction = 0.0512345678901\n") != std::string::npos);
    CHECK(corrected.find("\nbonds.tangential_stiffness_N_m3 = 44520000000\n") != std::string::npos);
    // while the factors moved (the compliance's refit scales them): the check above can fail
    CHECK(corrected.find("\nbonds.normal_stiffness_N_m3 = 30920000000\n") == std::string::npos);
    // given back, it is read: the refusal is the bad --range's, checked after the parameter set
    o = cli("diagnose --config " + own.string() + " --params " + (dir / "a" / "parameters.toml").string() + " --recording " + rec +
            " --range machine_compliance.compliance=0:0.2 --out " + (dir / "b").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("machine_compliance has no parameter 'compliance'") != std::string::npos);
    // with a bond-law winner's physics in it, on the line after the set's
    const std::string text = slurp(params);
    std::ofstream(dir / "softened.toml") << "# Corrected parameters: rice straw shear (quick) — calibrate diagnose (force scale 1, displacement scale 1)\n"
                                         << slurp(params) << "bonds.softening_ratio = 1.2\n";
    o = cli("diagnose --config " + quick + " --params " + (dir / "softened.toml").string() + " --recording " + rec + " --out " + (dir / "c").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("softened.toml:" + std::to_string(std::count(text.begin(), text.end(), '\n') + 2) +
                     ": 'bonds.softening_ratio' is physics a diagnosis added (this is calibrate diagnose's corrected set)") != std::string::npos);
    CHECK(o.err.find("fix the key in the config's [fixed] table") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "c"));
}

// The config's [diagnose] candidates are what a diagnosis tests without --candidates (a platen
// test lists no blade friction); an unknown name is refused at its line, also under --candidates.
TEST_CASE("diagnose: the config's [diagnose] candidates are the default, an unknown one named where it was given") {
    const fs::path dir = scratch("diagnose_dem_config_candidates");
    const std::string rec = src + "/examples/rice_straw/recordings/compliance_240.csv";
    std::string config = slurp(quick);
    const std::string from = "scenario = \"shear.toml\"";
    REQUIRE(config.find(from) != std::string::npos);
    config.replace(config.find(from), from.size(), "scenario = \"" + src + "/examples/rice_straw/shear.toml\"");
    const std::size_t line = static_cast<std::size_t>(std::count(config.begin(), config.end(), '\n')) + 3;
    std::ofstream(dir / "one.toml") << config << "\n[diagnose]\ncandidates = [\"machine_compliance\"]\n";
    auto o = cli("diagnose --config " + (dir / "one.toml").string() + " --params " + params + " --recording " + rec +
                 " --curvature-intervals --no-rerun --out " + (dir / "a").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "a" / "diagnosis.json"));
    REQUIRE(j["candidates"].size() == 1);
    CHECK(j["candidates"][0]["name"] == "machine_compliance");
    CHECK(j["verdict"]["missing_physics"] == "machine_compliance");
    std::ofstream(dir / "bad.toml") << config << "\n[diagnose]\ncandidates = [\"machine_compliance\", \"platen_friction\"]\n";
    for (const std::string& extra : {std::string(), std::string(" --candidates machine_compliance")}) {
        o = cli("diagnose --config " + (dir / "bad.toml").string() + " --params " + params + " --recording " + rec + extra + " --out " +
                (dir / "b").string());
        CHECK(o.exit_code != 0);
        CHECK(o.err.find((dir / "bad.toml").string() + ":" + std::to_string(line) +
                         ": key 'diagnose.candidates': unknown candidate 'platen_friction' (known: machine_compliance, ") != std::string::npos);
        CHECK_FALSE(fs::exists(dir / "b"));
    }
}

TEST_CASE("diagnose: a recording with compression negative is refused with the --negate to pass, nothing written") {
    const fs::path dir = scratch("diagnose_dem_negative");
    // compliance_240.csv as a machine that counts compression negative writes it: each data cell
    // of Extension and Load with its sign reversed as text (exact), the preamble and units kept
    std::istringstream in(slurp(src + "/examples/rice_straw/recordings/compliance_240.csv"));
    std::ofstream out(dir / "negative.csv");
    auto flip = [](const std::string& v) { return v[0] == '-' ? v.substr(1) : "-" + v; };
    for (std::string line; std::getline(in, line);) {
        const auto c1 = line.find(','), c2 = line.rfind(',');
        if (line[0] == '#' || c1 == std::string::npos || !std::isdigit(static_cast<unsigned char>(line[0]))) {
            out << line << "\n";
            continue;
        }
        out << line.substr(0, c1) << ',' << flip(line.substr(c1 + 1, c2 - c1 - 1)) << ',' << flip(line.substr(c2 + 1)) << "\n";
    }
    out.close();
    const std::string base = "diagnose --config " + quick + " --params " + params + " --recording " + (dir / "negative.csv").string();
    auto o = cli(base + " --out " + (dir / "a").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("negative.csv: the displacement does not advance") != std::string::npos);
    CHECK(o.err.find("pass --negate force,displacement") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "a"));
    o = cli(base + " --negate displacement --out " + (dir / "b").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("pass --negate force") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "b"));
    o = cli(base + " --negate torque --out " + (dir / "c").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--negate 'torque': unknown role") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "c"));
    // the recordings' decimal mark and delimiter, when given, are checked too
    o = cli(base + " --decimal ,, --out " + (dir / "d").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--decimal ',,': expected ',' or '.'") != std::string::npos);
    o = cli(base + " --delimiter '|' --out " + (dir / "e").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("delimiter must be ',', ';' or tab") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "e"));
}

TEST_CASE("synthesize-recording: bad input is one line naming the cause, and no recording is written") {
    const fs::path dir = scratch("synth_bad");
    std::ofstream(dir / "curve.csv") << "time_s,displacement_mm,force_N\n0,0,0\n0.25,1,10\n0.5,2,4\n";
    std::ofstream(dir / "nocol.csv") << "time_s,travel_mm,force_N\n0,0,0\n";
    const std::string out = " --out " + (dir / "r.csv").string();
    // each bad input: a non-zero exit and the cause named
    auto refused = [&](const std::string& curve, const std::string& args, const std::string& message) {
        CAPTURE(args);
        const auto r = cli("synthesize-recording --curve " + (dir / curve).string() + args + out);
        CHECK(r.exit_code != 0);
        CHECK(r.err.find(message) != std::string::npos);
    };
    refused("nocol.csv", " --speed 240", "no column 'displacement_mm'");
    refused("curve.csv", " --speed 240 --effect bond_softening=1", "a bond-law effect; simulate it instead");
    refused("curve.csv", " --speed 240 --effect seating_offset=0.2", "2 parameter(s) expected, got 1");
    refused("curve.csv", " --speed 240 --effect gravity=1", "unknown candidate 'gravity'");
    refused("curve.csv", " --speed 240 --effect machine_compliance=abc", "'abc' is not a number");
    refused("curve.csv", " --speed 240 --effect machine_compliance", "expected NAME=P1[,P2]");
    CHECK_FALSE(fs::exists(dir / "r.csv"));
    // and a good one: labelled, with the declared speed, the effect named in its header
    auto o = cli("synthesize-recording --curve " + (dir / "curve.csv").string() + " --speed 240 --effect blade_friction=0.1 --seed 2" + out);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string r = slurp(dir / "r.csv");
    CHECK(r.find("SYNTHETIC") != std::string::npos);
    CHECK(r.find("# speed: 240 mm/min") != std::string::npos);
    CHECK(r.find("blade_friction=0.1 concealed") != std::string::npos);
}

TEST_CASE("diagnose --specimens: other packings through the config's seed key give the model's specimen scatter") {
    const fs::path dir = scratch("diagnose_dem_specimens");
    const std::string rec = src + "/examples/rice_straw/recordings/null_240.csv";
    // the count and the rule from the config's [diagnose] (quick.toml with its scenario's path made absolute)
    std::string config = slurp(quick);
    const std::string scenario = "scenario = \"shear.toml\"";
    REQUIRE(config.find(scenario) != std::string::npos);
    config.replace(config.find(scenario), scenario.size(), "scenario = \"" + src + "/examples/rice_straw/shear.toml\"");
    std::ofstream(dir / "quick_specimens.toml") << config << "\n[diagnose]\nspecimens = 2\nspecimen_null_rule = true\n";
    const std::string with_count = (dir / "quick_specimens.toml").string();
    auto o = cli("diagnose --config " + with_count + " --params " + params + " --recording " + rec + " --no-rerun --out " + (dir / "diag").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const auto j = nlohmann::json::parse(slurp(dir / "diag" / "diagnosis.json"));
    CHECK(j["verdict"]["missing_physics"] == "none");
    auto noted = [](const nlohmann::json& diagnosis, const std::string& text) {
        for (const auto& n : diagnosis["notes"])
            if (n.get<std::string>().find(text) == 0) return true;
        return false;
    };
    CHECK(noted(j, "specimen scatter: 2 other specimen(s) simulated per speed"));
    // --specimens wins over the config's count, and --no-specimen-nulls drops its rule, saying so (a
    // quick run: one candidate, no re-centring, curvature intervals)
    o = cli("diagnose --config " + with_count + " --params " + params + " --recording " + rec +
            " --specimens 1 --no-specimen-nulls --no-rerun --candidates machine_compliance --recentre-rounds 0 --grid-refinements 0 "
            "--curvature-intervals --out " + (dir / "diag1").string());
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    CHECK_MESSAGE(o.err.find("[diagnose] specimen_null_rule is not applied: --no-specimen-nulls skips the check it acts on") != std::string::npos,
                  o.err);
    CHECK(noted(nlohmann::json::parse(slurp(dir / "diag1" / "diagnosis.json")), "specimen scatter: 1 other specimen(s) simulated per speed"));
    // quick.toml: noise.seed_key = particles.seed with a 5 % lattice jitter; other packings scatter by a
    // few per cent of the ~30 N peak (the calibration's packing CV is ~3 %)
    const double s = j["recordings"][0]["specimen_scatter_rms_N"].get<double>();
    CHECK(s > 0.1);
    CHECK(s < 6.0);
    o = cli("diagnose --config " + quick + " --params " + params + " --recording " + rec + " --specimens -1 --out " + (dir / "bad").string());
    CHECK(o.exit_code != 0);
    CHECK_FALSE(fs::exists(dir / "bad" / "diagnosis.json"));
    o = cli("diagnose --config " + quick + " --params " + params + " --recording " + rec + " --recentre-rounds -1 --out " + (dir / "bad2").string());
    CHECK(o.exit_code != 0);
    CHECK(o.err.find("--recentre-rounds") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "bad2" / "diagnosis.json"));
}
