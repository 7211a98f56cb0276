tasc_module(NAME geometry DEPS tasc::core)
