# tasc_module(NAME name DEPS ...): one static library per folder lib/tasc/<name>, target tasc_<name>,
# alias tasc::<name>. Sources are every .cpp in the folder, so a module grows without CMake edits.
function(tasc_module)
  cmake_parse_arguments(M "" "NAME" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB _hdrs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  add_library(tasc_${M_NAME} STATIC ${_srcs} ${_hdrs})
  add_library(tasc::${M_NAME} ALIAS tasc_${M_NAME})
  target_include_directories(tasc_${M_NAME} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
  target_link_libraries(tasc_${M_NAME} PUBLIC ${M_DEPS} PRIVATE tasc_warnings ${M_PRIVATE_DEPS})
endfunction()

# tasc_test(module): one GoogleTest executable per tests/<module> folder, registered with ctest.
function(tasc_test)
  cmake_parse_arguments(T "" "NAME" "DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(NOT _srcs)
    return()  # a module folder whose tests are not written yet
  endif()
  add_executable(test_${T_NAME} ${_srcs})
  target_include_directories(test_${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_${T_NAME} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main tasc_warnings)
  target_compile_definitions(test_${T_NAME} PRIVATE
    TASC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TASC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(test_${T_NAME} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "TASC_BIN=$<TARGET_FILE:tasc>")
endfunction()
