// The candidate registry, the measurement-chain physics against closed forms, the diagnosis on the
// fibre-bundle stand-in (a small concealed-effect benchmark) and the bad inputs found at diagnosis.
#include "diagnose/align.hpp"
#include "diagnose/bundle.hpp"
#include "diagnose/candidates.hpp"
#include "diagnose/diagnose.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <numbers>
#include <random>
#include <set>
#include <string>

using namespace diagnose;

TEST_CASE("registry: six candidates with ranges that hold their defaults") {
    std::set<std::string> names;
    for (const auto& c : registry()) {
        names.insert(c.name);
        CHECK(!c.description.empty());
        CHECK(!c.signature.empty());
        REQUIRE(!c.parameters.empty());
        for (const auto& p : c.parameters) {
            CHECK(p.low < p.high);
            CHECK(p.default_value >= p.low);
            CHECK(p.default_value <= p.high);
            CHECK(!p.unit.empty());
        }
    }
    CHECK(names == std::set<std::string>{"machine_compliance", "seating_offset", "blade_friction", "rate_dependence", "bond_softening",
                                         "strength_heterogeneity"});
    CHECK_THROWS_WITH_AS(candidate("gravity"), doctest::Contains("unknown candidate 'gravity'"), std::invalid_argument);
}

TEST_CASE("the toe force's range follows the recorded peak, a material's own scale (upper_bound)") {
    const ParameterSpec& toe_force = candidate("seating_offset").parameters.at(1);
    REQUIRE(toe_force.name == "toe_force_N");
    CHECK(upper_bound(toe_force, 30.0) == doctest::Approx(7.5).epsilon(1e-12));  // rice straw: a quarter of its ~30 N peak
    // a 120 N soybean seed (helper-51's walk-through): a quarter of its peak, 30 N, not the 20 N that
    // capped its seating fit before
    CHECK(upper_bound(toe_force, 120.0) == doctest::Approx(30.0).epsilon(1e-12));
    CHECK(upper_bound(toe_force, 0.0) == toe_force.high);     // no peak known: the registry's
    CHECK(upper_bound(toe_force, 0.1) == toe_force.low);      // never below the floor
    const ParameterSpec& compliance = candidate("machine_compliance").parameters.at(0);
    CHECK(upper_bound(compliance, 120.0) == compliance.high);  // no per-peak bound
}

