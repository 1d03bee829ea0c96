# exo::validate: pre-donning validation (docs/safety.md "Pre-donning validation"): the
# requirement file loader, the judge of a bus log against a requirement, the report writers.
# Uses exo::hil (candump logs, the bus map) and exo::support; never the controller or the
# simulator, so that it judges any master's log. The tool exo-validate (tools/) runs the cases.
add_library(exo_validate src/requirements.cpp src/judge.cpp src/report.cpp)
add_library(exo::validate ALIAS exo_validate)
target_include_directories(exo_validate PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:include>)
target_link_libraries(exo_validate PUBLIC exo::hil exo::support)
target_compile_features(exo_validate PUBLIC cxx_std_20)
exo_target_warnings(exo_validate)

add_executable(exo_validate_bin tools/exo_validate.cpp)
set_target_properties(exo_validate_bin PROPERTIES OUTPUT_NAME exo-validate)
target_link_libraries(exo_validate_bin PRIVATE exo::validate exo::hil exo::cli)
# The exo-sim the tool starts unless --sim says otherwise (an installed exo-validate uses the
# exo-sim beside it).
target_compile_definitions(exo_validate_bin PRIVATE
                           EXO_VALIDATE_DEFAULT_SIM="$<TARGET_FILE:exo_sim_bin>")
exo_target_warnings(exo_validate_bin)
