// Recording import (diagnose/recording.hpp) and alignment (diagnose/align.hpp): the formats of the
// issue and every bad input, each checked by its message.
#include "diagnose/align.hpp"
#include "diagnose/recording.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

using namespace diagnose;
static std::string data(const char* f) { return std::string(DEMCAL_TEST_DATA) + "/" + f; }

static std::string error_of(const std::string& file, const RecordingOptions& o = {}) {
    try {
        read_recording(data(file.c_str()), o);
    } catch (const RecordingError& e) {
        return e.what();
    }
    return "";
}

TEST_CASE("Instron CSV: units row, declared speed, synthetic label") {
    const Recording r = read_recording(data("diagnose_instron.csv"));
    CHECK(r.size() == 40);
    CHECK(r.synthetic);
    REQUIRE(r.speed_mm_min);
    CHECK(*r.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));
    // written with 4 mm/s x 0.05 s steps: 240 mm/min to the 4 printed digits
    CHECK(r.speed_from_data_mm_min == doctest::Approx(240.0).epsilon(1e-3));
    CHECK(r.sampling_hz == doctest::Approx(20.0).epsilon(1e-6));
    CHECK(r.force_N.back() == doctest::Approx((39 * 0.2 - 0.4) * 10).epsilon(1e-6));
}

TEST_CASE("Zwick TSV: German names, decimal comma, kN converted, speed in mm/s") {
    const Recording r = read_recording(data("diagnose_zwick.tsv"));
    REQUIRE(r.speed_mm_min);
    CHECK(*r.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));  // 4 mm/s
    CHECK(r.columns.at("force") == "Standardkraft [kN]");
    // last row: (7.8 - 0.4) * 0.01 kN + 1.5 kN = 1.574 kN = 1574 N (5 decimals printed)
    CHECK(r.force_N.back() == doctest::Approx(1574.0).epsilon(1e-6));
    CHECK(r.displacement_mm.back() == doctest::Approx(7.8).epsilon(1e-9));
}

TEST_CASE("semicolon CSV with decimal comma and thousands separators, units in the header") {
    const Recording r = read_recording(data("diagnose_thousands.csv"));
    CHECK(r.force_N.back() == doctest::Approx(1234.5).epsilon(1e-12));
    CHECK(r.force_N[3] == doctest::Approx(300.0).epsilon(1e-12));
    CHECK(r.displacement_mm[11] == doctest::Approx(4.4).epsilon(1e-12));
}

TEST_CASE("parse_number") {
    CHECK(*parse_number("1.234,5", ',') == doctest::Approx(1234.5));
    CHECK(*parse_number("1,234.5", '.') == doctest::Approx(1234.5));
    CHECK(*parse_number("-0,25", ',') == doctest::Approx(-0.25));
    CHECK(*parse_number("1e3", '.') == doctest::Approx(1000));
    CHECK_FALSE(parse_number("1,23.4", '.'));  // a comma that is not a thousands group
    CHECK_FALSE(parse_number("NaN", '.'));
    CHECK_FALSE(parse_number("", '.'));
    CHECK_FALSE(parse_number("12abc", '.'));
}

TEST_CASE("a point between three digits separates thousands only in a column whose other numbers are whole") {
    // whole seconds in the time column, and every force and travel with exactly three decimals,
    // all of them 1 or more: decimals, not thousands (a column of whole numbers is not evidence)
    std::string decimals = "Zeit [s];Weg [mm];Kraft [N]\n";
    for (int i = 0; i < 20; ++i) decimals += fmt::format("{};{}.{:03d};{}.{:03d}\n", i, i + 1, 7 * i, i + 10, 37 * i);
    const Recording d = parse_recording(decimals, "decimals.csv");
    CHECK(d.force_N[1] == doctest::Approx(11.037).epsilon(1e-12));
    CHECK(d.displacement_mm[2] == doctest::Approx(3.014).epsilon(1e-12));
    // a German-locale export with no decimals anywhere (points between thousands): travel in whole
    // µm, force in whole mN, 966 then 1.006 (1006 mN) in one column, one quantity growing
    std::string grouped = "Zeit [s];Weg [um];Kraft [mN]\n";
    auto german = [](int v) { return v < 1000 ? std::to_string(v) : fmt::format("{}.{:03d}", v / 1000, v % 1000); };
    for (int i = 0; i < 20; ++i) grouped += fmt::format("{};{};{}\n", i, german(400 * i), german(900 + 53 * i));
    const Recording g = parse_recording(grouped, "grouped.csv");
    CHECK(g.force_N[3] == doctest::Approx(1.059).epsilon(1e-12));         // "1.059" is 1059 mN, 1.059 N
    CHECK(g.displacement_mm[5] == doctest::Approx(2.0).epsilon(1e-12));   // "2.000" is 2000 µm, 2 mm
    CHECK(g.report().find("the points are read as thousands separators") != std::string::npos);
}

// The standard test of diagnose_formats as rows "time<sep>travel<sep>force" (20 Hz, 240 mm/min,
// 0.3 N baseline, 70.3 N peak at row 50), for the layouts below.
static std::string standard_rows(int n = 80, double time_offset = 0, double travel_offset = 0) {
    std::string s;
    for (int i = 0; i < n; ++i) {
        const double f = i < 15 ? 0.3 + 0.05 * std::sin(1.7 * i) : i <= 50 ? 0.3 + 2.0 * (i - 15) : std::max(10.0, 70.3 - 12.0 * (i - 50));
        s += fmt::format("{:.3f},{:.3f},{:.4f}\n", time_offset + 0.05 * i, travel_offset + 0.2 * i, f);
    }
    return s;
}

