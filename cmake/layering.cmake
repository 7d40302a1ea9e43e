# The architecture as a configure-time check (called at the end of the top-level
# CMakeLists.txt, once every target exists). It walks the link libraries of the module targets
# that common/CMakeLists.txt declares (suspftc_module) and stops the configuration with
# FATAL_ERROR, naming the chain of targets, when
#   - a module other than dds reaches Cyclone DDS or the generated wire types (suspftc_idl),
#   - model, control, faults, estimation, integrate, config or util reach SUNDIALS, even only
#     as what their consumers link,
#   - a module other than solvers compiles against SUNDIALS (links it, or reaches it as a
#     usage requirement rather than privately through solvers),
#   - a module other than io compiles against libmatio or HDF5 (the MAT recordings: io links
#     them privately),
#   - the module targets link each other in a cycle,
#   - a module's header includes a module its target does not reach publicly, or a module's
#     source one its target does not link: the include paths are shared, so the build would not
#     catch it otherwise. Cyclone's and the wire types' headers belong to dds, SUNDIALS's to
#     solvers' sources,
#   - anything but the susp client reaches civetweb (susp web's HTTP server): no module and
#     not suspd, and no header or source of common/ includes it,
#   - a file includes yaml-cpp, or config's schema reader (the one header that includes it),
#     and its module does not link yaml-cpp itself (config and campaign do, privately), or a
#     header other than the schema reader includes either: yaml-cpp stays out of the headers
#     that the library's users compile,
#   - a data header (SUSPFTC_DATA_HEADERS: the ground floor, plain types that name a sample, a
#     fault, a status or a command) includes anything but util and other data headers, or a
#     header that only names such types (SUSPFTC_DATA_USERS: the recorders, the wire, the
#     state publisher) includes a behaviour header: a recorder names a sample without the loop
#     that makes it, a command a fault without the fault model,
#   - a unit test (suspftc_unit_test, tests/unit/CMakeLists.txt) links suspftc_common, or its
#     source, or a header of tests/ that the source includes by a quoted path, includes a module
#     (suspftc/<m>/..., or a private header under common/src/<m>/) that its target does not
#     reach through the modules it lists and their links, public or private: a test stands on
#     its module alone, and the shared include path would hide a module it forgot to link.

set(SUSPFTC_NO_DDS util model faults control estimation integrate sim config io service campaign
                   cli)
set(SUSPFTC_NO_SUNDIALS util model faults control estimation integrate config cli)
set(SUSPFTC_DDS_PATTERN "cyclonedds|ddsc|suspftc_idl|suspftc_dds")
set(SUSPFTC_SUNDIALS_PATTERN "sundials")
set(SUSPFTC_MATIO_PATTERN "(^|::|/lib)matio|hdf5")  # not estimation
set(SUSPFTC_CIVETWEB_PATTERN "civetweb")
# The ground floor, as the include names them (suspftc/<name>), and the headers, relative to the
# source tree, that include only it, util and headers of their own module in this list.
set(SUSPFTC_DATA_HEADERS model/state.hpp model/parameters.hpp faults/sensors.hpp
                         faults/fault_spec.hpp control/mode.hpp estimation/status.hpp
                         sim/sample.hpp service/commands.hpp service/status.hpp)
