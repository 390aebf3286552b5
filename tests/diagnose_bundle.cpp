// diagnose/bundle.hpp: the concealed-effect benchmark's report (its runs are in diagnose_verdict.cpp,
// labelled end_to_end; this file is quick and runs under the sanitizers too).
#include "diagnose/bundle.hpp"

#include <doctest/doctest.h>

#include <string>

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
    const std::string rep = r.report();
    CHECK(rep.find("magnitude within 20 % (where named right): 3/5") != std::string::npos);
    CHECK(rep.find("(the recordings determine it to 20 %): 2/3; where it is wider: 1/2") != std::string::npos);
}
