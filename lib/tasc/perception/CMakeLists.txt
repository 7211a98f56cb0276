# PCL (RANSAC plane, organized segmentation, outlier removal, normals), CGAL (optimal OBB, only in
# oriented_box.cpp: it compiles slowly) and OpenCV (connected components, overlay) stay private.
# PCL is located library by library, as in lib/tasc/scene: on Debian 12 find_package(PCL ...)
# (with or without the io component) loads VTK's config, whose VTK::mpi target needs MPI::MPI_C
# and breaks the generate step; ${PCL_LIBRARIES} would also drag VTK/Qt into every binary.
find_path(TASC_PCL_INCLUDE_DIR pcl/segmentation/sac_segmentation.h PATH_SUFFIXES pcl-1.13 REQUIRED)
set(_tasc_pcl_libs)
foreach(_c common search kdtree octree sample_consensus segmentation filters features)
  find_library(TASC_PCL_${_c}_LIBRARY NAMES pcl_${_c} REQUIRED)
  list(APPEND _tasc_pcl_libs ${TASC_PCL_${_c}_LIBRARY})
endforeach()
find_library(TASC_FLANN_CPP_LIBRARY NAMES flann_cpp REQUIRED)
tasc_module(NAME perception DEPS tasc::scene
            PRIVATE_DEPS ${_tasc_pcl_libs} ${TASC_FLANN_CPP_LIBRARY} CGAL::CGAL
                         opencv_core opencv_imgproc spdlog::spdlog)
target_include_directories(tasc_perception SYSTEM PRIVATE ${TASC_PCL_INCLUDE_DIR})
target_compile_definitions(tasc_perception PRIVATE CGAL_EIGEN3_ENABLED)
# kmeans_from_labels (colour_modes.cpp) is cv::kmeans bit for bit only without floating-point
# contraction (test: SpeedHelpers.KmeansFromLabelsIsCvKmeans); every target of ours is built
# with -ffp-contract=off (cmake/TascWarnings.cmake).
