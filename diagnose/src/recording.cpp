// Recording import: see diagnose/recording.hpp.
#include "diagnose/recording.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>

namespace diagnose {
namespace {

// Whitespace off both ends: for whole lines, whose first and last quote belong to different cells.
std::string strip(std::string s) {
    auto sp = [](unsigned char c) { return std::isspace(c) != 0; };
    while (!s.empty() && sp(s.back())) s.pop_back();
    std::size_t i = 0;
    while (i < s.size() && sp(s[i])) ++i;
    return s.substr(i);
}

// A cell: whitespace off, then the quotes around it.
std::string trim(std::string s) {
    s = strip(std::move(s));
    if (s.size() >= 2 && ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\'')))
        s = trim(s.substr(1, s.size() - 2));
    return s;
}

std::string lower(std::string s) {
    // ASCII lower case; German umlauts (UTF-8) folded to their two-letter forms.
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const unsigned char c = s[i];
        if (c == 0xC3 && i + 1 < s.size()) {
            const unsigned char d = s[i + 1];
            const char* rep = nullptr;
            if (d == 0xBC || d == 0x9C) rep = "ue";
            else if (d == 0xB6 || d == 0x96) rep = "oe";
            else if (d == 0xA4 || d == 0x84) rep = "ae";
            else if (d == 0x9F) rep = "ss";
            if (rep) {
                out += rep;
                ++i;
                continue;
            }
        }
        out += static_cast<char>(std::tolower(c));
    }
    return out;
}

std::vector<std::string> split(const std::string& line, char delim) {
    std::vector<std::string> out;
    std::string cur;
    bool quoted = false;
    for (char c : line) {
        if (c == '"') {
            quoted = !quoted;
            cur += c;
        } else if (c == delim && !quoted) {
            out.push_back(trim(cur));
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(trim(cur));
    return out;
}

enum class Role { none, time, displacement, force };
const char* role_name(Role r) {
    switch (r) {
        case Role::time: return "time";
        case Role::displacement: return "displacement";
        case Role::force: return "force";
        default: return "none";
    }
}

/// The role a header name plays, and whether it is one of the names exactly (an exact name wins
/// over one that only contains a role's word: Standardweg over Traversenweg absolut).
Role role_of(const std::string& name, bool* exact = nullptr) {
    const std::string n = lower(name);
    if (exact) *exact = true;
    static const std::vector<std::string> time_exact = {"t", "time", "zeit", "pruefzeit", "testzeit", "test time", "elapsed time", "total time", "time_s"};
    static const std::vector<std::string> disp_exact = {"extension", "displacement", "traversenweg", "weg", "standardweg", "position", "crosshead",
                                                        "deformation", "stroke", "verformung", "deflection", "travel", "displacement_mm", "dehnweg",
                                                        "elongation", "distance", "verlaengerung"};
    static const std::vector<std::string> force_exact = {"f", "load", "force", "standardkraft", "kraft", "pruefkraft", "force_n", "last"};
    auto in = [&](const std::vector<std::string>& v) { return std::find(v.begin(), v.end(), n) != v.end(); };
    if (in(time_exact)) return Role::time;
    if (in(disp_exact)) return Role::displacement;
    if (in(force_exact)) return Role::force;
    // longer headers: "Test time", "Crosshead extension", "Standard force"; not a quantity of
    // another kind that names one of them ("Crosshead speed", "Load cell temperature",
    // "Kraft-Weg-Energie", "Lifetime counter")
    if (exact) *exact = false;
    auto has = [&](const char* w) { return n.find(w) != std::string::npos; };
    for (const char* other : {"speed", "geschwindigkeit", "rate", "temperat", "energ", "counter", "zaehler", "lifetime", "stiffness", "steifigkeit",
                              "max", "min.", "at break", "bei bruch", "stress", "spannung", "strain", "dehnung "})
        if (has(other)) return Role::none;
    if (has("kraft") || has("force") || has("load")) return Role::force;
    if (has("extension") || has("displacement") || has("traverse") || has("weg") || has("crosshead") || has("stroke") || has("elongation"))
        return Role::displacement;
    if (has("zeit") || has("time")) return Role::time;
    return Role::none;
}

std::optional<double> unit_factor(Role r, const std::string& unit_raw);

/// "hh:mm:ss", "hh:mm:ss.sss", "h:mm:ss,ss": the unit of a time column written as a clock.
bool is_clock_unit(const std::string& lowered) {
    return lowered.rfind("hh:mm:ss", 0) == 0 || lowered.rfind("h:mm:ss", 0) == 0;
}

/// A clock time "14:31:05.25" or "0:00:01,5" in seconds (hours unbounded); nullopt otherwise.
std::optional<double> clock_seconds(const std::string& cell) {
    static const std::regex clock(R"(^([0-9]+):([0-5][0-9]):([0-5][0-9](?:[.,][0-9]+)?)$)");
    std::smatch m;
    if (cell.size() > 40 || !std::regex_match(cell, m, clock)) return std::nullopt;
    std::string sec = m[3];
    std::replace(sec.begin(), sec.end(), ',', '.');
    return std::stod(m[1]) * 3600.0 + std::stod(m[2]) * 60.0 + std::stod(sec);
}

/// Splits "Load (N)" / "Standardkraft [kN]" / "Load/N" into name and unit.
std::pair<std::string, std::string> name_and_unit(const std::string& field) {
    if (field.size() > 200) return {trim(field), ""};  // no header cell: and std::regex recurses per character
    static const std::regex br(R"(^(.*?)\s*[\(\[]\s*([^\)\]]*?)\s*[\)\]]\s*$)");
    std::smatch m;
    if (std::regex_match(field, m, br)) return {trim(m[1]), trim(m[2])};
    static const std::regex in(R"(^(.*?)\s+in\s+(\S+)$)");
    if (std::regex_match(field, m, in)) return {trim(m[1]), trim(m[2])};
    // "Load/N", "Time/s" (the quantity over its unit, as DIN 1313 writes it) and "Force, N"; only
    // before a unit, so that "Dehnung/Weg" or "Standard, Load" stay whole names
    static const std::regex over(R"(^(.*?[^\s/])\s*[/,]\s*([^\s/,]+)$)");
    if (std::regex_match(field, m, over)) {
        const std::string u = m[2];
        if (u == "%" || unit_factor(Role::time, u) || unit_factor(Role::displacement, u) || unit_factor(Role::force, u)) return {trim(m[1]), trim(u)};
    }
    return {trim(field), ""};
}

std::string clean_unit(std::string u) {
    u = trim(u);
    if (!u.empty() && (u.front() == '(' || u.front() == '[')) u = u.substr(1);
    if (!u.empty() && (u.back() == ')' || u.back() == ']')) u.pop_back();
    u = trim(u);
    // µ (UTF-8 C2 B5 or CE BC) -> u
    for (const std::string mu : {"\xC2\xB5", "\xCE\xBC"}) {
        const auto p = u.find(mu);
        if (p != std::string::npos) u.replace(p, mu.size(), 1, 'u');  // (a count and a char: "u" made GCC 12 warn falsely, -Wrestrict)
    }
    std::string out;
    for (char c : u)
        if (!std::isspace(static_cast<unsigned char>(c))) out += c;
    return out;
}

/// Factor to the internal unit (s, mm, N); nullopt when unknown for the role.
std::optional<double> unit_factor(Role r, const std::string& unit_raw) {
    const std::string u = clean_unit(unit_raw);
    const std::string l = lower(u);
    if (r == Role::time) {
        if (l == "s" || l == "sec" || l == "secs" || l == "second" || l == "seconds") return 1.0;
        if (l == "ms") return 1e-3;
        if (l == "min") return 60.0;
        if (l == "h") return 3600.0;
        if (is_clock_unit(l)) return 1.0;  // the cells are clock times, read to seconds
    } else if (r == Role::displacement) {
        if (l == "mm") return 1.0;
        if (l == "m") return 1000.0;
        if (l == "cm") return 10.0;
        if (l == "um") return 1e-3;
        if (l == "in") return 25.4;
    } else if (r == Role::force) {
        // case matters between mN and MN; accept the usual spellings
        if (u == "N" || l == "newton") return 1.0;
        if (u == "kN" || u == "KN" || l == "kilonewton") return 1000.0;
        if (u == "mN") return 1e-3;
        if (l == "lbf" || l == "lb") return 4.4482216152605;  // a load cell's "lb" is pound-force
        if (l == "kgf" || l == "kp") return 9.80665;              // kilogram-force, Kilopond
        if (u == "daN") return 10.0;
    }
    return std::nullopt;
}

/// "240 mm/min", "4 mm/s", "0,004 m/s" -> mm/min.
/// "240 mm/min", "4 mm/s", "0,004 m/s", "240,mm/min" (cells), "1,000 mm/min" -> mm/min, the
/// number read with the file's decimal mark (the other where it is no number with that one).
/// nullopt where there is no number with a speed unit; `bare` says whether the text is a number
/// and nothing else (a speed without its unit, which is not taken).
std::optional<double> parse_speed(const std::string& text, char decimal, bool* bare = nullptr) {
    static const std::regex re(R"(([-+]?[0-9]+(?:[.,'][0-9]+)*(?:[eE][-+]?[0-9]+)?)[\s,;]*\(?\s*(mm/min|mm/s|mm/sec|m/s|m/min|mm min-1|mm s-1|in/min|in/s)?)");
    std::smatch m;
    if (bare) *bare = false;
    if (!std::regex_search(text, m, re)) return std::nullopt;
    const std::string unit = m[2];
    if (unit.empty()) {
        if (bare) *bare = trim(text) == trim(m[1]);
        return std::nullopt;
    }
    auto v = parse_number(m[1], decimal);
    if (!v) v = parse_number(m[1], decimal == ',' ? '.' : ',');
    if (!v) return std::nullopt;
    double mm_min = *v;
    if (unit == "mm/s" || unit == "mm/sec" || unit == "mm s-1") mm_min *= 60.0;
    else if (unit == "m/s") mm_min *= 60000.0;
    else if (unit == "m/min") mm_min *= 1000.0;
    else if (unit == "in/min") mm_min *= 25.4;
    else if (unit == "in/s") mm_min *= 25.4 * 60.0;
    return std::abs(mm_min);
}

bool valid_utf8(const std::string& s) {
    for (std::size_t i = 0; i < s.size();) {
        const unsigned char c = s[i];
        const int n = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
        if (n < 0 || i + n >= s.size()) return false;
        for (int k = 1; k <= n; ++k)
            if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
        i += n + 1;
    }
    return true;
}

void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
        out += static_cast<char>(cp);
    } else if (cp < 0x800) {
        out += static_cast<char>(0xC0 | (cp >> 6));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out += static_cast<char>(0xE0 | (cp >> 12));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
        out += static_cast<char>(0xF0 | (cp >> 18));
        out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    }
}

