tasc_test(NAME vlm DEPS tasc::vlm)
# The OpenAI-provider tests run a loopback cpp-httplib server.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(test_vlm PRIVATE PkgConfig::HTTPLIB)
# GCC 12 reports false "potential null pointer dereference" inside libstdc++ when inlining
# httplib's server code at -O2.
set_source_files_properties(test_providers.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
