tasc_test(NAME vlm DEPS tasc::vlm)
# The OpenAI-provider tests run a loopback cpp-httplib server.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(test_vlm PRIVATE PkgConfig::HTTPLIB)
