tasc_module(NAME metrics DEPS tasc::graph tasc::assist)
