# Warnings for our own targets only; third-party headers are included as SYSTEM by their targets.
# No -march=native: Debian's PCL is built without it and mismatched Eigen alignment crashes.
add_library(tasc_warnings INTERFACE)
target_compile_options(tasc_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor
  -Wcast-align -Woverloaded-virtual -Wdouble-promotion -Wformat=2>)
# Not -Wnull-dereference: GCC 12 reports false positives inside libstdc++ at -O2.