TEST_CASE("registry_with: a material's own ranges in place of rice straw's, each bad one refused by where it was given") {
    const auto lib = registry_with({{"machine_compliance", "compliance_mm_per_N", 0.01, 0.2, "C.toml:40"},
                                    {"seating_offset", "toe_force_N", 1.0, 500.0, "--range"}});
    auto find = [&](const std::string& name) -> const Candidate& {
        return *std::find_if(lib.begin(), lib.end(), [&](const Candidate& c) { return c.name == name; });
    };
    const ParameterSpec& c = find("machine_compliance").parameters[0];
    CHECK(c.low == 0.01);
    CHECK(c.high == 0.2);
    CHECK(c.default_value == 0.01);  // the registry's 0.005 moved inside the range
    const ParameterSpec& toe_force = find("seating_offset").parameters[1];
    CHECK(toe_force.high == 500.0);
    CHECK(toe_force.high_per_peak == 0);  // the range as given: no cap by the peak
    CHECK(toe_force.default_value == 2.0);
    CHECK(find("blade_friction").parameters[0].high == candidate("blade_friction").parameters[0].high);  // the others as registered
    CHECK(candidate("machine_compliance").parameters[0].high == 0.05);  // the registry itself unchanged
    auto error = [](RangeOverride r) {
        try {
            registry_with({r});
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK(error({"machine_complience", "compliance_mm_per_N", 0, 1, "C.toml:7"}).starts_with("C.toml:7: range 'machine_complience.compliance_mm_per_N': no candidate"));
    CHECK(error({"machine_compliance", "compliance", 0, 1, "C.toml:7"}).find("machine_compliance has no parameter 'compliance' (its parameters: compliance_mm_per_N)") != std::string::npos);
    CHECK(error({"machine_compliance", "compliance_mm_per_N", 0.2, 0.1, "x"}).find("[0.2, 0.1] is not a range") != std::string::npos);
    CHECK(error({"machine_compliance", "compliance_mm_per_N", -0.1, 0.1, "x"}).find("the low end -0.1 mm/N is not physical: it must be at least 0") != std::string::npos);
    CHECK(error({"seating_offset", "toe_force_N", 0, 10, "x"}).find("it must be above 0") != std::string::npos);
    CHECK_THROWS_WITH_AS(registry_with({{"blade_friction", "friction_coefficient", 0, 1, "a"}, {"blade_friction", "friction_coefficient", 0, 2, "b"}}),
                         doctest::Contains("b: range 'blade_friction.friction_coefficient': given twice"), std::invalid_argument);
    Options o;
    o.ranges = {{"machine_compliance", "compliance", 0, 1, "C.toml:7"}};
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("C.toml:7: range 'machine_compliance.compliance'"), RecordingError);
}

TEST_CASE("machine compliance on a linear specimen: apparent stiffness k / (1 + k C)") {
    CurveXY c;
    for (int i = 0; i <= 100; ++i) c.x_mm.push_back(i * 0.01), c.force_N.push_back(20.0 * i * 0.01);
    const double C = 0.01;
    candidate("machine_compliance").apply(c, &C, 4.0);
    // series springs, exact: 20 / (1 + 20 * 0.01) = 16.6667 N/mm; the transform is exact up to
    // rounding on the curve's own cells, up to the mapped travel's end (1.2 mm)
    REQUIRE(c.x_mm.size() > 110);
    for (std::size_t i = 1; i < c.x_mm.size() && c.x_mm[i] < 1.2 - 1e-9; ++i)
        CHECK(c.force_N[i] / c.x_mm[i] == doctest::Approx(20.0 / 1.2).epsilon(1e-12));
}

TEST_CASE("a series element of zero returns a simulated curve unchanged, to the last bit") {
    // the augmented model must contain the unaugmented one exactly, or a candidate gains a fit at
    // zero magnitude; the stand-in's curve has bond-break drops, the case a cell-mean rule could touch
    BundleParams t;
    const dem::Curve sim = bundle_curve(t, 240);
    CurveXY c{sim.displacement_mm, sim.force_N};
    const double zero[2] = {0.0, 2.0};
    candidate("machine_compliance").apply(c, zero, 240);
    CHECK(c.x_mm == sim.displacement_mm);
    CHECK(c.force_N == sim.force_N);
    CurveXY s{sim.displacement_mm, sim.force_N};
    candidate("seating_offset").apply(s, zero, 240);
    CHECK(s.force_N == sim.force_N);
}

TEST_CASE("a compliance's snap-back as a cell-averaged recording of the same physics shows it (benchmark seed 52, case 5)") {
    // Independent computation: the stand-in with the compliance in its own chain, on its fine
    // 0.005 mm curve before its cell means (diagnose/bundle.cpp), against the candidate applied to
    // the cell-mean curve without it. The true parameters of that case (stiffness 30.79 N/mm, break
    // 1.74 mm, contact 63.36 N/mm^1.5, 0.03304 mm/N) snap back at 3.63 mm: the plain series element
    // puts a vertical step there, up to 15 N from the recording within 0.02 mm.
    BundleParams t;
    t.stiffness_N_mm = 30.79, t.break_mm = 1.74, t.contact_N_mm15 = 63.36, t.compliance_mm_per_N = 0.03304;
    const dem::Curve truth = bundle_curve(t, 240);
    BundleParams without = t;
    without.compliance_mm_per_N = 0;
    const dem::Curve sim = bundle_curve(without, 240);
    const double C = t.compliance_mm_per_N;
    CurveXY cells{sim.displacement_mm, sim.force_N}, plain = cells;
    candidate("machine_compliance").apply(cells, &C, 240);
    series_element(plain, [C](double f) { return C * std::max(0.0, f); });
    auto worst = [&](const CurveXY& m) {
        double w = 0;
        for (double x = 3.5; x < 3.8; x += 0.0005)
            w = std::max(w, std::abs(interpolate(truth.displacement_mm, truth.force_N, {x})[0] - interpolate(m.x_mm, m.force_N, {x})[0]));
        return w;
    };
    CHECK(worst(plain) > 10.0);  // the step the cell means replace
    CHECK(worst(cells) < 2.5);   // measured 1.88 N, against a 35 N drop within one 0.01 mm cell
}

TEST_CASE("the compliance's curve is continuous through the onset of a snap-back") {
    // a linear rise to 30 N at 1 mm, then a linear drop at 40 N/mm: the travel collapses for
    // C >= 1/40 mm/N. Just below, the chain squeezes the drop's cells almost to nothing; just above,
    // they collapse. Both must give nearly the same curve, or the fit sees a step in its chi-square.
    CurveXY c;
    for (int i = 0; i <= 300; ++i) {
        const double x = i * 0.01;
        c.x_mm.push_back(x), c.force_N.push_back(x <= 1 ? 30 * x : std::max(0.0, 30 - 40 * (x - 1)));
    }
    CurveXY below = c, above = c;
    // 1e-7 apart: the drop itself moves by 30 N x 5e-9 mm/N, 0.0005 N in its cell's mean; a rule
    // that switched the cell means on at the collapse would jump by half the drop, 15 N
    const double Cb = 0.025 * (1 - 1e-7), Ca = 0.025 * (1 + 1e-7);
    candidate("machine_compliance").apply(below, &Cb, 4.0);
    candidate("machine_compliance").apply(above, &Ca, 4.0);
    double w = 0;
    for (double x = 0; x < 3.5; x += 0.001) w = std::max(w, std::abs(interpolate(below.x_mm, below.force_N, {x})[0] - interpolate(above.x_mm, above.force_N, {x})[0]));
    CHECK(w < 0.05);  // of a 30 N drop
}

TEST_CASE("blade friction adds mu times the largest force so far") {
    CurveXY c{{0, 1, 2, 3}, {0, 10, 4, 1}};
    const double mu = 0.2;
    candidate("blade_friction").apply(c, &mu, 4.0);
    CHECK(c.force_N[3] == doctest::Approx(1 + 0.2 * 10).epsilon(1e-15));
    CHECK(c.force_N[1] == doctest::Approx(12.0).epsilon(1e-15));
}

TEST_CASE("Weibull CV and its inverse") {
    // m = 1 is the exponential distribution: CV exactly 1
    CHECK(weibull_cv(1.0) == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(weibull_modulus_for_cv(weibull_cv(5.0)) == doctest::Approx(5.0).epsilon(1e-6));
}

// The small benchmark the issue asks the tests to run: one case per candidate, two null cases and
// three out-of-library cases, blind. The rules checked are the issue's: never a wrong name, never a
// name on a null case, `unexplained` (or `none`) outside the library.
static void check_small_benchmark(std::uint64_t seed) {
    BenchOptions o;
    o.per_candidate = 1;
    o.null_cases = 2;
    o.out_of_library = 3;
    o.quick = true;
    o.seed = seed;
    const BenchResult r = run_bench(o);
    MESSAGE(r.report());
    REQUIRE(r.cases.size() == 11);
    for (const auto& c : r.cases) {
        INFO(c.truth, " -> ", c.verdict);
        // A null case must get no candidate's name (issue target: "no name at all on the null
        // cases"); `unexplained` is not a name, though `none` is the ideal.
        if (c.truth == "none") CHECK((c.verdict == "none" || c.verdict == "unexplained"));
        else if (c.truth.rfind("out:", 0) == 0) CHECK((c.verdict == "unexplained" || c.verdict == "none"));
        else CHECK((c.verdict == c.truth || c.verdict == "unexplained" || c.verdict == "none"));  // a wrong name is worse than none
        if (c.verdict == c.truth && c.truth != "none") CHECK(c.nrmse_after < c.nrmse_before);
    }
}

TEST_CASE("small concealed-effect benchmark (seed 1): never a wrong name, never a name on null cases") {
    check_small_benchmark(1);
}

// Seed 5 once named blade_friction on a null case whose blade-contact stiffness was perturbed (the
// two-scale refit could not absorb it); the refit now moves the blade contact too (the stand-in's
// sensitivity) and corrects the baseline, so this seed holds the rules as well.
TEST_CASE("small concealed-effect benchmark (seed 5): never a wrong name, never a name on null cases") {
    check_small_benchmark(5);
}

// Case 1 of the benchmark's seed 1: a small compliance (0.0111 mm/N) with the base parameters 7 %
// off, two recordings at 376 Hz. The compliance trades off against the displacement scale along a
// narrow valley, and subplex used to spend its evaluations before it converged there: 0.00762 mm/N
// (-32 %), 2 windows left. With the polish (restarts from the optimum) the fit reaches 0.0105
// (-6 %), no window left. The bound of 15 % sits between the two.
TEST_CASE("the fit converges along the compliance / displacement-scale valley (benchmark seed 1, case 1)") {
    BenchOptions o;
    o.seed = 1;
    o.only_case = 1;
    const BenchResult r = run_bench(o);
    REQUIRE(r.cases.size() == 1);
    const BenchCase& c = r.cases[0];
    REQUIRE(c.truth == "machine_compliance");
    CHECK(c.verdict == "machine_compliance");
    CHECK(c.magnitude_true == doctest::Approx(0.01113).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.15).scale(0));
}

/// One case of a benchmark seed, with the defaults.
static BenchOptions one_case(std::uint64_t seed, int only_case) {
    BenchOptions o;
    o.seed = seed;
    o.only_case = only_case;
    return o;
}

/// One case of a benchmark seed with the fits by similarity alone (no re-centring) and no prior on
/// the calibrated parameters: the state some rules were pinned in, which the defaults no longer reach.
static BenchOptions similarity_only(std::uint64_t seed, int only_case) {
    BenchOptions o = one_case(seed, only_case);
    o.calibrated_sd = 0;
    o.recentre_rounds = 0;
    return o;
}

// Case 2 of the benchmark's seed 3: a compliance of 0.0283 mm/N, two recordings at 46 Hz. The fit's
// similarity around its centre puts the optimum at 0.0215 mm/N (-24 %), with a curvature interval of
// [0.0209, 0.0222] that misses the truth. Simulated again along the profile, the minimum lies at
// 0.0250 (-11.7 %; chi-square 265.7) and the profile's interval [0.0227, 0.0321] holds the truth.
// (With one start per profiled value and no further re-centring it was 0.0296, +5 %, at chi-square
// 266.8: the profile is flat over the interval, so the estimate is held to the 20 %, not to
// the noise's wander inside it.) Both are checked, the first with the profile off, so the test fails
// if the profile stops moving the estimate.
// Measured on the fits by similarity alone (no re-centring) and without the calibrated parameters'
// prior, where this case shows what the profile does: -12.7 % with it, -24.7 % without (as above).
// The default fits reach -12.6 % before the profile, so there the profile has nothing to move.
TEST_CASE("the winner's magnitude and interval from the profile on simulated curves (benchmark seed 3, case 2)") {
    BenchOptions o = similarity_only(3, 2);
    const BenchCase with = run_bench(o).cases.at(0);
    o.curvature_intervals = true;
    const BenchCase without = run_bench(o).cases.at(0);
    for (const BenchCase* c : {&with, &without}) {
        REQUIRE(c->truth == "machine_compliance");
        CHECK(c->verdict == "machine_compliance");
        CHECK(c->magnitude_true == doctest::Approx(0.02831).epsilon(0.001).scale(0));  // the case as the full run draws it
    }
    CHECK(with.magnitude_found == doctest::Approx(with.magnitude_true).epsilon(0.20).scale(0));
    CHECK(with.magnitude_ci_low <= with.magnitude_true);
    CHECK(with.magnitude_ci_high >= with.magnitude_true);
    CHECK(with.magnitude_ci_low <= with.magnitude_found);
    CHECK(with.magnitude_ci_high >= with.magnitude_found);
    CHECK(std::abs(without.magnitude_found / without.magnitude_true - 1) > 0.15);  // the similarity's optimum, measured at -24 %
}

/// One case of a benchmark seed, diagnosed as in the seed's full run with the default options.
static BenchCase bench_case(std::uint64_t seed, int only_case) { return run_bench(one_case(seed, only_case)).cases.at(0); }

// Case 13 of the benchmark's seed 3: a blade friction of 0.2331, two recordings at 91 Hz. The fit's
// value 0.2320 lies outside the profile's interval, whose minimum is at 0.2413; but the full
// simulation there fits worse (chi-square 954.0 against 934.1 at the fit's value), so the move is not
// kept (docs/DIAGNOSE.md, "the move is verified"). Without that check the estimate would be 0.2413.
// (Until the stand-in's output was anti-aliased this was seed 1, case 7, a seating that is no longer
// named.) Fitted from the detected onset on, as when this was found: with the pre-contact samples
// (the default; docs/DIAGNOSE.md, Fitting) the fit ends at 0.2379, inside its profile's interval
// [0.2332, 0.2435], and there is no move to check.
TEST_CASE("a profile move that the full simulation does not confirm is not kept (benchmark seed 3, case 13)") {
    namespace fs = std::filesystem;
    const auto text = [](const fs::path& f) {
        std::ifstream in(f);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    BenchOptions o = one_case(3, 13);
    o.pre_contact_span = 0;
    const fs::path dir = fs::temp_directory_path() / ("demcal_test_profile_not_kept_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    o.out_dir = dir.string();
    const BenchCase c = run_bench(o).cases.at(0);
    REQUIRE(c.truth == "blade_friction");
    CHECK(c.verdict == "blade_friction");
    CHECK(c.magnitude_true == doctest::Approx(0.2331).epsilon(0.001).scale(0));   // the case as the full run draws it
    CHECK(c.magnitude_found == doctest::Approx(0.2320).epsilon(0.002).scale(0));  // the fit's value, not the profile's 0.2413
    CHECK(c.magnitude_ci_low <= c.magnitude_found);  // the interval still holds the estimate
    CHECK(c.magnitude_ci_high >= 0.2413);            // and the profile's minimum
    // the profile put its minimum beyond the threshold below the fit's value, the full simulations
    // put it above: the interval does not determine the magnitude (FittedParameter::contradicted)
    CHECK(c.profile_contradicted);
    // the verdict's own parameters say so too, as diagnosis.json and parameters.toml give them
    const auto j = nlohmann::json::parse(text(dir / "case13" / "diagnosis.json"));
    const auto& magnitude = j.at("verdict").at("parameters").at(0);
    REQUIRE(magnitude.at("name") == "friction_coefficient");
    CHECK(magnitude.at("ci95_contradicted").get<std::string>().rfind("the full simulation contradicts the profile", 0) == 0);
    CHECK(text(dir / "case13" / "parameters.toml").find("(not determined: the full simulation contradicts the profile") !=
          std::string::npos);
    fs::remove_all(dir);
}

// Case 4 of the benchmark's seed 21: a compliance of 0.02351 mm/N, one recording at 117 Hz with
// 2.7 % noise. Its profile is shallow along the compliance / displacement-scale valley: chi-square
// 289.6 at 0.0241, 287.1 at its minimum 0.0257, 293.1 at the fit's value 0.02868 (+22.0 %), threshold
// 4.58. The minimum's full simulation fits no better than the fit's value's (294.0 against 293.3), so
// by the minimum's rule the fit's value stands. The profile likelihood's mean
// (Options::magnitude_mean) weighs the whole shallow stretch: 0.02561 (+9.0 %), where the full
// simulation lies within the threshold of the fit's value's (294.5 against 293.3), so it is taken
// (docs/DIAGNOSE.md, "The winner's magnitude"). Fails if the mean is not taken, or taken without it.
// Those figures predate the baseline counted once; with it (2026-12-24) the fit's value is 0.02855
// (+21.5 %), the mean 0.02563 (+9.0 %), full simulations 292.4 there against 291.6, threshold 4.55.
TEST_CASE("on a flat profile the estimate is the profile likelihood's mean (benchmark seed 21, case 4)") {
    BenchOptions o = one_case(21, 4);
    o.magnitude_mean = true;
    const BenchCase mean = run_bench(o).cases.at(0);
    o.magnitude_mean = false;
    const BenchCase fit_value = run_bench(o).cases.at(0);
    for (const BenchCase* c : {&mean, &fit_value}) {
        REQUIRE(c->truth == "machine_compliance");
        CHECK(c->verdict == "machine_compliance");
        CHECK(c->magnitude_true == doctest::Approx(0.02351).epsilon(0.001).scale(0));  // the case as the full run draws it
        CHECK(c->magnitude_ci_low <= c->magnitude_found);
        CHECK(c->magnitude_ci_high >= c->magnitude_found);
    }
    CHECK(fit_value.magnitude_found > 1.2 * fit_value.magnitude_true);                          // measured +21.5 % (+22.0 % before)
    CHECK(mean.magnitude_found == doctest::Approx(mean.magnitude_true).epsilon(0.15).scale(0));  // measured +9.0 %
    // the mean lies inside the interval of the fit's value's profile: a weighted mean of it, not a new valley
    CHECK(mean.magnitude_found > fit_value.magnitude_ci_low);
    CHECK(mean.magnitude_found < fit_value.magnitude_found);
}

// Case 10 of the benchmark's seed 11: a seating of 0.636 mm, two recordings at 488 Hz. Every start of
// the seating's fit but the peak's carries the unaugmented refit's blade contact, which had taken up
// what the missing seating left, and the fit stalled there: chi-square 7292.8 with the contact 20 %
// softer and a toe force of 4.1 N, 9 windows left, `unexplained`. Restarted from that fit with the
// contact as calibrated (docs/DIAGNOSE.md, "Fitting"), it reaches the seating the recordings hold,
// named at 0.6286 (-1.2 %). Fails without the restart.
TEST_CASE("a candidate fit restarts from the calibrated contact (benchmark seed 11, case 10)") {
    const BenchCase c = bench_case(11, 10);
    REQUIRE(c.truth == "seating_offset");
    CHECK(c.magnitude_true == doctest::Approx(0.636).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(c.verdict == "seating_offset");
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.05).scale(0));
}

// Case 8 of the benchmark's seed 11: a seating of 0.624 mm (toe force 2.61 N), one recording at
// 146 Hz with 2.7 % noise. Fitted from the detected onset on, a toe 2.2 times as long with half the
// toe force fits as well (1.396 mm, +124 %, interval [0.459, 3]): the part of the toe below the
// noise lies before the onset, where nothing was compared. With the pre-contact samples in the fits
// (AlignOptions::pre_contact_span; docs/DIAGNOSE.md, Fitting), a model that carries force where the
// recording reads none pays for it, and the toe comes out within 20 %. Fails without them.
// (With the series elements' cells, measured_series_element: -19.0 % with them, +43.3 % without;
// before, -9.0 % and +124 %.)
TEST_CASE("the pre-contact samples hold a seating's toe (benchmark seed 11, case 8)") {
    BenchOptions o = one_case(11, 8);
    const BenchCase c = run_bench(o).cases.at(0);
    REQUIRE(c.truth == "seating_offset");
    CHECK(c.magnitude_true == doctest::Approx(0.6236).epsilon(0.001).scale(0));  // the case as the full run draws it
    REQUIRE(c.verdict == "seating_offset");
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.20).scale(0));  // issue: within 20 %
    o.pre_contact_span = 0;  // from the onset on: the long toe
    const BenchCase from_onset = run_bench(o).cases.at(0);
    REQUIRE(from_onset.verdict == "seating_offset");
    CHECK(from_onset.magnitude_found > 1.3 * c.magnitude_true);
}

