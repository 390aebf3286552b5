// calibrate/store.hpp — the run directory: every finished evaluation under
// RUN_DIR/evaluations/<key>/{inputs.json, curve.csv, summary.json}, written into a temporary
// directory and renamed, so a kill at any moment leaves either a whole evaluation or none. The key
// is a stable 64-bit FNV-1a hash of a canonical text of everything that determines the result
// (engine version, scenario text, sorted overrides, seed). A lock (flock) keeps a second
// `calibrate run` off the same directory.
//
// Example:
//   calibrate::RunStore store("runs/rice");       // creates it, takes the lock
//   e.key = calibrate::evaluation_key(evaluator, e);
//   if (auto r = store.find(e.key)) ...           // reuse
//   store.save(e, result);
#pragma once

#include "calibrate/evaluation.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace calibrate {

/// FNV-1a, 64 bit (Fowler–Noll–Vo): stable across platforms and runs, unlike std::hash.
std::uint64_t fnv1a64(const std::string& text);

/// The canonical text an evaluation's key hashes, and the key (16 hex digits).
std::string canonical_text(const Evaluator& evaluator, const Evaluation& evaluation);
std::string evaluation_key(const Evaluator& evaluator, const Evaluation& evaluation);

class RunStore {
public:
    /// Creates `dir` and `dir/evaluations` and takes an exclusive lock on `dir/.lock`. Throws
    /// doe::InputError when the directory cannot be created or written, or is in use by another run.
    explicit RunStore(std::filesystem::path dir);
    ~RunStore();
    RunStore(const RunStore&) = delete;
    RunStore& operator=(const RunStore&) = delete;

    const std::filesystem::path& dir() const { return dir_; }
    std::filesystem::path evaluation_dir(const std::string& key) const;
    /// A finished evaluation (ok or failed) stored under `key`.
    std::optional<EvaluationResult> find(const std::string& key) const;
    /// Writes the evaluation atomically (tmp dir, fsync, rename). Throws doe::InputError naming the
    /// path and the system's reason (e.g. "No space left on device").
    void save(const Evaluation& evaluation, const EvaluationResult& result) const;
    /// Moves the record stored under `key` out of the way (one rename, to a `.tmp-` name a later
    /// store drops), so that the evaluation is run again; returns where it went (empty if none).
    std::filesystem::path set_aside(const std::string& key) const;
    /// Puts a set-aside record back where no new one was stored under `key` since; else drops it.
    void restore(const std::string& key, const std::filesystem::path& aside) const;
    /// Writes a file of the run directory atomically.
    void write(const std::string& relative_path, const std::string& content) const;

private:
    std::filesystem::path dir_;
    int lock_fd_ = -1;
};

/// Reads a finished evaluation from its directory (used by the store and the report).
std::optional<EvaluationResult> read_evaluation(const std::filesystem::path& dir);

/// The finished evaluations a run directory holds, without opening it as a store (no lock, nothing
/// created): what a run there reuses, and the stored failures it retries.
///
///     const auto n = calibrate::stored_evaluations("runs/rice");  // n.succeeded, n.failed
struct StoredEvaluations {
    std::size_t succeeded = 0, failed = 0;
};
StoredEvaluations stored_evaluations(const std::filesystem::path& run_dir);

}  // namespace calibrate
