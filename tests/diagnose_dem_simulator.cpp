// diagnose/dem_simulator.hpp: the parameter set of `diagnose --params` checked against its config
// (read_calibrated_parameters). The simulator itself runs in tests/calibrate_diagnose_dem.cpp.
#include "diagnose/dem_simulator.hpp"

#include "calibrate/config.hpp"
#include "calibrate/store.hpp"
#include "diagnose/recording.hpp"

#include <doctest/doctest.h>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

// tests/data/calibrate_model.toml (the stand-in's config) with `from` replaced by `to`
calibrate::Config config(const std::string& from = "", const std::string& to = "") {
    std::ifstream in(std::string(DEMCAL_TEST_DATA) + "/calibrate_model.toml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!from.empty()) {
        const auto at = text.find(from);
        REQUIRE(at != std::string::npos);
        text.replace(at, from.size(), to);
    }
    return calibrate::parse_config(text, "cfg.toml");
}

// The stand-in's five factors at values inside their ranges, `radius` for the bond radius.
std::string set_text(const std::string& radius, const std::string& header = "") {
    return header + "bonds.normal_stiffness_N_m3 = 4e10\nbonds.tangential_stiffness_N_m3 = 4e10\nbonds.critical_normal_stress_Pa = 1e12\n"
                    "bonds.critical_tangential_stress_Pa = 1e12\nbonds.radius_mm = " + radius + "\n";
}

fs::path write(const std::string& name, const std::string& text) {
    const fs::path dir = fs::temp_directory_path() / ("demcal_dem_simulator_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
}

std::string refusal(const fs::path& set, const calibrate::Config& cfg) {
    try {
        (void)diagnose::read_calibrated_parameters(set.string(), cfg);
    } catch (const diagnose::RecordingError& e) {
        return e.what();
    }
    return "(read)";
}

}  // namespace

TEST_CASE("a factor inside its range is read, just outside it read with a note naming the line, beyond a decade refused") {
    const calibrate::Config cfg = config();  // bond_radius in [0.35, 0.70] mm
    std::vector<std::string> notes;
    auto p = diagnose::read_calibrated_parameters(write("in.toml", set_text("0.5")).string(), cfg, &notes);
    CHECK(p.at("bonds.radius_mm") == "0.5");
    CHECK(notes.empty());
    // at a bound exactly: inside
    (void)diagnose::read_calibrated_parameters(write("edge.toml", set_text("0.7")).string(), cfg, &notes);
    CHECK(notes.empty());
    // where a steepest path may end, and within a decade below: notes on line 5
    for (const std::string& v : {"0.9", "6.9", "0.036"}) {
        notes.clear();
        const fs::path f = write("out.toml", set_text(v));
        p = diagnose::read_calibrated_parameters(f.string(), cfg, &notes);
        CHECK(p.at("bonds.radius_mm") == v);
        REQUIRE(notes.size() == 1);
        CHECK(notes[0].find(f.string() + ":5: 'bonds.radius_mm' = " + v + " lies outside the config's range [0.35, 0.7] mm") == 0);
    }
    for (const std::string& v : {"7.1", "0.034"})
        CHECK(refusal(write("far.toml", set_text(v)), cfg).find(":5: 'bonds.radius_mm' = " + v +
                                                              " lies more than a decade outside the config's range [0.35, 0.7] mm") !=
              std::string::npos);
}

TEST_CASE("a range that reaches zero or below: its bounds are inside, and the decade is nine widths") {
    // bond_radius in [-0.70, -0.35] (a stand-in for a signed factor, a position or an offset)
    const calibrate::Config cfg = config("low = 0.35\nhigh = 0.70", "low = -0.70\nhigh = -0.35");
    std::vector<std::string> notes;
    for (const std::string& v : {"-0.7", "-0.35", "-0.5"}) (void)diagnose::read_calibrated_parameters(write("neg.toml", set_text(v)).string(), cfg, &notes);
    CHECK(notes.empty());
    // width 0.35: out to -0.70 - 3.15 = -3.85 and -0.35 + 3.15 = 2.8 with a note
    for (const std::string& v : {"-3.8", "2.7", "0"}) {
        notes.clear();
        (void)diagnose::read_calibrated_parameters(write("neg.toml", set_text(v)).string(), cfg, &notes);
        CHECK_MESSAGE(notes.size() == 1, v);
    }
    for (const std::string& v : {"-3.9", "2.9"})
        CHECK_MESSAGE(refusal(write("neg.toml", set_text(v)), cfg).find("lies more than a decade outside") != std::string::npos, v);
}