// Case 37 of the benchmark's seed 31: outside the library, a load-cell drift (a force growing linearly
// with the displacement), two recordings at 33 Hz with 2.3 % noise. Blade friction took it up at
// ΔBIC -114.5, 108.7 ahead of the runner-up, with no window left and a lower leave-one-out chi-square
// (250.0 against 374.3), and was named. But the tail of its residual still slopes, by 0.42 N/mm at
// z 4.3 against the 4.0 a window needs, and no candidate of the library makes a slope there
// (docs/DIAGNOSE.md, verdict rules): `unexplained`. Fails without the tail-trend rule.
TEST_CASE("a trend left in the tail of the winner's residual is a mismatch from outside the library (benchmark seed 31, case 37)") {
    const BenchCase c = bench_case(31, 37);
    REQUIRE(c.truth == "out:drift");
    CHECK(c.verdict == "unexplained");
}

// Case 35 of the benchmark's seed 11 (a seed no rule was set on): a null, two recordings at 1.1 %
// noise. The unaugmented refit leaves no window and its chi-square is below its noise expectation,
// yet seating_offset gained ΔBIC -42.7 by fitting noise, and was named before the misfit rule
// (docs/DIAGNOSE.md, verdict rules). Fails without that rule.
TEST_CASE("no name where the unaugmented refit is at the noise level (benchmark seed 11, case 35)") {
    const BenchCase c = bench_case(11, 35);
    REQUIRE(c.truth == "none");
    CHECK(c.verdict == "none");
}

