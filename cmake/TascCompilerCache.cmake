# Use ccache when it is installed: CI rebuilds from a clean clone on the same kind of machine.
find_program(TASC_CCACHE ccache)
if(TASC_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${TASC_CCACHE})
  message(STATUS "tasc: compiling through ccache (${TASC_CCACHE})")
endif()
