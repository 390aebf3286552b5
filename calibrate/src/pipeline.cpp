// The calibration pipeline: each stage builds a design with doe, evaluates it through the executor
// and the run store, and analyses it with surrogate / solve. The summary is built as JSON as the
// stages go, so a run stopped by an outcome (no bracket, unreachable target) still writes what it has.
#include "calibrate/pipeline.hpp"

#include "calibrate/evaluation.hpp"
#include "calibrate/executor.hpp"
#include "calibrate/report.hpp"
#include "calibrate/solve.hpp"
#include "calibrate/solve_json.hpp"
#include "calibrate/store.hpp"
#include "surrogate/json.hpp"

#if __has_include(<dem/scenario.hpp>)
#include <dem/scenario.hpp>
#include <dem/simulation.hpp>
#define DEMCAL_PIPELINE_HAS_DEM 1
#endif
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <regex>
#include <sstream>
#include <set>
#include <unistd.h>

namespace calibrate {
namespace {

using doe::InputError;
using nlohmann::json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(); }

/// A message on one line (a multi-line reason's lines joined by " | "), at most 400 characters.
std::string one_line(const std::string& text) {
    std::string s;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (!line.empty()) s += (s.empty() ? "" : " | ") + line;
    }
    if (s.size() > 400) s = s.substr(0, 397) + "...";
    return s;
}

/// Whether two failures have the same cause: their reasons alike but for the work directory a
/// command evaluation names (each its own).
bool same_cause(const std::string& a, const std::string& b) {
    static const std::regex work_dir(R"(\(work dir [^)]*\))");
    return std::regex_replace(a, work_dir, "") == std::regex_replace(b, work_dir, "");
}

/// A progress line's start of a batch: how many are reused from the run store, how many of its
/// stored failures (from an earlier run into the same directory) are run again, and how many of the
/// design's runs repeat another's values and packing (a 12-run Plackett–Burman on 4 factors repeats
/// a row; the design points share one packing seed): one evaluation each, counted as the design has
/// them.
std::string progress_start_line(const std::string& stage, std::size_t total, std::size_t reused, std::size_t retried,
                                std::size_t runs) {
    std::string s = fmt::format("{}: {} evaluations", stage, total);
    if (runs > total)
        s += fmt::format(" for {} runs ({} of them repeat{} another's values and packing: evaluated once)", runs, runs - total,
                         runs - total == 1 ? "s" : "");
    s += fmt::format(", {} already in the run store", reused);
    if (retried) s += fmt::format(", {} stored failure{} of an earlier run retried", retried, retried == 1 ? "" : "s");
    return s;
}

/// Progress of one batch: a bar with counts and ETA on a terminal, one plain line per result otherwise.
class Progress {
public:
    Progress(std::string stage, std::size_t total, std::size_t already, std::size_t retried, std::size_t runs, bool bar, bool quiet)
        : stage_(std::move(stage)), total_(total), done_(already), bar_(bar && ::isatty(2)), quiet_(quiet),
          start_(Clock::now()) {
        if (!quiet_ && (!bar_ || retried))
            std::fprintf(stderr, "%s\n", progress_start_line(stage_, total_, done_, retried, runs).c_str());
        draw();
    }
    void tick(bool ok) {
        ++done_;
        ++computed_;
        failed_ += ok ? 0 : 1;
        draw();
    }
    ~Progress() {
        if (!quiet_ && bar_) std::fprintf(stderr, "\n");
    }

private:
    void draw() const {
        if (quiet_) return;
        const double elapsed = seconds_since(start_);
        const std::size_t left = total_ - done_;
        const std::string eta = computed_ ? fmt::format("{:.0f} s", elapsed / static_cast<double>(computed_) * static_cast<double>(left)) : "?";
        const std::string failed = failed_ ? fmt::format(", {} failed", failed_) : "";
        if (bar_) {
            const int width = 30, filled = total_ ? static_cast<int>(width * done_ / total_) : width;
            std::fprintf(stderr, "\r%-18s [%s%s] %zu/%zu  ETA %s%s   ", stage_.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                         std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done_, total_, eta.c_str(), failed.c_str());
        } else if (computed_) {
            std::fprintf(stderr, "%s: %zu/%zu done, ETA %s%s\n", stage_.c_str(), done_, total_, eta.c_str(), failed.c_str());
        }
    }
    std::string stage_;
    std::size_t total_, done_, computed_ = 0, failed_ = 0;
    bool bar_, quiet_;
    Clock::time_point start_;
};

/// The packing seed of a stage's evaluation. With common random numbers every point of a stage
/// (the steepest path sharing the screening's) gets the same packings, replicate by replicate; the
/// verification's are always its own.
std::uint64_t packing_seed(const Config& config, const std::string& stage, int point, int replicate) {
    // A deterministic packing (no seed key with the DEM) makes replicates the same run: one key.
    if (config.noise.seed_key.empty() && config.evaluator.kind == "dem") return 0;
    const bool shared = config.noise.common_random_numbers && stage != "verification";
    const std::string text = shared ? fmt::format("{}/{}/r{}", config.seed, stage == "steepest" ? "screening" : stage, replicate)
                                    : fmt::format("{}/{}/p{}/r{}", config.seed, stage, point, replicate);
    return fnv1a64(text) & 0x7fffffffULL;  // a TOML integer, positive
}

/// The centre of a factor's range (a log factor's geometric one), where the design's coded 0 is.
double factor_centre(const FactorSpec& f) { return doe::Factor{f.name, "", "", f.low, f.high, f.scale}.center(); }

/// The value a factor is held at where the screening drops it: its `hold`, else its centre.
double hold_value(const FactorSpec& f) { return f.hold ? *f.hold : factor_centre(f); }

/// The factors the response-surface design needs at least: the screening tops its kept set up to these.
std::size_t factors_the_surface_needs(const ResponseSurfaceSpec& spec) { return spec.design == "box_behnken" ? 3 : 2; }

/// The replicate index of a response-surface run: centre points are replicates of one point, each
/// on a packing of its own (numbered on from the earlier centre points'); other points as given.
int surface_replicate(bool is_centre, int centres_before, int design_replicates, int r) {
    return is_centre ? centres_before * design_replicates + r : r;
}

bool box_behnken_falls_back(const ResponseSurfaceSpec& spec, int k) { return spec.design == "box_behnken" && (k < 3 || k > 7); }

/// The response-surface design in the kept factors: the config's, or a face-centred central
/// composite where a Box–Behnken cannot be built for that many.
doe::Design response_surface_design(const ResponseSurfaceSpec& spec, const std::vector<std::string>& kept) {
    const int k = static_cast<int>(kept.size());
    if (spec.design == "box_behnken" && !box_behnken_falls_back(spec, k)) return doe::box_behnken(k, spec.center, kept);
    doe::CcdOptions o;
    o.n_center = spec.center;
    o.alpha = spec.alpha == "face" || spec.design != "central_composite" ? doe::Alpha::face_centered
              : spec.alpha == "orthogonal"                               ? doe::Alpha::orthogonal
                                                                         : doe::Alpha::rotatable;
    return doe::central_composite(k, o, kept);
}

/// A design point of a stage: coded and natural values of the stage's factors.
struct Point {
    Eigen::VectorXd coded;
    Eigen::VectorXd natural;
};

struct Row {
    int point = 0, replicate = 0;
    EvaluationResult result;
};

class Runner {
public:
    Runner(const Config& c, const RunOptions& o)
        : config_(c), options_(o), evaluator_(make_evaluator(c)), store_(o.out),
          executor_(make_executor(o.executor, o.out, c, o.jobs > 0 ? o.jobs : c.jobs, o.slurm, &interrupt_requested())) {
        primary_ = c.targets.front();
        if (primary_.unit.empty()) primary_.unit = unit_of_name(primary_.response);  // for messages and the report
        for (const auto& f : c.factors) hold_[f.name] = hold_value(f);
    }

    PipelineSummary run();
    void warn(const std::vector<std::string>& texts) {
        for (const auto& t : texts) warn(t);
    }

private:
    // ---- evaluations ---------------------------------------------------------------------------
    Evaluation make_evaluation(const std::string& stage, int point, int replicate,
                               const std::map<std::string, double>& values) const {
        Evaluation e;
        e.stage = stage;
        e.point = point;
        e.replicate = replicate;
        e.seed = packing_seed(config_, stage, point, replicate);
        e.overrides = config_.fixed;
        for (const auto& f : config_.factors) {
            const auto it = values.find(f.name);
            e.overrides[f.key] = exact_text(it != values.end() ? it->second : hold_.at(f.name));
        }
        if (!config_.noise.seed_key.empty()) e.overrides[config_.noise.seed_key] = std::to_string(e.seed);
        e.key = evaluation_key(*evaluator_, e);
        return e;
    }

    EvaluationResult attempt(const Evaluation& e) const {
        return evaluate_with_retries(*evaluator_, e, config_.faults.retries);
    }

    /// Evaluates a batch: stored results are reused, the rest computed concurrently and each saved
    /// the moment it finishes. Results come back in batch order, whatever the completion order.
    std::vector<EvaluationResult> evaluate(const std::string& stage, const std::vector<Evaluation>& batch) {
        std::vector<EvaluationResult> results(batch.size());
        std::map<std::string, std::vector<std::size_t>> by_key;
        for (std::size_t i = 0; i < batch.size(); ++i) by_key[batch[i].key].push_back(i);
        std::vector<Evaluation> todo;
        std::vector<std::string> retried;
        for (const auto& [key, indices] : by_key) {
            auto stored = store_.find(key);
            // A failure stored by an earlier run into this directory (a simulator missing then,
            // installed now) is run again; one this run already attempted (with its retries) stays.
            if (stored && !stored->ok && !attempted_.count(key)) {
                retried.push_back(key);
                stored.reset();
            }
            if (stored) {
                for (auto i : indices) results[i] = *stored;
                ++reused_;
                failed_ += stored->ok ? 0 : 1;
            } else {
                todo.push_back(batch[indices.front()]);
                attempted_.insert(key);
            }
        }
        total_ += by_key.size();
        // The stored failures are set aside (a rename), so that every executor evaluates them;
        // one not evaluated again (interrupted) gets its record back.
        std::vector<fs::path> aside;
        for (const auto& key : retried) aside.push_back(store_.set_aside(key));
        const auto restore = [&] {
            for (std::size_t i = 0; i < retried.size(); ++i) store_.restore(retried[i], aside[i]);
        };
        try {
            Progress progress(stage, by_key.size(), by_key.size() - todo.size(), retried.size(), batch.size(), options_.progress_bar,
                              options_.quiet);
            executor_->run(todo, [this](const Evaluation& e) { return attempt(e); },
                          [&](std::size_t i, EvaluationResult r) {
                              if (!r.ok && interrupt_requested()) return;  // aborted, not a result: not stored
                              store_.save(todo[i], r);
                              ++computed_;
                              failed_ += r.ok ? 0 : 1;
                              for (auto j : by_key[todo[i].key]) results[j] = r;
                              progress.tick(r.ok);
                          });
        } catch (...) {
            restore();
            throw;
        }
        restore();
        if (interrupt_requested())
            throw Interrupted(fmt::format("interrupted during {}: {} evaluations are stored in {}; run the same "
                                          "command again to resume", stage, computed_ + reused_, store_.dir().string()));
        record_failures(stage, batch, results);
        record_unfailed(stage, batch, results);
        return results;
    }