// Case 3 of the benchmark's seed 11: a compliance of 0.0260 mm/N, two recordings at 21 Hz. The fit
// puts the displacement scale at 0.77 and the compliance at 0.0382; profiled from that optimum alone,
// every value stayed in its valley, and the interval [0.0344, 0.0477] missed the truth. From three
// starts chosen after simulating (docs/DIAGNOSE.md, "three starts at each value") the profile finds
// the valley near the as-given scales: its minimum is at 0.0260. Fails with one start per value.
// Measured with each recording's own noise SD (BenchOptions::recording_noise): taken again from the
// refit's residual, one recording's SD falls from 0.632 to 0.584 N (the two at 0.745 of the truth on
// average), and the profile's minimum is at 0.0335 (+29 %, interval [0.0311, 0.0470]): the case then
// no longer shows what the starts do. Since the fits are re-centred at their own scales whatever
// their chi-square and held by the calibrated parameters' prior (the defaults), the case ends at
// +32.7 %, interval [0.0316, 0.0359], a loss documented in docs/DIAGNOSE.md; the profile's starts
// are checked here on the fits by similarity alone without the prior (measured: -1.3 %, interval
// [0.0179, 0.0343]; one start per value was last measured on the version before these options).
// And from the detected onset on (docs/DIAGNOSE.md, Fitting), as then: with the pre-contact samples
// this variant ends at 0.0317 (+22 %), the default at 0.0337 (+29.6 %). With the series elements'
// cells (measured_series_element) this variant is at 0.02585 (-0.6 %, interval [0.0254, 0.0305]);
// it needs the held-out onset refitted from several starts (Diagnoser::cv_error): from the fold's
// onset alone a 21 Hz sample stayed on the drop, the leave-one-out check failed and the verdict
// was `unexplained`.
TEST_CASE("the profile's starts reach the simulator's valley (benchmark seed 11, case 3)") {
    BenchOptions o = similarity_only(11, 3);
    o.recording_noise = true;
    o.pre_contact_span = 0;
    const BenchCase c = run_bench(o).cases.at(0);
    REQUIRE(c.truth == "machine_compliance");
    CHECK(c.verdict == "machine_compliance");
    CHECK(c.magnitude_true == doctest::Approx(0.02599).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.10).scale(0));
    CHECK(c.magnitude_ci_low <= c.magnitude_true);
    CHECK(c.magnitude_ci_high >= c.magnitude_true);
}

// Case 4 of the benchmark's seed 1: a compliance of 0.01168 mm/N, two recordings at 346 Hz. The fit
// sits at 0.01437 (+23 %) along the compliance / displacement-scale valley; a profile value's refit
// moves the scales by similarity once more, and without re-centring it there (docs/DIAGNOSE.md, "the
// refit is re-centred") the estimate stays at 0.01437 (measured with a probe build that had
// kProfileRecentreRounds = 1, not kept). Re-centred, the profile's minimum is 0.01207 (+3.3 %,
// interval [0.0117, 0.01245], just above the truth); its full simulation fits with chi-square 1644
// against 3464 at the fit's value. Fails without it. (Until the candidate fits restarted from the
// calibrated contact this was seed 3, case 4, which now ends at +46 % either way; before the
// stand-in's output was anti-aliased, seed 12, case 1.)
TEST_CASE("each profiled refit is simulated again at its own scales (benchmark seed 1, case 4)") {
    const BenchCase c = bench_case(1, 4);
    REQUIRE(c.truth == "machine_compliance");
    CHECK(c.verdict == "machine_compliance");
    CHECK(c.magnitude_true == doctest::Approx(0.01168).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.10).scale(0));
    CHECK(c.magnitude_ci_high < 0.01437);  // the interval has left the fit's value behind
    CHECK(c.magnitude_ci_low <= c.magnitude_found);
}

// Case 5 of the benchmark's seed 51: a compliance of 0.02672 mm/N, one recording at 334 Hz with 1.3 %
// noise. With the snap-back mapped point by point (a vertical step, not the cell's mean) the fit sat
// at 0.0401 in a second valley of the compliance / displacement-scale trade-off, and the profile
// stepped out from there stopped at +44.7 % (interval [0.0383, 0.0392], "determined"); spread over
// the compliance's range (Options::profile_scan_values, docs/DIAGNOSE.md, "The winner's magnitude")
// it found the truth's valley, +10.7 %. The second valley was the step's: with the series element's
// cells (measured_series_element) the fit lands at 0.02828 (+5.8 %) stepped out or spread, interval
// [0.0256, 0.0290] either way. Fails if the step, or a second valley, comes back, or if the scan
// leaves a single valley for a worse one.
TEST_CASE("a compliance's second valley was the mapped snap-back's step: stepped out or spread, one profile minimum (benchmark seed 51, case 5)") {
    BenchOptions o = one_case(51, 5);
    o.profile_scan_values = 5;
    const BenchCase with = run_bench(o).cases.at(0);
    o.profile_scan_values = 0;
    const BenchCase without = run_bench(o).cases.at(0);
    for (const BenchCase* c : {&with, &without}) {
        REQUIRE(c->truth == "machine_compliance");
        CHECK(c->verdict == "machine_compliance");
        CHECK(c->magnitude_true == doctest::Approx(0.02672).epsilon(0.001).scale(0));  // the case as the full run draws it
        CHECK(c->magnitude_found == doctest::Approx(c->magnitude_true).epsilon(0.20).scale(0));
        CHECK(c->magnitude_ci_high < 0.0383);  // the plain step's valley is not in the interval
    }
    CHECK(with.magnitude_found == doctest::Approx(without.magnitude_found).epsilon(0.02));
}

