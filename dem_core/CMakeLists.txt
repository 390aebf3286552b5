# dem_core: demcal's own bonded-particle DEM engine (Hertz-Mindlin with bonding, EDEM parameter names).
file(GLOB dem_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB dem_core_fingerprinted CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/include/dem/*.hpp)
# dem::engine_version(): regenerated whenever an engine source changes (cmake/engine_fingerprint.cmake).
# Make reruns the command only for a dependency newer than its output, so the inputs that are not
# files (the version, the compiler, the list of sources: a rename or a deletion) go into a stamp
# that configure rewrites only when they change.
set(dem_core_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/engine_version.cpp)
set(dem_core_fingerprint_stamp ${CMAKE_CURRENT_BINARY_DIR}/generated/engine_fingerprint_inputs.txt)
set(dem_core_compiler "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
file(CONFIGURE OUTPUT ${dem_core_fingerprint_stamp}
  CONTENT "version ${PROJECT_VERSION}\ncompiler ${dem_core_compiler}\n${dem_core_sources}\n${dem_core_fingerprinted}\n")
add_custom_command(OUTPUT ${dem_core_version_cpp}
  COMMAND ${CMAKE_COMMAND} -DVERSION=${PROJECT_VERSION} -DCOMPILER=${dem_core_compiler} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUT=${dem_core_version_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/engine_fingerprint.cmake
  DEPENDS ${dem_core_sources} ${dem_core_fingerprinted} ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt ${dem_core_fingerprint_stamp}
          ${PROJECT_SOURCE_DIR}/cmake/engine_fingerprint.cmake
  COMMENT "Fingerprinting the dem_core sources" VERBATIM)
set(DEMCAL_ENGINE_COMPILER "${dem_core_compiler}" PARENT_SCOPE)  # for tests/dem_version.cpp
add_library(dem_core ${dem_core_sources} ${dem_core_version_cpp})
add_library(demcal::dem_core ALIAS dem_core)
set_target_properties(dem_core PROPERTIES EXPORT_NAME dem_core OUTPUT_NAME demcal_dem_core)
target_include_directories(dem_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dem_core PUBLIC OpenMP::OpenMP_CXX PRIVATE fmt::fmt tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
# The hot loops want -O3 in Release (no -march: the binaries must stay portable).
target_compile_options(dem_core PRIVATE $<$<CONFIG:Release>:-O3>)
# Value-safe: sqrt without the errno call path (results unchanged; no -ffast-math), no FMA contraction.
target_compile_options(dem_core PRIVATE -fno-math-errno -ffp-contract=off)
# The SIMD packs (src/lanes.hpp) are passed by value only between always-inlined functions inside
# the functions compiled for AVX2 / AVX-512: GCC's note that such values would be passed differently
# in an out-of-line call without those instruction sets does not apply.
target_compile_options(dem_core PRIVATE -Wno-psabi)
demcal_warnings(dem_core)
install(TARGETS dem_core EXPORT demcalTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