    /// Evaluations the engine stopped at the travel with the force still at its peak (its summary's
    /// peak_at_stop): their peak_force_N is the force at the stop, not a failure load, and the
    /// stage's fits take it for one (helper-48's alfalfa stem: a screening run at 70 N, 5.0002 mm,
    /// no bond broken). One warning per stage, over all of its batches, naming the first of them.
    void record_unfailed(const std::string& stage, const std::vector<Evaluation>& batch, const std::vector<EvaluationResult>& results) {
        Unfailed& u = unfailed_[stage];
        for (std::size_t i = 0; i < batch.size(); ++i) {
            if (!results[i].ok || results[i].summary_json.empty() || !u.evaluations.insert(batch[i].key).second) continue;
            const json j = json::parse(results[i].summary_json, nullptr, false);
            if (j.is_object() && j.value("peak_at_stop", false))
                u.runs.push_back(fmt::format("point {} replicate {}", batch[i].point + 1, batch[i].replicate + 1));
        }
        if (u.runs.empty()) return;
        constexpr std::size_t listed = 6;
        const std::vector<std::string> first(u.runs.begin(), u.runs.begin() + static_cast<std::ptrdiff_t>(std::min(listed, u.runs.size())));
        const std::string text =
            fmt::format("{}: {} of {} evaluations stopped at the scenario's stop.travel_mm with the force still at its peak ({}{}): the "
                        "specimen had not failed, so their peak_force_N is the force at the stop; raise stop.travel_mm in the scenario",
                        stage, u.runs.size(), u.evaluations.size(), fmt::join(first, ", "),
                        u.runs.size() > listed ? fmt::format(" and {} more", u.runs.size() - listed) : "");
        if (u.warning < 0) {
            u.warning = static_cast<int>(warnings_.size());
            warn(text);
        } else {
            warnings_[static_cast<std::size_t>(u.warning)] = text;
        }
    }

    void record_failures(const std::string& stage, const std::vector<Evaluation>& batch, const std::vector<EvaluationResult>& results) {
        std::vector<std::string> lines;
        for (std::size_t i = 0; i < batch.size(); ++i) {
            if (results[i].ok) continue;
            failures_.push_back({{"stage", stage}, {"point", batch[i].point + 1}, {"replicate", batch[i].replicate + 1},
                                 {"key", batch[i].key}, {"reason", results[i].error}, {"attempts", results[i].attempts}});
            lines.push_back(fmt::format("{} point {} replicate {} (evaluations/{}): {}", stage, batch[i].point + 1,
                                        batch[i].replicate + 1, batch[i].key, results[i].error));
        }
        if (!lines.empty() && config_.faults.on_failure == "stop")
            fail(fmt::format("{} evaluation(s) failed (faults.on_failure = \"stop\"): {}", lines.size(), fmt::join(lines, "; ")));
        for (const auto& l : lines) warn("excluded failed evaluation: " + l);
    }

    /// Runs every point of a design (x replicates), returning one row per ok evaluation.
    std::vector<Row> evaluate_points(const std::string& stage, const std::vector<std::string>& names,
                                     const std::vector<Point>& points, int replicates, json& runs_json) {
        std::vector<Evaluation> batch;
        for (std::size_t p = 0; p < points.size(); ++p) {
            std::map<std::string, double> values;
            for (std::size_t j = 0; j < names.size(); ++j) values[names[j]] = points[p].natural[static_cast<Eigen::Index>(j)];
            for (int r = 0; r < replicates; ++r) batch.push_back(make_evaluation(stage, static_cast<int>(p), r, values));
        }
        const auto results = evaluate(stage, batch);
        std::vector<Row> rows;
        runs_json = json::array();
        for (std::size_t i = 0; i < batch.size(); ++i) {
            const auto& e = batch[i];
            const Point& pt = points[static_cast<std::size_t>(e.point)];
            json coded = json::object(), natural = json::object();
            for (std::size_t j = 0; j < names.size(); ++j) {
                coded[names[j]] = pt.coded[static_cast<Eigen::Index>(j)];
                natural[names[j]] = pt.natural[static_cast<Eigen::Index>(j)];
            }
            runs_json.push_back({{"point", e.point + 1}, {"replicate", e.replicate + 1}, {"seed", e.seed}, {"key", e.key},
                                 {"coded", coded}, {"natural", natural}, {"ok", results[i].ok},
                                 {"error", results[i].ok ? json() : json(results[i].error)},
                                 {"responses", results[i].ok ? json(results[i].responses) : json()}});
            if (results[i].ok) rows.push_back({e.point, e.replicate, results[i]});
        }
        return rows;
    }

    static std::vector<Point> points_of(const Eigen::MatrixXd& coded, const doe::Coding& coding) {
        std::vector<Point> points;
        for (Eigen::Index r = 0; r < coded.rows(); ++r) {
            const Eigen::VectorXd x = coded.row(r).transpose();
            points.push_back({x, coding.to_natural(x)});
        }
        return points;
    }

    static Eigen::VectorXd responses(const std::vector<Row>& rows, const std::string& name) {
        Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
        for (std::size_t i = 0; i < rows.size(); ++i) y[static_cast<Eigen::Index>(i)] = rows[i].result.responses.at(name);
        return y;
    }
    static Eigen::MatrixXd coded_rows(const std::vector<Row>& rows, const std::vector<Point>& points) {
        if (rows.empty()) return {};
        Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), points.front().coded.size());
        for (std::size_t i = 0; i < rows.size(); ++i)
            X.row(static_cast<Eigen::Index>(i)) = points[static_cast<std::size_t>(rows[i].point)].coded.transpose();
        return X;
    }

    // ---- outcomes ------------------------------------------------------------------------------
    /// "; the first failure (screening point 1, replicate 1): <its reason, on one line> (all 12 failed
    /// for this reason)": what a stage's "too few succeeded" error adds, so that the cause (a
    /// simulator not installed) is on the console, not only in summary.json. Empty without failures.
    std::string first_failure(const std::string& stage) const {
        const json* first = nullptr;
        std::size_t failed = 0, same = 0;
        for (const auto& f : failures_) {
            if (f["stage"] != stage) continue;
            ++failed;
            if (!first) first = &f;
            same += same_cause(f["reason"].get<std::string>(), (*first)["reason"].get<std::string>()) ? 1 : 0;
        }
        if (!first) return "";
        const std::string why = failed == 1 ? "" : same == failed ? fmt::format(" (all {} failed for this reason)", failed)
                                                 : fmt::format(" ({} of {} failed for this reason)", same, failed);
        return fmt::format("; the first failure ({} point {}, replicate {}): {}{}", stage, (*first)["point"].get<int>(),
                           (*first)["replicate"].get<int>(), one_line((*first)["reason"].get<std::string>()), why);
    }

    void warn(const std::string& text) { warnings_.push_back(text); }
    [[noreturn]] void fail(const std::string& reason) {
        summary_["status"] = "failed";
        summary_["error"] = reason;
        write_summary();
        throw InputError(reason);
    }
    void write_summary() {
        summary_["warnings"] = warnings_;
        summary_["failures"] = failures_;
        summary_["evaluations"] = {{"total", total_}, {"computed", computed_}, {"reused", reused_}, {"failed", failed_}};
        timings_["total"] = seconds_since(start_);
        summary_["timings_s"] = timings_;
        store_.write("summary.json", summary_.dump(2) + "\n");
    }

    // ---- stages --------------------------------------------------------------------------------
    void screening();
    void steepest();
    void response_surface();
    void solve();
    void verification();
    struct Verified {
        json v;                 ///< the verification object (forces, errors, mean, sd, CV, ci95, accepted)
        bool accepted = false, mean_ok = false;
        double mean = NAN;      ///< NaN with fewer than two successful replicates
    };
    Verified verify_at(int iteration, const std::map<std::string, double>& values);
    Verified refine(Verified initial);
    void write_parameters();
    json noise_note(const std::string& stage, const std::vector<double>& center, double effect_scale);
    void unresolved_factors(const surrogate::Fit& fit);
    std::set<std::string> unresolved_;  ///< kept factors with no significant term in the response surface

    const Config& config_;
    RunOptions options_;
    std::unique_ptr<Evaluator> evaluator_;
    RunStore store_;
    std::unique_ptr<Executor> executor_;
    Target primary_;
    std::map<std::string, double> hold_;       ///< value of each factor when not varied
    std::vector<std::string> kept_;             ///< factors kept by screening
    std::optional<surrogate::Screening> screening_;
    std::vector<double> screening_center_;  // the primary response of the screening's centre runs
    Eigen::VectorXd bracket_low_, bracket_high_;///< natural values of the kept factors at the bracket steps
    std::map<std::string, surrogate::Fit> fits_;///< response surface per response
    std::optional<doe::Coding> rsm_coding_;
    std::map<std::string, double> chosen_;      ///< the solution, natural, kept factors
    json summary_ = json::object(), timings_ = json::object(), warnings_ = json::array(), failures_ = json::array();
    struct Unfailed {                      // record_unfailed, per stage
        std::set<std::string> evaluations;  // the keys seen
        std::vector<std::string> runs;      // those stopped at their peak
        int warning = -1;                   // its line in warnings_
    };
    std::map<std::string, Unfailed> unfailed_;
    std::size_t total_ = 0, computed_ = 0, reused_ = 0, failed_ = 0;
    std::set<std::string> attempted_;  ///< keys this run evaluated (a stored failure of theirs is not retried again)
    bool accepted_ = false;
    Clock::time_point start_ = Clock::now();
};

