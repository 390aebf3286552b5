# diagnose: where a simulated curve and a recording differ, which physics is missing, the refit.
# Recording import, alignment and residual windows, the physics-candidate registry, the fit and the
# verdict, diagnosis.json and the HTML report, the concealed-effect benchmark.
file(GLOB diagnose_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(diagnose ${diagnose_sources})
add_library(demcal::diagnose ALIAS diagnose)
set_target_properties(diagnose PROPERTIES EXPORT_NAME diagnose OUTPUT_NAME demcal_diagnose)
target_include_directories(diagnose PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# calibrate_lib (config loader, report helpers) is defined after this directory; CMake resolves the
# name at generation time.
target_link_libraries(diagnose PUBLIC dem_core nlohmann_json::nlohmann_json
                      PRIVATE calibrate_lib doe surrogate Eigen3::Eigen GSL::gsl NLopt::nlopt fmt::fmt tomlplusplus::tomlplusplus)
demcal_warnings(diagnose)
install(TARGETS diagnose EXPORT demcalTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
