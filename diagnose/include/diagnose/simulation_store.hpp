// diagnose/simulation_store.hpp — a Simulator whose finished runs are kept on disk, one file per
// run, so that a diagnosis cut off part-way (or run again with other options into the same --out)
// resumes: a run whose inputs were simulated before is read back, bit for bit, instead of being
// simulated again, and the diagnosis is the one a fresh run gives.
//
// A run is named by a 64-bit FNV-1a hash of what determines it: the model's identity (for dem_core
// the engine version, the scenario's text and the parameter set, given by the caller) and the
// run's own arguments (speed, scales, physics) printed to 17 significant digits. The file repeats
// that text in its header, so a hash collision or a file of another model is a miss, never a
// wrong curve. Files are written to a temporary name and renamed: a kill leaves a whole run or none
// (and at most a temporary file per writer, removed when the store is next opened).
//
// Example:
//   auto counts = std::make_shared<diagnose::StoreCounts>();
//   in.simulator = diagnose::stored(dem_simulator(...), out / "simulations", identity, counts);
//   ... diagnose(o, in) ...
//   fmt::print("{} of {} simulations read back\n", counts->read.load(), counts->read + counts->simulated);
#pragma once

#include "diagnose/diagnose.hpp"

#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace diagnose {

/// How the runs of a stored simulator went: read back from the directory, or simulated and kept.
/// `unreadable` counts files that were there but could not be used (damaged or edited by hand):
/// those runs were simulated again and their files replaced. `stale_removed` counts the temporary
/// files of runs cut off while being written (a kill), removed when the store was opened.
struct StoreCounts {
    std::atomic<int> read{0}, simulated{0}, unreadable{0}, stale_removed{0};
};

/// `s` with its runs kept in `dir`, named by `identity` and each run's arguments. The directory is
/// made with the first run simulated, so a diagnosis refused before it simulates leaves nothing.
/// Where `dir` exists, the temporary files a kill left there more than a minute ago are removed.
/// Thread-safe as `s.run` is: each run has a file of its own. A run throws RecordingError naming
/// the directory when it cannot be created, and the file when the run cannot be written.
Simulator stored(Simulator s, const std::filesystem::path& dir, const std::string& identity, std::shared_ptr<StoreCounts> counts);

/// A curve as text that reads back to the same doubles (17 significant digits), with the columns
/// of dem::Curve::to_csv, and its inverse (nullopt where the text is not such a curve).
///
///     curve_from_exact_csv(curve_exact_csv(c))->force_N == c.force_N  // true
std::string curve_exact_csv(const dem::Curve& c);
std::optional<dem::Curve> curve_from_exact_csv(const std::string& text);

}  // namespace diagnose
