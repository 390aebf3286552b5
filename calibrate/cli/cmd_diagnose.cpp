// calibrate diagnose --config C.toml --params P.toml --recording R.csv [--recording ...] --out DIR
// calibrate bench diagnose [--per-candidate N] [--null N] [--out-of-library N] [--seed S]
// Parses arguments and calls the diagnose library (diagnose/diagnose.hpp, diagnose/dem_simulator.hpp,
// diagnose/bundle.hpp).
#include "commands.hpp"

#include "calibrate/config.hpp"
#include "doe/csv.hpp"
#include "diagnose/bundle.hpp"
#include "diagnose/dem_simulator.hpp"
#include "diagnose/diagnose.hpp"
#include "diagnose/simulation_store.hpp"

#include <dem/simulation.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>

namespace {

struct Args {
    std::string config, params, out, negate, decimal, delimiter;
    std::vector<std::string> recordings, maps;
    std::vector<std::string> candidates, ranges;
    double speed = 0;
    bool no_rerun = false;
    int threads = 0;
    int jobs = 0;
    std::optional<int> specimens;
    int recentre_rounds = 2;
    int grid_refinements = 1;
    double pre_contact_span = diagnose::AlignOptions{}.pre_contact_span;
    std::optional<double> calibrated_sd;
    bool curvature_intervals = false;
    bool magnitude_mean = false;
    bool full_travel = false;
    bool no_tentative_correction = false;
    bool no_specimen_nulls = false;
    bool quiet = false;
    bool specimen_null_rule = false;
};

}  // namespace

void check_diagnose_candidates(const calibrate::Config& cfg) {
    for (std::size_t i = 0; i < cfg.diagnose.candidates.size(); ++i) try {
            (void)diagnose::candidate(cfg.diagnose.candidates[i]);
        } catch (const std::invalid_argument& e) {
            throw diagnose::RecordingError(fmt::format("{}: key 'diagnose.candidates': {}", cfg.diagnose.candidates_where[i], e.what()));
        }
}

