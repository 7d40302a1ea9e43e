find_package(benchmark REQUIRED)
add_executable(bench_suspftc bench_suspftc.cpp)
target_link_libraries(bench_suspftc PRIVATE suspftc_common benchmark::benchmark suspftc_warnings)
target_compile_definitions(bench_suspftc PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The service benchmark: the real daemon over loopback DDS (figures in docs/performance.md).
add_executable(bench_service bench_service.cpp)
target_link_libraries(bench_service PRIVATE suspftc_dds suspftc_warnings)
target_compile_definitions(bench_service PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>" SUSP_PATH="$<TARGET_FILE:susp>"
                                                 SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_service suspd susp)


# The work-precision study of the integrators (docs/performance.md; docs/work-precision.png).
add_executable(work_precision work_precision.cpp)
target_link_libraries(work_precision PRIVATE suspftc_common suspftc_warnings)
target_compile_definitions(work_precision PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The fault detector against a model that is not the car (docs/fdi-robust.md).
add_executable(fdi_robustness fdi_robustness.cpp)
target_link_libraries(fdi_robustness PRIVATE suspftc_common suspftc_warnings)
target_compile_definitions(fdi_robustness PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
