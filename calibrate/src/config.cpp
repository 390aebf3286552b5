// Reading the calibration config with toml++: every value is read through a Reader that knows the
// table's dotted name and records which keys it consumed, so unknown keys can be reported with the
// line they are on.
#include "calibrate/config.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace calibrate {
namespace {

using doe::InputError;

class Reader {
public:
    Reader(const toml::table& table, std::string prefix, std::string file)
        : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {}

    [[noreturn]] void fail_at(const toml::node* node, const std::string& key, const std::string& what) const {
        const auto line = node ? node->source().begin.line : table_.source().begin.line;
        throw InputError(fmt::format("{}:{}: key '{}': {}", file_, line, qualified(key), what));
    }
    [[noreturn]] void fail(const std::string& key, const std::string& what) const { fail_at(table_.get(key), key, what); }

    const toml::node* node(const std::string& key) {
        used_.insert(key);
        return table_.get(key);
    }
    bool has(const std::string& key) const { return table_.contains(key); }

    double number(const std::string& key, std::optional<double> fallback = std::nullopt) {
        const toml::node* n = node(key);
        if (!n) {
            if (fallback) return *fallback;
            fail_at(nullptr, key, "missing (a number is required)");
        }
        double v = 0;
        if (auto i = n->as_integer()) v = static_cast<double>(i->get());
        else if (auto f = n->as_floating_point()) v = f->get();
        else fail_at(n, key, "must be a number");
        if (!std::isfinite(v)) fail_at(n, key, "must be finite");
        return v;
    }
    double positive(const std::string& key, std::optional<double> fallback = std::nullopt, bool allow_zero = false) {
        const double v = number(key, fallback);
        if (v < 0 || (!allow_zero && v == 0)) fail(key, allow_zero ? "must be >= 0" : "must be > 0");
        return v;
    }
    long integer(const std::string& key, std::optional<long> fallback = std::nullopt, long min = 0) {
        const toml::node* n = node(key);
        if (!n) {
            if (fallback) return *fallback;
            fail_at(nullptr, key, "missing (an integer is required)");
        }
        auto i = n->as_integer();
        if (!i) fail_at(n, key, "must be an integer");
        if (i->get() < min) fail_at(n, key, fmt::format("must be >= {}", min));
        return static_cast<long>(i->get());
    }
    std::string string(const std::string& key, std::optional<std::string> fallback = std::nullopt) {
        const toml::node* n = node(key);
        if (!n) {
            if (fallback) return *fallback;
            fail_at(nullptr, key, "missing (a string is required)");
        }
        auto s = n->as_string();
        if (!s) fail_at(n, key, "must be a string");
        return s->get();
    }
    std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed) {
        const std::string v = string(key, fallback);
        if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
            fail(key, fmt::format("'{}' is not one of: {}", v, fmt::join(allowed, ", ")));
        return v;
    }
    bool boolean(const std::string& key, bool fallback) {
        const toml::node* n = node(key);
        if (!n) return fallback;
        auto b = n->as_boolean();
        if (!b) fail_at(n, key, "must be true or false");
        return b->get();
    }
    const toml::table* table(const std::string& key) {
        const toml::node* n = node(key);
        if (!n) return nullptr;
        if (!n->is_table()) fail_at(n, key, "must be a table");
        return n->as_table();
    }
    const toml::array* array_of_tables(const std::string& key) {
        const toml::node* n = node(key);
        if (!n) return nullptr;
        if (!n->is_array_of_tables()) fail_at(n, key, fmt::format("must be an array of tables ([[{}]])", key));
        return n->as_array();
    }
    std::string qualified(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
    const std::string& file() const { return file_; }

    /// Unknown keys are mistakes (a misspelt key would otherwise silently keep its default).
    void reject_unknown() const {
        for (const auto& [k, v] : table_) {
            const std::string key(k.str());
            if (!used_.count(key)) fail_at(&v, key, "unknown key");
        }
    }

private:
    const toml::table& table_;
    std::string prefix_, file_;
    std::set<std::string> used_;
};

Reader sub(Reader& parent, const toml::table& t, const std::string& key) {
    return Reader(t, parent.qualified(key), parent.file());
}

/// A value as TOML text. A float is written in its shortest form that reads back to the same
/// double (0.05, where toml++ writes 0.050000000000000003), kept a float (16.0, not 16), so
/// parameters.toml and the report show what the user wrote.
std::string toml_text(const toml::node& n) {
    if (const auto* f = n.as_floating_point()) {
        std::string s = fmt::format("{}", f->get());
        if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // n: nan and inf
        return s;
    }
    if (const auto* a = n.as_array()) {
        std::vector<std::string> items;
        for (const auto& item : *a) items.push_back(toml_text(item));
        return fmt::format("[ {} ]", fmt::join(items, ", "));
    }
    std::ostringstream s;
    n.visit([&](auto&& v) { s << v; });
    return s.str();
}

/// [fixed] bonds.radius_mm = 0.5 is a nested table in TOML; the scenario wants "bonds.radius_mm=0.5".
/// Each key's line is kept, so that a key the scenario refuses is named where it stands.
void flatten(const toml::table& t, const std::string& prefix, const std::string& file, Config& c) {
    for (const auto& [k, v] : t) {
        const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const toml::table* inner = v.as_table()) {
            flatten(*inner, key, file, c);
        } else {
            // "a.b" = 1 (one quoted key) and a.b = 2 (a dotted one) are two TOML keys but one override:
            // the later would win silently
            const std::string where = fmt::format("{}:{}", file, v.source().begin.line);
            if (const auto seen = c.fixed_where.find(key); seen != c.fixed_where.end())
                throw InputError(fmt::format("{}: key 'fixed.{}': given twice ({} and {}): keep one", where, key, seen->second, where));
            c.fixed[key] = toml_text(v);
            c.fixed_where[key] = where;
        }
    }
}