// Case 4 of the benchmark's seed 62: a compliance of 0.02346 mm/N, two recordings at 45 Hz with
// 2.4 % noise. The recordings hardly tell the compliance from a shorter, stiffer specimen: without a
// prior on the calibrated parameters (calibrated_sd = 0) the fit takes 0.0388 mm/N (+65 %); with the
// calibrated parameters' prior (Options::calibrated_sd, 20 %) it stays nearer the calibration,
// 0.0289 (+23 %; docs/DIAGNOSE.md, "The calibrated parameters in the refit", and Known limits 1 for
// why that is still a miss). The test fails if the prior stops acting. (Until the series elements
// kept the curve's cells this was seed 52, case 4, whose fit no longer slides without the prior.)
TEST_CASE("the calibrated parameters' prior holds a compliance from a shorter, stiffer specimen (benchmark seed 62, case 4)") {
    BenchOptions o = one_case(62, 4);
    const BenchCase with_prior = run_bench(o).cases.at(0);
    o.calibrated_sd = 0;
    const BenchCase without = run_bench(o).cases.at(0);
    REQUIRE(with_prior.truth == "machine_compliance");
    CHECK(with_prior.magnitude_true == doctest::Approx(0.02346).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(with_prior.verdict == "machine_compliance");
    CHECK(without.verdict == "machine_compliance");
    CHECK(without.magnitude_found > 1.5 * without.magnitude_true);    // measured +65.4 %
    CHECK(with_prior.magnitude_found < 1.3 * with_prior.magnitude_true);  // measured +23.1 %
}

// Case 1 of the benchmark's seed 42: a compliance of 0.0148 mm/N, one recording at 27 Hz with 2.8 %
// noise. The compliance's snap-back drops within one 0.01 mm output cell, and one recorded sample lies
// on the drop (13.1 N at 2.955 mm). The fit's similarity put the drop there; the full simulation at
// the fit's parameters put it a sample earlier (-0.4 N there), and that sample alone took the after
// curves' NRMSE from the fit's 0.027 to 0.0575, more than half the 0.0649 before. The onsets and
// baselines are now refitted on a full run at moved parameters, as for the simulation as given
// (docs/DIAGNOSE.md, "The after-run"): 0.0271.
TEST_CASE("a full run at the fit's parameters is aligned again before it is compared (benchmark seed 42, case 1)") {
    const BenchCase c = run_bench(one_case(42, 1)).cases.at(0);
    REQUIRE(c.truth == "machine_compliance");
    // the case as the seed's full run draws it (bench log: 0.01476 and NRMSE 0.0649 before; 0.1 % and
    // 0.2 % allow their printed digits)
    CHECK(c.magnitude_true == doctest::Approx(0.01476).epsilon(0.001).scale(0));
    CHECK(c.nrmse_before == doctest::Approx(0.0649).epsilon(0.002).scale(0));
    CHECK(c.verdict == "machine_compliance");
    CHECK(c.nrmse_after < 0.5 * c.nrmse_before);  // measured 0.0271; 0.0575 without the realignment
}

// Case 28 of the benchmark's seed 2: a heterogeneity of CV 0.306, two recordings at 46 Hz with 2.65 %
// noise. Heterogeneity (ΔBIC -613.8) and softening (-605.5) each explain it decisively, 8.2 apart:
// not told apart, so not named. The after curves used to be the unaugmented refit's, NRMSE 0.0538
// of 0.1018 as given, not halved; now they are the heterogeneity's fit, a tentative correction
// (docs/DIAGNOSE.md, Verdict rules), measured 0.0270.
TEST_CASE("candidates not told apart: the after curves are a tentative correction with the best of them (benchmark seed 2, case 28)") {
    BenchOptions o;
    o.seed = 2;
    o.only_case = 28;
    SUBCASE("with it") {
        const std::filesystem::path out = std::filesystem::temp_directory_path() / ("demcal_tentative_" + std::to_string(::getpid()));
        std::filesystem::remove_all(out);
        struct RemoveAtExit {
            std::filesystem::path p;
            ~RemoveAtExit() { std::filesystem::remove_all(p); }
        } cleanup{out};
        o.out_dir = out.string();
        const BenchCase c = run_bench(o).cases.at(0);
        REQUIRE(c.truth == "strength_heterogeneity");
        // the case as the seed's full run draws it (bench log: CV 0.3057, NRMSE 0.1018 as given)
        CHECK(c.magnitude_true == doctest::Approx(0.3057).epsilon(0.001).scale(0));
        CHECK(c.nrmse_before == doctest::Approx(0.1018).epsilon(0.002).scale(0));
        CHECK(c.verdict == "unexplained");  // still no name: the recordings do not tell the pair apart
        REQUIRE(c.indistinguishable.size() == 2);
        CHECK(c.tentative_correction == c.indistinguishable.front());
        CHECK(c.nrmse_after < 0.5 * c.nrmse_before);  // measured 0.0270
        // what the user gets: the JSON marks it, parameters.toml says it is not a verdict and gives
        // the tentative physics' fitted magnitude
        std::ifstream js(out / "case28" / "diagnosis.json");
        const nlohmann::json j = nlohmann::json::parse(js);
        CHECK(j["verdict"]["missing_physics"] == "unexplained");
        CHECK(j["verdict"]["tentative_correction"] == c.tentative_correction);
        std::ifstream ps(out / "case28" / "parameters.toml");
        const std::string toml((std::istreambuf_iterator<char>(ps)), std::istreambuf_iterator<char>());
        CHECK(toml.find("# diagnose: a tentative correction with " + c.tentative_correction) != std::string::npos);
        CHECK(toml.find("(not a verdict)") != std::string::npos);
        CHECK(toml.find("# diagnose.tentative.strength_cv = ") != std::string::npos);
    }
    SUBCASE("without it, the unaugmented refit's after curves do not halve NRMSE") {
        o.no_tentative_correction = true;
        const BenchCase c = run_bench(o).cases.at(0);
        CHECK(c.verdict == "unexplained");
        CHECK(c.tentative_correction.empty());
        CHECK(c.nrmse_after > 0.5 * c.nrmse_before);  // measured 0.0538
    }
}

// Case 33 of the benchmark's seed 61 (a fresh seed): a null, two recordings at 491 Hz with 2 % noise,
// the true blade contact 6.4 % below nominal. The fits move the contact along a linear sensitivity,
// and the Hertz contact is not linear in its stiffness: a compliance of 0.0014 mm/N took up that
// error at ΔBIC -62.9, 42.7 ahead, with no window left and a lower leave-one-out χ², and was named.
// Simulated again at all of their calibrated parameters and refitted there (docs/DIAGNOSE.md,
// verdict rules), the compliance's χ² is 4630.5 and the unaugmented refit's 4618.4 (ΔBIC +20.5): not
// named. (Measured with the stand-in's output anti-aliased; with it point-sampled: 0.0016 mm/N, ΔBIC
// -94.3 in the fits and +11.5 refitted in full.)
// Fitted from the detected onset on, as when this was found: with the pre-contact samples and the
// baseline counted once (the defaults since 2026-12-24) the compliance does not win even without
// the check, and the check would go untested.
TEST_CASE("a winner that only takes up the linear sensitivities' error is not named (benchmark seed 61, case 33)") {
    BenchOptions o;
    o.seed = 61;
    o.only_case = 33;
    o.pre_contact_span = 0;
    SUBCASE("with the check") {
        const BenchCase c = run_bench(o).cases.at(0);
        REQUIRE(c.truth == "none");
        CHECK((c.verdict == "none" || c.verdict == "unexplained"));  // measured: none
    }
    SUBCASE("without it, the compliance is named") {
        o.no_refit_in_full = true;
        const BenchCase c = run_bench(o).cases.at(0);
        REQUIRE(c.truth == "none");
        CHECK(c.verdict == "machine_compliance");
    }
}

// Case 18 of the benchmark's seed 32: a rate sensitivity of 0.106, two recordings (240 and 60 mm/min)
// at 228 Hz. Rate dependence wins by ΔBIC -1440 and 1373 ahead, with 6 % of the mismatch left. Left
// out, either recording leaves the other at one speed, where the rate cannot be told apart from the
// strength (why it is not fitted at one speed): its held-out χ² was 19546 against 11556 unaugmented,
// and the verdict `unexplained`. Such folds are not cross-validated now (docs/DIAGNOSE.md, verdict
// rules), and the rate is named.
TEST_CASE("a two-speed candidate is not cross-validated on folds that leave one speed (benchmark seed 32, case 18)") {
    const BenchCase c = bench_case(32, 18);
    REQUIRE(c.truth == "rate_dependence");
    CHECK(c.magnitude_true == doctest::Approx(0.1061).epsilon(0.001).scale(0));  // the case as the full run draws it
    CHECK(c.verdict == "rate_dependence");
    CHECK(c.indistinguishable.empty());  // named: nothing is left that it was not told apart from
    // measured 0.101 (-4.8 %) with the stand-in's output anti-aliased; 0.0844 (-20.4 %), its profile
    // interval [0.0825, 0.0865], with it point-sampled: within 25 % of the truth either way
    CHECK(c.magnitude_found == doctest::Approx(c.magnitude_true).epsilon(0.25).scale(0));
}

static Inputs stand_in(const BundleParams& truth, double speed, const std::string& extra_header = "") {
    Inputs in;
    in.simulator = bundle_simulator(BundleParams{});
    std::string csv = synthetic_recording_csv(truth, speed, 1.0, 100, 0.5, 0.3, 9, "test");
    in.recordings.push_back(parse_recording(extra_header + csv, "rec.csv"));
    return in;
}

// One compliance fitted by similarity on the stand-in, quickly: two starts, no re-centring, no
// refit in full, the interval from the curvature.
static Options compliance_by_similarity() {
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.candidates = {"machine_compliance"};
    o.recentre_rounds = 0;
    o.refit_in_full = false;
    o.profile_interval = false;
    return o;
}

// The rule that a winner's full simulation must fit better than the simulation as given
// (docs/DIAGNOSE.md, Verdict rules). Found on the benchmark's seed 32, case 5 (a compliance of
// 0.0181 mm/N at 38 Hz): a fit by similarity slid to displacement scale 0.6, ΔBIC −95, and its full
// run fitted worse than the simulation as given (NRMSE 0.226 against 0.103). The defaults, and
// since the baseline is counted once the fits by similarity too, no longer reach that state there,
// so the rule is tested on a simulator whose similarity fails by construction: any run away from
// the calibrated scales returns half the force. The fits (the centre's curve moved by similarity,
// no re-centring, no refit in full) name the compliance; only the after-run at the fit's scales
// sees the failure.
TEST_CASE("a winner whose full simulation fits worse than the simulation as given is not named") {
    BundleParams truth;
    truth.compliance_mm_per_N = 0.025;
    const Options o = compliance_by_similarity();  // no profile: its runs at the profiled scales would see the failure too
    Inputs honest = stand_in(truth, 240);
    const Diagnosis named = diagnose::diagnose(o, honest);
    REQUIRE(named.verdict == "machine_compliance");  // the control: the same fits, a simulator that holds its similarity
    // the fit moves the scales, so that the after-run is away from (1, 1) (measured 0.9-1.1)
    const auto& ps = named.parameters;
    REQUIRE(ps.size() >= 3);
    REQUIRE((std::abs(ps[1].value - 1) > 1e-6 || std::abs(ps[2].value - 1) > 1e-6));

    Inputs broken = honest;
    broken.simulator.run = [run = honest.simulator.run](double v, double a, double b, const Physics& physics) {
        dem::Curve c = run(v, a, b, physics);
        if (std::abs(a - 1) > 1e-9 || std::abs(b - 1) > 1e-9)
            for (auto& f : c.force_N) f *= 0.5;
        return c;
    };
    const Diagnosis d = diagnose::diagnose(o, broken);
    CHECK(d.verdict != "machine_compliance");
    CHECK((d.verdict == "none" || d.verdict == "unexplained"));
    CHECK(d.evidence.find("its full simulation fits worse than the simulation as given") != std::string::npos);
    // the fits are the control's: only the full run differed
    REQUIRE(d.candidates.size() == 1);
    CHECK(d.candidates[0].delta_bic == doctest::Approx(named.candidates[0].delta_bic).epsilon(1e-9));
    // the after curves shown are not the failed winner's: they fit better than before
    CHECK(d.recordings[0].nrmse_after < d.recordings[0].nrmse_before);
}

TEST_CASE("a clean recording of the model itself: verdict none, NRMSE at the noise level") {
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    const Diagnosis d = diagnose::diagnose(o, stand_in(BundleParams{}, 240));
    CHECK(d.verdict == "none");
    // rate_dependence, not fitted at one speed (ΔBIC 0), is neither the best nor the runner-up
    CHECK(d.evidence.find("best rate_dependence") == std::string::npos);
    CHECK(d.evidence.find("runner-up rate_dependence") == std::string::npos);
    CHECK(d.evidence.find("best ") != std::string::npos);
    // noise 1 % of the peak: the NRMSE after the refit is that noise (within 30 %: alignment at 100 Hz)
    CHECK(d.recordings[0].nrmse_after < 0.013);
    const auto j = d.to_json();
    CHECK(j["verdict"]["missing_physics"] == "none");
    CHECK(j["verdict"]["indistinguishable"].is_array());
    CHECK(j["verdict"]["indistinguishable"].empty());
    CHECK(j["verdict"]["tentative_correction"].is_null());
    CHECK(j["candidates"].size() == 6);
}

// Case 28 of the benchmark's seed 22: a Weibull heterogeneity of CV 0.329, one recording at 67 Hz
// with 2.9 % noise. Both bond-law candidates remove the whole located mismatch, at ΔBIC -303.4 each
// (the stand-in's output anti-aliased; point-sampled, -267.0 and -266.8): the margin is short of 10,
// so neither is named, and both are reported as not told apart, the better first (docs/DIAGNOSE.md,
// verdict rules).
TEST_CASE("candidates the recordings do not tell apart are reported, and neither is named (benchmark seed 22, case 28)") {
    const BenchCase c = bench_case(22, 28);
    REQUIRE(c.truth == "strength_heterogeneity");
    CHECK(c.verdict == "unexplained");
    REQUIRE(c.indistinguishable.size() == 2);
    CHECK(c.indistinguishable[0] == "strength_heterogeneity");
    CHECK(c.indistinguishable[1] == "bond_softening");
}

// Quick options fitting one candidate alone, without the full after-simulation.
static Options one_candidate(const std::string& name) {
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.rerun = false;
    o.candidates = {name};
    return o;
}

TEST_CASE("coarse sampling: the noise SD from the unaugmented refit's residual, not from the recording's bends") {
    // 24 recordings at 20 Hz and 240 mm/min (2 % white noise, a 0.4 mm pre-contact travel: 2 samples,
    // too few for the baseline), of stand-in specimens whose stiffness, strength and contact lie
    // +-10 % off the nominal the simulation uses. The truth is the SD added. The recording's own
    // second differences (the estimate before) read its toe, peak and drop as noise (1.09 here;
    // 1.17 over 200 recordings of all kinds, docs/DIAGNOSE.md, Noise). Each recording's ratio
    // scatters by ~0.2 (40 samples), the mean of 24 by ~0.04; measured 0.956.
    std::mt19937_64 g(20261219);
    std::uniform_real_distribution<double> U(0.9, 1.1);
    double sum_used = 0, sum_own = 0;
    const int K = 24;
    int from_refit = 0;  // recordings whose SD came from the refit's residual (lower than their own)
    Options o = one_candidate("seating_offset");
    o.profile_interval = false;
    for (int k = 0; k < K; ++k) {
        BundleParams t;
        t.stiffness_N_mm *= U(g), t.break_mm *= U(g), t.contact_N_mm15 *= U(g);
        const double truth = 0.02 * bundle_curve(t, 240).peak_force_N();
        Inputs in;
        in.simulator = bundle_simulator(BundleParams{});
        in.nominal_speed_mm_min = 240;
        in.recordings.push_back(parse_recording(synthetic_recording_csv(t, 240, 2.0, 20, 0.5, 0.4, 1000 + k, "noise test"), "noise20Hz"));
        const Diagnosis d = diagnose::diagnose(o, in);
        from_refit += d.recordings[0].aligned.noise.source.find("refit's residual") != std::string::npos;
        sum_used += d.recordings[0].aligned.noise.sigma_N / truth;
        sum_own += second_difference_sigma(in.recordings[0].force_N) / truth;
    }
    MESSAGE("noise SD / truth at 20 Hz: from the residual ", sum_used / K, ", from the recording itself ", sum_own / K, "; ", from_refit,
            " of ", K, " from the refit's residual");
    CHECK(from_refit > K / 2);  // the residual's SD is the lower in most (measured: 20 of 24)
    CHECK(sum_own / K > 1.07);  // the bias the residual removes (so the check below can fail)
    CHECK(std::abs(sum_used / K - 1.0) < 0.07);
}

TEST_CASE("re-centring: calibrated parameters 20 % off and a softening, both recovered") {
    // The recording's bonds are 20 % stiffer and break 20 % earlier than the calibrated ones, and
    // soften (w = 1). The stand-in's scales act on its bond parameters only (strength x a, break
    // travel x b), so the truth is a = 1.2 x 0.8 = 0.96, b = 0.8 exactly, within reach of a simulation
    // but not of a similarity of the calibrated curve (the engagement travel does not scale).
    // Measured: w 0.934, a 0.945, b 0.834 re-centred (one round for an engine candidate); by
    // similarity alone (recentre_rounds = 0) w 0.890, a 0.925, b 0.874, which these bounds refuse.
    BundleParams truth;
    truth.stiffness_N_mm *= 1.2;
    truth.break_mm *= 0.8;
    truth.softening_ratio = 1.0;
    const Diagnosis d = diagnose::diagnose(one_candidate("bond_softening"), stand_in(truth, 240));
    REQUIRE(d.candidates.size() == 1);
    const auto& p = d.candidates[0].parameters;
    REQUIRE(p.size() >= 3);
    CHECK(p[0].name == "softening_ratio");
    CHECK(p[0].value == doctest::Approx(1.0).epsilon(0.08).scale(0));  // the generator's w; 1 % noise at 100 Hz
    CHECK(p[1].name == "scale_force");
    CHECK(p[1].value == doctest::Approx(0.96).epsilon(0.03).scale(0));  // the truth's a, above
    CHECK(p[2].name == "scale_displacement");
    CHECK(p[2].value == doctest::Approx(0.8).epsilon(0.06).scale(0));   // the truth's b
    // the fit ends at the noise: what it leaves is no located mismatch
    CHECK(d.candidates[0].remaining_windows == 0);
}

TEST_CASE("seating: the toe closes before the peak, so it cannot stand in for a compliance") {
    // A compliance concealed; the seating candidate alone fitted. Its toe force scale is bounded by
    // a quarter of the recorded peak (the layer is >= 98 % closed at the peak: e^-4). Unbounded, its
    // best fit to a compliance has F_t near the peak (a layer still closing there: a compliance).
    BundleParams truth;
    truth.compliance_mm_per_N = 0.025;
    const Diagnosis d = diagnose::diagnose(one_candidate("seating_offset"), stand_in(truth, 240));
    REQUIRE(d.candidates.size() == 1);
    const auto& p = d.candidates[0].parameters;
    REQUIRE(p.size() >= 2);
    CHECK(p[1].name == "toe_force_N");
    const double peak = d.recordings[0].aligned.peak_N;
    CHECK(p[1].value <= 0.25 * peak * (1 + 1e-9));  // the bound itself, exact
    CHECK(p[1].value > 0.05);
}

TEST_CASE("bad input at diagnosis: kN taken for N, another material, speed against the config") {
    Options o;
    o.starts = 1;
    o.max_evaluations = 50;
    o.rerun = false;
    // forces written in kN but labelled N: 1/1000 of the simulation
    {
        Inputs in = stand_in(BundleParams{}, 240);
        for (auto& f : in.recordings[0].force_N) f /= 1000.0;
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("is the force in kN taken for N?"), RecordingError);
    }
    // in daN but labelled N: a tenth (helper-51's soybean recording, asked only about another material)
    {
        Inputs in = stand_in(BundleParams{}, 240);
        for (auto& f : in.recordings[0].force_N) f /= 10.0;
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("is about 1/10 of the simulation's"), RecordingError);
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("is the force in daN (or kgf, 9.81 N) taken for N? Fix the units row or "
                                                                          "map it (--map force=NAME:daN, or NAME:kgf)"), RecordingError);
        for (auto& f : in.recordings[0].force_N) f *= 100.0;  // ten times: N labelled daN
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("is the force in N labelled daN (or kgf)?"), RecordingError);
    }
    // a straw 20 times stronger than the parameter set says: another material
    {
        BundleParams strong;
        strong.stiffness_N_mm *= 20;
        Inputs in = stand_in(strong, 240);
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("a parameter set from another material"), RecordingError);
    }
    // a recording at 120 mm/min without a declared speed against a 240 mm/min config
    {
        Inputs in = stand_in(BundleParams{}, 120);
        in.recordings[0].speed_mm_min.reset();
        in.nominal_speed_mm_min = 240;
        CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("the config's test at 240 mm/min"), RecordingError);
    }
}

