# The Python API's tests (docs/python.md): Debian's python3-pytest on python/tests/ against
# the build tree's package, and the examples under examples/python/, each a test of its own.
# suspd is there to compare with: the same columns, numbers, messages and campaign outputs.
set(_suspftc_py_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "SUSPFTC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "SUSPFTC_SUSPD=$<TARGET_FILE:suspd>"
    "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml"
    "MPLBACKEND=Agg")
add_test(NAME python_api
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/tmp
          ${CMAKE_CURRENT_SOURCE_DIR}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python_api PROPERTIES LABELS "python;integration" TIMEOUT 300
                     ENVIRONMENT "${_suspftc_py_env}")

# cmake --install puts a package that Debian's Python imports, with its scenarios.
add_test(NAME python_install
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/install_check.py
          --build ${PROJECT_BINARY_DIR} --prefix ${CMAKE_INSTALL_PREFIX}
          --dir ${SUSPFTC_PYTHON_INSTALL_DIR} --stage ${CMAKE_CURRENT_BINARY_DIR}/stage)
set_tests_properties(python_install PROPERTIES LABELS "python;unit" TIMEOUT 120)

foreach(example fig9_heave_ftc skyhook_vs_cascade campaign_pandas)
  add_test(NAME python_example_${example}
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/python/${example}.py
            --out ${CMAKE_CURRENT_BINARY_DIR}/examples/${example}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_example_${example} PROPERTIES LABELS "python;integration"
                       TIMEOUT 300 ENVIRONMENT "${_suspftc_py_env}")
endforeach()

# The live session starts a realtime suspd of its own (a vehicle id of its own) and talks to it.
add_test(NAME python_example_live_session
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/python/live_session.py
          --start-suspd $<TARGET_FILE:suspd>
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python_example_live_session PROPERTIES LABELS "python;integration"
                     TIMEOUT 120 ENVIRONMENT "${_suspftc_py_env}")

# The benchmark script at a small size, so that it keeps working (its figures: docs/python.md).
add_test(NAME python_bench_smoke
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/bench_python.py --quick)
set_tests_properties(python_bench_smoke PROPERTIES LABELS "python;integration" TIMEOUT 300
                     ENVIRONMENT "${_suspftc_py_env}")
