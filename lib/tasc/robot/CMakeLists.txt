# Ceres stays private: public headers speak Eigen and std only.
tasc_module(NAME robot DEPS tasc::geometry PRIVATE_DEPS Ceres::ceres)
