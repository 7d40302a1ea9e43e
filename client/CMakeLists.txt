# susp: the thin DDS clients, one subcommand each, built on common/ (suspftc_dds).
# susp web's page is compiled in (a raw string), so the binary serves it with no files
# beside it; CMake re-configures (and so re-generates it) when the page changes.
# The page embeds its plotting library, uPlot, vendored in web/vendor/uplot (checked against
# its pinned version's sha256 first): inline, so the page loads nothing from elsewhere.
set(web_vendor ${CMAKE_CURRENT_SOURCE_DIR}/web/vendor/uplot)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/index.html
             web/package.json web/package-lock.json ${web_vendor}/SHA256SUMS
             ${web_vendor}/uPlot.iife.min.js ${web_vendor}/uPlot.min.css ${web_vendor}/LICENSE)
set(WEB_DIR ${CMAKE_CURRENT_SOURCE_DIR}/web)
include(${CMAKE_CURRENT_SOURCE_DIR}/web/check-vendor.cmake)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html SUSPFTC_WEB_PAGE)
file(READ ${web_vendor}/uPlot.iife.min.js uplot_js)
file(READ ${web_vendor}/uPlot.min.css uplot_css)
string(REPLACE "/*SUSP_UPLOT_JS*/" "${uplot_js}" SUSPFTC_WEB_PAGE "${SUSPFTC_WEB_PAGE}")
string(REPLACE "/*SUSP_UPLOT_CSS*/" "${uplot_css}" SUSPFTC_WEB_PAGE "${SUSPFTC_WEB_PAGE}")
configure_file(web_page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/web_page.cpp @ONLY)
# susp web's HTTP server (libcivetweb-dev), the client's alone. Found by hand: Debian 12's
# civetweb-config.cmake also imports the civetweb server program, which that package does
# not install, so find_package(civetweb) fails.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(suspftc_civetweb INTERFACE)
target_include_directories(suspftc_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(suspftc_civetweb INTERFACE ${CIVETWEB_LIBRARY})
add_executable(susp susp_main.cpp status_text.cpp commands.cpp record.cpp control.cpp dash.cpp halt.cpp web.cpp web_hub.cpp discover.cpp
                    ${CMAKE_CURRENT_BINARY_DIR}/web_page.cpp)
target_link_libraries(susp PRIVATE suspftc_dds suspftc_common suspftc_cli CLI11::CLI11 fmt::fmt
                                   suspftc_civetweb Threads::Threads suspftc_warnings)
install(TARGETS susp RUNTIME DESTINATION bin)