/// The top-level tables a config may have. A misspelt one ([[targett]]) is named first, before
/// the checks for required tables would report the table it was meant to be as missing.
void reject_unknown_tables(const toml::table& root, const std::string& file) {
    static const std::vector<std::string> known{"calibration", "evaluator", "target",   "factor",     "fixed",
                                                "screening",   "steepest",  "response_surface", "solve",
                                                "verification", "refinement", "noise",  "faults",     "diagnose",
                                                "execution"};
    if (!root.contains("calibration") && (root.contains("simulation") || root.contains("particles")))
        throw InputError(fmt::format("{}: this is a DEM scenario (it has [{}]), not a calibration config: a config names its "
                                     "scenario in [calibration] scenario = \"{}\" (calibrate simulate runs a scenario)",
                                     file, root.contains("simulation") ? "simulation" : "particles",
                                     std::filesystem::path(file).filename().string()));
    for (const auto& [k, v] : root) {
        const std::string key(k.str());
        if (std::find(known.begin(), known.end(), key) != known.end()) continue;
        const std::string what = v.is_table()              ? fmt::format("table [{}]", key)
                                 : v.is_array_of_tables() ? fmt::format("table [[{}]]", key)
                                                          : fmt::format("key '{}'", key);
        throw InputError(fmt::format("{}:{}: unknown {} (known: {})", file, v.source().begin.line, what, fmt::join(known, ", ")));
    }
}

/// The unit a name's last component ends in, by the project's convention (`radius_mm`,
/// `normal_stiffness_N_m3`, `velocity_mm_min`, `peak_force_N`), with the spellings a config may
/// give it (the first is the one messages use); nullptr where the name states no unit. Longer
/// suffixes come first, so that `_N_m3` is not read as `_m3`, nor `_mm_min` as `_min`.
const std::vector<std::string>* suffix_unit(const std::string& name) {
    static const std::vector<std::pair<std::string, std::vector<std::string>>> units{
        {"_N_per_mm", {"N/mm", "N per mm", "N mm^-1"}},
        {"_N_m3", {"N/m3", "N/m^3", "N m^-3"}},
        {"_kg_m3", {"kg/m3", "kg/m^3", "kg m^-3"}},
        {"_g_mm", {"g/mm", "g mm^-1"}},
        {"_m_s2", {"m/s2", "m/s^2", "m s^-2"}},
        {"_mm_min", {"mm/min", "mm min^-1"}},
        {"_per_s", {"1/s", "/s", "s^-1"}},
        {"_Pa", {"Pa"}},
        {"_mm", {"mm"}},
        {"_deg", {"deg"}},
        {"_s", {"s"}},
        {"_N", {"N"}},
        {"_J", {"J"}},
    };
    const std::string last = name.substr(name.rfind('.') + 1);
    for (const auto& [suffix, spellings] : units)
        if (last.size() > suffix.size() && last.ends_with(suffix)) return &spellings;
    return nullptr;
}

