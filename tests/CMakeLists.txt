add_subdirectory(unit)
if(SUSPFTC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