TEST_CASE("layouts around the curve: results, markers, page breaks, summary rows, each read or refused by its cause") {
    const std::string header = "Time (s),Extension (mm),Load (N)\n";
    SUBCASE("a results block after the curve, with a specimen number, and the curve's values all 1 or more with 3 decimals") {
        // absolute crosshead position (102.5 mm on) and time after the preload (12 s on): every
        // value has 3 decimals and is above 1; the block's whole test number must not make them thousands
        std::string text = "Zeit [s];Traversenweg absolut [mm];Standardkraft [N]\n";
        for (int i = 0; i < 80; ++i) {
            const double f = i < 15 ? 2.3 : i <= 50 ? 2.3 + 2.0 * (i - 15) : std::max(12.0, 72.3 - 12.0 * (i - 50));
            text += fmt::format("{:.3f};{:.3f};{:.3f}\n", 12.0 + 0.05 * i, 102.5 + 0.2 * i, f);
        }
        std::replace(text.begin(), text.end(), '.', ',');
        text += "\nErgebnisse\nPrüfnummer;Fmax [N]\n20240317;72,300\n";  // a whole test number under the time column
        const Recording r = parse_recording(text, "results_after.csv");
        CHECK(r.size() == 80);
        CHECK(r.force_N[50] == doctest::Approx(72.3).epsilon(1e-12));
        CHECK(r.displacement_mm[1] == doctest::Approx(102.7).epsilon(1e-12));
        CHECK(r.sampling_hz == doctest::Approx(20.0).epsilon(1e-6));
        CHECK(r.report().find("the curve ends at line 82") != std::string::npos);
    }
    SUBCASE("a marker line inside the data: refused, not cut") {
        std::string rows = standard_rows();
        const std::size_t at = [&] { std::size_t p = 0; for (int k = 0; k < 40; ++k) p = rows.find('\n', p) + 1; return p; }();
        rows.insert(at, "\nHold 5 s\n");
        CHECK_THROWS_WITH_AS(parse_recording(header + rows, "marker.csv"),
                             doctest::Contains("the curve stops at 'Hold 5 s', and 40 more rows of numbers as wide as it follow"), RecordingError);
    }
    SUBCASE("a results table as wide as the curve below it: the curve ends at its header; a header-like marker amid the curve is refused") {
        std::string results = "\nSpecimen,Maximum Load (N),Extension at Maximum Load (mm)\n";
        for (int k = 1; k <= 12; ++k) results += fmt::format("{},{:.2f},{:.2f}\n", k, 70.0 + 0.1 * k, 10.0 + 0.01 * k);
        const Recording r = parse_recording(header + standard_rows() + results, "results_below.csv");
        CHECK(r.size() == 80);
        CHECK(r.force_N == parse_recording(header + standard_rows(), "plain.csv").force_N);
        CHECK(r.report().find("the curve ends at line 82: the 13 line(s) after it, from 'Specimen,Maximum Load (N)") != std::string::npos);
        // the same kind of line with the curve going on under it (its time continues): an interruption
        std::string rows = standard_rows();
        const std::size_t at = [&] { std::size_t p = 0; for (int k = 0; k < 40; ++k) p = rows.find('\n', p) + 1; return p; }();
        rows.insert(at, "Segment,Hold\n");
        CHECK_THROWS_WITH_AS(parse_recording(header + rows, "segment.csv"),
                             doctest::Contains("the curve stops at 'Segment,Hold', and 40 more rows of numbers as wide as it follow from line 43"),
                             RecordingError);
    }
    SUBCASE("an end-of-data line, and the header repeated on every page") {
        const Recording end = parse_recording(header + standard_rows() + "End of data\n", "end.csv");
        CHECK(end.size() == 80);
        std::string pages;
        const std::string rows = standard_rows();
        std::size_t p = 0;
        for (int k = 0; k < 80; ++k) {
            if (k % 8 == 0) pages += header + "(s),(mm),(N)\n";
            const std::size_t q = rows.find('\n', p) + 1;
            pages += rows.substr(p, q - p);
            p = q;
        }
        const Recording paged = parse_recording(pages, "pages.csv");
        CHECK(paged.size() == 80);
        CHECK(paged.force_N == parse_recording(header + rows, "plain.csv").force_N);
        // pages of 40 rows, each a recording's worth: one curve, not two
        const std::size_t half = [&] { std::size_t q = 0; for (int k = 0; k < 40; ++k) q = rows.find('\n', q) + 1; return q; }();
        const Recording long_pages = parse_recording(header + rows.substr(0, half) + "\n" + header + rows.substr(half), "long_pages.csv");
        CHECK(long_pages.force_N == paged.force_N);
        // two tests under one header: the clock, or without one the travel, starts again
        CHECK_THROWS_WITH_AS(parse_recording(header + rows.substr(0, half) + header + rows, "two_tests.csv"),
                             doctest::Contains("two_tests.csv:43: the time starts again after the header repeated at line 42 (0 s after 1.95 s)"),
                             RecordingError);
        std::string travel_only, two = "Extension (mm),Load (N)\n";
        std::istringstream in(rows);
        for (std::string line; std::getline(in, line);) travel_only += line.substr(line.find(',') + 1) + "\n";
        const std::size_t half2 = [&] { std::size_t q = 0; for (int k = 0; k < 40; ++k) q = travel_only.find('\n', q) + 1; return q; }();
        CHECK(parse_recording(two + travel_only.substr(0, half2) + two + travel_only.substr(half2), "pages_no_time.csv").size() == 80);
        // two curves under different headers: refused before any row is read
        CHECK_THROWS_WITH_AS(parse_recording(header + rows.substr(0, half) + "\nTime (s),Position (mm),Force (N)\n" + rows, "two_headers.csv"),
                             doctest::Contains("2 curves in one file (headers at lines 1 and 43, with 40 and 80 rows of numbers under them)"),
                             RecordingError);
        CHECK_THROWS_WITH_AS(parse_recording(two + travel_only.substr(0, half2) + two + travel_only, "two_tests_no_time.csv"),
                             doctest::Contains("the travel starts again after the header repeated at line 42 (0 mm after 7.8 mm)"), RecordingError);
    }
    SUBCASE("a summary row at the end: the time's jump refuses it") {
        CHECK_THROWS_WITH_AS(parse_recording(header + standard_rows() + "80.000,15.800,70.3000\n", "summary.csv"),
                             doctest::Contains("the time jumps from 3.95 s to 80 s between two rows"), RecordingError);
    }
    SUBCASE("a summary row at the end without a time column: the peak repeated at the last travel refuses it") {
        // the curve's travel and force only (no clock to jump), as some exports write it
        std::string rows;
        std::istringstream in(standard_rows());
        for (std::string line; std::getline(in, line);) rows += line.substr(line.find(',') + 1) + "\n";
        const std::string two = "Extension (mm),Load (N)\n";
        CHECK(parse_recording(two + rows, "no_time.csv").size() == 80);
        CHECK_THROWS_WITH_AS(parse_recording(two + rows + "15.800,70.3000\n", "summary_no_time.csv"),
                             doctest::Contains("the last row (15.8 mm, 70.3 N) repeats the curve's peak force without the travel advancing"),
                             RecordingError);
        // the displacement at the peak (behind the last travel) is refused the same way
        CHECK_THROWS_WITH_AS(parse_recording(two + rows + "7.000,70.3000\n", "summary_at_peak.csv"), doctest::Contains("a summary row appended"),
                             RecordingError);
        // a test stopped at its peak, the travel advancing, is a curve: read
        std::string rising;
        for (int i = 0; i < 40; ++i) rising += fmt::format("{:.3f},{:.4f}\n", 0.2 * i, i < 15 ? 0.3 : 0.3 + 2.0 * (i - 15));
        CHECK(parse_recording(two + rising + "8.000,50.3000\n", "stopped_at_peak.csv").force_N.back() == doctest::Approx(50.3).epsilon(1e-12));
    }
    SUBCASE("a tared zero among 3-decimal forces is no evidence of thousands separators") {
        std::string text = "Time (s)\tExtension (mm)\tLoad (N)\n0\t0\t0\n";
        for (int i = 1; i < 20; ++i) text += fmt::format("{}\t{}\t{:.3f}\n", i, i, 1.0 + 0.237 * i);
        const Recording r = parse_recording(text, "tared.txt");
        CHECK(r.force_N[1] == doctest::Approx(1.237).epsilon(1e-12));
    }
}

TEST_CASE("preamble speeds: the test's taken, other phases' and other quantities' left as metadata") {
    const std::string curve = "Extension (mm),Load (N)\n" + [] {
        std::string s;
        for (int i = 0; i < 30; ++i) s += fmt::format("{:.3f},{:.4f}\n", 0.2 * i, i < 10 ? 0.3 : 0.3 + 2.0 * (i - 10));
        return s;
    }();
    auto speed_of = [&](const std::string& preamble) { return parse_recording(preamble + curve, "speeds.csv").speed_mm_min; };
    CHECK_FALSE(speed_of("Unloading speed: 500 mm/min\n").has_value());
    CHECK_FALSE(speed_of("Max. crosshead speed: 1000 mm/min\n").has_value());
    CHECK_FALSE(speed_of("Speed of sound: 343 m/s\n").has_value());
    CHECK_FALSE(speed_of("Sampling speed: 20 Hz\nSpeed control: position\n").has_value());
    CHECK(*speed_of("Unloading speed: 500 mm/min\nTest speed: 240 mm/min\n") == doctest::Approx(240.0).epsilon(1e-12));
    CHECK(*speed_of("Geschwindigkeit E-Modul: 1 mm/min\nPrüfgeschwindigkeit: 240 mm/min\n") == doctest::Approx(240.0).epsilon(1e-12));
    CHECK(*speed_of("Crosshead speed: 1,000 mm/min\n") == doctest::Approx(1000.0).epsilon(1e-12));  // a '.' file: a thousands comma
    CHECK(*speed_of("Crosshead speed: 9.449 in/min\n") == doctest::Approx(240.0).epsilon(1e-4));
    CHECK_THROWS_WITH_AS(speed_of("Test speed: 240\n"), doctest::Contains("cannot read a speed with its unit from '240'"), RecordingError);
}

TEST_CASE("preamble: a preload or a speed after a line of two names is an entry of its own, not a results table's row") {
    // A Zwick-style curve (';', decimal commas; 4 mm/s, so 240 mm/min, at 20 Hz) under each preamble.
    const std::string curve = "Prüfzeit;Standardkraft;Traversenweg\ns;N;mm\n" + [] {
        std::string s;
        for (int i = 0; i < 30; ++i) s += fmt::format("{:.2f};{:.3f};{:.3f}\n", 0.05 * i, i < 10 ? 0.6 : 0.6 + 2.0 * (i - 10), 0.2 * i);
        std::replace(s.begin(), s.end(), '.', ',');
        return s;
    }();
    auto read = [&](const std::string& preamble) { return parse_recording(preamble + curve, "preamble.csv"); };
    auto meta = [](const Recording& r, const std::string& key) { return r.metadata.count(key) ? r.metadata.at(key) : "(none)"; };
    // A line of two names, then the preload with its unit in the key: "Preload (N);0,5" has the
    // shape of a two-column table's row, but it is the preload (0,5 N as the file writes it).
    struct TwoNames {
        std::string line, key, value;
    };
    const std::vector<TwoNames> two_names = {{"Specimen;Operator\n", "specimen", "Operator"},
                                             {"Material;Straw\n", "material", "Straw"},
                                             {"Prüfprogramm;Scherversuch\n", "pruefprogramm", "Scherversuch"}};
    for (const auto& [line, key, value] : two_names) {
        CAPTURE(line);
        for (const std::string preload : {"Preload (N);0,5\n", "Vorkraft [N];0,5\n", "Preload (kN);0,0005\n"}) {
            CAPTURE(preload);
            const Recording r = read(line + preload);
            CHECK(r.preload_N.has_value());
            if (r.preload_N) CHECK(*r.preload_N == doctest::Approx(0.5).epsilon(1e-12));  // 0,5 N, or 0,0005 kN x 1000
            CHECK(meta(r, key) == value);  // the two names are a key and its value, not a table's header
        }
        // the same for a speed with its unit in the key: 240 mm/min as written
        const Recording s = read(line + "Speed (mm/min);240\n");
        CHECK(s.speed_mm_min.has_value());
        if (s.speed_mm_min) CHECK(*s.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));
    }
    // a key written "key:" is an entry too, and so is the line under it (before: a table's header)
    const Recording keyed = read("Sample ID:;S1\nWidth (mm);10\n");
    CHECK(meta(keyed, "sample id") == "S1");
    CHECK(meta(keyed, "width (mm)") == "10");
    // A results table of two columns is still read as one: its header may name a speed (the value
    // under it is the speed, 240 mm/min as written), and its row may start with a specimen's name.
    const Recording table = read("Speed (mm/min);Maximum Load (N)\n240;70,3\n");
    REQUIRE(table.speed_mm_min.has_value());
    CHECK(*table.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));
    CHECK(meta(table, "maximum load (n)") == "70,3");
    const Recording named = read("Specimen;Maximum Load (N)\nS1;70,3\n");
    CHECK(meta(named, "specimen") == "S1");
    CHECK(meta(named, "maximum load (n)") == "70,3");
}

