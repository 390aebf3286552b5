#pragma once
// The reference of the scenario file: every key the scenario reader (scenario.cpp) reads, with its
// kind, its unit as the user writes it, its default and its meaning. The reader refuses to read a
// key that is not here (std::logic_error: a key read but not documented), so this table, the
// output of `calibrate simulate --list-keys` and docs/SCENARIO.md cannot drift from the reader.
#include <string>
#include <vector>

namespace dem {

enum class KeyKind {
  number,       // a TOML float or integer
  integer,      // a TOML integer
  boolean,      // true or false
  string,       // a TOML string
  vec3,         // an array of 3 numbers
  string_pair,  // an array of 2 strings
  table,        // [name]
  table_array,  // [[name]], one table per entry
};

struct ScenarioKey {
  std::string table;          // "" (the top level), "simulation", "materials[]" (each [[materials]] entry), ...
  std::string key;            // as written in the file
  KeyKind kind;
  std::string unit;           // as written in the file: mm, mm/min, s, N, Pa, N/m^3, g/mm, ...; "-" for none
  std::string default_value;  // as text: a TOML value, "required", "none" or a few words
  std::string meaning;        // one line
};

/// Every key of a scenario, grouped by table in the order the reader reads them.
const std::vector<ScenarioKey>& scenario_keys();

/// The table path of a reader's path: "walls[3]" -> "walls[]", "simulation" -> "simulation".
std::string scenario_table_of(const std::string& reader_path);

/// The entry of `key` in `table` (a reader's path such as "walls[3]" is mapped first), or nullptr.
const ScenarioKey* find_scenario_key(const std::string& table, const std::string& key);

/// "number", "integer", "bool", "string", "3-vector", "2 strings", "table", "array of tables".
const char* key_kind_name(KeyKind kind);

/// The reference as Markdown: one section per table, each a table of key, kind, unit, default and
/// meaning (what `calibrate simulate --list-keys` prints and docs/SCENARIO.md holds).
std::string scenario_keys_markdown();

}  // namespace dem
