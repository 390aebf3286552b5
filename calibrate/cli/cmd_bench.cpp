// calibrate bench dem [--threads N] [--steps N] [--json OUT] [--lattice hcp|sc]
// The reference straw of shared/peers/yade_straw_bench.py on dem_core.
#include "commands.hpp"

#include "doe/csv.hpp"

#include <dem/bench.hpp>

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <stdexcept>

void register_bench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  auto o = std::make_shared<dem::BenchOptions>();
  auto json = std::make_shared<std::string>();
  CLI::App* sub = bench->add_subcommand("dem", "Time the DEM engine on the reference straw (same lattice as the Yade peer script)");
  sub->add_option("--threads", o->threads, "OpenMP threads")->capture_default_str();
  sub->add_option("--steps", o->steps, "Timed steps")->capture_default_str();
  sub->add_option("--lattice", o->lattice, "hcp (3150 particles) or sc (2300)")->capture_default_str();
  sub->add_option("--json", *json, "Also write the result as JSON to this file");
  sub->callback([o, json]() {
    // a --json that cannot be written is refused before the benchmark runs, not after it
    if (!json->empty()) {
      std::error_code ec;
      const std::filesystem::path p(*json);
      if (std::filesystem::is_directory(p, ec))
        throw std::runtime_error(fmt::format("--json {}: is a directory, not a file", *json));
      const std::filesystem::path parent = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
      if (!std::filesystem::is_directory(parent, ec))
        throw std::runtime_error(fmt::format("--json {}: its directory {} does not exist", *json, parent.string()));
    }
    const dem::BenchResult b = dem::run_bench(*o);
    fmt::print("lattice {}  particles {}  bonds {}  steps {}  threads {}\n", b.lattice, b.particles, b.bonds, b.steps, b.threads);
    fmt::print("wall {:.3f} s  {:.1f} us/step  bond_steps_per_s {:.4g}  particle_steps_per_s {:.4g}  ({:.4f} us/bond-step)\n",
               b.wall_s, b.us_per_step, b.bond_steps_per_s, b.particle_steps_per_s, 1e6 / b.bond_steps_per_s);
    fmt::print("dt {:.4g} s ({})  contacts {}  broken bonds {}  peak RSS {:.1f} MB\n", b.dt_s, b.dt_mode, b.contacts,
               b.broken_bonds, b.peak_rss_kb / 1024.0);
    if (!json->empty()) doe::write_file_atomic(*json, b.to_json());  // no half-written file, no .tmp left
  });
}
