# cpp-httplib (pkg-config) stays private to openai_provider.cpp. The prompt templates under
# configs/prompts/ are embedded at build time so the binary works from any folder.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set(_prompt_cpp ${PROJECT_BINARY_DIR}/generated/tasc/vlm_prompts.cpp)
file(GLOB _prompts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/prompts/*.txt)
add_custom_command(OUTPUT ${_prompt_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_prompt_cpp} -DDIR=${PROJECT_SOURCE_DIR}/configs/prompts
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedPrompts.cmake
  DEPENDS ${_prompts} ${PROJECT_SOURCE_DIR}/cmake/EmbedPrompts.cmake
  COMMENT "tasc: embedding VLM prompt templates")
tasc_module(NAME vlm DEPS tasc::scene PRIVATE_DEPS PkgConfig::HTTPLIB)
target_sources(tasc_vlm PRIVATE ${_prompt_cpp})
