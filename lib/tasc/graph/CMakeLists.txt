# OpenCV stays private (axis-overlay drawing inside axis_overlay.cpp).
tasc_module(NAME graph DEPS tasc::scene PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
