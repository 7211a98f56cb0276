find_package(GTest REQUIRED)
include(GoogleTest)
# One test executable per module folder (tests mirror lib/tasc/<module>); tests/cli runs the binary.
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(robot)
add_subdirectory(scene)
add_subdirectory(synth)
add_subdirectory(cli)
