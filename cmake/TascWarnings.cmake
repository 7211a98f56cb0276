# Warnings for our own targets only; third-party headers are included as SYSTEM by their targets.
# No -march=native: Debian's PCL is built without it and mismatched Eigen alignment crashes.
add_library(tasc_warnings INTERFACE)
# -Wshadow=local is GCC's shadow check for locals only; Clang (the fuzz build) has no such variant.
# (Kept in this position so GCC's command line, and with it the ccache keys, stay as they were.)
target_compile_options(tasc_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>
  $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual -Wdouble-promotion -Wformat=2>)
# Not -Wnull-dereference: GCC 12 reports false positives inside libstdc++ at -O2.
