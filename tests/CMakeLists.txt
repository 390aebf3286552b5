# One doctest executable per test file (tests/<module>_<header>.cpp), each registered with CTest
# case by case. Module prefixes pick the libraries a test links.
include(doctest)
add_library(demcal_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(demcal_doctest_main PUBLIC doctest::doctest)

set(DEMCAL_PAPER_DIR "${PROJECT_SOURCE_DIR}/../shared/paper" CACHE PATH "Reference paper tables (shared/paper)")
set(DEMCAL_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/data")

# Every test's temporary files go under the build tree (TMPDIR), emptied before each ctest run by
# the fixture test_tmp. Tests of failures leave work directories behind, as a failed evaluation's
# are kept for its user to read (calibrate/src/command_evaluator.cpp), and in the system's /tmp
# they piled up run after run. (Two ctest runs at once in one build tree share it: the second's
# fixture empties it under the first.)
set(DEMCAL_TEST_TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME test_tmp_emptied COMMAND ${CMAKE_COMMAND} -DDIR=${DEMCAL_TEST_TMP} -P ${CMAKE_CURRENT_SOURCE_DIR}/empty_dir.cmake)
set_tests_properties(test_tmp_emptied PROPERTIES FIXTURES_SETUP test_tmp LABELS unit)
set(DEMCAL_TEST_PROPERTIES ENVIRONMENT "TMPDIR=${DEMCAL_TEST_TMP}" FIXTURES_REQUIRED test_tmp)

# Whole-workflow runs of the DEM (minutes under the sanitizers): labelled `end_to_end`; the
# sanitizer build runs everything else (scripts/test.sh asan), the release build runs all.
set(DEMCAL_END_TO_END_TESTS calibrate_quick calibrate_second_material calibrate_third_material diagnose_verdict calibrate_diagnose_dem diagnose_second_material)

function(demcal_add_tests prefix)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${prefix}_*.cpp)
  foreach(src IN LISTS sources)
    get_filename_component(name ${src} NAME_WE)
    # CTest splits a test case's name at ';' into two tests that each match no doctest case and pass
    # without running anything: refuse such a name here rather than let a test vanish.
    file(STRINGS ${src} semicolon_names REGEX "TEST_CASE\\(\"[^\"]*;")
    if(semicolon_names)
      message(FATAL_ERROR "${src}: a test name contains ';', which CTest would split into tests that run nothing: ${semicolon_names}")
    endif()
    add_executable(test_${name} ${src} $<TARGET_OBJECTS:demcal_doctest_main>)
    target_link_libraries(test_${name} PRIVATE doctest::doctest ${ARGN})
    target_compile_definitions(test_${name} PRIVATE
      DEMCAL_PAPER_DIR="${DEMCAL_PAPER_DIR}" DEMCAL_TEST_DATA="${DEMCAL_TEST_DATA}"
      DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEMCAL_BINARY_DIR="${PROJECT_BINARY_DIR}"
      DEMCAL_CLI="$<TARGET_FILE:calibrate>" DEMCAL_CMAKE="${CMAKE_COMMAND}" DEMCAL_VERSION="${PROJECT_VERSION}"
      DEMCAL_ENGINE_COMPILER="${DEMCAL_ENGINE_COMPILER}")
    if(prefix STREQUAL "calibrate")
      add_dependencies(test_${name} calibrate)  # CLI tests run the executable
    endif()
    set(labels unit)
    if(name IN_LIST DEMCAL_END_TO_END_TESTS)
      set(labels end_to_end)
    endif()
    doctest_discover_tests(test_${name} TEST_PREFIX "${name}: " WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                           PROPERTIES LABELS ${labels} ${DEMCAL_TEST_PROPERTIES})
  endforeach()
endfunction()

demcal_add_tests(doe doe fmt::fmt)
demcal_add_tests(surrogate surrogate doe fmt::fmt GSL::gsl)
demcal_add_tests(calibrate calibrate_lib surrogate doe fmt::fmt)
if(TARGET dem_core)
  demcal_add_tests(dem dem_core fmt::fmt)
  # the scenario reference's test reads the repository's calibration configs and runs `calibrate simulate --list-keys`
  target_link_libraries(test_dem_scenario_keys PRIVATE tomlplusplus::tomlplusplus)
  if(TARGET calibrate)
    add_dependencies(test_dem_scenario_keys calibrate)
  endif()
  # The bond kernel runs in AVX2 packs where the processor has them; run the bond tests once more
  # on the SSE2 packs (DEM_CORE_SIMD=sse2), so that both paths are tested on any machine.
  add_test(NAME "dem_bond (SSE2 packs)" COMMAND test_dem_bond WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties("dem_bond (SSE2 packs)" PROPERTIES ENVIRONMENT "DEM_CORE_SIMD=sse2;TMPDIR=${DEMCAL_TEST_TMP}" LABELS unit
                       FIXTURES_REQUIRED test_tmp)
endif()
if(TARGET diagnose)
  demcal_add_tests(diagnose diagnose dem_core doe fmt::fmt)
  # reads calibration configs (calibrate::parse_config) to check parameter sets against them
  target_link_libraries(test_diagnose_dem_simulator PRIVATE calibrate_lib)
  # runs `calibrate diagnose` on examples/soil_aggregate (the CLI, as the calibrate_ tests do)
  if(TARGET calibrate)
    add_dependencies(test_diagnose_second_material calibrate)
  endif()
endif()

# The installed package works for an outside project (examples/consumer).
set(consumer_flags "")
if(DEMCAL_SANITIZE)
  set(consumer_flags "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined")
endif()
add_test(NAME install_and_consume
         COMMAND ${CMAKE_COMMAND} -DBIN=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR} "-DEXTRA=${consumer_flags}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_and_consume PROPERTIES RUN_SERIAL TRUE ${DEMCAL_TEST_PROPERTIES})
