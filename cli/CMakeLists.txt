# The `tasc` binary: main.cpp holds the dispatch table, one .cpp per subcommand.
file(GLOB _cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(tasc ${_cli_srcs})
target_include_directories(tasc PRIVATE ${PROJECT_SOURCE_DIR})  # "cli/command.hpp"
target_link_libraries(tasc PRIVATE tasc::robot tasc::scene tasc::trace tasc::bag tasc::synth tasc::graph tasc::inference tasc::assist tasc::metrics tasc::report tasc::sim CLI11::CLI11 tasc_warnings)
