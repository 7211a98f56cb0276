tasc_module(NAME core
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
target_sources(tasc_core PRIVATE ${TASC_VERSION_CPP})
set_source_files_properties(${TASC_VERSION_CPP} PROPERTIES GENERATED TRUE)
add_dependencies(tasc_core tasc_git_revision)
