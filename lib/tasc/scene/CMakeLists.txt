# OpenCV stays private (PNG I/O inside .cpp files only).
tasc_module(NAME scene DEPS tasc::geometry PRIVATE_DEPS opencv_core opencv_imgcodecs)
