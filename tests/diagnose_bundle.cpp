// diagnose/bundle.hpp: the concealed-effect benchmark's report, and the rule it splits magnitudes by
// (interval_determines, diagnose.hpp). The benchmark's runs are in diagnose_verdict.cpp, labelled
// end_to_end; this file is quick and runs under the sanitizers too.
#include "diagnose/bundle.hpp"
#include "diagnose/diagnose.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace diagnose;

TEST_CASE("bench report: magnitudes within 20 %, split by whether their interval determines them to 20 %") {
    // hand-made cases (independent of any fit): a determined interval lies within [found / 1.2, found / 0.8]
    auto named = [](double truth, double found, double lo, double hi) {
        BenchCase c;
        c.truth = c.verdict = "machine_compliance";
        c.magnitude_true = truth, c.magnitude_found = found, c.magnitude_ci_low = lo, c.magnitude_ci_high = hi;
        return c;
    };
    BenchResult r;
    r.cases = {named(1.0, 1.10, 1.10 / 1.2, 1.10 / 0.8),  // determined, its interval on the edge: +10 %
               named(1.0, 1.00, 0.84, 1.24),              // determined: 0 %
               named(1.0, 1.30, 1.20, 1.40),              // determined, but the truth lies outside it: +30 %
               named(1.0, 1.15, 0.90, 2.00),              // wider: +15 %
               named(1.0, 1.50, 0.90, 3.00)};             // wider: +50 %
    BenchCase at_end = named(1.0, 1.25, 1.249, 1.25);        // narrow, but at its range's end: +25 %
    at_end.magnitude_range_low = 0, at_end.magnitude_range_high = 1.25;
    r.cases.push_back(at_end);
    BenchCase held = named(1.0, 1.67, 1.63, 1.675);  // narrow, but another parameter on its bound: +67 %
    held.parameter_at_range_end = "scale_displacement";
    r.cases.push_back(held);
    BenchCase contradicted = named(1.0, 1.22, 1.18, 1.26);  // narrow, but its profile contradicted in full: +22 %
    contradicted.profile_contradicted = true;
    r.cases.push_back(contradicted);
    const std::string rep = r.report();
    CHECK(rep.find("magnitude within 20 % (where named right): 3/8") != std::string::npos);
    CHECK(rep.find("(the recordings determine it to 20 %): 2/3; where it is wider or contradicted: 1/5 (1 contradicted)") != std::string::npos);
    // each right name's row says which: the first determined, the fourth wider, the last contradicted
    CHECK(rep.find("    1.1    10.0  determined\n") != std::string::npos);
    CHECK(rep.find("   1.15    15.0  wider\n") != std::string::npos);
    CHECK(rep.find("   1.22    22.0  contradicted\n") != std::string::npos);
    CHECK(rep.find("   1.25    25.0  at a range end\n") != std::string::npos);  // at_end
    CHECK(rep.find("   1.67    67.0  at a range end\n") != std::string::npos);  // held: another parameter on its bound
}

TEST_CASE("parameter_at_range_end: a fit's other parameter on its bound") {
    // benchmark seed 1, case 7 (values as printed): a seating whose toe force sits at its range's
    // upper end, a quarter of the 41.3 N peak; the magnitude itself is not looked at
    const std::vector<FittedParameter> held{{"toe_mm", "mm", 0.3823, 0.2342, 0.5192, "profile", 0.0, 3.0},
                                            {"toe_force_N", "N", 10.32, 10.29, 10.36, "curvature", 0.05, 0.25 * 41.28},
                                            {"scale_force", "-", 1.106, 1.103, 1.108, "curvature", 0.6, 1.6}};
    CHECK(parameter_at_range_end(held) == "toe_force_N");
    std::vector<FittedParameter> free = held;
    free[1].value = 10.0;  // 3 % of the span inside
    CHECK(parameter_at_range_end(free).empty());
    free[0].value = 3.0;  // the magnitude at its end is interval_at_range_end's concern, not this one's
    CHECK(parameter_at_range_end(free).empty());
    free[2].value = 0.6;  // the lower end
    CHECK(parameter_at_range_end(free) == "scale_force");
    free[2].range_low = -std::numeric_limits<double>::infinity();  // an unbounded parameter has no end
    CHECK(parameter_at_range_end(free).empty());
}

TEST_CASE("interval_determines: the doc comment's examples and its bounds (estimate / 1.2, estimate / 0.8)") {
    CHECK(interval_determines(0.030, 0.026, 0.036));   // -13 %/+20 %
    CHECK(!interval_determines(0.030, 0.020, 0.050));  // -33 %/+67 %
    CHECK(interval_determines(1.0, 1.0 / 1.2, 1.0 / 0.8));    // on both bounds
    CHECK(!interval_determines(1.0, 0.83, 1.2));               // below the lower bound (1 / 1.2 = 0.8333)
    CHECK(!interval_determines(1.0, 0.9, 1.26));               // above the upper one
    CHECK(interval_determines(1.0, 0.95, 1.05, 0.1));          // another fraction: [0.909, 1.111]
    CHECK(!interval_determines(1.0, 0.90, 1.05, 0.1));
    CHECK(!interval_determines(0.0, 0.0, 0.0));                // no estimate to be relative to
    // an interval that reaches an end of the parameter's range was cut there: benchmark seed 41,
    // case 4 (compliance range [0, 0.05] mm/N, estimate and interval at its upper end)
    CHECK(!interval_determines(0.05, 0.04999, 0.05, 0.2, 0.0, 0.05));
    CHECK(interval_determines(0.04, 0.037, 0.045, 0.2, 0.0, 0.05));   // the same interval width inside the range
    CHECK(!interval_determines(0.01, 0.0, 0.012, 0.2, 0.0, 0.05));     // down to the lower end (0: no effect)
    CHECK(interval_at_range_end(0.2, 3.0, 0.0, 3.0));
    CHECK(!interval_at_range_end(0.2, 2.9, 0.0, 3.0));
}

TEST_CASE("bench: a selection that selects no case is refused, not run as an empty benchmark") {
    BenchOptions o;
    o.only = "machine_complience";
    CHECK_THROWS_WITH_AS(run_bench(o), doctest::Contains("--only: unknown candidate 'machine_complience' (known: machine_compliance"),
                         std::invalid_argument);
    o.only = "machine_compliance";
    o.per_candidate = 1;
    o.null_cases = 0;
    o.out_of_library = 0;
    o.only_case = 5;
    CHECK_THROWS_WITH_AS(run_bench(o), doctest::Contains("--case 5: this benchmark has 1 case(s) (1 per candidate of machine_compliance, 0 null, 0 out of the library)"),
                         std::invalid_argument);
}
