find_package(benchmark REQUIRED)
add_executable(bench_suspftc bench_suspftc.cpp)
target_link_libraries(bench_suspftc PRIVATE suspftc_common benchmark::benchmark suspftc_warnings)
target_compile_definitions(bench_suspftc PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
