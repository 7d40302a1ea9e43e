# The domain library. Physics (model/), control (control/) and configuration know nothing
# of DDS or SUNDIALS; only integrate/ (CVODE) touches SUNDIALS.
add_library(suspftc_common STATIC
  src/util/require.cpp
  src/util/names.cpp
  src/util/sample_time.cpp
  src/model/parameters.cpp
  src/model/plant.cpp
  src/model/road.cpp
  src/control/controller.cpp
  src/control/smc_cascade.cpp
  src/sim/simulation.cpp
  src/integrate/integrator.cpp
  src/integrate/explicit_rk.cpp
  src/integrate/cvode_integrator.cpp
  src/io/csv_recorder.cpp
  src/config/scenario_loader.cpp
  src/faults/sensors.cpp
  src/faults/fault_model.cpp
  src/estimation/heave_observer.cpp
  src/estimation/ftc_supervisor.cpp
  src/service/world.cpp
  src/campaign/spec.cpp
  src/campaign/rows.cpp
  src/campaign/runner.cpp
  src/campaign/summary.cpp
)
target_include_directories(suspftc_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Private headers beside their sources (src/config/schema_reader.hpp, read by campaign/ too).
target_include_directories(suspftc_common PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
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
add_library(suspftc_dds STATIC src/dds/endpoints.cpp src/dds/messages.cpp src/dds/client.cpp
                               src/dds/server.cpp)
target_include_directories(suspftc_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(suspftc_dds PUBLIC suspftc_common CycloneDDS::ddsc
                                  PRIVATE suspftc_idl suspftc_warnings)
