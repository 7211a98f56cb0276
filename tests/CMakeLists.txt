find_package(GTest REQUIRED)
include(GoogleTest)
# One test executable per module folder (tests mirror lib/tasc/<module>); tests/cli runs the binary.
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(robot)
add_subdirectory(scene)
add_subdirectory(synth)
add_subdirectory(graph)
add_subdirectory(inference)
add_subdirectory(vlm)
add_subdirectory(assist)
add_subdirectory(cli)
target_link_libraries(test_cli PRIVATE tasc::robot)  # the robot CLI tests compare with the library
