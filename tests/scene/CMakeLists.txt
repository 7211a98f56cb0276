tasc_test(NAME scene DEPS tasc::scene)
# The tests read PNGs back with OpenCV as an independent check of what the module writes.
if(TARGET test_scene)
  target_link_libraries(test_scene PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
  # test_image_codec.cpp writes the PNG layouts OpenCV cannot write (palette, tRNS, gray + alpha,
  # interlaced) with libpng, and CMYK JPEGs with libjpeg.
  find_package(PNG REQUIRED)
  find_package(JPEG REQUIRED)
  target_link_libraries(test_scene PRIVATE PNG::PNG JPEG::JPEG)
endif()