TEST_CASE("the header's material is checked also in a set saved with CR LF line ends, and refusals name the line") {
    const calibrate::Config cfg = config();
    const std::string name = cfg.name;
    // a diagnosis's corrected set for another config
    std::string text = "# Corrected parameters: soil aggregate crushing — calibrate diagnose (force scale 1, displacement scale 1)\r\n" +
                       set_text("0.5");
    CHECK(refusal(write("crlf.toml", text), cfg).find("crlf.toml:1: a parameter set for 'soil aggregate crushing', the config is '" + name) !=
          std::string::npos);
    text = "# Calibrated parameters: soil aggregate crushing (peak_force_N)\r\n" + set_text("0.5");
    CHECK(refusal(write("crlf.toml", text), cfg).find("crlf.toml:1: a parameter set for 'soil aggregate crushing'") != std::string::npos);
    // its own name: read
    text = "# Corrected parameters: " + name + " — calibrate diagnose (force scale 1, displacement scale 1)\r\n" + set_text("0.5");
    CHECK(refusal(write("own.toml", text), cfg) == "(read)");
    CHECK(refusal(write("key.toml", set_text("0.5") + "bonds.poisson = 0.3\n"), cfg).find("key.toml:6: key 'bonds.poisson' is neither") !=
          std::string::npos);
    CHECK(refusal(write("nan.toml", set_text("\"half\"")), cfg).find("nan.toml:5: factor 'bonds.radius_mm' = 'half' is not a number") !=
          std::string::npos);
}

TEST_CASE("a factor at the config's hold, and a set beside its own run's summary.json, are read beyond a decade") {
    // the hold: 8 mm, more than a decade above [0.35, 0.70] (calibrate run warns and runs it)
    const calibrate::Config held = config("high = 0.70", "high = 0.70\nhold = 8");
    std::vector<std::string> notes;
    const fs::path f = write("held.toml", set_text("8"));
    CHECK(diagnose::read_calibrated_parameters(f.string(), held, &notes).at("bonds.radius_mm") == "8");
    REQUIRE(notes.size() == 1);
    CHECK(notes[0].find("the value the config holds it at when screening drops it") != std::string::npos);
    // another value as far out is still refused under the same config
    CHECK(refusal(write("held.toml", set_text("8.5")), held).find("lies more than a decade outside") != std::string::npos);

    // a run directory of this config: parameters.toml beside summary.json (as calibrate run writes
    // them, Runner::write_parameters); the steepest path of a wide log range can end this far out
    const fs::path cfg_file = write("cfg.toml", "");
    calibrate::Config cfg = config();
    cfg.path = cfg_file;
    const fs::path run = fs::path(write("x", "")).parent_path() / "run";
    fs::create_directories(run);
    auto summary = [&](const std::string& config_path, const std::string& radius, const std::string& fnv = "") {
        std::string p = R"({"config": ")" + config_path + R"(", )" + (fnv.empty() ? "" : R"("config_fnv1a": ")" + fnv + R"(", )") +
                        R"("parameters": {)";
        for (const auto& fc : cfg.factors) {
            const std::string v = fc.key == "bonds.radius_mm" ? radius : fc.key.find("stiffness") != std::string::npos ? "4e10" : "1e12";
            p += fmt::format(R"("{}": {{"value": {}, "key": "{}"}},)", fc.name, v, fc.key);
        }
        p.back() = '}';
        std::ofstream(run / "summary.json") << p << "}";
    };
    std::ofstream(run / "parameters.toml") << set_text("9.5");
    summary(fs::absolute(cfg_file).string(), "9.5");
    notes.clear();
    CHECK(diagnose::read_calibrated_parameters((run / "parameters.toml").string(), cfg, &notes).at("bonds.radius_mm") == "9.5");
    REQUIRE(notes.size() == 1);
    CHECK(notes[0].find("where the calibration that wrote the set (" + (run / "summary.json").string() + ") ended") != std::string::npos);
    // the same set edited after the run, or the summary of a run of another config file: refused
    summary(fs::absolute(cfg_file).string(), "9.4");
    CHECK(refusal(run / "parameters.toml", cfg).find("lies more than a decade outside") != std::string::npos);
    summary(fs::absolute(write("other.toml", "")).string(), "9.5");
    CHECK(refusal(run / "parameters.toml", cfg).find("lies more than a decade outside") != std::string::npos);
    // the run's summary marks the config text it ran (calibrate run writes config_fnv1a): this
    // text's is read; another's, the config edited since the run, is refused with the reason
    REQUIRE_FALSE(cfg.text.empty());
    summary(fs::absolute(cfg_file).string(), "9.5", fmt::format("{:016x}", calibrate::fnv1a64(cfg.text)));
    CHECK(refusal(run / "parameters.toml", cfg) == "(read)");
    summary(fs::absolute(cfg_file).string(), "9.5", fmt::format("{:016x}", calibrate::fnv1a64(cfg.text + "# edited\n")));
    const std::string edited = refusal(run / "parameters.toml", cfg);
    CHECK(edited.find("lies more than a decade outside") != std::string::npos);
    CHECK(edited.find("The run beside it (" + (run / "summary.json").string() + ") ran " + cfg.path.string() +
                      " as it was before an edit") != std::string::npos);
}
