# The fault campaigns (figures in docs/robustness.md); a bounded slice of each is a test.
# The libFuzzer targets beside them are built by scripts/fuzz.sh, not here.
add_executable(fault_fuzz fault_fuzz.cpp)
target_link_libraries(fault_fuzz PRIVATE suspftc_common CLI11::CLI11 suspftc_warnings)
target_compile_definitions(fault_fuzz PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME fault_fuzz_bounded COMMAND fault_fuzz --sequences 300 --seed 2)
set_tests_properties(fault_fuzz_bounded PROPERTIES LABELS unit TIMEOUT 120)

add_executable(fault_fuzz_live fault_fuzz_live.cpp)
target_link_libraries(fault_fuzz_live PRIVATE suspftc_dds suspftc_common CLI11::CLI11 suspftc_warnings)
target_include_directories(fault_fuzz_live PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(fault_fuzz_live PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>"
                                                   SUSP_PATH="$<TARGET_FILE:susp>"
                                                   SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(fault_fuzz_live suspd susp)
add_test(NAME fault_fuzz_live_bounded COMMAND fault_fuzz_live --sequences 20 --seed 3 --domain 190)
set_tests_properties(fault_fuzz_live_bounded PROPERTIES LABELS integration TIMEOUT 180
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
