# The kinematic world, task checks, simulated users and the replay engine (issue 6).
# Depends on the graph builder (in-process oracle graphs), the methods (assist) and the synthetic
# object library (meshes and valid grasps of ground-truth objects). OpenSSL hashes the user profiles
# and the prepared-scene cache keys; zstd compresses the cache entries.
find_package(yaml-cpp REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(NLopt REQUIRED)
find_library(TASC_ZSTD_LIBRARY NAMES zstd REQUIRED)  # the prepared-scene cache's entries
tasc_module(NAME sim DEPS tasc::assist tasc::robot tasc::graph tasc::metrics tasc::synth tasc::trace tasc::grasp
            PRIVATE_DEPS spdlog::spdlog yaml-cpp OpenSSL::Crypto NLopt::nlopt ${TASC_ZSTD_LIBRARY})

# The fingerprint of the code a prepared scene depends on (prepared_cache.hpp): regenerated when
# any of these files changes, so that the cache never serves what older code computed.
set(_prep_dir ${PROJECT_SOURCE_DIR}/lib/tasc)
file(GLOB _prep_sources CONFIGURE_DEPENDS
     ${_prep_dir}/core/*.?pp ${_prep_dir}/geometry/*.?pp ${_prep_dir}/scene/*.?pp ${_prep_dir}/perception/*.?pp
     ${_prep_dir}/graph/*.?pp ${_prep_dir}/grasp/*.?pp ${_prep_dir}/vlm/*.?pp
     ${_prep_dir}/sim/scene_prep.cpp ${_prep_dir}/sim/grasp_evidence.?pp ${_prep_dir}/sim/prepared_cache.?pp
     ${_prep_dir}/sim/replay.hpp)
set(_prep_cpp ${PROJECT_BINARY_DIR}/generated/tasc/sim/preparation_fingerprint.cpp)
string(REPLACE ";" "|" _prep_list "${_prep_sources}")  # one command-line argument
add_custom_command(OUTPUT ${_prep_cpp}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DFILES=${_prep_list} -DOUT=${_prep_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/WritePreparationFingerprint.cmake
  DEPENDS ${_prep_sources} ${PROJECT_SOURCE_DIR}/cmake/WritePreparationFingerprint.cmake
  COMMENT "tasc: fingerprint of the scene-preparation sources" VERBATIM)
target_sources(tasc_sim PRIVATE ${_prep_cpp})
