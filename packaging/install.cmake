# What `cmake --install build --prefix P` (and so `cpack -G DEB`, whose prefix is /usr) puts
# where (docs/install.md): the programs (server/ and client/ install them), the scenarios, the
# manual, the systemd units and their settings, man pages made from the programs' own help, and
# a bash completion. Included at the end of the top-level CMakeLists.txt.
include(GNUInstallDirs)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/suspftc/scenarios)
# The manual as it is in docs/ (Markdown and its figures), and the DDS configuration for
# loopback that the manual's examples use.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}
        PATTERN "*.service" EXCLUDE)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/suspftc)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/suspftc-completion.bash
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME susp)
foreach(prog suspd suspsim)
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/suspftc-completion.bash
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME ${prog})
endforeach()

# Man pages: help2man runs each program's --help and --version (the build's git describe).
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(man_dir ${CMAKE_BINARY_DIR}/man)
  set(pages "")
  foreach(prog suspd susp suspsim)
    if(prog STREQUAL "suspd")
      set(what "sensor fault-tolerant active suspension simulation server over DDS")
    elseif(prog STREQUAL "susp")
      set(what "drive a suspftc simulation server over DDS")
    else()
      set(what "suspftc's offline program: runs, campaigns, merges and reports")
    endif()
    # susp and suspsim: each subcommand's --help in a SUBCOMMANDS section (suspd has none).
    set(sub_commands "")
    set(sub_include "")
    if(NOT prog STREQUAL "suspd")
      set(sub_commands COMMAND ${CMAKE_COMMAND} -DPROG=$<TARGET_FILE:${prog}>
                       -DOUT=${man_dir}/${prog}-sub.h2m
                       -P ${PROJECT_SOURCE_DIR}/packaging/man_subcommands.cmake)
      set(sub_include --include ${man_dir}/${prog}-sub.h2m)
    endif()
    add_custom_command(
      OUTPUT ${man_dir}/${prog}.1
      COMMAND ${CMAKE_COMMAND} -E make_directory ${man_dir}
      ${sub_commands}
      # --no-info: there is no Texinfo manual; the SEE ALSO section names the others.
      COMMAND ${HELP2MAN} --no-info --section 1 --name ${what} ${sub_include}
              --include ${PROJECT_SOURCE_DIR}/packaging/man-see-also.h2m
              --output ${man_dir}/${prog}.1 $<TARGET_FILE:${prog}>
      DEPENDS ${prog} ${PROJECT_SOURCE_DIR}/packaging/man-see-also.h2m
              ${PROJECT_SOURCE_DIR}/packaging/man_subcommands.cmake
      COMMENT "help2man: ${prog}.1 from ${prog} --help"
      VERBATIM)
    list(APPEND pages ${man_dir}/${prog}.1)
  endforeach()
  add_custom_target(suspftc_man ALL DEPENDS ${pages})
  install(FILES ${pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "man pages: skipped (help2man not found; scripts/setup.sh installs it)")
endif()

# The units and their settings. The files in the source name the package's paths (/usr/bin,
# /usr/share, /etc/suspftc); installed under another prefix they name that prefix's, so that
# an install into a temporary root is complete and verifiable. Configuration goes to /etc for
# the prefix /usr (the package), to PREFIX/etc otherwise.
install(CODE "
  set(SUSPFTC_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(SUSPFTC_STAGE \"${CMAKE_BINARY_DIR}/install-stage\")
  include(\"${PROJECT_SOURCE_DIR}/packaging/install_units.cmake\")")
