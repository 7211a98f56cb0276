# OpenCV stays private (axis-overlay drawing inside the .cpp files; PNG encoding: tasc::scene).
tasc_module(NAME graph DEPS tasc::scene tasc::perception tasc::vlm
            PRIVATE_DEPS opencv_core opencv_imgproc spdlog::spdlog)