TEST_CASE("preamble: a results table whose row starts with a specimen's label naming a speed or a preload is read as the table") {
    // 35882f0 took a lower line whose first cell contains "speed", "geschwindigkeit", ... for an
    // entry of its own, so these tables were split and then refused by the bare-speed rule ("cannot
    // read a speed with its unit from '35.1'"). A key has no digit; these labels number a specimen.
    // The curve: 4 mm/s at 20 Hz, 30 rows, in the file's delimiter and decimal mark.
    auto curve = [](char delim, char mark) {
        std::string s = fmt::format("Time (s){0}Extension (mm){0}Load (N)\n", delim);
        for (int i = 0; i < 30; ++i) s += fmt::format("{:.2f}{}{:.3f}{}{:.3f}\n", 0.05 * i, delim, 0.2 * i, delim, i < 10 ? 0.6 : 0.6 + 2.0 * (i - 10));
        if (mark == ',') {
            std::string out;
            for (const char c : s) out += c == '.' ? ',' : c;
            return out;
        }
        return s;
    };
    auto meta = [](const Recording& r, const std::string& key) { return r.metadata.count(key) ? r.metadata.at(key) : "(none)"; };
    // each table checked on its own: a refusal is a failed check, and the next table is still read
    auto read = [](const std::string& text, const std::string& name) {
        try {
            return parse_recording(text, name);
        } catch (const RecordingError& e) {
            FAIL_CHECK(std::string(e.what()));
            return Recording{};
        }
    };
    // (as /tmp/review/f1_speedname.csv) no speed declared anywhere
    const Recording a = read("Specimen,Maximum Load (N)\nSpeed240-1,35.1\n" + curve(',', '.'), "speed_label.csv");
    CHECK(meta(a, "specimen") == "Speed240-1");
    CHECK(meta(a, "maximum load (n)") == "35.1");
    CHECK_FALSE(a.speed_mm_min.has_value());
    CHECK(a.size() == 30);
    // last row: 0.6 + 2 x 19 N, printed to 3 decimals (exact to rounding)
    if (!a.force_N.empty()) CHECK(a.force_N.back() == doctest::Approx(38.6).epsilon(1e-12));
    // (as f1b_highspeed.csv) the speed from the "# speed:" line after the table, 240 mm/min as written
    const Recording b = read("Specimen label,Maximum Load (N)\nHigh-speed shear 3,35.1\n# speed: 240 mm/min\n" + curve(',', '.'), "high_speed.csv");
    CHECK(meta(b, "specimen label") == "High-speed shear 3");
    CHECK(meta(b, "maximum load (n)") == "35.1");
    CHECK(b.speed_mm_min.has_value());
    if (b.speed_mm_min) CHECK(*b.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));
    CHECK(b.size() == 30);
    // (as f1c_zwick.csv) ';' and decimal commas; the speed from the Prüfgeschwindigkeit line, 240 mm/min as written
    const Recording c = read("Probe;Fmax (N)\nGeschwindigkeitsreihe 240;35,1\nPrüfgeschwindigkeit;240;mm/min\n" + curve(';', ','), "zwick_label.csv");
    CHECK(meta(c, "probe") == "Geschwindigkeitsreihe 240");
    CHECK(meta(c, "fmax (n)") == "35,1");
    CHECK(c.speed_mm_min.has_value());
    if (c.speed_mm_min) CHECK(*c.speed_mm_min == doctest::Approx(240.0).epsilon(1e-12));
    CHECK(c.size() == 30);
    // a speed computed from the data: 0.2 mm per 0.05 s, 240 mm/min (the travel printed to the µm, exact to rounding)
    CHECK(c.speed_from_data_mm_min == doctest::Approx(240.0).epsilon(1e-9));
}

TEST_CASE("sampling: irregular steps give the mean rate and a note, jittered or coarsely printed regular steps none") {
    // Rows at the given times: travel at 4 mm/s, a force flat at 0.3 N to 1 s, then rising by 10 N/s,
    // by 50 N/s from 1.55 s to 1.8 s.
    auto file = [](const std::vector<double>& times, int decimals) {
        std::string s = "Time (s),Extension (mm),Load (N)\n";
        for (double t : times)
            s += fmt::format("{:.{}f},{:.{}f},{:.4f}\n", t, decimals, 4.0 * t, decimals + 1,
                             0.3 + 10.0 * std::max(0.0, t - 1.0) + 40.0 * std::clamp(t - 1.55, 0.0, 0.25));
        return s;
    };
    auto irregular_note = [](const Recording& r) {
        for (const auto& n : r.notes)
            if (n.find("irregular") != std::string::npos) return n;
        return std::string();
    };
    SUBCASE("an event-logged recording: a sample on each 0.1 N change, or every 50 ms where the force is flat") {
        // 20 steps of 50 ms (flat, 1 s), 55 of 10 ms (10 N/s), 125 of 2 ms (50 N/s), 20 of 10 ms (10 N/s)
        std::vector<double> times = {0.0};
        int ms = 0;
        for (const auto& [count, step] : std::vector<std::pair<int, int>>{{20, 50}, {55, 10}, {125, 2}, {20, 10}})
            for (int k = 0; k < count; ++k) times.push_back((ms += step) / 1000.0);
        const Recording r = parse_recording(file(times, 3), "event_logged.csv");
        CHECK(r.size() == 221);  // 220 steps and the first row
        // 220 steps in 2.000 s (20 x 50 + 75 x 10 + 125 x 2 ms): 110 Hz, not the 500 Hz of the median 2 ms step
        CHECK(r.sampling_hz == doctest::Approx(110.0).epsilon(1e-9));
        const std::string note = irregular_note(r);
        CHECK_MESSAGE(note.find("the samples are irregular (event-logged or triggered): time steps 2 to 50 ms, median 2 ms (500 Hz)") == 0, note);
        CHECK_MESSAGE(note.find("the sampling rate given is the mean, 110 Hz (220 steps in 2 s)") != std::string::npos, note);
        CHECK(note.find('\n') == std::string::npos);  // one line
        CHECK(r.report().find("sampling 110 Hz") != std::string::npos);
    }
    SUBCASE("a logger on a 2 ms base period writing after one or two periods: steps of 2 and 4 ms, printed to 0.1 ms") {
        // the pattern 2, 4, 4 ms repeated 100 times: 300 steps in 1.000 s
        std::vector<double> times = {0.0};
        int ms = 0;
        for (int k = 0; k < 300; ++k) times.push_back((ms += k % 3 == 0 ? 2 : 4) / 1000.0);
        const Recording r = parse_recording(file(times, 4), "two_periods.csv");
        // 300 steps in 1.000 s: 300 Hz, not the 250 Hz of the median 4 ms step
        CHECK(r.sampling_hz == doctest::Approx(300.0).epsilon(1e-9));
        CHECK_MESSAGE(irregular_note(r).find("time steps 2 to 4 ms, median 4 ms (250 Hz)") != std::string::npos, irregular_note(r));
    }
    SUBCASE("regular sampling with jittered steps or time stamps: the median rate, no note") {
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::vector<double> steps = {0.0}, stamps;
        for (int k = 1; k <= 1000; ++k) steps.push_back(steps.back() + 0.002 * (1.0 + 0.05 * u(rng)));  // each step 2 ms ±5 %
        for (int k = 0; k <= 1000; ++k) stamps.push_back(0.002 * (k + 0.05 * u(rng)));                // each stamp ±5 % of a step
        for (const auto& [times, name] : {std::pair{steps, "step_jitter.csv"}, std::pair{stamps, "stamp_jitter.csv"}}) {
            CAPTURE(name);
            const Recording r = parse_recording(file(times, 6), name);
            CHECK(irregular_note(r).empty());
            // 500 Hz: the median of steps within 2 ms ±5 % (±10 % with the stamps jittered) lies within them
            CHECK(r.sampling_hz == doctest::Approx(500.0).epsilon(0.1));
        }
    }
    SUBCASE("a regular clock printed to the ms (as Zwick exports write it): steps of 3 and 4 ms, or of 1 and 2, are no irregularity, and the rate is the clock's") {
        for (const double hz : {300.0, 700.0}) {
            CAPTURE(hz);
            std::vector<double> times;
            for (int k = 0; k <= static_cast<int>(2 * hz); ++k) times.push_back(k / hz);
            const Recording r = parse_recording(file(times, 3), "printed_to_ms.csv");
            CHECK(irregular_note(r).empty());
            // The times k/hz over 2 s printed to the ms: 3 and 4 ms steps at 300 Hz (3.33 ms), 1 and
            // 2 ms at 700 Hz (1.43 ms). Their median, 3 or 1 ms, would read 333 or 1000 Hz; their
            // mean spans 2.000 s in 2 x hz steps: the clock's 300 and 700 Hz (1 %: the brief's bound;
            // the printed end time is exact, so it is exact to rounding).
            CHECK(r.sampling_hz == doctest::Approx(hz).epsilon(0.01));
        }
        // a short gap (k = 350 to 363 left out: one step of 21 ms, under the hundred steps refused)
        // stays regular and out of the mean: 1385 steps in 2.000 - 0.021 s, 699.8 Hz (the 1386
        // steps over 2 s, 693 Hz, would be 1 % low)
        std::vector<double> gap;
        for (int k = 0; k <= 1400; ++k)
            if (k < 350 || k > 363) gap.push_back(k / 700.0);
        const Recording g = parse_recording(file(gap, 3), "gap_700.csv");
        CHECK(irregular_note(g).empty());
        CHECK(g.sampling_hz == doctest::Approx(1385 / 1.979).epsilon(1e-6));
    }
}

