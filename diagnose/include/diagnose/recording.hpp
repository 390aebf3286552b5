// diagnose/recording.hpp — a laboratory recording of the test (force against displacement or time)
// as testing machines export it: CSV or tab/semicolon separated, cells quoted or not, optional
// preamble lines ("Crosshead speed:,240,mm/min", "Prüfgeschwindigkeit<TAB>240<TAB>mm/min"), a
// header row, a units row (or units in the header: "Load (N)", "Standardkraft [kN]", "Kraft in N",
// "Load/N", "Force, N"), decimal comma or point, thousands separators; UTF-8, UTF-16 (Excel's
// "Unicode text") or Latin-1; LF, CR LF or CR line ends. Columns are found by name and unit
// (Instron Time/Extension/Load, Zwick Prüfzeit/Traversenweg/Standardkraft, ...) or by an explicit
// mapping. Where a results table sits above the curve, the header with the most rows of numbers
// under it is the curve's. Nothing is guessed silently: every bad cell, missing unit, backwards
// time or pair of differing test speeds throws RecordingError naming the file, the line and the
// column, and every conversion made (units, encoding, a sign reversed) is listed in the notes.
//
// Example:
//   diagnose::Recording r = diagnose::read_recording("examples/rice_straw/recordings/compliance_240.csv");
//   std::cout << r.report();   // source, samples, units found, speed, sampling rate
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace diagnose {

/// A caller mistake in a recording or its options; the message names file, line and column.
class RecordingError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// An explicit column: header name (case-insensitive, units stripped) and optional unit.
struct ColumnSpec {
    std::string name;
    std::string unit;  ///< empty: from the units row / header
};

struct RecordingOptions {
    std::optional<ColumnSpec> time, displacement, force;  ///< explicit mapping (--map force=Load:kN)
    std::optional<double> speed_mm_min;                     ///< overrides a speed in the preamble
    char delimiter = 0;  ///< 0: detect (tab, ';', ',')
    char decimal = 0;    ///< 0: detect ('.' or ',')
    /// Columns whose sign is reversed as they are read (--negate force,displacement): for machines
    /// that record compression, or travel into the specimen, as negative. Never done unasked; a
    /// recording refused for a falling force or a receding displacement says which to pass.
    bool negate_force = false, negate_displacement = false;
    /// Parses "time=Zeit:s" / "force=Kraft:kN" / "displacement=Weg" into the mapping.
    void add_mapping(const std::string& text);
    /// Parses "force", "displacement" or "force,displacement" into the negations.
    void add_negation(const std::string& roles);
    void validate() const;
};

struct Recording {
    std::string source;                   ///< file name, for messages
    std::vector<double> time_s;           ///< empty when the file has no time column and no speed
    std::vector<double> displacement_mm;  ///< from the file, or speed x time
    std::vector<double> force_N;
    std::optional<double> speed_mm_min;   ///< declared (preamble or option)
    bool speed_given = false;             ///< speed_mm_min is RecordingOptions::speed_mm_min (--speed), not the file's
    /// A preload the preamble declares with a force unit ("Vorkraft;0,5;N", "Preload (N),0.5",
    /// kN), in N; not a preload's speed or time. Without a unit it is not taken.
    std::optional<double> preload_N;
    double speed_from_data_mm_min = 0;    ///< slope of displacement on time (0: no time column)
    /// The rate of the time column (0: none): the mean of the steps within the band regularity
    /// allows around the median (a clock printed to the ms, 1 and 2 ms steps, reads its 700 Hz, not
    /// the median's 1000); where the steps are irregular (a logger that writes only on a change of
    /// the force, or on a trigger, silent where it is flat) the mean rate, steps / duration, with a
    /// note giving the median rate, the steps' range and the longest silence taken.
    double sampling_hz = 0;
    std::map<std::string, std::string> metadata;  ///< preamble "key: value" lines
    std::map<std::string, std::string> columns;   ///< role -> "header [unit]" as found
    bool synthetic = false;               ///< the preamble says so
    std::vector<std::string> notes;       ///< what was converted (kN -> N, m -> mm, ...)

    std::size_t size() const { return force_N.size(); }
    /// The speed to simulate, mm/min: declared, or from the data. Throws when neither exists.
    double speed() const;
    std::string report() const;
    /// Who gave speed_mm_min, for messages: "--speed" or "declared speed" (the file's preamble).
    const char* speed_origin() const { return speed_given ? "--speed" : "declared speed"; }
};

Recording read_recording(const std::filesystem::path& path, const RecordingOptions& options = {});
Recording parse_recording(const std::string& text, const std::string& source, const RecordingOptions& options = {});

/// Parses a number with the given decimal character, accepting thousands separators of the other
/// kind (and spaces / apostrophes) only in groups of three. Returns nullopt when it is not a number.
std::optional<double> parse_number(std::string s, char decimal);

}  // namespace diagnose
