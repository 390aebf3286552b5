#pragma once
// The engine's identity, for stored results: the release and a fingerprint of its sources.
#include <string_view>

namespace dem {

/// The project's version and the first 12 hex digits of a SHA-256 over dem_core's sources (src/,
/// include/dem/, its CMakeLists.txt with the compile flags) and the compiler's name and version,
/// e.g. "0.1.0+src.3f2a9c01d4e5". A change to any of them changes it, so a result store keyed on it
/// (calibrate's evaluation store) does not hand a changed engine the results of an older one.
///
///     fmt::print("engine {}\n", dem::engine_version());
std::string_view engine_version();

}  // namespace dem
