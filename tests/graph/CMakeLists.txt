tasc_test(NAME graph DEPS tasc::graph)
