# The domain library. Physics (model/), control (control/) and configuration know nothing
# of DDS or SUNDIALS; only integrate/ (CVODE) touches SUNDIALS.
add_library(suspftc_common STATIC
  src/require.cpp
  src/names.cpp
  src/sample_time.cpp
  src/parameters.cpp
  src/plant.cpp
  src/road.cpp
  src/road_iso8608.cpp
  src/controller.cpp
  src/smc_cascade.cpp
  src/simulation.cpp
  src/integrator.cpp
  src/explicit_rk.cpp
  src/cvode_integrator.cpp
  src/csv_recorder.cpp
  src/scenario_loader.cpp
  src/sensors.cpp
  src/fault_model.cpp
  src/heave_observer.cpp
  src/ftc_supervisor.cpp
  src/fault_detector.cpp
  src/world.cpp
  src/campaign_spec.cpp
  src/campaign_rows.cpp
  src/campaign_runner.cpp
  src/campaign_summary.cpp
)
target_include_directories(suspftc_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The code version a campaign records (campaign.json): git describe at build time.
set(SUSPFTC_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/suspftc_version.hpp)
add_custom_target(suspftc_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SUSPFTC_VERSION_HEADER}
          -DFALLBACK=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${SUSPFTC_VERSION_HEADER}
  VERBATIM)
add_dependencies(suspftc_common suspftc_version)
target_include_directories(suspftc_common PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(suspftc_common
  PUBLIC Eigen3::Eigen fmt::fmt Threads::Threads
  PRIVATE suspftc_warnings yaml-cpp SUNDIALS::cvode SUNDIALS::nvecserial
          SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)

# The DDS layer: RAII owners of Cyclone entities, QoS, the message <-> domain conversion, and
# the server's and the clients' ends in domain types. Only this library sees the generated
# types: suspftc_idl is private, so the server and the clients cannot include suspftc.h (a
# test of the wire links suspftc_idl itself).
add_library(suspftc_dds STATIC src/dds_endpoints.cpp src/dds_messages.cpp src/dds_client.cpp
                               src/dds_server.cpp)
target_include_directories(suspftc_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(suspftc_dds PUBLIC suspftc_common CycloneDDS::ddsc
                                  PRIVATE suspftc_idl suspftc_warnings)