/// A unit that contradicts the name it labels is a value in another unit (kN for peak_force_N,
/// m for bonds.radius_mm): nothing converts it, so it is refused rather than taken as the name's.
void check_unit(Reader& r, const std::string& unit, const std::string& name, const std::string& advice) {
    const auto* spellings = suffix_unit(name);
    if (unit.empty() || !spellings || std::find(spellings->begin(), spellings->end(), unit) != spellings->end()) return;
    r.fail("unit", fmt::format("'{}' is not the unit of {} ({}); {} in {}", unit, name, spellings->front(), advice,
                               spellings->front()));
}

/// The responses whose every value is > 0 (all of known_responses() at present).
const std::vector<std::string>& positive_responses() {
    static const std::vector<std::string> names{"peak_force_N", "initial_slope_N_per_mm", "energy_to_peak_J",
                                                "displacement_at_peak_mm"};
    return names;
}

Target read_target(Reader r) {
    Target t;
    t.response = r.choice("response", "", known_responses());
    t.value = r.number("value");
    // Every known response is positive by definition (a peak force, a slope to it, the energy and
    // displacement up to it): a value <= 0 could never be met, and was found only after screening
    // and steepest ascent had run.
    if (std::find(positive_responses().begin(), positive_responses().end(), t.response) != positive_responses().end() &&
        !(t.value > 0))
        r.fail("value", fmt::format("must be > 0: {} is positive by definition (got {})", t.response, t.value));
    if (t.value == 0) r.fail("value", "must be non-zero (errors are relative to it)");
    t.unit = r.string("unit", "");
    check_unit(r, t.unit, t.response, "give the value");
    t.source = r.string("source", "");
    t.weight = r.positive("weight", 1.0);
    r.reject_unknown();
    return t;
}

FactorSpec read_factor(Reader r) {
    FactorSpec f;
    f.name = r.string("name");
    if (f.name.empty()) r.fail("name", "must not be empty");
    f.key = r.string("key");
    f.where = fmt::format("{}:{}", r.file(), r.node("key")->source().begin.line);
    f.unit = r.string("unit", "");
    check_unit(r, f.unit, f.key, "give low and high");
    f.low = r.number("low");
    f.high = r.number("high");
    const auto line_of = [&](const char* k) {
        const toml::node* n = r.node(k);
        return n ? fmt::format("{}:{}", r.file(), n->source().begin.line) : std::string();
    };
    f.low_where = line_of("low");
    f.high_where = line_of("high");
    if (!(f.low < f.high)) r.fail("low", fmt::format("must be below high ({:g})", f.high));
    f.scale = r.choice("scale", "linear", {"linear", "log"}) == "log" ? doe::Scale::log : doe::Scale::linear;
    if (f.scale == doe::Scale::log && f.low <= 0) r.fail("low", "must be > 0 for scale = \"log\"");
    if (r.has("hold")) {
        f.hold = r.number("hold");
        f.hold_where = line_of("hold");
    }
    r.reject_unknown();
    return f;
}

