# The Python API (docs/python.md): the package `suspftc`, a compiled core (_core, pybind11)
# under pure-Python modules. The core links the domain library only: scenarios, the loop, the
# recorders' column mapping, world control and the campaign engine, no DDS; the live client
# (_live) is apart.
#
# Build tree: build/python/suspftc/ is the package (PYTHONPATH=build/python), its scenarios
# read from the source tree. `cmake --install` puts it where Debian's Python finds it, with the
# shipped scenarios inside it (suspftc/data/scenarios).
pybind11_add_module(suspftc_python MODULE src/module.cpp src/convert.cpp src/commands.cpp
                    src/run.cpp src/simulation.cpp src/campaign.cpp)
set_target_properties(suspftc_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/suspftc)
target_link_libraries(suspftc_python PRIVATE
  suspftc_sim suspftc_config suspftc_io suspftc_service suspftc_campaign suspftc_util fmt::fmt
  suspftc_warnings)

# The live client (suspftc.Client): a module of its own, the only one that links DDS, so that
# the offline parts above stay free of it.
pybind11_add_module(suspftc_python_live MODULE src/live.cpp src/convert.cpp src/commands.cpp)
set_target_properties(suspftc_python_live PROPERTIES
  OUTPUT_NAME _live
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/suspftc)
target_link_libraries(suspftc_python_live PRIVATE
  suspftc_dds suspftc_service suspftc_io suspftc_util fmt::fmt suspftc_warnings)

# The pure-Python part, copied into the build tree's package (configure_file: an edit of one
# of them configures again at the next build).
file(GLOB _suspftc_py_files CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/suspftc/*.py ${CMAKE_CURRENT_SOURCE_DIR}/suspftc/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/suspftc/py.typed)
foreach(f IN LISTS _suspftc_py_files)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/suspftc/${name} COPYONLY)
endforeach()
# Where the build tree's package finds the shipped scenarios (not installed).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/suspftc/_build_tree.py
     "# Written by python/CMakeLists.txt: the build tree's package reads the source tree's\n"
     "# scenarios. Not installed (an installed package has its own copy).\n"
     "SCENARIOS_DIR = \"${PROJECT_SOURCE_DIR}/scenarios\"\n")

# Debian's Python looks in /usr/lib/python3/dist-packages for a prefix of /usr (the system's
# packages) and in /usr/local/lib/python3.X/dist-packages for /usr/local, cmake's default.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_suspftc_py_dir lib/python3/dist-packages)
else()
  set(_suspftc_py_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
set(SUSPFTC_PYTHON_INSTALL_DIR ${_suspftc_py_dir} CACHE STRING
    "where cmake --install puts the Python package, relative to the prefix")
install(TARGETS suspftc_python suspftc_python_live LIBRARY DESTINATION ${SUSPFTC_PYTHON_INSTALL_DIR}/suspftc
        COMPONENT python)
install(FILES ${_suspftc_py_files} DESTINATION ${SUSPFTC_PYTHON_INSTALL_DIR}/suspftc
        COMPONENT python)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/
        DESTINATION ${SUSPFTC_PYTHON_INSTALL_DIR}/suspftc/data/scenarios COMPONENT python)

if(SUSPFTC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
