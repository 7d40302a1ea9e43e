add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(fuzz)
if(SUSPFTC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# The C++ sources match .clang-format (scripts/check-format.sh names the ones that do not).
add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
set_tests_properties(clang_format PROPERTIES LABELS unit)
