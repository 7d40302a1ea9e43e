# susp: the thin DDS clients, one subcommand each, built on common/ (suspftc_dds).
add_executable(susp susp_main.cpp commands.cpp record.cpp control.cpp dash.cpp halt.cpp)
target_link_libraries(susp PRIVATE suspftc_dds suspftc_common suspftc_cli CLI11::CLI11 fmt::fmt suspftc_warnings)
