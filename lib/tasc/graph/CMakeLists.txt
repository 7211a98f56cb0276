tasc_module(NAME graph DEPS tasc::scene)