// A factor the response surface keeps but none of whose terms (its linear term, its square, its
// interactions) is significant at Design-Expert's 0.10 does not act on the response within the
// region, and the solve's value for it is one of many that give the target (helper-51's soybean
// seed: the normal strength at p 0.64, reported as calibrated at 3.39e6 Pa, with only the
// scatter's warning). Said, with its terms' p, so that its value is not taken for a calibration.
void Runner::unresolved_factors(const surrogate::Fit& fit) {
    constexpr double alpha = 0.10;
    for (std::size_t j = 0; j < fit.model.factors.size(); ++j) {
        std::string terms;
        bool any = false, resolved = false;
        for (std::size_t t = 0; t < fit.model.terms.size(); ++t) {
            const auto& powers = fit.model.terms[t].powers;
            if (j >= powers.size() || powers[j] == 0) continue;
            any = true;
            const double p = fit.terms[t].p;
            if (!std::isfinite(p) || p < alpha) resolved = true;
            terms += fmt::format("{}{} p {:.2f}", terms.empty() ? "" : ", ", fit.terms[t].name, p);
        }
        if (!any || resolved) continue;
        unresolved_.insert(fit.model.factors[j]);
        warn(fmt::format("response surface: {} acts on {} in none of its terms ({}; none below {}): within the region the target "
                         "does not determine it, and its solved value is one of many that give the same {} (parameters.toml says so; "
                         "hold it with screening.keep one fewer, or narrow the other factors' ranges so that its effect stands out)",
                         fit.model.factors[j], primary_.response, terms, alpha, primary_.response));
    }
}

json Runner::noise_note(const std::string& stage, const std::vector<double>& center, double effect_scale) {
    if (center.size() < 2) return json();
    const double mean = std::accumulate(center.begin(), center.end(), 0.0) / static_cast<double>(center.size());
    double ss = 0.0;
    for (double v : center) ss += (v - mean) * (v - mean);
    const double sd = std::sqrt(ss / static_cast<double>(center.size() - 1));
    const double band = std::abs(primary_.value) * config_.verification.acceptance_percent / 100.0;
    json j{{"stage", stage}, {"replicates", center.size()}, {"mean", mean}, {"sd", sd},
           {"cv_percent", mean != 0 ? 100.0 * sd / std::abs(mean) : 0.0}, {"acceptance_band", band},
           {"effect_scale", effect_scale}};
    // Comparable = within a factor of two: then single runs cannot resolve the band or the effect.
    if (2.0 * sd > band)
        warn(fmt::format("{}: the packing scatter (sd {:.3g} {} over {} replicated centre points) is comparable to the "
                         "acceptance band (±{:.3g} {}): replicate design points (noise.design_replicates) and verification runs",
                         stage, sd, primary_.unit, center.size(), band, primary_.unit));
    // an effect at round-off is no effect (the screening's inert-factor warning): no replicates resolve it
    if (effect_scale > 0 && 2.0 * sd > effect_scale && effect_scale > 1e-9 * std::abs(mean))
        warn(fmt::format("{}: the packing scatter (sd {:.3g} {}) is {} the smallest kept effect ({:.3g} {}): {}", stage, sd, primary_.unit,
                         sd > effect_scale ? fmt::format("{:.1f} times", sd / effect_scale) : std::string("comparable to"), effect_scale,
                         primary_.unit,
                         config_.noise.common_random_numbers
                             ? "common random numbers are already on (noise.common_random_numbers), so replicate the design "
                               "(noise.design_replicates)"
                             : "use common random numbers (noise.common_random_numbers = true) or replicate the design "
                               "(noise.design_replicates)"));
    return j;
}

void Runner::screening() {
    const auto t0 = Clock::now();
    const doe::Coding coding = config_.coding();
    std::vector<std::string> names;
    for (const auto& f : config_.factors) names.push_back(f.name);
    doe::Design design = doe::plackett_burman(config_.screening.runs, static_cast<int>(names.size()), names);
    std::vector<Point> points = points_of(design.coded, coding);
    const std::size_t n_two_level = points.size();
    for (int c = 0; c < config_.screening.center_replicates; ++c)
    {
        const Eigen::VectorXd zero = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(names.size()));
        points.push_back({zero, coding.to_natural(zero)});
    }
    json stage;
    stage["design"] = design.kind;
    stage["factors"] = names;
    // Centre points are separate evaluations (replicate index = centre number) so each gets its own packing.
    std::vector<Point> two_level(points.begin(), points.begin() + static_cast<long>(n_two_level));
    json runs;
    std::vector<Row> rows = evaluate_points("screening", names, two_level, config_.noise.design_replicates, runs);
    std::vector<double> center;
    if (config_.screening.center_replicates > 0) {
        json center_runs;
        std::vector<Evaluation> batch;
        const Point c = points.back();
        std::map<std::string, double> values;
        for (std::size_t j = 0; j < names.size(); ++j) values[names[j]] = c.natural[static_cast<Eigen::Index>(j)];
        for (int r = 0; r < config_.screening.center_replicates; ++r)
            batch.push_back(make_evaluation("screening", static_cast<int>(n_two_level), r, values));
        const auto results = evaluate("screening", batch);
        // The centre's coded 0 and its natural values (the geometric mean of a log factor's levels).
        std::map<std::string, double> zeros;
        for (const auto& name : names) zeros[name] = 0.0;
        for (std::size_t r = 0; r < results.size(); ++r) {
            runs.push_back({{"point", n_two_level + 1}, {"replicate", r + 1}, {"seed", batch[r].seed}, {"key", batch[r].key},
                            {"coded", json(zeros)}, {"natural", json(values)}, {"center", true}, {"ok", results[r].ok},
                            {"error", results[r].ok ? json() : json(results[r].error)},
                            {"responses", results[r].ok ? json(results[r].responses) : json()}});
            if (results[r].ok) center.push_back(results[r].responses.at(primary_.response));
        }
    }
    stage["runs"] = runs;
    if (rows.size() <= names.size() + 1)
        fail(fmt::format("screening: only {} of {} runs succeeded; too few to estimate {} effects{}", rows.size(),
                         two_level.size() * static_cast<std::size_t>(config_.noise.design_replicates), names.size(),
                         first_failure("screening")));
    screening_ = surrogate::screen(coded_rows(rows, two_level), responses(rows, primary_.response), names, config_.screening.alpha);
    const auto& s = *screening_;
    json effects = json::array();
    for (const auto& e : s.effects)
        effects.push_back({{"factor", e.factor}, {"effect", e.effect}, {"coefficient", e.coefficient},
                           {"sum_of_squares", e.sum_of_squares}, {"percent_contribution", e.percent_contribution},
                           {"F", number_or_null(e.F)}, {"p", number_or_null(e.p)}, {"rank", e.rank}, {"significant", e.significant}});
    stage["effects"] = effects;
    stage["lenth_me"] = number_or_null(s.lenth_me);
    stage["response"] = primary_.response;

    // Keep: the configured number by |effect| (the paper keeps 3), else the significant ones, topped
    // up by rank to what the response-surface design needs.
    const std::size_t needed = factors_the_surface_needs(config_.response_surface);
    std::string rule;
    if (config_.screening.keep > 0) {
        kept_.assign(s.ranking.begin(), s.ranking.begin() + config_.screening.keep);
        rule = fmt::format("the {} largest |effects| (screening.keep)", config_.screening.keep);
    } else {
        for (const auto& name : s.ranking)
            for (const auto& e : s.effects)
                if (e.factor == name && e.significant) kept_.push_back(name);
        rule = fmt::format("significant at alpha = {}", config_.screening.alpha);
        if (kept_.size() < needed) {
            for (const auto& name : s.ranking)
                if (kept_.size() < needed && std::find(kept_.begin(), kept_.end(), name) == kept_.end()) kept_.push_back(name);
            rule += fmt::format(", topped up by rank to the {} factors the {} design needs", needed, config_.response_surface.design);
            warn(fmt::format("screening: fewer than {} factors are significant; kept the {} largest effects", needed, needed));
        }
    }
    // Keep the config's factor order for every later stage (designs and equations read naturally).
    std::vector<std::string> ordered;
    for (const auto& n : names)
        if (std::find(kept_.begin(), kept_.end(), n) != kept_.end()) ordered.push_back(n);
    kept_ = ordered;
    stage["kept"] = kept_;
    stage["rule"] = rule;
    json dropped = json::array();
    for (const auto& f : config_.factors)
        if (std::find(kept_.begin(), kept_.end(), f.name) == kept_.end())
        {
            dropped.push_back({{"factor", f.name}, {"held_at", hold_.at(f.name)}, {"unit", f.unit}, {"key", f.key}});
            // a hold outside the screened range may be meant (a value known from elsewhere), but the
            // screening measured the factor's effect only inside it: its verdict does not reach there
            const double h = hold_.at(f.name);
            if (h < f.low || h > f.high)
                warn(fmt::format("screening: factor '{}' is dropped and held at {:.6g} {}, outside its screened range [{:.6g}, {:.6g}] {}: the "
                                 "screening says nothing of its effect there",
                                 f.name, h, f.unit, f.low, f.high, f.unit));
        }
    stage["dropped"] = dropped;
    // A kept factor whose effect is round-off beside the largest: the scenario's model does not use
    // its key as set (helper-48's tangential critical stress, its runs identical to the digit, was
    // kept by screening.keep = 3 at an effect of 1.2e-15 N; the run then advised replicating the
    // design against the packing scatter, which cannot help, and its natural equation carried
    // coefficients of 1e5).
    double largest = 0;
    std::string largest_name;
    for (const auto& e : s.effects)
        if (std::abs(e.effect) > largest) largest = std::abs(e.effect), largest_name = e.factor;
    json inert = json::array();
    for (const auto& e : s.effects) {
        if (std::find(kept_.begin(), kept_.end(), e.factor) == kept_.end() || !(std::abs(e.effect) <= 1e-9 * largest)) continue;
        const auto f = std::find_if(config_.factors.begin(), config_.factors.end(), [&](const FactorSpec& x) { return x.name == e.factor; });
        inert.push_back(e.factor);
        warn(fmt::format("screening: factor '{}' ({}) has no effect on {}: {:.3g} {} against {:.3g} {} for '{}', round-off: the scenario "
                         "does not use that key as set, or no run reaches what it governs (a shear strength where every bond breaks in "
                         "tension). It is kept by {}, and the response surface cannot resolve it: fix its key, or remove the factor",
                         e.factor, f != config_.factors.end() ? f->key : std::string("?"), primary_.response, e.effect, primary_.unit, largest,
                         primary_.unit, largest_name, rule));
    }
    stage["inert"] = inert;
    double smallest_kept = INFINITY;
    for (const auto& e : s.effects)
        if (std::find(kept_.begin(), kept_.end(), e.factor) != kept_.end()) smallest_kept = std::min(smallest_kept, std::abs(e.effect));
    stage["noise"] = noise_note("screening", center, smallest_kept);
    screening_center_ = center;
    summary_["stages"]["screening"] = stage;
    timings_["screening"] = seconds_since(t0);
}

