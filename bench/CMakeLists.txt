# Google Benchmark targets: built in CI, run by hand (see README "Benchmarks").
find_package(benchmark REQUIRED)
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
# entry_point.cpp: benchmark_main's main() after the CLI's heap policy (tasc/core/heap_policy.hpp).
foreach(src ${_bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/entry_point.cpp)
  target_link_libraries(${name} PRIVATE tasc::synth tasc::robot benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support helpers
endforeach()
target_link_libraries(bench_perception PRIVATE tasc::perception)  # grounding benchmark
target_compile_definitions(bench_perception PRIVATE TASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # real captures
target_link_libraries(bench_grasp PRIVATE tasc::grasp)  # grasp selection benchmark
target_link_libraries(bench_inference PRIVATE tasc::inference tasc::assist)  # belief, alignment, assist
target_link_libraries(bench_replay PRIVATE tasc::sim)  # world step, trials, scene preparation
target_compile_definitions(bench_replay PRIVATE TASC_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # user profiles
target_link_libraries(bench_bag PRIVATE tasc::bag)  # CDR decoding, MCAP parsing
# Not a benchmark: a bit-exact dump of the grounding outputs, to check that a speed change leaves
# them unchanged (bench/compare_digests.py compares two dumps).
add_executable(grounding_digest grounding_digest.cpp)
target_link_libraries(grounding_digest PRIVATE tasc::perception tasc::synth)
target_compile_definitions(grounding_digest PRIVATE TASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
