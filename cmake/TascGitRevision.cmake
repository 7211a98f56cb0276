# Writes ${PROJECT_BINARY_DIR}/generated/tasc/version_info.cpp at every build, touching it only
# when the git revision changed, so `tasc --version` never reports a stale revision.
set(TASC_VERSION_CPP ${PROJECT_BINARY_DIR}/generated/tasc/version_info.cpp)
add_custom_target(tasc_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${TASC_VERSION_CPP}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/WriteGitRevision.cmake
  BYPRODUCTS ${TASC_VERSION_CPP}
  COMMENT "tasc: recording git revision")