void read_command(Reader& r, CommandSpec& c, const std::filesystem::path& dir) {
    c.command = r.string("command");
    if (c.command.empty()) r.fail("command", "must not be empty");
    if (const toml::node* n = r.node("templates")) {
        const toml::array* a = n->as_array();
        if (!a) r.fail("templates", "must be an array of file names");
        for (const auto& item : *a) {
            const auto* s = item.as_string();
            if (!s) r.fail("templates", "must be an array of file names");
            std::filesystem::path p(s->get());
            if (p.is_relative()) p = dir / p;
            if (!std::filesystem::is_regular_file(p)) r.fail("templates", fmt::format("template file '{}' does not exist", p.string()));
            c.templates.push_back(std::filesystem::absolute(p).lexically_normal());
        }
    }
    c.timeout_s = r.positive("timeout_s", 0.0, true);
    const std::string work = r.string("work_dir", "");
    if (!work.empty()) {
        std::filesystem::path p(work);
        if (p.is_relative()) p = dir / p;
        c.work_dir = std::filesystem::absolute(p).lexically_normal();
    }
    c.version = r.string("version", "");
    if (const toml::table* t = r.table("curve")) {
        Reader cr = sub(r, *t, "curve");
        c.curve_file = cr.string("file");
        c.curve_displacement = cr.string("displacement", c.curve_displacement);
        c.curve_force = cr.string("force", c.curve_force);
        c.curve_displacement_scale = cr.positive("displacement_scale", 1.0);
        c.curve_force_scale = cr.positive("force_scale", 1.0);
        cr.reject_unknown();
    }
    if (const toml::table* t = r.table("responses")) {
        Reader rr = sub(r, *t, "responses");
        for (const auto& [k, v] : *t) {
            const std::string name(k.str());
            const toml::table* one = rr.table(name);
            if (std::find(known_responses().begin(), known_responses().end(), name) == known_responses().end())
                rr.fail(name, fmt::format("'{}' is not one of: {}", name, fmt::join(known_responses(), ", ")));
            Reader x = sub(rr, *one, name);
            CommandResponse cr;
            cr.file = x.string("file", "");
            cr.column = x.string("column", "");
            cr.reduce = x.choice("reduce", "last", {"last", "max", "min"});
            cr.pattern = x.string("pattern", "");
            cr.scale = x.number("scale", 1.0);
            if (cr.column.empty() == cr.pattern.empty()) x.fail("column", "give either column (a CSV column) or pattern (a regex)");
            if (!cr.column.empty() && cr.file.empty()) x.fail("file", "a CSV column needs the file it is in");
            x.reject_unknown();
            c.responses[name] = cr;
        }
    }
    // The pipeline fits every curve response: a curve gives all four, else each must be named.
    if (c.curve_file.empty())
        for (const auto& name : known_responses())
            if (!c.responses.count(name))
                r.fail("responses", fmt::format("'{}' has no source: give [evaluator.curve] (a force–displacement CSV) or "
                                                "[evaluator.responses.{}]", name, name));
}

void read_evaluator(Reader r, EvaluatorSpec& e, const std::filesystem::path& dir) {
    e.kind = r.choice("kind", "dem", {"dem", "model", "command"});
    if (e.kind == "command") read_command(r, e.command, dir);
    e.threads = static_cast<int>(r.integer("threads", 1, 1));
    e.base = r.positive("base", e.base);
    if (const toml::table* t = r.table("exponents")) {
        Reader x = sub(r, *t, "exponents");
        for (const auto& [k, v] : *t) e.exponents[std::string(k.str())] = x.number(std::string(k.str()));
    }
    e.curvature = r.positive("curvature", 0.0, true);
    e.noise_cv = r.positive("noise_cv", 0.0, true);
    e.delay_ms = r.positive("delay_ms", 0.0, true);
    e.fail_above_N = r.positive("fail_above_N", 0.0, true);
    r.reject_unknown();
}

