# The daemon's units without DDS (pacing, arbiter, state writer thread) are a library of
# their own, so that the unit tests link them without the daemon.
add_library(suspd_core STATIC pacing.cpp arbiter.cpp state_publisher.cpp stall_watch.cpp)
target_include_directories(suspd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(suspd_core PUBLIC suspftc_common Threads::Threads PRIVATE suspftc_warnings)
add_executable(suspd suspd_main.cpp vehicle_node.cpp command_intake.cpp external_control.cpp
                     rejection_log.cpp
                     realtime_priority.cpp)
target_link_libraries(suspd PRIVATE suspd_core suspftc_dds suspftc_common suspftc_cli CLI11::CLI11 spdlog::spdlog Threads::Threads
                            suspftc_warnings)
# suspd runs scripts/campaign_plot.py from the source tree after a campaign (criticality.png).
target_compile_definitions(suspd PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