TEST_CASE("diagnose options: out-of-range rules are refused, naming the option") {
    Options o;
    o.explained_area = 1.0;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("explained_area must be in [0, 1)"), RecordingError);
    o = Options{};
    o.profile_points = 0;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("profile_points must be >= 1"), RecordingError);
    o = Options{};
    o.specimens = -1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("specimens must be >= 0"), RecordingError);
    o = Options{};
    o.grid_refinements = -1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("grid_refinements must be >= 0"), RecordingError);
    o = Options{};
    o.recentre_rounds = -1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("recentre_rounds must be >= 0"), RecordingError);
    o = Options{};
    o.calibrated_sd = -0.1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("calibrated_sd must be >= 0"), RecordingError);
    o = Options{};
    o.profile_scan_values = -1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("profile_scan_values must be >= 0"), RecordingError);
    o = Options{};
    o.specimen_null_rule = true;
    CHECK_NOTHROW(o.validate());  // with the check on (the default) the rule is meaningful
    o.specimen_nulls = false;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("specimen_null_rule needs specimen_nulls"), RecordingError);
}

namespace {
// A specimen's fine structure on the stand-in: A (F / F_peak) sin(2 pi x / lambda + phase), a
// stretch-by-stretch wiggle proportional to the force (nothing before contact), phase per specimen.
void add_fine_structure(dem::Curve& c, double phase) {
    const double A = 3.0, lambda = 1.0;  // N, mm
    const double peak = c.peak_force_N();
    for (std::size_t i = 0; i < c.size(); ++i)
        c.force_N[i] += A * c.force_N[i] / peak * std::sin(2 * std::numbers::pi * c.displacement_mm[i] / lambda + phase);
}
// the stand-in simulator whose Physics {"specimen", k} is another specimen: phase 2 pi k / 5
Simulator specimen_simulator() {
    Simulator s = bundle_simulator(BundleParams{});
    s.specimens = 100;
    s.run = [run = s.run](double v, double a, double b, const Physics& physics) {
        double k = 0;
        Physics rest;
        for (const auto& [name, value] : physics)
            if (name == "specimen") k = value;
            else rest.emplace_back(name, value);
        dem::Curve c = run(v, a, b, rest);
        add_fine_structure(c, 2 * std::numbers::pi * k / 5);
        return c;
    };
    return s;
}
}  // namespace

