// The run directory: atomic evaluation records keyed by a stable hash, and the directory lock.
#include "calibrate/store.hpp"
#include "doe/csv.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/file.h>
#include <unistd.h>

namespace calibrate {
namespace fs = std::filesystem;
using doe::InputError;

std::uint64_t fnv1a64(const std::string& text) {
    std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV offset basis
    for (unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ULL;  // FNV prime
    }
    return h;
}

std::string canonical_text(const Evaluator& evaluator, const Evaluation& e) {
    // std::map iterates in key order, so the overrides are already canonical.
    std::string text = "engine=" + evaluator.engine_version() + "\n";
    text += fmt::format("scenario_fnv1a={:016x}\n", fnv1a64(evaluator.scenario_text()));
    for (const auto& [k, v] : e.overrides) text += "override " + k + "=" + v + "\n";
    text += fmt::format("seed={}\n", e.seed);
    return text;
}

std::string evaluation_key(const Evaluator& evaluator, const Evaluation& e) {
    return fmt::format("{:016x}", fnv1a64(canonical_text(evaluator, e)));
}

namespace {

/// Simulated full disk for the fault tests: DEMCAL_STORE_FAIL_AFTER=N makes the (N+1)-th write
/// fail with ENOSPC, as a real full file system would.
bool simulated_full_disk() {
    static std::atomic<long> writes{0};
    const char* limit = std::getenv("DEMCAL_STORE_FAIL_AFTER");
    return limit && writes.fetch_add(1) >= std::atol(limit);
}

/// Writes and fsyncs a file; throws with the system's reason.
void write_durable(const fs::path& path, const std::string& content) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw InputError(fmt::format("cannot write {}: {}", path.string(), std::strerror(errno)));
    const char* p = content.data();
    std::size_t left = content.size();
    int err = simulated_full_disk() ? ENOSPC : 0;
    while (!err && left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            err = errno;
            break;
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    if (!err && ::fsync(fd) != 0) err = errno;
    ::close(fd);
    if (err) throw InputError(fmt::format("cannot write {}: {}", path.string(), std::strerror(err)));
}

nlohmann::json record_json(const EvaluationResult& r) {
    nlohmann::json j;
    j["ok"] = r.ok;
    j["error"] = r.error;
    j["responses"] = r.responses;
    j["attempts"] = r.attempts;
    j["wall_time_s"] = r.wall_time_s;
    j["engine_summary"] = r.summary_json.empty() ? nlohmann::json() : nlohmann::json::parse(r.summary_json, nullptr, false);
    return j;
}

}  // namespace

std::optional<EvaluationResult> read_evaluation(const fs::path& dir) {
    if (!fs::is_regular_file(dir / "summary.json")) return std::nullopt;
    const auto j = nlohmann::json::parse(doe::read_file_text(dir / "summary.json"), nullptr, false);
    if (j.is_discarded() || !j.contains("ok")) return std::nullopt;
    EvaluationResult r;
    r.ok = j.at("ok").get<bool>();
    r.error = j.value("error", "");
    r.responses = j.at("responses").get<std::map<std::string, double>>();
    r.attempts = j.value("attempts", 1);
    r.wall_time_s = j.value("wall_time_s", 0.0);
    if (j.contains("engine_summary") && !j["engine_summary"].is_null()) r.summary_json = j["engine_summary"].dump();
    r.curve_csv = doe::read_file_text(dir / "curve.csv");
    r.reused = true;
    return r;
}

StoredEvaluations stored_evaluations(const fs::path& run_dir) {
    StoredEvaluations n;
    std::error_code ec;
    if (!fs::is_directory(run_dir / "evaluations", ec)) return n;
    for (const auto& entry : fs::directory_iterator(run_dir / "evaluations", ec)) {
        if (entry.path().filename().string().rfind('.', 0) == 0) continue;  // an evaluation being written, or set aside
        if (const auto r = read_evaluation(entry.path())) ++(r->ok ? n.succeeded : n.failed);
    }
    return n;
}

RunStore::RunStore(fs::path dir) : dir_(std::move(dir)) {
    std::error_code ec;
    fs::create_directories(dir_ / "evaluations", ec);
    if (ec) throw InputError(fmt::format("cannot create run directory {}: {}", dir_.string(), ec.message()));
    const fs::path lock = dir_ / ".lock";
    lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
    if (lock_fd_ < 0) throw InputError(fmt::format("cannot write run directory {}: {}", dir_.string(), std::strerror(errno)));
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
        const std::string holder = doe::read_file_text(lock);
        ::close(lock_fd_);
        lock_fd_ = -1;
        throw InputError(fmt::format("run directory {} is in use by another `calibrate run` (pid {}); wait for it "
                                     "to finish or stop it, then run again: finished evaluations are kept",
                                     dir_.string(), holder.empty() ? "?" : holder));
    }
    const std::string pid = std::to_string(::getpid());
    if (::ftruncate(lock_fd_, 0) != 0 || ::write(lock_fd_, pid.data(), pid.size()) != static_cast<ssize_t>(pid.size()))
        throw InputError(fmt::format("cannot write run directory {}: {}", dir_.string(), std::strerror(errno)));
    // Half-written evaluations of a killed run: never renamed, so never finished; safe to drop
    // now that we hold the lock.
    for (const auto& entry : fs::directory_iterator(dir_ / "evaluations", ec))
        if (entry.path().filename().string().rfind(".tmp-", 0) == 0) fs::remove_all(entry.path(), ec);
}

