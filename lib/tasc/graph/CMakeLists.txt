# OpenCV stays private (axis-overlay drawing and PNG encoding inside the .cpp files).
tasc_module(NAME graph DEPS tasc::scene tasc::perception tasc::vlm
            PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs spdlog::spdlog)
