# PCL (k-d tree neighbours, PCA normals, the obstacle octree) stays private: the public header speaks Eigen and std.
# PCL is located library by library, as in lib/tasc/perception (find_package(PCL) drags VTK/MPI).
find_path(TASC_PCL_INCLUDE_DIR pcl/kdtree/kdtree_flann.h PATH_SUFFIXES pcl-1.13 REQUIRED)
set(_tasc_grasp_pcl_libs)
foreach(_c common search kdtree octree features)
  find_library(TASC_PCL_${_c}_LIBRARY NAMES pcl_${_c} REQUIRED)
  list(APPEND _tasc_grasp_pcl_libs ${TASC_PCL_${_c}_LIBRARY})
endforeach()
find_library(TASC_FLANN_CPP_LIBRARY NAMES flann_cpp REQUIRED)
tasc_module(NAME grasp DEPS tasc::robot tasc::scene
            PRIVATE_DEPS ${_tasc_grasp_pcl_libs} ${TASC_FLANN_CPP_LIBRARY})
target_include_directories(tasc_grasp SYSTEM PRIVATE ${TASC_PCL_INCLUDE_DIR})