set(SUSPFTC_DATA_USERS common/include/suspftc/io/*.hpp common/include/suspftc/dds/*.hpp
                       server/state_publisher.hpp)

# The items a target links, as written, without CMake's directory markers (::@...). A headers
# only (INTERFACE) library links nothing itself: its LINK_LIBRARIES are its interface's.
function(_suspftc_items target property out)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY" AND property STREQUAL "LINK_LIBRARIES")
    set(property INTERFACE_LINK_LIBRARIES)
  endif()
  get_target_property(items ${target} ${property})
  set(kept "")
  foreach(item IN LISTS items)
    if(item AND NOT item MATCHES "^::@" AND NOT item MATCHES "-NOTFOUND$")
      list(APPEND kept "${item}")
    endif()
  endforeach()
  set(${out} "${kept}" PARENT_SCOPE)
endfunction()

# What `target` reaches through its link libraries: every item, each with the chain that leads
# there ("a -> b -> c"). ALL follows every edge, also a static library's private dependencies
# (they appear in its link interface as $<LINK_ONLY:...>, linked into whatever links it);
# USAGE follows only the edges the target compiles against (its own libraries, then the
# PUBLIC / INTERFACE ones of each); INTERFACE only what its consumers compile against (its
# PUBLIC libraries and theirs). Sets <out>_items and, for the item at index n, <out>_via_n.
function(suspftc_reach target mode out)
  set(reached "")
  set(chains "")
  set(queue "")
  set(queue_chains "")
  if(mode STREQUAL "INTERFACE")
    _suspftc_items(${target} INTERFACE_LINK_LIBRARIES direct)
  else()
    _suspftc_items(${target} LINK_LIBRARIES direct)
  endif()
  foreach(item IN LISTS direct)
    list(APPEND queue "${item}")
    list(APPEND queue_chains "${target} -> ${item}")
  endforeach()
  while(queue)
    list(POP_FRONT queue item)
    list(POP_FRONT queue_chains chain)
    if(item MATCHES "^\\$<LINK_ONLY:(.+)>$")
      if(NOT mode STREQUAL "ALL")
        continue()
      endif()
      set(item "${CMAKE_MATCH_1}")
    endif()
    if(item IN_LIST reached)
      continue()
    endif()
    list(APPEND reached "${item}")
    string(REPLACE ";" "," chain_text "${chain}")
    list(APPEND chains "${chain_text}")
    if(TARGET "${item}")
      get_target_property(aliased "${item}" ALIASED_TARGET)
      set(real "${item}")
      if(aliased)
        set(real "${aliased}")
      endif()
      _suspftc_items("${real}" INTERFACE_LINK_LIBRARIES next)
      foreach(n IN LISTS next)
        list(APPEND queue "${n}")
        list(APPEND queue_chains "${chain} -> ${n}")
      endforeach()
    endif()
  endwhile()
  set(${out}_items "${reached}" PARENT_SCOPE)
  set(i 0)
  foreach(c IN LISTS chains)
    set(${out}_via_${i} "${c}" PARENT_SCOPE)
    math(EXPR i "${i} + 1")
  endforeach()
endfunction()

# Fails when an item `target` reaches (mode ALL or USAGE) matches `pattern` (lower case).
function(_suspftc_forbid target mode pattern what)
  suspftc_reach(${target} ${mode} r)
  set(i 0)
  foreach(item IN LISTS r_items)
    string(TOLOWER "${item}" lower)
    if(lower MATCHES "${pattern}")
      message(FATAL_ERROR "layering: ${target} ${what} (${item}), through: ${r_via_${i}}. "
                          "docs/architecture.md says which module may depend on which.")
    endif()
    math(EXPR i "${i} + 1")
  endforeach()
endfunction()

# Depth-first search for a cycle among the module targets.
function(_suspftc_visit target stack)
  list(APPEND stack ${target})
  list(FIND stack ${target} first)
  list(LENGTH stack depth)
  math(EXPR last "${depth} - 1")
  if(first LESS last)
    string(REPLACE ";" " -> " text "${stack}")
    message(FATAL_ERROR "layering: the module targets link each other in a cycle: ${text}")
  endif()
  get_property(done GLOBAL PROPERTY _SUSPFTC_ACYCLIC)
  if(target IN_LIST done)
    return()
  endif()
  _suspftc_items(${target} LINK_LIBRARIES direct)
  foreach(item IN LISTS direct)
    if(item MATCHES "^suspftc_" AND TARGET ${item})
      _suspftc_visit(${item} "${stack}")
    endif()
  endforeach()
  set_property(GLOBAL APPEND PROPERTY _SUSPFTC_ACYCLIC ${target})
endfunction()

# The modules (suspftc_<m>) among the items a target reaches.
function(_suspftc_modules_of items out)
  set(mods "")
  foreach(item IN LISTS items)
    if(item MATCHES "^suspftc_(.+)$")
      list(APPEND mods "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  set(${out} "${mods}" PARENT_SCOPE)
endfunction()

# Fails when one of `files` includes a module outside `allowed`, or a third-party header
# that is not the module's to include.
function(_suspftc_check_includes module kind files allowed links_yaml)
  foreach(file IN LISTS files)
    file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include")
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${file}")
    foreach(line IN LISTS lines)
      if(line MATCHES "#[ \t]*include[ \t]*[\"<](yaml-cpp/|suspftc/config/schema_reader\\.hpp)"
         AND (NOT links_yaml OR (kind STREQUAL "publicly"
                                 AND NOT rel STREQUAL "common/include/suspftc/config/schema_reader.hpp")))
        message(FATAL_ERROR "layering: ${rel} includes yaml-cpp or the schema reader, which only "
                            "the sources of a module that links yaml-cpp (config, campaign) and "
                            "config/schema_reader.hpp itself may: ${line}")
      endif()
      if(line MATCHES "#[ \t]*include[ \t]*[\"<]suspftc/([a-z_]+)/")
        if(NOT CMAKE_MATCH_1 IN_LIST allowed)
          message(FATAL_ERROR "layering: ${rel} includes the module ${CMAKE_MATCH_1}, which "
                              "suspftc_${module} does not link ${kind}: ${line}")
        endif()
      elseif(line MATCHES "#[ \t]*include[ \t]*[\"<](dds/|suspftc\\.h)" AND NOT module STREQUAL "dds")
        message(FATAL_ERROR "layering: ${rel} includes Cyclone or the wire types, which only "
                            "the dds module sees: ${line}")
      elseif(line MATCHES "#[ \t]*include[ \t]*[\"<](matio|hdf5|H5)[a-zA-Z_]*\\.h"
             AND NOT (module STREQUAL "io" AND kind STREQUAL "at all"))
        message(FATAL_ERROR "layering: ${rel} includes libmatio or HDF5, which only the io "
                            "module's sources see: ${line}")
      elseif(line MATCHES "#[ \t]*include[ \t]*[\"<](civetweb|CivetServer)\\.h")
        message(FATAL_ERROR "layering: ${rel} includes civetweb, which only the susp client "
                            "(client/web.cpp) sees: ${line}")
      elseif(line MATCHES "#[ \t]*include[ \t]*[\"<](cvode|sundials|nvector|sunlinsol|sunmatrix)/"
             AND NOT (module STREQUAL "solvers" AND kind STREQUAL "at all"))
        message(FATAL_ERROR "layering: ${rel} includes SUNDIALS, which only the solvers "
                            "module's sources see: ${line}")
      endif()
    endforeach()
  endforeach()
endfunction()

# Fails when a data header, or a header of SUSPFTC_DATA_USERS, includes a suspftc header that is
# neither util's nor a data header (nor, for a data user, a data user of its own folder).
function(_suspftc_check_data_floor)
  set(files "")
  foreach(h IN LISTS SUSPFTC_DATA_HEADERS)
    list(APPEND files "${PROJECT_SOURCE_DIR}/common/include/suspftc/${h}")
  endforeach()
  foreach(pattern IN LISTS SUSPFTC_DATA_USERS)
    file(GLOB users "${PROJECT_SOURCE_DIR}/${pattern}")
    list(APPEND files ${users})
  endforeach()
  foreach(file IN LISTS files)
    if(NOT EXISTS "${file}")
      message(FATAL_ERROR "layering: the data header ${file} does not exist (SUSPFTC_DATA_HEADERS)")
    endif()
    get_filename_component(dir "${file}" DIRECTORY)
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${file}")
    file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]suspftc/")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE ".*[\"<]suspftc/([^\">]+)[\">].*" "\\1" name "${line}")
      if(name MATCHES "^util/" OR name IN_LIST SUSPFTC_DATA_HEADERS)
        continue()
      endif()
      set(own FALSE)
      if(NOT rel MATCHES "^common/include/suspftc/(model|faults|control|estimation|sim|service)/")
        get_filename_component(included "${PROJECT_SOURCE_DIR}/common/include/suspftc/${name}" DIRECTORY)
        if(included STREQUAL dir)
          set(own TRUE)
        endif()
      endif()
      if(NOT own)
        message(FATAL_ERROR "layering: ${rel} names only data, and includes the behaviour header "
                            "suspftc/${name}: include the data header that holds the type "
                            "(SUSPFTC_DATA_HEADERS in cmake/layering.cmake): ${line}")
      endif()
    endforeach()
  endforeach()
endfunction()

# Fails when the unit test `test` links suspftc_common, or when one of its files includes a
# module that its target does not reach (mode ALL: what it links, and what those link).
function(_suspftc_check_unit_test test)
  get_target_property(links ${test} LINK_LIBRARIES)
  if("suspftc_common" IN_LIST links)
    message(FATAL_ERROR "layering: the unit test ${test} links suspftc_common: a unit test links "
                        "the modules it names in MODULES (tests/unit/CMakeLists.txt) and no others")
  endif()
  suspftc_reach(${test} ALL r)
  _suspftc_modules_of("${r_items}" reached)
  get_target_property(dir ${test} SOURCE_DIR)
  get_target_property(sources ${test} SOURCES)
  set(queue "")
  set(queue_via "")
  foreach(src IN LISTS sources)
    get_filename_component(src "${src}" ABSOLUTE BASE_DIR "${dir}")
    list(APPEND queue "${src}")
    list(APPEND queue_via "")
  endforeach()
  set(seen "")
  while(queue)
    list(POP_FRONT queue file)
    list(POP_FRONT queue_via via)
    if(file IN_LIST seen OR NOT EXISTS "${file}")
      continue()
    endif()
    list(APPEND seen "${file}")
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${file}")
    set(where "${rel}")
    if(via)
      set(where "${rel}, included by ${via}")
    endif()
    get_filename_component(file_dir "${file}" DIRECTORY)
    file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include")
    foreach(line IN LISTS lines)
      set(module "")
      if(line MATCHES "#[ \t]*include[ \t]*[\"<]suspftc/([a-z_]+)/")
        set(module "${CMAKE_MATCH_1}")
      elseif(line MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
        get_filename_component(included "${CMAKE_MATCH_1}" ABSOLUTE BASE_DIR "${file_dir}")
        file(RELATIVE_PATH included_rel "${PROJECT_SOURCE_DIR}" "${included}")
        if(included_rel MATCHES "^common/src/([a-z_]+)/")
          set(module "${CMAKE_MATCH_1}")
        elseif(included_rel MATCHES "^tests/" AND EXISTS "${included}")
          # A helper header of the tests: what it includes, the test compiles too.
          list(APPEND queue "${included}")
          list(APPEND queue_via "${where}")
        endif()
      endif()
      if(module AND NOT module IN_LIST reached)
        message(FATAL_ERROR "layering: the unit test ${test} (${where}) includes the module "
                            "${module}, which ${test} does not reach: name it in the test's "
                            "MODULES (tests/unit/CMakeLists.txt), or drop the include: ${line}")
      endif()
    endforeach()
  endwhile()
endfunction()

function(suspftc_check_layering)
  _suspftc_check_data_floor()
  get_property(modules GLOBAL PROPERTY SUSPFTC_MODULES)
  set_property(GLOBAL PROPERTY _SUSPFTC_ACYCLIC "")
  foreach(m IN LISTS modules)
    _suspftc_visit(suspftc_${m} "")
  endforeach()
  foreach(m IN LISTS SUSPFTC_NO_DDS)
    _suspftc_forbid(suspftc_${m} ALL "${SUSPFTC_DDS_PATTERN}" "reaches DDS")
  endforeach()
  foreach(m IN LISTS SUSPFTC_NO_SUNDIALS)
    _suspftc_forbid(suspftc_${m} ALL "${SUSPFTC_SUNDIALS_PATTERN}" "reaches SUNDIALS")
  endforeach()
  foreach(t IN LISTS modules)
    _suspftc_forbid(suspftc_${t} ALL "${SUSPFTC_CIVETWEB_PATTERN}"
                    "reaches civetweb, which is the susp client's own")
  endforeach()
  foreach(t suspd suspd_core)
    if(TARGET ${t})
      _suspftc_forbid(${t} ALL "${SUSPFTC_CIVETWEB_PATTERN}"
                      "reaches civetweb, which is the susp client's own")
    endif()
  endforeach()
  foreach(m IN LISTS modules)
    if(NOT m STREQUAL "solvers")
      _suspftc_forbid(suspftc_${m} USAGE "${SUSPFTC_SUNDIALS_PATTERN}"
                      "compiles against SUNDIALS, which is solvers' own")
    endif()
  endforeach()
  foreach(m IN LISTS modules)
    if(NOT m STREQUAL "io")
      _suspftc_forbid(suspftc_${m} USAGE "${SUSPFTC_MATIO_PATTERN}"
                      "compiles against libmatio, which is io's own")
    endif()
  endforeach()
  # io's users link libmatio as part of io only, never as a usage requirement.
  _suspftc_forbid(suspftc_io INTERFACE "${SUSPFTC_MATIO_PATTERN}"
                  "hands libmatio to its users, which should reach it privately")
  # Headers may include what the module reaches publicly, sources what it compiles against.
  foreach(m IN LISTS modules)
    suspftc_reach(suspftc_${m} INTERFACE p)
    _suspftc_modules_of("${p_items}" header_allowed)
    suspftc_reach(suspftc_${m} USAGE u)
    _suspftc_modules_of("${u_items}" source_allowed)
    file(GLOB headers "${PROJECT_SOURCE_DIR}/common/include/suspftc/${m}/*.hpp")
    file(GLOB_RECURSE sources "${PROJECT_SOURCE_DIR}/common/src/${m}/*")
    set(links_yaml FALSE)
    if("yaml-cpp" IN_LIST u_items)
      set(links_yaml TRUE)
    endif()
    _suspftc_check_includes(${m} "publicly" "${headers}" "${m};${header_allowed}" ${links_yaml})
    _suspftc_check_includes(${m} "at all" "${sources}" "${m};${source_allowed}" ${links_yaml})
  endforeach()
  # Each unit test stands on the modules it names.
  get_property(unit_tests GLOBAL PROPERTY SUSPFTC_UNIT_TESTS)
  foreach(t IN LISTS unit_tests)
    _suspftc_check_unit_test(${t})
  endforeach()
endfunction()
