tasc_test(NAME graph DEPS tasc::graph tasc::metrics tasc::synth)
target_link_libraries(test_graph PRIVATE opencv_core opencv_imgcodecs)  # decodes the overlays
