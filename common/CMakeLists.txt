# The domain library, one static library per module: common/include/suspftc/<module>/ holds a
# module's headers, common/src/<module>/ its sources and private headers, and suspftc_<module>
# builds them. A dependency is PUBLIC when the module's headers include the other module,
# PRIVATE when only its sources do. The graph states the architecture, and
# cmake/layering.cmake refuses a configuration that breaks it: physics (model), control,
# faults, estimation and util reach neither DDS nor SUNDIALS; only integrate links SUNDIALS,
# privately; only dds links Cyclone and the generated wire types.
set(SUSPFTC_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)

# suspftc_module(<module> [SOURCES ...] [PUBLIC ...] [PRIVATE ...]); without sources the
# module is headers only (an INTERFACE library).
function(suspftc_module module)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;PUBLIC;PRIVATE")
  if(arg_SOURCES)
    add_library(suspftc_${module} STATIC ${arg_SOURCES})
    target_include_directories(suspftc_${module} PUBLIC ${SUSPFTC_INCLUDE_DIR})
    target_link_libraries(suspftc_${module} PUBLIC ${arg_PUBLIC}
                                            PRIVATE ${arg_PRIVATE} suspftc_warnings)
  else()
    add_library(suspftc_${module} INTERFACE)
    target_include_directories(suspftc_${module} INTERFACE ${SUSPFTC_INCLUDE_DIR})
    target_link_libraries(suspftc_${module} INTERFACE ${arg_PUBLIC})
  endif()
  set_property(GLOBAL APPEND PROPERTY SUSPFTC_MODULES ${module})
endfunction()

suspftc_module(util
  SOURCES src/util/require.cpp src/util/names.cpp src/util/sample_time.cpp src/util/json.cpp
          src/util/log_text.cpp src/util/scheduler.cpp
  PRIVATE fmt::fmt)
suspftc_module(model
  SOURCES src/model/parameters.cpp src/model/plant.cpp src/model/road.cpp
          src/model/road_iso8608.cpp
  PUBLIC Eigen3::Eigen
  PRIVATE suspftc_util fmt::fmt)
suspftc_module(faults
  SOURCES src/faults/sensors.cpp src/faults/fault_model.cpp src/faults/actuator_faults.cpp
          src/faults/sensor_noise.cpp
  PUBLIC suspftc_model
  PRIVATE suspftc_util fmt::fmt)
suspftc_module(control
  SOURCES src/control/controller.cpp src/control/smc_cascade.cpp src/control/force_allocation.cpp
  PUBLIC suspftc_model
  PRIVATE suspftc_util fmt::fmt)
suspftc_module(estimation
  SOURCES src/estimation/heave_observer.cpp src/estimation/ftc_supervisor.cpp
          src/estimation/fault_detector.cpp
          src/estimation/fault_isolation.cpp
  PUBLIC suspftc_model suspftc_faults
  PRIVATE suspftc_control suspftc_util fmt::fmt)  # control: sat()
# The integrator seam (integrate/integrator.hpp): the interface the loop advances the plant
# through and the solver options a scenario holds. Plain C++, like the physics.
suspftc_module(integrate
  SOURCES src/integrate/integrator.cpp
  PUBLIC suspftc_model
  PRIVATE suspftc_util fmt::fmt)
# The methods behind the seam: the explicit pairs, CVODE, and make_integrator that picks one.
# The only module that compiles against SUNDIALS, privately.
suspftc_module(solvers
  SOURCES src/solvers/make_integrator.cpp src/solvers/explicit_rk.cpp
          src/solvers/cvode_integrator.cpp
  PUBLIC suspftc_integrate
  PRIVATE suspftc_util fmt::fmt SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
          SUNDIALS::sunlinsoldense)
# A scenario (config/scenario.hpp: plain data and its one check, validate) and the scenario
# files that fill it. yaml-cpp stays private: config/schema_reader.hpp, the one header that
# includes it, is for the modules that read YAML and link yaml-cpp themselves. No SUNDIALS: a
# scenario holds solver options, not a solver.
suspftc_module(config
  SOURCES src/config/scenario.cpp src/config/scenario_loader.cpp src/config/sections.cpp
          src/config/timeline.cpp
  PUBLIC suspftc_model suspftc_control suspftc_faults suspftc_estimation suspftc_integrate
  PRIVATE suspftc_util yaml-cpp fmt::fmt)