void Runner::steepest() {
    const auto t0 = Clock::now();
    const doe::Coding coding = config_.coding().subset(kept_);
    const auto& lf = screening_->linear_fit;
    Eigen::VectorXd b(static_cast<Eigen::Index>(kept_.size()));
    for (std::size_t j = 0; j < kept_.size(); ++j) b[static_cast<Eigen::Index>(j)] = lf.coefficients[static_cast<Eigen::Index>(lf.model.term_index(kept_[j]))];
    // Box & Wilson: climb when the path's start (the centre of the kept factors, the dropped ones at
    // their holds) is below the target, descend when above. Where the screening ran centre points
    // they measured the centre itself; the first-order fit's intercept, the mean of the two-level
    // runs, misses the curvature there (examples/soil_aggregate: centre 6.0 N, intercept 7.32 N,
    // target 7.31 N: the path descended from 5.7 N and never reached it). The dropped factors'
    // effects at their coded holds are added to either (0 where held at their centres). A hold
    // the coding cannot place (a log factor held at 0: switched off) adds nothing; the screening's
    // warning names such a hold.
    const doe::Coding all = config_.coding();
    double dropped_part = 0;
    for (std::size_t j = 0; j < config_.factors.size(); ++j) {
        const auto& f = config_.factors[j];
        if (std::find(kept_.begin(), kept_.end(), f.name) != kept_.end()) continue;
        const double h = hold_.at(f.name);
        if (f.scale == doe::Scale::log && !(h > 0)) continue;
        const double coded = all.factors[j].to_coded(h);
        if (std::abs(coded) > 1e-9)  // the centre (a log factor's geometric one to round-off) adds nothing
            dropped_part += lf.coefficients[static_cast<Eigen::Index>(lf.model.term_index(f.name))] * coded;
    }
    const bool measured = !screening_center_.empty();
    const double start = dropped_part + (measured ? std::accumulate(screening_center_.begin(), screening_center_.end(), 0.0) /
                                                        static_cast<double>(screening_center_.size())
                                                  : lf.coefficients[0]);
    doe::SteepestOptions so;
    so.ascent = start < primary_.value;
    so.base_step = config_.steepest.base_step;
    if (!config_.steepest.base_factor.empty()) {
        const auto it = std::find(kept_.begin(), kept_.end(), config_.steepest.base_factor);
        if (it == kept_.end())
            fail(fmt::format("steepest.base_factor '{}' was dropped by screening (kept: {})", config_.steepest.base_factor, fmt::join(kept_, ", ")));
        so.base_factor = static_cast<int>(it - kept_.begin());
    }
    json stage;
    stage["direction"] = so.ascent ? "ascent" : "descent";
    stage["start_response"] = start;
    stage["start_from"] = fmt::format("{}{}", measured ? fmt::format("the mean of the screening's {} centre runs", screening_center_.size())
                                                       : std::string("the first-order fit's intercept"),
                                      dropped_part != 0 ? ", and the dropped factors' effects at their holds" : "");
    stage["factors"] = kept_;
    stage["coefficients"] = std::vector<double>(b.data(), b.data() + b.size());
    std::optional<doe::Bracket> bracket;
    std::vector<Point> points;
    std::vector<double> means;
    json runs;
    int n_steps = config_.steepest.steps;
    while (true) {
        so.n_steps = n_steps;
        const doe::Path path = doe::steepest(b, so, kept_, coding);
        points.clear();
        for (const auto& step : path.steps) {
            const Eigen::VectorXd natural = coding.to_natural(step.coded);
            // A linear factor whose range is positive must stay positive (a stiffness, a radius).
            bool physical = true;
            for (std::size_t j = 0; j < kept_.size(); ++j)
                if (coding.factors[j].low > 0 && natural[static_cast<Eigen::Index>(j)] <= 0) physical = false;
            if (!physical) break;
            points.push_back({step.coded, natural});
        }
        const auto rows = evaluate_points("steepest", kept_, points, config_.noise.design_replicates, runs);
        means.assign(points.size(), NAN);
        std::vector<int> counts(points.size(), 0);
        for (const auto& r : rows) {
            auto& m = means[static_cast<std::size_t>(r.point)];
            m = (counts[static_cast<std::size_t>(r.point)]++ ? m : 0.0) + r.result.responses.at(primary_.response);
        }
        for (std::size_t i = 0; i < means.size(); ++i) if (counts[i]) means[i] /= counts[i];
        std::vector<double> finite;
        std::vector<std::size_t> index;
        for (std::size_t i = 0; i < means.size(); ++i) if (std::isfinite(means[i])) { finite.push_back(means[i]); index.push_back(i); }
        bracket = doe::bracket_target(finite, primary_.value);
        if (bracket) {
            bracket->lower_index = index[bracket->lower_index];
            bracket->upper_index = index[bracket->upper_index];
            break;
        }
        const bool can_extend = config_.steepest.on_no_bracket == "extend" && n_steps < config_.steepest.max_steps &&
                                static_cast<int>(points.size()) == n_steps + 1;
        if (!can_extend) break;
        warn(fmt::format("steepest: no step among {} brackets the target {} {}; extending the path to {} steps", n_steps,
                         primary_.value, primary_.unit, config_.steepest.max_steps));
        n_steps = config_.steepest.max_steps;
    }
    stage["runs"] = runs;
    stage["step_means"] = json::array();
    for (double m : means) stage["step_means"].push_back(number_or_null(m));
    summary_["stages"]["steepest"] = stage;
    timings_["steepest"] = seconds_since(t0);
    if (!bracket) {
        // the steps that gave a response (a failed step's mean is NaN, which min/max would skip
        // only where it is not the first)
        std::vector<double> finite;
        for (double m : means)
            if (std::isfinite(m)) finite.push_back(m);
        const double lo = finite.empty() ? NAN : *std::min_element(finite.begin(), finite.end());
        const double hi = finite.empty() ? NAN : *std::max_element(finite.begin(), finite.end());
        // A whole path along which the response hardly moves is not short of range: its factors do
        // not act there (helper-44's stresses given in MPa in a Pa key: 0.02117 to 0.02123 N against
        // 30 N, and the advice was to widen the ranges). Not where steps failed or the path was cut
        // short (a factor about to turn negative): too little was seen to say so (helper-45).
        const bool flat = finite.size() == points.size() && static_cast<int>(points.size()) == n_steps + 1 &&
                          finite.size() >= 2 && hi - lo < 0.01 * std::abs(primary_.value);
        fail(fmt::format("the target {} {} cannot be reached: along the steepest-{} path ({} steps) the {} goes from {:.4g} "
                         "to {:.4g}; no pair of steps brackets it (steepest.on_no_bracket = \"{}\"). {}{}",
                         primary_.value, primary_.unit, so.ascent ? "ascent" : "descent", points.size() - 1, primary_.response,
                         lo, hi, config_.steepest.on_no_bracket,
                         flat ? "It hardly changes along the path (by less than 1 % of the target): the factors do not act on it in "
                                "these ranges. Check their units and values (a stress in MPa where the key is in Pa?) before widening them"
                              : "Widen the factor ranges or check the target",
                         first_failure("steepest")));
    }
    summary_["stages"]["steepest"]["bracket"] = {{"lower_step", bracket->lower_index}, {"upper_step", bracket->upper_index},
                                                 {"lower_response", bracket->lower_response}, {"upper_response", bracket->upper_response}};
    bracket_low_ = points[bracket->lower_index].natural;
    bracket_high_ = points[bracket->upper_index].natural;
}

