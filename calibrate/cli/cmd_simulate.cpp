// calibrate simulate SCENARIO.toml [--params RUN_DIR/parameters.toml] [--set key=value ...] --out DIR
//                   [--check-quasi-static] [--vtk]
// calibrate simulate --list-keys
// Runs one DEM scenario (dem_core) and writes DIR/curve.csv, DIR/summary.json, DIR/breaks.csv;
// --list-keys prints the scenario reference (dem::scenario_keys_markdown(), docs/SCENARIO.md).
#include "commands.hpp"
#include "calibrate/parameter_set.hpp"

#include <dem/scenario_keys.hpp>
#include <dem/simulation.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

void register_simulate(CLI::App& app) {
  struct Opts {
    std::string scenario, out, params;
    std::vector<std::string> sets;
    bool check_qs = false, vtk = false, quiet = false, list_keys = false;
    int threads = -1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("simulate", "Run one DEM scenario (TOML) and write its force-displacement curve and summary");
  CLI::Option* scenario = sub->add_option("scenario", o->scenario, "Scenario TOML file")->required()->check(CLI::ExistingFile);
  sub->add_option("--params", o->params, "A parameter set (RUN_DIR/parameters.toml of `calibrate run`) applied before --set")
      ->check(CLI::ExistingFile);
  sub->add_option("--set", o->sets, "Override a scenario value: dotted.key=value (repeatable; wins over --params)");
  CLI::Option* out = sub->add_option("--out", o->out, "Output directory (curve.csv, summary.json, breaks.csv)")->required();
  sub->add_flag("--check-quasi-static", o->check_qs, "Rerun at a lower speed and compare the peak forces");
  sub->add_flag("--vtk", o->vtk, "Write VTK snapshots for ParaView to OUT/vtk (open particles.pvd and walls.pvd): the first and the last state, and every [output] vtk_every_steps steps between");
  sub->add_option("--threads", o->threads, "OpenMP threads (overrides simulation.threads)")->check(at_least(0));
  sub->add_flag("--quiet", o->quiet, "No progress line");
  // Option callbacks run before CLI11 checks the required options: with --list-keys neither the
  // scenario nor --out is needed (without it the messages for a missing one are CLI11's own).
  sub->add_flag_callback(
      "--list-keys",
      [o, scenario, out]() {
        o->list_keys = true;
        scenario->required(false);
        out->required(false);
      },
      "Print the scenario keys (table, kind, unit, default, meaning) as Markdown, as in docs/SCENARIO.md, and exit");
  sub->callback([o]() {
    if (o->list_keys) {
      fmt::print("{}", dem::scenario_keys_markdown());
      return;
    }
    // an --out that is a file would be found only after the whole simulation
    {
      std::error_code ec;
      if (std::filesystem::exists(o->out, ec) && !std::filesystem::is_directory(o->out, ec))
        throw std::runtime_error(fmt::format("{}: the output directory is a file (--out)", o->out));
      for (std::filesystem::path p = std::filesystem::absolute(o->out, ec).parent_path(); !p.empty() && p != p.parent_path(); p = p.parent_path())
        if (std::filesystem::exists(p, ec)) {
          if (!std::filesystem::is_directory(p, ec))
            throw std::runtime_error(fmt::format("{}: cannot make the output directory: {} is a file (--out)", o->out, p.string()));
          break;
        }
    }
    std::vector<std::string> sets;
    if (!o->params.empty()) {
      const std::vector<calibrate::ParameterEntry> ps = calibrate::read_parameter_set(o->params);
      for (const auto& p : ps) sets.push_back(p.key + "=" + p.value);
      // the scenario reader names the scenario and who gave a bad override; a parameter set's key
      // must be named by its own file and line, so find the one that fails (only when one does)
      try {
        (void)dem::load_scenario(o->scenario, sets, "--params");
      } catch (const dem::InputError& all) {
        (void)dem::load_scenario(o->scenario);  // the scenario's own error, if it has one
        for (const auto& p : ps) try {
            (void)dem::load_scenario(o->scenario, {p.key + "=" + p.value}, "--params");
          } catch (const dem::InputError& e) {
            throw dem::InputError(fmt::format("{}:{}: parameter '{}' (--params): {}", o->params, p.line, p.key, e.what()));
          }
        throw dem::InputError(fmt::format("{} (--params): {}", o->params, all.what()));
      }
    }
    sets.insert(sets.end(), o->sets.begin(), o->sets.end());  // --set wins: applied last
    if (o->threads >= 0) sets.push_back(fmt::format("simulation.threads={}", o->threads));
    const dem::Scenario s = dem::load_scenario(o->scenario, sets);
    dem::RunOptions ro;
    ro.check_quasi_static = o->check_qs;
    if (o->vtk) ro.vtk_dir = std::filesystem::path(o->out) / "vtk";
    const bool tty = !o->quiet && isatty(fileno(stderr));
    if (tty)
      ro.progress = [](const dem::Progress& p) {
        fmt::print(stderr, "\rstep {:>9}  travel {:7.3f} mm  force {:8.3f} N  peak {:8.3f} N  broken {:>6}  ", p.step,
                   p.displacement_mm, p.force_N, p.peak_force_N, p.broken_bonds);
        std::fflush(stderr);
      };
    dem::Result r = dem::run(s, ro);  // throws (and writes nothing) on bad input or a blow-up
    // the run as asked for (the scenario, the set, the overrides), for a recording made from it
    // (calibrate synthesize-recording says what was concealed by a --set)
    r.summary.command = "calibrate simulate " + o->scenario + (o->params.empty() ? "" : " --params " + o->params);
    for (const auto& kv : o->sets) r.summary.command += " --set " + kv;
    if (tty) fmt::print(stderr, "\n");
    for (const auto& w : r.summary.warnings) fmt::print(stderr, "warning: {}\n", w);
    dem::write_result(r, o->out);
    const auto& m = r.summary;
    // Without --check-quasi-static only the energy ratio is known: "passed/FAILED" there was read
    // as the full check (the rerun at a lower speed), so print the ratio for what it is.
    const std::string qs =
        o->check_qs ? fmt::format("quasi-static {}", m.quasi_static.passed ? "passed" : "FAILED")
                    : fmt::format("kinetic/elastic energy {:.3g} (quasi-static by energy{}; --check-quasi-static reruns slower)",
                                  m.quasi_static.kinetic_to_elastic,
                                  m.quasi_static.kinetic_to_elastic > m.quasi_static.threshold
                                      ? fmt::format(": NOT, above {:.3g}", m.quasi_static.threshold)
                                      : "");
    // the stop's reason beside the peak: a force_drop stop at a peak with no bond broken, or a travel
    // stop at the peak, is not a failure load (the warnings above say so)
    const std::string stopped = m.stop_reason == "travel" ? "stopped at stop.travel_mm"
                                : m.stop_reason == "force_drop" ? "stopped by stop.force_drop_fraction"
                                                                : "stopped at stop.max_steps";
    // where the specimen is, as generated: the walls are placed against it (helper-48's supports
    // stood 0.11 mm clear of an alfalfa stem whose hollow cylinder was narrower than its nominal size)
    fmt::print("specimen (sphere surfaces) x [{:.3f}, {:.3f}] y [{:.3f}, {:.3f}] z [{:.3f}, {:.3f}] mm\n", m.specimen_lo_mm.x, m.specimen_hi_mm.x,
               m.specimen_lo_mm.y, m.specimen_hi_mm.y, m.specimen_lo_mm.z, m.specimen_hi_mm.z);
    fmt::print("peak force {:.3f} N at {:.3f} mm; {} particles, {} bonds ({} broken); {}; {} steps of {:.3g} s ({}); "
               "{}; {:.2f} s wall\n",
               m.peak_force_N, m.displacement_at_peak_mm, m.particles, m.bonds, m.broken_bonds, stopped, m.steps, m.dt_s, m.dt_mode,
               qs, m.wall_time_s);
    // the check was asked for: its failure is the answer, and a script must see it in the exit
    // status (the results stay written, for a look at why)
    if (o->check_qs && !m.quasi_static.passed) {
      const auto& q = m.quasi_static;
      throw std::runtime_error(fmt::format(
          "--check-quasi-static failed: {}; the results are written to {} — lower simulation.speed_scale (the blade moves that many times faster than the test)",
          q.kinetic_to_elastic > q.threshold
              ? fmt::format("kinetic / elastic energy {:.3g} above {:.3g}", q.kinetic_to_elastic, q.threshold)
              : fmt::format("peak {:.2f} N against {:.2f} N at {:g}x the speed ({:+.1f} %, tolerance {:.0f} %)", m.peak_force_N, q.rerun_peak_force_N,
                            q.rerun_speed_scale / m.speed_scale, 100 * (m.peak_force_N - q.rerun_peak_force_N) / q.rerun_peak_force_N,
                            100 * q.tolerance),
          o->out));
    }
  });
}
