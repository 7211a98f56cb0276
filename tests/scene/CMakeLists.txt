tasc_test(NAME scene DEPS tasc::scene)
# The tests read PNGs back with OpenCV as an independent check of what the module writes.
if(TARGET test_scene)
  target_link_libraries(test_scene PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
endif()
