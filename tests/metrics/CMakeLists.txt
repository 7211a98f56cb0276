tasc_test(NAME metrics DEPS tasc::metrics)
