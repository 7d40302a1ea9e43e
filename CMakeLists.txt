cmake_minimum_required(VERSION 3.25)
# C as well as C++: idlc emits C sources for the DDS types.
project(suspftc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(SUSPFTC_BUILD_TESTS "Build unit/integration tests" ON)
option(SUSPFTC_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(SUSPFTC_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SUSPFTC_SANITIZE)
  # Whole-program, so that the plant, the integrator callbacks and the DDS layer are all checked.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12's -Wmaybe-uninitialized misfires inside libstdc++ (std::regex, std::function) under
  # ASan instrumentation; the Release build keeps the warning.
  add_compile_options(-Wno-maybe-uninitialized)
endif()

# Results are bit-reproducible from a run's parameters (docs/campaigns.md) and the fast paths of
# the loop are exact replays of the paths they replace: that needs each a*b+c rounded twice,
# as written. GCC's default for C++ (-ffp-contract=fast) would fuse them wherever the target has
# FMA (aarch64, or x86-64 built with -march=...), differently in different inlined copies.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(CycloneDDS REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # DDS Security: the dds module checks its files

# The Python API (python/, docs/python.md): a pybind11 module over the domain library, built
# for Debian's /usr/bin/python3 (the Python the project's scripts use), on when Debian's
# pybind11-dev and python3-dev are found.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
# AUTO (the default) builds it when both are found, and decides again at every configuration,
# so that installing them later and configuring again is enough; ON requires them; OFF skips it.
set(SUSPFTC_BUILD_PYTHON AUTO CACHE STRING
    "Build the Python API (python/; needs pybind11-dev, python3-dev): AUTO, ON or OFF")
set_property(CACHE SUSPFTC_BUILD_PYTHON PROPERTY STRINGS AUTO ON OFF)
set(_suspftc_python_found OFF)
if(pybind11_FOUND AND Python_Development.Module_FOUND)
  set(_suspftc_python_found ON)
endif()
if(SUSPFTC_BUILD_PYTHON STREQUAL "AUTO" AND SUSPFTC_SANITIZE)
  # An ASan-instrumented module cannot load into Debian's uninstrumented interpreter (the ASan
  # runtime must come first): the sanitizer build checks the C++ without the Python API.
  set(_suspftc_python OFF)
elseif(SUSPFTC_BUILD_PYTHON STREQUAL "AUTO")
  set(_suspftc_python ${_suspftc_python_found})
elseif(SUSPFTC_BUILD_PYTHON)
  if(NOT _suspftc_python_found)
    message(FATAL_ERROR "SUSPFTC_BUILD_PYTHON is ON but pybind11 or Python's headers were not "
                        "found: apt-get install pybind11-dev python3-dev, or -DSUSPFTC_BUILD_PYTHON=OFF")
  endif()
  set(_suspftc_python ON)
else()
  set(_suspftc_python OFF)
endif()
if(_suspftc_python)
  # The module is a shared object that links the static module libraries: they are compiled
  # position-independent. -fno-semantic-interposition keeps the calls inside a library as
  # direct (and inlinable) as in the executables' PIE code.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-semantic-interposition>)
  message(STATUS "Python API: built for ${Python_EXECUTABLE} (Python ${Python_VERSION})")
elseif(SUSPFTC_BUILD_PYTHON STREQUAL "AUTO" AND SUSPFTC_SANITIZE)
  message(STATUS "Python API: not built in the sanitizer build (SUSPFTC_SANITIZE)")
elseif(SUSPFTC_BUILD_PYTHON STREQUAL "AUTO")
  message(STATUS "Python API: not built (pybind11 or Python's headers not found: apt-get install "
                 "pybind11-dev python3-dev, then configure again)")
else()
  message(STATUS "Python API: not built (SUSPFTC_BUILD_PYTHON=OFF)")
endif()

# Warnings for our own targets only (generated idlc C code is left alone).
add_library(suspftc_warnings INTERFACE)
target_compile_options(suspftc_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(client)

if(SUSPFTC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(_suspftc_python)
  add_subdirectory(python)
endif()

# Install rules and the Debian package (docs/install.md).
include(packaging/install.cmake)
include(packaging/package.cmake)

# Which module may depend on which (docs/architecture.md): checked on the finished target graph.
include(cmake/layering.cmake)
suspftc_check_layering()
