tasc_module(NAME inference DEPS tasc::graph)