/// The file's text as UTF-8, whatever the machine or Excel saved it as: UTF-8 with or without its
/// byte-order mark, UTF-16 with one (Excel's "Unicode text"), or, where the bytes are not valid
/// UTF-8, Latin-1 (Windows exports of Prüfzeit and µm). `note` says which conversion was made.
std::string utf8_text(const std::string& raw, const std::string& source, std::string& note) {
    auto byte = [&](std::size_t i) { return static_cast<unsigned char>(raw[i]); };
    if (raw.size() >= 3 && byte(0) == 0xEF && byte(1) == 0xBB && byte(2) == 0xBF) return raw.substr(3);
    if (raw.size() >= 2 && ((byte(0) == 0xFF && byte(1) == 0xFE) || (byte(0) == 0xFE && byte(1) == 0xFF))) {
        const bool little = byte(0) == 0xFF;
        std::string out;
        for (std::size_t i = 2; i + 1 < raw.size(); i += 2) {
            unsigned u = little ? byte(i) | (byte(i + 1) << 8) : (byte(i) << 8) | byte(i + 1);
            if (u >= 0xD800 && u < 0xDC00 && i + 3 < raw.size()) {  // a surrogate pair
                const unsigned lo = little ? byte(i + 2) | (byte(i + 3) << 8) : (byte(i + 2) << 8) | byte(i + 3);
                u = 0x10000 + ((u - 0xD800) << 10) + (lo - 0xDC00);
                i += 2;
            }
            append_utf8(out, u);
        }
        note = fmt::format("read as UTF-16 ({})", little ? "little-endian" : "big-endian");
        return out;
    }
    if (raw.size() >= 8 && raw.find('\0') != std::string::npos) {
        // UTF-16 without its byte-order mark: ASCII text with a NUL beside each character
        std::size_t even = 0, odd = 0;
        for (std::size_t i = 0; i + 1 < raw.size(); i += 2) {
            even += raw[i] == '\0';
            odd += raw[i + 1] == '\0';
        }
        const std::size_t pairs = raw.size() / 2;
        if (odd * 10 >= pairs * 9 || even * 10 >= pairs * 9) {
            std::string bom = odd >= even ? std::string("\xFF\xFE") : std::string("\xFE\xFF");
            std::string out = utf8_text(bom + raw, source, note);
            note += " without its byte-order mark";
            return out;
        }
        throw RecordingError(fmt::format("{}: NUL bytes in a file that is not UTF-16 text: is it a spreadsheet (.xlsx) or another binary "
                                         "file? Export it as CSV", source));
    }
    if (valid_utf8(raw)) return raw;
    // Each valid UTF-8 sequence as it is, each other byte as Latin-1 (the first 256 code points):
    // a Latin-1 file comes out whole, and so does a UTF-8 file with a stray byte or one cut
    // inside its last character.
    std::string out;
    std::size_t latin1 = 0;
    for (std::size_t i = 0; i < raw.size();) {
        const unsigned char c = byte(i);
        const int n = (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : 0;
        if (c >= 0x80 && n > 0 && valid_utf8(raw.substr(i, n + 1))) {
            out.append(raw, i, n + 1);
            i += n + 1;
            continue;
        }
        append_utf8(out, c);
        latin1 += c >= 0x80;
        ++i;
    }
    note = fmt::format("{} byte(s) that are not UTF-8 read as Latin-1", latin1);
    return out;
}

/// The resolution a time cell is printed to, in its own unit: "0.052" 0.001, "5.2e-02" 0.001,
/// "12" 1, "14:31:05.25" 0.01 (a clock's seconds, with either mark).
double printed_resolution(const std::string& cell, char decimal) {
    std::string s = trim(cell);
    int exponent = 0;
    if (const auto e = s.find_first_of("eE"); e != std::string::npos) {
        exponent = std::atoi(s.c_str() + e + 1);
        s.resize(e);
    }
    const auto colon = s.rfind(':');
    if (colon != std::string::npos) s = s.substr(colon + 1);
    const auto mark = colon != std::string::npos ? s.find_first_of(".,") : s.rfind(decimal);
    int decimals = 0;
    if (mark != std::string::npos)
        for (std::size_t k = mark + 1; k < s.size(); ++k) decimals += std::isdigit(static_cast<unsigned char>(s[k])) != 0;
    return std::pow(10.0, exponent - decimals);
}

/// Whether sorted time steps are irregular (a logger writing on events or triggers, not a clock):
/// their spread, from the 10th percentile to the larger of the 90th and the mean step, over 0.3 of
/// the median step and over 1.5 times the time's printed resolution (no finer than the shortest
/// step). Why those bounds: read_recording, "Irregular steps".
bool irregular_steps(const std::vector<double>& sorted_steps, double mean_step, double time_resolution) {
    const std::vector<double>& s = sorted_steps;
    const double spread = std::max(s[(s.size() * 9) / 10], mean_step) - s[s.size() / 10];
    return spread > 0.3 * s[s.size() / 2] && spread > 1.5 * std::min(time_resolution, s.front());
}

bool looks_numeric(const std::string& f) {
    return parse_number(f, '.').has_value() || parse_number(f, ',').has_value();
}

}  // namespace

std::optional<double> parse_number(std::string s, char decimal) {
    s = trim(s);
    if (s.empty()) return std::nullopt;
    const char other = decimal == ',' ? '.' : ',';
    std::string t;
    t.reserve(s.size());
    // Thousands separators: the other mark, a space or an apostrophe, each followed by exactly
    // three digits and preceded by a digit; the first group is 1-3 digits and does not start with
    // 0 (so "0,050" read with '.' as the decimal is no number, not 50).
    auto dig = [&](std::size_t k) { return k < s.size() && std::isdigit(static_cast<unsigned char>(s[k])) != 0; };
    bool grouped = false;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if (c == other || c == ' ' || c == '\'') {
            const bool digits3 = i > 0 && dig(i - 1) && dig(i + 1) && dig(i + 2) && dig(i + 3) && !dig(i + 4);
            if (!digits3) return std::nullopt;
            if (!grouped) {
                std::size_t k = i;
                while (k > 0 && dig(k - 1)) --k;
                if (i - k > 3 || s[k] == '0' || (k > 0 && s[k - 1] != '-' && s[k - 1] != '+')) return std::nullopt;
                grouped = true;
            }
            continue;
        }
        t += (c == decimal) ? '.' : c;
    }
    const std::string l = lower(t);
    if (l == "nan" || l == "inf" || l == "-inf" || l == "+inf") return std::nullopt;
    for (char c : t)
        if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')) return std::nullopt;
    try {
        std::size_t used = 0;
        const double v = std::stod(t, &used);
        if (used != t.size() || !std::isfinite(v)) return std::nullopt;
        return v;
    } catch (...) {
        return std::nullopt;
    }
}

