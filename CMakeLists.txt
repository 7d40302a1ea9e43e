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

# Install rules and the Debian package (docs/install.md).
include(packaging/install.cmake)
include(packaging/package.cmake)

# Which module may depend on which (docs/architecture.md): checked on the finished target graph.
include(cmake/layering.cmake)
suspftc_check_layering()
