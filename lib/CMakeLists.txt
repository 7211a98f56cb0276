# Modules, in dependency order (each depends only on the ones above it).
add_subdirectory(tasc/core)
add_subdirectory(tasc/geometry)
add_subdirectory(tasc/robot)
add_subdirectory(tasc/scene)
add_subdirectory(tasc/synth)
add_subdirectory(tasc/inference)
add_subdirectory(tasc/vlm)
add_subdirectory(tasc/assist)
