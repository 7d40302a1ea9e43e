# Writes a header defining SUSPFTC_CODE_VERSION: `git describe` of the source tree, or the
# project version when it is not a git checkout. Run at every build (common/CMakeLists.txt);
# the header is rewritten only when the version changed, so that nothing else rebuilds.
execute_process(
  COMMAND git describe --tags --always --dirty
  WORKING_DIRECTORY "${SRC}"
  OUTPUT_VARIABLE version
  OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR version STREQUAL "")
  set(version "${FALLBACK}")
endif()
set(text "#pragma once\n#define SUSPFTC_CODE_VERSION \"${version}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
