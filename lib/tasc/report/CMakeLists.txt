# Tables, statistics, plots and the regression gate of `tasc score`.
# Boost.Math (header-only) gives the t and normal distributions; yaml-cpp reads the gate's
# tolerances (configs/regression.yaml). Both stay inside the .cpp files.
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
tasc_module(NAME report DEPS tasc::core PRIVATE_DEPS Boost::headers yaml-cpp)