TEST_CASE("time jumps: a silence is read only from an event-driven logger with the force flat on a side, a summary row or a dropout refused") {
    // An event logger: a sample on each 0.1 N change of the force, checked every 2 ms; rising at
    // 50 N/s that is a sample each 2 ms, falling at 25 N/s each 4 ms, and a flat force hovering on
    // the threshold gives a sample each 10 ms, 0.1 N up or down. The crosshead at 240 mm/min
    // (4 mm/s: 0.008 mm per 2 ms).
    struct Row {
        double t, d, f;
    };
    auto csv = [](const std::vector<Row>& rows, bool travel = true) {
        std::string s = travel ? "Time (s),Extension (mm),Load (N)\n" : "# speed: 240 mm/min\nTime (s),Load (N)\n";
        for (const auto& r : rows)
            s += travel ? fmt::format("{:.3f},{:.4f},{:.4f}\n", r.t, r.d, r.f) : fmt::format("{:.3f},{:.4f}\n", r.t, r.f);
        return s;
    };
    // n more samples step s apart, the force changing by df at each, the travel at 4 mm/s
    auto go = [](std::vector<Row> rows, int n, double df, double step = 0.002) {
        for (int k = 0; k < n; ++k) rows.push_back({rows.back().t + step, rows.back().d + 4 * step, rows.back().f + df});
        return rows;
    };
    // n more samples 10 ms apart, the force hovering: 0.1 N down, up, down, ...
    auto hover = [](std::vector<Row> rows, int n) {
        for (int k = 0; k < n; ++k) rows.push_back({rows.back().t + 0.010, rows.back().d + 0.040, rows.back().f + (k % 2 == 0 ? -0.1 : 0.1)});
        return rows;
    };
    // one sample s seconds after the last, the force changed by df, the travel by travel
    auto after = [](std::vector<Row> rows, double s, double df, double travel) {
        rows.push_back({rows.back().t + s, rows.back().d + travel, rows.back().f + df});
        return rows;
    };
    auto irregular_note = [](const Recording& r) {
        for (const auto& n : r.notes)
            if (n.find("irregular") != std::string::npos) return n;
        return std::string();
    };
    // Flat at 0.3 N before contact: the first sample at 0 s, the next 0.502 s on (251 steps of
    // 2 ms: refused before bec2a8f as a summary row or a gap), 0.1 N up; hovering for 6 samples
    // (60 ms), then up 199 x 0.1 N to 20.3 N at 2 ms and down 100 x 0.1 N to 10.3 N at 4 ms.
    const std::vector<Row> pre_contact = go(go(hover(after({{0.0, 0.0, 0.3}}, 0.502, 0.1, 4 * 0.502), 6), 199, 0.1), 100, -0.1, 0.004);
    SUBCASE("a silent flat stretch before contact: read, and the note says so") {
        const Recording r = parse_recording(csv(pre_contact), "silent_pre_contact.csv");
        CHECK(r.size() == 307);  // the first row, the one after the silence, 6 hovering, 199 up, 100 down
        // the mean rate: 306 steps in 0.502 + 0.060 + 0.398 + 0.400 = 1.360 s, 225.0 Hz (exact to rounding: printed to the ms)
        CHECK(r.sampling_hz == doctest::Approx(306 / 1.36).epsilon(1e-9));
        // 4 mm/s throughout (240 mm/min), travel printed to 0.1 µm
        CHECK(r.speed_from_data_mm_min == doctest::Approx(240.0).epsilon(1e-4));
        const std::string note = irregular_note(r);
        CHECK_MESSAGE(note.find("the samples are irregular (event-logged or triggered): time steps 2 to 502 ms, median 2 ms (500 Hz); "
                                "the sampling rate given is the mean, 225 Hz (306 steps in 1.36 s); silent for up to 0.502 s where the force "
                                "is flat (1 stretch over 100 median steps, the travel advancing at the curve's speed)") == 0,
                      note);
        CHECK(note.find('\n') == std::string::npos);  // one line
        // a last sample 0.5 s after the force went flat (hovering for 6 samples after the fall), the
        // travel at the speed (a logger's sample at the end of the test): read too; the longest
        // silence is still the 0.502 s one
        const Recording end = parse_recording(csv(after(hover(pre_contact, 6), 0.5, 0.0, 4 * 0.5)), "silent_end.csv");
        CHECK(end.size() == 314);
        CHECK_MESSAGE(irregular_note(end).find("silent for up to 0.502 s where the force is flat (2 stretches over 100 median steps") !=
                          std::string::npos,
                      irregular_note(end));
        // the same last sample right after the fall (the force falling 25 N/s into the jump, not
        // flat before it): what the 0.5 s lost cannot be told, refused
        CHECK_THROWS_WITH_AS(parse_recording(csv(after(pre_contact, 0.5, 0.0, 4 * 0.5)), "fall_then_jump.csv"),
                             doctest::Contains("the time jumps from 1.36 s to 1.86 s between two rows (250 sampling steps in one)"), RecordingError);
    }
    SUBCASE("a silence before contact that ends where the rise begins: read (flat on the side before it)") {
        // Flat at 0.3 N: hovering for 6 samples (60 ms), silent for 0.502 s, then the rise at once,
        // 199 x 0.1 N at 2 ms, and down 100 x 0.1 N at 4 ms: the force flat before the jump, rising
        // after it, as an event logger gives a test's contact (a blind event-logged file had this form)
        const std::vector<Row> rows = go(go(after(hover({{0.0, 0.0, 0.3}}, 6), 0.502, 0.1, 4 * 0.502), 199, 0.1), 100, -0.1, 0.004);
        const Recording r = parse_recording(csv(rows), "silence_then_rise.csv");
        CHECK(r.size() == 307);  // the first row, 6 hovering, the one after the silence, 199 up, 100 down
        // the mean rate: 306 steps in 0.060 + 0.502 + 0.398 + 0.400 = 1.360 s (printed to the ms)
        CHECK(r.sampling_hz == doctest::Approx(306 / 1.36).epsilon(1e-9));
        CHECK(irregular_note(r).find("silent for up to 0.502 s where the force is flat") != std::string::npos);
        // the same rise with the samples before the silence rising too (no flat side): refused
        const std::vector<Row> no_flat_side = go(go(after(go({{0.0, 0.0, 0.3}}, 6, 0.1), 0.502, 0.1, 4 * 0.502), 199, 0.1), 100, -0.1, 0.004);
        CHECK_THROWS_AS(parse_recording(csv(no_flat_side), "rise_silence_rise.csv"), RecordingError);
    }
    // Up to 10.3 N at 0.2 s, hovering 6 samples to 0.26 s, flat for 0.402 s (201 steps), then 0.1 N
    // on at 0.662 s, hovering 6 samples, up to 20.3 N and down to 10.3 N at 4 ms: the crosshead
    // moving on (a plateau), or stopped (a hold: the travel 0.008 mm on across the silence).
    auto middle = [&](double df, double travel) {
        return go(go(hover(after(hover(go({{0.0, 0.0, 0.3}}, 100, 0.1), 6), 0.402, df, travel), 6), 99, 0.1), 100, -0.1, 0.004);
    };
    SUBCASE("a silent flat stretch in the middle, the crosshead moving on or holding: read, with the note") {
        const Recording plateau = parse_recording(csv(middle(0.1, 4 * 0.402)), "plateau.csv");
        CHECK(plateau.size() == 313);
        // 312 steps in 0.2 + 0.06 + 0.402 + 0.06 + 0.198 + 0.4 = 1.320 s (times printed to the ms: exact to rounding)
        CHECK(plateau.sampling_hz == doctest::Approx(312 / 1.32).epsilon(1e-9));
        CHECK_MESSAGE(irregular_note(plateau).find("; silent for up to 0.402 s where the force is flat (1 stretch over 100 median steps, the travel "
                                                   "advancing at the curve's speed)") != std::string::npos,
                      irregular_note(plateau));
        const Recording hold = parse_recording(csv(middle(0.1, 0.008)), "hold.csv");
        CHECK(hold.size() == 313);
        CHECK_MESSAGE(irregular_note(hold).find("; silent for up to 0.402 s where the force is flat (1 stretch over 100 median steps, the travel "
                                                "still: a hold)") != std::string::npos,
                      irregular_note(hold));
    }
    SUBCASE("a jump across which the force changes, or the travel does not move at the speed: refused as before") {
        // the force 20 N on across the 0.402 s (a gap in the recording, the curve's rise lost)
        CHECK_THROWS_WITH_AS(parse_recording(csv(middle(20.0, 4 * 0.402)), "force_jump.csv"),
                             doctest::Contains("the time jumps from 0.26 s to 0.662 s between two rows (201 sampling steps in one): a summary row at "
                                               "the end, or a gap in the recording?"),
                             RecordingError);
        // the force flat, but the travel twice the speed's (8 mm/s across)
        CHECK_THROWS_WITH_AS(parse_recording(csv(middle(0.1, 8 * 0.402)), "travel_jump.csv"), doctest::Contains("the time jumps from 0.26 s to 0.662 s"),
                             RecordingError);
        // summary rows at 5 s after the curve (ended at 1.36 s, 10.3 N): the peak repeated, or the
        // last force and travel repeated (a hold's closing sample would look the same: the last
        // step does not count as a hold)
        for (const double f : {20.3, 10.3}) {
            CAPTURE(f);
            std::vector<Row> rows = hover(pre_contact, 6);
            rows.push_back({5.0, rows.back().d, f});
            CHECK_THROWS_WITH_AS(parse_recording(csv(rows), "summary_after_silence.csv"), doctest::Contains("the time jumps from 1.42 s to 5 s between two rows"),
                                 RecordingError);
        }
    }
    SUBCASE("an event logger's dropout over the peak: the force the same at both ends, rising into the jump and falling out of it, refused") {
        // up to 20.3 N at 2 ms, 0.4 s lost, then 0.1 N down and falling at 4 ms; the travel at the
        // speed across. The ends are 0.1 N apart (within flat_within, 0.3 N), the 5 steps before
        // rise 0.5 N and the 5 after fall 0.5 N: not flat on either side
        const auto peak_lost = go(after(go(hover(go({{0.0, 0.0, 0.3}}, 100, 0.1), 6), 100, 0.1), 0.4, -0.1, 4 * 0.4), 150, -0.1, 0.004);
        CHECK_THROWS_WITH_AS(parse_recording(csv(peak_lost), "event_peak_lost.csv"),
                             doctest::Contains("the time jumps from 0.46 s to 0.86 s between two rows (200 sampling steps in one): a summary row"),
                             RecordingError);
    }
    SUBCASE("a regular clock with a dropout is a gap, refused, even where the force is flat on both sides and the travel at the speed") {
        // (1) 1000 Hz, the force 0.3 N to 0.1 s, rising as 34.7 N x ((t - 0.1)/0.5)^1.5 to 35 N at
        // 0.6 s, falling 170 N/s to 1 N at 0.8 s, flat to 1.2 s; the rows 0.450 to 0.684 s lost: the
        // peak gone, 20.54 N rising before and 20.55 N falling after (as /tmp/review/f3c). Read as a
        // flat silence by bec2a8f; refused before it and now.
        auto load = [](double t) {
            return t < 0.1 ? 0.3 : t < 0.6 ? 0.3 + 34.7 * std::pow((t - 0.1) / 0.5, 1.5) : t < 0.8 ? 35.0 - 34.0 * (t - 0.6) / 0.2 : 1.0;
        };
        std::vector<Row> peak;
        for (int k = 0; k <= 1200; ++k)
            if (k < 450 || k > 684) peak.push_back({k / 1000.0, 4 * k / 1000.0, load(k / 1000.0)});
        CHECK_THROWS_WITH_AS(parse_recording(csv(peak), "dropout_over_peak_1k.csv"),
                             doctest::Contains("the time jumps from 0.449 s to 0.685 s between two rows (236 sampling steps in one): a summary row"),
                             RecordingError);
        // (2) 100 Hz, the same curve to 0.8 s, flat at 1 N to 4 s, the rows 1.51 to 3.49 s lost (as
        // /tmp/review/f4): flat on both sides, the travel at the speed, but a regular clock: a
        // dropout, not a logger's silence (bec2a8f read it as event-logged)
        std::vector<Row> tail;
        for (int k = 0; k <= 400; ++k)
            if (k <= 150 || k >= 350) tail.push_back({k / 100.0, 4 * k / 100.0, load(k / 100.0)});
        CHECK_THROWS_WITH_AS(parse_recording(csv(tail), "tail_dropout_100.csv"),
                             doctest::Contains("the time jumps from 1.5 s to 3.5 s between two rows (200 sampling steps in one)"), RecordingError);
        // (3) the pre-contact silence of the first subcase from a 2 ms clock (every step 2 ms, the
        // fixture of bec2a8f's test, which read it): refused now, the clock being regular
        const auto regular = go(go(after({{0.0, 0.0, 0.3}}, 0.502, 0.1, 4 * 0.502), 199, 0.1), 100, -0.1);
        CHECK_THROWS_WITH_AS(parse_recording(csv(regular), "regular_pre_contact.csv"),
                             doctest::Contains("the time jumps from 0 s to 0.502 s between two rows (251 sampling steps in one)"), RecordingError);
    }
    SUBCASE("without a travel column: a flat silence with samples after it is read, one at the last row refused") {
        const Recording r = parse_recording(csv(pre_contact, false), "silent_no_travel.csv");
        CHECK(r.size() == 307);
        CHECK(r.displacement_mm[1] == doctest::Approx(4 * 0.502).epsilon(1e-9));  // 240 mm/min x 0.502 s
        CHECK_MESSAGE(irregular_note(r).find("silent for up to 0.502 s where the force is flat (1 stretch over 100 median steps, no travel column to check)") !=
                          std::string::npos,
                      irregular_note(r));
        // a last row 0.5 s on with the last force, flat before it: a summary row repeating it
        // cannot be told from a silence without the travel, so it is refused
        CHECK_THROWS_WITH_AS(parse_recording(csv(after(hover(pre_contact, 6), 0.5, 0.0, 2.0), false), "summary_no_travel.csv"),
                             doctest::Contains("the time jumps from 1.42 s to 1.92 s between two rows (250 sampling steps in one): a summary row"),
                             RecordingError);
    }
}

