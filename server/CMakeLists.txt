add_executable(suspd suspd_main.cpp)
target_link_libraries(suspd PRIVATE suspftc_common suspftc_idl CLI11::CLI11 spdlog::spdlog suspftc_warnings)
