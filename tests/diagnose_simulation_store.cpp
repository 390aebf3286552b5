// diagnose/simulation_store.hpp: the runs kept on disk, read back bit for bit, and a diagnosis
// that resumes from them. The simulator is the fibre-bundle stand-in (quick); runs under the
// sanitizers too.
#include "diagnose/bundle.hpp"
#include "diagnose/simulation_store.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <unistd.h>

using namespace diagnose;
namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("demcal_test_simulation_store_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    return d;
}
// The stand-in, counting the runs it is asked for.
Simulator counting(std::shared_ptr<std::atomic<int>> calls) {
    Simulator s = bundle_simulator(BundleParams{});
    s.run = [run = s.run, calls](double v, double a, double b, const Physics& physics) {
        ++*calls;
        return run(v, a, b, physics);
    };
    return s;
}
std::size_t files_in(const fs::path& d) {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(d)) n += e.is_regular_file() ? 1 : 0;
    return n;
}
}  // namespace

TEST_CASE("curve_exact_csv: every double read back as it was written") {
    dem::Curve c;
    // values whose shortest decimal form needs 17 digits, a tiny and a huge one, and an extra column
    c.extra_names = {"force_x_N"};
    c.add(0.1, 1.0 / 3.0, 2.0 / 3.0, {1e-300});
    c.add(0.30000000000000004, 0.7071067811865476, 1e300, {-0.0});
    c.add(1, 2, 35.68, {std::nextafter(1.0, 2.0)});
    const auto back = curve_from_exact_csv(curve_exact_csv(c));
    REQUIRE(back.has_value());
    CHECK(back->time_s == c.time_s);  // exact: == on doubles, no tolerance
    CHECK(back->displacement_mm == c.displacement_mm);
    CHECK(back->force_N == c.force_N);
    CHECK(back->extra_names == c.extra_names);
    CHECK(back->extra == c.extra);
    // the 9 digits of dem::Curve::to_csv would not do: 1/3 comes back another double
    CHECK(curve_from_exact_csv(c.to_csv())->displacement_mm[0] != c.displacement_mm[0]);
    // not a whole curve: a cut row, a cell that is not a number, another header
    std::string cut = curve_exact_csv(c);
    cut.resize(cut.rfind(',') - 1);  // the last row one cell short
    CHECK_FALSE(curve_from_exact_csv(cut).has_value());
    CHECK_FALSE(curve_from_exact_csv("time_s,displacement_mm,force_N\n1,2,x\n").has_value());
    CHECK_FALSE(curve_from_exact_csv("displacement_mm,force_N\n1,2\n").has_value());
}

TEST_CASE("stored: a run simulated once, then read back, and other arguments or another model are other runs") {
    const fs::path dir = fresh_dir("runs");
    auto calls = std::make_shared<std::atomic<int>>(0);
    auto counts = std::make_shared<StoreCounts>();
    const Simulator s = stored(counting(calls), dir, "model A", counts);
    const Physics softening = {{"softening_ratio", 1.2}};
    const dem::Curve first = s.run(240, 1.0, 1.0, softening);
    CHECK(*calls == 1);
    CHECK(files_in(dir) == 1);  // no temporary file left
    const dem::Curve again = s.run(240, 1.0, 1.0, softening);
    CHECK(*calls == 1);
    CHECK(again.force_N == first.force_N);
    CHECK(again.displacement_mm == first.displacement_mm);
    CHECK(counts->read == 1);
    CHECK(counts->simulated == 1);
    // a scale one ulp away is another run
    s.run(240, std::nextafter(1.0, 2.0), 1.0, softening);
    CHECK(*calls == 2);
    // the same arguments for another model: simulated, not read
    auto counts_b = std::make_shared<StoreCounts>();
    const Simulator other = stored(counting(calls), dir, "model B", counts_b);
    other.run(240, 1.0, 1.0, softening);
    CHECK(*calls == 3);
    CHECK(counts_b->read == 0);
    CHECK(files_in(dir) == 3);
    fs::remove_all(dir);
}