TEST_CASE("columns: exact names before names that only contain a role's word, and a unit in two places refused") {
    const std::string rows = standard_rows(30);
    auto with_header = [&](const std::string& h) {
        std::string out = h + "\n";
        std::istringstream in(rows);
        for (std::string l; std::getline(in, l);) out += l + "," + l.substr(l.find(',') + 1) + "\n";  // a 4th and 5th column: travel and force again
        return out;
    };
    // Zwick: Standardweg beside Traversenweg absolut; a crosshead speed and a load cell's temperature are no travel or force
    const Recording z = parse_recording(with_header("Zeit (s),Standardweg (mm),Standardkraft (N),Traversenweg absolut (mm),Load cell temperature (C)"), "z.csv");
    CHECK(z.columns.at("displacement") == "Standardweg [mm]");
    CHECK(z.columns.at("force") == "Standardkraft [N]");
    const Recording c = parse_recording(with_header("Time (s),Extension (mm),Load (N),Crosshead speed (mm/min),Max Load (N)"), "c.csv");
    CHECK(c.columns.at("displacement") == "Extension [mm]");
    CHECK(c.columns.at("force") == "Load [N]");
    CHECK(parse_recording("Time (s),Extension (mm),Load (N)\n(sec),(mm),(N)\n" + rows, "same_unit_twice.csv").size() == 30);  // s and sec: one unit
    CHECK_THROWS_WITH_AS(parse_recording("Time (s),Extension (mm),Load (kN)\n(s),(mm),(N)\n" + rows, "two_units.csv"),
                         doctest::Contains("column 'Load' has the unit 'kN' in the header and 'N' in the units row"), RecordingError);
    // a column in mm that no name places, where there is no displacement column: not replaced by speed x time
    CHECK_THROWS_WITH_AS(parse_recording("# speed: 240 mm/min\nTime (s),Hub (mm),Load (N)\n" + rows, "hub.csv"),
                         doctest::Contains("column 'Hub' is in mm but is not known as the displacement"), RecordingError);
}

TEST_CASE("a clock time column: its unit may be mapped, colons and all") {
    // 22_hhmmss.csv has no unit for its clock column: refused, then read with the unit mapped
    const std::string file = data("diagnose_formats/22_hhmmss.csv");
    CHECK_THROWS_WITH_AS(read_recording(file), doctest::Contains("column 'Time' (time) has no unit"), RecordingError);
    RecordingOptions o;
    o.add_mapping("time=Time:hh:mm:ss.sss");
    REQUIRE(o.time);
    CHECK(o.time->name == "Time");
    CHECK(o.time->unit == "hh:mm:ss.sss");
    const Recording r = read_recording(file, o);
    CHECK(r.time_s[1] == doctest::Approx(0.05).epsilon(1e-12));  // 00:00:00.050
    CHECK(r.sampling_hz == doctest::Approx(20.0).epsilon(1e-6));
    CHECK(r.speed_from_data_mm_min == doctest::Approx(240.0).epsilon(1e-6));
}

TEST_CASE("explicit mapping for unusual names") {
    CHECK(error_of("diagnose_unusual.csv").find("no header row with a force column") != std::string::npos);
    RecordingOptions o;
    o.add_mapping("time=Zeitpunkt:s");
    o.add_mapping("displacement=Hub:mm");
    o.add_mapping("force=Messwert:N");
    const Recording r = read_recording(data("diagnose_unusual.csv"), o);
    CHECK(r.size() == 20);
    CHECK(r.force_N[5] == doctest::Approx(5.0));
    RecordingOptions bad;
    bad.add_mapping("force=Messwert:furlongs");
    CHECK_THROWS_WITH_AS(read_recording(data("diagnose_unusual.csv"), bad), doctest::Contains("unknown force unit 'furlongs'"), RecordingError);
    CHECK_THROWS_WITH_AS(o.add_mapping("weight=Messwert"), doctest::Contains("unknown role 'weight'"), RecordingError);
    // a mapping that names a column the file does not have is told so, not asked for again
    RecordingOptions misspelt = o;
    misspelt.add_mapping("force=Messwerte:N");
    CHECK_THROWS_WITH_AS(read_recording(data("diagnose_unusual.csv"), misspelt),
                         doctest::Contains("--map names the column 'Messwerte', which no line of the file has"), RecordingError);
}

