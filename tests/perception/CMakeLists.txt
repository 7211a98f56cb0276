tasc_test(NAME perception DEPS tasc::perception tasc::synth)
# The unseen-frame test mirrors, crops and resamples the real captures with OpenCV.
if(TARGET test_perception)
  target_link_libraries(test_perception PRIVATE opencv_core opencv_imgproc)
endif()