void read_stages(Reader& top, Config& c) {
    if (const toml::table* t = top.table("screening")) {
        Reader r = sub(top, *t, "screening");
        auto& s = c.screening;
        s.runs = static_cast<int>(r.integer("runs", 12));
        if (s.runs != 12 && s.runs != 20 && s.runs != 24) r.fail("runs", "Plackett–Burman designs have 12, 20 or 24 runs");
        if (s.runs <= static_cast<int>(c.factors.size()))
            r.fail("runs", fmt::format("must exceed the number of factors ({})", c.factors.size()));
        s.alpha = r.positive("alpha", 0.05);
        if (s.alpha >= 1) r.fail("alpha", "must be in (0, 1)");
        s.keep = static_cast<int>(r.integer("keep", 0));
        if (s.keep > static_cast<int>(c.factors.size())) r.fail("keep", "exceeds the number of factors");
        s.center_replicates = static_cast<int>(r.integer("center_replicates", 0));
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("steepest")) {
        Reader r = sub(top, *t, "steepest");
        auto& s = c.steepest;
        s.base_step = r.positive("base_step", s.base_step);
        s.base_factor = r.string("base_factor", "");
        if (!s.base_factor.empty()) {
            try {
                (void)c.factor_index(s.base_factor);
            } catch (const InputError&) {
                r.fail("base_factor", fmt::format("'{}' is not a factor", s.base_factor));
            }
        }
        s.steps = static_cast<int>(r.integer("steps", s.steps, 1));
        s.on_no_bracket = r.choice("on_no_bracket", "extend", {"extend", "stop"});
        s.max_steps = static_cast<int>(r.integer("max_steps", std::max(8, s.steps), s.steps));
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("response_surface")) {
        Reader r = sub(top, *t, "response_surface");
        auto& s = c.response_surface;
        s.design = r.choice("design", "box_behnken", {"box_behnken", "central_composite"});
        s.center = static_cast<int>(r.integer("center", 3, 1));
        s.alpha = r.choice("alpha", "rotatable", {"rotatable", "face", "orthogonal"});
        s.lack_of_fit_alpha = r.positive("lack_of_fit_alpha", 0.05);
        s.min_pred_r2 = r.number("min_pred_r2", 0.5);
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("solve")) {
        Reader r = sub(top, *t, "solve");
        c.solve.starts = static_cast<int>(r.integer("starts", 32, 1));
        c.solve.ranking = r.choice("ranking", "center", {"center", "sensitivity"});
        c.solve.max_solutions = static_cast<int>(r.integer("max_solutions", 8, 1));
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("verification")) {
        Reader r = sub(top, *t, "verification");
        c.verification.replicates = static_cast<int>(r.integer("replicates", 5, 1));
        // percent of the target: 100 or more accepts anything from 0 to twice the target
        auto percent = [&r](const std::string& key, double fallback) {
            const double v = r.number(key, fallback);
            if (!(v > 0 && v < 100)) r.fail(key, fmt::format("must be in (0, 100) percent of the target (got {})", v));
            return v;
        };
        c.verification.acceptance_percent = percent("acceptance_percent", 2.0);
        c.verification.interval_percent = percent("interval_percent", 5.0);
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("refinement")) {
        Reader r = sub(top, *t, "refinement");
        c.refinement.enabled = r.boolean("enabled", true);
        c.refinement.max_iterations = static_cast<int>(r.integer("max_iterations", 3, 1));
        c.refinement.max_step = r.positive("max_step", 1.0);
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("noise")) {
        Reader r = sub(top, *t, "noise");
        c.noise.seed_key = r.string("seed_key", "");
        // the seed is written over the key in every evaluation: a factor there would not vary, a
        // [fixed] value there would not hold
        for (const auto& f : c.factors)
            if (f.key == c.noise.seed_key)
                r.fail("seed_key", fmt::format("'{}' is the key of factor '{}' ({}): the seed key is the packing's seed", c.noise.seed_key, f.name, f.where));
        if (const auto at = c.fixed_where.find(c.noise.seed_key); at != c.fixed_where.end())
            r.fail("seed_key", fmt::format("'{}' is also a [fixed] key ({}), which the seed would replace in every evaluation: remove one of them",
                                           c.noise.seed_key, at->second));
        c.noise.common_random_numbers = r.boolean("common_random_numbers", true);
        c.noise.design_replicates = static_cast<int>(r.integer("design_replicates", 1, 1));
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("faults")) {
        Reader r = sub(top, *t, "faults");
        c.faults.retries = static_cast<int>(r.integer("retries", 1));
        c.faults.on_failure = r.choice("on_failure", "exclude", {"exclude", "stop"});
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("diagnose")) {
        Reader r = sub(top, *t, "diagnose");
        if (const toml::node* n = r.node("candidates")) {
            const toml::array* a = n->as_array();
            if (!a || a->empty()) r.fail_at(n, "candidates", "must be a list of candidate names, e.g. [\"machine_compliance\", \"seating_offset\"]");
            for (const auto& e : *a) {
                const auto* name = e.as_string();
                if (!name || name->get().empty()) r.fail_at(n, "candidates", "must be a list of candidate names (strings)");
                if (std::find(c.diagnose.candidates.begin(), c.diagnose.candidates.end(), name->get()) != c.diagnose.candidates.end())
                    r.fail_at(n, "candidates", fmt::format("'{}' is listed twice", name->get()));
                c.diagnose.candidates.push_back(name->get());
                c.diagnose.candidates_where.push_back(fmt::format("{}:{}", r.file(), e.source().begin.line));
            }
        }
        if (r.has("specimens")) c.diagnose.specimens = static_cast<int>(r.integer("specimens", std::nullopt, 0));
        c.diagnose.specimen_null_rule = r.boolean("specimen_null_rule", false);
        if (const toml::table* ranges = r.table("ranges")) {
            for (const auto& [cand, node] : *ranges) {
                const std::string name(cand.str());
                const toml::table* params = node.as_table();
                if (!params) r.fail_at(&node, "ranges." + name, "must be a table of PARAMETER = [low, high]");
                for (const auto& [param, value] : *params) {
                    const std::string key = fmt::format("ranges.{}.{}", name, param.str());
                    const toml::array* a = value.as_array();
                    auto number = [&](std::size_t i) -> std::optional<double> {
                        if (const auto* f = a->get(i)->as_floating_point()) return f->get();
                        if (const auto* n = a->get(i)->as_integer()) return static_cast<double>(n->get());
                        return std::nullopt;
                    };
                    std::optional<double> low, high;
                    if (a && a->size() == 2) low = number(0), high = number(1);
                    if (!low || !high) r.fail_at(&value, key, "must be [low, high], two numbers");
                    if (!std::isfinite(*low) || !std::isfinite(*high) || !(*low < *high))
                        r.fail_at(&value, key, fmt::format("[{}, {}] is not a range (low < high, both finite)", *low, *high));
                    c.diagnose.ranges.push_back({name, std::string(param.str()), *low, *high,
                                                 fmt::format("{}:{}", r.file(), value.source().begin.line)});
                }
            }
        }
        r.reject_unknown();
    }
    if (const toml::table* t = top.table("execution")) {
        Reader r = sub(top, *t, "execution");
        c.jobs = static_cast<int>(r.integer("jobs", 0));
        r.reject_unknown();
    }
}

}  // namespace