TEST_CASE("bad input: NaN and empty cells name the line and column") {
    const std::string nan = error_of("diagnose_nan.csv");
    CHECK(nan.find("diagnose_nan.csv:11") != std::string::npos);  // 1 comment + header + units + 8th data row
    CHECK(nan.find("column 'Load' is 'NaN'") != std::string::npos);
    const std::string empty = error_of("diagnose_empty_cell.csv");
    CHECK(empty.find("diagnose_empty_cell.csv:13") != std::string::npos);
    CHECK(empty.find("column 'Load' is empty") != std::string::npos);
}

TEST_CASE("bad input: time running backwards") {
    const std::string e = error_of("diagnose_backwards.csv");
    CHECK(e.find("diagnose_backwards.csv:16") != std::string::npos);
    CHECK(e.find("time runs backwards") != std::string::npos);
}

TEST_CASE("bad input: missing units are never assumed") {
    const std::string e = error_of("diagnose_no_units.csv");
    CHECK(e.find("column 'Time' (time) has no unit") != std::string::npos);
    RecordingOptions o;  // units given by mapping instead
    o.add_mapping("time=Time:s");
    o.add_mapping("displacement=Extension:mm");
    o.add_mapping("force=Load:N");
    CHECK(read_recording(data("diagnose_no_units.csv"), o).size() == 20);
}

TEST_CASE("bad input: declared speed against the data") {
    const std::string e = error_of("diagnose_speed_mismatch.csv");
    CHECK(e.find("declared speed 120 mm/min, but its time and displacement columns move at 240 mm/min") != std::string::npos);
    // a speed given with --speed is named so, not as the file's declaration (helper-51's walk-through)
    RecordingOptions o;
    o.speed_mm_min = 100;
    CHECK(error_of("diagnose_speed_mismatch.csv", o).find(": --speed 100 mm/min, but its time and displacement columns move at 240 mm/min") !=
          std::string::npos);
    o.speed_mm_min = 240;
    const Recording given = read_recording(data("diagnose_speed_mismatch.csv"), o);
    CHECK(given.speed_given);
    CHECK(given.report().find("; speed 240 mm/min (--speed)") != std::string::npos);
    const Recording declared = read_recording(data("diagnose_instron.csv"));
    CHECK_FALSE(declared.speed_given);
    CHECK(declared.report().find("; speed 240 mm/min (declared)") != std::string::npos);
}

TEST_CASE("bad input: a recording that never reaches contact") {
    const Recording r = read_recording(data("diagnose_no_contact.csv"));
    CHECK_THROWS_WITH_AS(align_recording(r), doctest::Contains("never reaches contact"), RecordingError);
}

TEST_CASE("bad input: a curve that reaches contact in its last few samples is told so, not told it never reaches contact") {
    // 12 rows rising from the eighth: the rise is plain, what is short is the curve after it (the onset
    // backs up one row, to where the 5-point smoothed force leaves the baseline: 10 mm, 7 samples)
    std::string text = "Time (s),Extension (mm),Load (N)\n";
    for (int i = 0; i < 12; ++i) text += fmt::format("{:.2f},{:.2f},{:.3f}\n", 0.5 * i, 2.0 * i, i < 7 ? 0.3 + 0.01 * (i % 2) : 0.3 + 8.0 * (i - 6));
    const Recording r = parse_recording(text, "short.csv");
    CHECK_THROWS_WITH_AS(align_recording(r), doctest::Contains("short.csv: only 7 samples from contact (at 10 mm) to the end of the recording"),
                         RecordingError);
}

// A test written as machines that count compression negative write it: load and travel both
// negative. sign = +1 gives the same test the usual way round.
static std::string ramp_csv(int sign, bool with_extension = true) {
    std::string s = "# speed: 240 mm/min\n";
    s += with_extension ? "Time,Extension,Load\n(s),(mm),(N)\n" : "Time,Load\n(s),(N)\n";
    for (int i = 0; i < 60; ++i) {
        const double x = 0.2 * i;
        const double f = 0.3 + 0.05 * std::sin(1.7 * i) + (i < 15 ? 0.0 : 2.0 * (i - 15));
        s += with_extension ? fmt::format("{:.2f},{:.2f},{:.4f}\n", 0.05 * i, sign * x, sign * f) : fmt::format("{:.2f},{:.4f}\n", 0.05 * i, sign * f);
    }
    return s;
}

TEST_CASE("compression recorded as negative: refused with the sign to pass, and read with --negate as the usual recording") {
    const Recording usual = parse_recording(ramp_csv(+1), "usual.csv");
    // refused, naming what to pass: both, where the travel recedes and the force falls; the force,
    // where only the travel was reversed (2 N a sample for the last 44 samples: 88 N below the baseline)
    const Recording negative = parse_recording(ramp_csv(-1), "negative.csv");
    CHECK_THROWS_WITH_AS(align_recording(negative), doctest::Contains("it recedes and the force falls: if the machine counts compression and the travel "
                                                                      "into the specimen as negative, pass --negate force,displacement"),
                         RecordingError);
    // travel reversed alone (the force rises as usual): only the displacement named
    std::string travel_reversed = ramp_csv(+1);
    for (std::size_t at = travel_reversed.find("\n(s),(mm),(N)\n") + 13; at < travel_reversed.size();) {
        at = travel_reversed.find(',', at) + 1;  // the Extension cell
        travel_reversed.insert(at, "-");
        at = travel_reversed.find('\n', at) + 1;
    }
    CHECK_THROWS_WITH_AS(align_recording(parse_recording(travel_reversed, "travel.csv")),
                         doctest::Contains("— it recedes: if the machine counts travel into the specimen as negative, pass --negate displacement"), RecordingError);
    RecordingOptions travel_only;
    travel_only.add_negation("displacement");
    CHECK_THROWS_WITH_AS(align_recording(parse_recording(ramp_csv(-1), "negative.csv", travel_only)),
                         doctest::Contains("negative.csv: the force falls 88 N below the baseline"), RecordingError);
    CHECK_THROWS_WITH_AS(align_recording(parse_recording(ramp_csv(-1), "negative.csv", travel_only)),
                         doctest::Contains("pass --negate force"), RecordingError);
    // a recording that never reaches contact is still told so, not told to negate
    CHECK_THROWS_WITH_AS(align_recording(read_recording(data("diagnose_no_contact.csv"))), doctest::Contains("never reaches contact"), RecordingError);
    // read with both reversed: the usual recording, value for value (a sign flip is exact), and said so
    RecordingOptions both;
    both.add_negation("force, displacement");
    const Recording read = parse_recording(ramp_csv(-1), "negative.csv", both);
    CHECK(read.force_N == usual.force_N);
    CHECK(read.displacement_mm == usual.displacement_mm);
    CHECK(read.speed_from_data_mm_min == doctest::Approx(240.0).epsilon(1e-9));  // 0.2 mm per 0.05 s
    CHECK(read.report().find("Load negated (--negate force)") != std::string::npos);
    CHECK(read.report().find("Extension negated (--negate displacement)") != std::string::npos);
    const AlignedRecording a = align_recording(read), b = align_recording(usual);
    CHECK(a.onset_mm == b.onset_mm);
    CHECK(a.peak_N == b.peak_N);
    CHECK(a.notes.size() == b.notes.size() + 2);  // the two negations travel with it into diagnosis.json
    // bad roles, and a displacement to negate that the file does not have
    RecordingOptions bad;
    CHECK_THROWS_WITH_AS(bad.add_negation("torque"), doctest::Contains("--negate 'torque': unknown role 'torque'"), RecordingError);
    CHECK_THROWS_WITH_AS(bad.add_negation(""), doctest::Contains("expected force, displacement"), RecordingError);
    RecordingOptions no_column;
    no_column.add_negation("displacement");
    CHECK_THROWS_WITH_AS(parse_recording(ramp_csv(-1, false), "time_only.csv", no_column),
                         doctest::Contains("--negate displacement, but the recording has no displacement column"), RecordingError);
}