void RecordingOptions::add_mapping(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos)
        throw RecordingError(fmt::format("--map '{}': expected ROLE=COLUMN[:UNIT] with ROLE time, displacement or force", text));
    const std::string role = lower(trim(text.substr(0, eq)));
    std::string rest = text.substr(eq + 1);
    ColumnSpec c;
    // a clock unit has colons of its own: "time=Zeit:hh:mm:ss" is the column Zeit in hh:mm:ss
    const std::string lowered = lower(rest);
    std::size_t colon = rest.rfind(':');
    for (const char* clock : {":hh:mm:ss", ":h:mm:ss"})
        if (const auto at = lowered.find(clock); at != std::string::npos) colon = at;
    if (colon != std::string::npos) {
        c.name = trim(rest.substr(0, colon));
        c.unit = trim(rest.substr(colon + 1));
    } else {
        c.name = trim(rest);
    }
    if (c.name.empty()) throw RecordingError(fmt::format("--map '{}': empty column name", text));
    if (role == "time") time = c;
    else if (role == "displacement" || role == "extension") displacement = c;
    else if (role == "force" || role == "load") force = c;
    else throw RecordingError(fmt::format("--map '{}': unknown role '{}' (time, displacement or force)", text, role));
}

void RecordingOptions::add_negation(const std::string& roles) {
    std::stringstream list(roles);
    std::string item;
    bool any = false;
    while (std::getline(list, item, ',')) {
        const std::string role = lower(trim(item));
        if (role == "force" || role == "load") negate_force = true;
        else if (role == "displacement" || role == "extension") negate_displacement = true;
        else throw RecordingError(fmt::format("--negate '{}': unknown role '{}' (force or displacement)", roles, trim(item)));
        any = true;
    }
    if (!any) throw RecordingError(fmt::format("--negate '{}': expected force, displacement or force,displacement", roles));
}

void RecordingOptions::validate() const {
    if (delimiter != 0 && delimiter != ',' && delimiter != ';' && delimiter != '\t')
        throw RecordingError(fmt::format("recording options: delimiter must be ',', ';' or tab (got '{}')", delimiter));
    if (decimal != 0 && decimal != '.' && decimal != ',')
        throw RecordingError(fmt::format("recording options: decimal must be '.' or ',' (got '{}')", decimal));
    if (speed_mm_min && !(*speed_mm_min > 0))
        throw RecordingError(fmt::format("recording options: speed must be > 0 mm/min (got {})", *speed_mm_min));
    const std::pair<const char*, const std::optional<ColumnSpec>*> cols[] = {{"time", &time}, {"displacement", &displacement}, {"force", &force}};
    for (const auto& [role, c] : cols) {
        if (!*c || (*c)->unit.empty()) continue;
        const Role r = std::string(role) == "time" ? Role::time : std::string(role) == "force" ? Role::force : Role::displacement;
        if (!unit_factor(r, (*c)->unit))
            throw RecordingError(fmt::format("--map {}={}:{}: unknown {} unit '{}'", role, (*c)->name, (*c)->unit, role, (*c)->unit));
    }
}

double Recording::speed() const {
    if (speed_mm_min) return *speed_mm_min;
    if (speed_from_data_mm_min > 0) return speed_from_data_mm_min;
    throw RecordingError(fmt::format("{}: no test speed: the file has no time column and declares no speed (add '# speed: 240 mm/min' "
                                     "to its preamble or pass --speed)", source));
}

std::string Recording::report() const {
    std::string s = fmt::format("{}: {} samples{}", source, size(), synthetic ? " (synthetic)" : "");
    for (const auto& [role, c] : columns) s += fmt::format("; {} = {}", role, c);
    if (speed_mm_min) s += fmt::format("; speed {:.4g} mm/min ({})", *speed_mm_min, speed_given ? "--speed" : "declared");
    else if (speed_from_data_mm_min > 0) s += fmt::format("; speed {:.4g} mm/min (from the data)", speed_from_data_mm_min);
    if (sampling_hz > 0) s += fmt::format("; sampling {:.4g} Hz", sampling_hz);
    for (const auto& n : notes) s += "; " + n;
    return s;
}

Recording read_recording(const std::filesystem::path& path, const RecordingOptions& options) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw RecordingError(fmt::format("{}: cannot open the recording", path.string()));
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_recording(ss.str(), path.string(), options);
}