std::string unit_of_name(const std::string& name) {
    const auto* spellings = suffix_unit(name);
    return spellings ? spellings->front() : "";
}

const std::vector<std::string>& known_responses() {
    static const std::vector<std::string> names{"peak_force_N", "initial_slope_N_per_mm", "energy_to_peak_J",
                                                "displacement_at_peak_mm"};
    return names;
}

doe::Coding Config::coding() const {
    doe::Coding c;
    for (const auto& f : factors) c.factors.push_back({f.name, f.key, f.unit, f.low, f.high, f.scale});
    return c;
}

std::size_t Config::factor_index(const std::string& name) const {
    for (std::size_t i = 0; i < factors.size(); ++i)
        if (factors[i].name == name) return i;
    throw InputError(fmt::format("no factor named '{}'", name));
}

Config parse_config(const std::string& toml_text_in, const std::filesystem::path& source) {
    const std::string file = source.string();
    toml::table root;
    try {
        root = toml::parse(toml_text_in, file);
    } catch (const toml::parse_error& e) {
        throw InputError(fmt::format("{}:{}: {}", file, e.source().begin.line, e.description()));
    }
    reject_unknown_tables(root, file);
    Config c;
    c.path = source;
    c.text = toml_text_in;
    Reader top(root, "", file);
    const toml::table* cal = top.table("calibration");
    if (!cal) top.fail("calibration", "missing table [calibration] (name, scenario, seed)");
    {
        Reader r = sub(top, *cal, "calibration");
        c.name = r.string("name", source.stem().string());
        c.seed = static_cast<std::uint64_t>(r.integer("seed", 1));
        c.evaluator.kind = "dem";
        if (const toml::table* e = top.table("evaluator")) read_evaluator(sub(top, *e, "evaluator"), c.evaluator, source.parent_path());
        const bool needs_scenario = c.evaluator.kind == "dem";
        const std::string scenario = r.string("scenario", needs_scenario ? std::nullopt : std::optional<std::string>(""));
        if (!scenario.empty()) {
            std::filesystem::path p(scenario);
            if (p.is_relative()) p = source.parent_path() / p;
            if (!std::filesystem::is_regular_file(p))
                r.fail("scenario", fmt::format("scenario file '{}' does not exist", p.string()));
            c.scenario = std::filesystem::absolute(p).lexically_normal();
        }
        r.reject_unknown();
    }
    const toml::array* targets = top.array_of_tables("target");
    if (!targets || targets->empty()) top.fail("target", "missing: at least one [[target]] (response, value)");
    for (std::size_t i = 0; i < targets->size(); ++i) {
        Reader r(*(*targets)[i].as_table(), fmt::format("target[{}]", i + 1), file);
        Target t = read_target(r);
        for (std::size_t j = 0; j < c.targets.size(); ++j)
            if (c.targets[j].response == t.response)
                r.fail("response", fmt::format("'{}' is already targeted by target[{}]: one value per response", t.response, j + 1));
        c.targets.push_back(std::move(t));
    }
    const toml::array* factors = top.array_of_tables("factor");
    if (!factors || factors->size() < 2) top.fail("factor", "at least two [[factor]] tables are required");
    for (std::size_t i = 0; i < factors->size(); ++i) {
        Reader r(*(*factors)[i].as_table(), fmt::format("factor[{}]", i + 1), file);
        FactorSpec f = read_factor(r);
        for (const auto& g : c.factors)
            if (g.name == f.name || g.key == f.key) r.fail("name", fmt::format("factor '{}' / key '{}' given twice", f.name, f.key));
        c.factors.push_back(std::move(f));
    }
    for (const auto& [name, _] : c.evaluator.exponents) {
        if (std::none_of(c.factors.begin(), c.factors.end(), [&](const FactorSpec& f) { return f.name == name; }))
            throw InputError(fmt::format("{}: key 'evaluator.exponents.{}': not a factor", file, name));
    }
    if (const toml::table* fixed = top.table("fixed")) flatten(*fixed, "", file, c);
    // a factor's value is written over its key in every evaluation: a [fixed] value there never holds
    for (const auto& f : c.factors)
        if (const auto at = c.fixed_where.find(f.key); at != c.fixed_where.end())
            throw InputError(fmt::format("{}: key 'fixed.{}': is the key of factor '{}' ({}), which the design varies: remove one of them",
                                         at->second, f.key, f.name, f.where));
    read_stages(top, c);
    if (c.response_surface.design == "box_behnken" && c.screening.keep == 1)
        top.fail("screening", "keep = 1 leaves no response surface (Box–Behnken needs 3 to 7 factors)");
    top.reject_unknown();
    return c;
}

Config load_config(const std::filesystem::path& path) {
    // a directory opens as an empty file, which would be reported as a config without [calibration]
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw InputError(fmt::format("{}: is a directory, not a config file", path.string()));
    std::ifstream in(path);
    if (!in) throw InputError(fmt::format("{}: cannot read the config file ({})", path.string(), std::strerror(errno)));
    std::stringstream s;
    s << in.rdbuf();
    return parse_config(s.str(), path);
}

}  // namespace calibrate
