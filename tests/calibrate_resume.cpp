// Runs that never lose work: SIGKILL part-way and run again -> no finished evaluation lost or
// repeated, results identical to an uninterrupted run; SIGINT and SIGTERM stop cleanly (exit 130, 143) and resume.
#include "calibrate_support.hpp"

#include <doctest/doctest.h>

#include <chrono>
#include <csignal>
#include <thread>

using namespace support;

namespace {

// The stand-in with 40 ms per evaluation: about 1 s for the ~40 evaluations on 2 jobs, long
// enough to be killed in the middle.
std::string slow_config() { return model_config({{"noise_cv = 0.003", "noise_cv = 0.003\ndelay_ms = 40"}}); }

pid_t start_run(const fs::path& cfg, const fs::path& out) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        std::freopen("/dev/null", "w", stderr);
        std::freopen("/dev/null", "w", stdout);
        ::execl(DEMCAL_CLI, DEMCAL_CLI, "run", cfg.c_str(), "--out", out.c_str(), "--jobs", "2", "--no-report", static_cast<char*>(nullptr));
        std::_Exit(127);
    }
    return pid;
}

int wait_exit(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// Waits until at least `n` evaluations are stored (or the run ended).
void wait_for(const fs::path& out, int n, pid_t pid) {
    for (int i = 0; i < 2000 && stored_evaluations(out) < n; ++i) {
        int status = 0;
        if (::waitpid(pid, &status, WNOHANG) == pid) FAIL("the run ended before it could be interrupted");
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

nlohmann::json summary(const fs::path& out) { return nlohmann::json::parse(slurp(out / "summary.json")); }

}  // namespace

TEST_CASE("resume: SIGKILL part-way, run again: nothing lost, nothing repeated, same results") {
    const fs::path dir = scratch("kill");
    const fs::path cfg = write_config(dir, slow_config());
    const pid_t reference = start_run(cfg, dir / "reference");
    REQUIRE(wait_exit(reference) == 0);
    const auto uninterrupted = summary(dir / "reference");
    const int unique = stored_evaluations(dir / "reference");

    const pid_t victim = start_run(cfg, dir / "killed");
    wait_for(dir / "killed", 12, victim);
    ::kill(victim, SIGKILL);
    CHECK(wait_exit(victim) == 128 + SIGKILL);
    CHECK_FALSE(fs::exists(dir / "killed" / "summary.json"));  // killed before the end
    const int kept = stored_evaluations(dir / "killed");
    CHECK(kept >= 12);
    CHECK(kept < unique);

    REQUIRE(wait_exit(start_run(cfg, dir / "killed")) == 0);
    const auto resumed = summary(dir / "killed");
    CHECK(comparable(resumed) == comparable(uninterrupted));
    CHECK(stored_evaluations(dir / "killed") == unique);
    // Every unique evaluation computed exactly once over the two processes: the killed one
    // computed `kept`, the resumed one the rest.
    CHECK(resumed["evaluations"]["computed"].get<int>() == unique - kept);
    CHECK(resumed["evaluations"]["computed"].get<int>() + resumed["evaluations"]["reused"].get<int>() ==
          uninterrupted["evaluations"]["computed"].get<int>() + uninterrupted["evaluations"]["reused"].get<int>());
}

TEST_CASE("resume: SIGINT and SIGTERM stop cleanly (a message and exit 130, 143, not killed by the signal), and the next run completes") {
    for (const int sig : {SIGINT, SIGTERM}) {
        CAPTURE(sig);
        const fs::path dir = scratch(sig == SIGINT ? "sigint" : "sigterm");
        const fs::path cfg = write_config(dir, slow_config());
        const pid_t pid = start_run(cfg, dir / "run");
        wait_for(dir / "run", 8, pid);
        ::kill(pid, sig);
        int status = 0;
        ::waitpid(pid, &status, 0);
        // exited through the handler's message and exit, not killed by the signal (before: SIGTERM
        // killed the process, with no word of what was kept)
        REQUIRE(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 128 + sig);
        CHECK_FALSE(fs::exists(dir / "run" / "summary.json"));
        const int kept = stored_evaluations(dir / "run");
        CHECK(kept >= 8);
        REQUIRE(wait_exit(start_run(cfg, dir / "run")) == 0);
        CHECK(summary(dir / "run")["evaluations"]["computed"].get<int>() == stored_evaluations(dir / "run") - kept);
    }
}