TEST_CASE("specimen scatter: a recording of another specimen is no mismatch once the model's scatter is known") {
    // the recording: another specimen (phase pi / 5, between the simulated ones), 1 % noise, 100 Hz
    dem::Curve truth = bundle_curve(BundleParams{}, 240);
    add_fine_structure(truth, std::numbers::pi / 5);
    Inputs in;
    in.simulator = specimen_simulator();
    in.recordings.push_back(parse_recording(synthetic_recording_csv(truth, 240, 1.0, 100, 0.5, 0.3, 9, "test"), "rec.csv"));
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.rerun = false;
    SUBCASE("without the scatter term the specimen difference is a located mismatch the refit cannot follow") {
        o.specimens = 0;
        const Diagnosis d = diagnose::diagnose(o, in);
        CHECK(!d.recordings[0].windows_refit.empty());
        CHECK(d.verdict != "none");
        CHECK(d.recordings[0].specimen_scatter_rms_N == 0.0);
    }
    SUBCASE("a simulator that makes one specimen only says so, and the noise alone is used") {
        in.simulator.specimens = 0;
        o.specimens = 4;
        const Diagnosis d = diagnose::diagnose(o, in);
        CHECK(d.recordings[0].specimen_scatter_rms_N == 0.0);
        bool noted = false;
        for (const auto& n : d.notes) noted = noted || n.find("makes one specimen only") != std::string::npos;
        CHECK(noted);
    }
    SUBCASE("with four other specimens it is scatter: verdict none, no window after the refit") {
        o.specimens = 4;
        const Diagnosis d = diagnose::diagnose(o, in);
        CHECK(d.verdict == "none");
        CHECK(d.recordings[0].windows_refit.empty());
        // independent computation: five equally spaced phases give the sample variance (1/2)(5/4) A^2 g^2
        // at every x (g = F / F_peak); twice that for two specimens: RMS = A sqrt(5/4) RMS(g) over the
        // compared samples (20 %: the smoothing over +-5 % of the peak travel and the alignment)
        const dem::Curve clean = bundle_curve(BundleParams{}, 240);
        const auto g = interpolate(clean.displacement_mm, clean.force_N, d.recordings[0].aligned.x_mm);
        double s2 = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < g.size() && d.recordings[0].aligned.x_mm[i] <= clean.displacement_mm.back(); ++i, ++n)
            s2 += g[i] * g[i] / (clean.peak_force_N() * clean.peak_force_N());
        const double expected = 3.0 * std::sqrt(5.0 / 4.0) * std::sqrt(s2 / n);
        CHECK(d.recordings[0].specimen_scatter_rms_N == doctest::Approx(expected).epsilon(0.2).scale(0));
        CHECK(d.to_json()["recordings"][0]["specimen_scatter_rms_N"].get<double>() > 0);
        // the candidates are fitted with the same scatter term as the unaugmented refit: each nests it
        // (its parameter at the low end), so its chi-square is at most the refit's and its ΔBIC at most
        // its own parameters' penalty, k ln n <= 2 ln(samples). Fitted without the term (the given
        // data taken before it), every candidate came out far above that.
        const double penalty = 2 * std::log(static_cast<double>(d.recordings[0].aligned.x_mm.size())) + 1;
        for (const auto& c : d.candidates)
            if (c.eligible) CHECK_MESSAGE(c.delta_bic <= penalty, c.name);
    }
}

// Options::jobs runs independent simulations side by side (diagnose.cpp, Simulations). A simulation
// is a pure function of its request, so the diagnosis must not depend on the count: the same
// verdict, parameters, notes and curves with 1 and with 3, each request run once. With
// fine_structure set, the stand-in takes the DEM's paths too: the other specimens, the
// full-simulation confirmation and the engine candidate's profile whose next values are simulated
// ahead (Profile::step_out).
TEST_CASE("simulations side by side: the same diagnosis for any number of jobs, each simulation run once") {
    BundleParams truth;
    truth.softening_ratio = 1.0;
    std::mutex mutex;
    std::map<std::string, int> asked;  // each request's runs
    Inputs in = stand_in(truth, 240);
    in.simulator = specimen_simulator();
    in.simulator.fine_structure = true;
    in.simulator.run = [run = in.simulator.run, &mutex, &asked](double v, double a, double b, const Physics& physics) {
        std::string key = fmt::format("{} {} {}", v, a, b);
        for (const auto& [name, value] : physics) key += fmt::format(" {}={}", name, value);
        {
            std::lock_guard<std::mutex> lock(mutex);
            ++asked[key];
        }
        return run(v, a, b, physics);
    };
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.specimens = 2;
    o.candidates = {"bond_softening", "machine_compliance"};
    auto comparable = [](const Diagnosis& d) {
        nlohmann::json j = d.to_json();
        j.erase("wall_s");
        j.erase("simulations");  // the runs' times and how many ran at once
        return j;
    };
    o.jobs = 1;
    const Diagnosis one = diagnose::diagnose(o, in);
    const auto asked_one = asked;
    asked.clear();
    o.jobs = 3;
    const Diagnosis three = diagnose::diagnose(o, in);
    REQUIRE(one.verdict == "bond_softening");  // so that the profile of an engine candidate ran
    // as text: an interval the curvature cannot give is NaN (null in the file), and NaN != NaN
    CHECK(comparable(one).dump() == comparable(three).dump());
    CHECK(one.simulations_at_once == 1);
    CHECK(three.simulations_at_once > 1);
    // each request once; with 3 jobs the profile's values ahead may add runs that were not needed
    CHECK(one.simulations == static_cast<int>(asked_one.size()));
    CHECK(three.simulations == static_cast<int>(asked.size()));
    for (const auto& [key, n] : asked_one) CHECK_MESSAGE(n == 1, key);
    for (const auto& [key, n] : asked) CHECK_MESSAGE(n == 1, key);
    for (const auto& [key, n] : asked_one) CHECK_MESSAGE(asked.count(key) == 1, key);
    CHECK(three.to_json()["simulations"]["runs"].get<int>() == three.simulations);
}

