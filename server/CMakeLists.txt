add_executable(suspd suspd_main.cpp vehicle_node.cpp state_publisher.cpp realtime_priority.cpp)
target_link_libraries(suspd PRIVATE suspftc_dds suspftc_common CLI11::CLI11 spdlog::spdlog Threads::Threads
                            suspftc_warnings)
