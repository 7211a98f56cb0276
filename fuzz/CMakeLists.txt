# libFuzzer targets, one per parser (fuzz/README.md). Configure with clang only:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DTASC_FUZZ=ON -DTASC_BUILD_TESTS=OFF -DTASC_BUILD_BENCH=OFF
# then scripts/fuzz.sh [seconds per target].
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TASC_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++ cmake ... -DTASC_FUZZ=ON")
endif()

set(_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
# The libraries holding parsers get coverage instrumentation (fuzzer-no-link) plus the sanitizers;
# the rest (perception, robot, ...) are linked as plain clang code. Every library sees the same
# Eigen allocator setting (see cmake/TascSanitizers.cmake: Debian's PCL allocates with malloc).
set(_fuzzed_libs tasc_core tasc_geometry tasc_scene tasc_trace tasc_bag tasc_synth tasc_grasp tasc_vlm tasc_graph)
if(TARGET tasc_report)
  list(APPEND _fuzzed_libs tasc_report)
endif()
foreach(_lib ${_fuzzed_libs})
  target_compile_options(${_lib} PRIVATE -fsanitize=fuzzer-no-link ${_fuzz_sanitizers})
endforeach()
foreach(_lib tasc_core tasc_geometry tasc_robot tasc_scene tasc_trace tasc_bag tasc_synth tasc_perception
             tasc_grasp tasc_vlm tasc_graph tasc_inference tasc_assist tasc_metrics tasc_report tasc_sim)
  if(TARGET ${_lib})
    target_compile_definitions(${_lib} PUBLIC EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
endforeach()

set(TASC_FUZZ_TARGETS)
function(tasc_fuzz_target name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} tasc_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${_fuzz_sanitizers})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${_fuzz_sanitizers})
  target_compile_definitions(${name} PRIVATE TASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(TASC_FUZZ_TARGETS ${TASC_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

tasc_fuzz_target(fuzz_csv tasc::core)
tasc_fuzz_target(fuzz_json tasc::core)
tasc_fuzz_target(fuzz_scene_json tasc::scene)
tasc_fuzz_target(fuzz_plain_intrinsics tasc::scene)
tasc_fuzz_target(fuzz_bop_camera tasc::scene)
tasc_fuzz_target(fuzz_png tasc::scene)
tasc_fuzz_target(fuzz_trace_csv tasc::trace)
tasc_fuzz_target(fuzz_tasc_recording tasc::trace)
tasc_fuzz_target(fuzz_cdr tasc::bag)
tasc_fuzz_target(fuzz_mcap tasc::bag)
tasc_fuzz_target(fuzz_graph_json tasc::graph)
tasc_fuzz_target(fuzz_vlm_scene_reply tasc::vlm)
tasc_fuzz_target(fuzz_vlm_constraint_reply tasc::vlm)
tasc_fuzz_target(fuzz_grasps_csv tasc::grasp)
tasc_fuzz_target(fuzz_grasps_json tasc::grasp)
tasc_fuzz_target(fuzz_synth_manifest tasc::synth)
if(TARGET tasc_report)
  tasc_fuzz_target(fuzz_score_csv tasc::report)
  tasc_fuzz_target(fuzz_score_gate tasc::report)
endif()

# `cmake --build build-fuzz --target fuzz_all` builds every target; scripts/fuzz.sh reads the list.
add_custom_target(fuzz_all DEPENDS ${TASC_FUZZ_TARGETS})
string(REPLACE ";" "\n" _list "${TASC_FUZZ_TARGETS}")
file(WRITE ${PROJECT_BINARY_DIR}/fuzz_targets.txt "${_list}\n")
