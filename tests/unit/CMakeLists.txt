include(GoogleTest)
set(SUSPFTC_SOURCE_DIR ${PROJECT_SOURCE_DIR})
# suspftc_unit_test(name [sources...] [LABEL label]): LABEL defaults to unit.
function(suspftc_unit_test name)
  cmake_parse_arguments(T "" "LABEL" "" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${name}.cpp ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE suspftc_common GTest::gtest_main suspftc_warnings)
  target_compile_definitions(${name} PRIVATE SUSPFTC_SOURCE_DIR="${SUSPFTC_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL}
    ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
endfunction()
suspftc_unit_test(test_plant)
suspftc_unit_test(test_integrators)
suspftc_unit_test(test_smc)
if(NOT SUSPFTC_SANITIZE)
  # It interposes malloc itself, which AddressSanitizer also does: the two cannot share a process.
  suspftc_unit_test(test_no_alloc)
endif()
suspftc_unit_test(test_scenario_loader)
suspftc_unit_test(test_scenario_campaign)
suspftc_unit_test(test_campaign)
suspftc_unit_test(test_campaign_plan)
suspftc_unit_test(test_road)
suspftc_unit_test(test_require)
suspftc_unit_test(test_log_text)
# The recordings; the MAT files are read back with matio's reader.
suspftc_unit_test(test_recorder)
target_link_libraries(test_recorder PRIVATE PkgConfig::MATIO)
# Rate, size and parts of a recording (io/recorder_decorators.hpp), on real files.
suspftc_unit_test(test_recorder_decorators)
# It runs the real daemon (served runs on DDS, domain 119 of its own): an integration test.
suspftc_unit_test(test_suspd_cli LABEL integration)
target_compile_definitions(test_suspd_cli PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>")
add_dependencies(test_suspd_cli suspd)
suspftc_unit_test(test_observer_ftc)
# The supervisor's safe degraded mode and saturation rule, end to end through the Simulation.
suspftc_unit_test(test_safe_mode)
suspftc_unit_test(test_faults)
suspftc_unit_test(test_actuator_faults)
suspftc_unit_test(test_force_allocation)
suspftc_unit_test(test_fuzz_regressions)
target_link_libraries(test_fuzz_regressions PRIVATE suspftc_dds suspftc_idl)
# The wire conversion of every topic (it tests the wire: it links the generated types).
suspftc_unit_test(test_messages)
target_link_libraries(test_messages PRIVATE suspftc_dds suspftc_idl)
# World control without DDS; the daemon's pacing and controller arbiter without DDS.
suspftc_unit_test(test_world)
# The one fault path: the clear rule, the events, the timeline and the commands alike.
suspftc_unit_test(test_fault_bank)
suspftc_unit_test(test_pacing)
target_link_libraries(test_pacing PRIVATE suspd_core)
suspftc_unit_test(test_arbiter)
target_link_libraries(test_arbiter PRIVATE suspd_core)
# The vehicle's command intake through an in-memory port: acks, batches, roles, no DDS.
suspftc_unit_test(test_vehicle_node)
target_link_libraries(test_vehicle_node PRIVATE suspd_core)
suspftc_unit_test(test_simulation)
suspftc_unit_test(test_fault_detector)
suspftc_unit_test(test_fault_detector_robust)
# The criticality plot (scripts/campaign_plot.py) of 1 x 1 up to 15 x 7 matrices, one panel and
# two: no label box overlaps another or another panel (Debian's matplotlib).
add_test(NAME campaign_plot_layout
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_campaign_plot.py)
set_tests_properties(campaign_plot_layout PROPERTIES LABELS unit TIMEOUT 120)
suspftc_unit_test(test_tyre)
