cmake_minimum_required(VERSION 3.22)
project(tasc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Offline toolkit for TASC relational shared control on the Franka Research 3")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TASC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TASC_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(TASC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TascCompilerCache)
include(TascWarnings)
include(TascSanitizers)
include(TascModule)
include(TascGitRevision)

# Third-party dependencies (Debian 12 packages; see README "Dependencies" for what each is for).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(lib)
add_subdirectory(cli)

if(TASC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TASC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
