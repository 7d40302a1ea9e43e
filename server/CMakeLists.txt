add_executable(suspd suspd_main.cpp vehicle_node.cpp state_publisher.cpp realtime_priority.cpp)
target_link_libraries(suspd PRIVATE suspftc_dds suspftc_common CLI11::CLI11 spdlog::spdlog Threads::Threads
                            suspftc_warnings)
# suspd runs scripts/campaign_plot.py from the source tree after a campaign (criticality.png).
target_compile_definitions(suspd PRIVATE SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