suspftc_module(sim
  SOURCES src/sim/simulation.cpp src/sim/fault_bank.cpp src/sim/run_stats.cpp
  PUBLIC suspftc_config suspftc_model suspftc_control suspftc_faults suspftc_estimation
         suspftc_integrate
  PRIVATE suspftc_solvers suspftc_util fmt::fmt)
# Recordings: CSV, and MAT 7.3 files through libmatio (and the HDF5 it writes them with),
# both private: the headers say nothing of either library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)  # GLOBAL: tests read the files back
find_package(ZLIB REQUIRED)  # MAT 5: which variables compression pays for
suspftc_module(io
  SOURCES src/io/recorder.cpp src/io/csv_recorder.cpp src/io/mat_recorder.cpp src/io/mat5_file.cpp
          src/io/mat73_file.cpp
          src/io/recorder_decorators.cpp
  PUBLIC suspftc_sim
  PRIVATE suspftc_util fmt::fmt PkgConfig::MATIO ZLIB::ZLIB)
# The code version a MAT file's meta records: the campaign's header, below.
target_include_directories(suspftc_io PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# World control: commands, live faults, the status; no DDS.
suspftc_module(service
  SOURCES src/service/world.cpp src/service/status.cpp
  PUBLIC suspftc_sim suspftc_util
  PRIVATE fmt::fmt)
suspftc_module(campaign
  SOURCES src/campaign/spec.cpp src/campaign/spec_reader.cpp src/campaign/grid_reader.cpp
          src/campaign/expansion.cpp
          src/campaign/rows.cpp src/campaign/runner.cpp src/campaign/compare.cpp
          src/campaign/summary.cpp src/campaign/summary_detection.cpp
  PUBLIC suspftc_config suspftc_faults suspftc_sim
  PRIVATE suspftc_util yaml-cpp fmt::fmt Threads::Threads)
# The code version a campaign records (campaign.json): git describe at build time.
set(SUSPFTC_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/suspftc_version.hpp)
add_custom_target(suspftc_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SUSPFTC_VERSION_HEADER}
          -DFALLBACK=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${SUSPFTC_VERSION_HEADER}
  VERBATIM)
add_dependencies(suspftc_campaign suspftc_version)
add_dependencies(suspftc_io suspftc_version)
target_include_directories(suspftc_campaign PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The DDS layer: RAII owners of Cyclone entities, QoS, the message <-> domain conversion, and
# the server's and the clients' ends in domain types. Only this library sees the generated
# types: suspftc_idl is private, so the server and the clients cannot include suspftc.h (a
# test of the wire links suspftc_idl itself).
# OpenSSL (private): checking the DDS Security files before a participant joins, and the
# identity behind an authenticated participant's GUID (src/dds/security.cpp).
suspftc_module(dds
  SOURCES src/dds/endpoints.cpp src/dds/messages.cpp src/dds/command_messages.cpp
          src/dds/client.cpp src/dds/server.cpp src/dds/server_port.cpp
          src/dds/security.cpp src/dds/log_sink.cpp
  PUBLIC suspftc_service CycloneDDS::ddsc
  PRIVATE suspftc_idl suspftc_util fmt::fmt Threads::Threads OpenSSL::Crypto)

# The command-line conventions suspd and susp share (CLI11), headers only.
suspftc_module(cli PUBLIC CLI11::CLI11)

# Everything but the DDS layer, for the server, the clients and the tests to link in one word
# (with fmt and threads, which they had from the single library this replaces).
add_library(suspftc_common INTERFACE)
target_link_libraries(suspftc_common INTERFACE
  suspftc_util suspftc_model suspftc_faults suspftc_control suspftc_estimation suspftc_integrate
  suspftc_solvers suspftc_sim suspftc_config suspftc_io suspftc_service suspftc_campaign fmt::fmt Threads::Threads)
