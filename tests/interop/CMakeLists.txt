# Another vendor's DDS against suspd: a client written with eProsima Fast DDS (Debian 12:
# libfastrtps-dev 2.9, fastddsgen 2.3), its type support generated at build time from the
# project's own idl/suspftc.idl, so that a change of the IDL reaches it as it reaches Cyclone's
# side. Optional: without Fast DDS the rest of the suite builds and runs, and this says so.
include(GoogleTest)
find_package(fastrtps QUIET)
find_program(FASTDDSGEN fastddsgen)
if(NOT fastrtps_FOUND OR NOT FASTDDSGEN)
  set(found_lib "no")
  if(fastrtps_FOUND)
    set(found_lib "${fastrtps_VERSION}")
  endif()
  message(STATUS "Fast DDS interop test: skipped (needs libfastrtps-dev and fastddsgen, "
                 "scripts/setup.sh installs both; found fastrtps: ${found_lib}, "
                 "fastddsgen: ${FASTDDSGEN})")
  return()
endif()
message(STATUS "Fast DDS interop test: fastrtps ${fastrtps_VERSION}, ${FASTDDSGEN}")

set(gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds_gen)
set(idl ${PROJECT_SOURCE_DIR}/idl/suspftc.idl)
set(gen_files ${gen}/suspftc.cxx ${gen}/suspftc.h ${gen}/suspftcPubSubTypes.cxx
              ${gen}/suspftcPubSubTypes.h)
add_custom_command(
  OUTPUT ${gen_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
  # -replace: regenerate over the last run's files; the IDL is the only input.
  COMMAND ${FASTDDSGEN} -replace -d ${gen} ${idl}
  COMMAND ${CMAKE_COMMAND} -DFILE=${gen}/suspftc.cxx -P ${CMAKE_CURRENT_SOURCE_DIR}/fix_fastddsgen.cmake
  DEPENDS ${idl} ${CMAKE_CURRENT_SOURCE_DIR}/fix_fastddsgen.cmake
  COMMENT "fastddsgen: Fast DDS type support from idl/suspftc.idl"
  VERBATIM)
# The generated code is eProsima's, compiled without the project's warnings.
add_library(suspftc_fastdds_types STATIC ${gen}/suspftc.cxx ${gen}/suspftcPubSubTypes.cxx)
target_include_directories(suspftc_fastdds_types SYSTEM PUBLIC ${gen})
target_link_libraries(suspftc_fastdds_types PUBLIC fastrtps fastcdr)

add_executable(suspftc_fastdds_client fastdds_client.cpp)
target_link_libraries(suspftc_fastdds_client PRIVATE suspftc_fastdds_types suspftc_warnings)

# Both directions against the real suspd (Cyclone) as a separate process over loopback: the
# Fast DDS reader counts a 1 s reliable state stream at 1 kHz (1000 of 1000), and its writer's
# fault command is accepted, acknowledged and seen in the state at the acknowledged step.
add_executable(test_fastdds_interop test_fastdds_interop.cpp)
target_link_libraries(test_fastdds_interop PRIVATE GTest::gtest_main Threads::Threads
                                                   suspftc_warnings)
target_include_directories(test_fastdds_interop PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(test_fastdds_interop PRIVATE
  SUSPD_PATH="$<TARGET_FILE:suspd>" FASTDDS_CLIENT_PATH="$<TARGET_FILE:suspftc_fastdds_client>"
  SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FASTDDS_PROFILES="${PROJECT_SOURCE_DIR}/scripts/fastdds-loopback.xml")
add_dependencies(test_fastdds_interop suspd suspftc_fastdds_client)
gtest_discover_tests(test_fastdds_interop DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 120
             ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
