# Run by `cmake --install` (packaging/install.cmake): the systemd units and their settings,
# with the package's paths replaced by the install prefix's. CMAKE_INSTALL_PREFIX is the one of
# this install (--prefix), not the configured one.
set(prefix "${CMAKE_INSTALL_PREFIX}")
if(prefix STREQUAL "/usr")
  set(etc "/etc")
else()
  set(etc "${prefix}/etc")
endif()
file(REMOVE_RECURSE "${SUSPFTC_STAGE}")
file(MAKE_DIRECTORY "${SUSPFTC_STAGE}/units" "${SUSPFTC_STAGE}/etc")
foreach(unit suspd.service suspd@.service)
  file(READ "${SUSPFTC_SOURCE_DIR}/docs/${unit}" text)
  string(REPLACE "/usr/bin/" "${prefix}/bin/" text "${text}")
  string(REPLACE "/usr/share/" "${prefix}/share/" text "${text}")
  string(REPLACE "/etc/suspftc/" "${etc}/suspftc/" text "${text}")
  file(WRITE "${SUSPFTC_STAGE}/units/${unit}" "${text}")
endforeach()
foreach(conf suspd.toml car1.toml iso-fleet.toml)
  file(READ "${SUSPFTC_SOURCE_DIR}/packaging/${conf}" text)
  string(REPLACE "@SUSPFTC_DATADIR@" "${prefix}/share/suspftc" text "${text}")
  file(WRITE "${SUSPFTC_STAGE}/etc/${conf}" "${text}")
endforeach()
# The DDS configuration of the units: loopback only, until it is edited for the network.
file(COPY_FILE "${SUSPFTC_SOURCE_DIR}/scripts/dds-loopback.xml" "${SUSPFTC_STAGE}/etc/cyclonedds.xml")
file(INSTALL "${SUSPFTC_STAGE}/units/suspd.service" "${SUSPFTC_STAGE}/units/suspd@.service"
     DESTINATION "${prefix}/lib/systemd/system")
file(INSTALL "${SUSPFTC_STAGE}/etc/suspd.toml" "${SUSPFTC_STAGE}/etc/car1.toml"
     "${SUSPFTC_STAGE}/etc/iso-fleet.toml" "${SUSPFTC_STAGE}/etc/cyclonedds.xml"
     DESTINATION "${etc}/suspftc")