TEST_CASE("one test in many export formats: each read as the same test, or refused naming what is wrong") {
    // tests/data/diagnose_formats (its README, make_formats.py): one synthetic test, 240 mm/min at
    // 20 Hz, 0.3 N baseline, peak 70.3 N, written as Instron, Zwick, MTS, Shimadzu and Excel export it.
    // Expected values come from make_formats.py's definition of the test, not from a run of the reader.
    const std::map<std::string, std::string> refused = {
        {"17_partial_last_row.csv", "17_partial_last_row.csv:82: 2 fields, the header needs at least 3 (a truncated row?)"},
        {"19_strain_only.csv", "no displacement column and no declared speed"},
        {"19u_strain_only_unquoted.csv", "no displacement column and no declared speed"},
        {"20_deformation_percent.csv", "column 'Deformation': unknown displacement unit '%'"},
        {"22_hhmmss.csv", "column 'Time' (time) has no unit"},
        {"25_negative_both.csv", "pass --negate force,displacement"},
        {"25u_negative_both_unquoted.csv", "pass --negate force,displacement"},
        {"26_negative_force.csv", "the force falls 70 N below the baseline"},
        {"26u_negative_force_unquoted.csv", "pass --negate force"},
        {"35_partial_trailing_delim.csv", "35_partial_trailing_delim.csv:82: column 'Load' is empty"},
        {"37_two_test_speeds.tsv", "the preamble declares two test speeds, 'Prüfgeschwindigkeit' 240 mm/min (line 1) and 'Traversengeschwindigkeit' 10 mm/min (line 2)"},
        {"38_two_curves.csv", "64: the time starts again after the header repeated at line 63 (0 s after 2.95 s): two tests under one header"},
        {"44_mixed_decimal_marks.csv", "some numbers have a decimal comma and others a decimal point: export the file again with one mark"},
        {"50_spreadsheet.xlsx", "NUL bytes in a file that is not UTF-16 text: is it a spreadsheet (.xlsx)"},
    };
    // a speed the preamble declares, in its own way (cells, a results table, the unit in the key,
    // beside a preload's speed, after the preload)
    const std::set<std::string> declared = {"03_instron_speed_cells.csv", "03u_speed_cells_unquoted.csv", "05_zwick_kN.tsv", "06_zwick_two_speeds_notime.tsv",
                                            "32_speed_unit_in_key.csv", "40_results_table_speed.csv", "47_speed_after_preload.tsv", "48_quoted_key_cells.csv"};
    // what reading must say it did (a conversion, an encoding)
    const std::map<std::string, std::string> noted = {
        {"04_zwick_latin1.tsv", "read as Latin-1"},      {"31_latin1_micron.tsv", "Weg converted from um (x0.001)"},
        {"28_excel_utf16.txt", "read as UTF-16 (little-endian)"}, {"15_shimadzu_kgf.csv", "Force converted from kgf (x9.80665)"},
        {"18_lbf_inch.csv", "Extension converted from in (x25.4)"}, {"05_zwick_kN.tsv", "Standardkraft converted from kN (x1000)"},
        {"39_results_after.csv", "the curve ends at line 82: the 3 line(s) after it, from 'Results', are not read"},
        {"41_utf16_no_bom.txt", "read as UTF-16 (little-endian) without its byte-order mark"},
        {"43_comma_thousands_mN.csv", "the commas are read as thousands separators"},
        {"49_utf8_stray_byte.csv", "1 byte(s) that are not UTF-8 read as Latin-1"},
        {"22b_hhmmss_unit.csv", "Time read as clock times (hh:mm:ss), in seconds"},
        {"22c_hhmmss_s.csv", "Time read as clock times (hh:mm:ss), in seconds"},
    };
    const std::filesystem::path dir = data("diagnose_formats");
    int read = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        const std::string name = entry.path().filename().string();
        if (name == "README.md" || name == "make_formats.py") continue;
        CAPTURE(name);
        const auto no = refused.find(name);
        if (no != refused.end()) {
            std::string message;
            try {
                align_recording(read_recording(entry.path()));
            } catch (const RecordingError& e) {
                message = e.what();
            }
            CHECK_MESSAGE(message.find(no->second) != std::string::npos, message);
            continue;
        }
        const Recording r = read_recording(entry.path());
        const AlignedRecording a = align_recording(r);
        ++read;
        // 70.3 N less the 0.3 N baseline; the files print 3-5 decimals (kN at 4 significant digits)
        CHECK(a.peak_N == doctest::Approx(70.0).epsilon(2e-4));
        CHECK(r.speed() == doctest::Approx(240.0).epsilon(1e-3));
        if (r.columns.count("time")) CHECK(r.sampling_hz == doctest::Approx(20.0).epsilon(1e-6));  // from a time column, not made from the speed
        CHECK(r.size() == 80);
        CHECK(a.onset_mm > 2.3);  // the rise starts at sample 15, 3.0 mm
        CHECK(a.onset_mm < 3.1);
        if (declared.count(name)) CHECK(r.speed_mm_min.has_value());
        const auto note = noted.find(name);
        if (note != noted.end()) CHECK_MESSAGE(r.report().find(note->second) != std::string::npos, r.report());
    }
    CHECK(read == 48);  // every file not refused was read (62 in all)
}

TEST_CASE("alignment: onset, baseline and noise of a synthetic ramp") {
    // 200 baseline samples at 2.5 N with SD 0.1 N, then a 10 N/mm ramp from x = 1 mm.
    std::mt19937_64 g(3);
    std::normal_distribution<double> e(0.0, 0.1);
    std::string csv = "Time,Extension,Load\n(s),(mm),(N)\n";
    for (int i = 0; i < 600; ++i) {
        const double x = i * 0.005;
        const double f = 2.5 + (x > 1.0 ? 10 * (x - 1.0) : 0) + e(g);
        csv += std::to_string(x / 4.0) + "," + std::to_string(x) + "," + std::to_string(f) + "\n";
    }
    const AlignedRecording a = align_recording(parse_recording(csv, "ramp"));
    // baseline: median of ~160 samples, SE ~ 0.1*1.25/sqrt(160) = 0.01 N; 4 SE
    CHECK(a.baseline_N == doctest::Approx(2.5).epsilon(0.04 / 2.5).scale(0));
    // noise SD from 160 samples: relative SE 1/sqrt(2*160) = 5.6 %; 4 SE
    CHECK(a.noise.sigma_N == doctest::Approx(0.1).epsilon(0.23).scale(0));
    // onset: threshold 5 SD = 0.05 mm of ramp, backed up to 1 SD: within 0.06 mm of the true 1.0 mm
    CHECK(std::abs(a.onset_mm - 1.0) < 0.06);
    CHECK(a.noise.source.find("pre-contact baseline") != std::string::npos);

    // The pre-contact samples kept for the fits: by default as far before the onset as the peak (at
    // the end, ~2 mm after it) lies after it, so all ~200 of the 1 mm before the onset.
    REQUIRE(a.contact_index > 0);
    CHECK(a.contact_index == a.pre_contact_samples);
    CHECK(a.x_mm[a.contact_index] == 0.0);
    CHECK(a.x_mm.front() == doctest::Approx(-a.onset_mm).epsilon(1e-9));
    double pre_mean = 0;
    for (std::size_t i = 0; i < a.contact_index; ++i) pre_mean += a.force_N[i] / a.contact_index;
    // baseline removed: their mean is 0 within the baseline's 0.04 N above plus 4 SE of 0.1 / sqrt(200)
    CHECK(std::abs(pre_mean) < 0.07);
    // every baseline sample is among those kept: the fits compare them, and no prior repeats them
    CHECK(a.baseline_samples > 100);
    CHECK(a.baseline_samples_not_kept == 0);
    // a quarter of the travel to the peak: back to 0.25 x ~2 mm = ~0.5 mm before the onset, to within a
    // sample (0.005 mm)
    AlignOptions quarter;
    quarter.pre_contact_span = 0.25;
    const AlignedRecording q = align_recording(parse_recording(csv, "ramp"), quarter);
    CHECK(q.x_mm.front() >= -0.25 * q.x_peak_mm - 1e-9);
    CHECK(q.x_mm.front() < -0.25 * q.x_peak_mm + 0.0051);
    CHECK(q.contact_index < a.contact_index);
    // the baseline samples before the kept ones (x < ~0.5 mm: ~100 of the ~160) are what a prior
    // on the baseline correction may still use; their median less the baseline is 0 within 4 SE of
    // the two medians (0.1 x 1.2533 / sqrt(100) and / sqrt(160): 0.0125 and 0.0099 N)
    CHECK(q.baseline_samples_not_kept == std::min(q.baseline_samples, q.pre_contact_samples - q.contact_index));
    CHECK(q.baseline_samples_not_kept > 80);
    CHECK(q.baseline_samples_not_kept < 120);
    CHECK(std::abs(q.baseline_not_kept_N) < 4 * (0.0125 + 0.0099));
    // none: the samples from the onset on, as before this option
    AlignOptions none;
    none.pre_contact_span = 0;
    const AlignedRecording z = align_recording(parse_recording(csv, "ramp"), none);
    CHECK(z.contact_index == 0);
    CHECK(z.x_mm.front() == 0.0);
    CHECK(z.x_mm.size() + a.contact_index == a.x_mm.size());
    // from the onset on, no baseline sample is compared: the prior has them all, centred where the
    // baseline was taken (the same samples' median)
    CHECK(z.baseline_samples_not_kept == z.baseline_samples);
    CHECK(z.baseline_not_kept_N == 0.0);
    AlignOptions bad;
    bad.pre_contact_span = -1;
    CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("'pre_contact_span' must be >= 0"), RecordingError);
}

TEST_CASE("second_difference_sigma: white noise on a line or a parabola, and the bias of bends that change") {
    // A line has no second differences, a parabola a constant one, which the median takes out: on
    // 2000 samples of white noise (SD 1.5 N) the MAD estimate recovers the SD in both. Its
    // relative SE is ~1.2 / sqrt(n) = 2.7 %; 3 SE.
    std::mt19937_64 g(7);
    std::normal_distribution<double> e(0.0, 1.5);
    std::vector<double> line, parabola, bends;
    for (int i = 0; i < 2000; ++i) {
        const double noise = e(g), x = i;
        line.push_back(3.0 + 0.25 * x + noise);
        parabola.push_back(3.0 + 1.0 * x * x + noise);                          // d2 = 2 N everywhere
        bends.push_back(3.0 + (i < 1000 ? 1.0 : -1.0) * (x - 1000) * (x - 1000) + noise);  // d2 = +2 N, then -2 N
    }
    CHECK(second_difference_sigma(line) == doctest::Approx(1.5).epsilon(0.08));
    CHECK(second_difference_sigma(parabola) == doctest::Approx(1.5).epsilon(0.08));
    // Bends that change sign are read as noise: d2 ~ N(+-2, 6 x 1.5^2), an SD of sqrt(1.5^2 + 2^2 / 6)
    // = 1.71 N; a coarse recording's toe, peak and drop do the same (docs/DIAGNOSE.md, Noise).
    CHECK(second_difference_sigma(bends) > 1.6);
    CHECK(second_difference_sigma({1.0, 2.0, 3.0, 4.0, 5.0, 6.0}) == 0.0);  // fewer than 5 differences: no estimate
}

