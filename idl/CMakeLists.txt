# The DDS wire types. idlc_generate hangs its generated C sources on an INTERFACE target;
# they are compiled exactly once, here, into a static library that everything else links.
idlc_generate(TARGET suspftc_idl_gen FILES "${CMAKE_CURRENT_SOURCE_DIR}/suspftc.idl" WARNINGS no-implicit-extensibility)
add_library(suspftc_idl STATIC)
target_link_libraries(suspftc_idl PUBLIC suspftc_idl_gen CycloneDDS::ddsc)
set_target_properties(suspftc_idl PROPERTIES LINKER_LANGUAGE C POSITION_INDEPENDENT_CODE ON)