void Runner::response_surface() {
    const auto t0 = Clock::now();
    // The region: per factor, the values at the two bracketing steps (the paper's Table 10 from
    // Table 9 steps 2 and 3); a factor that does not move along the path keeps its screening range.
    doe::Coding coding = config_.coding().subset(kept_);
    for (std::size_t j = 0; j < kept_.size(); ++j) {
        const double a = bracket_low_[static_cast<Eigen::Index>(j)], c = bracket_high_[static_cast<Eigen::Index>(j)];
        if (std::abs(a - c) > 1e-12 * std::max(std::abs(a), std::abs(c))) {
            coding.factors[j].low = std::min(a, c);
            coding.factors[j].high = std::max(a, c);
        }
    }
    const int k = static_cast<int>(kept_.size());
    if (box_behnken_falls_back(config_.response_surface, k))
        warn(fmt::format("response surface: Box–Behnken needs 3 to 7 factors, {} kept; using a face-centred central composite design", k));
    const doe::Design design = response_surface_design(config_.response_surface, kept_);
    // Centre points are replicates of one point: give each its own packing (replicate index).
    std::vector<Point> points = points_of(design.coded, coding);
    json runs;
    std::vector<Row> rows;
    {
        std::vector<Point> distinct;
        std::vector<int> map_to;
        std::vector<Evaluation> batch;
        std::vector<int> point_of;
        int center_count = 0;
        for (std::size_t p = 0; p < points.size(); ++p) {
            const bool is_center = points[p].coded.cwiseAbs().maxCoeff() < 1e-12;
            std::map<std::string, double> values;
            for (std::size_t j = 0; j < kept_.size(); ++j) values[kept_[j]] = points[p].natural[static_cast<Eigen::Index>(j)];
            for (int r = 0; r < config_.noise.design_replicates; ++r) {
                const int rep = surface_replicate(is_center, center_count, config_.noise.design_replicates, r);
                batch.push_back(make_evaluation("response_surface", is_center ? -1 : static_cast<int>(p), rep, values));
                point_of.push_back(static_cast<int>(p));
            }
            center_count += is_center;
        }
        const auto results = evaluate("response_surface", batch);
        runs = json::array();
        for (std::size_t i = 0; i < batch.size(); ++i) {
            const Point& pt = points[static_cast<std::size_t>(point_of[i])];
            json coded = json::object(), natural = json::object();
            for (std::size_t j = 0; j < kept_.size(); ++j) {
                coded[kept_[j]] = pt.coded[static_cast<Eigen::Index>(j)];
                natural[kept_[j]] = pt.natural[static_cast<Eigen::Index>(j)];
            }
            runs.push_back({{"point", point_of[i] + 1}, {"replicate", batch[i].replicate + 1}, {"seed", batch[i].seed},
                            {"key", batch[i].key}, {"coded", coded}, {"natural", natural}, {"ok", results[i].ok},
                            {"error", results[i].ok ? json() : json(results[i].error)},
                            {"responses", results[i].ok ? json(results[i].responses) : json()}});
            if (results[i].ok) rows.push_back({point_of[i], batch[i].replicate, results[i]});
        }
    }
    json stage;
    stage["design"] = design.kind;
    stage["factors"] = kept_;
    stage["coding"] = json::array();
    for (const auto& f : coding.factors)
        stage["coding"].push_back({{"factor", f.code}, {"low", f.low}, {"high", f.high}, {"unit", f.unit},
                                   {"scale", f.scale == doe::Scale::log ? "log" : "linear"}});
    stage["runs"] = runs;
    const Eigen::MatrixXd X = coded_rows(rows, points);
    const auto model = surrogate::Model::quadratic(kept_);
    if (X.rows() < static_cast<Eigen::Index>(model.n_terms()) + 1)
        fail(fmt::format("response surface: only {} runs succeeded, a quadratic in {} factors needs more than {}{}", X.rows(), k,
                         model.n_terms(), first_failure("response_surface")));
    json fits = json::object();
    for (const auto& name : known_responses()) {
        surrogate::Fit f = surrogate::fit(X, responses(rows, name), model);
        f.coding = coding;
        f.response_name = name;
        fits[name] = surrogate::to_json(f);
        fits_.emplace(name, std::move(f));
    }
    stage["fits"] = fits;
    const surrogate::Fit& main = fits_.at(primary_.response);
    if (main.lack_of_fit && std::isfinite(main.lack_of_fit->p) && main.lack_of_fit->p < config_.response_surface.lack_of_fit_alpha)
        warn(fmt::format("response surface: lack of fit is significant (p = {:.4f} < {}): the quadratic misses structure "
                         "in the {} — narrow the region or add runs", main.lack_of_fit->p, config_.response_surface.lack_of_fit_alpha, primary_.response));
    if (!std::isfinite(main.stats.pred_r2) || main.stats.pred_r2 < config_.response_surface.min_pred_r2)
        warn(fmt::format("response surface: predicted R² is poor ({:.3f} < {}): the fit may not predict new points", main.stats.pred_r2,
                         config_.response_surface.min_pred_r2));
    unresolved_factors(main);
    std::vector<double> center;
    for (const auto& r : rows)
        if (points[static_cast<std::size_t>(r.point)].coded.cwiseAbs().maxCoeff() < 1e-12) center.push_back(r.result.responses.at(primary_.response));
    double smallest = INFINITY;
    for (std::size_t t = 1; t <= static_cast<std::size_t>(k); ++t) smallest = std::min(smallest, 2 * std::abs(main.coefficients[static_cast<Eigen::Index>(t)]));
    stage["noise"] = noise_note("response_surface", center, smallest);
    summary_["stages"]["response_surface"] = stage;
    rsm_coding_ = coding;
    timings_["response_surface"] = seconds_since(t0);
}

void Runner::solve() {
    const auto t0 = Clock::now();
    SolveOptions o;
    o.starts = config_.solve.starts;
    o.seed = config_.seed;
    o.max_solutions = config_.solve.max_solutions;
    o.ranking = parse_ranking(config_.solve.ranking);
    SolveSummary s;
    if (config_.targets.size() == 1) {
        o.target = primary_.value;
        s = calibrate::solve(o, fits_.at(primary_.response));
    } else {
        std::vector<TargetFit> list;
        for (const auto& t : config_.targets) list.push_back({&fits_.at(t.response), t.value, t.weight});
        s = solve_targets(o, list);
    }
    json stage = to_json(s);
    stage["targets"] = json::array();
    for (const auto& t : config_.targets) stage["targets"].push_back({{"response", t.response}, {"value", t.value}, {"unit", t.unit}});
    // Identifiability: what the other responses do across the solution set.
    json others = json::object();
    for (const auto& name : known_responses()) {
        std::vector<double> v;
        for (const auto& sol : s.solutions) v.push_back(fits_.at(name).predict(sol.coded));
        others[name] = v;
    }
    stage["predicted_responses"] = others;
    summary_["stages"]["solve"] = stage;
    timings_["solve"] = seconds_since(t0);
    json ident;
    ident["targets"] = config_.targets.size();
    ident["factors"] = kept_.size();
    ident["solution_set_dimension"] = s.solution_set_dimension;
    ident["message"] = s.message;
    if (config_.targets.size() < kept_.size() && s.solutions.size() > 1) {
        std::vector<std::string> hints;
        for (const auto& name : known_responses()) {
            if (std::any_of(config_.targets.begin(), config_.targets.end(), [&](const Target& t) { return t.response == name; })) continue;
            const auto& v = others[name];
            const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
            const double spread = hi->get<double>() - lo->get<double>();
            const double mid = 0.5 * (hi->get<double>() + lo->get<double>());
            ident["spread"][name] = {{"min", lo->get<double>()}, {"max", hi->get<double>()}};
            if (mid != 0 && std::abs(spread / mid) > 0.05)
                hints.push_back(fmt::format("{} varies from {:.4g} to {:.4g} across the solutions", name, lo->get<double>(), hi->get<double>()));
        }
        ident["advice"] = hints.empty()
            ? std::string("the other curve responses barely change across the solutions; a different test would be needed to pin the parameters")
            : fmt::format("measuring another response would pin the parameters: {}; add it as a [[target]] and the solve uses all targets",
                          fmt::join(hints, "; "));
    }
    summary_["identifiability"] = ident;
    if (s.solutions.empty() || (!s.reachable && config_.targets.size() == 1)) {
        // The steepest path bracketed the target on the simulation, so a surrogate that cannot reach
        // it in the region is the surrogate's error: verify its closest point and let refinement
        // correct it on the simulation. Without refinement this stops the run.
        const bool rescue = config_.targets.size() == 1 && !s.reachable && config_.refinement.enabled &&
                            s.closest_point.size() == static_cast<Eigen::Index>(kept_.size());
        if (!rescue) fail(fmt::format("the target cannot be reached in the response-surface region: {}", s.message));
        warn(fmt::format("solve: {}; the steepest path brackets the target on the simulation, so that closest point is "
                         "verified and refined on the simulation", s.message));
        const Eigen::VectorXd natural = rsm_coding_->to_natural(s.closest_point);
        for (std::size_t j = 0; j < kept_.size(); ++j) chosen_[kept_[j]] = natural[static_cast<Eigen::Index>(j)];
        summary_["stages"]["solve"]["chosen"] = {
            {"rank", 0}, {"closest_point", true},
            {"why", "the surrogate does not reach the target in the region: its closest point, to be refined on the simulation"}};
        return;
    }
    if (!s.reachable) warn("solve: " + s.message);
    const Solution& best = s.solutions.front();
    {
        // The ranking's choice can still lie on the region's edge: no solution nearer its centre meets
        // the target, and the fit is supported least there (helper-44's pith cylinder: coded 1.00 and
        // 0.994, reported as "nearest the design centre, where the fit has the most support").
        // The solve searches the coded box [-bound, bound] whatever the design (a rotatable CCD's axial
        // runs reach past it); the nearest-the-centre ranking's choice on its edge means no solution
        // nearer the centre met the target.
        std::vector<std::string> edge;
        for (std::size_t j = 0; j < kept_.size(); ++j)
            if (std::abs(best.coded[static_cast<Eigen::Index>(j)]) >= 0.98 * o.bound)
                edge.push_back(fmt::format("{} at coded {:+.2f}", kept_[j], best.coded[static_cast<Eigen::Index>(j)]));
        if (!edge.empty())
            warn(fmt::format("solve: the chosen solution lies on the edge of the region the solve searches (coded ±{:g}: {}){}, "
                             "where the fit is supported least; the verification decides. The region spans the two steepest-path steps "
                             "that bracket the target (stages.steepest; a factor the path does not move keeps its low and high): a smaller "
                             "steepest.base_step brackets the target more closely, a surface centred nearer the solution supports it better",
                             o.bound, fmt::join(edge, ", "),
                             config_.targets.size() == 1 && o.ranking == Ranking::center ? ": no solution nearer its centre meets the target"
                                                                                         : ""));
    }
    for (std::size_t j = 0; j < kept_.size(); ++j) chosen_[kept_[j]] = (*best.natural)[static_cast<Eigen::Index>(j)];
    summary_["stages"]["solve"]["chosen"] = {
        {"rank", 1},
        {"why", config_.targets.size() > 1 ? "smallest sum of squared relative errors over the targets, then " + config_.solve.ranking
                : config_.solve.ranking == "center" ? "nearest the design centre, where the fit has the most support (smallest prediction variance)"
                                                    : "least sensitive to the parameters (smallest gradient), most robust to their error"}};
}

Runner::Verified Runner::verify_at(int iteration, const std::map<std::string, double>& values) {
    // Iteration 0 is the solve's solution; refinement iteration i uses point i, so every iteration
    // gets its own independent packings.
    std::vector<Evaluation> batch;
    for (int r = 0; r < config_.verification.replicates; ++r) batch.push_back(make_evaluation("verification", iteration, r, values));
    const auto results = evaluate(iteration == 0 ? "verification" : fmt::format("refinement {}", iteration), batch);
    json forces = json::array(), errors = json::array(), runs = json::array();
    std::vector<double> ok;
    for (std::size_t r = 0; r < results.size(); ++r) {
        runs.push_back({{"replicate", r + 1}, {"seed", batch[r].seed}, {"key", batch[r].key}, {"ok", results[r].ok},
                        {"error", results[r].ok ? json() : json(results[r].error)},
                        {"responses", results[r].ok ? json(results[r].responses) : json()}});
        if (!results[r].ok) continue;
        const double f = results[r].responses.at(primary_.response);
        ok.push_back(f);
        forces.push_back(f);
        errors.push_back(100.0 * (f - primary_.value) / primary_.value);  // signed: below the target is negative
    }
    Verified out;
    json& v = out.v;
    v["target"] = primary_.value;
    v["response"] = primary_.response;
    v["unit"] = primary_.unit;
    v["forces"] = forces;
    v["errors_percent"] = errors;
    v["runs"] = runs;
    v["iteration"] = iteration;
    json params = json::object();
    for (const auto& [name, value] : values) params[name] = value;
    v["parameters"] = params;
    if (ok.size() >= 2) {
        // The 95 % interval of the mean from an intercept-only least-squares fit: mean ± t(0.975, n-1) s/sqrt(n).
        const Eigen::MatrixXd X = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ok.size()), 1);
        surrogate::Model m;
        m.factors = {"replicate"};
        m.terms = {surrogate::Term{{0}}};
        const auto f = surrogate::fit(X, Eigen::Map<Eigen::VectorXd>(ok.data(), static_cast<Eigen::Index>(ok.size())), m);
        const double mean = f.coefficients[0];
        const auto ci = f.confidence_interval(Eigen::VectorXd::Zero(1));
        const double sd = std::sqrt(f.mse);
        const double band = config_.verification.interval_percent / 100.0 * std::abs(primary_.value);
        v["mean"] = mean;
        v["sd"] = sd;
        v["cv_percent"] = 100.0 * sd / std::abs(mean);
        v["mean_error_percent"] = 100.0 * (mean - primary_.value) / primary_.value;
        v["ci95"] = {ci.low, ci.high};
        out.mean = mean;
        out.mean_ok = std::abs(mean - primary_.value) <= config_.verification.acceptance_percent / 100.0 * std::abs(primary_.value);
        const bool ci_ok = ci.low >= primary_.value - band && ci.high <= primary_.value + band;
        out.accepted = out.mean_ok && ci_ok;
        v["accepted"] = out.accepted;
        v["acceptance"] = fmt::format("mean within ±{}% of the target ({}), 95% interval of the mean within ±{}% ({})",
                                      config_.verification.acceptance_percent, out.mean_ok ? "yes" : "no",
                                      config_.verification.interval_percent, ci_ok ? "yes" : "no");
    } else {
        v["accepted"] = false;
    }
    return out;
}

