tasc_test(NAME report DEPS tasc::report)