Recording parse_recording(const std::string& text_in, const std::string& source, const RecordingOptions& options) {
    options.validate();
    std::string encoding_note;
    std::string text = utf8_text(text_in, source, encoding_note);
    std::vector<std::string> lines;
    {
        // lines end in LF, CR LF or a lone CR (old Mac exports); each kept without its end
        // and without the whitespace around it
        std::string cur;
        if (!text.empty() && text.back() != '\n' && text.back() != '\r') text += '\n';  // the last line ended like the others
        for (std::size_t i = 0; i < text.size(); ++i) {
            const char c = text[i];
            if (c == '\n' || c == '\r') {
                if (c == '\r') {  // CR LF, and CR CR LF (a CR LF file saved again as CR LF) as one end
                    std::size_t k = i + 1;
                    while (k < text.size() && text[k] == '\r') ++k;
                    if (k < text.size() && text[k] == '\n') i = k;
                }
                std::string line = strip(cur);
                // a whole row in one pair of quotes ("0.1,0.02,5.3"): its cells
                if (line.size() >= 2 && line.front() == '"' && line.find('"', 1) == line.size() - 1 && line.find_first_of(",;\t") != std::string::npos)
                    line = line.substr(1, line.size() - 2);
                lines.push_back(line);
                cur.clear();
            } else {
                cur += c;
            }
        }
    }
    Recording rec;
    rec.source = source;
    if (!encoding_note.empty()) rec.notes.push_back(encoding_note);
    auto where = [&](std::size_t line) { return fmt::format("{}:{}", source, line + 1); };

    auto pick_delim = [&](const std::string& l) {
        if (options.delimiter) return options.delimiter;
        if (l.find('\t') != std::string::npos) return '\t';
        if (l.find(';') != std::string::npos) return ';';
        return ',';
    };
    auto mapped_role = [&](const std::string& name) -> Role {
        const std::string n = lower(name);
        if (options.time && lower(options.time->name) == n) return Role::time;
        if (options.displacement && lower(options.displacement->name) == n) return Role::displacement;
        if (options.force && lower(options.force->name) == n) return Role::force;
        const bool explicit_map = options.time || options.displacement || options.force;
        // With a mapping, unmapped roles are still found by name unless the mapping names them.
        const Role r = role_of(name);
        if (explicit_map) {
            if (r == Role::time && options.time) return Role::none;
            if (r == Role::displacement && options.displacement) return Role::none;
            if (r == Role::force && options.force) return Role::none;
        }
        return r;
    };

    // A header cell's name and unit; a mapping that names the whole cell takes it whole.
    auto split_field = [&](const std::string& field) -> std::pair<std::string, std::string> {
        const std::string whole = lower(trim(field));
        for (const auto* m : {&options.time, &options.displacement, &options.force})
            if (*m && lower((*m)->name) == whole) return {trim(field), ""};
        return name_and_unit(field);
    };

    // 1. Find the header: the first line (not a comment) with a force column and a time or
    //    displacement column. Lines before it are the preamble.
    //    Where several lines qualify (a results table "Maximum Load (N),Time at Break (s)" above
    //    the curve), the one with the most rows of numbers under it (past a units row) is the
    //    curve's.
    //    Two headers with a recording's worth of rows each (two tests in one file, a multi-specimen
    //    export) are refused: which one is meant is not guessed.
    constexpr std::size_t kRecordingRows = 10;
    std::size_t header = lines.size();
    char delim = ',';
    std::size_t most_rows = 0;
    std::vector<std::pair<std::size_t, std::size_t>> curves;  // (header line, rows) with a recording's rows
    auto numeric_cells = [&](std::size_t i, char d) {
        std::size_t k = 0;
        for (const auto& c : split(lines[i], d)) k += looks_numeric(c) ? 1 : 0;
        return k;
    };
    auto blank = [&](std::size_t j) { return lines[j].empty() || lines[j][0] == '#'; };
    for (std::size_t i = 0; i < lines.size(); ++i) {
        if (blank(i)) continue;
        const char d = pick_delim(lines[i]);
        bool f = false, other = false;
        for (const auto& fld : split(lines[i], d)) {
            if (looks_numeric(fld)) continue;  // a data row's cells are no names
            const Role r = mapped_role(split_field(fld).first);
            f = f || r == Role::force;
            other = other || r == Role::time || r == Role::displacement;
        }
        if (!(f && other)) continue;
        std::size_t j = i + 1;
        while (j < lines.size() && blank(j)) ++j;
        if (j < lines.size() && numeric_cells(j, d) == 0) ++j;  // a units row
        std::size_t rows = 0;
        for (; j < lines.size() && (blank(j) || numeric_cells(j, d) >= 2); ++j) rows += blank(j) ? 0 : 1;
        // The same header line again is a logger's page header, however long its pages: its rows
        // count with the first's. (Two tests written with one header are told apart when the
        // rows are read: the time runs backwards, or the travel starts again.)
        const auto same = std::find_if(curves.begin(), curves.end(), [&](const auto& c) { return lines[c.first] == lines[i]; });
        if (same != curves.end()) {
            same->second += rows;
            if (same->first == header) most_rows = std::max(most_rows, same->second);
            if (j > i + 1) i = j - 1;
            continue;
        }
        if (rows >= kRecordingRows) curves.emplace_back(i, rows);
        if (header == lines.size() || rows > most_rows) {
            header = i;
            delim = d;
            most_rows = rows;
        }
        if (j > i + 1) i = j - 1;  // the block's rows are numbers, no header among them
    }
    if (curves.size() >= 2)
        throw RecordingError(fmt::format("{}: {} curves in one file (headers at lines {} and {}, with {} and {} rows of numbers under them): "
                                         "two tests, or several specimens exported together? Give one test per file",
                                         source, curves.size(), curves[0].first + 1, curves[1].first + 1, curves[0].second, curves[1].second));
    // Preamble: "key: value", "key = value", or cells "key;value", "Crosshead speed:,240,mm/min",
    // "Prüfgeschwindigkeit<TAB>240<TAB>mm/min", quoted or not. A speed is the test speed unless
    // its key says it is another phase's (preload, return, approach); two test speeds that differ
    // are refused, not one of them picked.
    struct DeclaredSpeed {
        std::size_t line;
        std::string key, value;  // read once the file's decimal mark is known
        double mm_min = 0;
    };
    std::vector<DeclaredSpeed> speeds;
    auto other_phase = [](const std::string& key) {
        for (const char* w : {"vorkraft", "vorlast", "preload", "pre-load", "pretension", "return", "rueck", "anfahr", "approach", "positionier", "unload",
                              "entlast", "max", "limit", "range", "sound", "schall", "modul", "sampling", "abtast", "control", "regel"}) {
            const std::size_t at = key.find(w);
            if (at == std::string::npos) continue;
            const std::string before = key.substr(0, at);
            // "Prüfgeschwindigkeit nach Vorkraft", "speed after preload": the test's own
            if (before.size() >= 5 && (before.compare(before.size() - 5, 5, "nach ") == 0 || (before.size() >= 6 && before.compare(before.size() - 6, 6, "after ") == 0)))
                continue;
            return true;
        }
        return false;
    };
    std::function<void(std::size_t, const std::string&, const std::string&)> meta_entry;
    auto read_meta = [&](std::size_t line) {
        std::string l = lines[line];
        if (!l.empty() && l[0] == '#') l = strip(l.substr(1));
        if (l.empty()) return;
        if (lower(l).find("synthetic") != std::string::npos) rec.synthetic = true;
        const auto cells = split(l, pick_delim(l));
        std::string key, value;
        const std::size_t p = cells[0].find_first_of(":=");
        if (p != std::string::npos && p + 1 < cells[0].size()) {
            // "key: value" with the value in the same cell: the rest of the line, as written
            const std::size_t q = l.find_first_of(":=");
            key = l.substr(0, q);
            value = l.substr(q + 1);
            for (std::string* t : {&key, &value}) t->erase(std::remove(t->begin(), t->end(), '"'), t->end());
            std::replace(value.begin(), value.end(), ';', ' ');
            std::replace(value.begin(), value.end(), '\t', ' ');
        } else if (p != std::string::npos || cells.size() >= 2) {
            key = p != std::string::npos ? cells[0].substr(0, p) : cells[0];
            for (std::size_t k = 1; k < cells.size(); ++k)
                if (!cells[k].empty()) value += (value.empty() ? "" : " ") + cells[k];
        } else {
            return;
        }
        meta_entry(line, key, value);
    };
    // one preamble entry: kept in the metadata, and a speed taken as the test's where it is one
    meta_entry = [&](std::size_t line, const std::string& key_raw, const std::string& value_raw) {
        const std::string key_as_written = trim(key_raw);
        const std::string key = lower(key_as_written);
        const std::string value = trim(value_raw);
        if (key.empty()) return;
        rec.metadata[key] = value;
        if ((key.find("speed") == std::string::npos && key.find("geschwindigkeit") == std::string::npos) || options.speed_mm_min) return;
        if (other_phase(key)) return;  // kept as metadata only
        const std::string key_unit = name_and_unit(key).second;  // "speed (mm/min): 240"
        speeds.push_back({line, key_as_written, key_unit.empty() ? value : value + " " + key_unit});
    };
    if (header == lines.size()) {
        std::string found;
        for (std::size_t i = 0; i < lines.size() && found.empty(); ++i)
            if (!lines[i].empty() && lines[i][0] != '#') found = lines[i];
        // a mapping that names a column no line has: say so, rather than ask for the mapping given
        std::vector<std::string> absent;
        for (const auto* m : {&options.time, &options.displacement, &options.force}) {
            if (!*m) continue;
            bool seen = false;
            for (std::size_t i = 0; i < lines.size() && !seen; ++i) {
                if (blank(i)) continue;
                for (const auto& c : split(lines[i], pick_delim(lines[i])))
                    if (lower(trim(c)) == lower((*m)->name) || lower(split_field(c).first) == lower((*m)->name)) seen = true;
            }
            if (!seen) absent.push_back((*m)->name);
        }
        if (!absent.empty())
            throw RecordingError(fmt::format("{}: --map names the column '{}', which no line of the file has{}", source, fmt::join(absent, "', '"),
                                             found.empty() ? " — the file has no data" : fmt::format(" — first row: '{}'", found)));
        throw RecordingError(fmt::format("{}: no header row with a force column (Load, Force, Standardkraft, ...) and a time or displacement "
                                         "column (Time, Extension, Traversenweg, ...){}; name them with --map force=NAME:UNIT",
                                         source, found.empty() ? " — the file has no data" : fmt::format(" — first row: '{}'", found)));
    }
    // A line whose first cell is a key written "key:" (or "key=") is a preamble entry, neither a
    // results table's header nor its row; so is a line whose first cell names a speed or a preload
    // (the keys the reader takes a value from), written without a digit, where it would be the
    // row: a two-cell table's row looks just like "Preload (N);0,5", and a line of two names above
    // it ("Specimen;Operator", "Material;Straw") would otherwise take it as its row, and the
    // preload would be lost. (A table's header may start with such a name: "Speed (mm/min),Maximum
    // Load (N)" over "240,70.3".)
    auto key_cell = [&](std::size_t i, char d, bool value_keys) {
        const auto cells = split(lines[i], d);
        if (cells.empty() || looks_numeric(cells[0])) return false;
        const std::string key = lower(cells[0]);
        if (!key.empty() && (key.back() == ':' || key.back() == '=')) return true;
        // A speed or preload key has no digit in it (its unit, "(mm/min)" or "[N]", has none); a
        // results table's row starting with a specimen's label that contains such a word
        // ("Speed240-1", "High-speed shear 3", "Geschwindigkeitsreihe 240") almost always numbers
        // the specimen, and is left to be read as the table's row.
        if (value_keys && std::none_of(key.begin(), key.end(), [](unsigned char c) { return std::isdigit(c) != 0; }))
            for (const char* w : {"speed", "geschwindigkeit", "vorkraft", "vorlast", "preload", "pre-load"})
                if (key.find(w) != std::string::npos) return true;
        return false;
    };
    for (std::size_t i = 0; i < header; ++i) {
        // a results table above the curve ("Speed (mm/min),Maximum Load (N)" over "240,70.3"):
        // each column's name with the value under it
        const char d = pick_delim(lines[i]);
        const auto names = split(lines[i], d);
        if (names.size() >= 2 && i + 1 < header && numeric_cells(i, d) == 0 && !blank(i) && !key_cell(i, d, false) && !key_cell(i + 1, d, true)) {
            const auto values = split(lines[i + 1], d);
            if (values.size() == names.size() && numeric_cells(i + 1, d) * 2 >= values.size()) {
                for (std::size_t k = 0; k < names.size(); ++k) meta_entry(i, names[k], values[k]);
                ++i;
                continue;
            }
        }
        read_meta(i);
    }

    // 2. Columns and their units (in the header or a units row).
    const auto hdr = split(lines[header], delim);
    struct Col {
        int index = -1;
        std::string name, unit;
        double factor = 1;
    };
    Col cols[4];
    bool exact_name[4] = {false, false, false, false};
    std::vector<std::pair<int, std::string>> unplaced;  // columns of no role: (index, name), for the length-unit check
    for (std::size_t j = 0; j < hdr.size(); ++j) {
        const auto [name, unit] = split_field(hdr[j]);
        bool exact = true;
        Role r = mapped_role(name);
        if (r != Role::none) role_of(name, &exact);
        const bool mapped_here = (r == Role::time && options.time) || (r == Role::displacement && options.displacement) || (r == Role::force && options.force);
        if (mapped_here) exact = true;
        if (r == Role::none) {
            unplaced.emplace_back(static_cast<int>(j), trim(hdr[j]));  // the whole cell: its unit too
            continue;
        }
        Col& c = cols[static_cast<int>(r)];
        if (c.index >= 0 && exact_name[static_cast<int>(r)] != exact) {
            // one exact name and one that only contains the role's word: the exact one
            if (!exact) continue;
        } else if (c.index >= 0) {
            throw RecordingError(fmt::format("{}: columns '{}' and '{}' both look like the {} column; pick one with --map {}=NAME", where(header),
                                             c.name, name, role_name(r), role_name(r)));
        }
        c.index = static_cast<int>(j);
        c.name = name;
        c.unit = unit;
        exact_name[static_cast<int>(r)] = exact;
    }
    std::size_t first_data = header + 1;
    std::size_t units_line = lines.size();
    while (first_data < lines.size() && (lines[first_data].empty() || lines[first_data][0] == '#')) ++first_data;
    if (first_data < lines.size()) {
        const auto units = split(lines[first_data], delim);
        bool any_numeric = false;
        for (const auto& u : units) any_numeric = any_numeric || looks_numeric(u);
        if (!any_numeric) {
            units_line = first_data;
            for (int r = 1; r <= 3; ++r) {
                if (cols[r].index < 0 || cols[r].index >= static_cast<int>(units.size()) || clean_unit(units[cols[r].index]).empty()) continue;
                const std::string row_unit = units[cols[r].index];
                // the same unit spelt twice ("s" and "sec") is one unit
                const auto a = unit_factor(static_cast<Role>(r), cols[r].unit), b = unit_factor(static_cast<Role>(r), row_unit);
                if (!clean_unit(cols[r].unit).empty() && clean_unit(cols[r].unit) != clean_unit(row_unit) && !(a && b && *a == *b))
                    throw RecordingError(fmt::format("{}: column '{}' has the unit '{}' in the header and '{}' in the units row: which is it? Fix "
                                                     "one, or map it with --map {}={}:UNIT",
                                                     where(first_data), cols[r].name, clean_unit(cols[r].unit), clean_unit(row_unit),
                                                     role_name(static_cast<Role>(r)), cols[r].name));
                cols[r].unit = row_unit;
            }
            for (auto& [index, field] : unplaced)
                if (index < static_cast<int>(units.size()) && !clean_unit(units[index]).empty() && split_field(field).second.empty())
                    field += " (" + clean_unit(units[index]) + ")";
            ++first_data;
        }
    }
    const std::optional<ColumnSpec>* mapped[4] = {nullptr, &options.time, &options.displacement, &options.force};
    for (int r = 1; r <= 3; ++r) {
        Col& c = cols[r];
        if (mapped[r]->has_value() && c.index < 0)
            throw RecordingError(fmt::format("{}: --map {}={}: no such column in the header ({})", where(header), role_name(static_cast<Role>(r)),
                                             (*mapped[r])->name, lines[header]));
        if (c.index < 0) continue;
        if (mapped[r]->has_value() && !(*mapped[r])->unit.empty()) c.unit = (*mapped[r])->unit;
        if (clean_unit(c.unit).empty())
            throw RecordingError(fmt::format("{}: column '{}' ({}) has no unit: add a units row such as (sec),(mm),(N), write it in the header "
                                             "as '{} ({})', or map it with --map {}={}:UNIT — units are never assumed",
                                             where(header), c.name, role_name(static_cast<Role>(r)), c.name, r == 1 ? "s" : r == 2 ? "mm" : "N",
                                             role_name(static_cast<Role>(r)), c.name));
        const auto f = unit_factor(static_cast<Role>(r), c.unit);
        if (!f)
            throw RecordingError(fmt::format("{}: column '{}': unknown {} unit '{}' (known: {})", where(header), c.name, role_name(static_cast<Role>(r)),
                                             clean_unit(c.unit),
                                             r == 1 ? "s, ms, min, h, hh:mm:ss" : r == 2 ? "mm, m, cm, um, in" : "N, kN, mN, daN, lbf, kgf"));
        c.factor = *f;
        rec.columns[role_name(static_cast<Role>(r))] = fmt::format("{} [{}]", c.name, clean_unit(c.unit));
        if (*f != 1.0) rec.notes.push_back(fmt::format("{} converted from {} (x{})", c.name, clean_unit(c.unit), *f));
        if ((r == 2 && options.negate_displacement) || (r == 3 && options.negate_force)) {
            c.factor = -c.factor;
            rec.notes.push_back(fmt::format("{} negated (--negate {}): read with its sign reversed", c.name, role_name(static_cast<Role>(r))));
        }
    }
    if (cols[2].index < 0) {
        // a column in a length unit that no name placed: it may be the travel, under a name of its
        // own; travel made from speed x time instead would be a guess
        for (const auto& [index, field] : unplaced) {
            const std::string u = split_field(field).second;
            if (!u.empty() && unit_factor(Role::displacement, u))
                throw RecordingError(fmt::format("{}: column '{}' is in {} but is not known as the displacement: map it with --map "
                                                 "displacement=NAME, or another column with --map",
                                                 where(header), split_field(field).first, clean_unit(u)));
        }
    }
    if (options.negate_displacement && cols[2].index < 0)
        throw RecordingError(fmt::format("{}: --negate displacement, but the recording has no displacement column ({})", where(header),
                                         lines[header]));
    const Col& tc = cols[1];
    const Col& dc = cols[2];
    const Col& fc = cols[3];

    // The curve's rows: from the first to the line that is neither a row of numbers nor a repeat
    // of the header or units row (a logger's page break): a results block, "End of data". Where
    // rows of numbers as wide as the curve follow that line ("Hold 5 s", then more data), the
    // curve was interrupted, not ended: refused, not cut.
    const int need = std::max({tc.index, dc.index, fc.index}) + 1;
    auto repeat_of_header = [&](std::size_t i) { return lines[i] == lines[header] || (units_line < lines.size() && lines[i] == lines[units_line]); };
    auto data_row = [&](std::size_t i) {
        const auto fields = split(lines[i], delim);
        std::size_t numbers = 0, gaps = 0;
        for (const auto& c : fields) {
            const std::string v = lower(trim(c));
            if (looks_numeric(c) || clock_seconds(trim(c))) ++numbers;
            else if (v.empty() || v == "nan" || v == "-nan" || v == "inf" || v == "-inf") ++gaps;
        }
        return numbers >= 2 || (numbers + gaps == fields.size() && static_cast<int>(fields.size()) >= need);
    };
    std::size_t curve_end = lines.size();
    for (std::size_t i = first_data; i < lines.size(); ++i) {
        if (lines[i].empty() || lines[i][0] == '#' || repeat_of_header(i) || data_row(i)) continue;
        curve_end = i;
        break;
    }
    // Where the line that stops the curve is a table's header (two or more names, no number:
    // "Specimen,Maximum Load (N),Extension at Maximum Load (mm)"), the rows under it are that
    // table's, not the curve's, unless they go on from the curve's last time or travel: that is
    // checked once the rows are read (table_after_from).
    std::size_t table_after_from = 0;
    auto interrupted = [&](std::size_t more, std::size_t from) {
        return RecordingError(fmt::format("{}: the curve stops at '{}', and {} more rows of numbers as wide as it follow from line {}: a marker "
                                          "inside the data, or a second block? Remove the line, or give one block per file",
                                          where(curve_end), lines[curve_end], more, from + 1));
    };
    std::size_t more_rows = 0;
    if (curve_end < lines.size()) {
        std::size_t more = 0, from = 0;
        for (std::size_t k = curve_end + 1; k < lines.size(); ++k)
            if (!lines[k].empty() && lines[k][0] != '#' && !repeat_of_header(k) && data_row(k) && static_cast<int>(split(lines[k], delim).size()) >= need) {
                if (more++ == 0) from = k;
            }
        const auto stop_cells = split(lines[curve_end], delim);
        const bool table_header = stop_cells.size() >= 2 && std::all_of(stop_cells.begin(), stop_cells.end(), [](const std::string& c) {
            return !trim(c).empty() && !looks_numeric(c);
        });
        if (more >= 2 && !table_header) throw interrupted(more, from);
        if (more >= 2) table_after_from = from;
        more_rows = more;
    }

    // 3. The decimal mark: given, or from the data (a field with both marks ends with the decimal).
    //    Only the columns read count: a date column (12.03.2025) says nothing about the numbers.
    //    A comma is a decimal mark where some cell cannot be a thousands group (0,050 or 1,5);
    //    where every one could (1,234), it is the decimal mark unless it is also the delimiter
    //    (then the cells were quoted: "1,234").
    //    Where commas and points both appear but never in one cell, the mark that some cell could
    //    not use as a thousands separator is the decimal (0,00 beside 1.406: 1406). Where only one
    //    mark appears, each followed by three digits and the first group not 0, beside whole
    //    numbers (966, 1.006 or 966, 1,006), it separates thousands: said in the notes.
    char decimal = options.decimal;
    if (!decimal) {
        int commas = 0, points = 0;
        int col_whole[3] = {0, 0, 0}, col_commas[3] = {0, 0, 0}, col_points[3] = {0, 0, 0};  // per column read
        bool comma_not_thousands = false, point_not_thousands = false;
        // [-+]1-3 digits (not led by 0), then groups of sep + 3 digits; sep 0: digits only
        auto grouped = [](const std::string& f, char sep) {
            std::size_t i = (!f.empty() && (f[0] == '-' || f[0] == '+')) ? 1 : 0;
            const std::size_t start = i;
            while (i < f.size() && std::isdigit(static_cast<unsigned char>(f[i]))) ++i;
            if (i == start) return false;
            if (sep == 0) return i == f.size();
            if (i - start > 3 || f[start] == '0' || i == f.size()) return false;
            while (i < f.size()) {
                if (f[i] != sep || f.size() - i < 4) return false;
                for (std::size_t k = i + 1; k <= i + 3; ++k)
                    if (!std::isdigit(static_cast<unsigned char>(f[k]))) return false;
                i += 4;
            }
            return true;
        };
        for (std::size_t i = first_data; i < curve_end && decimal == 0; ++i) {
            const std::string& l = lines[i];
            if (l.empty() || l[0] == '#' || repeat_of_header(i)) continue;
            const auto fields = split(l, delim);
            const Col* read[3] = {&tc, &dc, &fc};
            for (int k = 0; k < 3; ++k) {
                const Col* col = read[k];
                if (col->index < 0 || col->index >= static_cast<int>(fields.size())) continue;
                const std::string& f = fields[col->index];
                const auto c = f.rfind(','), p = f.rfind('.');
                if (c != std::string::npos && p != std::string::npos) {
                    decimal = c > p ? ',' : '.';
                    break;
                }
                commas += c != std::string::npos;
                points += p != std::string::npos;
                col_commas[k] += c != std::string::npos;
                col_points[k] += p != std::string::npos;
                // a whole number of 3 digits or more (966): a tared 0 or a count says nothing of thousands
                col_whole[k] += grouped(f, 0) && f.find_first_not_of("+-") != std::string::npos && f[f.find_first_not_of("+-")] != '0' &&
                                        f.size() - f.find_first_not_of("+-") >= 3
                                    ? 1
                                    : 0;
                if (c != std::string::npos && !grouped(f, ',')) comma_not_thousands = true;
                if (p != std::string::npos && !grouped(f, '.')) point_not_thousands = true;
            }
        }
        // whole numbers in the same column as the marks: 966 then 1.006 is one quantity growing
        bool whole_beside_commas = false, whole_beside_points = false;
        for (int k = 0; k < 3; ++k) {
            whole_beside_commas = whole_beside_commas || (col_whole[k] > 0 && col_commas[k] > 0);
            whole_beside_points = whole_beside_points || (col_whole[k] > 0 && col_points[k] > 0);
        }
        if (!decimal) {
            if (commas > 0 && points == 0 && !comma_not_thousands && whole_beside_commas) {
                decimal = '.';
                rec.notes.push_back("the commas are read as thousands separators: each is followed by three digits, and the column's other "
                                    "numbers are whole");
            } else if (commas > 0 && points == 0) {
                decimal = comma_not_thousands || delim != ',' ? ',' : '.';
            }
            else if (commas > 0 && points > 0 && comma_not_thousands && point_not_thousands)
                throw RecordingError(fmt::format("{}: some numbers have a decimal comma and others a decimal point: export the file again "
                                                 "with one mark, or say which it is with --decimal , or --decimal .", source));
            else if (commas > 0 && points > 0) decimal = comma_not_thousands ? ',' : '.';
            else if (points > 0 && !point_not_thousands && whole_beside_points && delim != ',') {
                decimal = ',';
                rec.notes.push_back("the points are read as thousands separators: each is followed by three digits, and the column's other "
                                    "numbers are whole");
            } else {
                decimal = '.';
            }
        }
    }

    // The declared speed, its number read with the decimal mark. A key that says it is the test's
    // ("Test speed", "Prüfgeschwindigkeit", "Crosshead speed") is preferred to one that does not.
    {
        std::vector<DeclaredSpeed> taken;
        for (auto& sp : speeds) {
            bool bare = false;
            const auto v = parse_speed(sp.value, decimal, &bare);
            if (!v && bare)
                throw RecordingError(fmt::format("{}: preamble '{}': cannot read a speed with its unit from '{}' (e.g. 240 mm/min)", where(sp.line),
                                                 sp.key, sp.value));
            if (!v) continue;  // "Speed control: position", "Sampling speed: 20 Hz": no speed, metadata only
            sp.mm_min = *v;
            taken.push_back(sp);
        }
        auto of_test = [](const DeclaredSpeed& sp) {
            const std::string k = lower(sp.key);
            for (const char* w : {"test", "pruef", "crosshead", "travers"})
                if (k.find(w) != std::string::npos) return true;
            return false;
        };
        if (std::any_of(taken.begin(), taken.end(), of_test)) taken.erase(std::remove_if(taken.begin(), taken.end(), [&](const DeclaredSpeed& sp) { return !of_test(sp); }), taken.end());
        for (const auto& sp : taken)
            if (std::abs(sp.mm_min - taken.front().mm_min) > 1e-9 * taken.front().mm_min)
                throw RecordingError(fmt::format("{}: the preamble declares two test speeds, '{}' {:.4g} mm/min (line {}) and '{}' {:.4g} mm/min (line "
                                                 "{}): pass the test's with --speed",
                                                 source, taken.front().key, taken.front().mm_min, taken.front().line + 1, sp.key, sp.mm_min, sp.line + 1));
        if (!taken.empty()) rec.speed_mm_min = taken.front().mm_min;
        if (options.speed_mm_min) rec.speed_mm_min = options.speed_mm_min, rec.speed_given = true;
    }
    // A declared preload, its number read with the decimal mark, its unit in the value or the key.
    for (const auto& [key, value] : rec.metadata) {
        bool preload = false, other = false;
        for (const char* w : {"vorkraft", "vorlast", "preload", "pre-load"}) preload |= key.find(w) != std::string::npos;
        for (const char* w : {"speed", "geschwindigkeit", "rate", "zeit", "time", "weg", "travel", "position"}) other |= key.find(w) != std::string::npos;
        if (!preload || other) continue;
        static const std::regex re(R"(^\s*([-+]?[0-9]+(?:[.,][0-9]+)?)\s*\(?\s*([kK]?N)?\s*\)?\s*$)");
        std::smatch m;
        if (!std::regex_match(value, m, re)) continue;
        const std::string unit = m[2].matched ? lower(m[2].str()) : name_and_unit(key).second;
        auto v = parse_number(m[1], decimal);
        if (!v) v = parse_number(m[1], decimal == ',' ? '.' : ',');
        if (!v || (unit != "n" && unit != "kn")) continue;
        rec.preload_N = unit == "kn" ? *v * 1000 : *v;
        break;
    }

    // 4. Data rows.
    std::vector<double> t, d, f;
    bool clock_note = false;
    double time_resolution = HUGE_VAL;  // the finest the time column is printed to, s
    if (curve_end < lines.size())
        rec.notes.push_back(fmt::format("the curve ends at line {}: the {} line(s) after it, from '{}', are not read", curve_end, lines.size() - curve_end,
                                        lines[curve_end]));
    std::size_t page_header = 0;  // the last repeat of the header crossed (0: none yet)
    double travel_before_page = 0;
    for (std::size_t i = first_data; i < curve_end; ++i) {
        const std::string l = lines[i];
        if (l.empty() || l[0] == '#') continue;
        if (repeat_of_header(i)) {
            if (lines[i] == lines[header] && !f.empty()) {
                page_header = i;
                travel_before_page = d.empty() ? 0 : d.back();
            }
            continue;
        }
        const auto fields = split(l, delim);
        if (static_cast<int>(fields.size()) < need)
            throw RecordingError(fmt::format("{}: {} fields, the header needs at least {} (a truncated row?)", where(i), fields.size(), need));
        auto cell = [&](const Col& c) {
            const std::string& v = fields[c.index];
            if (trim(v).empty()) throw RecordingError(fmt::format("{}: column '{}' is empty — gaps are not filled in", where(i), c.name));
            auto x = parse_number(v, decimal);
            if (!x && &c == &tc) {
                // a clock (14:31:05.25): seconds of the day, the same whatever the column's unit says
                if (const auto clock = clock_seconds(trim(v))) {
                    if (!clock_note) rec.notes.push_back(fmt::format("{} read as clock times (hh:mm:ss), in seconds", c.name));
                    clock_note = true;
                    time_resolution = std::min(time_resolution, printed_resolution(v, decimal));
                    return *clock;
                }
            }
            if (!x) {
                const std::string lv = lower(trim(v));
                if (lv == "nan" || lv == "-nan" || lv == "inf" || lv == "-inf")
                    throw RecordingError(fmt::format("{}: column '{}' is '{}' (not a finite number) — gaps are not filled in", where(i), c.name, trim(v)));
                throw RecordingError(fmt::format("{}: column '{}': '{}' is not a number (decimal mark '{}')", where(i), c.name, trim(v), decimal));
            }
            if (&c == &tc) time_resolution = std::min(time_resolution, printed_resolution(v, decimal) * std::abs(c.factor));
            return *x * c.factor;
        };
        if (tc.index >= 0) t.push_back(cell(tc));
        if (dc.index >= 0) d.push_back(cell(dc));
        f.push_back(cell(fc));
        if (page_header) {
            // the first row after a repeated header: a page continues the clock and the travel, a
            // second test starts them again (the travel by more than a tenth of its run so far:
            // noise does not)
            const bool time_again = tc.index >= 0 && t.size() >= 2 && t.back() < t[t.size() - 2];
            const bool travel_again = dc.index >= 0 && d.back() < travel_before_page - 0.1 * std::abs(travel_before_page - d.front());
            if (time_again || travel_again)
                throw RecordingError(fmt::format("{}: the {} starts again after the header repeated at line {} ({} after {}): two tests under one "
                                                 "header? Give one test per file",
                                                 where(i), time_again ? "time" : "travel", page_header + 1,
                                                 time_again ? fmt::format("{} s", t.back()) : fmt::format("{} mm", d.back()),
                                                 time_again ? fmt::format("{} s", t[t.size() - 2]) : fmt::format("{} mm", travel_before_page)));
            page_header = 0;
        }
        if (tc.index >= 0 && t.size() >= 2 && t.back() < t[t.size() - 2])
            throw RecordingError(fmt::format("{}: time runs backwards ({} s after {} s) — is the file two tests concatenated, or sorted by "
                                             "another column?", where(i), t.back(), t[t.size() - 2]));
        if (tc.index >= 0 && t.size() >= 2 && t.back() == t[t.size() - 2])
            throw RecordingError(fmt::format("{}: time does not advance ({} s twice)", where(i), t.back()));
    }
    if (table_after_from && !f.empty()) {
        // the table after the curve: its first row, read in the curve's time (or travel) column,
        // must not go on from the curve's last sample (then the "header" was a marker in the data)
        const auto fields = split(lines[table_after_from], delim);
        const Col& clock = tc.index >= 0 ? tc : dc;
        const std::vector<double>& run = tc.index >= 0 ? t : d;
        if (clock.index >= 0 && static_cast<int>(fields.size()) > clock.index && run.size() >= 2) {
            const auto next = parse_number(fields[clock.index], decimal);
            const double step = (run.back() - run.front()) / static_cast<double>(run.size() - 1);
            if (next && *next * clock.factor > run.back() && *next * clock.factor <= run.back() + 100 * std::abs(step)) throw interrupted(more_rows, table_after_from);
        }
    }
    if (f.size() < 10) throw RecordingError(fmt::format("{}: {} data rows; a recording needs at least 10", source, f.size()));
    rec.force_N = f;
    if (tc.index >= 0) {
        rec.time_s = t;
        std::vector<double> dt;
        for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
        std::vector<double> steps = dt;
        std::sort(dt.begin(), dt.end());
        const double median_step = dt[dt.size() / 2];
        // A step of more than 100 median steps in one: a summary row appended, the logging stopped,
        // or a logger that writes only on a change of the force, silent where it is flat (the whole
        // pre-contact stretch, a plateau, a hold). The silence is told by what happens across the
        // step and beside it, and by the logger's other steps ((4) and (5) below). (1) The force is flat: within 3 of the curve's typical sample-to-sample changes (the
        // median over the other steps; an event logger's is its threshold, and the first sample after
        // a silence is one threshold on, two where the force moves fast at contact), or 1 % of the
        // force range where 3 x that median is smaller (a force printed coarsely repeats its values). A
        // summary row repeats the peak or a result, tens of % of the range away. (2) Where there is a
        // displacement column, the travel across the step is the curve's speed (its travel per second
        // over the other steps) times the step, within 25 % (the crosshead's start from rest takes a
        // few % of a 0.5 s silence; the travel's printing, under 1 %): the crosshead moved on while the
        // force stood. Or, the step having samples after it, the travel stands still (within 25 % of
        // that travel): a hold, the crosshead stopped. A summary row's travel stands still at the last
        // row or goes back to the peak's, and the last step is refused where it stands still: a row
        // repeating the last force and travel there cannot be told from a hold's closing sample, and
        // nothing of the curve is lost by giving the file without it. (3) Without a displacement
        // column the flat force is the only evidence, and it is taken only for a step with samples on
        // both sides: at the last step a summary row that repeats the last force (a final or a break
        // force) looks just like a silence, and would add a flat stretch as long as the jump to the
        // travel made from the speed. Every step refused keeps the message.
        std::size_t silent_stretches = 0, holds = 0;
        double longest_silence = 0;
        {
            std::vector<double> df;
            double travel = 0, moving_time = 0;
            for (std::size_t k = 0; k < steps.size(); ++k) {
                if (steps[k] > 100 * median_step) continue;
                df.push_back(std::abs(f[k + 1] - f[k]));
                if (dc.index >= 0) travel += d[k + 1] - d[k];
                moving_time += steps[k];
            }
            std::nth_element(df.begin(), df.begin() + df.size() / 2, df.end());
            const auto [fmin, fmax] = std::minmax_element(f.begin(), f.end());
            const double flat_within = std::max(3 * df[df.size() / 2], 0.01 * (*fmax - *fmin));
            const double speed = moving_time > 0 ? travel / moving_time : 0;  // mm/s over the steps that are not jumps
            // (4) The logger is seen to write on events: the steps other than the jumps are
            // irregular by the same test as the whole file's below (irregular_steps).
            // A regular clock has no reason to fall silent where the force is flat: a jump in it is
            // a dropout, and what the dropout lost cannot be told from its ends (a peak's rise and
            // fall can meet at the same force across it), so it is refused.
            bool event_driven = false;
            {
                std::vector<double> other;
                for (const double s : steps)
                    if (s <= 100 * median_step) other.push_back(s);
                std::sort(other.begin(), other.end());
                if (!other.empty()) {
                    double sum = 0;
                    for (const double s : other) sum += s;
                    event_driven = irregular_steps(other, sum / static_cast<double>(other.size()), time_resolution);
                }
            }
            // (5) The force is flat on a side: the 6 samples up to the jump or the 6 from it (5
            // steps each; fewer at the file's ends) span no more than the same flat_within. An event
            // logger writes a sample per threshold change, so a rise or fall running into the jump
            // moves 5 thresholds over 5 steps, more than the 3 of flat_within (and more than 1 % of
            // the range while the range is under 500 thresholds), where a flat force's samples stay
            // within a threshold or two: a dropout over a peak is refused even in an event-logged file.
            auto flat_span = [&](std::size_t from, std::size_t to) {  // samples from..to inclusive
                const auto [lo, hi] = std::minmax_element(f.begin() + static_cast<std::ptrdiff_t>(from), f.begin() + static_cast<std::ptrdiff_t>(to) + 1);
                return *hi - *lo <= flat_within;
            };
            for (std::size_t k = 0; k < steps.size(); ++k) {
                if (steps[k] <= 100 * median_step) continue;
                const bool last = k + 1 == steps.size();
                // flat on one side at least: an event logger silent before contact writes its next
                // sample where the rise begins, and one silent in the tail wrote its last where the
                // fall ended; the side after counts only with its 6 samples (a last step's single
                // sample says nothing)
                bool silent = event_driven && std::abs(f[k + 1] - f[k]) <= flat_within &&
                              (flat_span(k >= 5 ? k - 5 : 0, k) || (k + 6 < f.size() && flat_span(k + 1, k + 6))),
                     hold = false;
                if (silent && dc.index >= 0) {
                    const double expected = speed * steps[k], moved = d[k + 1] - d[k];
                    hold = !last && std::abs(moved) <= 0.25 * std::abs(expected);
                    silent = std::abs(moved - expected) <= 0.25 * std::abs(expected) || hold;
                } else if (silent) {
                    silent = !last;
                }
                if (!silent)
                    throw RecordingError(fmt::format("{}: the time jumps from {} s to {} s between two rows ({:.0f} sampling steps in one): a summary row "
                                                     "at the end, or a gap in the recording? Give the curve's samples only",
                                                     source, t[k], t[k + 1], steps[k] / median_step));
                ++silent_stretches;
                holds += hold;
                longest_silence = std::max(longest_silence, steps[k]);
            }
        }
        // Irregular steps: a logger that writes a sample only when the force changes (event-logged)
        // or on a trigger, silent where the force is flat. Its median rate is that of the stretches
        // where the force moves, and says nothing of how many samples the test has: the rate given
        // (the report, diagnosis.json) is the mean, so that rate x duration is the count of
        // samples, and the note says so. The spread is from the 10th to the 90th percentile step
        // (or to the mean step, where a minority of long silent steps holds most of the time).
        // Regular sampling stays regular under jitter (steps or time stamps ±5 %: a spread of about
        // a tenth of the step) and under the printing of the time: a clock of step T printed to a
        // resolution r gives steps of r·floor(T/r) and r·ceil(T/r), a spread of r at most (3 and
        // 4 ms at 300 Hz printed to the ms). Irregular is a spread over 0.3 of the median step
        // (three times that jitter's; a logger's steps of one and two base periods give 0.5 to 1)
        // and over 1.5 times that resolution (no more than the shortest step: the steps are its
        // multiples), or a silent stretch taken above.
        const double duration = t.back() - t.front();
        if (silent_stretches > 0 || irregular_steps(dt, duration / static_cast<double>(dt.size()), time_resolution)) {
            rec.sampling_hz = static_cast<double>(dt.size()) / duration;
            std::string silence;
            if (silent_stretches > 0) {
                const std::size_t moving = silent_stretches - holds;
                const std::string travel = dc.index < 0 ? "no travel column to check"
                                           : holds == 0 ? "the travel advancing at the curve's speed"
                                           : moving == 0
                                               ? "the travel still: a hold"
                                               : fmt::format("the travel advancing at the curve's speed across {} and still across {}: a hold", moving, holds);
                silence = fmt::format("; silent for up to {:.3g} s where the force is flat ({} stretch{} over 100 median steps, {})", longest_silence,
                                      silent_stretches, silent_stretches == 1 ? "" : "es", travel);
            }
            rec.notes.push_back(fmt::format("the samples are irregular (event-logged or triggered): time steps {:.4g} to {:.4g} ms, median {:.4g} ms "
                                            "({:.4g} Hz); the sampling rate given is the mean, {:.4g} Hz ({} steps in {:.4g} s){}",
                                            dt.front() * 1e3, dt.back() * 1e3, median_step * 1e3, 1.0 / median_step, rec.sampling_hz, dt.size(),
                                            duration, silence));
        } else {
            // Regular: the mean of the steps within the band regularity allows around the median
            // (0.3 of it, or 1.5 times the time's printed resolution), not the median itself. A
            // clock printed to the ms has steps of two printed lengths, and the median is one of
            // them: 700 Hz (1.43 ms) reads as 1 and 2 ms steps, a median of 1 ms (1000 Hz); 300 Hz
            // (3.33 ms) as 3 and 4 ms, a median of 3 ms (333 Hz). Their mean telescopes to the
            // time they span over their count: 700 and 300 Hz. A step outside the band (a short
            // gap, under the hundred steps refused above) is left out of it. Where every step is
            // the same the mean is the median, so exactly sampled files keep their rate.
            const double band = std::max(0.3 * median_step, 1.5 * std::min(time_resolution, dt.front()));
            double sum = 0;
            std::size_t count = 0;
            for (const double s : steps)
                if (std::abs(s - median_step) <= band) sum += s, ++count;
            rec.sampling_hz = static_cast<double>(count) / sum;
        }
    }
    // A last row at the travel of the row before it (or behind it) that repeats the curve's peak
    // force after the force had fallen: the maxima appended as a summary, not a sample. (With a
    // time column such a row is mostly refused by the time's jump, above; without one nothing else
    // would catch it.) A real last sample cannot climb back to the peak without the travel advancing.
    if (dc.index >= 0 && f.size() >= 3) {
        const std::size_t last = f.size() - 1;
        const double peak_before = *std::max_element(f.begin(), f.begin() + last);
        const double floor_before = *std::min_element(f.begin(), f.begin() + last);
        const double range = peak_before - floor_before;
        if (d[last] <= d[last - 1] && range > 0 && std::abs(f[last] - peak_before) <= 1e-3 * std::max(std::abs(peak_before), range) &&
            peak_before - f[last - 1] > 0.1 * range)
            throw RecordingError(fmt::format("{}: the last row ({} mm, {} N) repeats the curve's peak force without the travel advancing: "
                                             "a summary row appended to the curve? Give the curve's samples only",
                                             source, d[last], f[last]));
    }
    if (dc.index >= 0) {
        rec.displacement_mm = d;
    } else {
        if (!rec.speed_mm_min)
            throw RecordingError(fmt::format("{}: no displacement column and no declared speed to derive it from time (add '# speed: 240 "
                                             "mm/min' or pass --speed)", source));
        for (double x : t) rec.displacement_mm.push_back((x - t.front()) * *rec.speed_mm_min / 60.0);
        rec.notes.push_back(fmt::format("displacement = {} mm/min x time", *rec.speed_mm_min));
    }
    if (tc.index >= 0 && dc.index >= 0) {
        // least-squares slope of displacement on time
        const double n = static_cast<double>(t.size());
        double st = 0, sd = 0, stt = 0, std_ = 0;
        for (std::size_t i = 0; i < t.size(); ++i) {
            st += t[i];
            sd += d[i];
            stt += t[i] * t[i];
            std_ += t[i] * d[i];
        }
        const double slope = (n * std_ - st * sd) / (n * stt - st * st);
        rec.speed_from_data_mm_min = std::abs(slope) * 60.0;
        if (rec.speed_mm_min && std::abs(rec.speed_from_data_mm_min - *rec.speed_mm_min) > 0.05 * *rec.speed_mm_min)
            throw RecordingError(fmt::format("{}: {} {:.4g} mm/min, but its time and displacement columns move at {:.4g} mm/min "
                                             "(more than 5 % apart): check the speed unit (mm/min or mm/s) or the columns",
                                             source, rec.speed_origin(), *rec.speed_mm_min, rec.speed_from_data_mm_min));
    } else if (tc.index < 0 && rec.speed_mm_min) {
        for (double x : rec.displacement_mm) rec.time_s.push_back((x - rec.displacement_mm.front()) * 60.0 / *rec.speed_mm_min);
        rec.notes.push_back(fmt::format("time = displacement / {} mm/min", *rec.speed_mm_min));
    }
    return rec;
}

}  // namespace diagnose
