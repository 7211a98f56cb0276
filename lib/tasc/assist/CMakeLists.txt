# Ceres stays private (robust alignment solve); public headers speak Eigen and std.
# The methods (method.hpp) run the goal inference and choose grasps, hence inference and grasp.
tasc_module(NAME assist DEPS tasc::geometry tasc::inference tasc::grasp PRIVATE_DEPS Ceres::ceres)
