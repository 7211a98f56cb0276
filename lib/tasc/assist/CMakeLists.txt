# Ceres stays private (robust alignment solve); public headers speak Eigen and std.
tasc_module(NAME assist DEPS tasc::geometry PRIVATE_DEPS Ceres::ceres)
