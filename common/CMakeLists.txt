# The domain library. Physics (model/), control (control/) and configuration know nothing
# of DDS or SUNDIALS; only integrate/ (CVODE) touches SUNDIALS.
add_library(suspftc_common STATIC
  src/parameters.cpp
  src/plant.cpp
  src/road.cpp
  src/controller.cpp
  src/smc_cascade.cpp
  src/simulation.cpp
  src/cvode_integrator.cpp
  src/csv_recorder.cpp
  src/scenario_loader.cpp
  src/sensors.cpp
  src/fault_model.cpp
  src/heave_observer.cpp
  src/ftc_supervisor.cpp
)
target_include_directories(suspftc_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(suspftc_common
  PUBLIC Eigen3::Eigen fmt::fmt
  PRIVATE suspftc_warnings yaml-cpp SUNDIALS::cvode SUNDIALS::nvecserial
          SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