/// Newton/secant on the simulation itself. The response surface has already done its work (the
/// solution is where the surrogate meets the target); what is left is the surrogate's error at that
/// point. Along the fitted gradient's direction d (coded units of the response-surface region), the
/// first step uses the surrogate's slope |grad f|, later steps the secant of the verified means, so
/// the DEM's own response decides; each step is at most refinement.max_step and stays inside the
/// factors' ranges. Stops when a verification is accepted, when the mean is in the band but the
/// interval is not (more replicates, not other parameters, fix that), at a range limit, or after
/// max_iterations, and returns the best verified point.
Runner::Verified Runner::refine(Verified initial) {
    const auto& spec = config_.refinement;
    const surrogate::Fit& fit = fits_.at(primary_.response);
    const doe::Coding& coding = *rsm_coding_;
    const auto k = static_cast<Eigen::Index>(kept_.size());
    Eigen::VectorXd natural0(k);
    for (Eigen::Index j = 0; j < k; ++j) natural0[j] = chosen_.at(kept_[static_cast<std::size_t>(j)]);
    const Eigen::VectorXd x0 = coding.to_coded(natural0);
    const Eigen::VectorXd g = fit.model.gradient(fit.coefficients, x0);
    json r;
    r["max_iterations"] = spec.max_iterations;
    r["direction_coded"] = std::vector<double>(g.data(), g.data() + g.size());
    r["iterations"] = json::array();
    auto record = [&](const Verified& ver, double t, double slope, const std::string& slope_source, bool clamped) {
        json it{{"iteration", ver.v["iteration"]}, {"step_coded", t}, {"slope_used", number_or_null(slope)}, {"slope_source", slope_source},
                {"parameters", ver.v["parameters"]}, {"forces", ver.v["forces"]}, {"mean", number_or_null(ver.mean)},
                {"mean_error_percent", ver.v.value("mean_error_percent", json())}, {"ci95", ver.v.value("ci95", json())},
                {"cv_percent", ver.v.value("cv_percent", json())}, {"accepted", ver.accepted}, {"clamped_to_range", clamped}};
        r["iterations"].push_back(it);
    };
    record(initial, 0.0, NAN, "", false);
    Verified best = initial, current = initial;
    std::map<std::string, double> best_values = chosen_;
    const double slope0 = g.norm();
    std::string outcome;
    bool converged = false;
    if (!(slope0 > 0) || !std::isfinite(slope0)) {
        outcome = "the response surface is flat at the solution: no direction to correct along";
    } else {
        const Eigen::VectorXd d = g / slope0;
        double t = 0.0, slope = slope0;
        for (int i = 1; i <= spec.max_iterations; ++i) {
            double step = (primary_.value - current.mean) / slope;
            step = std::clamp(step, -spec.max_step, spec.max_step);
            const double t_new = t + step;
            Eigen::VectorXd natural = coding.to_natural(Eigen::VectorXd(x0 + t_new * d));
            bool clamped = false;
            std::map<std::string, double> values;
            for (Eigen::Index j = 0; j < k; ++j) {
                const FactorSpec& f = config_.factors[config_.factor_index(kept_[static_cast<std::size_t>(j)])];
                const double v = std::clamp(natural[j], f.low, f.high);
                clamped = clamped || v != natural[j];
                values[f.name] = v;
            }
            const Verified next = verify_at(i, values);
            record(next, t_new, slope, i == 1 ? "response surface gradient" : "secant of the verified means", clamped);
            if (!std::isfinite(next.mean)) {
                outcome = fmt::format("iteration {}: fewer than two successful replicates", i);
                break;
            }
            if (std::abs(next.mean - primary_.value) < std::abs(best.mean - primary_.value)) {
                best = next;
                best_values = values;
            }
            if (next.accepted) {
                best = next;
                best_values = values;
                converged = true;
                outcome = fmt::format("accepted after {} iteration{}", i, i == 1 ? "" : "s");
                break;
            }
            if (next.mean_ok) {
                outcome = fmt::format("iteration {}: the mean is within the band but the 95% interval is not; more replicates "
                                      "(verification.replicates) narrow the interval, other parameters do not", i);
                break;
            }
            if (clamped) {
                outcome = fmt::format("iteration {}: the correction reached the factor ranges; widen them", i);
                break;
            }
            // Secant of the simulation's own response; the surrogate slope when it is not usable
            // (same sign as the fitted slope and not vanishing, else noise dominates the difference).
            const double secant = (next.mean - current.mean) / (t_new - t);
            slope = std::isfinite(secant) && secant > 1e-3 * slope0 ? secant : slope0;
            t = t_new;
            current = next;
            if (i == spec.max_iterations)
                outcome = fmt::format("not within the acceptance band after {} iteration{} (refinement.max_iterations)", i, i == 1 ? "" : "s");
        }
    }
    r["converged"] = converged;
    r["best_iteration"] = best.v["iteration"];
    r["outcome"] = outcome;
    if (!converged)
        warn(fmt::format("refinement: {}; the parameters are those of iteration {} (mean error {:+.2f} %)", outcome,
                         best.v["iteration"].get<int>(), 100.0 * (best.mean - primary_.value) / primary_.value));
    summary_["refinement"] = r;
    chosen_ = best_values;
    return best;
}

void Runner::verification() {
    const auto t0 = Clock::now();
    Verified v = verify_at(0, chosen_);
    const bool can_refine = config_.refinement.enabled && config_.targets.size() == 1 && std::isfinite(v.mean);
    if (!v.accepted && !v.mean_ok && can_refine) {
        v = refine(v);
    } else if (!v.accepted && config_.refinement.enabled && config_.targets.size() > 1) {
        warn("refinement: only for a single target (several [[target]]s: adjust weights or the region instead)");
    }
    accepted_ = v.accepted;
    if (!accepted_) {
        if (v.v.contains("acceptance")) warn("verification: " + v.v["acceptance"].get<std::string>());
        else warn("verification: fewer than two successful replicates; no interval");
    }
    summary_["verification"] = v.v;
    timings_["verification"] = seconds_since(t0);
}

void Runner::write_parameters() {
    json params = json::object();
    std::string toml = fmt::format("# Calibrated parameters: {} ({})\n# Generated by `calibrate run {}`; simulate with them: "
                                   "`calibrate simulate SCENARIO --params parameters.toml` (each dotted key as a --set).\n",
                                   config_.name, primary_.response, config_.path.filename().string());
    for (const auto& f : config_.factors) {
        const bool calibrated = chosen_.count(f.name) > 0;
        const double v = calibrated ? chosen_.at(f.name) : hold_.at(f.name);
        const std::string role = !calibrated                 ? "held (screened out)"
                                 : unresolved_.count(f.name) ? "solved, not determined by the target: no significant term in the response surface"
                                                             : "calibrated";
        params[f.name] = {{"value", v}, {"unit", f.unit}, {"key", f.key}, {"role", role}};
        toml += fmt::format("{} = {}  # {}, {}, {}\n", f.key, exact_text(v), f.name, f.unit.empty() ? "-" : f.unit, role);
    }
    for (const auto& [k, v] : config_.fixed) {
        params[k] = {{"value", v}, {"key", k}, {"role", "fixed"}};
        toml += fmt::format("{} = {}  # fixed by the config\n", k, v);
    }
    summary_["parameters"] = params;
    store_.write("parameters.toml", toml);
}

PipelineSummary Runner::run() {
    summary_["config"] = std::filesystem::absolute(config_.path).lexically_normal().string();
    // the text run, so that `calibrate diagnose` tells this run's set from one of an edited config
    summary_["config_fnv1a"] = fmt::format("{:016x}", fnv1a64(config_.text));
    summary_["name"] = config_.name;
    summary_["seed"] = config_.seed;
    summary_["evaluator"] = evaluator_->engine_version();
    summary_["targets"] = json::array();
    for (const auto& t : config_.targets)
        summary_["targets"].push_back({{"response", t.response}, {"value", t.value}, {"unit", t.unit}, {"source", t.source}});
    summary_["status"] = "running";
    screening();
    steepest();
    response_surface();
    solve();
    verification();
    write_parameters();
    summary_["status"] = "ok";
    write_summary();
    PipelineSummary out;
    out.json = summary_;
    out.accepted = accepted_;
    if (options_.write_report) {
        try {
            write_report(store_.dir());
        } catch (const std::exception& e) {
            out.json["report_error"] = e.what();
        }
    }
    return out;
}

}  // namespace

void RunOptions::validate() const {
    if (out.empty()) throw InputError("--out: a run directory is required");
    if (jobs < 0) throw InputError(fmt::format("--jobs must be >= 0 (got {})", jobs));
    if (executor != "local" && executor != "slurm")
        throw InputError(fmt::format("--executor: '{}' is not one of: local, slurm", executor));
    if (executor == "slurm") slurm.validate();
}