TEST_CASE("simulations side by side: a simulation's error reaches the caller, with its message") {
    Inputs in = stand_in(BundleParams{}, 240);
    in.simulator = specimen_simulator();
    in.simulator.run = [run = in.simulator.run](double v, double a, double b, const Physics& physics) {
        for (const auto& [name, value] : physics)
            if (name == "specimen" && value == 2) throw RecordingError("specimen 2: no packing");
        return run(v, a, b, physics);
    };
    Options o;
    o.specimens = 3;
    o.jobs = 2;
    CHECK_THROWS_WITH_AS(diagnose::diagnose(o, in), doctest::Contains("specimen 2: no packing"), RecordingError);
    o.jobs = -1;
    CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("jobs must be >= 0"), RecordingError);
}

// The benchmark diagnoses its cases side by side (BenchOptions::jobs): the cases are drawn in order
// first, so the report must be the same for any count, case for case, but the wall time.
TEST_CASE("benchmark cases side by side: the same report with one case at a time and with two") {
    BenchOptions o;
    o.only = "blade_friction";
    o.per_candidate = 2;
    o.null_cases = 1;
    o.out_of_library = 1;
    o.quick = true;
    o.seed = 3;
    auto without_wall_time = [](std::string report) { return report.substr(0, report.rfind("wall time")); };
    o.jobs = 1;
    const BenchResult one = run_bench(o);
    o.jobs = 2;
    const BenchResult two = run_bench(o);
    REQUIRE(one.cases.size() == 4);
    CHECK(without_wall_time(one.report()) == without_wall_time(two.report()));
    CHECK(without_wall_time(one.report()).find("confusion matrix (rows: concealed truth; columns: the verdicts 1 machine_compliance, 2 seating_offset") != std::string::npos);
    for (std::size_t i = 0; i < one.cases.size(); ++i) {
        CHECK(one.cases[i].verdict == two.cases[i].verdict);
        CHECK(one.cases[i].magnitude_found == two.cases[i].magnitude_found);
    }
}

// A compliance beyond the registry's range (0.08 mm/N; rice straw's range ends at 0.05): fitted at
// the range's end, and said so; with the range widened, recovered.
TEST_CASE("a compliance beyond rice straw's range is recovered within the user's range") {
    BundleParams truth;
    truth.compliance_mm_per_N = 0.08;
    Options o = compliance_by_similarity();
    o.rerun = false;
    const Inputs in = stand_in(truth, 240);
    const Diagnosis capped = diagnose::diagnose(o, in);
    REQUIRE(capped.candidates.size() == 1);
    const auto& held = capped.candidates[0].parameters.at(0);
    CHECK(held.range_high == 0.05);
    CHECK(held.value == doctest::Approx(0.05).epsilon(0.01));  // at the range's end
    const auto said = [](const Diagnosis& x, const std::string& what) {
        return std::find_if(x.notes.begin(), x.notes.end(), [&](const std::string& n) { return n.find(what) != std::string::npos; }) != x.notes.end();
    };
    CHECK(said(capped, "fitted at the top of the range it was searched over"));
    // the printout says which windows are the as-given simulation's and which the refit leaves
    const std::string printed = capped.report();
    REQUIRE(!capped.recordings.at(0).windows.empty());
    CHECK(printed.find("  against the simulation as given (aligned at the detected onset, before any refit):\n    ") != std::string::npos);
    CHECK(printed.find(fmt::format("  after refitting the calibrated parameters (the unaugmented model): {}",
                                   capped.recordings[0].windows_refit.empty() ? std::string("none left")
                                                                              : fmt::format("{} left", capped.recordings[0].windows_refit.size()))) !=
          std::string::npos);
    CHECK(said(capped, "machine_compliance.compliance_mm_per_N = 0.05 mm/N (the registry's range, sized for rice straw)"));
    o.ranges = {{"machine_compliance", "compliance_mm_per_N", 0.0, 0.2, "--range"}};
    const Diagnosis d = diagnose::diagnose(o, in);
    CHECK(d.verdict == "machine_compliance");
    REQUIRE(!d.parameters.empty());
    CHECK(d.parameters[0].range_high == 0.2);
    CHECK(d.parameters[0].value == doctest::Approx(0.08).epsilon(0.2));  // the 20 %
    CHECK(std::find_if(d.notes.begin(), d.notes.end(), [](const std::string& n) {
              return n.find("machine_compliance.compliance_mm_per_N fitted within [0, 0.2] mm/N (--range)") != std::string::npos;
          }) != d.notes.end());
    CHECK_FALSE(said(d, "fitted at the top of the range"));  // 0.08 lies inside the user's range
    o.ranges = {{"machine_compliance", "compliance_mm_per_N", 0.0, 0.04, "C.toml:12"}};
    CHECK(said(diagnose::diagnose(o, in), "machine_compliance.compliance_mm_per_N = 0.04 mm/N (the range given at C.toml:12)"));
}

// helper-51's soybean seed at low damping broke apart after its peak, and the diagnosis compared the
// recording's post-peak curve with fragments met now and then without a word. The stand-in made to
// lose its contact after the peak: every third sample past it at 0 N.
TEST_CASE("a simulation that breaks apart after its peak is named in the notes") {
    BundleParams truth;
    truth.compliance_mm_per_N = 0.01;
    Options o = compliance_by_similarity();
    o.rerun = false;
    Inputs in = stand_in(truth, 240);
    const auto said = [](const Diagnosis& x) {
        return std::any_of(x.notes.begin(), x.notes.end(), [](const std::string& n) {
            return n.find("the simulation as given at 240 mm/min: its measuring wall lost the specimen after the peak and met it again") !=
                   std::string::npos;
        });
    };
    CHECK_FALSE(said(diagnose::diagnose(o, in)));  // the stand-in's own curve keeps its contact
    const auto whole = in.simulator.run;
    in.simulator.run = [whole](double v, double a, double b, const Physics& p) {
        dem::Curve c = whole(v, a, b, p);
        for (std::size_t k = c.peak_index() + 1; k < c.size(); ++k)
            if (k % 3 == 0) c.force_N[k] = 0.0;
        return c;
    };
    CHECK(said(diagnose::diagnose(o, in)));
}

TEST_CASE("a `none` that rests on a refit far from the calibrated parameters says so") {
    // A specimen whose bonds break at 1.6 times the model's travel, its stiffness / 1.6 (the
    // displacement scale b = 1.6 exactly: bundle_simulator's scales act so), nothing concealed: no
    // physics is missing, so `none`, but the refit had to move the calibrated set by log 1.6 / 0.2 =
    // 2.35 prior SDs, which the verdict must not hide (helper-44's pith recording: `none` with the
    // displacement scale at 1.66, unsaid). The model's own recording says nothing of it.
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.rerun = false;
    BundleParams longer;
    longer.break_mm *= 1.6;
    longer.stiffness_N_mm /= 1.6;
    const Diagnosis d = diagnose::diagnose(o, stand_in(longer, 240));
    REQUIRE(d.verdict == "none");
    CHECK_MESSAGE(d.evidence.find("but the refit moved the calibrated parameters beyond two prior SDs (scale_displacement 1.") !=
                      std::string::npos,
                  d.evidence);
    CHECK(d.evidence.find("the corrected parameters.toml is a recalibration") != std::string::npos);
    const Diagnosis own = diagnose::diagnose(o, stand_in(BundleParams{}, 240));
    REQUIRE(own.verdict == "none");
    CHECK(own.evidence.find("beyond two prior SDs") == std::string::npos);
}