TEST_CASE("stored: a damaged file is simulated again and replaced") {
    const fs::path dir = fresh_dir("damaged");
    auto calls = std::make_shared<std::atomic<int>>(0);
    auto counts = std::make_shared<StoreCounts>();
    const Simulator s = stored(counting(calls), dir, "model", counts);
    const dem::Curve first = s.run(120, 1.0, 1.0, {});
    const fs::path file = fs::directory_iterator(dir)->path();
    const auto size = fs::file_size(file);
    // cut as a full disk or a stopped copy might leave it: half-way, and so that only the last
    // row's last number loses digits (its cells still parse: only the end line tells)
    std::ifstream in(file, std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    const std::size_t last_row_end = whole.rfind("\n# end ");
    for (const std::uintmax_t cut : {static_cast<std::uintmax_t>(size / 2), static_cast<std::uintmax_t>(last_row_end - 3)}) {
        fs::resize_file(file, cut);
        const int before = *calls;
        const dem::Curve again = s.run(120, 1.0, 1.0, {});
        CHECK(*calls == before + 1);
        CHECK(again.force_N == first.force_N);
        CHECK(fs::file_size(file) == size);
        s.run(120, 1.0, 1.0, {});
        CHECK(*calls == before + 1);  // whole again
    }
    CHECK(counts->unreadable == 2);
    fs::remove_all(dir);
}

TEST_CASE("stored: the directory is made with the first run, and one that cannot be made is named") {
    const fs::path dir = fresh_dir("blocked");
    const Simulator s = stored(bundle_simulator(BundleParams{}), dir / "simulations", "m", nullptr);
    CHECK_FALSE(fs::exists(dir));  // nothing written before a run
    s.run(240, 1.0, 1.0, {});
    CHECK(files_in(dir / "simulations") == 1);
    std::ofstream(dir / "file") << "x";
    const Simulator blocked = stored(bundle_simulator(BundleParams{}), dir / "file" / "simulations", "m", nullptr);
    const std::string expected = (dir / "file" / "simulations").string() + ": cannot create the directory";
    CHECK_THROWS_WITH_AS(blocked.run(240, 1.0, 1.0, {}), doctest::Contains(expected.c_str()), RecordingError);
    fs::remove_all(dir);
}

TEST_CASE("stored: a run that cannot be written is named, and nothing of it is left") {
    const fs::path dir = fresh_dir("unwritable");
    const Simulator s = stored(bundle_simulator(BundleParams{}), dir, "m", nullptr);
    s.run(240, 1.0, 1.0, {});
    const fs::path file = fs::directory_iterator(dir)->path();
    // the run's name taken by a folder with a file in it: no rename can replace it, as root too
    fs::remove(file);
    fs::create_directory(file);
    std::ofstream(file / "x") << "x";
    const std::string expected = file.string() + ": cannot write the simulation kept for a rerun";
    CHECK_THROWS_WITH_AS(s.run(240, 1.0, 1.0, {}), doctest::Contains(expected.c_str()), RecordingError);
    CHECK(files_in(dir) == 0);  // its temporary file removed
    fs::remove_all(dir);
}

TEST_CASE("stored: the temporary files a kill left behind are removed when the store is opened, a writer's at work is not") {
    const fs::path dir = fresh_dir("stale");
    const Simulator s = stored(bundle_simulator(BundleParams{}), dir, "m", nullptr);
    s.run(240, 1.0, 1.0, {});
    const fs::path kept = fs::directory_iterator(dir)->path();
    // as write_run names them: the run's file, ".tmp", the process and the thread
    const fs::path stale = kept.string() + ".tmp4242.17";
    const fs::path young = kept.string() + ".tmp4243.18";
    std::ofstream(stale) << "time_s,displacement_mm,force_N\n0,0,";  // cut off mid-row
    std::ofstream(young) << "time_s,displacement_mm,force_N\n";
    fs::last_write_time(stale, fs::file_time_type::clock::now() - std::chrono::minutes(2));
    fs::last_write_time(young, fs::file_time_type::clock::now() - std::chrono::seconds(5));
    auto counts = std::make_shared<StoreCounts>();
    const Simulator reopened = stored(bundle_simulator(BundleParams{}), dir, "m", counts);
    CHECK(counts->stale_removed == 1);
    CHECK_FALSE(fs::exists(stale));
    CHECK(fs::exists(young));
    CHECK(fs::exists(kept));  // the finished run stays, and is read back
    reopened.run(240, 1.0, 1.0, {});
    CHECK(counts->read == 1);
    // a store on a directory not made yet removes nothing and makes nothing
    auto none = std::make_shared<StoreCounts>();
    stored(bundle_simulator(BundleParams{}), dir / "later", "m", none);
    CHECK(none->stale_removed == 0);
    CHECK_FALSE(fs::exists(dir / "later"));
    fs::remove_all(dir);
}

TEST_CASE("a diagnosis cut off resumes from the runs kept: the same diagnosis, only the missing runs simulated") {
    BundleParams truth;
    truth.compliance_mm_per_N = 0.02;
    Inputs in;
    in.recordings.push_back(parse_recording(synthetic_recording_csv(truth, 240, 1.0, 100, 0.5, 0.3, 9, "test"), "rec.csv"));
    Options o;
    o.starts = 2;
    o.max_evaluations = 600;
    o.candidates = {"machine_compliance", "bond_softening"};
    const fs::path dir = fresh_dir("diagnosis");
    auto comparable = [](const Diagnosis& d) {
        nlohmann::json j = d.to_json();
        j.erase("wall_s");
        j.erase("simulations");  // the runs' times
        return j.dump();
    };
    auto calls = std::make_shared<std::atomic<int>>(0);
    in.simulator = stored(counting(calls), dir, "stand-in", nullptr);
    const Diagnosis fresh = diagnose::diagnose(o, in);
    REQUIRE(fresh.verdict == "machine_compliance");  // the control: a diagnosis with a profile and a full run
    const int simulated = *calls;
    REQUIRE(simulated > 10);
    CHECK(files_in(dir) == static_cast<std::size_t>(simulated));

    // run again: nothing simulated, the same diagnosis
    *calls = 0;
    auto counts = std::make_shared<StoreCounts>();
    in.simulator = stored(counting(calls), dir, "stand-in", counts);
    const Diagnosis rerun = diagnose::diagnose(o, in);
    CHECK(*calls == 0);
    CHECK(counts->read == simulated);
    CHECK(comparable(rerun) == comparable(fresh));

    // cut off: half of the runs kept, the others lost
    std::size_t k = 0;
    for (const auto& e : fs::directory_iterator(dir))
        if (k++ % 2 == 0) fs::remove(e.path());
    const int lost = simulated - static_cast<int>(files_in(dir));
    *calls = 0;
    const Diagnosis resumed = diagnose::diagnose(o, in);
    CHECK(*calls == lost);
    CHECK(comparable(resumed) == comparable(fresh));
    fs::remove_all(dir);
}