TEST_CASE("residual windows: none in pure noise, one located offset") {
    std::mt19937_64 g(11);
    std::normal_distribution<double> e(0.0, 0.2);
    std::vector<double> x, f, r0, r1;
    for (int i = 0; i < 2000; ++i) {
        x.push_back(i * 0.002);
        f.push_back(10 * std::min(x.back(), 2.0) * (x.back() < 3.0 ? 1.0 : 0.1));
        const double n = e(g);
        r0.push_back(n);
        r1.push_back(n + ((x.back() > 3.2 && x.back() < 3.6) ? 1.0 : 0.0));
    }
    Noise noise;
    noise.sigma_N = 0.2;
    const Phases ph = phases_of(x, f);
    CHECK(residual_windows(x, r0, noise, ph).empty());
    const auto w = residual_windows(x, r1, noise, ph);
    REQUIRE(w.size() >= 1);
    CHECK(w[0].phase == "tail");
    CHECK(w[0].mean_residual_N > 0.7);  // diluted at most by the smoothing at the window's edges
    CHECK(std::abs(w[0].from_mm - 3.2) < 0.05);
    CHECK(w[0].describe().find("the recording carries") != std::string::npos);
}

TEST_CASE("significance_z: min_z, or the two-sided Bonferroni z where that is larger") {
    // Normal quantiles (Abramowitz & Stegun, table 26.1): z(1 - 0.001/2) = 3.2905, z(1 - 0.001/4) =
    // 3.4808; both below min_z = 4, so 4 stands. With min_z 3: the quantiles themselves, to 1e-3.
    CHECK(significance_z(1) == doctest::Approx(4.0).epsilon(1e-12));
    CHECK(significance_z(2) == doctest::Approx(4.0).epsilon(1e-12));
    AlignOptions o;
    o.min_z = 3.0;
    CHECK(significance_z(1, o) == doctest::Approx(3.2905).epsilon(1e-3));
    CHECK(significance_z(2, o) == doctest::Approx(3.4808).epsilon(1e-3));
    CHECK(significance_z(0, o) == doctest::Approx(3.2905).epsilon(1e-3));  // no tests counts as one
}

TEST_CASE("tail_trend: the least-squares slope over the tail, its standard error, and no trend in noise") {
    // A test of 6 mm whose force drops below 20 % of its peak at 3 mm; the residual beyond carries
    // white noise (SD 0.2 N) and, in the second case, a drift of 0.3 N/mm. The slope's SE is
    // sigma / sqrt(sum (x - mean x)^2), with 1500 samples over 3 mm: 0.2 / sqrt(1500 x 3^2 / 12) =
    // 0.00596 N/mm (the variance of a uniform spacing), so a 0.3 N/mm drift has z near 50.
    std::mt19937_64 g(5);
    std::normal_distribution<double> e(0.0, 0.2);
    std::vector<double> x, f, flat, drift;
    for (int i = 0; i < 3000; ++i) {
        x.push_back(i * 0.002);
        f.push_back(x.back() < 3.0 ? 10 * std::min(x.back(), 2.0) : 1.0);
        const double n = e(g);
        flat.push_back(n + 0.5);  // an offset is no trend
        drift.push_back(n + 0.3 * x.back());
    }
    Noise noise;
    noise.sigma_N = 0.2;
    const Phases ph = phases_of(x, f);
    const TailTrend t0 = tail_trend(x, flat, noise, ph);
    // the samples beyond the drop's end (phases_of smooths the force, so it ends just after 3 mm)
    std::size_t beyond = 0;
    for (double xi : x) beyond += xi > ph.drop_end_mm;
    REQUIRE(ph.drop_end_mm == doctest::Approx(3.0).epsilon(0.02));
    CHECK(t0.samples == beyond);
    CHECK(t0.from_mm > ph.drop_end_mm);
    CHECK(t0.from_mm - ph.drop_end_mm < 0.0021);
    const double span = t0.to_mm - t0.from_mm;
    CHECK(t0.se_N_per_mm == doctest::Approx(0.2 / std::sqrt(beyond * span * span / 12)).epsilon(0.01));
    CHECK(std::abs(t0.z) < significance_z(1));  // 4 SE: noise alone crosses it with p < 1e-4
    const TailTrend t1 = tail_trend(x, drift, noise, ph);
    CHECK(t1.slope_N_per_mm == doctest::Approx(0.3).epsilon(0.05));  // 0.3 +- 3 SE (0.018)
    CHECK(t1.z > 40);
    CHECK(t1.describe().find("mm, by 0.3") != std::string::npos);
    // AR(1) noise carries fewer independent samples: at rho 0.6 the efficiency is 0.25, the SE doubles
    noise.rho1 = 0.6;
    CHECK(tail_trend(x, drift, noise, ph).se_N_per_mm == doctest::Approx(2 * t0.se_N_per_mm).epsilon(1e-9));
    // too short a tail: no estimate
    const std::vector<double> xs(x.begin(), x.begin() + 1505), fs(f.begin(), f.begin() + 1505), rs(drift.begin(), drift.begin() + 1505);
    CHECK(tail_trend(xs, rs, noise, phases_of(xs, fs)).samples == 0);
}

TEST_CASE("alignment: a test that starts at its declared preload has no baseline to take of its first samples") {
    // A Zwick-style export (decimal commas) at 240 mm/min, 100 Hz (0.04 mm a row), zeroed at a 0.5 N
    // preload: the first row already reads 0.6 N, the force then rises by 10 N/mm to 30.6 N at 3 mm
    // and drops. Without the preload line its first samples below 2 % of the range are taken for a
    // baseline (their median, well above 0): the check that the case can fail. With `flat_rows`
    // rows of 0 N first, the test starts before contact.
    const auto csv = [](const std::string& preload_line, int flat_rows) {
        // (the preload line first; after the line of two names below, see the check further on)
        std::string s = preload_line + "Prüfprogramm;Scherversuch\nPrüfgeschwindigkeit;240;mm/min\n\nPrüfzeit;Standardkraft;Traversenweg\ns;N;mm\n";
        for (int i = 0; i <= 750 + flat_rows; ++i) {
            const double t = i * 0.01, x = 0.04 * i, xs = 0.04 * (i - flat_rows);
            const double f = i < flat_rows ? 0.0 : std::max(0.0, 0.6 + 10.0 * std::min(xs, 3.0) - (xs > 3.0 ? 25.0 * (xs - 3.0) : 0.0));
            s += fmt::format("{:.4f};{:.3f};{:.4f}\n", t, f + 0.02 * ((i * 7919) % 13 - 6) / 6.0, x);
        }
        for (auto& c : s)
            if (c == '.') c = ',';
        return s;
    };
    const AlignedRecording with = align_recording(parse_recording(csv("Vorkraft;0,5;N\n", 0), "preload.csv"));
    CHECK(with.baseline_N == 0.0);
    CHECK(with.baseline_samples == 0);
    CHECK(with.onset_mm == 0.0);
    REQUIRE_FALSE(with.notes.empty());
    CHECK(with.notes.back().find("the test starts at its declared preload (0.5 N") == 0);
    CHECK(align_recording(parse_recording(csv("", 0), "no_preload.csv")).baseline_N > 0.4);  // the preload read as a baseline
    // Other spellings: a unit in the key, kN. A preload's speed is no preload; without a unit, not taken.
    CHECK(align_recording(parse_recording(csv("Preload (N);0,5\n", 0), "p.csv")).baseline_N == 0.0);
    CHECK(align_recording(parse_recording(csv("Preload;0,0005;kN\n", 0), "p.csv")).baseline_N == 0.0);
    // the preload after "Prüfprogramm;Scherversuch", a line of two names: still the preload, not a
    // results table's row (baseline exactly 0: taken as tared, as above)
    std::string after = csv("", 0);
    after.insert(after.find("Prüfgeschwindigkeit"), "Preload (N);0,5\n");
    CHECK(align_recording(parse_recording(after, "p.csv")).baseline_N == 0.0);
    CHECK(align_recording(parse_recording(csv("Geschwindigkeit Vorkraft;10;mm/min\n", 0), "p.csv")).baseline_N > 0.4);
    CHECK(align_recording(parse_recording(csv("Vorkraft;0,5\n", 0), "p.csv")).baseline_N > 0.4);
    // A preload declared, but the recording starting 1.2 mm before contact: the baseline is its own
    // (the 0 N stretch, within the noise added), and the onset where the force rises.
    const AlignedRecording early = align_recording(parse_recording(csv("Vorkraft;0,5;N\n", 30), "early.csv"));
    CHECK(std::abs(early.baseline_N) < 0.03);
    CHECK(early.baseline_samples > 0);
    CHECK(early.onset_mm == doctest::Approx(1.2).epsilon(0.05));
}