namespace {

/// A scenario key the scenario does not have (a misspelt factor key) fails every DEM evaluation
/// alike, and only after the whole screening has run, its cause inside summary.json. So each key
/// is put to the scenario once, as an evaluation would give it (the [fixed] keys, then each
/// factor at its low and high values and its hold, the seed key), before the run directory is
/// made. A refusal names the config's line of what it refuses: the factor's key where the scenario
/// does not know it, else the value that fails (the low first).
std::vector<std::string> check_scenario_keys(const Config& c) {
#ifdef DEMCAL_PIPELINE_HAS_DEM
    if (c.evaluator.kind != "dem") return {};
    std::vector<std::string> fixed;
    for (const auto& [k, v] : c.fixed) fixed.push_back(k + "=" + v);
    const auto refusal = [&](const std::string& override) -> std::optional<std::string> {
        std::vector<std::string> overrides = fixed;
        if (!override.empty()) overrides.push_back(override);
        try {
            (void)dem::load_scenario(c.scenario, overrides, "set by the config");
        } catch (const std::exception& e) {
            return e.what();
        }
        return std::nullopt;
    };
    const std::string file = c.path.string();
    if (const auto e = refusal("")) {
        // refused as written too (a missing STL file): no [fixed] entry's fault
        try {
            (void)dem::load_scenario(c.scenario, {}, "set by the config");
        } catch (const std::exception& as_written) {
            throw InputError(fmt::format("{}: {}", file, as_written.what()));
        }
        // Name the [fixed] entry the scenario refuses, at its line: the first that is refused alone.
        for (const auto& [key, value] : c.fixed) {
            try {
                (void)dem::load_scenario(c.scenario, {key + "=" + value}, "set by the config");
            } catch (const std::exception& alone) {
                const auto at = c.fixed_where.find(key);
                throw InputError(fmt::format("{}: key 'fixed.{}': {}", at != c.fixed_where.end() ? at->second : file, key,
                                             alone.what()));
            }
        }
        throw InputError(fmt::format("{}: [fixed]: {}", file, *e));
    }
    for (std::size_t i = 0; i < c.factors.size(); ++i) {
        const FactorSpec& f = c.factors[i];
        const auto at = [&](const std::string& w) { return w.empty() ? (f.where.empty() ? file : f.where) : w; };
        // the high end and the value a dropped factor is held at reach the scenario too, the hold
        // only after the screening has run
        const auto low = refusal(f.key + "=" + exact_text(f.low)), high = refusal(f.key + "=" + exact_text(f.high));
        // the key itself is at fault where the scenario does not know it (whatever the value); a
        // known key refused at both ends is its low value's fault first (helper-45: low = -2,
        // high = -1 named the key's line)
        const auto key_fault = [](const std::string& e) {
            return e.find("unknown key") != std::string::npos || e.find("unknown table") != std::string::npos ||
                   e.find("in that array") != std::string::npos || e.find("is not a table") != std::string::npos;
        };
        if (low && key_fault(*low))
            throw InputError(fmt::format("{}: key 'factor[{}].key': factor '{}': {}", at(f.where), i + 1, f.name, *low));
        if (low)
            throw InputError(fmt::format("{}: key 'factor[{}].low': factor '{}' at {}: {}", at(f.low_where), i + 1, f.name,
                                         exact_text(f.low), *low));
        if (high)
            throw InputError(fmt::format("{}: key 'factor[{}].high': factor '{}' at {}: {}", at(f.high_where), i + 1, f.name,
                                         exact_text(f.high), *high));
        if (f.hold)
            if (const auto e = refusal(f.key + "=" + exact_text(*f.hold)))
                throw InputError(fmt::format("{}: key 'factor[{}].hold': factor '{}' held at {}: {}", at(f.hold_where), i + 1,
                                             f.name, exact_text(*f.hold), *e));
    }
    if (!c.noise.seed_key.empty())
        if (const auto e = refusal(c.noise.seed_key + "=1"))
            throw InputError(fmt::format("{}: key 'noise.seed_key': {}", file, *e));
    // The scenario's own warnings (particles that start inside a wall), built at the design centre:
    // every evaluation would carry them, and the report should say so once
    std::vector<std::string> centre = fixed, warnings;
    for (const auto& f : c.factors)
        centre.push_back(f.key + "=" + exact_text(factor_centre(f)));
    try {
        (void)dem::build_simulation(dem::load_scenario(c.scenario, centre, "set by the config"), nullptr, &warnings);
    } catch (const std::exception&) {
        // a centre the scenario cannot build (an integer key between its ends, spheres that do not
        // fit) is the evaluations' to report, each with its reason, as before this check
    }
    return warnings;
#else
    (void)c;
    return {};
#endif
}

}  // namespace

PipelineSummary run_pipeline(const Config& config, const RunOptions& options) {
    options.validate();
    const std::vector<std::string> scenario_warnings = check_scenario_keys(config);
    Runner runner(config, options);
    runner.warn(scenario_warnings);
    return runner.run();
}

namespace {

/// Evaluations already planned, by what makes an evaluation's key: the factors' values and the
/// packing seed (the same two give the same run, evaluated once: Runner::evaluate).
class PlannedRuns {
public:
    /// Adds a run named `label`; true where it is new.
    bool add(const std::vector<double>& natural, std::uint64_t seed, const std::string& label = {}) {
        return seen_.emplace(key(natural, seed), label).second;
    }
    /// The label of the run these values and seed repeat (empty: none).
    std::string repeated(const std::vector<double>& natural, std::uint64_t seed) const {
        const auto it = seen_.find(key(natural, seed));
        return it == seen_.end() ? std::string() : it->second;
    }

private:
    static std::string key(const std::vector<double>& natural, std::uint64_t seed) {
        std::string k = std::to_string(seed);
        for (double v : natural) {
            k += '|';
            k += exact_text(v);
        }
        return k;
    }
    std::map<std::string, std::string> seen_;
};

std::string runs_text(std::size_t least, std::size_t most) {
    return least == most ? fmt::format("{}", least) : fmt::format("{}–{}", least, most);
}

}  // namespace

std::size_t RunPlan::least() const {
    std::size_t n = 0;
    for (const auto& s : stages) n += s.least;
    return n;
}

std::size_t RunPlan::most() const {
    std::size_t n = 0;
    for (const auto& s : stages) n += s.most;
    return n;
}

std::string RunPlan::report() const {
    std::string s = fmt::format("plan for '{}' ({}): nothing run, nothing written\n", name, config);
    for (const auto& st : stages) {
        s += fmt::format("  {:<17} {} evaluations: {}\n", st.stage, runs_text(st.least, st.most), st.design);
        if (!st.note.empty()) s += fmt::format("  {:<17} {}\n", "", st.note);
    }
    s += fmt::format("  {:<17} {} evaluations{}\n", "total", runs_text(least(), most()),
                     least() == most() ? "" : " (how many depends on the outcomes: the factors kept, the path's bracket, the verification)");
    s += "  (for a run that goes to the end: a path cut short where a factor would turn negative, or a run stopped by an outcome, takes fewer)\n";
    for (const auto& w : warnings) s += "warning: " + w + "\n";
    return s;
}

