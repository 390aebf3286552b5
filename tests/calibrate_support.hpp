// Helpers shared by the calibrate pipeline tests: scratch directories, the stand-in config with
// edits, running the CLI, reading summaries.
#pragma once

#include <nlohmann/json.hpp>
#include "doe/csv.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace support {
namespace fs = std::filesystem;

/// The whole file, as doe::read_file_text reads it.
inline std::string slurp(const fs::path& p) { return doe::read_file_text(p.string()); }

/// Writes `text` to p, creating its folder.
inline void spit(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
}

/// A fresh scratch root for one test binary (`prefix` + its pid), with the fake scheduler of
/// tests/data/fake_slurm made executable: a checkout need not keep the mode bits.
inline fs::path fake_slurm_root(const std::string& prefix) {
    const fs::path d = fs::temp_directory_path() / (prefix + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    for (const char* tool : {"sbatch", "squeue", "sacct"})
        fs::permissions(fs::path(DEMCAL_TEST_DATA) / "fake_slurm" / tool, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                                                            fs::perms::others_read | fs::perms::others_exec);
    return d;
}

inline fs::path scratch(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("demcal_pipe_" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

/// tests/data/calibrate_model.toml with `from` replaced by `to` (each must occur).
inline std::string model_config(const std::vector<std::pair<std::string, std::string>>& edits = {}) {
    std::string text = slurp(std::string(DEMCAL_TEST_DATA) + "/calibrate_model.toml");
    for (const auto& [from, to] : edits) {
        const auto at = text.find(from);
        if (at == std::string::npos) throw std::runtime_error("test edit not found: " + from);
        text.replace(at, from.size(), to);
    }
    return text;
}

inline fs::path write_config(const fs::path& dir, const std::string& text, const std::string& name = "config.toml") {
    std::ofstream(dir / name) << text;
    return dir / name;
}

struct Outcome {
    int exit_code = 0;
    std::string out, err;
};

inline Outcome cli(const std::string& args, const std::string& env = "") {
    static int n = 0;
    const fs::path out = fs::temp_directory_path() / ("demcal_pipe_out_" + std::to_string(::getpid()) + "_" + std::to_string(++n));
    const std::string cmd = env + " \"" + std::string(DEMCAL_CLI) + "\" " + args + " >\"" + out.string() + ".o\" 2>\"" +
                            out.string() + ".e\" </dev/null";
    const int status = std::system(cmd.c_str());
    Outcome o{WEXITSTATUS(status), slurp(out.string() + ".o"), slurp(out.string() + ".e")};
    fs::remove(out.string() + ".o");
    fs::remove(out.string() + ".e");
    return o;
}

/// summary.json without what legitimately differs between runs: timings and the computed/reused split.
inline nlohmann::json comparable(nlohmann::json j) {
    j.erase("timings_s");
    j.erase("evaluations");
    return j;
}

inline int stored_evaluations(const fs::path& run_dir) {
    int n = 0;
    if (!fs::exists(run_dir / "evaluations")) return 0;
    for (const auto& e : fs::directory_iterator(run_dir / "evaluations"))
        if (e.path().filename().string()[0] != '.') ++n;
    return n;
}

}  // namespace support
