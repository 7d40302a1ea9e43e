# susp: the thin DDS clients, one subcommand each, built on common/ (suspftc_dds).
# susp web's page is compiled in (a raw string), so the binary serves it with no files
# beside it; CMake re-configures (and so re-generates it) when the page changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/index.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html SUSPFTC_WEB_PAGE)
configure_file(web_page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/web_page.cpp @ONLY)
# susp web's HTTP server (libcivetweb-dev), the client's alone. Found by hand: Debian 12's
# civetweb-config.cmake also imports the civetweb server program, which that package does
# not install, so find_package(civetweb) fails.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(suspftc_civetweb INTERFACE)
target_include_directories(suspftc_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(suspftc_civetweb INTERFACE ${CIVETWEB_LIBRARY})
add_executable(susp susp_main.cpp status_text.cpp commands.cpp record.cpp control.cpp dash.cpp halt.cpp web.cpp discover.cpp
                    ${CMAKE_CURRENT_BINARY_DIR}/web_page.cpp)
target_link_libraries(susp PRIVATE suspftc_dds suspftc_common suspftc_cli CLI11::CLI11 fmt::fmt
                                   suspftc_civetweb Threads::Threads suspftc_warnings)
install(TARGETS susp RUNTIME DESTINATION bin)
