tasc_test(NAME geometry DEPS tasc::geometry)
