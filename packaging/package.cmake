# `cpack -G DEB` in the build folder: suspftc_<version>_<arch>.deb (docs/install.md). Its
# dependencies are computed by dpkg-shlibdeps from what the programs link (libddsc0debian,
# libsundials-*, libyaml-cpp, libmatio, libcivetweb, ...), so they follow the build.
set(CPACK_PACKAGE_NAME suspftc)
set(CPACK_PACKAGE_VENDOR "suspftc")
set(CPACK_PACKAGE_CONTACT "suspftc maintainers <suspftc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "sensor fault-tolerant active suspension simulation service over DDS")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "suspd serves full-car active suspension simulations (with sensor and actuator faults and\n"
       "their tolerant control) over Cyclone DDS; susp drives and watches them; suspsim runs\n"
       "scenarios and fault campaigns offline. With systemd units (suspd.service, suspd@.service),\n"
       "manual pages, the manual and a bash completion.")
# The version of the package from the build's git describe (v0.1.0-12-gabc -> 0.1.0+12.gabc),
# the project version outside a git checkout.
execute_process(COMMAND git describe --tags --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE _describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                RESULT_VARIABLE _rc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
if(_rc EQUAL 0 AND _describe MATCHES "^v?([0-9][0-9.]*)-([0-9]+)-g([0-9a-f]+)(-dirty)?$")
  set(CPACK_PACKAGE_VERSION "${CMAKE_MATCH_1}+${CMAKE_MATCH_2}.g${CMAKE_MATCH_3}")
elseif(_rc EQUAL 0 AND _describe MATCHES "^[0-9a-f]+(-dirty)?$")
  # No tag yet: the project version and the commit.
  string(REGEX REPLACE "-dirty$" "" _commit "${_describe}")
  set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}+g${_commit}")
endif()
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# Install with DESTDIR and the prefix /usr (not the build's CMAKE_INSTALL_PREFIX), so that the
# units' settings go to /etc/suspftc (packaging/install_units.cmake).
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# What the programs run that they do not link: the criticality plot of a campaign.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib, python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cyclonedds-tools")
# The settings in /etc are the administrator's (conffiles: an upgrade asks before replacing an
# edited one); the maintainer scripts reload systemd's units.
set(_control ${CMAKE_BINARY_DIR}/debian-control)
file(MAKE_DIRECTORY ${_control})
file(WRITE ${_control}/conffiles
     "/etc/suspftc/suspd.toml\n/etc/suspftc/car1.toml\n/etc/suspftc/iso-fleet.toml\n"
     "/etc/suspftc/cyclonedds.xml\n")
foreach(script postinst postrm)
  file(WRITE ${_control}/${script}
       "#!/bin/sh\nset -e\nif [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi\n")
  file(CHMOD ${_control}/${script} PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
       GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endforeach()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${_control}/conffiles;${_control}/postinst;${_control}/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