RunStore::~RunStore() {
    if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

fs::path RunStore::evaluation_dir(const std::string& key) const { return dir_ / "evaluations" / key; }

std::optional<EvaluationResult> RunStore::find(const std::string& key) const {
    return read_evaluation(evaluation_dir(key));
}

void RunStore::save(const Evaluation& e, const EvaluationResult& r) const {
    const fs::path final_dir = evaluation_dir(e.key);
    if (fs::exists(final_dir)) return;  // the same inputs, already stored
    const fs::path tmp = dir_ / "evaluations" / fmt::format(".tmp-{}-{}", e.key, ::getpid());
    std::error_code ec;
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec) throw InputError(fmt::format("cannot write {}: {}", tmp.string(), ec.message()));
    nlohmann::json inputs;
    inputs["key"] = e.key;
    inputs["stage"] = e.stage;
    inputs["point"] = e.point;
    inputs["replicate"] = e.replicate;
    inputs["seed"] = e.seed;
    inputs["overrides"] = e.overrides;
    try {
        write_durable(tmp / "inputs.json", inputs.dump(2) + "\n");
        write_durable(tmp / "curve.csv", r.curve_csv);
        write_durable(tmp / "summary.json", record_json(r).dump(2) + "\n");
    } catch (...) {
        fs::remove_all(tmp, ec);
        throw;
    }
    fs::rename(tmp, final_dir, ec);
    if (ec) {
        fs::remove_all(tmp, ec);
        throw InputError(fmt::format("cannot write {}: {}", final_dir.string(), ec.message()));
    }
}

fs::path RunStore::set_aside(const std::string& key) const {
    const fs::path final_dir = evaluation_dir(key);
    if (!fs::exists(final_dir)) return {};
    const fs::path aside = dir_ / "evaluations" / fmt::format(".tmp-retry-{}-{}", key, ::getpid());
    std::error_code ec;
    fs::remove_all(aside, ec);
    fs::rename(final_dir, aside, ec);
    if (ec) throw InputError(fmt::format("cannot move {} aside to run it again: {}", final_dir.string(), ec.message()));
    return aside;
}

void RunStore::restore(const std::string& key, const fs::path& aside) const {
    std::error_code ec;
    if (aside.empty() || !fs::exists(aside, ec)) return;
    const fs::path final_dir = evaluation_dir(key);
    if (!fs::exists(final_dir, ec)) fs::rename(aside, final_dir, ec);
    fs::remove_all(aside, ec);  // a new record took its place (or the rename failed: it is run again next time)
}

void RunStore::write(const std::string& relative_path, const std::string& content) const {
    const fs::path path = dir_ / relative_path;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    const fs::path tmp = path.string() + ".tmp";
    try {
        write_durable(tmp, content);
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
    fs::rename(tmp, path, ec);
    if (ec) throw InputError(fmt::format("cannot write {}: {}", path.string(), ec.message()));
}

}  // namespace calibrate