RunPlan plan_run(const Config& c) {
    RunPlan plan;
    plan.name = c.name;
    plan.config = c.path.string();
    plan.warnings = check_scenario_keys(c);
    const int dr = c.noise.design_replicates;
    const doe::Coding coding = c.coding();
    std::vector<std::string> names;
    for (const auto& f : c.factors) names.push_back(f.name);
    const int N = static_cast<int>(names.size());
    PlannedRuns planned;

    // screening: the Plackett–Burman rows, each design replicate, then the centre runs
    {
        const doe::Design pb = doe::plackett_burman(c.screening.runs, N, names);
        StagePlan st{"screening", "", 0, 0, ""};
        std::vector<std::string> repeats;
        for (Eigen::Index p = 0; p < pb.coded.rows(); ++p) {
            const Eigen::VectorXd natural = coding.to_natural(Eigen::VectorXd(pb.coded.row(p).transpose()));
            const std::vector<double> v(natural.data(), natural.data() + natural.size());
            for (int r = 0; r < dr; ++r) {
                const std::uint64_t seed = packing_seed(c, "screening", static_cast<int>(p), r);
                if (const std::string earlier = planned.repeated(v, seed); !earlier.empty()) {
                    if (r == 0) repeats.push_back(fmt::format("row {} repeats {}", p + 1, earlier));
                    continue;
                }
                planned.add(v, seed, fmt::format("row {}", p + 1));
                ++st.least;
            }
        }
        const Eigen::VectorXd centre = coding.to_natural(Eigen::VectorXd(Eigen::VectorXd::Zero(N)));
        int centre_new = 0;
        for (int r = 0; r < c.screening.center_replicates; ++r)
            centre_new += planned.add(std::vector<double>(centre.data(), centre.data() + centre.size()),
                                      packing_seed(c, "screening", static_cast<int>(pb.coded.rows()), r));
        st.least += static_cast<std::size_t>(centre_new);
        st.most = st.least;
        st.design = fmt::format("{}-run Plackett–Burman in {} factors{}{}", pb.coded.rows(), N, dr > 1 ? fmt::format(", each row {} times", dr) : "",
                                c.screening.center_replicates > 0 ? fmt::format(", {} centre runs", c.screening.center_replicates) : "");
        if (!repeats.empty())
            st.note = fmt::format("{} (the same values and packing: evaluated once, but counted as runs in the screening's fit)", fmt::join(repeats, ", "));
        if (centre_new < c.screening.center_replicates)
            st.note += fmt::format("{}the centre runs share one packing (no noise.seed_key): {} evaluated", st.note.empty() ? "" : "; ", centre_new);
        plan.stages.push_back(st);
    }

    // the factors the screening keeps: screening.keep, else the significant ones, at least what the
    // response-surface design needs
    const int needed = static_cast<int>(factors_the_surface_needs(c.response_surface));
    const int k_least = c.screening.keep > 0 ? c.screening.keep : std::min(needed, N);
    const int k_most = c.screening.keep > 0 ? c.screening.keep : N;
    const std::string kept_text = k_least == k_most ? fmt::format("{} factors kept{}", k_least, c.screening.keep > 0 ? " (screening.keep)" : "")
                                                    : fmt::format("{} to {} factors kept (the significant ones, at least {})", k_least, k_most, needed);

    // steepest path: its start and steps, extended once where no pair of steps brackets the target.
    // The start is the centre of the kept factors with the dropped ones at their holds: the
    // screening's centre, whose runs it reuses where their packings are its own, if every dropped
    // factor is held exactly at its centre. A factor held elsewhere moves the start only if it is
    // dropped, which the screening decides.
    {
        StagePlan st{"steepest", "", 0, 0, ""};
        const Eigen::VectorXd centre = coding.to_natural(Eigen::VectorXd(Eigen::VectorXd::Zero(N)));
        int held_off_centre = 0;
        for (int j = 0; j < N; ++j) held_off_centre += exact_text(hold_value(c.factors[static_cast<std::size_t>(j)])) != exact_text(centre[j]);
        // the start's distinct evaluations: at the centre (counting those the screening ran), or elsewhere
        PlannedRuns at_centre = planned, elsewhere;
        int start_at_centre = 0, start_elsewhere = 0;
        for (int r = 0; r < dr; ++r) {
            const std::uint64_t seed = packing_seed(c, "steepest", 0, r);
            start_at_centre += at_centre.add(std::vector<double>(centre.data(), centre.data() + centre.size()), seed);
            start_elsewhere += elsewhere.add({}, seed);
        }
        // each step's distinct evaluations: its replicates' packings (one where the packing is fixed)
        PlannedRuns step_runs;
        int per_step = 0;
        for (int r = 0; r < dr; ++r) per_step += step_runs.add({}, packing_seed(c, "steepest", 1, r));
        const bool extends = c.steepest.on_no_bracket == "extend" && c.steepest.max_steps > c.steepest.steps;
        const int start_least = held_off_centre <= k_most ? start_at_centre : start_elsewhere;
        const int start_most = held_off_centre == 0 ? start_at_centre : start_elsewhere;
        st.least = static_cast<std::size_t>(start_least + c.steepest.steps * per_step);
        st.most = static_cast<std::size_t>(start_most + (extends ? c.steepest.max_steps : c.steepest.steps) * per_step);
        st.design = fmt::format("the start and {} steps{}{} in the {}", c.steepest.steps, extends ? fmt::format(", up to {} where none brackets the target", c.steepest.max_steps) : "",
                                dr > 1 ? fmt::format(", each {} times", dr) : "", kept_text);
        if (start_most < start_elsewhere || start_least < start_elsewhere)
            st.note = held_off_centre == 0 ? "the start is the screening's centre, whose runs it reuses"
                                           : fmt::format("the start is the screening's centre, whose runs it reuses, where the {} factor{} held off "
                                                         "centre {} kept", held_off_centre, held_off_centre == 1 ? "" : "s", held_off_centre == 1 ? "is" : "are");
        plan.stages.push_back(st);
    }

    // response surface: its design in the kept factors, centre points each on a packing of its own
    {
        StagePlan st{"response_surface", "", 0, 0, ""};
        std::vector<std::string> by_k;
        for (int k = k_least; k <= k_most; ++k) {
            const std::vector<std::string> kept(names.begin(), names.begin() + k);
            doe::Design d;
            try {
                d = response_surface_design(c.response_surface, kept);
            } catch (const std::exception& e) {
                by_k.push_back(fmt::format("{} kept: {}", k, e.what()));
                continue;
            }
            PlannedRuns rs;
            std::size_t n = 0;
            int centre_count = 0;
            for (Eigen::Index p = 0; p < d.coded.rows(); ++p) {
                const bool is_centre = d.coded.row(p).cwiseAbs().maxCoeff() < 1e-12;
                std::vector<double> coded_row(static_cast<std::size_t>(k));
                for (int j = 0; j < k; ++j) coded_row[static_cast<std::size_t>(j)] = d.coded(p, j);
                for (int r = 0; r < dr; ++r)
                    n += rs.add(coded_row, packing_seed(c, "response_surface", is_centre ? -1 : static_cast<int>(p),
                                                        surface_replicate(is_centre, centre_count, dr, r)));
                centre_count += is_centre;
            }
            // one packing for every run (a DEM without noise.seed_key): the two bracketing steps are
            // corners of a central composite's cube (the region is theirs), the same evaluations
            const bool one_packing = packing_seed(c, "response_surface", 0, 0) == packing_seed(c, "steepest", 1, 0);
            const std::size_t reused = one_packing && d.kind.find("central_composite") != std::string::npos ? 2 : 0;
            st.least = st.least == 0 ? n - reused : std::min(st.least, n - reused);
            st.most = std::max(st.most, n);
            by_k.push_back(fmt::format("{} kept: {} ({})", k, runs_text(n - reused, n), d.kind));
        }
        const bool falls_back = k_least == k_most && box_behnken_falls_back(c.response_surface, k_least);
        st.design = fmt::format("{} with {} centre points{} in the {}",
                                c.response_surface.design == "box_behnken" && !falls_back ? "Box–Behnken"
                                : falls_back ? "face-centred central composite (Box–Behnken needs 3 to 7 factors)"
                                             : "central composite",
                                c.response_surface.center, dr > 1 ? fmt::format(", each point {} times", dr) : "", kept_text);
        if (k_least != k_most || st.least == 0 || st.least != st.most) st.note = fmt::format("{}", fmt::join(by_k, "; "));
        plan.stages.push_back(st);
    }

    // verification at the solution, then up to max_iterations refinements, each verified alike
    {
        StagePlan st{"verification", "", 0, 0, ""};
        PlannedRuns v;
        int n = 0;
        for (int r = 0; r < c.verification.replicates; ++r) n += v.add({}, packing_seed(c, "verification", 0, r));
        const bool refines = c.refinement.enabled && c.targets.size() == 1;
        st.least = static_cast<std::size_t>(n);
        st.most = static_cast<std::size_t>(n * (1 + (refines ? c.refinement.max_iterations : 0)));
        st.design = fmt::format("{} replicates at the solution{}", c.verification.replicates,
                                refines ? fmt::format(", and as many for each of up to {} refinements where it misses the band", c.refinement.max_iterations) : "");
        if (n < c.verification.replicates) st.note = "the replicates share one packing (no noise.seed_key): one evaluation each";
        plan.stages.push_back(st);
    }
    return plan;
}

std::string PipelineSummary::report() const {
    const nlohmann::json& j = this->json;
    std::string s = fmt::format("calibration '{}': {}\n", j.value("name", ""), j.value("status", ""));
    // The primary target's unit, as its config labels it or as its response's name ends (peak_force_N).
    std::string unit;
    if (j.contains("targets") && !j["targets"].empty()) {
        unit = j["targets"][0].value("unit", "");
        if (unit.empty()) unit = unit_of_name(j["targets"][0].value("response", ""));
    }
    const std::string u = unit.empty() ? "" : " " + unit;
    if (j.contains("stages")) {
        const auto& st = j["stages"];
        if (st.contains("screening")) {
            s += fmt::format("screening ({} runs): kept {} ({})\n", st["screening"]["runs"].size(),
                             fmt::join(st["screening"]["kept"].get<std::vector<std::string>>(), ", "),
                             st["screening"]["rule"].get<std::string>());
            for (const auto& d : st["screening"]["dropped"])
                s += fmt::format("  dropped {} (held at {} {})\n", d["factor"].get<std::string>(), d["held_at"].get<double>(), d["unit"].get<std::string>());
        }
        if (st.contains("steepest") && st["steepest"].contains("bracket"))
            s += fmt::format("steepest {}: steps {} and {} bracket the target ({:.4g} .. {:.4g}{})\n", st["steepest"]["direction"].get<std::string>(),
                             st["steepest"]["bracket"]["lower_step"].get<int>(), st["steepest"]["bracket"]["upper_step"].get<int>(),
                             st["steepest"]["bracket"]["lower_response"].get<double>(), st["steepest"]["bracket"]["upper_response"].get<double>(), u);
        if (st.contains("response_surface")) {
            const auto& f = st["response_surface"]["fits"][j["targets"][0]["response"].get<std::string>()]["fit"];
            s += fmt::format("response surface ({}): R² {:.4f}, adj. R² {:.4f}, pred. R² {}\n", st["response_surface"]["design"].get<std::string>(),
                             f["r2"].get<double>(), f["adj_r2"].get<double>(), f["pred_r2"].is_null() ? "n/a" : fmt::format("{:.4f}", f["pred_r2"].get<double>()));
        }
        if (st.contains("solve")) s += "solve: " + st["solve"]["message"].get<std::string>() + "\n";
    }
    if (j.contains("identifiability") && j["identifiability"].contains("advice"))
        s += "identifiability: " + j["identifiability"]["advice"].get<std::string>() + "\n";
    if (j.contains("parameters"))
        for (const auto& [name, p] : j["parameters"].items())
            if (p["value"].is_number()) s += fmt::format("  {} = {:.6g} {} ({})\n", name, p["value"].get<double>(), p["unit"].get<std::string>(), p["role"].get<std::string>());
    if (j.contains("verification") && j["verification"].contains("mean"))
        s += fmt::format("verification: {} runs, mean {:.4g}{} (error {:+.2f} %), CV {:.2f} %, 95% CI [{:.4g}, {:.4g}]{}: {}\n",
                         j["verification"]["forces"].size(), j["verification"]["mean"].get<double>(), u,
                         j["verification"]["mean_error_percent"].get<double>(), j["verification"]["cv_percent"].get<double>(),
                         j["verification"]["ci95"][0].get<double>(), j["verification"]["ci95"][1].get<double>(), u,
                         j["verification"]["accepted"].get<bool>() ? "accepted" : "NOT accepted");
    if (j.contains("refinement")) {
        const auto& r = j["refinement"];
        for (const auto& it : r["iterations"])
            s += fmt::format("  refinement {}: step {:+.4f} (coded), mean {} (error {}){}\n", it["iteration"].get<int>(),
                             it["step_coded"].get<double>(), it["mean"].is_number() ? fmt::format("{:.4g}{}", it["mean"].get<double>(), u) : "n/a",
                             it["mean_error_percent"].is_number() ? fmt::format("{:+.2f} %", it["mean_error_percent"].get<double>()) : "n/a",
                             it["accepted"].get<bool>() ? ", accepted" : "");
        s += fmt::format("refinement: {} (best: iteration {})\n", r["outcome"].get<std::string>(), r["best_iteration"].get<int>());
    }
    for (const auto& w : j.value("warnings", nlohmann::json::array())) s += "warning: " + w.get<std::string>() + "\n";
    if (j.contains("evaluations"))
        s += fmt::format("evaluations: {} total, {} computed, {} reused, {} failed\n", j["evaluations"]["total"].get<int>(),
                         j["evaluations"]["computed"].get<int>(), j["evaluations"]["reused"].get<int>(), j["evaluations"]["failed"].get<int>());
    return s;
}

}  // namespace calibrate
