tasc_test(NAME inference DEPS tasc::inference)
