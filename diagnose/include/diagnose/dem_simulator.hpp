// diagnose/dem_simulator.hpp — dem_core as the diagnosis's simulator, for a calibration config and
// its calibrated parameter set: what `calibrate diagnose` simulates the recordings with.
//
// Example:
//   const calibrate::Config cfg = calibrate::load_config("examples/rice_straw/quick.toml");
//   const auto params = diagnose::read_calibrated_parameters("runs/rice/parameters.toml", cfg);
//   diagnose::DemSimulator dem = diagnose::dem_simulator(cfg, params, /*threads=*/1);
//   diagnose::Inputs in;
//   in.simulator = std::move(dem.simulator);
//   in.nominal_speed_mm_min = dem.nominal_speed_mm_min;
#pragma once

#include "diagnose/candidates.hpp"
#include "diagnose/diagnose.hpp"

#include <map>
#include <string>
#include <vector>

namespace calibrate {
struct Config;
}

namespace diagnose {

/// The parameter set of `diagnose --params` (RUN_DIR/parameters.toml of `calibrate run`, or a
/// diagnosis's corrected set), checked against the config: every key a factor or a fixed key, a
/// fixed key at the config's value, each factor given and within a decade of its range (a value
/// outside the range itself, where a calibration's steepest path may end, is accepted with a line in
/// `notes`), the header's material the config's. A factor at the config's `hold`, and every factor
/// of a set that the summary.json beside it shows this config's `calibrate run` wrote, is read
/// wherever it lies (with a note where that is outside the range). Key → value as TOML text. Throws RecordingError
/// naming the file (and line).
std::map<std::string, std::string> read_calibrated_parameters(const std::string& path, const calibrate::Config& cfg,
                                                              std::vector<std::string>* notes = nullptr);

struct DemSimulator {
    Simulator simulator;
    double nominal_speed_mm_min = 0;  ///< the scenario's driving wall's speed
    /// What determines a run besides its own arguments (the engine, the scenario and the geometry
    /// it names, the fixed keys, the seed key, the parameter set, the threads): the name of the runs
    /// kept for a rerun (diagnose/simulation_store.hpp).
    std::string identity;
};

/// dem_core as the simulator: the config's scenario with its fixed keys and the parameter set;
/// a, b as similarity scales (stiffnesses × a/b, strengths × a); the candidates' bond-law physics as
/// [bonds] options; the config's further factors as sensitivities; other specimens through the
/// config's packing seed key. Throws RecordingError where no wall of the scenario moves.
DemSimulator dem_simulator(const calibrate::Config& cfg, const std::map<std::string, std::string>& params, int threads);

/// The candidates' ranges: the config's [diagnose.ranges], each replaced by a `--range`
/// CANDIDATE.PARAMETER=LOW:HIGH of the same key (`given`). The names are checked by the diagnosis.
std::vector<RangeOverride> candidate_ranges(const calibrate::Config& cfg, const std::vector<std::string>& given);

}  // namespace diagnose
