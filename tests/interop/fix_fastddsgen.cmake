# fastddsgen 2.3 writes the out-of-class member definitions of suspftc.cxx at global scope with
# the IDL's constants unqualified (`std::array<double, kNumStates>& suspftc::msg::VehicleState::x()`),
# which does not compile: a return type is looked up before the qualified name puts it in the
# module's scope. A using-directive after the generated header makes the constants visible; the
# generated code is otherwise left as it is. Run after fastddsgen (tests/interop/CMakeLists.txt).
file(READ "${FILE}" text)
set(marker "#include \"suspftc.h\"\n")
string(FIND "${text}" "${marker}" at)
if(at LESS 0)
  message(FATAL_ERROR "${FILE}: no '#include \"suspftc.h\"' line to put the using-directive after")
endif()
string(FIND "${text}" "using namespace suspftc::msg;" done)
if(done LESS 0)
  string(REPLACE "${marker}" "${marker}using namespace suspftc::msg;  // fix_fastddsgen.cmake\n"
                 text "${text}")
  file(WRITE "${FILE}" "${text}")
endif()
