tasc_test(NAME assist DEPS tasc::assist)
