add_executable(suspd suspd_main.cpp vehicle_node.cpp)
target_link_libraries(suspd PRIVATE suspftc_dds suspftc_common CLI11::CLI11 spdlog::spdlog suspftc_warnings)
