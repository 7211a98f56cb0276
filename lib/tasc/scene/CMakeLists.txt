# PNG and JPEG through libpng and libjpeg-turbo (image_codec.cpp: not OpenCV's imgcodecs, whose
# GDAL dependency loads ~110 libraries into every process); PCL only in ply_io.cpp (binary PLY).
# PCL is located directly rather than with find_package(PCL COMPONENTS io): on Debian 12 that
# call loads VTK's CMake config, which fails on a missing MPI::MPI_C target (and takes seconds).
# libpcl_io.so carries its own run-time dependencies, so the library and headers are enough.
find_path(TASC_PCL_INCLUDE_DIR pcl/io/ply_io.h PATH_SUFFIXES pcl-1.13 REQUIRED)
find_library(TASC_PCL_IO_LIBRARY NAMES pcl_io REQUIRED)
find_library(TASC_PCL_COMMON_LIBRARY NAMES pcl_common REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
tasc_module(NAME scene DEPS tasc::geometry
            PRIVATE_DEPS PNG::PNG JPEG::JPEG ${TASC_PCL_IO_LIBRARY} ${TASC_PCL_COMMON_LIBRARY})
target_include_directories(tasc_scene SYSTEM PRIVATE ${TASC_PCL_INCLUDE_DIR})
