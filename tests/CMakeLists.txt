add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(fuzz)
# A Fast DDS client against suspd (built only when Fast DDS is found).
# The Fast DDS client: not in the sanitizer build. Debian's Fast DDS 2.9 itself trips
# AddressSanitizer (a new-delete type mismatch inside the library, in the client process), and
# what these tests check is the wire between two vendors, which the Release suite covers.
if(NOT SUSPFTC_SANITIZE)
  add_subdirectory(interop)
else()
  message(STATUS "Fast DDS interop test: not in the sanitizer build (SUSPFTC_SANITIZE)")
endif()
if(SUSPFTC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# The C++ sources match .clang-format (scripts/check-format.sh names the ones that do not).
add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
set_tests_properties(clang_format PROPERTIES LABELS unit)
# susp web's vendored plotting library is the pinned uPlot: each file's sha256 and the version.
add_test(NAME web_vendor COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${PROJECT_SOURCE_DIR}/client/web -P
                                 ${PROJECT_SOURCE_DIR}/client/web/check-vendor.cmake)
set_tests_properties(web_vendor PROPERTIES LABELS unit)
# Every relative link of the README and the manual names a file (and a heading) that exists.
add_test(NAME doc_links COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/check-links.py)
set_tests_properties(doc_links PROPERTIES LABELS unit)
# The manual builds as a site in strict mode: a broken link, a page in mkdocs.yml's nav that
# does not exist or a link out of docs/ fails it (Debian's mkdocs, scripts/setup.sh).
add_test(NAME docs_site
         COMMAND mkdocs build --strict --quiet --config-file ${PROJECT_SOURCE_DIR}/mkdocs.yml
                 --site-dir ${CMAKE_BINARY_DIR}/site)
set_tests_properties(docs_site PROPERTIES LABELS unit TIMEOUT 120)
# The manual's command-line references are the programs' own --help (scripts/cli_reference.py).
add_test(NAME cli_reference
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/cli_reference.py ${CMAKE_BINARY_DIR} --check)
set_tests_properties(cli_reference PROPERTIES LABELS unit TIMEOUT 120)
# --version on each program: "<program> <git describe of its build>" on stdout, exit 0
# (tests/install/version_flag.sh).
add_test(NAME version_flag COMMAND ${PROJECT_SOURCE_DIR}/tests/install/version_flag.sh
                                  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/common/generated/suspftc_version.hpp
                                  $<TARGET_FILE:suspd> $<TARGET_FILE:susp> $<TARGET_FILE:suspsim>)
set_tests_properties(version_flag PROPERTIES LABELS unit TIMEOUT 30)
# The install into a temporary root and the .deb (tests/install/test_install.sh): the installed
# programs, settings, man pages, completion and units, checked with systemd-analyze. Domain 218.
add_test(NAME install_tree COMMAND ${PROJECT_SOURCE_DIR}/tests/install/test_install.sh ${CMAKE_BINARY_DIR} 218)
set_tests_properties(install_tree PROPERTIES LABELS integration TIMEOUT 600)
