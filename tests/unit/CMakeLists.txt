include(GoogleTest)
set(SUSPFTC_SOURCE_DIR ${PROJECT_SOURCE_DIR})
# suspftc_unit_test(name MODULES m... [LABEL label] [sources...]): LABEL defaults to unit.
# A test stands alone: it links suspftc_<m> for each module listed, and no other part of the
# domain library (never suspftc_common), so that it builds and runs with its module and what that
# module declares. List the module it tests, then the modules its file includes that the tested
# one does not reach (those of the others reach are left out). MODULES with no name: the test
# links no module of its own (it runs a program, or tests a server unit through suspd_core).
# cmake/layering.cmake refuses a test whose file includes a module its target does not reach.
function(suspftc_unit_test name)
  cmake_parse_arguments(T "" "LABEL" "MODULES" ${ARGN})
  if(NOT T_MODULES AND NOT "MODULES" IN_LIST T_KEYWORDS_MISSING_VALUES)
    message(FATAL_ERROR "suspftc_unit_test(${name}): MODULES is missing: name the modules the "
                        "test links (the one it tests first), e.g. MODULES sim")
  endif()
  get_property(modules GLOBAL PROPERTY SUSPFTC_MODULES)
  string(REPLACE ";" " " modules_text "${modules}")
  set(libs "")
  foreach(m IN LISTS T_MODULES)
    if(NOT m IN_LIST modules)
      message(FATAL_ERROR "suspftc_unit_test(${name}): MODULES names ${m}, which is not a module "
                          "(common/CMakeLists.txt declares: ${modules_text})")
    endif()
    list(APPEND libs suspftc_${m})
  endforeach()
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${name}.cpp ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${libs} GTest::gtest_main suspftc_warnings)
  target_compile_definitions(${name} PRIVATE SUSPFTC_SOURCE_DIR="${SUSPFTC_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL}
    ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
  # For the check of its includes (suspftc_check_layering, once every target exists).
  set_property(GLOBAL APPEND PROPERTY SUSPFTC_UNIT_TESTS ${name})
endfunction()
suspftc_unit_test(test_plant MODULES model sim)
suspftc_unit_test(test_integrators MODULES solvers sim)
target_link_libraries(test_integrators PRIVATE fmt::fmt)
suspftc_unit_test(test_smc MODULES control sim)
if(NOT SUSPFTC_SANITIZE)
  # It interposes malloc itself, which AddressSanitizer also does: the two cannot share a process.
  suspftc_unit_test(test_no_alloc MODULES sim)
endif()
suspftc_unit_test(test_scenario_loader MODULES config)
# It reads the shipped YAML files itself, to compare their keys with the schema's.
suspftc_unit_test(test_scenario_campaign MODULES campaign)
target_link_libraries(test_scenario_campaign PRIVATE yaml-cpp)
suspftc_unit_test(test_campaign MODULES campaign)
target_link_libraries(test_campaign PRIVATE fmt::fmt)
suspftc_unit_test(test_campaign_plan MODULES campaign)
suspftc_unit_test(test_road MODULES model config)
suspftc_unit_test(test_require MODULES util)
suspftc_unit_test(test_log_text MODULES util)
# The recordings; the MAT files are read back with matio's reader.
suspftc_unit_test(test_recorder MODULES io)
target_link_libraries(test_recorder PRIVATE PkgConfig::MATIO fmt::fmt)
# Rate, size and parts of a recording (io/recorder_decorators.hpp), on real files.
suspftc_unit_test(test_recorder_decorators MODULES io)
# It runs the real daemon (served runs on DDS, domain 119 of its own): an integration test. It
# links no module: it talks to the program.
suspftc_unit_test(test_suspd_cli MODULES LABEL integration)
target_compile_definitions(test_suspd_cli PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>")
add_dependencies(test_suspd_cli suspd)
suspftc_unit_test(test_observer_ftc MODULES estimation sim)
# The supervisor's safe degraded mode and saturation rule, end to end through the Simulation.
suspftc_unit_test(test_safe_mode MODULES estimation sim)
target_link_libraries(test_safe_mode PRIVATE fmt::fmt)
suspftc_unit_test(test_faults MODULES faults sim)
suspftc_unit_test(test_actuator_faults MODULES faults sim)
suspftc_unit_test(test_force_allocation MODULES control)
suspftc_unit_test(test_fuzz_regressions MODULES dds)
target_link_libraries(test_fuzz_regressions PRIVATE suspftc_idl)
# The wire conversion of every topic (it tests the wire: it links the generated types).
suspftc_unit_test(test_messages MODULES dds)
target_link_libraries(test_messages PRIVATE suspftc_idl)
# World control without DDS; the daemon's pacing and controller arbiter without DDS.
suspftc_unit_test(test_world MODULES service)
# The one fault path: the clear rule, the events, the timeline and the commands alike.
suspftc_unit_test(test_fault_bank MODULES sim service)
# The server's units: suspd_core links the domain library (suspftc_common) itself.
suspftc_unit_test(test_pacing MODULES)
target_link_libraries(test_pacing PRIVATE suspd_core)
suspftc_unit_test(test_arbiter MODULES)
target_link_libraries(test_arbiter PRIVATE suspd_core)
# The vehicle's command intake through an in-memory port: acks, batches, roles, no DDS.
suspftc_unit_test(test_vehicle_node MODULES)
target_link_libraries(test_vehicle_node PRIVATE suspd_core)
suspftc_unit_test(test_simulation MODULES sim)
target_link_libraries(test_simulation PRIVATE fmt::fmt)
suspftc_unit_test(test_fault_detector MODULES estimation sim)
target_link_libraries(test_fault_detector PRIVATE fmt::fmt)
suspftc_unit_test(test_fault_detector_robust MODULES estimation sim)
# The criticality plot (scripts/campaign_plot.py) of 1 x 1 up to 15 x 7 matrices, one panel and
# two: no label box overlaps another or another panel (Debian's matplotlib).
add_test(NAME campaign_plot_layout
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_campaign_plot.py)
set_tests_properties(campaign_plot_layout PROPERTIES LABELS unit TIMEOUT 120)
suspftc_unit_test(test_tyre MODULES model sim)