void register_diagnose(CLI::App& app) {
    auto a = std::make_shared<Args>();
    CLI::App* sub = app.add_subcommand("diagnose", "Locate where a simulation and recordings differ, name the missing physics, refit");
    sub->add_option("--config", a->config, "Calibration config (TOML)")->required()->check(CLI::ExistingFile);
    sub->add_option("--params", a->params, "Parameter set (RUN_DIR/parameters.toml from calibrate run)")->required()->check(CLI::ExistingFile);
    sub->add_option("--recording", a->recordings, "Recording (CSV/TSV; repeat for several)")->required()->check(CLI::ExistingFile);
    sub->add_option("--out", a->out, "Output directory")->required();
    sub->add_option("--map", a->maps, "Column mapping ROLE=COLUMN[:UNIT], ROLE time|displacement|force (repeatable)");
    sub->add_option("--speed", a->speed, "Test speed of the recordings, mm/min (overrides their preamble)");
    sub->add_option("--decimal", a->decimal, "The recordings' decimal mark, ',' or '.' (default: from the numbers)");
    sub->add_option("--delimiter", a->delimiter, "The recordings' cell delimiter: ',', ';' or tab (default: from each line)");
    sub->add_option("--negate", a->negate, "Read these columns with their sign reversed: force, displacement or force,displacement (machines that record compression as negative)");
    std::string names;
    for (const auto& c : diagnose::registry()) names += (names.empty() ? "" : ", ") + c.name;
    sub->add_option("--candidates", a->candidates,
                    "Candidates to test, comma-separated, of " + names + " (default: the config's [diagnose] candidates, else all)")
        ->delimiter(',');
    sub->add_option("--range", a->ranges,
                    "A candidate parameter's range CANDIDATE.PARAMETER=LOW:HIGH in the parameter's unit, in place of the registry's (rice "
                    "straw's) and of the config's [diagnose.ranges] (repeatable), e.g. machine_compliance.compliance_mm_per_N=0:0.2");
    sub->add_option("--threads", a->threads, "DEM threads (0: the scenario's)");
    sub->add_option("--jobs", a->jobs,
                    "Simulations run side by side where they do not depend on each other (0: one per core, or the cores over "
                    "--threads); the diagnosis is the same for any count")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_flag("--no-rerun", a->no_rerun, "Skip the full after-simulation, and with it the checks that the winner's full simulation fits better than the as-given one and (with the DEM) stays decisive");
    sub->add_option("--specimens", a->specimens,
                    "Other specimens (packings, through the config's noise.seed_key) simulated per speed; their scatter is added to the "
                    "noise (default: the config's [diagnose] specimens, else 4 where the packing is seeded, a real recording being another "
                    "specimen than the simulated one; "
                    "0: none; see docs/DIAGNOSE.md)")
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--recentre-rounds", a->recentre_rounds,
                    "Simulations again at the unaugmented refit's fitted scales, and a refit from there (0: similarity only; see docs/DIAGNOSE.md)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--grid-refinements", a->grid_refinements,
                    "Rounds of simulations added to a bond-law candidate's grid at its fitted value and half-way to its neighbours "
                    "(see docs/DIAGNOSE.md)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--pre-contact-span", a->pre_contact_span,
                    "Pre-contact samples the fits compare with the model too, as far before the detected onset as this multiple "
                    "of the travel from the onset to the peak (0: from the onset on; see docs/DIAGNOSE.md, Fitting)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--calibrated-sd", a->calibrated_sd,
                    "Uncertainty (1 SD, relative) of the calibrated parameters: the fits' scales and relative changes are held to them by "
                    "a Gaussian prior on their logarithms (default 0.2; 0: no prior; see docs/DIAGNOSE.md)")
        ->check(CLI::NonNegativeNumber);
    sub->add_flag("--full-travel", a->full_travel,
                  "Simulate the scenario's whole travel in every run (by default the runs after the as-given one stop once they cover the "
                  "recordings, where those end well before the scenario's travel; the diagnosis is the same, only slower)");
    sub->add_flag("--magnitude-mean", a->magnitude_mean,
                  "The winner's magnitude as the mean of its profile likelihood, where the full simulation there does not contradict "
                  "it (default: the fit's value, or the profile's minimum where the simulator contradicts the fit's value)");
    sub->add_flag("--curvature-intervals", a->curvature_intervals,
                  "The winner's interval from the curvature of chi-square alone, without simulations again along its profile "
                  "(faster; the estimate stays the similarity fit's; see docs/DIAGNOSE.md)");
    sub->add_flag("--no-tentative-correction", a->no_tentative_correction,
                  "Where no name is given only because candidates were not told apart, draw the after curves and write the corrected "
                  "parameters from the unaugmented refit rather than from the best of them (see docs/DIAGNOSE.md)");
    sub->add_flag("--specimen-null-rule", a->specimen_null_rule,
                  "With the specimen scatter, name no winner whose gain is not beyond what a specimen difference alone gives it on the "
                  "other specimens' versions of a null recording (by default the evidence only cautions; see docs/DIAGNOSE.md)");
    sub->add_flag("--no-specimen-nulls", a->no_specimen_nulls,
                  "With the specimen scatter, do not fit the other specimens' versions of a null recording (no caution, no rule)");
    sub->add_flag("--quiet", a->quiet, "No progress lines (each stage as it begins, on stderr)");
    sub->callback([a]() {
        const calibrate::Config cfg = calibrate::load_config(a->config);
        std::vector<std::string> param_notes;
        const auto params = diagnose::read_calibrated_parameters(a->params, cfg, &param_notes);
        for (const auto& n : param_notes) fmt::print(stderr, "calibrate: note: {}\n", n);
        diagnose::RecordingOptions ro;
        for (const auto& m : a->maps) ro.add_mapping(m);
        if (a->speed > 0) ro.speed_mm_min = a->speed;
        if (!a->negate.empty()) ro.add_negation(a->negate);
        if (!a->decimal.empty()) {
            if (a->decimal.size() != 1) throw diagnose::RecordingError(fmt::format("--decimal '{}': expected ',' or '.'", a->decimal));
            ro.decimal = a->decimal[0];
        }
        if (!a->delimiter.empty()) {
            const std::string d = a->delimiter == "tab" || a->delimiter == "\\t" ? "\t" : a->delimiter;
            if (d.size() != 1) throw diagnose::RecordingError(fmt::format("--delimiter '{}': expected ',', ';' or tab", a->delimiter));
            ro.delimiter = d[0];
        }
        diagnose::Options o;
        // the config's candidates for this material (a platen test has no blade friction), its
        // names checked where they were given even when --candidates replaces them
        check_diagnose_candidates(cfg);
        o.candidates = a->candidates.empty() ? cfg.diagnose.candidates : a->candidates;
        o.ranges = diagnose::candidate_ranges(cfg, a->ranges);
        o.rerun = !a->no_rerun;
        o.specimens = a->specimens ? a->specimens : cfg.diagnose.specimens;  // the option, else the config's [diagnose]
        o.recentre_rounds = a->recentre_rounds;
        o.grid_refinements = a->grid_refinements;
        o.align.pre_contact_span = a->pre_contact_span;
        if (a->calibrated_sd) o.calibrated_sd = *a->calibrated_sd;
        o.profile_interval = !a->curvature_intervals;
        o.magnitude_mean = a->magnitude_mean;
        o.travel_limit = !a->full_travel;
        o.tentative_correction = !a->no_tentative_correction;
        o.specimen_nulls = !a->no_specimen_nulls;
        // the stages as they begin, on stderr (the result goes to stdout): minutes with the DEM
        if (!a->quiet) o.progress = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
        // the flag, or the config's [diagnose]; --no-specimen-nulls, on the command line, wins over the config's rule
        o.specimen_null_rule = a->specimen_null_rule || (cfg.diagnose.specimen_null_rule && !a->no_specimen_nulls);
        if (cfg.diagnose.specimen_null_rule && a->no_specimen_nulls && !a->specimen_null_rule)
            fmt::print(stderr, "calibrate: note: {}'s [diagnose] specimen_null_rule is not applied: --no-specimen-nulls skips the check it acts on\n",
                       a->config);
        // each simulation on --threads of its own: no more side by side than the cores hold
        o.jobs = a->jobs > 0 || a->threads <= 1 ? a->jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / a->threads);
        o.validate();  // bad options refused before anything is simulated or written
        diagnose::Inputs in;
        for (const auto& r : a->recordings) in.recordings.push_back(diagnose::read_recording(r, ro));
        // what was read, before minutes of simulation: columns, units converted, signs, speed, rate
        for (const auto& r : in.recordings) fmt::print("read {}\n", r.report());
        diagnose::DemSimulator dem = diagnose::dem_simulator(cfg, params, a->threads);
        in.simulator = std::move(dem.simulator);
        in.nominal_speed_mm_min = dem.nominal_speed_mm_min;
        // each finished simulation kept under DIR/simulations: a diagnosis cut off, or run again
        // with other options, resumes from them and gives the same diagnosis
        auto kept = std::make_shared<diagnose::StoreCounts>();
        const std::filesystem::path kept_dir = std::filesystem::path(a->out) / "simulations";
        in.simulator = diagnose::stored(std::move(in.simulator), kept_dir, dem.identity, kept);
        const diagnose::Diagnosis d = diagnose::diagnose(o, in);
        d.write(a->out);
        fmt::print("{}", d.report());
        fmt::print("wrote {0}/diagnosis.json, {0}/parameters.toml, {0}/report/index.html\n", a->out);
        fmt::print("simulations kept in {}: {} read back from an earlier run, {} simulated{}{}\n", kept_dir.string(), kept->read.load(),
                   kept->simulated.load(), kept->unreadable > 0 ? fmt::format(" ({} file(s) there could not be used and were replaced)", kept->unreadable.load()) : "",
                   kept->stale_removed > 0 ? fmt::format("; {} unfinished temporary file(s) of a run cut off removed", kept->stale_removed.load()) : "");
    });

    // calibrate synthesize-recording: a recording made from a simulated curve, for trying the
    // diagnosis and for concealed-effect tests with the DEM itself
    struct Synth {
        std::string curve, out, effect;
        double speed = 0, noise = 2, hz = 100, baseline = 0, pre = 0.4;
        std::uint64_t seed = 1;
    };
    auto y = std::make_shared<Synth>();
    CLI::App* sy = app.add_subcommand("synthesize-recording",
                                      "Make a SYNTHETIC recording (labelled so) from a simulated curve: a measurement-chain effect, noise, sampling, baseline");
    sy->add_option("--curve", y->curve, "curve.csv from calibrate simulate (displacement_mm, force_N)")->required()->check(CLI::ExistingFile);
    sy->add_option("--speed", y->speed, "Test speed of the recording, mm/min (the simulation's nominal speed)")->required();
    sy->add_option("--effect", y->effect,
                   "A measurement-chain effect NAME=P1[,P2]: machine_compliance=C_mm_per_N, seating_offset=toe_mm,toe_force_N, "
                   "blade_friction=mu (bond-law effects: simulate with --set bonds.KEY=VALUE)");
    sy->add_option("--noise-percent", y->noise, "White noise, % of the peak force")->capture_default_str();
    sy->add_option("--hz", y->hz, "Sampling rate, Hz")->capture_default_str();
    sy->add_option("--baseline-N", y->baseline, "Load-cell offset, N")->capture_default_str();
    sy->add_option("--precontact-mm", y->pre, "Crosshead travel before contact, mm")->capture_default_str();
    sy->add_option("--seed", y->seed, "Noise seed")->check(seed_value())->capture_default_str();
    sy->add_option("--out", y->out, "Recording to write (CSV)")->required();
    sy->callback([y]() {
        // each option named (the recording's writer checks them together, without their names)
        if (!(y->speed > 0)) throw diagnose::RecordingError(fmt::format("--speed: must be > 0 mm/min (got {})", y->speed));
        if (!(y->hz > 0)) throw diagnose::RecordingError(fmt::format("--hz: must be > 0 (got {})", y->hz));
        if (!(y->noise >= 0)) throw diagnose::RecordingError(fmt::format("--noise-percent: must be >= 0 (got {})", y->noise));
        if (!(y->pre >= 0)) throw diagnose::RecordingError(fmt::format("--precontact-mm: must be >= 0 (got {})", y->pre));
        // the curve: the columns displacement_mm and force_N of calibrate simulate's curve.csv (doe's
        // CSV reader: missing columns, ragged rows and non-numbers name the file and line)
        const doe::CsvTable t = doe::read_csv(y->curve);
        const std::size_t cx = t.column("displacement_mm"), cf = t.column("force_N");
        diagnose::CurveXY xy;
        for (std::size_t i = 0; i < t.n_rows(); ++i) {
            xy.x_mm.push_back(t.number(i, cx));
            xy.force_N.push_back(t.number(i, cf));
        }
        std::string how = fmt::format("from {} at {} mm/min", y->curve, y->speed);
        // what the curve's run was asked for, from its summary.json (calibrate simulate writes it):
        // a bond-law effect concealed with --set is part of how the recording was made
        if (const auto summary = std::filesystem::path(y->curve).parent_path() / "summary.json"; std::filesystem::exists(summary)) {
            try {
                const nlohmann::json j = nlohmann::json::parse(std::ifstream(summary));
                if (j.contains("command") && j["command"].is_string()) how += fmt::format(" ({})", j["command"].get<std::string>());
            } catch (const std::exception&) {
                // a summary that cannot be read says nothing of the run; the recording is made as before
            }
        }
        std::vector<std::string> notes;  // printed once the recording is written
        if (!y->effect.empty()) {
            const auto eq = y->effect.find('=');
            if (eq == std::string::npos) throw diagnose::RecordingError(fmt::format("--effect '{}': expected NAME=P1[,P2]", y->effect));
            const diagnose::Candidate& c = diagnose::candidate(y->effect.substr(0, eq));
            if (!c.apply) throw diagnose::RecordingError(fmt::format("--effect {}: a bond-law effect; simulate it instead (calibrate simulate --set bonds.KEY=VALUE)", c.name));
            std::vector<double> p;
            for (const std::string& v : doe::split_list(y->effect.substr(eq + 1))) {
                const auto x = diagnose::parse_number(v, '.');
                if (!x) throw diagnose::RecordingError(fmt::format("--effect {}: '{}' is not a number", c.name, v));
                p.push_back(*x);
            }
            if (p.size() != c.parameters.size())
                throw diagnose::RecordingError(fmt::format("--effect {}: {} parameter(s) expected, got {}", c.name, c.parameters.size(), p.size()));
            // A value below the physical floor (a negative compliance, toe, friction) is refused; one
            // beyond the range diagnose searches is physical and written, with a note on covering it.
            for (std::size_t i = 0; i < p.size(); ++i) {
                const diagnose::ParameterSpec& s = c.parameters[i];
                const std::string value = fmt::format("{} = {}{}", s.name, p[i], s.unit == "-" ? "" : " " + s.unit);
                if (const std::string why = diagnose::unphysical(s, p[i]); !why.empty())
                    throw diagnose::RecordingError(fmt::format("--effect {}: {} is not physical: {}", c.name, value, why));
                if (p[i] < s.low || p[i] > s.high)
                    notes.push_back(fmt::format("calibrate: note: --effect {}: {} is outside the range calibrate diagnose searches by "
                                                "default ({} to {}); diagnose it with --range {}.{}={}:{}\n",
                                                c.name, value, s.low, s.high, c.name, s.name, std::min(s.low, p[i]), std::max(s.high, p[i])));
            }
            c.apply(xy, p.data(), y->speed / 60.0);
            how += ", " + y->effect + " concealed";
        }
        dem::Curve cv;
        for (std::size_t i = 0; i < xy.x_mm.size(); ++i) cv.add(xy.x_mm[i] / (y->speed / 60.0), xy.x_mm[i], xy.force_N[i]);
        how += fmt::format(", {} % noise, {} Hz, baseline {} N, {} mm pre-contact, seed {}", y->noise, y->hz, y->baseline, y->pre, y->seed);
        const std::string csv = diagnose::synthetic_recording_csv(cv, y->speed, y->noise, y->hz, y->baseline, y->pre, y->seed, how);
        doe::write_file_atomic(y->out, csv);  // no half-written recording
        for (const auto& n : notes) fmt::print(stderr, "{}", n);
        fmt::print("wrote {} ({})\n", y->out, how);
    });

    CLI::App* bench = app.get_subcommand("bench");
    auto b = std::make_shared<diagnose::BenchOptions>();
    CLI::App* bd = bench->add_subcommand("diagnose", "Concealed-effect benchmark of calibrate diagnose (fibre-bundle stand-in recordings)");
    bd->add_option("--per-candidate", b->per_candidate, "Cases per candidate")->check(at_least(0))->capture_default_str();
    bd->add_option("--null", b->null_cases, "Null cases (nothing concealed)")->check(at_least(0))->capture_default_str();
    bd->add_option("--out-of-library", b->out_of_library, "Cases with an effect outside the library")->check(at_least(0))->capture_default_str();
    bd->add_option("--seed", b->seed, "Seed")->check(seed_value())->capture_default_str();
    bd->add_option("--only", b->only, "One candidate only");
    bd->add_flag("--quick", b->quick, "Fewer fit starts");
    bd->add_flag("--verbose", b->verbose, "Each case's verdict, evidence and candidate table on stderr");
    bd->add_flag("--curvature-intervals", b->curvature_intervals, "As calibrate diagnose --curvature-intervals (to measure what the profile gains)");
    bd->add_flag("--recording-noise", b->recording_noise,
                 "Each recording's noise SD from the recording alone, not taken again from the unaugmented refit's residual "
                 "(to measure what that changes; see docs/DIAGNOSE.md, Noise)");
    bd->add_flag("--no-refit-in-full", b->no_refit_in_full,
                 "Name a winner without simulating it and the unaugmented refit again at all of their calibrated parameters "
                 "(to measure what that check changes; see docs/DIAGNOSE.md, Verdict rules)");
    bd->add_flag("--no-tentative-correction", b->no_tentative_correction,
                 "As calibrate diagnose --no-tentative-correction (to measure what the tentative corrections change)");
    bd->add_option("--calibrated-sd", b->calibrated_sd,
                   "As calibrate diagnose --calibrated-sd (0: no prior on the calibrated parameters, to measure what it changes)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    bd->add_option("--pre-contact-span", b->pre_contact_span,
                   "As calibrate diagnose --pre-contact-span (0: the fits from the detected onset on, to measure what the samples "
                   "before it change)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    bd->add_option("--recentre-rounds", b->recentre_rounds, "As calibrate diagnose --recentre-rounds (0: the fits by similarity alone)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    bd->add_option("--profile-scan", b->profile_scan_values,
                   "Values spread evenly over the winner's magnitude range at which its profile is also taken, beside those stepped "
                   "out from the fit's value (0: those alone; 5 finds a valley away from the fit at about 1.3 times the time; see "
                   "docs/DIAGNOSE.md)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    bd->add_flag("--magnitude-mean", b->magnitude_mean, "As calibrate diagnose --magnitude-mean (to measure what it changes)");
    bd->add_option("--jobs", b->jobs, "Cases diagnosed side by side (0: one per core); the results are the same for any count")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    bd->add_option("--case", b->only_case, "Diagnose this case alone, as in the full run of the seed (with --verbose: to look into one)")
        ->check(CLI::PositiveNumber);
    bd->add_option("--out", b->out_dir, "Write each case's diagnosis to DIR/case<N> as calibrate diagnose --out does (to look into one)");
    bd->callback([b]() { fmt::print("{}", diagnose::run_bench(*b).report()); });
}
